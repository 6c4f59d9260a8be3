//! Resolution convergence: the same scene run at several particle numbers, compared at the
//! simulated times every run has a snapshot for. Per run and time: bound (remnant), orbiting
//! and escaping masses, the disc's mass and angular momentum (the default, periapsis definition), the
//! remnant's radius, the impactor remnant's mass and its target-material fraction, and the
//! arm's density and energy distribution (median, interquartile range, the density's 90th
//! percentile, and the mass fraction in Tillotson region IV, u ≥ u_s': the paper's Fig. 10),
//! with how many particles carry each.
//!
//! Each quantity is judged on its own scale ([`judge`]):
//! - the relative difference of the two finest runs, |Q_fine − Q_coarse| / |Q_fine|;
//! - a resolution floor, what the coarser of the two can resolve: a few
//!   ([`RESOLUTION_PARTICLES`]) of its particle masses for a mass, that many particles' share
//!   of the disc's angular momentum for the disc's, one particle spacing in the remnant for its
//!   radius, the sampling error of a median, IQR/√n, for the arm's distribution, and of a
//!   fraction f of n particles, √(f(1 − f)/n), for the two fractions. A
//!   difference at or below the floor is "at the resolution limit", never "converged";
//! - with three or more runs, the observed order of convergence p from the three finest
//!   (Richardson extrapolation with the resolution length h ∝ N^(−1/3)), the extrapolated value
//!   Q∞ and its error estimate 1.25 |Q_3 − Q_2| / (r^p − 1) (Roache's grid convergence index,
//!   r = h_2/h_3); the quantity is converged when that error is within the tolerance of |Q∞|.
//!   With two runs, or differences that change sign, no order is measured and the two finest
//!   runs decide.

use crate::bound::{self, BoundOptions};
use crate::disc::{self, DiscOptions};
use crate::regions;
use crate::run_dir::RunDir;
use crate::snapshot::{Snapshot, SnapshotError};
use serde::Serialize;
use std::path::PathBuf;

/// Snapshot times closer than this relative difference are the same time.
pub const TIME_MATCH: f64 = 1e-6;

/// Particles' worth of a quantity below which the runs cannot tell it apart.
pub const RESOLUTION_PARTICLES: f64 = 3.0;

/// Arm particles below which a verdict on the arm's distribution means little.
pub const MIN_ARM_PARTICLES: usize = 30;

/// Roache's safety factor on the Richardson error estimate of three runs.
const GCI_SAFETY: f64 = 1.25;

/// Largest observed order searched for.
const MAX_ORDER: f64 = 20.0;

/// The measured quantities of one snapshot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measures {
    pub particles: usize,
    pub time_s: f64,
    pub total_mass_kg: f64,
    /// The median particle mass (kg).
    pub particle_mass_kg: f64,
    /// |total angular momentum| about the centre of mass (kg m²/s).
    pub total_angular_momentum_kg_m2_s: f64,
    pub remnant_mass_kg: f64,
    pub remnant_radius_m: f64,
    pub orbiting_mass_kg: f64,
    pub escaping_mass_kg: f64,
    pub disc_mass_kg: f64,
    pub disc_angular_momentum_kg_m2_s: f64,
    pub impactor_remnant_mass_kg: f64,
    /// Particles of the impactor remnant (the second most massive self-bound clump).
    pub impactor_remnant_particles: usize,
    /// The impactor remnant's mass fraction from the target (body 0), 0 without a remnant.
    pub impactor_remnant_target_fraction: f64,
    /// Particles of the largest remnant.
    pub remnant_particles: usize,
    /// Particles of the disc.
    pub disc_particles: usize,
    pub arm_particles: usize,
    /// Median and interquartile range of the arm's density (kg/m³), 0 without an arm.
    pub arm_density_median_kg_m3: f64,
    pub arm_density_iqr_kg_m3: f64,
    /// The arm's 90th-percentile density (kg/m³): how dense its densest part is.
    pub arm_density_p90_kg_m3: f64,
    /// The mass fraction of the arm's Tillotson particles in region IV, u ≥ u_s' (the disc's
    /// vapour fraction, `disc::vapour_fractions`), 0 without.
    pub arm_region_iv_fraction: f64,
    /// Median and interquartile range of the arm's specific energy (J/kg).
    pub arm_energy_median_j_kg: f64,
    pub arm_energy_iqr_j_kg: f64,
    /// The arm's (ρ, u) points, for the phase panel.
    #[serde(skip)]
    pub arm_points: Vec<(f64, f64)>,
    /// The arm's material (the most common one), if there is an arm.
    #[serde(skip)]
    pub arm_material: Option<i32>,
}

/// The quantiles `fractions` of `v` (0 for an empty `v`).
fn quantiles<const K: usize>(mut v: Vec<f64>, fractions: [f64; K]) -> [f64; K] {
    if v.is_empty() {
        return [0.0; K];
    }
    v.sort_by(f64::total_cmp);
    fractions.map(|f| v[((v.len() - 1) as f64 * f).round() as usize])
}

/// The mass fraction of `members` for which `is`, 0 for none.
fn mass_fraction(
    p: &crate::snapshot::Particles,
    members: &[usize],
    is: impl Fn(usize) -> bool,
) -> f64 {
    let total: f64 = members.iter().map(|&i| p.masses_kg[i]).sum();
    let part: f64 = members
        .iter()
        .filter(|&&i| is(i))
        .map(|&i| p.masses_kg[i])
        .sum();
    if total > 0.0 {
        part / total
    } else {
        0.0
    }
}

/// |Σ m (x − x_c) × (v − v_c)| about the centre of mass (kg m²/s).
fn total_angular_momentum(p: &crate::snapshot::Particles) -> f64 {
    let all: Vec<usize> = (0..p.len()).collect();
    let (_, c, w) = crate::bound::centre_of_mass(p, &all);
    let mut l = [0.0; 3];
    for i in 0..p.len() {
        let (x, v) = (p.positions_m[i], p.velocities_m_s[i]);
        let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
        let u = [v[0] - w[0], v[1] - w[1], v[2] - w[2]];
        let m = p.masses_kg[i];
        l[0] += m * (d[1] * u[2] - d[2] * u[1]);
        l[1] += m * (d[2] * u[0] - d[0] * u[2]);
        l[2] += m * (d[0] * u[1] - d[1] * u[0]);
    }
    (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt()
}

/// Measures one snapshot.
pub fn measure(snap: &Snapshot, opts: &BoundOptions) -> Measures {
    let p = &snap.particles;
    let b = bound::analyse(p, opts);
    let d = disc::analyse(
        p,
        &b,
        &snap.materials,
        &DiscOptions {
            bins: 1,
            origin: opts.origin.clone(),
            ..DiscOptions::default()
        },
    );
    let mut masses = p.masses_kg.clone();
    masses.sort_by(f64::total_cmp);
    let r = regions::find(p, opts.linking);
    let arm: Vec<usize> = r.as_ref().map(|r| r.arm.clone()).unwrap_or_default();
    let [rho_q1, rho_med, rho_q3, rho_p90] = quantiles(
        arm.iter().map(|&i| p.densities_kg_m3[i]).collect(),
        [0.25, 0.5, 0.75, 0.9],
    );
    let [u_q1, u_med, u_q3] = quantiles(
        arm.iter().map(|&i| p.internal_energies_j_kg[i]).collect(),
        [0.25, 0.5, 0.75],
    );
    // The disc's vapour fraction, of the arm: its Tillotson mass at u ≥ u_s'.
    let arm_region_iv_fraction =
        disc::vapour_fractions(p, &arm, &snap.materials).map_or(0.0, |(full, _)| full);
    let impactor_remnant = r.as_ref().and_then(|r| r.remnant.as_ref());
    let impactor_remnant_target_fraction = impactor_remnant.map_or(0.0, |c| {
        mass_fraction(p, &c.members, |i| opts.origin.body(p.ids[i]) == 0)
    });
    let mut mats: Vec<i32> = arm.iter().map(|&i| p.material_ids[i]).collect();
    mats.sort_unstable();
    let arm_material = mats
        .chunk_by(|a, b| a == b)
        .max_by_key(|c| c.len())
        .map(|c| c[0]);
    Measures {
        particles: p.len(),
        time_s: snap.time_s,
        total_mass_kg: p.masses_kg.iter().sum(),
        particle_mass_kg: masses.get(masses.len() / 2).copied().unwrap_or(0.0),
        total_angular_momentum_kg_m2_s: total_angular_momentum(p),
        remnant_mass_kg: b.largest.mass_kg,
        remnant_radius_m: b.largest.radius_m,
        orbiting_mass_kg: b.totals.orbiting_kg,
        escaping_mass_kg: b.totals.escaping_kg,
        disc_mass_kg: d.disc_mass_kg,
        disc_angular_momentum_kg_m2_s: d.disc_angular_momentum_kg_m2_s,
        impactor_remnant_mass_kg: impactor_remnant.map_or(0.0, |c| c.mass_kg),
        impactor_remnant_particles: impactor_remnant.map_or(0, |c| c.members.len()),
        impactor_remnant_target_fraction,
        remnant_particles: b
            .fates
            .iter()
            .filter(|f| **f == bound::Fate::Remnant)
            .count(),
        disc_particles: d.members.len(),
        arm_particles: arm.len(),
        arm_density_median_kg_m3: rho_med,
        arm_density_iqr_kg_m3: rho_q3 - rho_q1,
        arm_density_p90_kg_m3: rho_p90,
        arm_region_iv_fraction,
        arm_energy_median_j_kg: u_med,
        arm_energy_iqr_j_kg: u_q3 - u_q1,
        arm_points: arm
            .iter()
            .filter(|&&i| arm_material == Some(p.material_ids[i]))
            .map(|&i| (p.densities_kg_m3[i], p.internal_energies_j_kg[i]))
            .collect(),
        arm_material,
    }
}

/// What the runs say of one quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Within the tolerance (of the Richardson estimate with three runs or more, else of the
    /// two finest runs' relative difference).
    Converged,
    NotConverged,
    /// The difference of the two finest runs is at or below what the coarser can resolve.
    AtResolutionLimit,
    /// Too few particles carry the quantity (the arm's distribution) for a verdict.
    TooFewParticles,
}

impl Verdict {
    /// The verdict as the report writes it.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Converged => "converged",
            Verdict::NotConverged => "**not converged**",
            Verdict::AtResolutionLimit => "at the resolution limit",
            Verdict::TooFewParticles => "too few particles",
        }
    }
}

/// The observed order of convergence and the extrapolated value, from three runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Richardson {
    /// Observed order p of Q(h) = Q∞ + c h^p, h ∝ N^(−1/3).
    pub order: f64,
    /// Q∞.
    pub extrapolated: f64,
    /// Error estimate of Q∞: 1.25 |Q_3 − Q_2| / (r^p − 1).
    pub error: f64,
}

/// One quantity across resolutions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Judgement {
    pub quantity: &'static str,
    pub unit: &'static str,
    /// What the resolution floor is.
    pub floor_basis: &'static str,
    /// Values, coarsest run first.
    pub values: Vec<f64>,
    /// |Q_fine − Q_coarse| / |Q_fine| of the two finest runs (`None` when Q_fine = 0 and
    /// they differ).
    pub relative_difference: Option<f64>,
    /// |Q_fine − Q_coarse| of the two finest runs (in `unit`).
    pub difference: f64,
    /// What the coarser of the two finest runs can resolve (in `unit`).
    pub resolution_floor: f64,
    /// From the three finest runs, where an order is measurable.
    pub richardson: Option<Richardson>,
    /// Why no order was measured, where none was.
    pub no_order: Option<&'static str>,
    pub verdict: Verdict,
    /// `verdict == Converged`.
    pub converged: bool,
}

/// All quantities at one matched time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeReport {
    pub time_s: f64,
    /// Each run's snapshot time matched to `time_s` (s), coarsest first.
    pub snapshot_times_s: Vec<f64>,
    pub runs: Vec<Measures>,
    pub verdicts: Vec<Judgement>,
}

/// The observed order p and Q∞ from three runs of particle numbers `n` (increasing) and
/// values `q`; `Err` says why there is none.
pub fn richardson(n: [f64; 3], q: [f64; 3]) -> Result<Richardson, &'static str> {
    let (e21, e32) = (q[1] - q[0], q[2] - q[1]);
    if e32 == 0.0 || e21 == 0.0 {
        return Err("no change between two of the three finest runs");
    }
    if e21.signum() != e32.signum() {
        return Err("the differences change sign (oscillating)");
    }
    // h ∝ N^(−1/3): r21 = h1/h2, r32 = h2/h3.
    let (r21, r32) = ((n[1] / n[0]).cbrt(), (n[2] / n[1]).cbrt());
    if !(r21 > 1.0 && r32 > 1.0) {
        return Err("the particle numbers do not increase");
    }
    // e21/e32 = r32^p (r21^p − 1)/(r32^p − 1), increasing in p from ln r21 / ln r32.
    let ratio = |p: f64| r32.powf(p) * (r21.powf(p) - 1.0) / (r32.powf(p) - 1.0);
    let want = e21 / e32;
    if want <= r21.ln() / r32.ln() || want >= ratio(MAX_ORDER) {
        return Err("the differences do not shrink as a power of the resolution");
    }
    let (mut lo, mut hi) = (1e-9, MAX_ORDER);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) < want {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let order = 0.5 * (lo + hi);
    let step = e32 / (r32.powf(order) - 1.0);
    Ok(Richardson {
        order,
        extrapolated: q[2] + step,
        error: GCI_SAFETY * step.abs(),
    })
}

/// Judges `values` (coarsest first) of runs of `particles`, with `floor` what the coarser of
/// the two finest runs can resolve and `enough` whether enough particles carry the quantity.
pub fn judge(
    values: &[f64],
    particles: &[usize],
    floor: f64,
    enough: bool,
    tolerance: f64,
) -> (Option<f64>, f64, Result<Richardson, &'static str>, Verdict) {
    let k = values.len();
    let (coarse, fine) = (values[k - 2], values[k - 1]);
    let difference = (fine - coarse).abs();
    let relative = if difference == 0.0 {
        Some(0.0)
    } else if fine != 0.0 {
        Some(difference / fine.abs())
    } else {
        None
    };
    let rich = if k >= 3 {
        let n = [k - 3, k - 2, k - 1].map(|i| particles[i] as f64);
        richardson(n, [values[k - 3], coarse, fine])
    } else {
        Err("two runs: no order can be measured")
    };
    let verdict = if !enough {
        Verdict::TooFewParticles
    } else if difference <= floor {
        Verdict::AtResolutionLimit
    } else {
        let within = match &rich {
            Ok(r) => r.error <= tolerance * r.extrapolated.abs(),
            Err(_) => relative.is_some_and(|d| d <= tolerance),
        };
        if within {
            Verdict::Converged
        } else {
            Verdict::NotConverged
        }
    };
    (relative, difference, rich, verdict)
}

/// What sets a quantity's resolution floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Floor {
    /// A few particle masses.
    Mass,
    /// A few particles' share of the disc's angular momentum.
    DiscAngularMomentum,
    /// One particle spacing in the remnant.
    Spacing,
    /// The sampling error of the arm's density median.
    ArmDensity,
    /// The sampling error of the arm's energy median or IQR.
    ArmEnergy,
    /// The sampling error of the impactor remnant's target fraction.
    RemnantFraction,
    /// The sampling error of the arm's region-IV fraction.
    ArmFraction,
}

impl Floor {
    fn basis(self) -> &'static str {
        match self {
            Floor::Mass => "3 particle masses of the coarser run",
            Floor::DiscAngularMomentum => "3 disc particles' share of the coarser run's disc L",
            Floor::Spacing => "one particle spacing in the coarser run's remnant",
            Floor::ArmDensity | Floor::ArmEnergy => "IQR/√n of the coarser run's arm",
            Floor::RemnantFraction => "√(f(1 − f)/n) of the coarser run's impactor remnant",
            Floor::ArmFraction => "√(f(1 − f)/n) of the coarser run's arm",
        }
    }

    /// The floor in run `m` (the coarser of the two finest).
    fn of(self, m: &Measures) -> f64 {
        match self {
            Floor::Mass => RESOLUTION_PARTICLES * m.particle_mass_kg,
            Floor::DiscAngularMomentum if m.disc_mass_kg > 0.0 => {
                RESOLUTION_PARTICLES * m.particle_mass_kg * m.disc_angular_momentum_kg_m2_s
                    / m.disc_mass_kg
            }
            Floor::DiscAngularMomentum => 0.0,
            Floor::Spacing if m.remnant_particles > 0 => {
                m.remnant_radius_m
                    * (4.0 / 3.0 * std::f64::consts::PI / m.remnant_particles as f64).cbrt()
            }
            Floor::Spacing => 0.0,
            Floor::ArmDensity => m.arm_density_iqr_kg_m3 / (m.arm_particles.max(1) as f64).sqrt(),
            Floor::ArmEnergy => m.arm_energy_iqr_j_kg / (m.arm_particles.max(1) as f64).sqrt(),
            Floor::RemnantFraction => sampling_error(
                m.impactor_remnant_target_fraction,
                m.impactor_remnant_particles,
            ),
            Floor::ArmFraction => sampling_error(m.arm_region_iv_fraction, m.arm_particles),
        }
    }
}

/// The binomial sampling error √(f(1 − f)/n) of a fraction `f` of `n` particles, floored at
/// one particle's share (a fraction of 0 or 1 is not known better than that).
fn sampling_error(f: f64, n: usize) -> f64 {
    let n = n.max(1) as f64;
    (f * (1.0 - f) / n).sqrt().max(1.0 / n)
}

/// Quantities judged: name, unit, floor, value.
type Getter = fn(&Measures) -> f64;
const QUANTITIES: [(&str, &str, Floor, Getter); 13] = [
    ("remnant mass", "kg", Floor::Mass, |m| m.remnant_mass_kg),
    ("remnant radius", "m", Floor::Spacing, |m| {
        m.remnant_radius_m
    }),
    ("orbiting mass", "kg", Floor::Mass, |m| m.orbiting_mass_kg),
    ("escaping mass", "kg", Floor::Mass, |m| m.escaping_mass_kg),
    (
        "disc mass (periapsis outside the planet)",
        "kg",
        Floor::Mass,
        |m| m.disc_mass_kg,
    ),
    (
        "disc angular momentum",
        "kg m^2/s",
        Floor::DiscAngularMomentum,
        |m| m.disc_angular_momentum_kg_m2_s,
    ),
    ("impactor remnant mass", "kg", Floor::Mass, |m| {
        m.impactor_remnant_mass_kg
    }),
    (
        "impactor remnant target fraction",
        "1",
        Floor::RemnantFraction,
        |m| m.impactor_remnant_target_fraction,
    ),
    ("arm density median", "kg/m^3", Floor::ArmDensity, |m| {
        m.arm_density_median_kg_m3
    }),
    ("arm energy median", "J/kg", Floor::ArmEnergy, |m| {
        m.arm_energy_median_j_kg
    }),
    ("arm energy IQR", "J/kg", Floor::ArmEnergy, |m| {
        m.arm_energy_iqr_j_kg
    }),
    (
        "arm density 90th percentile",
        "kg/m^3",
        Floor::ArmDensity,
        |m| m.arm_density_p90_kg_m3,
    ),
    ("arm region-IV fraction", "1", Floor::ArmFraction, |m| {
        m.arm_region_iv_fraction
    }),
];

fn verdicts(runs: &[Measures], tolerance: f64) -> Vec<Judgement> {
    let coarser = &runs[runs.len() - 2];
    let particles: Vec<usize> = runs.iter().map(|m| m.particles).collect();
    QUANTITIES
        .iter()
        .map(|&(quantity, unit, floor, get)| {
            // + 0.0 turns the −0.0 of an empty sum into 0.
            let values: Vec<f64> = runs.iter().map(|m| get(m) + 0.0).collect();
            let resolution_floor = floor.of(coarser);
            let enough = !matches!(
                floor,
                Floor::ArmDensity | Floor::ArmEnergy | Floor::ArmFraction
            ) || runs[runs.len() - 2..]
                .iter()
                .all(|m| m.arm_particles >= MIN_ARM_PARTICLES);
            let (relative_difference, difference, rich, verdict) =
                judge(&values, &particles, resolution_floor, enough, tolerance);
            Judgement {
                quantity,
                unit,
                floor_basis: floor.basis(),
                values,
                relative_difference,
                difference,
                resolution_floor,
                richardson: rich.ok(),
                no_order: rich.err(),
                verdict,
                converged: verdict == Verdict::Converged,
            }
        })
        .collect()
}

/// Compares `runs` (directories of one scene at different resolutions, at least two) at the
/// times they all have; runs are ordered by particle number. Fewer than two runs compare at
/// no time.
pub fn compare(
    runs: &[PathBuf],
    opts: &BoundOptions,
    tolerance: f64,
) -> Result<Vec<TimeReport>, SnapshotError> {
    if runs.len() < 2 {
        return Ok(Vec::new());
    }
    let listed: Vec<Vec<(PathBuf, f64)>> = runs
        .iter()
        .map(|r| RunDir::new(r).snapshots_by_time())
        .collect::<Result<_, _>>()?;
    let same = |a: f64, b: f64| (a - b).abs() <= TIME_MATCH * a.abs().max(b.abs()).max(1.0);
    let times: Vec<f64> = listed[0]
        .iter()
        .map(|s| s.1)
        .filter(|&t| listed.iter().all(|l| l.iter().any(|s| same(s.1, t))))
        .collect();
    let mut reports = Vec::new();
    for t in times {
        let mut measures: Vec<(Measures, f64)> = listed
            .iter()
            .map(|l| {
                let (path, at) = l.iter().find(|s| same(s.1, t)).expect("matched above");
                Snapshot::read(path).map(|s| (measure(&s, opts), *at))
            })
            .collect::<Result<_, _>>()?;
        measures.sort_by_key(|m| m.0.particles);
        let (runs, snapshot_times_s): (Vec<Measures>, Vec<f64>) = measures.into_iter().unzip();
        let verdicts = verdicts(&runs, tolerance);
        reports.push(TimeReport {
            time_s: t,
            snapshot_times_s,
            runs,
            verdicts,
        });
    }
    Ok(reports)
}

fn number(x: f64) -> String {
    format!("{x:.4e}")
}

/// The Markdown report; `figures` are (caption, file name) pairs to embed.
pub fn markdown(reports: &[TimeReport], tolerance: f64, figures: &[(String, String)]) -> String {
    let mut s = String::from("# Resolution convergence\n\n");
    s.push_str(&format!(
        "Runs are matched by simulated time: a row's time is one every run has a snapshot for, \
         the snapshots' times agreeing to {TIME_MATCH:e} relative. Columns:\n\n\
         - **N = …**: the quantity in each run (its unit in the unit column), coarsest first;\n\
         - **relative difference, finest two**: |Q_fine − Q_coarse| / |Q_fine| of the two finest \
         runs, each quantity relative to its own value (— where Q_fine = 0 and they differ);\n\
         - **resolution floor**: what the coarser of the two finest runs can resolve, in the \
         quantity's unit ({RESOLUTION_PARTICLES} particle masses for masses; the basis of each \
         row is in the JSON); a difference at or below it is *at the resolution limit*, which \
         claims no convergence;\n\
         - **observed order p** and **extrapolated Q∞ ± error**: Richardson extrapolation from \
         the three finest runs with h ∝ N^(−1/3), error 1.25 |Q_3 − Q_2|/(r^p − 1); with two runs \
         no order can be measured;\n\
         - **verdict**: converged when the extrapolation's error (with three runs or more and a \
         measured order) or else the relative difference of the two finest runs is at most \
         {tolerance}; *too few particles* when fewer than {MIN_ARM_PARTICLES} particles make the \
         arm in either of the two finest runs.\n\n\
         The largest remnant is the bound mass about the most massive friends-of-friends clump \
         (`gi analyze bound`); the disc is its bound material below ρ0 (the paper's \
         definition); the impactor remnant is the second most massive self-bound clump; the arm \
         is the material of neither clump lying between them (`gi phase-plot --region arm`). \
         The impactor remnant's target fraction is the share of its mass that came from the \
         target (body 0); the arm's region-IV fraction is the share of its Tillotson mass at \
         u ≥ u_s' (vapour, the paper's Fig. 10).\n\n"
    ));
    for r in reports {
        s.push_str(&format!(
            "## t = {:.1} s ({:.2} h)\n\nSnapshot times matched: {}.\n\n",
            r.time_s,
            r.time_s / 3600.0,
            r.snapshot_times_s
                .iter()
                .zip(&r.runs)
                .map(|(t, m)| format!("N = {} at {t:.3} s", m.particles))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        s.push_str("Particles identified in each run:\n\n| run | remnant | disc | impactor remnant | arm |\n|---|---|---|---|---|\n");
        for m in &r.runs {
            s.push_str(&format!(
                "| N = {} | {} | {} | {} | {} |\n",
                m.particles,
                m.remnant_particles,
                m.disc_particles,
                m.impactor_remnant_particles,
                m.arm_particles
            ));
        }
        s.push_str("\n| quantity | unit |");
        for m in &r.runs {
            s.push_str(&format!(" N = {} |", m.particles));
        }
        s.push_str(" relative difference, finest two | resolution floor | observed order p | extrapolated Q∞ ± error | verdict |\n|---|---|");
        s.push_str(&"---|".repeat(r.runs.len() + 5));
        s.push('\n');
        for v in &r.verdicts {
            s.push_str(&format!("| {} | {} |", v.quantity, v.unit));
            for x in &v.values {
                s.push_str(&format!(" {} |", number(*x)));
            }
            let relative = v
                .relative_difference
                .map_or("—".into(), |d| format!("{d:.2e}"));
            let (order, extrapolated) = match (&v.richardson, v.no_order) {
                (Some(e), _) => (
                    format!("{:.2}", e.order),
                    format!("{} ± {:.2e}", number(e.extrapolated), e.error),
                ),
                (None, why) => (why.unwrap_or("—").to_string(), "—".into()),
            };
            s.push_str(&format!(
                " {relative} | {:.2e} | {order} | {extrapolated} | {} |\n",
                v.resolution_floor,
                v.verdict.label()
            ));
        }
        s.push('\n');
    }
    for (caption, file) in figures {
        s.push_str(&format!("![{caption}]({file})\n\n"));
    }
    s
}

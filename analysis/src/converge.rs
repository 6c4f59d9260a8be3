//! Resolution convergence: the same scene run at several particle numbers, compared at the
//! simulated times every run has a snapshot for. Per run and time: bound (remnant), orbiting
//! and escaping masses, the disc's mass and angular momentum (paper's definition), the
//! remnant's radius, the impactor remnant's mass, and the arm's density and energy
//! distribution (median and interquartile range). Per quantity: the relative difference
//! between successive resolutions, and a verdict: converged when the difference between the
//! two finest runs is within the tolerance, relative to the finest run's total mass for
//! masses, its total angular momentum for the disc's, and the finest value otherwise (so
//! that a quantity near zero is judged on a meaningful scale).

use crate::bound::{self, BoundOptions};
use crate::disc::{self, DiscDefinition};
use crate::regions;
use crate::snapshot::{Snapshot, SnapshotError};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Snapshot times closer than this relative difference are the same time.
const TIME_MATCH: f64 = 1e-6;

/// The measured quantities of one snapshot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measures {
    pub particles: usize,
    pub time_s: f64,
    pub total_mass_kg: f64,
    /// |total angular momentum| about the centre of mass (kg m²/s).
    pub total_angular_momentum_kg_m2_s: f64,
    pub remnant_mass_kg: f64,
    pub remnant_radius_m: f64,
    pub orbiting_mass_kg: f64,
    pub escaping_mass_kg: f64,
    pub disc_mass_kg: f64,
    pub disc_angular_momentum_kg_m2_s: f64,
    pub impactor_remnant_mass_kg: f64,
    pub arm_particles: usize,
    /// Median and interquartile range of the arm's density (kg/m³), 0 without an arm.
    pub arm_density_median_kg_m3: f64,
    pub arm_density_iqr_kg_m3: f64,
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

/// (median, interquartile range) of `v`.
fn median_iqr(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    (q(0.5), q(0.75) - q(0.25))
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
    let d = disc::analyse(p, &b, &snap.materials, DiscDefinition::Density, 1);
    let r = regions::find(p, opts.linking);
    let arm: Vec<usize> = r.as_ref().map(|r| r.arm.clone()).unwrap_or_default();
    let (rho_med, rho_iqr) = median_iqr(arm.iter().map(|&i| p.densities_kg_m3[i]).collect());
    let (u_med, u_iqr) = median_iqr(arm.iter().map(|&i| p.internal_energies_j_kg[i]).collect());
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
        total_angular_momentum_kg_m2_s: total_angular_momentum(p),
        remnant_mass_kg: b.remnant_mass_kg,
        remnant_radius_m: b.remnant_radius_m,
        orbiting_mass_kg: b.totals.orbiting_kg,
        escaping_mass_kg: b.totals.escaping_kg,
        disc_mass_kg: d.disc_mass_kg,
        disc_angular_momentum_kg_m2_s: d.disc_angular_momentum_kg_m2_s,
        impactor_remnant_mass_kg: r
            .as_ref()
            .and_then(|r| r.remnant.as_ref())
            .map_or(0.0, |c| c.mass_kg),
        arm_particles: arm.len(),
        arm_density_median_kg_m3: rho_med,
        arm_density_iqr_kg_m3: rho_iqr,
        arm_energy_median_j_kg: u_med,
        arm_energy_iqr_j_kg: u_iqr,
        arm_points: arm
            .iter()
            .filter(|&&i| arm_material == Some(p.material_ids[i]))
            .map(|&i| (p.densities_kg_m3[i], p.internal_energies_j_kg[i]))
            .collect(),
        arm_material,
    }
}

/// One quantity across resolutions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    pub quantity: &'static str,
    pub unit: &'static str,
    /// Values, coarsest run first.
    pub values: Vec<f64>,
    /// Relative differences between successive runs (n − 1 of them).
    pub differences: Vec<f64>,
    pub converged: bool,
}

/// All quantities at one matched time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeReport {
    pub time_s: f64,
    pub runs: Vec<Measures>,
    pub verdicts: Vec<Verdict>,
}

/// What a quantity's differences are relative to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scale {
    /// The finest run's total mass.
    TotalMass,
    /// The finest run's total angular momentum.
    TotalAngularMomentum,
    /// The quantity's own value in the finest run.
    Own,
}

/// Quantities judged: name, unit, scale of their differences, value.
type Getter = fn(&Measures) -> f64;
const QUANTITIES: [(&str, &str, Scale, Getter); 10] = [
    ("remnant mass", "kg", Scale::TotalMass, |m| {
        m.remnant_mass_kg
    }),
    ("remnant radius", "m", Scale::Own, |m| m.remnant_radius_m),
    ("orbiting mass", "kg", Scale::TotalMass, |m| {
        m.orbiting_mass_kg
    }),
    ("escaping mass", "kg", Scale::TotalMass, |m| {
        m.escaping_mass_kg
    }),
    ("disc mass (rho < rho0)", "kg", Scale::TotalMass, |m| {
        m.disc_mass_kg
    }),
    (
        "disc angular momentum",
        "kg m^2/s",
        Scale::TotalAngularMomentum,
        |m| m.disc_angular_momentum_kg_m2_s,
    ),
    ("impactor remnant mass", "kg", Scale::TotalMass, |m| {
        m.impactor_remnant_mass_kg
    }),
    ("arm density median", "kg/m^3", Scale::Own, |m| {
        m.arm_density_median_kg_m3
    }),
    ("arm energy median", "J/kg", Scale::Own, |m| {
        m.arm_energy_median_j_kg
    }),
    ("arm energy IQR", "J/kg", Scale::Own, |m| {
        m.arm_energy_iqr_j_kg
    }),
];

fn verdicts(runs: &[Measures], tolerance: f64) -> Vec<Verdict> {
    let finest = runs.last().expect("at least two runs");
    QUANTITIES
        .iter()
        .map(|&(quantity, unit, scale, get)| {
            // + 0.0 turns the −0.0 of an empty sum into 0.
            let values: Vec<f64> = runs.iter().map(|m| get(m) + 0.0).collect();
            let scale = match scale {
                Scale::TotalMass => finest.total_mass_kg,
                Scale::TotalAngularMomentum => finest.total_angular_momentum_kg_m2_s,
                Scale::Own => get(finest).abs(),
            };
            let differences: Vec<f64> = values
                .windows(2)
                .map(|w| {
                    if scale > 0.0 {
                        (w[1] - w[0]).abs() / scale
                    } else {
                        0.0
                    }
                })
                .collect();
            Verdict {
                quantity,
                unit,
                converged: differences.last().is_some_and(|&d| d <= tolerance),
                values,
                differences,
            }
        })
        .collect()
}

/// The snapshots (path, time s) of a run directory, in time order.
pub fn run_snapshots(dir: &Path) -> Result<Vec<(PathBuf, f64)>, SnapshotError> {
    let io = |e: std::io::Error| SnapshotError::Io {
        path: dir.to_path_buf(),
        message: e.to_string(),
    };
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with("snap_") && name.ends_with(".h5") {
            let t = crate::snapshot::read_time(&path)?;
            out.push((path, t));
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    Ok(out)
}

/// Compares `runs` (directories of one scene at different resolutions) at the times they all
/// have; runs are ordered by particle number.
pub fn compare(
    runs: &[PathBuf],
    opts: &BoundOptions,
    tolerance: f64,
) -> Result<Vec<TimeReport>, SnapshotError> {
    let listed: Vec<Vec<(PathBuf, f64)>> = runs
        .iter()
        .map(|r| run_snapshots(r))
        .collect::<Result<_, _>>()?;
    let same = |a: f64, b: f64| (a - b).abs() <= TIME_MATCH * a.abs().max(b.abs()).max(1.0);
    let times: Vec<f64> = listed[0]
        .iter()
        .map(|s| s.1)
        .filter(|&t| listed.iter().all(|l| l.iter().any(|s| same(s.1, t))))
        .collect();
    let mut reports = Vec::new();
    for t in times {
        let mut measures: Vec<Measures> = listed
            .iter()
            .map(|l| {
                let path = &l.iter().find(|s| same(s.1, t)).expect("matched above").0;
                Snapshot::read(path).map(|s| measure(&s, opts))
            })
            .collect::<Result<_, _>>()?;
        measures.sort_by_key(|m| m.particles);
        let verdicts = verdicts(&measures, tolerance);
        reports.push(TimeReport {
            time_s: t,
            runs: measures,
            verdicts,
        });
    }
    Ok(reports)
}

/// The Markdown report; `figures` are (caption, file name) pairs to embed.
pub fn markdown(reports: &[TimeReport], tolerance: f64, figures: &[(String, String)]) -> String {
    let mut s = String::from("# Resolution convergence\n\n");
    s.push_str(&format!(
        "Converged: the relative difference between the two finest runs is at most {tolerance} \
         (masses relative to the total mass, the disc's angular momentum to the total angular \
         momentum, other quantities to the finest value).\n\n"
    ));
    for r in reports {
        s.push_str(&format!(
            "## t = {:.1} s ({:.2} h)\n\n| quantity | unit |",
            r.time_s,
            r.time_s / 3600.0
        ));
        for m in &r.runs {
            s.push_str(&format!(" N = {} |", m.particles));
        }
        for k in 1..r.runs.len() {
            s.push_str(&format!(" Δ{k} |"));
        }
        s.push_str(" verdict |\n|---|---|");
        s.push_str(&"---|".repeat(2 * r.runs.len()));
        s.push('\n');
        for v in &r.verdicts {
            s.push_str(&format!("| {} | {} |", v.quantity, v.unit));
            for x in &v.values {
                s.push_str(&format!(" {x:.4e} |"));
            }
            for d in &v.differences {
                s.push_str(&format!(" {d:.2e} |"));
            }
            s.push_str(if v.converged {
                " converged |\n"
            } else {
                " **not converged** |\n"
            });
        }
        s.push('\n');
    }
    for (caption, file) in figures {
        s.push_str(&format!("![{caption}]({file})\n\n"));
    }
    s
}

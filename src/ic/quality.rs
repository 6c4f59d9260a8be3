//! How quiet a particle realisation is: its SPH density against the profile it was drawn
//! from (`gi ic-quality`, the paper's Fig. 4).
//!
//! Definitions (so numbers from different generators compare):
//! - ratio δ_i = ρ_SPH,i / ρ_model(r_i) − 1, ρ_model from the snapshot's `/Profile` in the
//!   particle's own layer;
//! - interior: particles whose kernel support lies inside the planet, r_i + H_i < R;
//! - outermost shell: particles with r_i > r_max − s/2, s = (m/ρ_model)^(1/3) the local
//!   spacing at the outermost particle;
//! - shells: particles sharing one radius (to 1e-9 relative) when the generator made shells,
//!   otherwise radial bins one spacing wide; for a snapshot of a run, the shells of its
//!   initial conditions followed by particle ID (`shells_of`); radial scatter = standard
//!   deviation of the interior shells' mean δ (shell-to-shell oscillation), angular scatter =
//!   mass-weighted mean of the standard deviation of δ within each interior shell.

use crate::engine::forces_at_rest;
use crate::kernel::Kernel;
use crate::physics::Physics;
use crate::sph::gather_density;
use crate::sph::surface::SurfaceEstimator;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::Snapshot;
use serde::Serialize;

/// Statistics of δ over a set of particles.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Stats {
    pub particles: usize,
    pub mean: f64,
    /// Standard deviation about the mean.
    pub std: f64,
    /// Root mean square (includes the mean offset).
    pub rms: f64,
    /// Largest |δ|.
    pub max_abs: f64,
}

/// δ over one shell (or radial bin).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ShellStats {
    /// Mean radius of the shell's particles (m).
    pub r_m: f64,
    /// Whether every particle of the shell is interior (counted in the scatters).
    pub interior: bool,
    /// The material of its first particle (a BALLIC shell holds one).
    pub material_id: i32,
    pub delta: Stats,
}

/// One density estimator's figures.
#[derive(Debug, Clone, Serialize)]
pub struct EstimatorQuality {
    pub interior: Stats,
    pub outer_shell: Stats,
    pub radial_scatter: f64,
    pub angular_scatter: f64,
    /// Every shell, innermost first.
    pub shells: Vec<ShellStats>,
    /// The shells on either side of each layer interface, innermost first: (inner, outer).
    pub boundary_shells: Vec<(ShellStats, ShellStats)>,
    /// Fraction of outer-shell mass with ρ_SPH < ρ_model.
    pub outer_mass_below_model: f64,
    /// Fraction of outer-shell mass with ρ_SPH < ρ0 of its material.
    pub outer_mass_below_rho0: f64,
}

/// The report of `gi ic-quality`.
#[derive(Debug, Clone, Serialize)]
pub struct QualityReport {
    pub particles: usize,
    pub kernel: Kernel,
    pub neighbours: usize,
    pub plain: EstimatorQuality,
    /// With the paper's free-surface correction (eqs. 3–6).
    pub paper_corrected: EstimatorQuality,
    /// With gi's linear free-surface estimator (`sph::surface`).
    pub linear_corrected: EstimatorQuality,
    /// The densities the file carries: the profile's own in `gi planet`'s initial
    /// conditions, the run's in a snapshot (an evolved-density run's, `sph::evolved`).
    pub stored: EstimatorQuality,
    /// Particles whose linear estimate fell back to the uniform one.
    pub linear_fallbacks: usize,
    /// (r in m, ρ_SPH plain, paper-corrected, linear-corrected; kg/m³) per particle, for
    /// the figure.
    #[serde(skip)]
    pub points: Vec<[f64; 4]>,
}

fn stats(values: impl Iterator<Item = f64> + Clone) -> Stats {
    let n = values.clone().count();
    if n == 0 {
        return Stats {
            particles: 0,
            mean: f64::NAN,
            std: f64::NAN,
            rms: f64::NAN,
            max_abs: f64::NAN,
        };
    }
    let mean = values.clone().sum::<f64>() / n as f64;
    let var = values.clone().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    let ms = values.clone().map(|v| v * v).sum::<f64>() / n as f64;
    Stats {
        particles: n,
        mean,
        std: var.sqrt(),
        rms: ms.sqrt(),
        max_abs: values.map(f64::abs).fold(0.0, f64::max),
    }
}

/// Groups particle indices into shells (see the module notes).
fn shells(radius: &[f64], spacing: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..radius.len()).collect();
    order.sort_by(|&a, &b| radius[a].total_cmp(&radius[b]));
    let mut exact: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        match exact.last_mut() {
            Some(g) if (radius[i] - radius[g[0]]).abs() <= 1e-9 * radius[i].max(1.0) => g.push(i),
            _ => exact.push(vec![i]),
        }
    }
    if exact.len() * 10 < radius.len() {
        return exact;
    }
    let mut bins: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        let b = (radius[i] / spacing) as usize;
        if bins.len() <= b {
            bins.resize(b + 1, Vec::new());
        }
        bins[b].push(i);
    }
    bins.retain(|b| !b.is_empty());
    bins
}

fn estimator_quality(
    delta: &[f64],
    rho: &[f64],
    snap: &Snapshot,
    interior: &[bool],
    outer: &[bool],
    groups: &[Vec<usize>],
) -> EstimatorQuality {
    let p = &snap.particles;
    let pick = |mask: &[bool]| {
        let idx: Vec<usize> = (0..delta.len()).filter(|&i| mask[i]).collect();
        stats(idx.into_iter().map(|i| delta[i]))
    };
    let radius = |i: usize| {
        let x = p.positions_m[i];
        (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
    };
    let shells: Vec<ShellStats> = groups
        .iter()
        .map(|g| ShellStats {
            r_m: g.iter().map(|&i| radius(i)).sum::<f64>() / g.len() as f64,
            interior: g.iter().all(|&i| interior[i]),
            material_id: p.material_ids[g[0]],
            delta: stats(g.iter().map(|&i| delta[i])),
        })
        .collect();
    let mut means = Vec::new();
    let (mut ang, mut ang_mass) = (0.0, 0.0);
    for (g, shell) in groups.iter().zip(&shells) {
        if !shell.interior {
            continue;
        }
        let s = shell.delta;
        means.push(s.mean);
        let m: f64 = g.iter().map(|&i| p.masses_kg[i]).sum();
        ang += s.std * m;
        ang_mass += m;
    }
    let radial_scatter = stats(means.iter().copied()).std;
    let outer_mass: f64 = (0..delta.len())
        .filter(|&i| outer[i])
        .map(|i| p.masses_kg[i])
        .sum();
    let frac = |cond: &dyn Fn(usize) -> bool| {
        (0..delta.len())
            .filter(|&i| outer[i] && cond(i))
            .map(|i| p.masses_kg[i])
            .sum::<f64>()
            / outer_mass
            + 0.0 // an empty sum is −0.0; report it as 0
    };
    let rho0 = |i: usize| {
        snap.materials
            .by_id(p.material_ids[i])
            .map(|m| m.rho0_kg_m3())
            .unwrap_or(f64::NAN)
    };
    EstimatorQuality {
        interior: pick(interior),
        outer_shell: pick(outer),
        radial_scatter,
        angular_scatter: if ang_mass > 0.0 {
            ang / ang_mass
        } else {
            f64::NAN
        },
        outer_mass_below_model: frac(&|i| delta[i] < 0.0),
        outer_mass_below_rho0: frac(&|i| rho[i] < rho0(i)),
        boundary_shells: shells
            .windows(2)
            .filter(|w| w[0].material_id != w[1].material_id)
            .map(|w| (w[0], w[1]))
            .collect(),
        shells,
    }
}

/// Each particle's distance from the origin (m).
pub(super) fn radii_of(positions_m: &[[f64; 3]]) -> Vec<f64> {
    positions_m
        .iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .collect()
}

/// The largest of the radii `radius` (m) and the first particle at it.
fn outermost(radius: &[f64]) -> (f64, usize) {
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    (r_max, radius.iter().position(|&r| r == r_max).unwrap_or(0))
}

/// The profile `snap` records.
fn stored_profile(snap: &Snapshot) -> Result<&RadialProfile, String> {
    snap.profile
        .as_ref()
        .ok_or_else(|| "the snapshot has no /Profile to compare with (made by `gi planet`?)".into())
}

/// The shells of `first` (see the module notes) as indices into `snap`, whose particles are
/// found by ID.
fn shells_by_id(first: &Snapshot, snap: &Snapshot) -> Result<Vec<Vec<usize>>, String> {
    let f = &first.particles;
    let index: std::collections::HashMap<u64, usize> = snap
        .particles
        .ids
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, i))
        .collect();
    let radius = radii_of(&f.positions_m);
    let (_, i_max) = outermost(&radius);
    let spacing = (f.masses_kg[i_max] / f.densities_kg_m3[i_max].max(f64::MIN_POSITIVE)).cbrt();
    shells(&radius, spacing)
        .into_iter()
        .map(|g| {
            g.into_iter()
                .map(|i| {
                    index.get(&f.ids[i]).copied().ok_or_else(|| {
                        format!(
                            "particle ID {} of the initial conditions is not in the snapshot",
                            f.ids[i]
                        )
                    })
                })
                .collect()
        })
        .collect()
}

/// Measures the particles of `snap` against its profile, by the shells of `shells_of` (its
/// initial conditions, particles followed by ID) when given.
pub fn measure(
    snap: &Snapshot,
    kernel: Kernel,
    neighbours: usize,
    shells_of: Option<&Snapshot>,
) -> Result<QualityReport, String> {
    let profile = stored_profile(snap)?;
    let p = &snap.particles;
    if p.len() <= neighbours {
        return Err(format!(
            "{} particles are too few for {neighbours} neighbours",
            p.len()
        ));
    }
    let estimate = |e| {
        gather_density(
            &p.positions_m,
            &p.masses_kg,
            Some(&p.material_ids),
            kernel,
            neighbours,
            Some(e),
        )
    };
    let (paper, linear) = (
        estimate(SurfaceEstimator::Paper),
        estimate(SurfaceEstimator::Linear),
    );
    let radius = radii_of(&p.positions_m);
    let model: Vec<f64> = (0..p.len())
        .map(|i| {
            profile
                .state_in_layer(radius[i], p.material_ids[i])
                .rho_kg_m3
        })
        .collect();
    let big_r = profile.radius_m();
    let (r_max, i_max) = outermost(&radius);
    let spacing = (p.masses_kg[i_max] / model[i_max]).cbrt();
    let interior: Vec<bool> = (0..p.len())
        .map(|i| radius[i] + paper.h_m[i] < big_r)
        .collect();
    let outer: Vec<bool> = radius.iter().map(|&r| r > r_max - 0.5 * spacing).collect();
    let groups = match shells_of {
        Some(first) => shells_by_id(first, snap)?,
        None => shells(&radius, spacing),
    };
    let delta =
        |rho: &[f64]| -> Vec<f64> { (0..p.len()).map(|i| rho[i] / model[i] - 1.0).collect() };
    let quality =
        |rho: &[f64]| estimator_quality(&delta(rho), rho, snap, &interior, &outer, &groups);
    Ok(QualityReport {
        particles: p.len(),
        kernel,
        neighbours,
        plain: quality(&paper.rho_kg_m3),
        paper_corrected: quality(&paper.rho_corrected_kg_m3),
        linear_corrected: quality(&linear.rho_corrected_kg_m3),
        stored: quality(&p.densities_kg_m3),
        linear_fallbacks: linear.surface_fallbacks,
        points: (0..p.len())
            .map(|i| {
                [
                    radius[i],
                    paper.rho_kg_m3[i],
                    paper.rho_corrected_kg_m3[i],
                    linear.rho_corrected_kg_m3[i],
                ]
            })
            .collect(),
    })
}

/// The net radial acceleration of each shell at t = 0 (`gi ic-quality --forces`): what a
/// planet that needs no relaxation must not have.
#[derive(Debug, Clone, Serialize)]
pub struct RadialForces {
    /// Particle-weighted RMS over the interior shells of ⟨a_r⟩/g, g = G m(r)/r² of the profile.
    pub interior_rms_per_g: f64,
    /// Particle-weighted mean over the interior shells of ⟨a_r⟩/g, signed: the force that
    /// drives the fundamental radial mode (negative: the planet contracts into it).
    pub interior_mean_per_g: f64,
    /// Largest |⟨a_r⟩/g| of an interior shell.
    pub interior_max_per_g: f64,
    /// Every shell, innermost first: (mean radius in m, ⟨a_r⟩/g, interior).
    pub shells: Vec<(f64, f64, bool)>,
}

/// Computes every particle's acceleration with the engine (tree gravity, hydro with the
/// paper's free-surface correction, `kernel` with `neighbours`) and averages its radial part
/// over each shell (grouped as in [`measure`]).
pub fn radial_forces(
    snap: &Snapshot,
    kernel: Kernel,
    neighbours: usize,
) -> Result<RadialForces, String> {
    let profile = stored_profile(snap)?;
    let physics = Physics {
        kernel,
        neighbours,
        ..Physics::default()
    };
    let sim = forces_at_rest(snap.particles.clone(), &snap.materials, physics)
        .map_err(|e| e.to_string())?;
    let p = &sim.particles;
    let radius = radii_of(&p.positions_m);
    let a_r: Vec<f64> = (0..p.len())
        .map(|i| {
            let (x, a) = (p.positions_m[i], sim.acc_m_s2[i]);
            (a[0] * x[0] + a[1] * x[1] + a[2] * x[2]) / radius[i].max(f64::MIN_POSITIVE)
        })
        .collect();
    let big_r = profile.radius_m();
    let (r_max, i_max) = outermost(&radius);
    let model = |r: f64| profile.state_in_layer(r, profile.material_at(r));
    let spacing = (p.masses_kg[i_max] / model(r_max).rho_kg_m3).cbrt();
    let groups = shells(&radius, spacing);
    let shells: Vec<(f64, f64, bool)> = groups
        .iter()
        .map(|g| {
            let n = g.len() as f64;
            let r = g.iter().map(|&i| radius[i]).sum::<f64>() / n;
            let gravity = super::model_gravity(profile, r);
            let a = g.iter().map(|&i| a_r[i]).sum::<f64>() / n;
            let interior = g
                .iter()
                .all(|&i| radius[i] + p.smoothing_lengths_m[i] < big_r);
            (r, a / gravity, interior)
        })
        .collect();
    let (mut s1, mut s2, mut w, mut max) = (0.0, 0.0, 0.0, 0.0f64);
    for (g, &(r, per_g, interior)) in groups.iter().zip(&shells) {
        if interior && r > 0.0 {
            s1 += g.len() as f64 * per_g;
            s2 += g.len() as f64 * per_g * per_g;
            w += g.len() as f64;
            max = max.max(per_g.abs());
        }
    }
    Ok(RadialForces {
        interior_rms_per_g: (s2 / w).sqrt(),
        interior_mean_per_g: s1 / w,
        interior_max_per_g: max,
        shells,
    })
}

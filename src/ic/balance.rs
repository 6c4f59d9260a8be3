//! Shell radii balanced on the net radial force (`gi planet --balance-forces`, off by default).
//!
//! A planet that needs no relaxation is one whose particles feel no net force at t = 0. The
//! density match `gi ic-quality` measures is only a proxy: shells at their mass midpoints
//! still feel a net radial acceleration (largest in the core's 12- to 192-particle shells),
//! and shells moved to match the density (`radii`) feel more, in a strict alternation
//! (`gi ic-quality --forces` measures it).
//!
//! So the engine itself, with the physics the planet will run with (a scene's `[physics]`;
//! for `gi planet` the defaults, tree gravity and hydro with the paper's free-surface
//! correction, or its `--density`), computes every particle's acceleration, and each shell
//! below the outermost [`SURFACE_SHELLS`] is moved radially as a whole, towards where its
//! mean radial acceleration vanishes. The step divides ⟨a_r⟩ by the
//! shell's stiffness: the secant from its previous move where that is positive, otherwise the
//! sound-crossing estimate 2c²/gap², and it is limited to [`MAX_STEP`] of the gap. The
//! outermost shells are left to the free-surface correction. Masses, particle numbers and
//! directions are untouched; u, ρ, P, T and the starting smoothing length follow the
//! profile at the new radius.
//!
//! It costs one force evaluation an iteration, [`ITERATIONS`] at most.

use super::{adopt_profile_state, model_gravity, room, IcError, IcReport};
use crate::engine::forces_at_rest;
use crate::eos::MaterialTable;
use crate::physics::Physics;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::Particles;

/// Iterations at most; the iteration stops earlier once ⟨a_r⟩/g is below [`TOLERANCE`] RMS.
pub const ITERATIONS: usize = 30;
const TOLERANCE: f64 = 1e-3;
/// Shells at the surface that are not moved.
pub const SURFACE_SHELLS: usize = 3;
/// Largest move an iteration, as a fraction of the shell's gap to the shells beside it.
const MAX_STEP: f64 = 0.1;
/// Fraction of the Newton step taken.
const RELAXATION: f64 = 0.7;
/// Bounds of the secant stiffness, relative to the sound-crossing estimate.
const STIFFNESS_RANGE: (f64, f64) = (0.01, 10.0);

/// What the balancing did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceBalance {
    pub iterations: usize,
    /// Particle-weighted RMS over the shells of ⟨a_r⟩/g (g = G m(r)/r² of the profile),
    /// the surface shells left out, before and after.
    pub rms_before: f64,
    pub rms_after: f64,
    /// Largest |⟨a_r⟩/g| of a shell, before and after.
    pub max_before: f64,
    pub max_after: f64,
}

/// Each shell's mean radial acceleration a_r (m/s²), the profile's g = G m(r)/r² at its
/// radius (m/s²) and its mean c² (m²/s²).
struct ShellForces {
    a_r: Vec<f64>,
    g: Vec<f64>,
    c2: Vec<f64>,
}

impl ShellForces {
    fn per_g(&self, k: usize) -> f64 {
        self.a_r[k] / self.g[k]
    }
}

fn shell_forces(
    particles: &Particles,
    shell_of: &[usize],
    first_id: u64,
    profile: &RadialProfile,
    table: &MaterialTable,
    physics: Physics,
    radii: &[f64],
) -> Result<ShellForces, IcError> {
    let sim = forces_at_rest(particles.clone(), table, physics)
        .map_err(|e| IcError::Invalid(format!("balancing forces: {e}")))?;
    let n = radii.len();
    let (mut a_r, mut c2, mut count) = (vec![0.0; n], vec![0.0; n], vec![0usize; n]);
    let q = &sim.particles;
    for i in 0..q.len() {
        let k = shell_of[(q.ids[i] - first_id) as usize];
        let x = q.positions_m[i];
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        if r > 0.0 {
            let a = sim.acc_m_s2[i];
            a_r[k] += (a[0] * x[0] + a[1] * x[1] + a[2] * x[2]) / r;
        }
        c2[k] += sim.sound_speed_m_s[i].powi(2);
        count[k] += 1;
    }
    let g = radii.iter().map(|&r| model_gravity(profile, r)).collect();
    Ok(ShellForces {
        a_r: (0..n).map(|k| a_r[k] / count[k] as f64).collect(),
        g,
        c2: (0..n).map(|k| c2[k] / count[k] as f64).collect(),
    })
}

/// Moves the shells of `particles` (as `generate` made them, with `report`) until their net
/// radial forces under `physics` vanish; updates `report.shells`' radii.
pub fn balance_forces(
    profile: &RadialProfile,
    particles: &mut Particles,
    report: &mut IcReport,
    table: &MaterialTable,
    physics: Physics,
) -> Result<ForceBalance, IcError> {
    let shells = &mut report.shells;
    let n = shells.len();
    let shell_of: Vec<usize> = shells
        .iter()
        .enumerate()
        .flat_map(|(k, s)| std::iter::repeat_n(k, s.count()))
        .collect();
    if shell_of.len() != particles.len() {
        return Err(IcError::Invalid(format!(
            "balancing forces: {} particles, but the shells hold {}",
            particles.len(),
            shell_of.len()
        )));
    }
    let first_id = particles.ids.iter().copied().min().unwrap_or(0);
    let movable: Vec<usize> = (SURFACE_SHELLS..n)
        .filter(|&k| shells[k].nside > 0)
        .collect();
    if movable.is_empty() {
        return Err(IcError::Invalid(format!(
            "balancing forces: {n} shells leave none below the outermost {SURFACE_SHELLS} to move"
        )));
    }
    let weight: Vec<f64> = shells.iter().map(|s| s.count() as f64).collect();
    let stats = |f: &ShellForces| {
        let (mut s2, mut w) = (0.0, 0.0);
        let mut max: f64 = 0.0;
        for &k in &movable {
            s2 += weight[k] * f.per_g(k).powi(2);
            w += weight[k];
            max = max.max(f.per_g(k).abs());
        }
        ((s2 / w).sqrt(), max)
    };
    let mut radii: Vec<f64> = shells.iter().map(|s| s.r_m).collect();
    let mut previous: Vec<Option<(f64, f64)>> = vec![None; n];
    let mut before = None;
    let mut last = (f64::NAN, f64::NAN);
    let mut iterations = 0;
    for _ in 0..=ITERATIONS {
        let f = shell_forces(
            particles, &shell_of, first_id, profile, table, physics, &radii,
        )?;
        last = stats(&f);
        before.get_or_insert(last);
        if last.0 < TOLERANCE || iterations == ITERATIONS {
            break;
        }
        iterations += 1;
        let old = radii.clone();
        for &k in &movable {
            let gap = room(&old, k);
            let (r, a) = (old[k], f.a_r[k]);
            let sound = 2.0 * f.c2[k] / (gap * gap);
            let stiffness = match previous[k] {
                Some((r0, a0)) if (r - r0).abs() > 1e-3 * gap => {
                    let secant = -(a - a0) / (r - r0);
                    if secant > 0.0 {
                        secant.clamp(STIFFNESS_RANGE.0 * sound, STIFFNESS_RANGE.1 * sound)
                    } else {
                        sound
                    }
                }
                _ => sound,
            };
            previous[k] = Some((r, a));
            radii[k] = r + (RELAXATION * a / stiffness).clamp(-MAX_STEP * gap, MAX_STEP * gap);
        }
        move_shells(profile, particles, &shell_of, first_id, &old, &radii);
    }
    for (s, r) in shells.iter_mut().zip(&radii) {
        s.r_m = *r;
    }
    let before = before.unwrap_or(last);
    Ok(ForceBalance {
        iterations,
        rms_before: before.0,
        rms_after: last.0,
        max_before: before.1,
        max_after: last.1,
    })
}

/// Scales every particle of shell k from radius `from[k]` to `to[k]`, with the profile's
/// state there.
fn move_shells(
    profile: &RadialProfile,
    p: &mut Particles,
    shell_of: &[usize],
    first_id: u64,
    from: &[f64],
    to: &[f64],
) {
    for i in 0..p.len() {
        let k = shell_of[(p.ids[i] - first_id) as usize];
        if from[k] <= 0.0 || from[k] == to[k] {
            continue;
        }
        let s = to[k] / from[k];
        p.positions_m[i] = p.positions_m[i].map(|c| c * s);
        adopt_profile_state(profile, p, i, to[k]);
    }
}

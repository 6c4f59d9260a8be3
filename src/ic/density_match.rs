//! Particle positions matched to the model density (`gi planet --match-density`, off by
//! default).
//!
//! BALLIC shells at their mass midpoints leave the interior's ρ_SPH/ρ_model scattered shell
//! to shell, because HEALPix shells hold
//! 12 n_side² particles and cannot all be as wide as they are thick, and within each shell,
//! where the randomly rotated patterns of the shells around it meet. Moving whole shells
//! (`radii`) removes the first part but not the second, nor the core's.
//!
//! Here every particle moves. The objective is the interior's mean square of δ_i − δ̄₀,
//! δ_i = ρ_i/ρ_model(r_i) − 1 and δ̄₀ its mean before the first move (the kernel's own
//! bias), ρ_i the gather density `gi ic-quality` reports (Wendland C2,
//! [`INITIAL_NEIGHBOURS`] neighbours counting the particle itself, support H_i halfway between
//! the 80th neighbour and the next). Its exact gradient with respect to each particle's
//! position, Σ_i (δ_i − δ̄₀) ∂δ_i/∂x_k, sees the alternating patterns a smoothed density
//! gradient (particle shifting) is blind to. Each iteration takes a damped Jacobi
//! Gauss–Newton step: the gradient divided by Σ_i |∂δ_i/∂x_k|². A step that does not lower
//! the objective is undone and the damping halved; one that does lets the damping grow.
//!
//! What is held fixed:
//! - the objective leaves out particles whose support crosses the surface (their density
//!   is the free surface's business, §5 of the paper) or a layer boundary (where the SPH sum
//!   smooths the density jump whatever the positions);
//! - particles whose support crosses the surface move only tangentially, so the surface
//!   shells keep their radii;
//! - no particle leaves its layer: a move that would is cut back to the layer's edge, and
//!   counted;
//! - masses, IDs and materials; u, ρ, P and T follow the profile at each particle's new
//!   radius.
//!
//! It costs one density evaluation and one gradient pass an iteration, up to [`ITERATIONS`].
//! It is an option, not the default, for that and because the matched planet is the loudest
//! start of an equilibrium run (`examples/equilibrium/README.md` has the figures).

use super::{adopt_profile_state, IcError, INITIAL_NEIGHBOURS};
use crate::kernel::Kernel;
use crate::sph::gather_density;
use crate::tree::Tree;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::Particles;
use rayon::prelude::*;

/// Iterations at most.
pub const ITERATIONS: usize = 40;
/// Damping of the Gauss–Newton step: the first, the largest, the growth after an accepted
/// step; the iteration stops once a halved damping falls below the smallest.
const FIRST_DAMPING: f64 = 0.3;
const MAX_DAMPING: f64 = 0.5;
const GROWTH: f64 = 1.2;
const MIN_DAMPING: f64 = 0.02;
/// A neighbour's support is taken to be at most this many times the particle's own when
/// finding the densities a particle's move changes (true in a planet away from layer
/// boundaries, which the objective leaves out).
const SUPPORT_RATIO: f64 = 2.0;

/// What the matching did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityMatch {
    /// Accepted and rejected steps.
    pub iterations: usize,
    pub rejected: usize,
    /// Particles in the objective.
    pub matched_particles: usize,
    /// Standard deviation and largest deviation of δ about its mean over those particles,
    /// before and after.
    pub std_before: f64,
    pub std_after: f64,
    pub max_before: f64,
    pub max_after: f64,
    /// Moves cut back to the particle's layer.
    pub clamped_moves: usize,
}

/// The density field at one set of positions.
struct Evaluation {
    h_m: Vec<f64>,
    rho_model_kg_m3: Vec<f64>,
    /// δ_i − target over the objective's particles, 0 elsewhere.
    residual: Vec<f64>,
    /// Whether a particle's support crosses the surface.
    at_surface: Vec<bool>,
    /// Over the objective's particles: their number, the mean of δ, the RMS of the residuals
    /// (the objective), the standard deviation and the largest deviation of δ about its mean.
    matched: usize,
    mean: f64,
    rms: f64,
    std: f64,
    max: f64,
}

fn radius(x: &[f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// The radial extent (m) of each material's layer in `profile`.
fn layer_extents(profile: &RadialProfile) -> Vec<(i32, f64, f64)> {
    let mut ids = profile.material_id.clone();
    ids.dedup();
    ids.iter()
        .map(|&id| {
            let rows = profile.layer_rows(id);
            (id, profile.r_m[rows.start], profile.r_m[rows.end - 1])
        })
        .collect()
}

/// The density field at positions `x`; residuals about `target` (the mean δ of the
/// objective's particles when `None`).
fn evaluate(
    profile: &RadialProfile,
    p: &Particles,
    x: &[[f64; 3]],
    layers: &[(i32, f64, f64)],
    target: Option<f64>,
) -> Evaluation {
    let n = x.len();
    let d = gather_density(
        x,
        &p.masses_kg,
        Some(&p.material_ids),
        Kernel::WendlandC2,
        INITIAL_NEIGHBOURS as usize,
        None,
    );
    let big_r = profile.radius_m();
    let r: Vec<f64> = x.iter().map(radius).collect();
    let rho_model: Vec<f64> = (0..n)
        .map(|i| profile.state_in_layer(r[i], p.material_ids[i]).rho_kg_m3)
        .collect();
    let at_surface: Vec<bool> = (0..n).map(|i| r[i] + d.h_m[i] >= big_r).collect();
    let boundaries: Vec<f64> = layers.iter().skip(1).map(|l| l.1).collect();
    let in_objective =
        |i: usize| !at_surface[i] && boundaries.iter().all(|&b| (r[i] - b).abs() >= d.h_m[i]);
    let delta: Vec<f64> = (0..n)
        .map(|i| d.rho_kg_m3[i] / rho_model[i] - 1.0)
        .collect();
    let members: Vec<usize> = (0..n).filter(|&i| in_objective(i)).collect();
    let count = members.len().max(1) as f64;
    let mean = members.iter().map(|&i| delta[i]).sum::<f64>() / count;
    let target = target.unwrap_or(mean);
    let mut residual = vec![0.0; n];
    for &i in &members {
        residual[i] = delta[i] - target;
    }
    let ms = members.iter().map(|&i| residual[i].powi(2)).sum::<f64>() / count;
    Evaluation {
        mean,
        rms: ms.sqrt(),
        std: (ms - (mean - target).powi(2)).max(0.0).sqrt(),
        max: members
            .iter()
            .map(|&i| (delta[i] - mean).abs())
            .fold(0.0, f64::max),
        matched: members.len(),
        h_m: d.h_m,
        rho_model_kg_m3: rho_model,
        residual,
        at_surface,
    }
}

/// The damped Jacobi Gauss–Newton move of every particle (m).
fn gauss_newton_moves(
    p: &Particles,
    x: &[[f64; 3]],
    e: &Evaluation,
    damping: f64,
) -> Vec<[f64; 3]> {
    let kernel = Kernel::WendlandC2;
    let tree = Tree::build(x);
    (0..x.len())
        .into_par_iter()
        .map(|k| {
            let r_k = radius(&x[k]);
            if r_k == 0.0 {
                return [0.0; 3];
            }
            let h_k = e.h_m[k];
            // ∂δ_k/∂x_k from every neighbour, and ∂δ_i/∂x_k for each neighbour i (k inside
            // i's support); diag accumulates Σ_i |∂δ_i/∂x_k|².
            let (mut own, mut grad, mut diag) = ([0.0; 3], [0.0; 3], 0.0);
            tree.for_each_within(&x[k], SUPPORT_RATIO * h_k, |i, q2| {
                if i == k || q2 == 0.0 {
                    return;
                }
                let q = q2.sqrt();
                let u: [f64; 3] = std::array::from_fn(|c| (x[k][c] - x[i][c]) / q);
                if q < h_k {
                    let w = p.masses_kg[i] * kernel.dw_dr(q, h_k) / e.rho_model_kg_m3[k];
                    (0..3).for_each(|c| own[c] += w * u[c]);
                }
                if q < e.h_m[i] {
                    let w = p.masses_kg[k] * kernel.dw_dr(q, e.h_m[i]) / e.rho_model_kg_m3[i];
                    (0..3).for_each(|c| grad[c] += e.residual[i] * w * u[c]);
                    diag += w * w;
                }
            });
            (0..3).for_each(|c| grad[c] += e.residual[k] * own[c]);
            diag += own.iter().map(|v| v * v).sum::<f64>();
            if diag <= 0.0 {
                return [0.0; 3];
            }
            let mut step: [f64; 3] = std::array::from_fn(|c| -damping * grad[c] / diag);
            if e.at_surface[k] {
                let radial = (0..3).map(|c| step[c] * x[k][c]).sum::<f64>() / (r_k * r_k);
                (0..3).for_each(|c| step[c] -= radial * x[k][c]);
            }
            step
        })
        .collect()
}

/// `x` moved by `moves`: surface particles back onto their radius, every particle inside its
/// layer; with the number of moves cut back to a layer.
fn apply_moves(
    p: &Particles,
    x: &[[f64; 3]],
    moves: &[[f64; 3]],
    e: &Evaluation,
    layers: &[(i32, f64, f64)],
) -> (Vec<[f64; 3]>, usize) {
    let mut clamped = 0;
    let moved = (0..x.len())
        .map(|i| {
            let r0 = radius(&x[i]);
            let y: [f64; 3] = std::array::from_fn(|c| x[i][c] + moves[i][c]);
            let r1 = radius(&y);
            let (lo, hi) = layers
                .iter()
                .find(|l| l.0 == p.material_ids[i])
                .map_or((0.0, f64::INFINITY), |l| (l.1, l.2));
            let target = if e.at_surface[i] {
                r0
            } else if r1 < lo || r1 > hi {
                clamped += 1;
                r1.clamp(lo, hi)
            } else {
                return y;
            };
            if r1 == 0.0 {
                return x[i];
            }
            y.map(|c| c * target / r1)
        })
        .collect();
    (moved, clamped)
}

/// Moves the particles of `particles` (a realisation of `profile`) until their SPH density
/// matches the model's (see the module notes); `on_iteration(iteration, std)` reports
/// progress.
pub fn match_density(
    profile: &RadialProfile,
    particles: &mut Particles,
    mut on_iteration: impl FnMut(usize, f64),
) -> Result<DensityMatch, IcError> {
    if particles.len() <= INITIAL_NEIGHBOURS as usize {
        return Err(IcError::Invalid(format!(
            "matching the density: {} particles are too few for {} neighbours",
            particles.len(),
            INITIAL_NEIGHBOURS
        )));
    }
    let layers = layer_extents(profile);
    let mut x = particles.positions_m.clone();
    let mut current = evaluate(profile, particles, &x, &layers, None);
    if current.matched == 0 {
        return Err(IcError::Invalid(
            "matching the density: no particle's support lies inside one layer".into(),
        ));
    }
    // The level stays where the shells put it (the kernel's own bias): left free, the mean
    // δ drifted up by 0.25 % at 2e4 particles as the interior contracted under the surface
    // shells, which move only along the surface.
    let target = current.mean;
    let (std_before, max_before) = (current.std, current.max);
    let (mut iterations, mut rejected, mut clamped_moves) = (0, 0, 0);
    let mut damping = FIRST_DAMPING;
    while iterations + rejected < ITERATIONS && damping >= MIN_DAMPING {
        let moves = gauss_newton_moves(particles, &x, &current, damping);
        let (trial_x, clamped) = apply_moves(particles, &x, &moves, &current, &layers);
        let trial = evaluate(profile, particles, &trial_x, &layers, Some(target));
        if trial.rms < current.rms {
            iterations += 1;
            clamped_moves += clamped;
            x = trial_x;
            current = trial;
            damping = (damping * GROWTH).min(MAX_DAMPING);
        } else {
            rejected += 1;
            damping *= 0.5;
        }
        on_iteration(iterations + rejected, current.std);
    }
    for (i, xi) in x.iter().enumerate() {
        particles.positions_m[i] = *xi;
        adopt_profile_state(profile, particles, i, radius(xi));
    }
    Ok(DensityMatch {
        iterations,
        rejected,
        matched_particles: current.matched,
        std_before,
        std_after: current.std,
        max_before,
        max_after: current.max,
        clamped_moves,
    })
}

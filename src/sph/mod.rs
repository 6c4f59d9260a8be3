//! SPH estimates over the engine's [`Tree`]: smoothing lengths from a fixed neighbour number,
//! the density of eq. 7 with the free-surface correction of eqs. 3–6, and (in [`forces`]) the
//! symmetric momentum and energy equations.

pub mod forces;

use crate::kernel::{Kernel, SurfaceFit};
use crate::tree::Tree;
use rayon::prelude::*;

/// Per-particle density estimates (original particle order).
#[derive(Debug, Clone)]
pub struct DensityEstimate {
    /// ρ_i = Σ_j m_j W(r_ij, H_i), self term included (kg/m³).
    pub rho_kg_m3: Vec<f64>,
    /// ρ_i / v_fac(f_imb) (kg/m³), the free-surface-corrected density.
    pub rho_corrected_kg_m3: Vec<f64>,
    /// Kernel support radius H_i enclosing exactly the neighbour number (m).
    pub h_m: Vec<f64>,
    /// The kernel imbalance f_imb of eq. 4.
    pub f_imb: Vec<f64>,
}

/// The support radius of particle at `x` holding exactly `neighbours` particles (itself
/// included): midway between the n-th and (n+1)-th nearest. `guess` (m) starts the search;
/// the radius grows until enough particles are found. Needs more particles than neighbours.
fn support_radius(tree: &Tree, x: &[f64; 3], neighbours: usize, guess: f64) -> f64 {
    let mut radius = guess.max(f64::MIN_POSITIVE);
    let mut d2 = Vec::with_capacity(2 * neighbours);
    loop {
        d2.clear();
        tree.for_each_within(x, radius, |_, q2| d2.push(q2));
        if d2.len() > neighbours {
            let (_, &mut nth, rest) = d2.select_nth_unstable_by(neighbours - 1, f64::total_cmp);
            let next = rest.iter().copied().fold(f64::INFINITY, f64::min);
            return 0.5 * (nth.sqrt() + next.sqrt());
        }
        radius *= 1.5;
    }
}

/// Support radii H_i (m) with exactly `neighbours` particles inside (the particle counted),
/// solved per particle from `guess_m`.
pub fn smoothing_lengths(tree: &Tree, positions_m: &[[f64; 3]], guess_m: &[f64], neighbours: usize) -> Vec<f64> {
    assert!(positions_m.len() > neighbours, "more particles than neighbours are needed");
    positions_m
        .par_iter()
        .zip(guess_m)
        .map(|(x, &g)| support_radius(tree, x, neighbours, 1.05 * g))
        .collect()
}

/// Density and kernel imbalance of every particle for support radii `h_m` (eq. 7, eqs. 3–6).
pub fn densities(
    tree: &Tree,
    positions_m: &[[f64; 3]],
    masses_kg: &[f64],
    h_m: &[f64],
    kernel: Kernel,
    fit: &SurfaceFit,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let rows: Vec<(f64, f64, f64)> = positions_m
        .par_iter()
        .zip(h_m)
        .map(|(x, &h)| {
            let (mut rho, mut f) = (0.0, [0.0; 3]);
            tree.for_each_within(x, h, |j, q2| {
                let w = masses_kg[j] * kernel.w(q2.sqrt(), h);
                rho += w;
                for c in 0..3 {
                    f[c] += (x[c] - positions_m[j][c]) * w;
                }
            });
            let f_imb = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / (h * rho);
            (rho, rho / fit.v_fac(f_imb), f_imb)
        })
        .collect();
    (
        rows.iter().map(|r| r.0).collect(),
        rows.iter().map(|r| r.1).collect(),
        rows.iter().map(|r| r.2).collect(),
    )
}

/// Gather densities with `neighbours` particles (the particle itself included) inside each
/// support radius: the estimator `gi ic-quality` uses.
pub fn gather_density(
    positions_m: &[[f64; 3]],
    masses_kg: &[f64],
    kernel: Kernel,
    neighbours: usize,
) -> DensityEstimate {
    let tree = Tree::build(positions_m);
    // A first guess from the mean density of the whole set is enough: the search grows.
    let guess = {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in positions_m {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let volume: f64 = (0..3).map(|k| (hi[k] - lo[k]).max(1e-30)).product();
        (volume * neighbours as f64 / positions_m.len() as f64).cbrt() * 0.5
    };
    let h = smoothing_lengths(&tree, positions_m, &vec![guess; positions_m.len()], neighbours);
    let fit = SurfaceFit::derive(kernel);
    let (rho, rho_c, f_imb) = densities(&tree, positions_m, masses_kg, &h, kernel, &fit);
    DensityEstimate {
        rho_kg_m3: rho,
        rho_corrected_kg_m3: rho_c,
        h_m: h,
        f_imb,
    }
}

//! SPH estimates. So far: the gather density of eq. 7 with the free-surface correction of
//! eqs. 3–6, for measuring initial conditions.
//!
//! Neighbours come from the `kiddo` k-d tree's k-nearest-neighbour query: a fixed neighbour
//! number is exactly a k-NN problem, and kiddo answers it well for a one-off measurement.

use crate::kernel::{Kernel, SurfaceFit};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::num::NonZeroUsize;

/// Per-particle density estimates.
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

/// Gather densities with `neighbours` particles (the particle itself included) inside each
/// support radius. Needs more particles than `neighbours`.
pub fn gather_density(
    positions_m: &[[f64; 3]],
    masses_kg: &[f64],
    kernel: Kernel,
    neighbours: usize,
) -> DensityEstimate {
    let fit = SurfaceFit::derive(kernel);
    let tree: ImmutableKdTree<f64, 3> =
        ImmutableKdTree::new_from_slice(positions_m).expect("a non-empty set of finite positions");
    let k = NonZeroUsize::new((neighbours + 1).min(positions_m.len())).expect("k > 0");
    let rows: Vec<(f64, f64, f64, f64)> = positions_m
        .par_iter()
        .map(|x| {
            let nn = tree
                .query(x)
                .nearest_n::<SquaredEuclidean<f64>>(k)
                .execute();
            let d = |i: usize| nn[i.min(nn.len() - 1)].distance.sqrt();
            // Between the n-th and (n+1)-th neighbour: exactly n inside the support.
            let h = 0.5 * (d(neighbours - 1) + d(neighbours));
            let (mut rho, mut f) = (0.0, [0.0; 3]);
            for n in &nn {
                let j = n.item as usize;
                let w = masses_kg[j] * kernel.w(n.distance.sqrt(), h);
                rho += w;
                for c in 0..3 {
                    f[c] += (x[c] - positions_m[j][c]) * w;
                }
            }
            let f_imb = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / (h * rho);
            (rho, rho / fit.v_fac(f_imb), h, f_imb)
        })
        .collect();
    DensityEstimate {
        rho_kg_m3: rows.iter().map(|r| r.0).collect(),
        rho_corrected_kg_m3: rows.iter().map(|r| r.1).collect(),
        h_m: rows.iter().map(|r| r.2).collect(),
        f_imb: rows.iter().map(|r| r.3).collect(),
    }
}

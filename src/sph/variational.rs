//! The variational pressure force ISPH runs on: the force is minus the gradient of the
//! internal energy Σ_i m_i u_i(ρ_i, s_i) the isentropes assign, with ρ_i the very density
//! the EOS reads, so that the kinetic energy the pressure forces take is the internal energy
//! the isentropes give (the paper's §4 scheme conserves energy only with such a force).
//!
//! # Where ISPH's energy differs from classic SPH's
//! Classic SPH integrates du_i/dt = (P_i/ρ_i²) Σ_j m_j v_ij·∇_i W̄_ij, the pressure work
//! of its own symmetric force (eqs. 8–10): whatever density the EOS reads, the energy the
//! force takes from the motion is the energy the integration gives to u. ISPH instead puts u
//! on the isentrope at the density the next evaluation computes, so its u changes by
//! (P/ρ²) dρ_i/dt with the true rate of change of ρ_i = Σ_j m_j W(r_ij, H_i). Those differ by:
//! 1. **The kernel**: W̄_ij = ½[W(H_i) + W(H_j)] in the force, W(H_i) alone in ρ_i.
//! 2. **The support radius**: H_i holds a fixed neighbour number (midway between the n-th
//!    and (n+1)-th nearest), so ρ_i also changes as H_i does: ∂ρ_i/∂H_i · dH_i/dt, with
//!    dH_i/dt = ½(ê_ia·v_ia + ê_ib·v_ib) for the particles a, b at the support radius. At a
//!    shock front or a surface ∂ρ/∂H is large (measured on 20 km/s slabs: P/ρ²-weighted
//!    rates differing by 5–20 % between the symmetric force and the true density change).
//! 3. **The density correction**: the EOS reads ρ_c = ρ/v_fac(f_imb), and f_imb = |f|/(Hρ)
//!    with f = Σ_j (r_i − r_j) m_j W(r_ij, H_i) moves as the particles do, so ρ_c changes
//!    through ρ, through H and through f. Holding v_fac fixed in the force instead costs
//!    −2.2e-3 of the energy on 20 km/s slabs at any step size (classic SPH: −6.5e-4).
//! 4. **The time of evaluation**: viscous heating is a label change at the density of the
//!    kick that applies it (ρ(t) in the opening half kick, ρ(t+Δt) in the closing one), and
//!    u moves along the new isentrope during the drift: heating and compression are split
//!    as the KDK step splits kicks and drift, with the pressure at each force evaluation
//!    on the isentrope at that evaluation's density.
//!
//! This module derives the pressure force from u_i(ρ_c,i) with all three dependences. With
//! A_i = P_i/ρ_c,i², v = v_fac, v' = dv_fac/df_imb (the paper's line: its slope inside the
//! fitted range, 0 outside), f̂ = f/|f|,
//!
//! ∂ρ_c/∂x = α ∂ρ/∂x|_H − β f̂·∂f/∂x|_H + (∂ρ_c/∂H) ∂H/∂x,
//! α = 1/v + f_imb v'/v², β = v'/(v² H),
//! ∂ρ_c/∂H = α ∂ρ/∂H − β f̂·∂f/∂H + ρ v' f_imb/(v² H),
//!
//! and F_k = −Σ_i m_i A_i ∂ρ_c,i/∂x_k gives three kinds of pair terms:
//! - **own kernels**: a_i −= Σ_j m_j [g_i ∇_i W(r_ij, H_i) + g_j ∇_i W(r_ij, H_j)], g = Aα
//!   (P/ρ² without the correction);
//! - **imbalance**: with B_i = A_i β_i f̂_i, a_i += Σ_j m_j [W(r_ij, H_i) B_i
//!   + (B_i·r_ij) W'(r_ij, H_i)/r_ij r_ij − (the same with j's B, W(H_j))];
//! - **support radius**: for each particle i and each k ∈ {a, b} at its support radius, the
//!   central pair force F_i = −½ c_i ê_ik = −F_k, c_i = m_i A_i ∂ρ_c,i/∂H_i, where
//!   ∂ρ/∂H = −(3ρ + Σ_j m_j r_ij W')/H and ∂f/∂H = −(3f + Σ_j m_j (r_i − r_j) r_ij W')/H
//!   (from W = w(r/H)/H³).
//!
//! Each term is antisymmetric in the pair, so momentum is conserved; the Lagrangian is
//! invariant under rotations, so angular momentum is too; and in continuous time the kinetic
//! energy the pressure forces take is Σ_i m_i (P_i/ρ_c,i²) dρ_c,i/dt, the internal energy the
//! isentropes give. gi's linear surface estimator (a maximum over neighbours) is held fixed
//! in the force: v = ρ/ρ_c, v' = 0.

use super::surface::{SurfaceCorrection, SurfaceEstimator};
use super::{dot, sub};
use crate::kernel::ScaledKernel;

/// One particle's support terms from the density pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SupportRow {
    /// α = ∂ρ_c/∂ρ at fixed H and f (1 without the correction).
    pub density_factor: f64,
    /// ∂ρ_c/∂H at fixed positions (kg/m⁴).
    pub drho_dh_kg_m4: f64,
    /// β f̂ (1/m): ∂ρ_c/∂f = −ρ β f̂ (0 where no correction applies).
    pub imbalance_gradient_m: [f64; 3],
    /// The n-th and (n+1)-th nearest particles (tree indices), midway between which the
    /// support radius lies.
    pub pair: [usize; 2],
}

/// Every particle's support terms (tree order).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SupportTerms {
    /// α_i (dimensionless).
    pub density_factor: Vec<f64>,
    /// ∂ρ_c,i/∂H_i at fixed positions (kg/m⁴).
    pub drho_dh_kg_m4: Vec<f64>,
    /// β_i f̂_i (1/m).
    pub imbalance_gradient_m: Vec<[f64; 3]>,
    /// The two particles at each support radius (indices into the same order).
    pub pairs: Vec<[usize; 2]>,
}

/// The factors one force evaluation uses (tree order).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceFactors {
    /// g_i = A_i α_i (m⁵ kg⁻¹ s⁻²), the own-kernel terms' weight.
    pub own: Vec<f64>,
    /// B_i = A_i β_i f̂_i (m⁴ kg⁻¹ s⁻²).
    pub imbalance: Vec<[f64; 3]>,
    /// c_i = m_i A_i ∂ρ_c,i/∂H_i (N), the support pairs' strength.
    pub support: Vec<f64>,
}

/// What the density pass knows of one particle, for [`support_row`].
pub(crate) struct Neighbourhood<'a> {
    /// Candidate neighbours (tree indices) and their squared distances (m²); they must hold
    /// the (n+1)-th nearest.
    pub near: &'a [usize],
    pub d2: &'a [f64],
    pub positions_m: &'a [[f64; 3]],
    pub masses_kg: &'a [f64],
    /// The kernel scaled to the support radius `h` (m).
    pub kernel: &'a ScaledKernel,
    pub h: f64,
    /// The particle (tree index), its plain and corrected densities (kg/m³), imbalance
    /// vector f (kg/m²) and f_imb.
    pub i: usize,
    pub rho: f64,
    pub corrected: f64,
    pub f: [f64; 3],
    pub f_imb: f64,
}

/// ∂ρ_c/∂H, α, βf̂ and the support pair of one particle; `order` is scratch space.
pub(crate) fn support_row(
    nb: &Neighbourhood,
    neighbours: usize,
    surface: Option<&SurfaceCorrection>,
    order: &mut Vec<(f64, usize)>,
) -> SupportRow {
    let (h, rho, xi) = (nb.h, nb.rho, nb.positions_m[nb.i]);
    // Σ m r W' and Σ m (r_i − r_j) r W'.
    let (mut r_dw, mut f_dw) = (0.0, [0.0; 3]);
    for (&j, &q2) in nb.near.iter().zip(nb.d2) {
        if q2 < h * h && q2 > 0.0 {
            let r = q2.sqrt();
            let t = nb.masses_kg[j] * r * nb.kernel.dw_dr(r);
            r_dw += t;
            let rij = sub(xi, nb.positions_m[j]);
            for c in 0..3 {
                f_dw[c] += rij[c] * t;
            }
        }
    }
    let drho_dh = -(3.0 * rho + r_dw) / h;
    let df_dh: [f64; 3] = std::array::from_fn(|c| -(3.0 * nb.f[c] + f_dw[c]) / h);
    let (density_factor, drho_c_dh, imbalance) = match surface {
        // The paper's correction where it acted: its vacuum test (a maximum over neighbours,
        // like the linear estimator's) is held fixed, so a kernel that reaches no vacuum
        // keeps ρ_c = ρ.
        Some(s)
            if s.estimator == SurfaceEstimator::Paper
                && s.applies(nb.f_imb)
                && nb.corrected != rho =>
        {
            let v = s.fit.v_fac(nb.f_imb);
            // Above f_max v_fac is held at its value there.
            let slope = match nb.f_imb < s.fit.f_max {
                true => s.fit.a,
                false => 0.0,
            };
            let f_len = dot(nb.f, nb.f).sqrt();
            let f_hat = nb.f.map(|c| c / f_len);
            let alpha = 1.0 / v + nb.f_imb * slope / (v * v);
            let beta = slope / (v * v * h);
            let drho_c_dh =
                alpha * drho_dh - beta * dot(f_hat, df_dh) + rho * slope * nb.f_imb / (v * v * h);
            (alpha, drho_c_dh, f_hat.map(|c| beta * c))
        }
        // No correction, or one held fixed in the force: ρ_c = ρ/v with v constant.
        _ => {
            let alpha = nb.corrected / rho;
            (alpha, alpha * drho_dh, [0.0; 3])
        }
    };
    order.clear();
    order.extend(nb.d2.iter().copied().zip(nb.near.iter().copied()));
    let (_, &mut nth, rest) =
        order.select_nth_unstable_by(neighbours - 1, |a, b| a.0.total_cmp(&b.0));
    let next = rest
        .iter()
        .copied()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("the density pass keeps the (n+1)-th nearest");
    SupportRow {
        density_factor,
        drho_dh_kg_m4: drho_c_dh,
        imbalance_gradient_m: imbalance,
        pair: [nth.1, next.1],
    }
}

impl SupportTerms {
    pub(crate) fn from_rows(rows: impl Iterator<Item = SupportRow>) -> Self {
        let mut terms = SupportTerms::default();
        for row in rows {
            terms.density_factor.push(row.density_factor);
            terms.drho_dh_kg_m4.push(row.drho_dh_kg_m4);
            terms.imbalance_gradient_m.push(row.imbalance_gradient_m);
            terms.pairs.push(row.pair);
        }
        terms
    }

    /// Copies particle i's terms from `fresh` where `take(i)` (the particles a block-step
    /// evaluation recomputed).
    pub fn update_from(&mut self, fresh: &SupportTerms, take: impl Fn(usize) -> bool) {
        for i in (0..self.pairs.len()).filter(|&i| take(i)) {
            self.density_factor[i] = fresh.density_factor[i];
            self.drho_dh_kg_m4[i] = fresh.drho_dh_kg_m4[i];
            self.imbalance_gradient_m[i] = fresh.imbalance_gradient_m[i];
            self.pairs[i] = fresh.pairs[i];
        }
    }

    /// The terms after the particles are put in `order` (new index s holds old index
    /// order[s]); the pairs are renumbered to the new indices.
    pub fn permuted(&self, order: &[usize]) -> Self {
        let mut new_index = vec![0; order.len()];
        for (s, &old) in order.iter().enumerate() {
            new_index[old] = s;
        }
        SupportTerms {
            density_factor: order.iter().map(|&o| self.density_factor[o]).collect(),
            drho_dh_kg_m4: order.iter().map(|&o| self.drho_dh_kg_m4[o]).collect(),
            imbalance_gradient_m: order
                .iter()
                .map(|&o| self.imbalance_gradient_m[o])
                .collect(),
            pairs: order
                .iter()
                .map(|&o| self.pairs[o].map(|k| new_index[k]))
                .collect(),
        }
    }

    /// The factors of one evaluation from the pressures and the densities the EOS read.
    pub fn force_factors(
        &self,
        p_pa: &[f64],
        rho_eos_kg_m3: &[f64],
        masses_kg: &[f64],
    ) -> ForceFactors {
        let a = |i: usize| p_pa[i] / (rho_eos_kg_m3[i] * rho_eos_kg_m3[i]);
        let n = p_pa.len();
        ForceFactors {
            own: (0..n).map(|i| a(i) * self.density_factor[i]).collect(),
            imbalance: (0..n)
                .map(|i| self.imbalance_gradient_m[i].map(|b| a(i) * b))
                .collect(),
            support: (0..n)
                .map(|i| masses_kg[i] * a(i) * self.drho_dh_kg_m4[i])
                .collect(),
        }
    }
}

/// The support pairs' accelerations (m/s²), for every particle: each particle pushes (or
/// pulls) the two at its support radius, and an inactive particle's last terms still act on
/// its active pair.
pub fn support_accelerations(
    terms: &SupportTerms,
    factors: &ForceFactors,
    positions_m: &[[f64; 3]],
    masses_kg: &[f64],
) -> Vec<[f64; 3]> {
    let n = positions_m.len();
    let mut force = vec![[0.0; 3]; n];
    for i in 0..n {
        let c = factors.support[i];
        for k in terms.pairs[i] {
            let rik = sub(positions_m[i], positions_m[k]);
            let r = dot(rik, rik).sqrt();
            if r == 0.0 {
                continue;
            }
            for d in 0..3 {
                let f = 0.5 * c * rik[d] / r;
                force[i][d] -= f;
                force[k][d] += f;
            }
        }
    }
    (0..n).map(|i| force[i].map(|f| f / masses_kg[i])).collect()
}

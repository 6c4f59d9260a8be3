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
//! 3. **The density correction**: the EOS reads ρ_c = ρ/v_fac(f_imb); u moves along the
//!    isentrope with dρ_c = dρ/v_fac at fixed v_fac, so the force's factor is
//!    ∂u/∂ρ = P/ρ_c² · 1/v_fac = P/(ρ_c ρ). The change of v_fac itself as f_imb changes is
//!    not in the force; `tests/isph_shocks.rs` bounds what it costs.
//! 4. **The time of evaluation**: viscous heating is a label change at the density of the
//!    kick that applies it (ρ(t) in the opening half kick, ρ(t+Δt) in the closing one), and
//!    u moves along the new isentrope during the drift: heating and compression are split
//!    as the KDK step splits kicks and drift, with the pressure at each force evaluation
//!    on the isentrope at that evaluation's density.
//!
//! This module makes the pressure force exact for 1–3 up to the frozen v_fac: with
//! g_i = P_i/(ρ_c,i ρ_i) (P_i/ρ_i² without the correction),
//!
//! a_i = −Σ_j m_j [g_i ∇_i W(r_ij, H_i) + g_j ∇_i W(r_ij, H_j)] + (support terms)/m_i,
//!
//! the support terms being, for each particle i and each of its two particles k ∈ {a, b}
//! at the support radius, the central pair force F_i = −½ c_i ê_ik = −F_k with
//! c_i = m_i g_i ∂ρ_i/∂H_i and ∂ρ_i/∂H_i = −(3ρ_i + Σ_j m_j r_ij W'(r_ij, H_i))/H_i (from
//! W = w(r/H)/H³). The pairs are central and antisymmetric, so momentum and angular momentum
//! stay conserved; in continuous time the kinetic energy the pressure forces take equals
//! Σ_i m_i (P_i/ρ_c,i²) dρ_c,i/dt at fixed v_fac exactly.

use super::{dot, sub};
use crate::kernel::ScaledKernel;

/// One particle's support terms from the density pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SupportRow {
    /// ∂ρ/∂H at fixed positions (kg/m⁴).
    pub drho_dh_kg_m4: f64,
    /// The n-th and (n+1)-th nearest particles (tree indices), midway between which the
    /// support radius lies.
    pub pair: [usize; 2],
}

/// Every particle's support terms and plain (uncorrected) density, in tree order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SupportTerms {
    /// The plain SPH density ρ_i = Σ_j m_j W(r_ij, H_i) (kg/m³).
    pub plain_density_kg_m3: Vec<f64>,
    /// ∂ρ_i/∂H_i at fixed positions (kg/m⁴).
    pub drho_dh_kg_m4: Vec<f64>,
    /// The two particles at each support radius (indices into the same order).
    pub pairs: Vec<[usize; 2]>,
}

/// ∂ρ/∂H and the support pair of the particle whose neighbour candidates are `near` (tree
/// indices) at squared distances `d2`, of support radius `h` and density `rho`; `kernel` is
/// scaled to `h`. `near` must hold the (n+1)-th nearest particle.
pub(crate) fn support_row(
    near: &[usize],
    d2: &[f64],
    neighbours: usize,
    masses_kg: &[f64],
    kernel: &ScaledKernel,
    h: f64,
    rho: f64,
) -> SupportRow {
    let mut r_dw = 0.0;
    for (&j, &q2) in near.iter().zip(d2) {
        if q2 < h * h && q2 > 0.0 {
            let r = q2.sqrt();
            r_dw += masses_kg[j] * r * kernel.dw_dr(r);
        }
    }
    let mut order: Vec<(f64, usize)> = d2.iter().copied().zip(near.iter().copied()).collect();
    let (_, &mut nth, rest) = order.select_nth_unstable_by(neighbours - 1, |a, b| a.0.total_cmp(&b.0));
    let next = rest
        .iter()
        .copied()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("the density pass keeps the (n+1)-th nearest");
    SupportRow {
        drho_dh_kg_m4: -(3.0 * rho + r_dw) / h,
        pair: [nth.1, next.1],
    }
}

impl SupportTerms {
    pub(crate) fn from_rows(rows: impl Iterator<Item = (f64, SupportRow)>) -> Self {
        let mut terms = SupportTerms::default();
        for (rho, row) in rows {
            terms.plain_density_kg_m3.push(rho);
            terms.drho_dh_kg_m4.push(row.drho_dh_kg_m4);
            terms.pairs.push(row.pair);
        }
        terms
    }

    /// Copies particle i's terms from `fresh` where `take(i)` (the particles a block-step
    /// evaluation recomputed).
    pub fn update_from(&mut self, fresh: &SupportTerms, take: impl Fn(usize) -> bool) {
        for i in (0..self.pairs.len()).filter(|&i| take(i)) {
            self.plain_density_kg_m3[i] = fresh.plain_density_kg_m3[i];
            self.drho_dh_kg_m4[i] = fresh.drho_dh_kg_m4[i];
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
            plain_density_kg_m3: order.iter().map(|&o| self.plain_density_kg_m3[o]).collect(),
            drho_dh_kg_m4: order.iter().map(|&o| self.drho_dh_kg_m4[o]).collect(),
            pairs: order
                .iter()
                .map(|&o| self.pairs[o].map(|k| new_index[k]))
                .collect(),
        }
    }

    /// Whether every pair names a particle of `n` and the arrays have `n` entries (a
    /// checkpoint's terms are checked before use).
    pub fn fits(&self, n: usize) -> bool {
        self.plain_density_kg_m3.len() == n
            && self.drho_dh_kg_m4.len() == n
            && self.pairs.len() == n
            && self.pairs.iter().flatten().all(|&k| k < n)
    }

    /// The force factors g_i = ∂u_i/∂ρ_i = P_i/(ρ_c,i ρ_i) (m⁵ kg⁻¹ s⁻²), ρ_c being the
    /// density the EOS read.
    pub fn pressure_factors(&self, p_pa: &[f64], rho_eos_kg_m3: &[f64]) -> Vec<f64> {
        (0..p_pa.len())
            .map(|i| p_pa[i] / (rho_eos_kg_m3[i] * self.plain_density_kg_m3[i]))
            .collect()
    }

    /// The support terms' accelerations (m/s²) and their pressure work g_i ∂ρ_i/∂H_i dH_i/dt
    /// (J/kg/s), for every particle: each particle pushes (or pulls) the two at its support
    /// radius, and an inactive particle's last terms still act on its active pair.
    pub fn accelerations(
        &self,
        positions_m: &[[f64; 3]],
        velocities_m_s: &[[f64; 3]],
        masses_kg: &[f64],
        factors: &[f64],
    ) -> (Vec<[f64; 3]>, Vec<f64>) {
        let n = positions_m.len();
        let mut force = vec![[0.0; 3]; n];
        let mut du_dt = vec![0.0; n];
        for i in 0..n {
            let c = masses_kg[i] * factors[i] * self.drho_dh_kg_m4[i];
            for k in self.pairs[i] {
                let rik = sub(positions_m[i], positions_m[k]);
                let r = dot(rik, rik).sqrt();
                if r == 0.0 {
                    continue;
                }
                let e = rik.map(|c| c / r);
                for d in 0..3 {
                    force[i][d] -= 0.5 * c * e[d];
                    force[k][d] += 0.5 * c * e[d];
                }
                let vik = sub(velocities_m_s[i], velocities_m_s[k]);
                du_dt[i] += 0.5 * factors[i] * self.drho_dh_kg_m4[i] * dot(e, vik);
            }
        }
        let acc = (0..n)
            .map(|i| force[i].map(|f| f / masses_kg[i]))
            .collect();
        (acc, du_dt)
    }
}

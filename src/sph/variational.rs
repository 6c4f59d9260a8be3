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
//! 2. **The support radius**: H_i follows the neighbours, so ρ_i also changes as H_i does:
//!    ∂ρ_i/∂H_i · dH_i/dt. At a shock front or a surface ∂ρ/∂H is large (measured on
//!    20 km/s slabs: P/ρ²-weighted rates differing by 5–20 % between the symmetric force
//!    and the true density change). With this force H_i is the counted radius
//!    ([`counted_support_radius`]), a smooth function of the positions, so that the force,
//!    its gradient, is continuous too.
//! 3. **The density correction**: the EOS reads ρ_c = ρ/v_fac(f_imb), and f_imb = |f|/(Hρ)
//!    with f = Σ_j (r_i − r_j) m_j W(r_ij, H_i) moves as the particles do, so ρ_c changes
//!    through ρ, through H and through f. Holding v_fac fixed in the force instead costs
//!    −2.2e-3 of the energy on 20 km/s slabs at any step size (classic SPH: −6.5e-4).
//! 4. **The time of evaluation**: viscous heating is a label change at the density of the
//!    kick that applies it (ρ(t) in the opening half kick, ρ(t+Δt) in the closing one), and
//!    u moves along the new isentrope during the drift: heating and compression are split
//!    as the KDK step splits kicks and drift, with the pressure at each force evaluation
//!    on the isentrope at that evaluation's density.
//! 5. **The step's own error**: classic SPH integrates u with the same pressures, at the same
//!    times, as the kicks integrate the force, so the leapfrog's error in the work it
//!    credits to the motion recurs in u and cancels in the total. ISPH's u is exact along
//!    the drift, so that error stays (our reading of the figures that follow; a smoother
//!    Tillotson region III, no gravity and a fixed step each left it as it was). It falls with the step (as ~Δt³ on two planets
//!    meeting head-on at 15 km/s, where ISPH equals classic SPH at C = 0.075) and grows
//!    with the strength of the flow (that case: +2.3e-6 at 4 km/s, +1.3e-4 at 8 km/s and
//!    +4.4e-4 at 15 km/s with C = 0.3, against classic SPH's −4.2e-5, +8.5e-6 and +5.3e-5).
//!
//! 6. **The density correction's stiffness**: with the correction, ρ_c,i changes through
//!    f_imb as well, whose weight β (below) makes the force change |α| + |β|H times faster
//!    than a plain density's as the particle moves (≈ 10 at a flat free surface). The
//!    leapfrog's error of point 5 grows with it; `courant_stiffness = true` shortens each
//!    particle's Courant step by √s ([`SupportTerms::stiffness`]). With it and
//!    `isph_relabel = "work"` ISPH's energy error in every shock case of
//!    `tests/isph_shocks.rs` is within 1.5× classic SPH's, at about twice the steps.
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
//! - **support radius**: the count 1 + (4π/3) Σ_j H_i³ W(r_ij, H_i) = n fixes H_i, so
//!   ∂H_i/∂x = η_i ∂/∂x Σ_j W(r_ij, H_i) at fixed H, η_i = H_i/Σ_j r_ij W'(r_ij, H_i): the
//!   term m_i A_i ∂ρ_c,i/∂H_i ∂H_i/∂x has the own kernel's shape, with the same weight
//!   γ_i = A_i η_i ∂ρ_c,i/∂H_i for every neighbour instead of m_j g_i. So the own-kernel
//!   terms become a_i −= Σ_j [(m_j g_i + γ_i) ∇_i W(r_ij, H_i) + m_j (g_j + γ_j/m_i)
//!   ∇_i W(r_ij, H_j)], with ∂ρ/∂H = −(3ρ + Σ_j m_j r_ij W')/H and
//!   ∂f/∂H = −(3f + Σ_j m_j (r_i − r_j) r_ij W')/H (from W = w(r/H)/H³).
//!
//! Each term is antisymmetric in the pair, so momentum is conserved; the Lagrangian is
//! invariant under rotations, so angular momentum is too; and in continuous time the kinetic
//! energy the pressure forces take is Σ_i m_i (P_i/ρ_c,i²) dρ_c,i/dt, the internal energy the
//! isentropes give. gi's linear surface estimator (a maximum over neighbours) is held fixed
//! in the force: v = ρ/ρ_c, v' = 0.

use super::dot;
use super::surface::{SurfaceCorrection, SurfaceEstimator};
use crate::kernel::{Kernel, ScaledKernel};
use crate::tree::{permute, Tree};

/// In the kernel-weighted neighbour count a neighbour at r counts (4π/3) H³ W(r, H), which
/// averages 1 over a uniformly filled kernel (the particle itself counts 1): the support
/// radius of the variational force is where 1 + Σ_{j≠i} (4π/3) H³ W(r_ij, H) = n
/// ([`counted_support_radius`]).
const COUNT_WEIGHT: f64 = 4.0 / 3.0 * std::f64::consts::PI;

/// The most Newton steps (each bracketed, with bisection where Newton leaves the bracket)
/// for the counted support radius: bisection alone would reach 1e-14 of H in ~50.
const COUNT_ITERATIONS: usize = 100;

/// The support radius H (m) at which the kernel-weighted neighbour count of a particle
/// equals `neighbours`: 1 + (4π/3) H³ Σ_{j≠i} W(r_ij, H) = n, with `d2` the squared
/// distances (m²) of every particle within `covered` (m) of it (itself among them, at 0),
/// searching from `guess` (m); `radii` is scratch space. `None` when the count within
/// `covered` falls short (the caller widens the search).
///
/// Why not the paper's "exactly n inside H" (midway between the n-th and (n+1)-th
/// nearest): that H is continuous in the positions but its gradient jumps whenever two
/// neighbours swap places in the distance order. The variational force is that gradient,
/// so it jumped too, and the leapfrog's energy error grew at every swap: on two 0.01 M⊕
/// planets meeting head-on at 15 km/s with global steps, ISPH's energy wandered by
/// 2.5× its net change from step to step (`tests/isph_shocks.rs`). The counted radius is
/// as smooth as the kernel (Springel & Hernquist 2002; SWIFT's and Gadget's smoothing
/// lengths), and its expectation in a uniform medium is the paper's H.
pub fn counted_support_radius(
    kernel: Kernel,
    d2: &[f64],
    neighbours: usize,
    guess: f64,
    covered: f64,
    radii: &mut Vec<f64>,
) -> Option<f64> {
    let target = neighbours as f64;
    radii.clear();
    radii.extend(
        d2.iter()
            .filter(|&&q2| q2 > 0.0 && q2 < covered * covered)
            .map(|q2| q2.sqrt()),
    );
    // The count and its derivative at H: d(H³W)/dH = −H² r W'(r, H).
    let count = |h: f64| {
        let k = kernel.at_support(h);
        let (mut w, mut rdw) = (0.0, 0.0);
        for &r in radii.iter() {
            w += k.w(r);
            rdw += r * k.dw_dr(r);
        }
        (
            1.0 + COUNT_WEIGHT * h * h * h * w,
            -COUNT_WEIGHT * h * h * rdw,
        )
    };
    // The count rises with H from 1 at H = 0, so [lo, hi] brackets the root once the
    // count at `covered` is known to reach n.
    let (mut lo, mut hi, mut hi_checked) = (0.0, covered, false);
    let mut h = guess.min(covered);
    for _ in 0..COUNT_ITERATIONS {
        let (c, dc) = count(h);
        if c < target {
            lo = h;
        } else {
            (hi, hi_checked) = (h, true);
        }
        let newton = h - (c - target) / dc;
        // Newton heading past `covered` (or undefined): first make sure the root is inside.
        if !hi_checked && newton.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            if count(covered).0 < target {
                return None;
            }
            hi_checked = true;
        }
        let in_bracket = dc > 0.0 && newton > lo && newton < hi;
        // Newton's relative error squares at each step (the count is smooth, ∝ H³ in a
        // uniform medium): a step below 1e-7 of H leaves its result within ~1e-14 of the
        // root, so it is taken without another evaluation.
        if in_bracket && (newton - h).abs() <= 1e-7 * h {
            return Some(newton);
        }
        let next = if in_bracket { newton } else { 0.5 * (lo + hi) };
        if hi - lo <= 1e-14 * hi {
            return Some(next);
        }
        h = next;
    }
    Some(h)
}

/// One particle's support terms from the density pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SupportRow {
    /// α = ∂ρ_c/∂ρ at fixed H and f (1 without the correction).
    pub density_factor: f64,
    /// ∂ρ_c/∂H · η (kg), η = H / Σ_{j≠i} r_ij W'(r_ij, H) (m⁴): how much the support
    /// radius's dependence on the positions adds to each neighbour's own-kernel term
    /// ([`counted_support_radius`]: ∂H_i/∂x = η_i ∂/∂x Σ_j W(r_ij, H_i) at fixed H).
    pub support_mass_kg: f64,
    /// β f̂ (1/m): ∂ρ_c/∂f = −ρ β f̂ (0 where no correction applies).
    pub imbalance_gradient_m: [f64; 3],
}

/// Every particle's support terms (tree order).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SupportTerms {
    /// α_i (dimensionless).
    pub density_factor: Vec<f64>,
    /// ∂ρ_c,i/∂H_i · η_i (kg).
    pub support_mass_kg: Vec<f64>,
    /// β_i f̂_i (1/m).
    pub imbalance_gradient_m: Vec<[f64; 3]>,
}

/// The factors one force evaluation uses (tree order).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceFactors {
    /// g_i = A_i α_i (m⁵ kg⁻¹ s⁻²), the own-kernel terms' weight per neighbour mass.
    pub own: Vec<f64>,
    /// B_i = A_i β_i f̂_i (m⁴ kg⁻¹ s⁻²).
    pub imbalance: Vec<[f64; 3]>,
    /// γ_i = A_i ∂ρ_c,i/∂H_i η_i (m⁵ s⁻²), the support radius's share of the own-kernel
    /// terms, the same for every neighbour.
    pub support: Vec<f64>,
}

/// What the density pass knows of one particle, for [`support_row`].
pub(crate) struct Neighbourhood<'a> {
    /// Neighbours (tree indices) and their squared distances (m²); they must hold every
    /// particle within the support radius.
    pub near: &'a [usize],
    pub d2: &'a [f64],
    /// The tree, in whose order the particles are (its positions, m).
    pub tree: &'a Tree,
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

/// ∂ρ_c/∂H·η, α and βf̂ of one particle.
pub(crate) fn support_row(nb: &Neighbourhood, surface: Option<&SurfaceCorrection>) -> SupportRow {
    let (h, rho, xi) = (nb.h, nb.rho, nb.tree.positions[nb.i]);
    // Σ m r W', Σ m (r_i − r_j) r W' and Σ r W'.
    let (mut r_dw, mut f_dw, mut count_dw) = (0.0, [0.0; 3], 0.0);
    for (&j, &q2) in nb.near.iter().zip(nb.d2) {
        if q2 < h * h && q2 > 0.0 {
            let r = q2.sqrt();
            let rdw = r * nb.kernel.dw_dr(r);
            count_dw += rdw;
            let t = nb.masses_kg[j] * rdw;
            r_dw += t;
            let rij = nb.tree.separation(xi, nb.tree.positions[j]);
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
    // A lone particle (no neighbour inside H) has no support-radius term.
    let eta = if count_dw < 0.0 { h / count_dw } else { 0.0 };
    SupportRow {
        density_factor,
        support_mass_kg: drho_c_dh * eta,
        imbalance_gradient_m: imbalance,
    }
}

impl SupportTerms {
    /// The stiffness s_i = |α_i| + |β_i| H_i ≥ 1 of particle i's corrected density: how many
    /// times faster than a plain density's the force changes as the particle moves, within its
    /// support radius `h_m` (m). Where the correction's line has a slope, a flat free surface
    /// has |β|H ≈ 10, and a Courant step made for the signal speed alone leaves ISPH's energy
    /// error 8× classic SPH's (the module doc's point 5); `courant_stiffness` divides the
    /// step by √s. 1 without the correction.
    pub fn stiffness(&self, i: usize, h_m: f64) -> f64 {
        let b = self.imbalance_gradient_m[i];
        (self.density_factor[i].abs() + dot(b, b).sqrt() * h_m).max(1.0)
    }

    pub(crate) fn from_rows(rows: impl Iterator<Item = SupportRow>) -> Self {
        let mut terms = SupportTerms::default();
        for row in rows {
            terms.density_factor.push(row.density_factor);
            terms.support_mass_kg.push(row.support_mass_kg);
            terms.imbalance_gradient_m.push(row.imbalance_gradient_m);
        }
        terms
    }

    /// Copies particle i's terms from `fresh` where `take(i)` (the particles a block-step
    /// evaluation recomputed).
    pub fn update_from(&mut self, fresh: &SupportTerms, take: impl Fn(usize) -> bool) {
        for i in (0..self.density_factor.len()).filter(|&i| take(i)) {
            self.density_factor[i] = fresh.density_factor[i];
            self.support_mass_kg[i] = fresh.support_mass_kg[i];
            self.imbalance_gradient_m[i] = fresh.imbalance_gradient_m[i];
        }
    }

    /// The terms after the particles are put in `order` (new index s holds old index
    /// `order[s]`).
    pub fn permuted(&self, order: &[usize]) -> Self {
        SupportTerms {
            density_factor: permute(&self.density_factor, order),
            support_mass_kg: permute(&self.support_mass_kg, order),
            imbalance_gradient_m: permute(&self.imbalance_gradient_m, order),
        }
    }

    /// The factors of one evaluation from the pressures and the densities the EOS read.
    pub fn force_factors(&self, p_pa: &[f64], rho_eos_kg_m3: &[f64]) -> ForceFactors {
        let a = |i: usize| p_pa[i] / (rho_eos_kg_m3[i] * rho_eos_kg_m3[i]);
        let n = p_pa.len();
        ForceFactors {
            own: (0..n).map(|i| a(i) * self.density_factor[i]).collect(),
            imbalance: (0..n)
                .map(|i| self.imbalance_gradient_m[i].map(|b| a(i) * b))
                .collect(),
            support: (0..n).map(|i| a(i) * self.support_mass_kg[i]).collect(),
        }
    }
}

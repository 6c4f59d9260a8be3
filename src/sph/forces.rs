//! The symmetric SPH momentum and energy equations (eqs. 8–10) with Monaghan (1992)
//! artificial viscosity and the optional Balsara (1995) switch:
//!
//! dv_i/dt = −Σ_j m_j (P_i/ρ_i² + P_j/ρ_j² + Π_ij) ∇_i W̄_ij
//! du_i/dt = (P_i/ρ_i²) Σ_j m_j v_ij·∇_i W̄_ij + ½ Σ_j m_j Π_ij v_ij·∇_i W̄_ij
//!
//! with W̄_ij = ½[W(r_ij, H_i) + W(r_ij, H_j)]. Both sums run over the same pairs with
//! antisymmetric gradients, so momentum and total energy are conserved to round-off.
//!
//! With [`PressureForm::Variational`] the pressure terms are instead those of
//! [`super::variational`] (each particle's own kernel, weighted by the given factors g), the
//! form ISPH needs; with [`PressureForm::Interface`] they are those of [`super::evolved`]
//! ((P_i + P_j)/(ρ_i ρ_j), and the volume-weighted density rate). The viscosity is the same
//! in all three.

use super::{dot, gather_within, per_group, Candidates, Scratch};
use crate::kernel::{Kernel, Lanes, ScaledKernel, ScaledKernels, LANES};
use crate::tree::Tree;
use multiversion::multiversion;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Artificial viscosity parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Viscosity {
    /// Linear coefficient α (default 1.5, the paper's).
    pub alpha: f64,
    /// Quadratic coefficient β (default 2α = 3).
    pub beta: f64,
    /// Multiply Π_ij by the mean Balsara factor of the pair.
    pub balsara: bool,
}

impl Default for Viscosity {
    fn default() -> Self {
        Viscosity {
            alpha: 1.5,
            beta: 3.0,
            balsara: false,
        }
    }
}

/// How the pressure terms are formed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PressureForm<'a> {
    /// Eqs. 8–10: (P_i/ρ_i² + P_j/ρ_j²) ∇W̄_ij, with its own pressure work.
    Symmetric,
    /// The own-kernel, support-radius and imbalance terms of [`super::variational`] with
    /// its factors g (m⁵ kg⁻¹ s⁻²), γ (m⁵ s⁻²) and B (m⁴ kg⁻¹ s⁻²); the pressure work
    /// returned is i's share of all of them, Σ_j (i's terms of the pair force)·v_ij, so that
    /// Σ_i m_i du_i/dt = −Σ_i m_i a_i·v_i exactly (what ISPH closes its steps on with
    /// `isph_relabel = "work"`).
    Variational {
        own: &'a [f64],
        support: &'a [f64],
        imbalance: &'a [[f64; 3]],
    },
    /// The interface scheme's ([`super::evolved`]): (P_i + P_j)/(ρ_i ρ_j) ∇W̄_ij, with the
    /// pressure work (P_i/ρ_i) Σ_j V_j v_ij·∇W̄_ij and the density rate d ln ρ/dt.
    Interface,
}

/// The pressure forms as the pair loop's const parameter.
const SYMMETRIC: u8 = 0;
const VARIATIONAL: u8 = 1;
const INTERFACE: u8 = 2;

/// A neighbour may step at most 2^LIMITER_RUNGS = 4 times longer than an active particle
/// (Saitoh & Makino 2009): a particle on a long step that a shock reaches mid-step is woken.
pub const LIMITER_RUNGS: u32 = 2;

/// The block time-step limiter's inputs and output.
#[derive(Debug, Clone, Copy)]
pub struct Limiter<'a> {
    /// Each particle's rung (larger: shorter steps).
    pub rungs: &'a [u32],
    /// Raised to the rung each particle must wake to (left alone where none must).
    pub wake: &'a [AtomicU32],
}

/// Inputs of one force evaluation (tree order, SI units).
pub struct HydroInput<'a> {
    pub tree: &'a Tree,
    pub velocities_m_s: &'a [[f64; 3]],
    pub masses_kg: &'a [f64],
    /// Kernel support radii H (m).
    pub h_m: &'a [f64],
    pub rho_kg_m3: &'a [f64],
    pub p_pa: &'a [f64],
    pub c_m_s: &'a [f64],
    pub kernel: Kernel,
    pub pressure: PressureForm<'a>,
    /// `None` turns artificial viscosity off.
    pub viscosity: Option<Viscosity>,
    /// The weight K of an approaching pair's speed in its signal velocity (see
    /// [`HydroOutput::max_signal_m_s`]; Monaghan 1997 and SWIFT: 3).
    pub signal_approach_weight: f64,
    /// Only these particles' forces are wanted (block time steps); `None`: all.
    pub active: Option<&'a [bool]>,
    /// Block time steps: wake the neighbours whose steps are too long for an active one's.
    pub limiter: Option<Limiter<'a>>,
    /// With the Balsara switch (`viscosity.balsara`): every particle's factor
    /// ([`balsara_factor`]; required there).
    pub balsara: Option<&'a [f64]>,
}

/// Outputs of one force evaluation.
#[derive(Debug, Clone)]
pub struct HydroOutput {
    /// Hydrodynamic acceleration (m/s²).
    pub acc_m_s2: Vec<[f64; 3]>,
    /// du/dt from pressure work (J/kg/s).
    pub du_dt_pressure: Vec<f64>,
    /// du/dt from viscous heating (J/kg/s), ≥ 0.
    pub du_dt_viscous: Vec<f64>,
    /// The largest viscous signal max_j μ_ij (m/s), for the viscous Courant condition.
    pub max_mu_m_s: Vec<f64>,
    /// The largest signal velocity max_j (c_i + c_j − K min(0, v_ij·r̂_ij)) (m/s), K the
    /// input's `signal_approach_weight`, at least 2 c_i, for the signal-velocity Courant
    /// condition (Monaghan 1997).
    pub max_signal_m_s: Vec<f64>,
    /// d ln ρ/dt = Σ_j V_j v_ij·∇W̄_ij (1/s), with [`PressureForm::Interface`] only.
    pub density_rate_per_s: Option<Vec<f64>>,
}

/// The Balsara factor f_i = |∇·v| / (|∇·v| + |∇×v| + 1e-4 c_i/h_i), h = H/2, from the
/// density pass's [`crate::sph::VelocitySums`] of particle i (`divergence`, `curl`; kg m⁻³
/// s⁻¹), the density the EOS read (kg/m³), its sound speed (m/s) and support H (m). A pair's
/// Π_ij reads both particles' factors: with block steps the engine keeps each particle's
/// factor from its last evaluation, as it keeps its ρ, P and c, so that a substep computes
/// the factors of its active particles alone.
pub fn balsara_factor(divergence: f64, curl: f64, rho_kg_m3: f64, c_m_s: f64, h_m: f64) -> f64 {
    let div = (divergence / rho_kg_m3).abs();
    let curl = curl / rho_kg_m3;
    div / (div + curl + 1e-4 * c_m_s / (0.5 * h_m))
}

/// What a pair needs of each particle, side by side: one neighbour is then two cache lines
/// instead of eight arrays (the pair loop is bound by these loads). P/ρ² and the kernel's
/// factors at the particle's support radius are computed once, not once per pair.
struct Partner {
    kernel: ScaledKernel,
    /// Velocity (m/s).
    v: [f64; 3],
    /// Mass (kg).
    m: f64,
    /// P/ρ², P/ρ (the interface form) or the variational factor g (m⁵ kg⁻¹ s⁻²).
    p_rho2: f64,
    /// Sound speed (m/s).
    c: f64,
    /// Density (kg/m³).
    rho: f64,
    /// Support radius H (m).
    h: f64,
}

fn partners(inp: &HydroInput) -> Vec<Partner> {
    (0..inp.h_m.len())
        .into_par_iter()
        .map(|i| {
            let rho = inp.rho_kg_m3[i];
            Partner {
                kernel: inp.kernel.at_support(inp.h_m[i]),
                v: inp.velocities_m_s[i],
                m: inp.masses_kg[i],
                p_rho2: match inp.pressure {
                    PressureForm::Symmetric => inp.p_pa[i] / (rho * rho),
                    PressureForm::Variational { own, .. } => own[i],
                    PressureForm::Interface => inp.p_pa[i] / rho,
                },
                c: inp.c_m_s[i],
                rho,
                h: inp.h_m[i],
            }
        })
        .collect()
}

/// One particle's acceleration (m/s²), pressure work, viscous heating (J/kg/s), largest
/// viscous signal and largest signal velocity (m/s), and (the interface form) d ln ρ/dt
/// (1/s).
type Row = ([f64; 3], f64, f64, f64, f64, f64);

/// What every pair of one evaluation reads.
struct PairContext<'a> {
    inp: &'a HydroInput<'a>,
    partners: Vec<Partner>,
    balsara: Option<&'a [f64]>,
    /// The variational form's γ and B.
    variational: Option<(&'a [f64], &'a [[f64; 3]])>,
}

/// One particle's neighbours, [`LANES`] to a block, their pair inputs side by side: the
/// loads of the [`Partner`]s stay scalar (in [`fill_blocks`]), and the pair arithmetic
/// (square roots, divisions, kernels) runs as vectors over the lanes.
#[derive(Clone, Copy, Default)]
pub(crate) struct NeighbourBlock {
    /// r_ij = x_i − x_j (m) and r_ij² (m²).
    r: [Lanes; 3],
    q2: Lanes,
    /// v_j (m/s).
    v: [Lanes; 3],
    /// m_j (kg), j's P/ρ² or factor (as [`Partner::p_rho2`]), c_j (m/s), ρ_j (kg/m³), H_j (m).
    m: Lanes,
    p_rho2: Lanes,
    c: Lanes,
    rho: Lanes,
    h: Lanes,
    kernel: ScaledKernels,
    /// Balsara factor f_j (1 without the switch).
    balsara: Lanes,
    /// The variational form's γ_j (m⁵ s⁻²) and B_j (m⁴ kg⁻¹ s⁻²); zero in the others.
    support: Lanes,
    b: [Lanes; 3],
    /// Some pair of the block has B_i or B_j non-zero (the variational form at a surface).
    imbalance: bool,
}

/// Far beyond every kernel, yet squared still finite: where padding lanes sit.
const PADDING_DISTANCE_M: f64 = 1e30;

impl NeighbourBlock {
    /// Makes lane `l` padding for particle i moving at `v_i`: massless, at rest relative to
    /// i, beyond every kernel, with a zeroed kernel, so each of its terms is zero (not NaN)
    /// in every form.
    fn pad(&mut self, l: usize, v_i: [f64; 3]) {
        self.r[0][l] = PADDING_DISTANCE_M;
        self.r[1][l] = 0.0;
        self.r[2][l] = 0.0;
        self.q2[l] = PADDING_DISTANCE_M * PADDING_DISTANCE_M;
        for (k, &v) in v_i.iter().enumerate() {
            self.v[k][l] = v;
            self.b[k][l] = 0.0;
        }
        self.m[l] = 0.0;
        self.p_rho2[l] = 0.0;
        self.c[l] = 0.0;
        self.rho[l] = 1.0;
        self.h[l] = 0.0;
        self.kernel.clear(l);
        self.balsara[l] = 0.0;
        self.support[l] = 0.0;
    }
}

/// Particle `i`'s pairs (`near` and their squared distances `d2`, less i itself and any
/// particle at its very position) into the first blocks of `blocks` (grown where too few;
/// a particle's blocks overwrite the last one's), the last of them padded; returns how many
/// it filled. With `LIMITER`, the neighbours whose steps are too long for i's are woken on
/// the way.
#[inline(always)]
fn fill_blocks<const LIMITER: bool>(
    ctx: &PairContext,
    i: usize,
    (near, d2): (&[usize], &[f64]),
    blocks: &mut Vec<NeighbourBlock>,
) -> usize {
    let (inp, partners, x) = (ctx.inp, &ctx.partners, &ctx.inp.tree.positions);
    let me = &partners[i];
    let b_i = ctx.variational.map(|(_, b)| b[i]);
    let most = near.len().div_ceil(LANES);
    if blocks.len() < most {
        let mut padding = NeighbourBlock::default();
        for l in 0..LANES {
            padding.pad(l, me.v);
        }
        blocks.resize(most, padding);
    }
    let mut n = 0;
    for (&j, &q2) in near.iter().zip(d2) {
        if q2 == 0.0 {
            continue;
        }
        if LIMITER {
            if let Some(l) = inp.limiter.as_ref() {
                let need = l.rungs[i].saturating_sub(LIMITER_RUNGS);
                if l.rungs[j] < need {
                    l.wake[j].fetch_max(need, Ordering::Relaxed);
                }
            }
        }
        let (block, l) = (&mut blocks[n / LANES], n % LANES);
        let other = &partners[j];
        let rij = inp.tree.separation(x[i], x[j]);
        for (k, &r) in rij.iter().enumerate() {
            block.r[k][l] = r;
            block.v[k][l] = other.v[k];
        }
        block.q2[l] = q2;
        block.m[l] = other.m;
        block.p_rho2[l] = other.p_rho2;
        block.c[l] = other.c;
        block.rho[l] = other.rho;
        block.h[l] = other.h;
        block.kernel.set(l, &other.kernel);
        block.balsara[l] = ctx.balsara.as_ref().map_or(1.0, |f| f[j]);
        if let (Some((support, b)), Some(b_i)) = (ctx.variational, b_i) {
            block.support[l] = support[j];
            for (column, &bk) in block.b.iter_mut().zip(&b[j]) {
                column[l] = bk;
            }
            let imbalance = b_i != [0.0; 3] || b[j] != [0.0; 3];
            block.imbalance = (block.imbalance && l > 0) || imbalance;
        }
        n += 1;
    }
    let (filled, used) = (n.div_ceil(LANES), n % LANES);
    if used > 0 {
        for l in used..LANES {
            blocks[filled - 1].pad(l, me.v);
        }
    }
    filled
}

/// A particle's sums over its pairs, lane by lane (reduced in [`pair_sums`]).
#[derive(Clone, Copy)]
struct LaneSums {
    a: [Lanes; 3],
    du_p: Lanes,
    du_v: Lanes,
    max_mu: Lanes,
    max_signal: Lanes,
}

/// The sums of particle `i` over its pair `blocks` with the pressure terms of `FORM`, for
/// kernels of kind `kind` (a constant in each of [`Kernel::with_constant_kind`]'s arms).
// The lane loops index a block's arrays by lane, side by side, the form the vectoriser
// turns into one register per array.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn block_sums<const FORM: u8>(
    ctx: &PairContext,
    i: usize,
    kind: Kernel,
    blocks: &[NeighbourBlock],
) -> LaneSums {
    let (inp, me) = (ctx.inp, &ctx.partners[i]);
    let me_kernel = ScaledKernels::splat(&me.kernel);
    let approach_weight = inp.signal_approach_weight;
    let (hi, pi_rho2) = (me.h, me.p_rho2);
    let inv_rho_i = if FORM == INTERFACE { 1.0 / me.rho } else { 0.0 };
    let viscous = inp.viscosity.is_some();
    let (alpha, beta) = inp.viscosity.map_or((0.0, 0.0), |v| (v.alpha, v.beta));
    let f_i = ctx.balsara.as_ref().map_or(1.0, |f| f[i]);
    let (support_i, b_i) = match ctx.variational {
        Some((support, b)) if FORM == VARIATIONAL => (support[i], b[i]),
        _ => (0.0, [0.0; 3]),
    };
    let mut s = LaneSums {
        a: [[0.0; LANES]; 3],
        du_p: [0.0; LANES],
        du_v: [0.0; LANES],
        max_mu: [0.0; LANES],
        // The pair of a particle with itself: v_sig = 2 c_i (Monaghan 1997).
        max_signal: [2.0 * me.c; LANES],
    };
    for block in blocks {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = block.q2[l].sqrt();
        }
        // ∇_i W̄_ij = ½ [W'(r, H_i) + W'(r, H_j)] r̂_ij.
        let dwi = me_kernel.dw_dr(kind, &r);
        let dwj = block.kernel.dw_dr(kind, &r);
        let mut vij = [[0.0; LANES]; 3];
        let mut vr = [0.0; LANES];
        for l in 0..LANES {
            for k in 0..3 {
                vij[k][l] = me.v[k] - block.v[k][l];
            }
            vr[l] =
                vij[0][l] * block.r[0][l] + vij[1][l] * block.r[1][l] + vij[2][l] * block.r[2][l];
        }
        for l in 0..LANES {
            let rij = [block.r[0][l], block.r[1][l], block.r[2][l]];
            let g = 0.5 * (dwi[l] + dwj[l]) / r[l];
            let grad = [g * rij[0], g * rij[1], g * rij[2]];
            let (mj, cj) = (block.m[l], block.c[l]);
            // Approaching pairs (v_ij·r_ij < 0) raise the signal velocity by K|w_ij|.
            s.max_signal[l] =
                s.max_signal[l].max(me.c + cj - approach_weight * (vr[l] / r[l]).min(0.0));
            // Monaghan (1992) for approaching pairs; h̄ is the mean of h = H/2.
            let h_bar = 0.25 * (hi + block.h[l]);
            let mu = if viscous && vr[l] < 0.0 {
                h_bar * vr[l] / (block.q2[l] + 0.01 * h_bar * h_bar)
            } else {
                0.0
            };
            let c_bar = 0.5 * (me.c + cj);
            let rho_bar = 0.5 * (me.rho + block.rho[l]);
            let pi_ij =
                (-alpha * c_bar * mu + beta * mu * mu) / rho_bar * (0.5 * (f_i + block.balsara[l]));
            s.max_mu[l] = s.max_mu[l].max(-mu);
            let vg = vij[0][l] * grad[0] + vij[1][l] * grad[1] + vij[2][l] * grad[2];
            if FORM == VARIATIONAL {
                // Each particle's own kernel, ∇W(r, H_i) and ∇W(r, H_j), with the support
                // radii's shares γ.
                let own_i = (mj * pi_rho2 + support_i) * dwi[l];
                let sp = (own_i + mj * (block.p_rho2[l] + block.support[l] / me.m) * dwj[l]) / r[l];
                for k in 0..3 {
                    s.a[k][l] -= sp * rij[k] + mj * pi_ij * grad[k];
                }
                s.du_p[l] += own_i / r[l] * vr[l];
            } else if FORM == INTERFACE {
                // (P_i + P_j)/(ρ_i ρ_j) = (P_i/ρ_i)/ρ_j + (P_j/ρ_j)/ρ_i; du_p sums
                // V_j v_ij·∇W̄_ij, which is d ln ρ_i/dt.
                let inv_rho_j = 1.0 / block.rho[l];
                let f = mj * (pi_rho2 * inv_rho_j + block.p_rho2[l] * inv_rho_i + pi_ij);
                for k in 0..3 {
                    s.a[k][l] -= f * grad[k];
                }
                s.du_p[l] += mj * inv_rho_j * vg;
            } else {
                let f = mj * (pi_rho2 + block.p_rho2[l] + pi_ij);
                for k in 0..3 {
                    s.a[k][l] -= f * grad[k];
                }
                s.du_p[l] += mj * vg;
            }
            s.du_v[l] += 0.5 * mj * pi_ij * vg;
        }
        if FORM == VARIATIONAL && block.imbalance {
            let (wi, wj) = (me_kernel.w(kind, &r), block.kernel.w(kind, &r));
            for l in 0..LANES {
                let rij = [block.r[0][l], block.r[1][l], block.r[2][l]];
                let bj = [block.b[0][l], block.b[1][l], block.b[2][l]];
                let mj = block.m[l];
                let radial = (dot(b_i, rij) * dwi[l] - dot(bj, rij) * dwj[l]) / r[l];
                for k in 0..3 {
                    s.a[k][l] += mj * (wi[l] * b_i[k] - wj[l] * bj[k] + radial * rij[k]);
                }
                // i's share of the pair's work: its own terms of the force against v_ij.
                let b_vij = b_i[0] * vij[0][l] + b_i[1] * vij[1][l] + b_i[2] * vij[2][l];
                s.du_p[l] -= mj * (wi[l] * b_vij + dot(b_i, rij) * dwi[l] * vr[l] / r[l]);
            }
        }
    }
    s
}

/// The pair sums of particle `i` over its neighbour candidates, with the pressure terms of
/// `FORM` (one of [`SYMMETRIC`], [`VARIATIONAL`], [`INTERFACE`]), and with or without the
/// time-step limiter. Compiled once more for AVX2, chosen at run time: the lanes of
/// [`block_sums`] then run as one register (each lane rounds as the baseline build's).
#[multiversion(targets("x86_64+avx2+fma"))]
fn pair_sums<const FORM: u8, const LIMITER: bool>(
    ctx: &PairContext,
    i: usize,
    cands: &Candidates,
    scratch: &mut Scratch,
) -> Row {
    let x = &ctx.inp.tree.positions;
    let me = &ctx.partners[i];
    // The pairs within the larger support radius of the two.
    let Scratch {
        a: d2, near, pairs, ..
    } = scratch;
    gather_within(&x[i], me.h, cands, near, d2);
    let filled = fill_blocks::<LIMITER>(ctx, i, (near, d2), pairs);
    let blocks = &pairs[..filled];
    let s = ctx
        .inp
        .kernel
        .with_constant_kind(|kind| block_sums::<FORM>(ctx, i, kind, blocks));
    let total = |lanes: &Lanes| lanes.iter().sum::<f64>();
    let largest = |lanes: &Lanes| lanes.iter().copied().fold(0.0, f64::max);
    let a = [total(&s.a[0]), total(&s.a[1]), total(&s.a[2])];
    let du_p = total(&s.du_p);
    let rate = if FORM == INTERFACE { du_p } else { 0.0 };
    // The variational work is summed whole: i's terms of the force against v_ij.
    let du_p = if FORM == VARIATIONAL {
        du_p
    } else {
        me.p_rho2 * du_p
    };
    (
        a,
        du_p,
        total(&s.du_v),
        largest(&s.max_mu),
        largest(&s.max_signal),
        rate,
    )
}

/// Every active particle's row by `sums`, a monomorphised [`pair_sums`].
fn evaluate(
    ctx: &PairContext,
    node_h: &[f64],
    sums: impl Fn(&PairContext, usize, &Candidates, &mut Scratch) -> Row + Sync,
) -> Vec<Row> {
    let inp = ctx.inp;
    per_group(
        inp.tree,
        |i| inp.h_m[i],
        Some((node_h, inp.h_m)),
        inp.active,
        |i, c, s| sums(ctx, i, c, s),
    )
}

/// Evaluates the hydrodynamic accelerations and heating rates.
pub fn hydro_forces(inp: &HydroInput) -> HydroOutput {
    let node_h = inp.tree.node_max(inp.h_m);
    let balsara = match inp.viscosity {
        Some(v) if v.balsara => Some(inp.balsara.expect(
            "the Balsara switch reads every particle's factor (sph::forces::balsara_factor)",
        )),
        _ => None,
    };
    let ctx = PairContext {
        inp,
        partners: partners(inp),
        balsara,
        variational: match inp.pressure {
            PressureForm::Variational {
                support, imbalance, ..
            } => Some((support, imbalance)),
            PressureForm::Symmetric | PressureForm::Interface => None,
        },
    };
    // One pair loop for each combination of terms (fn items, statically dispatched), so
    // that the classic loop carries no test for terms it does not have.
    let rows = match (inp.pressure, inp.limiter.is_some()) {
        (PressureForm::Symmetric, false) => evaluate(&ctx, &node_h, pair_sums::<SYMMETRIC, false>),
        (PressureForm::Symmetric, true) => evaluate(&ctx, &node_h, pair_sums::<SYMMETRIC, true>),
        (PressureForm::Variational { .. }, false) => {
            evaluate(&ctx, &node_h, pair_sums::<VARIATIONAL, false>)
        }
        (PressureForm::Variational { .. }, true) => {
            evaluate(&ctx, &node_h, pair_sums::<VARIATIONAL, true>)
        }
        (PressureForm::Interface, false) => evaluate(&ctx, &node_h, pair_sums::<INTERFACE, false>),
        (PressureForm::Interface, true) => evaluate(&ctx, &node_h, pair_sums::<INTERFACE, true>),
    };
    // Released before the rows are split into the output's arrays: the peak is the larger
    // of the two pairs, not all three.
    drop(ctx);
    HydroOutput {
        acc_m_s2: rows.iter().map(|r| r.0).collect(),
        du_dt_pressure: rows.iter().map(|r| r.1).collect(),
        du_dt_viscous: rows.iter().map(|r| r.2).collect(),
        max_mu_m_s: rows.iter().map(|r| r.3).collect(),
        max_signal_m_s: rows.iter().map(|r| r.4).collect(),
        density_rate_per_s: matches!(inp.pressure, PressureForm::Interface)
            .then(|| rows.iter().map(|r| r.5).collect()),
    }
}

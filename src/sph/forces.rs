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

use super::{dot, gather_within, per_group, sub, Candidates, Scratch};
use crate::kernel::{Kernel, ScaledKernel};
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

/// Balsara factors f_i = |∇·v| / (|∇·v| + |∇×v| + 1e-4 c_i/h_i), with the SPH divergence and
/// curl of the particle's own kernel and h = H/2.
pub fn balsara_factors(inp: &HydroInput) -> Vec<f64> {
    let x = &inp.tree.positions;
    per_group(
        inp.tree,
        |range| inp.h_m[range].iter().copied().fold(0.0, f64::max),
        None,
        // Neighbours' switches enter Π_ij, so every particle's factor is needed.
        None,
        |i, cands, scratch| {
            let hi = inp.h_m[i];
            let (mut div, mut curl) = (0.0, [0.0; 3]);
            let Scratch { a: d2, near, .. } = scratch;
            gather_within(&x[i], hi, cands, near, d2);
            for (&j, &q2) in near.iter().zip(d2.iter()) {
                if q2 == 0.0 {
                    continue;
                }
                let rij = inp.tree.separation(x[i], x[j]);
                let r = q2.sqrt();
                let dw = inp.kernel.dw_dr(r, hi);
                let vij = sub(inp.velocities_m_s[i], inp.velocities_m_s[j]);
                let g = dw / r;
                div -= inp.masses_kg[j] * g * dot(vij, rij);
                curl[0] -= inp.masses_kg[j] * g * (vij[1] * rij[2] - vij[2] * rij[1]);
                curl[1] -= inp.masses_kg[j] * g * (vij[2] * rij[0] - vij[0] * rij[2]);
                curl[2] -= inp.masses_kg[j] * g * (vij[0] * rij[1] - vij[1] * rij[0]);
            }
            let rho = inp.rho_kg_m3[i];
            let div = (div / rho).abs();
            let curl = dot(curl, curl).sqrt() / rho;
            div / (div + curl + 1e-4 * inp.c_m_s[i] / (0.5 * hi))
        },
    )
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
    balsara: Option<Vec<f64>>,
    /// The variational form's γ and B.
    variational: Option<(&'a [f64], &'a [[f64; 3]])>,
}

/// The pair sums of particle `i` over its neighbour candidates, with the pressure terms of
/// `FORM` (one of [`SYMMETRIC`], [`VARIATIONAL`], [`INTERFACE`]), and with or without the
/// time-step limiter. Compiled once more for AVX2, chosen at run time (the same results:
/// see [`crate::gravity`]'s `group_fields`).
#[multiversion(targets("x86_64+avx2+fma"))]
fn pair_sums<const FORM: u8, const LIMITER: bool>(
    ctx: &PairContext,
    i: usize,
    cands: &Candidates,
    scratch: &mut Scratch,
) -> Row {
    let (inp, partners, x) = (ctx.inp, &ctx.partners, &ctx.inp.tree.positions);
    // Constant `None` in the monomorphised loops without these terms, so they vanish there.
    let limiter = if LIMITER { inp.limiter.as_ref() } else { None };
    let variational = if FORM == VARIATIONAL {
        ctx.variational
    } else {
        None
    };
    let me = &partners[i];
    let approach_weight = inp.signal_approach_weight;
    let (hi, pi_rho2) = (me.h, me.p_rho2);
    let inv_rho_i = if FORM == INTERFACE { 1.0 / me.rho } else { 0.0 };
    let (mut a, mut du_p, mut du_v, mut max_mu) = ([0.0; 3], 0.0, 0.0, 0.0f64);
    // The pair of a particle with itself: v_sig = 2 c_i (Monaghan 1997).
    let mut max_signal = 2.0 * me.c;
    // The pairs within the larger support radius of the two.
    let Scratch { a: d2, near, .. } = scratch;
    gather_within(&x[i], hi, cands, near, d2);
    for (&j, &q2) in near.iter().zip(d2.iter()) {
        if q2 == 0.0 {
            continue;
        }
        let other = &partners[j];
        if let Some(l) = limiter {
            let need = l.rungs[i].saturating_sub(LIMITER_RUNGS);
            if l.rungs[j] < need {
                l.wake[j].fetch_max(need, Ordering::Relaxed);
            }
        }
        let rij = inp.tree.separation(x[i], x[j]);
        let hj = other.h;
        let r = q2.sqrt();
        // ∇_i W̄_ij = ½ [W'(r, H_i) + W'(r, H_j)] r̂_ij.
        let dw = 0.5 * (me.kernel.dw_dr(r) + other.kernel.dw_dr(r));
        let vij = sub(me.v, other.v);
        let g = dw / r;
        let grad = [g * rij[0], g * rij[1], g * rij[2]];
        let mj = other.m;
        let pj_rho2 = other.p_rho2;
        let vr = dot(vij, rij);
        // Approaching pairs (v_ij·r_ij < 0) raise the signal velocity by K|w_ij|.
        max_signal = max_signal.max(me.c + other.c - approach_weight * (vr / r).min(0.0));
        let mut pi_ij = 0.0;
        if let Some(v) = inp.viscosity {
            if vr < 0.0 {
                // Monaghan (1992); h̄ is the mean of h = H/2.
                let h_bar = 0.25 * (hi + hj);
                let mu = h_bar * vr / (q2 + 0.01 * h_bar * h_bar);
                let c_bar = 0.5 * (me.c + other.c);
                let rho_bar = 0.5 * (me.rho + other.rho);
                pi_ij = (-v.alpha * c_bar * mu + v.beta * mu * mu) / rho_bar;
                if let Some(f) = &ctx.balsara {
                    pi_ij *= 0.5 * (f[i] + f[j]);
                }
                max_mu = max_mu.max(-mu);
            }
        }
        let vg = dot(vij, grad);
        if let Some((support, b)) = variational {
            // Each particle's own kernel, ∇W(r, H_i) and ∇W(r, H_j), with the support
            // radii's shares γ.
            let (dwi, dwj) = (me.kernel.dw_dr(r), other.kernel.dw_dr(r));
            let sp =
                ((mj * pi_rho2 + support[i]) * dwi + mj * (pj_rho2 + support[j] / me.m) * dwj) / r;
            for k in 0..3 {
                a[k] -= sp * rij[k] + mj * pi_ij * grad[k];
            }
            let (bi, bj) = (b[i], b[j]);
            if bi != [0.0; 3] || bj != [0.0; 3] {
                let (wi, wj) = (me.kernel.w(r), other.kernel.w(r));
                let radial = (dot(bi, rij) * dwi - dot(bj, rij) * dwj) / r;
                for k in 0..3 {
                    a[k] += mj * (wi * bi[k] - wj * bj[k] + radial * rij[k]);
                }
                // i's share of the pair's work: its own terms of the force against v_ij.
                du_p -= mj * (wi * dot(bi, vij) + dot(bi, rij) * dwi * vr / r);
            }
            du_p += (mj * pi_rho2 + support[i]) * dwi / r * vr;
        } else if FORM == INTERFACE {
            // (P_i + P_j)/(ρ_i ρ_j) = (P_i/ρ_i)/ρ_j + (P_j/ρ_j)/ρ_i; du_p sums
            // V_j v_ij·∇W̄_ij, which is d ln ρ_i/dt. 1/ρ_j is divided here rather than
            // kept in `Partner`, whose size the classic loop's loads pay for (+5 % of its
            // time with the field, `gi sim examples/cost/planet.toml` classic, perf).
            let inv_rho_j = 1.0 / other.rho;
            let s = mj * (pi_rho2 * inv_rho_j + pj_rho2 * inv_rho_i + pi_ij);
            for k in 0..3 {
                a[k] -= s * grad[k];
            }
            du_p += mj * inv_rho_j * vg;
        } else {
            let s = mj * (pi_rho2 + pj_rho2 + pi_ij);
            for k in 0..3 {
                a[k] -= s * grad[k];
            }
            du_p += mj * vg;
        }
        du_v += 0.5 * mj * pi_ij * vg;
    }
    let rate = if FORM == INTERFACE { du_p } else { 0.0 };
    // The variational work is summed whole: i's terms of the force against v_ij.
    let du_p = if FORM == VARIATIONAL {
        du_p
    } else {
        pi_rho2 * du_p
    };
    (a, du_p, du_v, max_mu, max_signal, rate)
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
        |range| inp.h_m[range].iter().copied().fold(0.0, f64::max),
        Some((node_h, inp.h_m)),
        inp.active,
        |i, c, s| sums(ctx, i, c, s),
    )
}

/// Evaluates the hydrodynamic accelerations and heating rates.
pub fn hydro_forces(inp: &HydroInput) -> HydroOutput {
    let node_h = inp.tree.node_max(inp.h_m);
    let balsara = match inp.viscosity {
        Some(v) if v.balsara => Some(balsara_factors(inp)),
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

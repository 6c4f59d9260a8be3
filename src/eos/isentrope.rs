//! Isentrope tables for the entropy-conserving scheme ISPH (the paper's §4, Figs. 6–7), of a
//! Tillotson material or a tabulated one ([`IsentropeTable::for_material`]).
//!
//! An isentrope is labelled by v, its specific energy at the reference density ρ0, and
//! follows du/dρ = P(ρ, u)/ρ² (eq. 13, with the pressure the dynamics uses: tension floored),
//! so v = 0 is the cold curve. The table holds u and du/d ln ρ on a grid of
//! [`DENSITY_NODES`] densities, log-spaced over [`DENSITY_RANGE`] × ρ0, and [`LABEL_NODES`]
//! labels spaced uniformly in s = ln(1 + v/v_c) over [0, v_max], v_c = [`LABEL_SCALE_OVER_US`]
//! u_s, with natural cubic-spline second derivatives in s. The coordinate is linear near the
//! cold curve (where isentropes bend most) and logarithmic for hot states: hot vapour
//! expanded far below ρ0 lies on an isentrope whose u at ρ0 is larger by (ρ0/ρ)^a (the
//! expanded Tillotson state is an ideal gas with γ − 1 = a), so the labels a day-long impact
//! needs span many decades. u(ρ, v) is the spline in s at the two neighbouring density nodes,
//! joined by a cubic Hermite in ln ρ. A particle's label is the Brent root of u(ρ, s) = u in
//! s ∈ [0, 1].
//! The interpolation error against direct integration is measured in the tests over
//! 1e-11..25 ρ0 and labels 1e-3 u_s..v_max: 6e-5 relative for granite, 2e-4 for iron. Two
//! kinks of u(ρ, v) are resolved only to first order and bounded on their own: where an
//! isentrope meets the tension floor just below ρ0 on low isentropes (7e-4 granite, 1.8e-3
//! iron), and far below ρ0 where hot isentropes descend to u_s' and freeze there, because
//! region III's pressure just below u_s' is floored tension (6e-5 granite, 6.4e-3 iron).
//! Kink-aware nodes are the known improvement.

use super::cold_curve::integrate_isentrope;
use super::{Eos, MaterialEos, TabulatedEos, TillotsonEos};
use rayon::prelude::*;

/// Density nodes of the table (about 100 per decade of density).
pub const DENSITY_NODES: usize = 1400;
/// Label nodes of the table.
pub const LABEL_NODES: usize = 600;
/// v_c / u_s: below this label the label coordinate is linear in v, above it logarithmic.
pub const LABEL_SCALE_OVER_US: f64 = 1e-3;
/// Densities tabulated, as multiples of ρ0: down to the SPH density of a lone particle far
/// out in a day-long impact (80 neighbours spread over ~1e9 m gives ~1e-10 ρ0), since
/// ejecta expanding into vacuum must stay on their isentropes.
pub const DENSITY_RANGE: (f64, f64) = (1e-12, 30.0);
/// RK4 steps between density nodes.
const SUBSTEPS: usize = 8;
/// v_c (J/kg) of a tabulated material's labels: the label coordinate is linear below it, as
/// Tillotson's is below 1e-3 u_s (granite: 3.5e3 J/kg).
const TABLE_LABEL_SCALE_J_KG: f64 = 3.5e3;

/// The isentrope table of one material.
#[derive(Debug, Clone)]
pub struct IsentropeTable {
    x_lo: f64,
    dx: f64,
    v_max: f64,
    /// v_c (J/kg) and ln(1 + v_max/v_c): the label coordinate is s = ln(1 + v/v_c) divided by
    /// the latter, uniform in [0, 1] at the nodes.
    v_c: f64,
    s_span: f64,
    ds: f64,
    /// u and du/d ln ρ at [density][label], and their second derivatives in s.
    u: Vec<f64>,
    du: Vec<f64>,
    u_ss: Vec<f64>,
    du_ss: Vec<f64>,
}

/// Second derivatives of the natural cubic spline through `y` at uniform spacing `h`.
fn spline_second_derivatives(y: &[f64], h: f64) -> Vec<f64> {
    let n = y.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Thomas algorithm for the tridiagonal system h/6 m_{i-1} + 2h/3 m_i + h/6 m_{i+1} = Δ²y/h.
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let rhs = (y[i + 1] - 2.0 * y[i] + y[i - 1]) / h;
        let denom = 2.0 * h / 3.0 - h / 6.0 * c[i - 1];
        c[i] = (h / 6.0) / denom;
        d[i] = (rhs - h / 6.0 * d[i - 1]) / denom;
    }
    for i in (1..n - 1).rev() {
        m[i] = d[i] - c[i] * m[i + 1];
    }
    m
}

/// The natural cubic spline through `y` (second derivatives `m`, spacing `h`) at `t` ∈ [0, n−1]·h.
/// Inlined, so the unused slope is never computed.
#[inline(always)]
fn spline_eval(y: &[f64], m: &[f64], h: f64, t: f64) -> f64 {
    spline_eval_with_slope(y, m, h, t).0
}

/// The spline of [`spline_eval`] and its slope dy/dt at `t`.
#[inline(always)]
fn spline_eval_with_slope(y: &[f64], m: &[f64], h: f64, t: f64) -> (f64, f64) {
    let k = ((t / h).floor() as usize).min(y.len() - 2);
    let a = (k as f64 + 1.0) - t / h;
    let b = 1.0 - a;
    let value = a * y[k]
        + b * y[k + 1]
        + ((a * a * a - a) * m[k] + (b * b * b - b) * m[k + 1]) * h * h / 6.0;
    let slope = (y[k + 1] - y[k]) / h
        + ((1.0 - 3.0 * a * a) * m[k] + (3.0 * b * b - 1.0) * m[k + 1]) * h / 6.0;
    (value, slope)
}

/// Newton iterations [`IsentropeTable::relabel`] takes before it falls back to Brent.
const RELABEL_NEWTON_ITERATIONS: usize = 8;
/// The label coordinate's convergence (the precision Brent is asked for in `label`).
const LABEL_COORDINATE_TOLERANCE: f64 = 1e-14;

impl IsentropeTable {
    /// The isentropes of `eos`'s material, with labels up to `label_max_over_us2` × u_s'
    /// for a Tillotson material and up to the table's hottest state at ρ0 for a table.
    pub fn for_material(eos: &MaterialEos, label_max_over_us2: f64) -> Self {
        match eos {
            MaterialEos::Tillotson(t) => Self::new(t, label_max_over_us2 * t.params().us2_j_kg),
            MaterialEos::Table(t) => Self::of_table(t),
        }
    }

    /// Tabulates isentropes of `eos` with labels from 0 to `v_max` (J/kg).
    pub fn new(eos: &TillotsonEos, v_max: f64) -> Self {
        let v_c = LABEL_SCALE_OVER_US * eos.params().us_j_kg;
        Self::integrate(eos, eos.params().rho0_kg_m3, v_c, v_max)
    }

    /// The isentropes of a table, integrated as Tillotson's are from the pressure the
    /// dynamics uses (eq. 13), so that the work the pressure force does is what the labels
    /// take. They are not the level sets of the table's own entropy: where a table's
    /// pressure is clipped at zero just below ρ0 (ANEOS forsterite at 850 K), its isentropes
    /// leave the adiabats by up to 10 % in u (at 0.9 ρ0), which the pressure force would not
    /// pay for. Above ρ0 the two agree to ~1e-4 in u. Labels reach the table's hottest state
    /// at ρ0.
    pub fn of_table(eos: &TabulatedEos) -> Self {
        let rho0 = eos.material().rho0_kg_m3;
        let v_max = eos.table().energy_range(rho0).1;
        Self::integrate(eos, rho0, TABLE_LABEL_SCALE_J_KG, v_max)
    }

    /// Isentropes of `eos` labelled by u at `rho0` from 0 to `v_max` (J/kg), the label
    /// coordinate linear below `v_c` (J/kg) and logarithmic above.
    fn integrate<E: Eos + Sync>(eos: &E, rho0: f64, v_c: f64, v_max: f64) -> Self {
        let (lo, hi) = DENSITY_RANGE;
        let x_lo = (lo * rho0).ln();
        let dx = (hi / lo).ln() / (DENSITY_NODES - 1) as f64;
        let s_span = (v_max / v_c).ln_1p();
        let ds = 1.0 / (LABEL_NODES - 1) as f64;
        let rho_at = |i: usize| (x_lo + i as f64 * dx).exp();
        // The node nearest ρ0 starts each integration.
        let i0 = ((rho0.ln() - x_lo) / dx).round() as usize;
        // One isentrope per label, integrated outwards from ρ0 node by node; independent, so
        // built in parallel.
        let columns: Vec<Vec<f64>> = (0..LABEL_NODES)
            .into_par_iter()
            .map(|k| {
                let v = v_c * (k as f64 * ds * s_span).exp_m1();
                let mut col = vec![0.0; DENSITY_NODES];
                col[i0] = integrate_isentrope(eos, rho0, v, rho_at(i0), SUBSTEPS);
                for i in i0 + 1..DENSITY_NODES {
                    col[i] =
                        integrate_isentrope(eos, rho_at(i - 1), col[i - 1], rho_at(i), SUBSTEPS);
                }
                for i in (0..i0).rev() {
                    col[i] =
                        integrate_isentrope(eos, rho_at(i + 1), col[i + 1], rho_at(i), SUBSTEPS);
                }
                col
            })
            .collect();
        let mut u = vec![0.0; DENSITY_NODES * LABEL_NODES];
        let mut du = vec![0.0; DENSITY_NODES * LABEL_NODES];
        for (k, col) in columns.iter().enumerate() {
            for (i, &ui) in col.iter().enumerate() {
                let rho = rho_at(i);
                u[i * LABEL_NODES + k] = ui;
                du[i * LABEL_NODES + k] = eos.pressure(rho, ui) / rho;
            }
        }
        let mut u_ss = vec![0.0; u.len()];
        let mut du_ss = vec![0.0; du.len()];
        for i in 0..DENSITY_NODES {
            let row = i * LABEL_NODES..(i + 1) * LABEL_NODES;
            u_ss[row.clone()].copy_from_slice(&spline_second_derivatives(&u[row.clone()], ds));
            du_ss[row.clone()].copy_from_slice(&spline_second_derivatives(&du[row.clone()], ds));
        }
        IsentropeTable {
            x_lo,
            dx,
            v_max,
            v_c,
            s_span,
            ds,
            u,
            du,
            u_ss,
            du_ss,
        }
    }

    /// The largest label tabulated (J/kg).
    pub fn v_max(&self) -> f64 {
        self.v_max
    }

    /// The tabulated density range (kg/m³).
    pub fn density_range(&self) -> (f64, f64) {
        (
            self.x_lo.exp(),
            (self.x_lo + (DENSITY_NODES - 1) as f64 * self.dx).exp(),
        )
    }

    /// The label coordinate s ∈ [0, 1] of label v (J/kg).
    fn coordinate(&self, v: f64) -> f64 {
        (v / self.v_c).ln_1p() / self.s_span
    }

    /// The label v (J/kg) at coordinate s.
    fn label_at(&self, s: f64) -> f64 {
        self.v_c * (s * self.s_span).exp_m1()
    }

    /// u(ρ, v) in J/kg; `None` outside the table (the caller must not extrapolate silently).
    pub fn energy(&self, rho: f64, v: f64) -> Option<f64> {
        if !(0.0..=self.v_max).contains(&v) {
            return None;
        }
        self.energy_at(rho, self.coordinate(v).min(1.0))
    }

    /// u (J/kg) at density ρ and label coordinate s ∈ [0, 1]; `None` outside the densities.
    fn energy_at(&self, rho: f64, s: f64) -> Option<f64> {
        let (i, w) = self.density_cell(rho)?;
        let at = |i: usize| {
            let row = i * LABEL_NODES..(i + 1) * LABEL_NODES;
            (
                spline_eval(&self.u[row.clone()], &self.u_ss[row.clone()], self.ds, s),
                spline_eval(&self.du[row.clone()], &self.du_ss[row], self.ds, s),
            )
        };
        Some(self.hermite(w, at(i), at(i + 1)))
    }

    /// u (J/kg) and ∂u/∂s at density ρ and label coordinate s; `None` outside the densities.
    fn energy_and_slope_at(&self, rho: f64, s: f64) -> Option<(f64, f64)> {
        let (i, w) = self.density_cell(rho)?;
        let at = |i: usize| {
            let row = i * LABEL_NODES..(i + 1) * LABEL_NODES;
            (
                spline_eval_with_slope(&self.u[row.clone()], &self.u_ss[row.clone()], self.ds, s),
                spline_eval_with_slope(&self.du[row.clone()], &self.du_ss[row], self.ds, s),
            )
        };
        let (((u0, us0), (d0, ds0)), ((u1, us1), (d1, ds1))) = (at(i), at(i + 1));
        // The Hermite blend in ln ρ is linear in the node values, so ∂/∂s blends the slopes.
        Some((
            self.hermite(w, (u0, d0), (u1, d1)),
            self.hermite(w, (us0, ds0), (us1, ds1)),
        ))
    }

    /// The density cell of ρ (its lower node) and the fraction w ∈ [0, 1] across it.
    fn density_cell(&self, rho: f64) -> Option<(usize, f64)> {
        let t = (rho.ln() - self.x_lo) / self.dx;
        if !(0.0..=(DENSITY_NODES - 1) as f64).contains(&t) {
            return None;
        }
        let i = (t.floor() as usize).min(DENSITY_NODES - 2);
        Some((i, t - i as f64))
    }

    /// The cubic Hermite in ln ρ between two nodes' (u, du/d ln ρ), at fraction w.
    fn hermite(&self, w: f64, (u0, d0): (f64, f64), (u1, d1): (f64, f64)) -> f64 {
        let (w2, w3) = (w * w, w * w * w);
        (2.0 * w3 - 3.0 * w2 + 1.0) * u0
            + (w3 - 2.0 * w2 + w) * self.dx * d0
            + (-2.0 * w3 + 3.0 * w2) * u1
            + (w3 - w2) * self.dx * d1
    }

    /// The label v of the isentrope through (ρ, u): Brent's root of u(ρ, s) = u on s ∈
    /// [0, 1]. `None` when (ρ, u) lies outside the table (beyond v_max, or below the cold
    /// curve, which ISPH never produces but a classic run or a bad initial state may).
    pub fn label(&self, rho: f64, u: f64) -> Option<f64> {
        let f = |s: f64| self.energy_at(rho, s).map_or(f64::NAN, |e| e - u);
        let (f0, f1) = (f(0.0), f(1.0));
        if !(f0 <= 0.0 && f1 >= 0.0) {
            return None;
        }
        if f0 == 0.0 {
            return Some(0.0);
        }
        crate::roots::brent(f, 0.0, 1.0, LABEL_COORDINATE_TOLERANCE).map(|s| self.label_at(s))
    }

    /// As [`IsentropeTable::label`], starting from `near` (J/kg), the label of a state close
    /// to (ρ, u) (the particle's label before viscous heating moved it): Newton's method in
    /// the label coordinate, where u(ρ, s) is a C² spline increasing in s, converges in two
    /// or three steps; Brent over the whole table is the fallback when it does not.
    pub fn relabel(&self, rho: f64, u: f64, near: f64) -> Option<f64> {
        let mut s = self.coordinate(near.clamp(0.0, self.v_max));
        for _ in 0..RELABEL_NEWTON_ITERATIONS {
            let (e, slope) = self.energy_and_slope_at(rho, s)?;
            let next = s - (e - u) / slope;
            if !(slope > 0.0 && (0.0..=1.0).contains(&next)) {
                break;
            }
            if (next - s).abs() <= LABEL_COORDINATE_TOLERANCE * next.max(s) || e == u {
                return Some(self.label_at(next));
            }
            s = next;
        }
        self.label(rho, u)
    }
}

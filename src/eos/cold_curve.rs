//! The cold curve u_c(ρ): the isentrope through (ρ0, u = 0), du/dρ = P(ρ, u)/ρ² (eq. 13),
//! integrated in both directions with the pressure the dynamics uses, i.e. with tension set
//! to zero. Integrating the raw tension instead would make cold expanded material gain energy
//! (u_c > 0 below ρ0) from a force the SPH equations never apply, and would put a warm surface
//! (granite at 1e5 Pa and 2000 K) near 1.4e3 kg/m³ instead of ≈1.7e3 kg/m³, the densest
//! root of P(ρ, T) = 1e5 Pa at 2000 K. For the Table A1 materials the floored curve is
//! u_c = 0 below ρ0.
//!
//! It is tabulated once per material on a grid uniform in ln ρ (300 nodes a decade, from
//! 1e-4 ρ0 to 1e2 ρ0) storing u and du/d ln ρ = P/ρ, and evaluated by cubic Hermite
//! interpolation; the interpolation error is measured in the tests (below 1e-9 of the cold
//! energy scale). Outside the table the curve is integrated directly from the nearest end, so
//! no density is clamped.

use super::{Eos, TillotsonEos};

/// Nodes per decade of density.
const NODES_PER_DECADE: f64 = 300.0;
/// Decades tabulated below ρ0.
const DECADES_BELOW: f64 = 4.0;
/// Decades tabulated above ρ0.
const DECADES_ABOVE: f64 = 2.0;
/// RK4 sub-steps per table interval.
const SUBSTEPS: usize = 4;

/// Integrates the isentrope du/d ln ρ = P(ρ, u)/ρ from (ρ_from, u_from) to ρ_to with `steps`
/// classical Runge–Kutta steps in ln ρ, using the floored Tillotson pressure. Returns u (J/kg).
pub fn integrate_isentrope<E: Eos + ?Sized>(
    eos: &E,
    rho_from: f64,
    u_from: f64,
    rho_to: f64,
    steps: usize,
) -> f64 {
    let rhs = |x: f64, u: f64| {
        let rho = x.exp();
        eos.pressure(rho, u) / rho
    };
    let (x0, x1) = (rho_from.ln(), rho_to.ln());
    let h = (x1 - x0) / steps as f64;
    let mut u = u_from;
    for k in 0..steps {
        let x = x0 + k as f64 * h;
        let k1 = rhs(x, u);
        let k2 = rhs(x + 0.5 * h, u + 0.5 * h * k1);
        let k3 = rhs(x + 0.5 * h, u + 0.5 * h * k2);
        let k4 = rhs(x + h, u + h * k3);
        u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    u
}

/// A tabulated cold curve of one material.
#[derive(Debug, Clone)]
pub struct ColdCurve {
    /// ln of the lowest tabulated density (ln kg/m³).
    x_lo: f64,
    /// Spacing in ln ρ.
    dx: f64,
    /// u_c at the nodes (J/kg).
    u: Vec<f64>,
    /// du_c/d ln ρ = P/ρ at the nodes (J/kg).
    du_dx: Vec<f64>,
}

impl ColdCurve {
    /// A placeholder without nodes, replaced at once by [`ColdCurve::tabulate`].
    pub(super) fn empty() -> Self {
        ColdCurve {
            x_lo: 0.0,
            dx: 1.0,
            u: Vec::new(),
            du_dx: Vec::new(),
        }
    }

    /// Tabulates the cold curve of `eos`, starting exactly at ρ0 and integrating outwards.
    pub(super) fn tabulate(eos: &TillotsonEos) -> Self {
        let rho0 = eos.params().rho0_kg_m3;
        let dx = std::f64::consts::LN_10 / NODES_PER_DECADE;
        let n_below = (DECADES_BELOW * NODES_PER_DECADE).round() as usize;
        let n_above = (DECADES_ABOVE * NODES_PER_DECADE).round() as usize;
        let x0 = rho0.ln();
        let x_lo = x0 - n_below as f64 * dx;
        let n = n_below + n_above + 1;
        let mut u = vec![0.0; n];
        for (from, to) in [(n_below, 0usize), (n_below, n - 1)] {
            let dir: isize = if to > from { 1 } else { -1 };
            let mut i = from as isize;
            while i != to as isize {
                let next = i + dir;
                let rho_a = (x_lo + i as f64 * dx).exp();
                let rho_b = (x_lo + next as f64 * dx).exp();
                u[next as usize] = integrate_isentrope(eos, rho_a, u[i as usize], rho_b, SUBSTEPS);
                i = next;
            }
        }
        let du_dx = u
            .iter()
            .enumerate()
            .map(|(i, &ui)| {
                let rho = (x_lo + i as f64 * dx).exp();
                eos.pressure(rho, ui) / rho
            })
            .collect();
        ColdCurve { x_lo, dx, u, du_dx }
    }

    /// The tabulated density range (kg/m³).
    pub fn density_range(&self) -> (f64, f64) {
        (
            self.x_lo.exp(),
            (self.x_lo + (self.u.len() - 1) as f64 * self.dx).exp(),
        )
    }

    /// u_c(ρ) in J/kg: cubic Hermite interpolation inside the table, direct integration from
    /// the nearest end outside it.
    pub fn energy(&self, rho_kg_m3: f64, eos: &TillotsonEos) -> f64 {
        let x = rho_kg_m3.ln();
        let t = (x - self.x_lo) / self.dx;
        let last = self.u.len() - 1;
        if t < 0.0 || t > last as f64 {
            let i = if t < 0.0 { 0 } else { last };
            let rho_edge = (self.x_lo + i as f64 * self.dx).exp();
            let steps = ((x - self.x_lo - i as f64 * self.dx).abs() / self.dx).ceil() as usize;
            return integrate_isentrope(
                eos,
                rho_edge,
                self.u[i],
                rho_kg_m3,
                SUBSTEPS * steps.max(1),
            );
        }
        let i = (t.floor() as usize).min(last - 1);
        let s = t - i as f64;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        h00 * self.u[i]
            + h10 * self.dx * self.du_dx[i]
            + h01 * self.u[i + 1]
            + h11 * self.dx * self.du_dx[i + 1]
    }
}

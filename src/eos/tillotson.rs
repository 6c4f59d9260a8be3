//! The Tillotson equation of state (Tillotson 1962; the paper's Appendix A, eqs. A1–A3).
//!
//! The sound speed is c² = ∂P/∂ρ|_u + (P/ρ²) ∂P/∂u|_ρ (eq. B1) from the analytic partial
//! derivatives of A1, A2 and of the mixture A3 itself. Eq. B8 as printed swaps the weights of
//! A3, so region III is differentiated here from A3 directly.

use super::{ColdCurve, Eos, EosState, Region, Tillotson};

/// The default minimum sound speed (m/s), used where the pressure was floored to zero or
/// c² ≤ 0, so that time steps and viscosity stay defined. It is small against any condensed
/// sound speed (granite: √(A/ρ0) ≈ 2.6 km/s) so it never limits a resolved flow; change it with
/// [`TillotsonEos::with_min_sound_speed`].
pub const DEFAULT_MIN_SOUND_SPEED_M_S: f64 = 1.0;

/// Raw (unfloored) pressure and its partial derivatives at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureDerivatives {
    /// Pressure (Pa), possibly negative (tension).
    pub p: f64,
    /// ∂P/∂ρ at constant u (m²/s²).
    pub dp_drho: f64,
    /// ∂P/∂u at constant ρ (kg/m³).
    pub dp_du: f64,
}

impl PressureDerivatives {
    /// c² = ∂P/∂ρ|_u + (P/ρ²) ∂P/∂u|_ρ (eq. B1), in m²/s².
    pub fn sound_speed_squared(&self, rho: f64) -> f64 {
        self.dp_drho + self.p / (rho * rho) * self.dp_du
    }
}

/// Intermediate terms of one state shared by eqs. A1 and A2.
struct Common {
    rho: f64,
    u: f64,
    eta: f64,
    mu: f64,
    inv_u0_eta2: f64,
    omega: f64,
    inv_omega: f64,
    b_over_omega2: f64,
}

/// The Tillotson EOS of one material, with its tabulated cold curve.
#[derive(Debug, Clone)]
pub struct TillotsonEos {
    params: Tillotson,
    min_sound_speed_m_s: f64,
    cold: ColdCurve,
}

impl TillotsonEos {
    /// Builds the EOS and tabulates its cold curve (a few hundred microseconds). The minimum
    /// sound speed is the material's own where it sets one, else the default.
    pub fn new(params: Tillotson) -> Self {
        let mut eos = TillotsonEos {
            min_sound_speed_m_s: params
                .min_sound_speed_m_s
                .unwrap_or(DEFAULT_MIN_SOUND_SPEED_M_S),
            params,
            cold: ColdCurve::empty(),
        };
        eos.cold = ColdCurve::tabulate(&eos);
        eos
    }

    /// Sets the minimum sound speed (m/s) used where the pressure is floored or c² ≤ 0.
    pub fn with_min_sound_speed(mut self, c_min_m_s: f64) -> Self {
        self.min_sound_speed_m_s = c_min_m_s;
        self
    }

    /// The material constants.
    pub fn params(&self) -> &Tillotson {
        &self.params
    }

    /// The minimum sound speed (m/s).
    pub fn min_sound_speed(&self) -> f64 {
        self.min_sound_speed_m_s
    }

    /// The tabulated cold curve.
    pub fn cold_curve(&self) -> &ColdCurve {
        &self.cold
    }

    /// The terms A1 and A2 share, computed once per state.
    fn common(&self, rho: f64, u: f64) -> Common {
        let m = &self.params;
        let eta = rho / m.rho0_kg_m3;
        let inv_u0_eta2 = 1.0 / (m.u0_j_kg * eta * eta);
        let omega = u * inv_u0_eta2 + 1.0;
        let inv_omega = 1.0 / omega;
        Common {
            rho,
            u,
            eta,
            mu: eta - 1.0,
            inv_u0_eta2,
            omega,
            inv_omega,
            b_over_omega2: m.b * inv_omega * inv_omega,
        }
    }

    /// The condensed form P_c (eq. A1) with its partial derivatives.
    /// ∂ω/∂ρ|_u = −2(ω − 1)/ρ and ∂ω/∂u|_ρ = 1/(u0 η²).
    fn condensed(&self, c: &Common) -> PressureDerivatives {
        let m = &self.params;
        let (rho, u, mu) = (c.rho, c.u, c.mu);
        let g = m.a + m.b * c.inv_omega;
        let p = g * u * rho + m.a_pa * mu + m.b_pa * mu * mu;
        let dp_drho = g * u
            + 2.0 * c.b_over_omega2 * u * (c.omega - 1.0)
            + (m.a_pa + 2.0 * m.b_pa * mu) / m.rho0_kg_m3;
        let dp_du = g * rho - c.b_over_omega2 * u * rho * c.inv_u0_eta2;
        self.tapered(c.eta, PressureDerivatives { p, dp_drho, dp_du })
    }

    /// SWIFT's taper of P_c in expansion (`eta_min`, `eta_zero`; its water and ice): P_c·f(η)
    /// with f rising linearly from 0 at η_zero to 1 at η_min, differentiated with it.
    fn tapered(&self, eta: f64, d: PressureDerivatives) -> PressureDerivatives {
        let m = &self.params;
        if eta >= m.eta_min {
            return d;
        }
        if eta < m.eta_zero {
            return PressureDerivatives {
                p: 0.0,
                dp_drho: 0.0,
                dp_du: 0.0,
            };
        }
        let span = m.eta_min - m.eta_zero;
        let f = (eta - m.eta_zero) / span;
        PressureDerivatives {
            p: d.p * f,
            dp_drho: d.dp_drho * f + d.p / (span * m.rho0_kg_m3),
            dp_du: d.dp_du * f,
        }
    }

    /// The expanded (vapour) form P_e (eq. A2) with its partial derivatives.
    /// z = 1/η − 1, so dz/dρ = −(z + 1)/ρ.
    fn expanded(&self, c: &Common) -> PressureDerivatives {
        let m = &self.params;
        let (rho, u, mu) = (c.rho, c.u, c.mu);
        let z = 1.0 / c.eta - 1.0;
        let dz_drho = -(z + 1.0) / rho;
        let e_alpha = (-m.alpha * z).exp();
        let e_beta = (-m.beta * z * z).exp();
        let q = m.b * u * rho * c.inv_omega + m.a_pa * mu * e_alpha;
        let dq_drho = m.b * u * c.inv_omega
            + 2.0 * c.b_over_omega2 * u * (c.omega - 1.0)
            + m.a_pa * e_alpha / m.rho0_kg_m3
            - m.a_pa * mu * e_alpha * m.alpha * dz_drho;
        let dq_du = m.b * rho * c.inv_omega - c.b_over_omega2 * u * rho * c.inv_u0_eta2;
        let p = m.a * u * rho + q * e_beta;
        let dp_drho = m.a * u + e_beta * (dq_drho - q * 2.0 * m.beta * z * dz_drho);
        let dp_du = m.a * rho + e_beta * dq_du;
        PressureDerivatives { p, dp_drho, dp_du }
    }

    /// The raw pressure of the region the state lies in, with its analytic derivatives; no
    /// floor applied. Used for the sound speed and for integrating isentropes.
    pub fn raw(&self, rho: f64, u: f64) -> PressureDerivatives {
        let m = &self.params;
        let common = self.common(rho, u);
        match m.region(rho, u) {
            Region::I | Region::II => self.condensed(&common),
            Region::IV => self.expanded(&common),
            Region::III => {
                // eq. A3: P = [P_e (u − u_s) + P_c (u_s' − u)] / (u_s' − u_s).
                let c = self.condensed(&common);
                let e = self.expanded(&common);
                let inv = 1.0 / (m.us2_j_kg - m.us_j_kg);
                let we = (u - m.us_j_kg) * inv;
                let wc = (m.us2_j_kg - u) * inv;
                PressureDerivatives {
                    p: e.p * we + c.p * wc,
                    dp_drho: e.dp_drho * we + c.dp_drho * wc,
                    dp_du: e.dp_du * we + c.dp_du * wc + (e.p - c.p) * inv,
                }
            }
        }
    }
}

impl Eos for TillotsonEos {
    fn state(&self, rho_kg_m3: f64, u_j_kg: f64) -> EosState {
        let raw = self.raw(rho_kg_m3, u_j_kg);
        // Tension is set to the floor (zero for the paper's materials): the material is treated
        // as fragmented droplets moving under gravity only (Melosh 1989; the paper's
        // Appendix A).
        if raw.p < self.params.p_min_pa {
            return EosState {
                pressure_pa: self.params.p_min_pa,
                sound_speed_m_s: self.min_sound_speed_m_s,
                pressure_floored: true,
                sound_speed_floored: true,
                off_table: false,
            };
        }
        let c2 = raw.sound_speed_squared(rho_kg_m3);
        let c_min2 = self.min_sound_speed_m_s * self.min_sound_speed_m_s;
        EosState {
            pressure_pa: raw.p,
            sound_speed_m_s: c2.max(c_min2).sqrt(),
            pressure_floored: false,
            sound_speed_floored: c2 <= c_min2,
            off_table: false,
        }
    }

    fn pressure(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        self.raw(rho_kg_m3, u_j_kg).p.max(self.params.p_min_pa)
    }

    fn cold_energy(&self, rho_kg_m3: f64) -> f64 {
        self.cold.energy(rho_kg_m3, self)
    }

    fn temperature(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        (u_j_kg - self.cold_energy(rho_kg_m3)) / self.params.cv_j_kg_k
    }

    fn energy_at_temperature(&self, rho_kg_m3: f64, t_k: f64) -> f64 {
        self.cold_energy(rho_kg_m3) + self.params.cv_j_kg_k * t_k
    }

    fn region(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<Region> {
        Some(self.params.region(rho_kg_m3, u_j_kg))
    }

    fn pressure_derivatives(&self, rho_kg_m3: f64, u_j_kg: f64) -> PressureDerivatives {
        self.raw(rho_kg_m3, u_j_kg)
    }

    fn pressure_floor_pa(&self) -> f64 {
        self.params.p_min_pa
    }

    /// T = (u − u_c(ρ))/c_v, so an isotherm runs parallel to the cold curve, whose slope is
    /// P(ρ, u_c)/ρ² (eq. 13 along the isentrope through (ρ0, 0)), and (∂u/∂T)_ρ = c_v.
    fn temperature_law_slope(&self, rho_kg_m3: f64, u_j_kg: f64, exponent: f64) -> f64 {
        let u_c = self.cold_energy(rho_kg_m3);
        let isotherm = self.pressure(rho_kg_m3, u_c) / (rho_kg_m3 * rho_kg_m3);
        isotherm + exponent * (u_j_kg - u_c) / rho_kg_m3
    }
}

//! The ideal gas P = (γ − 1) ρ u, for tests and hydro validation (Sod tubes, Sedov blasts).

use super::{Eos, EosState, PressureDerivatives, Region};

/// An ideal gas with adiabatic index γ and specific heat c_v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealGas {
    /// Adiabatic index γ = c_p/c_v (dimensionless, > 1).
    pub gamma: f64,
    /// Specific heat at constant volume (J/kg/K), only used for temperatures.
    pub cv_j_kg_k: f64,
}

impl IdealGas {
    /// An ideal gas; γ must exceed 1 and c_v must be positive.
    pub fn new(gamma: f64, cv_j_kg_k: f64) -> Result<Self, String> {
        if !(gamma.is_finite() && gamma > 1.0) {
            return Err(format!("ideal gas: gamma must be > 1, got {gamma}"));
        }
        if !(cv_j_kg_k.is_finite() && cv_j_kg_k > 0.0) {
            return Err(format!(
                "ideal gas: c_v must be > 0 J/kg/K, got {cv_j_kg_k}"
            ));
        }
        Ok(IdealGas { gamma, cv_j_kg_k })
    }
}

impl Eos for IdealGas {
    fn state(&self, rho_kg_m3: f64, u_j_kg: f64) -> EosState {
        let p = (self.gamma - 1.0) * rho_kg_m3 * u_j_kg;
        let c2 = self.gamma * (self.gamma - 1.0) * u_j_kg;
        EosState {
            pressure_pa: p.max(0.0),
            sound_speed_m_s: c2.max(0.0).sqrt(),
            pressure_floored: p < 0.0,
            sound_speed_floored: c2 <= 0.0,
            off_table: false,
        }
    }

    fn cold_energy(&self, _rho_kg_m3: f64) -> f64 {
        0.0
    }

    fn temperature(&self, _rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        u_j_kg / self.cv_j_kg_k
    }

    fn energy_at_temperature(&self, _rho_kg_m3: f64, t_k: f64) -> f64 {
        self.cv_j_kg_k * t_k
    }

    fn region(&self, _rho_kg_m3: f64, _u_j_kg: f64) -> Option<Region> {
        None
    }

    fn pressure_derivatives(&self, rho_kg_m3: f64, u_j_kg: f64) -> PressureDerivatives {
        PressureDerivatives {
            p: (self.gamma - 1.0) * rho_kg_m3 * u_j_kg,
            dp_drho: (self.gamma - 1.0) * u_j_kg,
            dp_du: (self.gamma - 1.0) * rho_kg_m3,
        }
    }

    /// u = c_v T whatever the density, so du/dρ = c_v α T/ρ = α u/ρ.
    fn temperature_law_slope(&self, rho_kg_m3: f64, u_j_kg: f64, exponent: f64) -> f64 {
        exponent * u_j_kg / rho_kg_m3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sound_speed_is_gamma_p_over_rho() {
        let g = IdealGas::new(5.0 / 3.0, 1000.0).unwrap();
        let s = g.state(2.0, 3.0e5);
        let expected = (g.gamma * s.pressure_pa / 2.0).sqrt();
        assert!((s.sound_speed_m_s - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn rejects_gamma_of_one() {
        assert!(IdealGas::new(1.0, 1000.0).is_err());
    }
}

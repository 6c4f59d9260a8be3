//! A tabulated equation of state ([`gi_analysis::material::sesame`]) behind the [`Eos`]
//! interface: the table's P and c with the same floors as Tillotson (tension to zero, a
//! minimum sound speed), and off-grid states flagged for the engine's counters.

use super::{Eos, EosState, PressureDerivatives, Region, DEFAULT_MIN_SOUND_SPEED_M_S};
use gi_analysis::material::sesame::SesameTable;
use gi_analysis::material::{MaterialError, TabulatedMaterial};
use std::sync::Arc;

/// The EOS of one tabulated material.
#[derive(Debug, Clone)]
pub struct TabulatedEos {
    material: TabulatedMaterial,
    table: Arc<SesameTable>,
    min_sound_speed_m_s: f64,
}

impl TabulatedEos {
    /// Reads the material's table file.
    pub fn load(material: &TabulatedMaterial) -> Result<Self, MaterialError> {
        Ok(Self::from_table(
            material.clone(),
            Arc::new(material.load()?),
        ))
    }

    /// The EOS of an already-read table.
    pub fn from_table(material: TabulatedMaterial, table: Arc<SesameTable>) -> Self {
        TabulatedEos {
            material,
            table,
            min_sound_speed_m_s: DEFAULT_MIN_SOUND_SPEED_M_S,
        }
    }

    /// Sets the minimum sound speed (m/s) used where the pressure is floored or c is lower.
    pub fn with_min_sound_speed(mut self, c_min_m_s: f64) -> Self {
        self.min_sound_speed_m_s = c_min_m_s;
        self
    }

    /// The material this table belongs to.
    pub fn material(&self) -> &TabulatedMaterial {
        &self.material
    }

    /// The table.
    pub fn table(&self) -> &SesameTable {
        &self.table
    }
}

impl Eos for TabulatedEos {
    fn state(&self, rho_kg_m3: f64, u_j_kg: f64) -> EosState {
        let (pressure_pa, sound_speed_m_s, off_grid) =
            self.table.pressure_sound_speed(rho_kg_m3, u_j_kg);
        let off_table = off_grid.any();
        // Tension is set to zero, as for Tillotson (the paper's Appendix A).
        if pressure_pa < 0.0 {
            return EosState {
                pressure_pa: 0.0,
                sound_speed_m_s: self.min_sound_speed_m_s,
                pressure_floored: true,
                sound_speed_floored: true,
                off_table,
            };
        }
        EosState {
            pressure_pa,
            sound_speed_m_s: sound_speed_m_s.max(self.min_sound_speed_m_s),
            pressure_floored: false,
            sound_speed_floored: sound_speed_m_s <= self.min_sound_speed_m_s
                || sound_speed_m_s.is_nan(),
            off_table,
        }
    }

    /// u at the table's lowest temperature: the coldest state it describes.
    fn cold_energy(&self, rho_kg_m3: f64) -> f64 {
        self.table.energy_range(rho_kg_m3).0
    }

    fn temperature(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        self.table.state(rho_kg_m3, u_j_kg).temperature_k
    }

    fn region(&self, _rho_kg_m3: f64, _u_j_kg: f64) -> Option<Region> {
        None
    }

    fn energy_at_temperature(&self, rho_kg_m3: f64, t_k: f64) -> f64 {
        self.table.energy_at_temperature(rho_kg_m3, t_k).0
    }

    fn entropy(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<f64> {
        Some(self.table.state(rho_kg_m3, u_j_kg).entropy_j_kg_k)
    }

    fn energy_at_entropy(&self, rho_kg_m3: f64, s_j_kg_k: f64) -> Option<f64> {
        Some(self.table.energy_at_entropy(rho_kg_m3, s_j_kg_k).0)
    }

    fn density_limit_kg_m3(&self) -> Option<f64> {
        self.table.densities_kg_m3().last().copied()
    }

    fn pressure_derivatives(&self, rho_kg_m3: f64, u_j_kg: f64) -> PressureDerivatives {
        let p = self.table.gradients(rho_kg_m3, u_j_kg).pressure;
        PressureDerivatives {
            p: p.value,
            dp_drho: p.d_rho,
            dp_du: p.d_u,
        }
    }

    /// From one interpolation of T: along T ∝ ρ^α, dT = T_ρ dρ + T_u du = α T/ρ dρ. Off the
    /// grid in u, where T is held (T_u = 0), the slope is not finite.
    fn temperature_law_slope(&self, rho_kg_m3: f64, u_j_kg: f64, exponent: f64) -> f64 {
        let t = self.table.gradients(rho_kg_m3, u_j_kg).temperature;
        (exponent * t.value / rho_kg_m3 - t.d_rho) / t.d_u
    }

    fn isentrope_slope(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<f64> {
        Some(
            self.table
                .gradients(rho_kg_m3, u_j_kg)
                .entropy
                .level_slope(),
        )
    }
}

//! The EOS of one material of the material table, whatever its kind.

use super::{Eos, EosState, PressureDerivatives, Region, TabulatedEos, TillotsonEos};
use gi_analysis::material::{Material, MaterialError};

/// The EOS of one material. An enum rather than a trait object: the engine calls it once per
/// particle per step, and a match lets each arm inline.
#[derive(Debug, Clone)]
pub enum MaterialEos {
    Tillotson(TillotsonEos),
    Table(TabulatedEos),
}

impl MaterialEos {
    /// Builds the EOS of `material` (a table is read from its file).
    pub fn new(material: &Material) -> Result<Self, MaterialError> {
        Ok(match material {
            Material::Tillotson(m) => MaterialEos::Tillotson(TillotsonEos::new(m.clone())),
            Material::Table(m) => MaterialEos::Table(TabulatedEos::load(m)?),
        })
    }

    /// Sets the minimum sound speed (m/s).
    pub fn with_min_sound_speed(self, c_min_m_s: f64) -> Self {
        match self {
            MaterialEos::Tillotson(e) => MaterialEos::Tillotson(e.with_min_sound_speed(c_min_m_s)),
            MaterialEos::Table(e) => MaterialEos::Table(e.with_min_sound_speed(c_min_m_s)),
        }
    }

    /// The Tillotson EOS, if the material is one.
    pub fn tillotson(&self) -> Option<&TillotsonEos> {
        match self {
            MaterialEos::Tillotson(e) => Some(e),
            MaterialEos::Table(_) => None,
        }
    }

    /// The material's name.
    pub fn name(&self) -> &str {
        match self {
            MaterialEos::Tillotson(e) => &e.params().name,
            MaterialEos::Table(e) => &e.material().name,
        }
    }

    /// The material's ID, as snapshots store it (`MaterialIDs`).
    pub fn id(&self) -> i32 {
        match self {
            MaterialEos::Tillotson(e) => e.params().id,
            MaterialEos::Table(e) => e.material().id,
        }
    }

    /// The material's reference density ρ0 (kg/m³).
    pub fn rho0_kg_m3(&self) -> f64 {
        match self {
            MaterialEos::Tillotson(e) => e.params().rho0_kg_m3,
            MaterialEos::Table(e) => e.material().rho0_kg_m3,
        }
    }
}

/// Forwards each [`Eos`] method to the variant's EOS.
macro_rules! forward {
    ($self:ident, $e:ident => $call:expr) => {
        match $self {
            MaterialEos::Tillotson($e) => $call,
            MaterialEos::Table($e) => $call,
        }
    };
}

impl Eos for MaterialEos {
    fn state(&self, rho_kg_m3: f64, u_j_kg: f64) -> EosState {
        forward!(self, e => e.state(rho_kg_m3, u_j_kg))
    }

    fn pressure(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        forward!(self, e => e.pressure(rho_kg_m3, u_j_kg))
    }

    fn cold_energy(&self, rho_kg_m3: f64) -> f64 {
        forward!(self, e => e.cold_energy(rho_kg_m3))
    }

    fn temperature(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        forward!(self, e => e.temperature(rho_kg_m3, u_j_kg))
    }

    fn region(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<Region> {
        forward!(self, e => e.region(rho_kg_m3, u_j_kg))
    }

    fn energy_at_temperature(&self, rho_kg_m3: f64, t_k: f64) -> f64 {
        forward!(self, e => e.energy_at_temperature(rho_kg_m3, t_k))
    }

    fn entropy(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<f64> {
        forward!(self, e => e.entropy(rho_kg_m3, u_j_kg))
    }

    fn energy_at_entropy(&self, rho_kg_m3: f64, s_j_kg_k: f64) -> Option<f64> {
        forward!(self, e => e.energy_at_entropy(rho_kg_m3, s_j_kg_k))
    }

    fn density_limit_kg_m3(&self) -> Option<f64> {
        forward!(self, e => e.density_limit_kg_m3())
    }

    fn pressure_floor_pa(&self) -> f64 {
        forward!(self, e => e.pressure_floor_pa())
    }

    fn pressure_derivatives(&self, rho_kg_m3: f64, u_j_kg: f64) -> PressureDerivatives {
        forward!(self, e => e.pressure_derivatives(rho_kg_m3, u_j_kg))
    }

    fn temperature_law_slope(&self, rho_kg_m3: f64, u_j_kg: f64, exponent: f64) -> f64 {
        forward!(self, e => e.temperature_law_slope(rho_kg_m3, u_j_kg, exponent))
    }

    fn isentrope_slope(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<f64> {
        forward!(self, e => e.isentrope_slope(rho_kg_m3, u_j_kg))
    }
}

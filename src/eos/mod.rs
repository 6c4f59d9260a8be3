//! Equations of state: the [`Eos`] interface, the Tillotson EOS of the paper's Appendix A,
//! SESAME-style tables (ANEOS, SESAME; [`TabulatedEos`]), and a small ideal gas for tests and
//! hydro validation. [`MaterialEos`] is the EOS of one material of the material table: every
//! part of gi that evaluates a material (the engine, profiles, `gi eos`, reports) builds one
//! with [`MaterialEos::new`], so a new kind of EOS is a module here and a variant there.
//!
//! Everything is SI: ρ in kg/m³, u in J/kg, P in Pa, c in m/s, T in K.

mod cold_curve;
pub mod hugoniot;
mod ideal_gas;
mod isentrope;
mod material;
mod table;
mod tillotson;

pub use cold_curve::{integrate_isentrope, ColdCurve};
pub use gi_analysis::material::{Material, MaterialError, MaterialTable, Region, Tillotson};
pub use ideal_gas::IdealGas;
pub use isentrope::IsentropeTable;
pub use material::{eos_per_particle, temperatures_of, MaterialEos};
pub use table::TabulatedEos;
pub use tillotson::{PressureDerivatives, TillotsonEos, DEFAULT_MIN_SOUND_SPEED_M_S};

/// Pressure and sound speed of one state, with flags saying whether a floor acted, so the
/// caller can count floor events (they are physics, not errors, but they must be visible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EosState {
    /// Pressure (Pa), never negative.
    pub pressure_pa: f64,
    /// Adiabatic sound speed (m/s), never below the EOS's minimum sound speed.
    pub sound_speed_m_s: f64,
    /// The raw pressure was negative (tension) and was set to zero.
    pub pressure_floored: bool,
    /// c² was not positive, or the pressure was floored, and the minimum sound speed was used.
    pub sound_speed_floored: bool,
    /// A tabulated EOS was asked for a state outside its grid and gave the edge's values.
    pub off_table: bool,
}

/// An equation of state P(ρ, u) with its sound speed, temperature and (where it has them)
/// regions and cold curve.
pub trait Eos: Send + Sync {
    /// Pressure (Pa) and sound speed (m/s) of density ρ (kg/m³) and specific energy u (J/kg).
    fn state(&self, rho_kg_m3: f64, u_j_kg: f64) -> EosState;

    /// Pressure only (Pa).
    fn pressure(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
        self.state(rho_kg_m3, u_j_kg).pressure_pa
    }

    /// Specific energy of the cold curve u_c(ρ) (J/kg): the isentrope through (ρ0, 0).
    fn cold_energy(&self, rho_kg_m3: f64) -> f64;

    /// Temperature T = (u − u_c(ρ))/c_v (K). Negative below the cold curve: that state is
    /// unphysical and is reported, not hidden.
    fn temperature(&self, rho_kg_m3: f64, u_j_kg: f64) -> f64;

    /// The Tillotson region of the state, where the EOS has regions.
    fn region(&self, rho_kg_m3: f64, u_j_kg: f64) -> Option<Region>;

    /// The specific energy (J/kg) of density ρ (kg/m³) at temperature T (K).
    fn energy_at_temperature(&self, rho_kg_m3: f64, t_k: f64) -> f64;

    /// Specific entropy (J/K/kg), where the EOS defines one (a table's).
    fn entropy(&self, _rho_kg_m3: f64, _u_j_kg: f64) -> Option<f64> {
        None
    }

    /// The specific energy (J/kg) of density ρ (kg/m³) at specific entropy s (J/K/kg), where
    /// the EOS defines an entropy.
    fn energy_at_entropy(&self, _rho_kg_m3: f64, _s_j_kg_k: f64) -> Option<f64> {
        None
    }

    /// The highest density (kg/m³) the EOS describes, where it has one (a table's last
    /// density node).
    fn density_limit_kg_m3(&self) -> Option<f64> {
        None
    }

    /// The pressure (Pa) below which [`Eos::state`] sets the pressure to this floor.
    fn pressure_floor_pa(&self) -> f64 {
        0.0
    }

    /// The raw pressure (Pa; tension kept, no floor) with ∂P/∂ρ|_u and ∂P/∂u|_ρ: what
    /// hydrostatic profiles integrate and where they find pressure roots.
    fn pressure_derivatives(&self, rho_kg_m3: f64, u_j_kg: f64) -> PressureDerivatives;

    /// du/dρ (J m³ kg⁻²) through (ρ, u) along the temperature law T ∝ ρ^exponent:
    /// (∂u/∂ρ)_T + (∂u/∂T)_ρ · exponent · T/ρ. Exponent 0 gives the isotherm's slope.
    fn temperature_law_slope(&self, rho_kg_m3: f64, u_j_kg: f64, exponent: f64) -> f64;

    /// (∂u/∂ρ)_s (J m³ kg⁻²): the slope through (ρ, u) of the isentrope of the EOS's own
    /// entropy, where it defines one ([`Eos::entropy`]).
    fn isentrope_slope(&self, _rho_kg_m3: f64, _u_j_kg: f64) -> Option<f64> {
        None
    }
}

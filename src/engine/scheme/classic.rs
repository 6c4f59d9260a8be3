//! Classic SPH's energy equation: u is integrated with the full du/dt of eq. 10, the
//! pressure work of the symmetric force plus the viscous heating, and the EOS reads u
//! predicted to the evaluation's time.

use super::Scheme;

/// Classic SPH (the paper's §2).
pub(crate) struct Classic;

impl Scheme for Classic {
    fn predicts_energy(&self) -> bool {
        true
    }

    fn du_dt(&self, pressure_work: f64, viscous_heating: f64) -> f64 {
        pressure_work + viscous_heating
    }
}

//! The EOS of one material of the material table, whatever its kind.

use super::{Eos, EosState, PressureDerivatives, Region, TabulatedEos, TillotsonEos};
use gi_analysis::material::{Material, MaterialError};
use rayon::prelude::*;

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

/// One EOS per material among `material_ids`, and each particle's index into them: a table
/// is loaded, and a Tillotson cold curve tabulated, once per material however many particles
/// hold it.
pub fn eos_per_particle(
    material_ids: &[i32],
    materials: &gi_analysis::material::MaterialTable,
) -> Result<(Vec<MaterialEos>, Vec<usize>), MaterialError> {
    let mut ids = material_ids.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let eos = ids
        .iter()
        .map(|&id| MaterialEos::new(materials.by_id(id)?))
        .collect::<Result<Vec<_>, MaterialError>>()?;
    let index = material_ids
        .iter()
        .map(|id| {
            ids.binary_search(id)
                .expect("every particle's material was listed")
        })
        .collect();
    Ok((eos, index))
}

/// Each particle's temperature (K) at its density and internal energy, by its material's EOS
/// in `materials`: what a snapshot without `Temperatures` (SWIFT's planetary output, or a gi
/// run whose `output_fields` left them out) would have held.
pub fn temperatures_of(
    p: &gi_analysis::snapshot::Particles,
    materials: &gi_analysis::material::MaterialTable,
) -> Result<Vec<f64>, MaterialError> {
    let (eos, index) = eos_per_particle(&p.material_ids, materials)?;
    Ok((0..p.len())
        .into_par_iter()
        .map(|i| eos[index[i]].temperature(p.densities_kg_m3[i], p.internal_energies_j_kg[i]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Eos;
    use gi_analysis::material::MaterialTable;
    use gi_analysis::snapshot::Particles;

    #[test]
    fn each_particle_takes_its_own_materials_temperature() {
        let table = MaterialTable::builtin();
        let (granite, iron) = (
            table.by_name("granite").unwrap(),
            table.by_name("iron").unwrap(),
        );
        let mut p = Particles {
            masses_kg: vec![1.0; 3],
            material_ids: vec![granite.id(), iron.id(), granite.id()],
            densities_kg_m3: vec![3000.0, 9000.0, 2000.0],
            internal_energies_j_kg: vec![2e6, 2e6, 5e5],
            ..Default::default()
        };
        let t = temperatures_of(&p, &table).unwrap();
        for (i, m) in [granite, iron, granite].into_iter().enumerate() {
            let eos = MaterialEos::new(m).unwrap();
            let expected = eos.temperature(p.densities_kg_m3[i], p.internal_energies_j_kg[i]);
            assert_eq!(t[i], expected, "particle {i}");
            assert!(t[i] > 0.0, "particle {i} at {} K", t[i]);
        }
        // At one (ρ, u) the two materials differ: each particle was given its own.
        let granite_there = MaterialEos::new(granite).unwrap().temperature(9000.0, 2e6);
        assert_ne!(t[1], granite_there);
        p.material_ids[1] = 9999;
        let e = temperatures_of(&p, &table).unwrap_err().to_string();
        assert!(e.contains("9999"), "{e}");
    }
}

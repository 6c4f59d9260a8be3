//! The particle state the force passes read and write: the particles, each one's material
//! EOS, the last evaluation's accelerations, heating rates and signal speeds, the energy
//! scheme's own per-particle data, the interface scheme's evolved densities
//! ([`crate::sph::evolved`]), and the counts of floors that acted. It knows nothing of
//! time steps; the stepper ([`super::stepper`]) drives it.

use super::ranks::Ranks;
use super::scheme::{scheme_for, Scheme};
use super::{FloorCounts, IntegratorState, RunError};
use crate::eos::{Eos, MaterialEos};
use crate::physics::{EnergyFloor, Physics};
use crate::sph::evolved::EvolvedDensity;
use crate::sph::surface::SurfaceCorrection;
use crate::tree::{permute, Tree};
use gi_analysis::material::{MaterialError, MaterialTable};
use gi_analysis::snapshot::Particles;
use rayon::prelude::*;

/// Particles with everything a force evaluation reads and writes (one order throughout:
/// the tree's, after each evaluation's reorder).
pub struct ParticleState {
    pub particles: Particles,
    pub physics: Physics,
    /// EOS of each material present; `eos_index[i]` is particle i's.
    pub(crate) eos: Vec<MaterialEos>,
    pub(crate) eos_index: Vec<usize>,
    /// The energy scheme's hooks and its own per-particle data.
    pub(crate) scheme: Box<dyn Scheme>,
    pub(crate) surface: SurfaceCorrection,
    /// Acceleration of the last evaluation (m/s²).
    pub acc_m_s2: Vec<[f64; 3]>,
    /// The du/dt the kicks integrate (J/kg/s), by the energy scheme.
    pub du_dt: Vec<f64>,
    pub sound_speed_m_s: Vec<f64>,
    /// The signal speed (m/s) each particle's Courant condition divides by, from its last
    /// evaluation.
    pub(crate) courant_signal_m_s: Vec<f64>,
    /// The interface scheme's evolved densities (`None` with eq. 7's).
    pub(crate) evolved_density: Option<EvolvedDensity>,
    /// With the relative opening criterion: |a| from gravity at each particle's last
    /// evaluation (m/s²; 0 before the first); `None` with θ alone.
    pub(crate) gravity_m_s2: Option<Vec<f64>>,
    /// With the Balsara switch: each particle's factor from its last evaluation, which the
    /// pairs of later substeps read while it is inactive; `None` before the first
    /// evaluation (and from a checkpoint without them), which computes every particle's.
    pub(crate) balsara_factors: Option<Vec<f64>>,
    pub floors: FloorCounts,
    /// The ranks the force passes share their work among (one: this process alone).
    pub ranks: Ranks,
}

/// The EOS of each material present, and each particle's index into them.
fn eos_of(
    particles: &Particles,
    table: &MaterialTable,
) -> Result<(Vec<MaterialEos>, Vec<usize>), RunError> {
    crate::eos::eos_per_particle(&particles.material_ids, table).map_err(|e| match e {
        MaterialError::UnknownId { id, .. } => RunError::UnknownMaterial(id),
        e => RunError::Material(e),
    })
}

/// Kinetic, internal and potential energy (J) of `p`, the potential from its stored
/// potentials (0 without them).
pub fn energies_of(p: &Particles) -> (f64, f64, f64) {
    let kin: f64 = (0..p.len())
        .map(|i| 0.5 * p.masses_kg[i] * norm(p.velocities_m_s[i]).powi(2))
        .sum();
    let int: f64 = (0..p.len())
        .map(|i| p.masses_kg[i] * p.internal_energies_j_kg[i])
        .sum();
    let pot: f64 = p.potentials_j_kg.as_ref().map_or(0.0, |phi| {
        0.5 * phi
            .iter()
            .zip(&p.masses_kg)
            .map(|(f, m)| f * m)
            .sum::<f64>()
    });
    (kin, int, pot)
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl ParticleState {
    /// The state of `particles` with the EOS of their materials, the scheme `physics`
    /// names and the last evaluation's results `state`.
    pub(crate) fn assemble(
        particles: Particles,
        table: &MaterialTable,
        physics: Physics,
        state: IntegratorState,
    ) -> Result<Self, RunError> {
        physics.check()?;
        if let Some(b) = physics.periodic_box() {
            if let Some(i) = (0..particles.len()).find(|&i| !b.contains(&particles.positions_m[i]))
            {
                let what = format!(
                    "a position outside the periodic box [0, L) of edges {:?} m",
                    b.edges_m
                );
                return Err(RunError::bad_state(&particles, i, &what));
            }
        }
        let (eos, eos_index) = eos_of(&particles, table)?;
        let scheme = scheme_for(&physics, &eos, state.step_work_j_kg_s)?;
        let evolved_density = match (physics.evolved_density(), state.evolved_density) {
            (false, _) => None,
            (true, Some(e)) => Some(e),
            (true, None) => Some(
                EvolvedDensity::starting_from(&particles.densities_kg_m3).map_err(|i| {
                    RunError::bad_state(
                        &particles,
                        i,
                        "no positive initial density (density = \"evolved\" integrates each particle's density from the one it starts with)",
                    )
                })?,
            ),
        };
        // A checkpoint of a run with θ alone resumes under the error criterion from θ alone
        // (zeros), and one with the criterion resumes under θ alone without it.
        let gravity_m_s2 = physics.gravity_tolerance.map(|_| {
            state
                .gravity_m_s2
                .unwrap_or_else(|| vec![0.0; particles.len()])
        });
        Ok(ParticleState {
            particles,
            physics,
            eos,
            eos_index,
            scheme,
            surface: SurfaceCorrection::new(physics.kernel, physics.surface_estimator),
            acc_m_s2: state.acc_m_s2,
            du_dt: state.du_dt,
            sound_speed_m_s: state.sound_speed_m_s,
            courant_signal_m_s: state.courant_signal_m_s,
            evolved_density,
            gravity_m_s2,
            balsara_factors: state.balsara_factors.filter(|_| physics.balsara_switch()),
            floors: state.floors,
            ranks: Ranks::joined(),
        })
    }

    pub(crate) fn len(&self) -> usize {
        self.particles.len()
    }

    /// Puts every per-particle array in the tree's Morton order, so neighbour and gravity
    /// walks touch memory in order (and a future domain is a contiguous range of the curve).
    fn reorder(&mut self, order: &[usize]) {
        self.particles.permute(order);
        self.eos_index = permute(&self.eos_index, order);
        self.acc_m_s2 = permute(&self.acc_m_s2, order);
        self.du_dt = permute(&self.du_dt, order);
        self.sound_speed_m_s = permute(&self.sound_speed_m_s, order);
        self.courant_signal_m_s = permute(&self.courant_signal_m_s, order);
        if let Some(e) = self.evolved_density.as_mut() {
            e.permute(order);
        }
        for v in [&mut self.gravity_m_s2, &mut self.balsara_factors] {
            if let Some(v) = v.as_mut() {
                *v = permute(v, order);
            }
        }
        self.scheme.permute(order);
    }

    /// The tree of the current positions, with every per-particle array put in its order,
    /// and that order (new index s holds old order[s]) where it changed, for arrays kept
    /// outside the state.
    pub(crate) fn curve_ordered_tree(&mut self) -> (Tree, Option<Vec<usize>>) {
        let mut tree =
            Tree::build(&self.particles.positions_m).in_periodic_box(self.physics.periodic_box());
        if tree.is_identity_order() {
            return (tree, None);
        }
        let order = tree.order.clone();
        self.reorder(&order);
        tree.adopt_order();
        (tree, Some(order))
    }

    /// A NaN or infinity anywhere, or a negative internal energy, stops the run.
    pub(crate) fn check(&self) -> Result<(), RunError> {
        let p = &self.particles;
        for i in 0..p.len() {
            let finite = p.positions_m[i]
                .iter()
                .chain(&p.velocities_m_s[i])
                .chain(&self.acc_m_s2[i])
                .all(|v| v.is_finite())
                && p.internal_energies_j_kg[i].is_finite()
                && self.du_dt[i].is_finite()
                && self.evolved_density.as_ref().is_none_or(|e| {
                    e.rho_kg_m3[i].is_finite()
                        && e.rho_kg_m3[i] > 0.0
                        && e.rate_per_s[i].is_finite()
                });
            let what = if !finite {
                Some("a non-finite position, velocity, acceleration, energy or density")
            } else if p.internal_energies_j_kg[i] < 0.0 {
                Some(match self.physics.energy_floor {
                    EnergyFloor::None => "a negative internal energy (classic SPH's energy equation can take material below its cold curve and then below zero; physics.energy_floor = \"zero\" or \"cold_curve\" raises such u and books the energy, energy = \"isph\" keeps u on the isentropes)",
                    _ => "a negative internal energy",
                })
            } else {
                None
            };
            if let Some(what) = what {
                return Err(RunError::bad_state(p, i, what));
            }
        }
        Ok(())
    }

    /// Each particle's temperature (K) from its material's EOS.
    pub fn temperatures(&self) -> Vec<f64> {
        let p = &self.particles;
        (0..p.len())
            .map(|i| {
                self.eos[self.eos_index[i]]
                    .temperature(p.densities_kg_m3[i], p.internal_energies_j_kg[i])
            })
            .collect()
    }

    /// Raises the internal energy of each particle `kicked` selects to `physics.energy_floor`
    /// where its kick left it below, counting the raises and the energy they add (J).
    pub(crate) fn raise_to_energy_floor(&mut self, kicked: &(dyn Fn(usize) -> bool + Sync)) {
        let floor = self.physics.energy_floor;
        if floor == EnergyFloor::None {
            return;
        }
        let p = &mut self.particles;
        let (eos, eos_index) = (&self.eos, &self.eos_index);
        let (raised, added_j) = p
            .internal_energies_j_kg
            .par_iter_mut()
            .enumerate()
            .filter(|(i, _)| kicked(*i))
            .map(|(i, u)| {
                let least = match floor {
                    EnergyFloor::None | EnergyFloor::Zero => 0.0,
                    EnergyFloor::ColdCurve => eos[eos_index[i]].cold_energy(p.densities_kg_m3[i]),
                };
                if *u >= least {
                    return (0, 0.0);
                }
                let added = p.masses_kg[i] * (least - *u);
                *u = least;
                (1, added)
            })
            .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        self.floors.energy_floor += raised;
        self.floors.energy_floor_added_j += added_j;
    }

    /// Particles whose (ρ, u) lies below their material's cold curve (u < u_c(ρ)): states
    /// no real material reaches, which classic SPH can produce when cold expanded material
    /// is recompressed (the paper's Fig. 5) and ISPH cannot.
    pub fn below_cold_curve(&self) -> usize {
        let p = &self.particles;
        (0..p.len())
            .into_par_iter()
            .filter(|&i| {
                p.internal_energies_j_kg[i]
                    < self.eos[self.eos_index[i]].cold_energy(p.densities_kg_m3[i])
            })
            .count()
    }

    /// Kinetic, internal and potential energy (J).
    pub fn energies(&self) -> (f64, f64, f64) {
        energies_of(&self.particles)
    }

    /// Total linear momentum (kg m/s) and angular momentum about the origin (kg m²/s).
    pub fn momenta(&self) -> ([f64; 3], [f64; 3]) {
        let p = &self.particles;
        let (mut lin, mut ang) = ([0.0; 3], [0.0; 3]);
        for i in 0..p.len() {
            let (x, v, m) = (p.positions_m[i], p.velocities_m_s[i], p.masses_kg[i]);
            for k in 0..3 {
                lin[k] += m * v[k];
            }
            ang[0] += m * (x[1] * v[2] - x[2] * v[1]);
            ang[1] += m * (x[2] * v[0] - x[0] * v[2]);
            ang[2] += m * (x[0] * v[1] - x[1] * v[0]);
        }
        (lin, ang)
    }
}

//! The engine: particles evolved under the physics a run names, in three parts.
//! - `state`: the particle state (particles, their EOS, the last evaluation's results, the
//!   energy scheme's own data and, with `density = "evolved"`, the evolved densities);
//! - `forces`: the force passes of one evaluation (densities, EOS, hydro, gravity, each
//!   run only where its effect is on);
//! - `stepper`: kick–drift–kick leapfrog with a global time step or hierarchical block
//!   steps, which decides which particles each evaluation is for.
//!
//! The energy schemes (classic SPH, ISPH) are modules of `scheme` behind one set of
//! per-particle hooks. Initial-condition code that wants the forces on a planet at rest calls
//! [`forces_at_rest`], not a whole simulation.

mod forces;
pub mod memory;
mod phases;
pub mod ranks;
mod scheme;
mod state;
mod stepper;

pub use phases::PhaseTimes;
pub use scheme::ISPH_LABEL_MAX_FACTOR;
pub(crate) use state::norm;
pub use state::{energies_of, ParticleState};

use crate::physics::{Physics, PhysicsError};
use crate::sph::evolved::EvolvedDensity;
use gi_analysis::material::{MaterialError, MaterialTable};
use gi_analysis::snapshot::Particles;
use stepper::BlockSteps;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("particle ID {id} (index {index}) has {what}: x = {x:?} m, v = {v:?} m/s, u = {u:e} J/kg, ρ = {rho:e} kg/m^3")]
    BadState {
        id: u64,
        index: usize,
        what: String,
        x: [f64; 3],
        v: [f64; 3],
        u: f64,
        rho: f64,
    },
    #[error("material ID {0} of a particle is not in the material table")]
    UnknownMaterial(i32),
    #[error("{0}")]
    Material(#[from] MaterialError),
    #[error("{0}")]
    Physics(#[from] PhysicsError),
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    #[error("nothing limits the time step (no hydro and no acceleration): block steps need one; use a fixed step")]
    NoTimeStep,
}

impl RunError {
    /// Particle `i` of `p` is in a state the run cannot go on from: `what`, with the state.
    pub(crate) fn bad_state(p: &Particles, i: usize, what: &str) -> Self {
        RunError::BadState {
            id: p.ids[i],
            index: i,
            what: what.into(),
            x: p.positions_m[i],
            v: p.velocities_m_s[i],
            u: p.internal_energies_j_kg[i],
            rho: p.densities_kg_m3[i],
        }
    }
}

/// Counts of floors acting (physics, not errors, but visible).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FloorCounts {
    pub pressure_floor: u64,
    pub min_sound_speed: u64,
    /// EOS evaluations off a tabulated material's grid (given the grid edge's values).
    pub off_table: u64,
    /// Density evaluations whose linear surface estimate fell back to the uniform one.
    pub surface_fallback: u64,
    /// Kicks after which `physics.energy_floor` raised a particle's u.
    pub energy_floor: u64,
    /// The internal energy those raises added (J).
    pub energy_floor_added_j: f64,
}

/// A running simulation: the particle state, the time, and the stepper's bookkeeping.
pub struct Simulation {
    pub state: ParticleState,
    pub time_s: f64,
    /// Each particle's place in the current block (block steps only).
    steps: BlockSteps,
    /// Particles on each rung (0 = the longest step) in the last step.
    pub rung_counts: Vec<u64>,
    /// Wall time by phase of the steps taken since set-up.
    pub phases: PhaseTimes,
}

/// What a checkpoint needs besides the particles to continue a run bit for bit: the
/// accelerations, heating rates and signal speeds the next opening kick and time step use.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorState {
    pub time_s: f64,
    pub acc_m_s2: Vec<[f64; 3]>,
    pub du_dt: Vec<f64>,
    pub sound_speed_m_s: Vec<f64>,
    /// The signal speed of each particle's Courant condition (m/s).
    pub courant_signal_m_s: Vec<f64>,
    /// The interface scheme's densities and their rates; `None` with eq. 7's density, and at
    /// a fresh start (where they start from the particles' densities).
    pub evolved_density: Option<EvolvedDensity>,
    /// ISPH with a force whose work is what the isentropes take: each particle's pressure
    /// work at its last evaluation (J/kg/s), on which it closes its next step
    /// (`engine::scheme`'s ISPH); `None` otherwise, and at a fresh start.
    pub step_work_j_kg_s: Option<Vec<f64>>,
    /// With the relative opening criterion (`physics.gravity_tolerance`): each particle's
    /// |a| from gravity at its last evaluation (m/s²), which its next walk is accurate
    /// against; `None` otherwise, and at a fresh start.
    pub gravity_m_s2: Option<Vec<f64>>,
    /// With the Balsara switch: each particle's factor from its last evaluation, which its
    /// pairs read while it is inactive; `None` otherwise, and at a fresh start.
    pub balsara_factors: Option<Vec<f64>>,
    pub floors: FloorCounts,
}

impl IntegratorState {
    /// Nothing evaluated yet, at t = 0.
    fn at_rest(n: usize) -> Self {
        IntegratorState {
            time_s: 0.0,
            acc_m_s2: vec![[0.0; 3]; n],
            du_dt: vec![0.0; n],
            sound_speed_m_s: vec![0.0; n],
            courant_signal_m_s: vec![0.0; n],
            evolved_density: None,
            step_work_j_kg_s: None,
            gravity_m_s2: None,
            balsara_factors: None,
            floors: FloorCounts::default(),
        }
    }
}

/// The state of `particles` (their densities, pressures and smoothing lengths recomputed,
/// their ISPH labels found afresh) after one evaluation of every particle.
fn evaluated_state(
    particles: Particles,
    table: &MaterialTable,
    physics: Physics,
) -> Result<Simulation, RunError> {
    let n = particles.len();
    let mut particles = particles;
    // Labels are (re)computed from the initial state.
    particles.isentrope_labels_j_kg = None;
    let mut sim = Simulation::assemble(particles, table, physics, IntegratorState::at_rest(n))?;
    sim.compute_forces()?;
    if physics.gravity_tolerance.is_some() {
        // The first walk has no last field and opens by θ alone; a second, on that field,
        // starts the run on the criterion's forces and potentials. Otherwise the potential
        // energy the drift is measured from carries θ alone's error (+1.2e-4 of |E| at
        // θ = 0.9 on the 1e4 planet of `examples/cost`, against −1.3e-5 under ε = 3e-3).
        sim.compute_forces()?;
    }
    Ok(sim)
}

/// The forces on `particles` where they are, at rest in time: the state after one evaluation
/// of every particle (in the engine's tree order), for initial-condition code that weighs
/// forces without stepping.
pub fn forces_at_rest(
    particles: Particles,
    table: &MaterialTable,
    physics: Physics,
) -> Result<ParticleState, RunError> {
    evaluated_state(particles, table, physics).map(|sim| sim.state)
}

impl Simulation {
    /// Sets up a run of `particles` (their densities, pressures and smoothing lengths are
    /// recomputed) and evaluates the forces at the start.
    pub fn new(
        particles: Particles,
        table: &MaterialTable,
        physics: Physics,
    ) -> Result<Self, RunError> {
        let mut sim = evaluated_state(particles, table, physics)?;
        // The profile is of the steps; the set-up's evaluation is not one.
        sim.phases = PhaseTimes::default();
        Ok(sim)
    }

    /// The integrator state a checkpoint stores with the particles.
    pub fn integrator_state(&self) -> IntegratorState {
        let st = &self.state;
        IntegratorState {
            time_s: self.time_s,
            acc_m_s2: st.acc_m_s2.clone(),
            du_dt: st.du_dt.clone(),
            sound_speed_m_s: st.sound_speed_m_s.clone(),
            courant_signal_m_s: st.courant_signal_m_s.clone(),
            evolved_density: st.evolved_density.clone(),
            step_work_j_kg_s: st.scheme.step_work().map(<[f64]>::to_vec),
            gravity_m_s2: st.gravity_m_s2.clone(),
            balsara_factors: st.balsara_factors.clone(),
            floors: st.floors,
        }
    }

    /// Continues a run from a checkpoint: the particles (in their stored order, with their
    /// ISPH labels) and the integrator state, without re-evaluating the forces, so the next
    /// steps are those the interrupted run would have taken.
    pub fn resume(
        particles: Particles,
        table: &MaterialTable,
        physics: Physics,
        state: IntegratorState,
    ) -> Result<Self, RunError> {
        let n = particles.len();
        let lengths = [
            state.acc_m_s2.len(),
            state.du_dt.len(),
            state.sound_speed_m_s.len(),
            state.courant_signal_m_s.len(),
            state.evolved_density.as_ref().map_or(n, |e| e.len()),
            state
                .evolved_density
                .as_ref()
                .map_or(n, |e| e.rate_per_s.len()),
            state.step_work_j_kg_s.as_ref().map_or(n, Vec::len),
            state.gravity_m_s2.as_ref().map_or(n, Vec::len),
            state.balsara_factors.as_ref().map_or(n, Vec::len),
        ];
        if lengths.iter().any(|&l| l != n) {
            return Err(RunError::Checkpoint(format!(
                "integrator state has {lengths:?} entries for {n} particles"
            )));
        }
        if physics.evolved_density() && state.evolved_density.is_none() {
            return Err(RunError::Checkpoint(
                "density = \"evolved\" but the checkpoint has no /Checkpoint/EvolvedDensities (written with density = \"summation\")".into(),
            ));
        }
        let mut sim = Self::assemble(particles, table, physics, state)?;
        sim.state.scheme.check_resumable(&sim.state.particles)?;
        if sim.state.needs_recomputing() {
            sim.recompute_at_checkpoint();
        }
        Ok(sim)
    }

    /// A simulation of `particles` with the EOS of their materials and `state`.
    fn assemble(
        particles: Particles,
        table: &MaterialTable,
        physics: Physics,
        state: IntegratorState,
    ) -> Result<Self, RunError> {
        let n = particles.len();
        let time_s = state.time_s;
        Ok(Simulation {
            state: ParticleState::assemble(particles, table, physics, state)?,
            time_s,
            steps: BlockSteps::new(n),
            rung_counts: Vec::new(),
            phases: PhaseTimes::default(),
        })
    }

    /// Smoothing lengths, densities, EOS, hydrodynamic forces and gravity at the current
    /// positions.
    pub fn compute_forces(&mut self) -> Result<(), RunError> {
        self.compute_forces_for(stepper::Evaluation::All { lead_s: 0.0 })
            .map(drop)
    }

    /// What the checkpoint does not hold, at its positions and support radii
    /// ([`ParticleState::recompute_at_checkpoint`]).
    fn recompute_at_checkpoint(&mut self) {
        let (tree, order) = self.state.curve_ordered_tree();
        if let Some(order) = order {
            self.steps.permute(&order);
        }
        self.state.recompute_at_checkpoint(&tree);
    }
}

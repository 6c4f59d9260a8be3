//! The energy schemes: how a particle's internal energy evolves between and at force
//! evaluations. Each scheme is its own module behind the per-particle hooks of [`Scheme`],
//! which the force passes and the stepper call at fixed points of a step; a new scheme is a
//! new module and one arm of [`scheme_for`], not branches across the engine.
//!
//! The hooks, in the order a KDK step calls them:
//! 1. after the density pass: [`Scheme::take_support`] (the variational force's support
//!    terms, when [`Scheme::support_terms`] asked for them);
//! 2. before the EOS: [`Scheme::before_eos`] (ISPH puts u on each isentrope at the new
//!    density) and [`Scheme::predicts_energy`] (whether the EOS reads u predicted to the
//!    evaluation's time);
//! 3. the hydro pass: [`Scheme::force_factors`] (the pressure force's form), then
//!    [`Scheme::close_steps`] (ISPH closes each step on the work its force did) and
//!    [`Scheme::du_dt`] (what the kicks integrate);
//! 4. after each kick: [`Scheme::after_kick`] (ISPH relabels the particles viscous heating
//!    moved to another isentrope).

mod classic;
mod isph;

pub use isph::ISPH_LABEL_MAX_FACTOR;

use super::RunError;
use crate::eos::MaterialEos;
use crate::physics::{EnergyScheme, IsphRelabel, Physics, PressureForce};
use crate::sph::variational::{ForceFactors, SupportTerms};
use gi_analysis::snapshot::Particles;

/// What the hydro pass knows of the particles whose steps end at its evaluation (rates in
/// J/kg/s, tree order; only the entries `mask` selects are meaningful).
pub(crate) struct StepEnd<'a> {
    /// du/dt from the pressure force's work ([`crate::sph::forces::HydroOutput`]).
    pub work_j_kg_s: &'a [f64],
    /// du/dt from viscous heating.
    pub heating_j_kg_s: &'a [f64],
    /// The du/dt [`Scheme::du_dt`] gave at the evaluation that opened each step.
    pub opening_du_dt: &'a [f64],
    /// Half of each step now ending (s): the evaluation's lead.
    pub half_step_s: &'a [f64],
    /// The particles evaluated.
    pub mask: &'a [bool],
}

/// One energy scheme's per-particle hooks. Particle arrays are in the engine's current
/// (tree) order; `eos_index[i]` is particle i's material in the engine's EOS list; `mask`
/// selects the particles a block-step evaluation recomputes.
pub(crate) trait Scheme: Send + Sync {
    /// The stiffness s ≥ 1 of particle i's pressure force (support radius `h_m`, m): how
    /// much faster than its Courant signal the force changes as the particle moves (1
    /// where the scheme knows none).
    fn stiffness(&self, _i: usize, _h_m: f64) -> f64 {
        1.0
    }

    /// Whether the density pass must also compute the variational force's support terms.
    fn support_terms(&self) -> bool {
        false
    }

    /// The support terms the density pass just computed for the particles in `mask`.
    fn take_support(&mut self, _fresh: SupportTerms, _mask: &[bool]) {}

    /// Checks that a checkpoint's particles carry what the scheme needs to continue.
    fn check_resumable(&self, _particles: &Particles) -> Result<(), RunError> {
        Ok(())
    }

    /// Moves the internal energies of the particles in `mask` (whose densities were just
    /// recomputed) before the EOS reads them.
    fn before_eos(
        &self,
        _particles: &mut Particles,
        _eos_index: &[usize],
        _mask: &[bool],
    ) -> Result<(), RunError> {
        Ok(())
    }

    /// Whether the EOS reads u predicted to the evaluation's time with the last du/dt
    /// (otherwise u as it is).
    fn predicts_energy(&self) -> bool;

    /// The factors of the variational pressure force from the pressures and densities just
    /// computed, or `None` for the symmetric force of eqs. 8–10.
    fn force_factors(&self, _particles: &Particles) -> Option<ForceFactors> {
        None
    }

    /// The du/dt (J/kg/s) the kicks integrate, from the pressure work and viscous heating.
    fn du_dt(&self, pressure_work: f64, viscous_heating: f64) -> f64;

    /// At the end of the steps of the particles `end.mask` selects, after their forces and
    /// before their closing kicks.
    fn close_steps(&mut self, _particles: &Particles, _end: &StepEnd) {}

    /// The pressure work of each particle's last evaluation (J/kg/s), where the scheme
    /// closes its steps on it and a checkpoint must keep it.
    fn step_work(&self) -> Option<&[f64]> {
        None
    }

    /// After a kick changed u by `du_dt`·`dt(i)` (0: particle i was not kicked). Returns
    /// whether any work was done (for the phase profile).
    fn after_kick(
        &mut self,
        _particles: &mut Particles,
        _eos_index: &[usize],
        _dt: &(dyn Fn(usize) -> f64 + Sync),
        _du_dt: &[f64],
    ) -> Result<bool, RunError> {
        Ok(false)
    }

    /// Puts the scheme's own per-particle arrays in `order` (new index s holds old order[s]).
    fn permute(&mut self, _order: &[usize]) {}
}

/// The scheme `physics` names, for the materials `eos`.
/// `step_work_j_kg_s`: a checkpoint's [`Scheme::step_work`], if it has one.
pub(crate) fn scheme_for(
    physics: &Physics,
    eos: &[MaterialEos],
    step_work_j_kg_s: Option<Vec<f64>>,
) -> Result<Box<dyn Scheme>, RunError> {
    Ok(match physics.energy {
        EnergyScheme::Classic => Box::new(classic::Classic),
        EnergyScheme::Isph => {
            let variational = physics.hydro && physics.pressure_force == PressureForce::Variational;
            Box::new(isph::Isph::new(
                eos,
                variational,
                variational || physics.evolved_density(),
                (physics.isph_relabel == IsphRelabel::Work).then_some(step_work_j_kg_s),
            )?)
        }
    })
}

/// The values, or the bad state of the first particle (lowest index, so the error does not
/// depend on thread scheduling) that has none.
pub(crate) fn all_or_first_bad(
    particles: &Particles,
    values: Vec<Option<f64>>,
    what: &str,
) -> Result<Vec<f64>, RunError> {
    match values.iter().position(Option::is_none) {
        Some(i) => Err(RunError::bad_state(particles, i, what)),
        None => Ok(values.into_iter().flatten().collect()),
    }
}

//! Where a run's wall time goes, phase by phase: the profile `gi sim` prints at the end and
//! `examples/cost/` tabulates, so a change to one pass can be weighed against the whole step.

use std::fmt;
use std::time::Instant;

/// Wall time (s) spent in each phase of the force evaluations and steps, and how much work
/// they did, accumulated since the simulation was set up.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Tree build and the reorder of every per-particle array into its Morton order (s).
    pub tree_s: f64,
    /// Smoothing lengths and densities, with the free-surface correction (s).
    pub density_s: f64,
    /// EOS calls, and ISPH's isentrope following and relabelling (s).
    pub eos_s: f64,
    /// Hydrodynamic forces and heating, with the time-step limiter (s).
    pub hydro_s: f64,
    /// Gravity: softening lengths, multipoles and the walk (s).
    pub gravity_s: f64,
    /// Everything else in a step: kicks, drifts, time steps, rung bookkeeping, state checks (s).
    pub integrate_s: f64,
    /// Force evaluations (one per global step, one per substep of a block).
    pub evaluations: u64,
    /// Particles evaluated, summed over the evaluations.
    pub active_particles: u64,
    /// Blocks whose smallest step (the substep) the Courant condition set, the acceleration
    /// condition set, and the end of the block (a snapshot time) set.
    pub smallest_step_set_by: [u64; 3],
}

/// Which phase a stretch of wall time belongs to.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Phase {
    Tree,
    Density,
    Eos,
    Hydro,
    Gravity,
}

impl PhaseTimes {
    /// Adds the wall time since `since` to `phase`.
    pub(crate) fn add(&mut self, phase: Phase, since: Instant) {
        let s = since.elapsed().as_secs_f64();
        *match phase {
            Phase::Tree => &mut self.tree_s,
            Phase::Density => &mut self.density_s,
            Phase::Eos => &mut self.eos_s,
            Phase::Hydro => &mut self.hydro_s,
            Phase::Gravity => &mut self.gravity_s,
        } += s;
    }

    /// Tallies what set a block's substep `dt_s` (s), from the shortest particle's Courant
    /// and acceleration steps (s).
    pub(crate) fn count_smallest_step(&mut self, (courant, acceleration): (f64, f64), dt_s: f64) {
        let by = if courant == dt_s {
            0
        } else if acceleration == dt_s {
            1
        } else {
            2
        };
        self.smallest_step_set_by[by] += 1;
    }

    /// Books a step that took the wall time since `since` in all: what its force passes
    /// did not take is the integrator's.
    pub(crate) fn close_step(&mut self, since: Instant, passes_before_s: f64) {
        let step = since.elapsed().as_secs_f64();
        let passes = self.passes_s() - passes_before_s;
        self.integrate_s += (step - passes).max(0.0);
    }

    /// Wall time in the force passes (s).
    pub(crate) fn passes_s(&self) -> f64 {
        self.tree_s + self.density_s + self.eos_s + self.hydro_s + self.gravity_s
    }

    /// Wall time of every phase together (s).
    pub fn total_s(&self) -> f64 {
        self.passes_s() + self.integrate_s
    }

    /// The phases by name with their wall times (s).
    pub fn rows(&self) -> [(&'static str, f64); 6] {
        [
            ("tree build + reorder", self.tree_s),
            ("smoothing lengths + density", self.density_s),
            ("EOS (+ ISPH isentropes)", self.eos_s),
            ("hydro forces", self.hydro_s),
            ("gravity", self.gravity_s),
            ("kicks, drifts, time steps, checks", self.integrate_s),
        ]
    }
}

impl fmt::Display for PhaseTimes {
    /// A table of the phases' wall time and share, and the work per evaluation.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let total = self.total_s().max(f64::MIN_POSITIVE);
        writeln!(f, "| phase | wall (s) | share |")?;
        writeln!(f, "|---|---|---|")?;
        for (name, s) in self.rows() {
            writeln!(f, "| {name} | {s:.2} | {:.1} % |", 100.0 * s / total)?;
        }
        let per_eval = self.active_particles as f64 / self.evaluations.max(1) as f64;
        let [courant, acceleration, end] = self.smallest_step_set_by;
        write!(
            f,
            "{} force evaluations, {:.0} particles active in each on average; the substep set by \
             the Courant condition in {courant} blocks, the acceleration condition in \
             {acceleration}, the output time in {end}",
            self.evaluations, per_eval
        )
    }
}

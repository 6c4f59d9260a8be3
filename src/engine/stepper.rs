//! The steppers: kick–drift–kick leapfrog with one global time step, or with hierarchical
//! block steps (powers of two) and the Saitoh & Makino (2009) limiter. They decide which
//! particles each force evaluation is for and when each particle kicks; the force passes
//! ([`super::forces`]) and the energy scheme's hooks do the rest.

use super::forces::Selection;
use super::phases::Phase;
use super::state::norm;
use super::{RunError, Simulation};
use crate::physics::CourantCondition;
use crate::tree::permute;
use rayon::prelude::*;
use std::time::Instant;

/// The rungs of one block: rung k steps `substeps >> k` substeps of `substep_s` seconds.
struct Ladder {
    substeps: u64,
    substep_s: f64,
    k_max: u32,
}

impl Ladder {
    /// Substeps in one step of rung k.
    fn stride(&self, k: u32) -> u64 {
        self.substeps >> k
    }

    fn seconds(&self, substeps: u64) -> f64 {
        substeps as f64 * self.substep_s
    }

    /// The longest rung whose step is within `dt_s` (s).
    fn rung_for(&self, dt_s: f64) -> u32 {
        let block = self.seconds(self.substeps);
        (block / dt_s).log2().ceil().clamp(0.0, self.k_max as f64) as u32
    }

    /// The longest rung at least as short as rung `k` that substep `s` is a boundary of.
    fn aligned_rung(&self, k: u32, s: u64) -> u32 {
        (k..=self.k_max)
            .find(|&r| s % self.stride(r) == 0)
            .unwrap_or(self.k_max)
    }
}

/// Each particle's place in the current block (all 0 with global steps, and between
/// blocks).
#[derive(Debug, Clone, Default)]
pub(crate) struct BlockSteps {
    /// Block time-step rung (larger: shorter steps).
    rungs: Vec<u32>,
    /// The substeps of the block at which the particle's current step began and ends.
    start: Vec<u64>,
    end: Vec<u64>,
}

impl BlockSteps {
    pub(crate) fn new(n: usize) -> Self {
        BlockSteps {
            rungs: vec![0; n],
            start: vec![0; n],
            end: vec![0; n],
        }
    }

    pub(super) fn permute(&mut self, order: &[usize]) {
        self.rungs = permute(&self.rungs, order);
        self.start = permute(&self.start, order);
        self.end = permute(&self.end, order);
    }
}

/// Which particles a force evaluation is for.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Evaluation {
    /// Every particle, with v and u predicted `lead_s` (s) ahead.
    All { lead_s: f64 },
    /// Block steps: the particles whose step ends at this substep (of `substep_s` s each).
    StepsEndingAt { substep: u64, substep_s: f64 },
}

impl Simulation {
    /// Evaluates the particles `evaluation` names; the others keep their smoothing lengths,
    /// densities, pressures, accelerations and heating rates. The tree is rebuilt (and the
    /// particles reordered) every time. Returns, for block steps, the rung the time-step
    /// limiter asks each particle (in the new order) to wake to (0: none); empty where no
    /// limiter ran.
    pub(crate) fn compute_forces_for(
        &mut self,
        evaluation: Evaluation,
    ) -> Result<Vec<u32>, RunError> {
        // A NaN or infinity that a kick or drift produced must stop the run here, naming
        // the particle, before it reaches the tree and the neighbour searches.
        self.state.check()?;
        let n = self.state.len();
        // Every evaluation follows a drift, so the tree is rebuilt rather than refitted: the
        // build (a parallel Morton sort) costs 1.6 % of a block step of simulation 1 at 1e5
        // (`examples/cost/README.md`), and it keeps the particles in curve order.
        let started = Instant::now();
        let (tree, order) = self.state.curve_ordered_tree();
        if let Some(order) = order {
            self.steps.permute(&order);
        }
        self.phases.add(Phase::Tree, started);
        // Masks and leads are taken after the reorder, in the order the passes use.
        let steps = &self.steps;
        let (mask, lead): (Vec<bool>, Vec<f64>) = match evaluation {
            Evaluation::All { lead_s } => (vec![true; n], vec![lead_s; n]),
            Evaluation::StepsEndingAt { substep, substep_s } => (0..n)
                .map(|i| match steps.end[i] == substep {
                    // v and u are those of the step's midpoint: predict them half a step.
                    true => (true, 0.5 * (substep - steps.start[i]) as f64 * substep_s),
                    false => (false, 0.0),
                })
                .unzip(),
        };
        let sel = Selection {
            mask: &mask,
            lead_s: &lead,
            rungs: matches!(evaluation, Evaluation::StepsEndingAt { .. })
                .then_some(&steps.rungs[..]),
        };
        let woken = self.state.evaluate(&tree, &sel, &mut self.phases)?;
        self.state.check()?;
        Ok(woken)
    }

    /// The time step particle `i` allows (s).
    fn particle_time_step(&self, i: usize) -> f64 {
        let (courant, acceleration) = self.time_step_limits(i);
        courant.min(acceleration)
    }

    /// The Courant and the acceleration time step of particle `i` (s; infinite where the
    /// condition does not apply): Δt_C = C h / v_signal with the signal speed the Courant
    /// condition names ([`CourantCondition`]), and √(η ε / |a|) with ε the softening.
    fn time_step_limits(&self, i: usize) -> (f64, f64) {
        let st = &self.state;
        let ph = st.physics;
        let p = &st.particles;
        let mut courant = f64::INFINITY;
        if ph.hydro {
            // Monaghan (1992) is written with h = H/2, Monaghan (1997) with the support H.
            let length = match ph.courant_condition {
                CourantCondition::Viscous => 0.5 * p.smoothing_lengths_m[i],
                CourantCondition::SignalVelocity => p.smoothing_lengths_m[i],
            };
            courant = ph.courant * length / st.courant_signal_m_s[i];
            if ph.courant_stiffness {
                courant /= st.scheme.stiffness(i, p.smoothing_lengths_m[i]).sqrt();
            }
        }
        let a = norm(st.acc_m_s2[i]);
        let mut acceleration = f64::INFINITY;
        if a > 0.0 {
            let eps = ph.softening().length(p.smoothing_lengths_m[i]);
            acceleration = (ph.accel_eta * eps / a).sqrt();
        }
        (courant, acceleration)
    }

    /// The global time step (s): the smallest any particle allows.
    pub fn time_step(&self) -> f64 {
        (0..self.state.len())
            .into_par_iter()
            .map(|i| self.particle_time_step(i))
            .reduce(|| f64::INFINITY, f64::min)
    }

    /// Kicks particle i by `dt(i)` (s; 0 leaves it alone), with its evolved density where
    /// the interface scheme runs, raises u to the energy floor where one is set, then lets
    /// the energy scheme follow the change of u.
    fn kick(&mut self, dt: impl Fn(usize) -> f64 + Sync) -> Result<(), RunError> {
        let st = &mut self.state;
        let tau = st.physics.damping_timescale_s;
        let p = &mut st.particles;
        let (acc, du_dt) = (&st.acc_m_s2, &st.du_dt);
        p.velocities_m_s
            .par_iter_mut()
            .zip(p.internal_energies_j_kg.par_iter_mut())
            .enumerate()
            .for_each(|(i, (v, u))| {
                let dt = dt(i);
                if dt == 0.0 {
                    return;
                }
                let damp = tau.map_or(1.0, |tau| (-dt / tau).exp());
                for k in 0..3 {
                    v[k] = (v[k] + acc[i][k] * dt) * damp;
                }
                *u += du_dt[i] * dt;
            });
        if let Some(e) = st.evolved_density.as_mut() {
            e.kick(&dt);
        }
        st.raise_to_energy_floor(&|i| dt(i) != 0.0);
        let started = Instant::now();
        if st
            .scheme
            .after_kick(&mut st.particles, &st.eos_index, &dt, &st.du_dt)?
        {
            self.phases.add(Phase::Eos, started);
        }
        Ok(())
    }

    fn drift(&mut self, dt: f64) {
        let p = &mut self.state.particles;
        let periodic = self.state.physics.periodic_box();
        p.positions_m
            .par_iter_mut()
            .zip(&p.velocities_m_s)
            .for_each(|(x, v)| {
                for k in 0..3 {
                    x[k] += v[k] * dt;
                }
                // A particle leaving a periodic box through one face enters through the other.
                if let Some(b) = &periodic {
                    *x = b.wrap(*x);
                }
            });
    }

    /// One KDK step of length `dt` (s).
    pub fn step(&mut self, dt: f64) -> Result<(), RunError> {
        let (started, passes_s) = (Instant::now(), self.phases.passes_s());
        self.kick(|_| 0.5 * dt)?;
        self.drift(dt);
        self.compute_forces_for(Evaluation::All { lead_s: 0.5 * dt })?;
        self.kick(|_| 0.5 * dt)?;
        self.time_s += dt;
        self.rung_counts = vec![self.state.len() as u64];
        self.state.check()?;
        self.phases.close_step(started, passes_s);
        Ok(())
    }

    /// One step of hierarchical block time steps (powers of two): the block Δ = δ 2^K, with δ
    /// the smallest particle time step and K ≤ `max_rungs` (and K as small as the spread of
    /// time steps allows), is cut into 2^K substeps of δ. A particle on rung k steps Δ/2^k;
    /// all particles drift together each substep, and each kicks only at the start and end
    /// of its own steps (KDK per particle), with the acceleration of that moment. At the end
    /// of each of its steps a particle takes the rung its new time step asks for (a longer
    /// one only where the substep is a boundary of it). The time-step limiter (Saitoh &
    /// Makino 2009) keeps every particle's step within 2^[`crate::sph::forces::LIMITER_RUNGS`] of its active
    /// neighbours': a particle on a long step that a shock reaches mid-step is woken, its
    /// step cut to end at the next boundary of the rung asked for (the part of its opening
    /// kick beyond the shortened step is taken back). Returns Δ (s). At each substep only
    /// the particles whose step ends are evaluated (their neighbours enter with their last
    /// state), which is what makes block steps cheaper than global ones.
    pub fn step_block(&mut self, max_rungs: u32) -> Result<f64, RunError> {
        self.step_block_within(max_rungs, f64::INFINITY)
    }

    /// As [`Simulation::step_block`], with the block no longer than `max_delta_s` (s), e.g.
    /// to end exactly on a snapshot time.
    pub fn step_block_within(&mut self, max_rungs: u32, max_delta_s: f64) -> Result<f64, RunError> {
        let (started, passes_s) = (Instant::now(), self.phases.passes_s());
        let n = self.state.len();
        let dts: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| self.particle_time_step(i).min(max_delta_s))
            .collect();
        let (shortest, dt_min) =
            dts.iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (i, d)| if d < b.1 { (i, d) } else { b },
                );
        if !dt_min.is_finite() {
            return Err(RunError::NoTimeStep);
        }
        self.phases
            .count_smallest_step(self.time_step_limits(shortest), dt_min);
        // Particles nothing limits ride on the longest finite step.
        let dt_max = dts
            .iter()
            .copied()
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        let k_max = ((dt_max / dt_min).log2().floor().max(0.0) as u32).min(max_rungs);
        let ladder = Ladder {
            substeps: 1u64 << k_max,
            substep_s: dt_min,
            k_max,
        };
        let rungs: Vec<u32> = dts.iter().map(|&dt| ladder.rung_for(dt)).collect();
        self.rung_counts = vec![0; k_max as usize + 1];
        for &k in &rungs {
            self.rung_counts[k as usize] += 1;
        }
        self.steps = BlockSteps {
            start: vec![0; n],
            end: rungs.iter().map(|&k| ladder.stride(k)).collect(),
            rungs,
        };
        let half: Vec<f64> = self
            .steps
            .end
            .iter()
            .map(|&e| 0.5 * ladder.seconds(e))
            .collect();
        self.kick(|i| half[i])?;
        for s in 1..=ladder.substeps {
            self.drift(dt_min);
            let woken = self.compute_forces_for(Evaluation::StepsEndingAt {
                substep: s,
                substep_s: dt_min,
            })?;
            let kicks = self.close_and_open_steps(&ladder, s, max_delta_s, &woken);
            self.kick(|i| kicks[i])?;
        }
        self.steps = BlockSteps::new(n);
        self.time_s += ladder.seconds(ladder.substeps);
        self.state.check()?;
        self.phases.close_step(started, passes_s);
        Ok(ladder.seconds(ladder.substeps))
    }

    /// After the evaluation at substep `s`: the kick (s) of each particle. A particle whose
    /// step ends gets its closing half kick and, before the block's end, takes its next
    /// rung and that step's opening half kick; a particle the limiter wakes has its step
    /// cut short and the surplus of its opening kick taken back.
    fn close_and_open_steps(
        &mut self,
        ladder: &Ladder,
        s: u64,
        max_delta_s: f64,
        woken: &[u32],
    ) -> Vec<f64> {
        let mut kicks = vec![0.0; self.state.len()];
        for (i, kick) in kicks.iter_mut().enumerate() {
            let (start, end) = (self.steps.start[i], self.steps.end[i]);
            let wake = woken.get(i).copied().unwrap_or(0);
            if end == s {
                *kick = 0.5 * ladder.seconds(end - start);
                if s < ladder.substeps {
                    let wanted = ladder.rung_for(self.particle_time_step(i).min(max_delta_s));
                    let k = ladder.aligned_rung(wanted.max(wake), s);
                    self.steps.rungs[i] = k;
                    self.steps.start[i] = s;
                    self.steps.end[i] = s + ladder.stride(k);
                    *kick += 0.5 * ladder.seconds(ladder.stride(k));
                }
            } else if wake > self.steps.rungs[i] {
                let k = wake;
                // The next boundary of rung k after s (start is one, being a boundary of a
                // longer rung).
                let new_end = (s / ladder.stride(k) + 1) * ladder.stride(k);
                if new_end < end {
                    *kick = -0.5 * ladder.seconds(end - new_end);
                    self.steps.rungs[i] = k;
                    self.steps.end[i] = new_end;
                }
            }
        }
        kicks
    }
}

//! The force passes of one evaluation, in order: smoothing lengths and densities, the EOS
//! (after the energy scheme's hook), hydrodynamic forces and heating, gravity. Each pass
//! runs only where the physics has its effect (`None` in [`Physics`]'s accessors is the
//! effect switched off, and a pass that is off costs nothing). The passes know nothing of
//! time steps: the caller says which particles to evaluate and how far ahead to predict v
//! and u.

use super::phases::{Phase, PhaseTimes};
use super::ranks::Ranks;
use super::scheme::StepEnd;
use super::state::{norm, ParticleState};
use super::{FloorCounts, RunError};
use crate::eos::Eos;
use crate::gravity::{direct, GravityTree, Opening, RelativeError};
use crate::physics::{CourantCondition, GravitySolver, Physics, Softening};
use crate::sph::forces::{
    balsara_factor, hydro_forces, HydroInput, HydroOutput, Limiter, PressureForm,
};
use crate::sph::{smoothing_lengths_and_densities, Densities, DensityOptions, VelocitySums};
use crate::tree::Tree;
use rayon::prelude::*;
use std::sync::atomic::AtomicU32;
use std::time::Instant;

/// Which particles an evaluation computes, with what the stepper knows of them (all in
/// the tree order of the evaluation).
pub(crate) struct Selection<'a> {
    /// The particles evaluated; the others keep their last results.
    pub mask: &'a [bool],
    /// How far ahead (s) of the state each evaluated particle's v and u are predicted.
    pub lead_s: &'a [f64],
    /// Block steps: each particle's rung, for the time-step limiter; `None` with global
    /// steps.
    pub rungs: Option<&'a [u32]>,
}

/// Smoothing lengths are needed by hydro, and by gravity softened with them; a run with
/// neither makes no pass over the neighbours.
fn needs_smoothing_lengths(ph: &Physics) -> bool {
    ph.hydro
        || matches!(
            (ph.gravity_solver(), ph.softening()),
            (Some(_), Softening::TiedToSmoothingLength(_))
        )
}

impl ParticleState {
    /// Evaluates the particles `sel` selects at the current positions (`tree` of them, the
    /// state in its order). Returns, for block steps, the rung the time-step limiter asks
    /// each particle to wake to (0: none); empty where no limiter ran.
    pub(crate) fn evaluate(
        &mut self,
        tree: &Tree,
        sel: &Selection,
        phases: &mut PhaseTimes,
    ) -> Result<Vec<u32>, RunError> {
        let n = self.len();
        let all = sel.mask.iter().all(|&a| a);
        // With several ranks, this rank's share of the selection is what the density, hydro
        // and tree-gravity rows are computed for (`ranks`); the EOS pass is done for the
        // whole selection on every rank.
        let share = self.ranks.share(sel.mask);
        let active = share.as_deref().or((!all).then_some(sel.mask));
        phases.evaluations += 1;
        phases.active_particles += sel.mask.iter().filter(|&&a| a).count() as u64;
        let started = Instant::now();
        self.predict_evolved_densities(sel);
        let v_pred = self
            .physics
            .hydro
            .then(|| self.predicted_velocities(sel.lead_s));
        let mut velocity_sums = None;
        if needs_smoothing_lengths(&self.physics) {
            let balsara = v_pred.as_deref().filter(|_| self.physics.balsara_switch());
            velocity_sums = self.density_pass(tree, sel.mask, active, balsara)?;
        }
        phases.add(Phase::Density, started);
        let mut acc = vec![[0.0; 3]; n];
        let mut woken = Vec::new();
        if let Some(v_pred) = &v_pred {
            let started = Instant::now();
            self.eos_pass(sel)?;
            if let Some(sums) = &velocity_sums {
                self.update_balsara_factors(sums, sel.mask);
            }
            phases.add(Phase::Eos, started);
            let started = Instant::now();
            woken = self.hydro_pass(tree, sel, active, v_pred, &mut acc);
            phases.add(Phase::Hydro, started);
        }
        if let Some(g) = self.physics.gravity_solver() {
            let started = Instant::now();
            self.gravity_pass(tree, g, sel.mask, active, &mut acc);
            phases.add(Phase::Gravity, started);
        }
        for i in (0..n).filter(|&i| sel.mask[i]) {
            self.acc_m_s2[i] = acc[i];
        }
        self.ranks.rebalance();
        Ok(woken)
    }

    /// Support radii and (corrected) densities of the particles in `mask`, with the
    /// scheme's support terms when it asks for them; returns the Balsara switch's velocity
    /// sums at the velocities `balsara` (m/s) where given.
    fn density_pass(
        &mut self,
        tree: &Tree,
        mask: &[bool],
        active: Option<&[bool]>,
        balsara: Option<&[[f64; 3]]>,
    ) -> Result<Option<VelocitySums>, RunError> {
        let ph = self.physics;
        let started = Instant::now();
        let mut d = self.densities(tree, active, balsara);
        self.ranks.count_busy(started);
        self.gather_densities(&mut d);
        self.check_periodic_reach(&d.h_m, mask)?;
        // The estimates are copied into the particles and released here, before the forces
        // and gravity allocate theirs (at 6.4e6 particles they are 200 MB). Without the
        // correction the corrected density is the plain one (and 0 fell back).
        self.floors.surface_fallback += d.surface_fallbacks as u64;
        if let Some(fresh) = d.support.take() {
            self.scheme.take_support(fresh, mask);
        }
        // An evolved density is the interface scheme's own, predicted before this pass.
        let summed = ph.hydro && !ph.evolved_density();
        let p = &mut self.particles;
        for i in (0..p.len()).filter(|&i| mask[i]) {
            p.smoothing_lengths_m[i] = d.h_m[i];
            if summed {
                p.densities_kg_m3[i] = d.rho_corrected_kg_m3[i];
            }
        }
        Ok(d.velocity)
    }

    /// The Balsara factors of the particles in `mask` from the density pass's velocity sums
    /// and the densities and sound speeds the EOS pass just read; the first evaluation
    /// (every particle) gives every particle's.
    fn update_balsara_factors(&mut self, sums: &VelocitySums, mask: &[bool]) {
        let (p, c) = (&self.particles, &self.sound_speed_m_s);
        let fresh = |i: usize| {
            balsara_factor(
                sums.divergence[i],
                sums.curl[i],
                p.densities_kg_m3[i],
                c[i],
                p.smoothing_lengths_m[i],
            )
        };
        match self.balsara_factors.as_mut() {
            Some(kept) => {
                for i in (0..kept.len()).filter(|&i| mask[i]) {
                    kept[i] = fresh(i);
                }
            }
            None => {
                debug_assert!(
                    mask.iter().all(|&m| m),
                    "a first evaluation of some particles"
                );
                self.balsara_factors = Some((0..p.len()).map(fresh).collect());
            }
        }
    }

    /// In a periodic box, no support radius among `h_m` (m; those `mask` selects) may reach
    /// half the shortest edge: a pair would then be seen through two faces at once.
    fn check_periodic_reach(&self, h_m: &[f64], mask: &[bool]) -> Result<(), RunError> {
        let Some(b) = self.physics.periodic_box() else {
            return Ok(());
        };
        let limit = b.half_shortest_edge_m();
        match (0..h_m.len()).find(|&i| mask[i] && h_m[i] >= limit) {
            Some(i) => Err(RunError::bad_state(
                &self.particles,
                i,
                &format!(
                    "a support radius H = {:e} m reaching half the periodic box's shortest edge ({limit:e} m): the box holds too few particles across for the neighbour number",
                    h_m[i]
                ),
            )),
            None => Ok(()),
        }
    }

    /// Every rank's density rows on every rank (each computed its share; `ranks`).
    fn gather_densities(&self, d: &mut Densities) {
        let r = &self.ranks;
        for v in [
            &mut d.h_m,
            &mut d.rho_kg_m3,
            &mut d.rho_corrected_kg_m3,
            &mut d.f_imb,
        ] {
            r.sum(v);
        }
        d.surface_fallbacks = r.total(d.surface_fallbacks);
        if let Some(v) = d.velocity.as_mut() {
            r.sum(&mut v.divergence);
            r.sum(&mut v.curl);
        }
        if let Some(s) = d.support.as_mut() {
            r.sum(&mut s.density_factor);
            r.sum(&mut s.support_mass_kg);
            r.sum_vectors(&mut s.imbalance_gradient_m);
        }
    }

    /// The density pass's estimates of the particles `active` selects (all: `None`), with
    /// the scheme's support terms when it asks for them and the Balsara switch's velocity
    /// sums at the velocities `balsara` (m/s) where given.
    fn densities(
        &self,
        tree: &Tree,
        active: Option<&[bool]>,
        balsara: Option<&[[f64; 3]]>,
    ) -> Densities {
        let ph = self.physics;
        smoothing_lengths_and_densities(
            tree,
            &self.particles.smoothing_lengths_m,
            ph.neighbours,
            &self.particles.masses_kg,
            ph.kernel,
            DensityOptions {
                // Only hydro reads the corrected density; without it no estimator runs.
                surface: ph.surface_correction().map(|_| &self.surface),
                active,
                support_terms: self.scheme.support_terms(),
                material_ids: (self.eos.len() > 1).then_some(&self.particles.material_ids[..]),
                velocities_m_s: balsara,
            },
        )
    }

    /// Whether a resumed run must recompute what its checkpoint does not hold
    /// ([`Self::recompute_at_checkpoint`]).
    pub(crate) fn needs_recomputing(&self) -> bool {
        self.scheme.support_terms() || self.balsara_factors_missing()
    }

    /// With the Balsara switch, no factors kept: a checkpoint written before they were.
    fn balsara_factors_missing(&self) -> bool {
        self.physics.hydro && self.physics.balsara_switch() && self.balsara_factors.is_none()
    }

    /// Recomputes at the current positions and support radii (`tree` of them) what a
    /// checkpoint does not hold, leaving the particles as they are: the scheme's support
    /// terms, and the Balsara factors where the checkpoint has none (at its velocities,
    /// densities and sound speeds). A checkpoint is written between steps, where every
    /// particle was just evaluated at the positions it stores, so the support terms are those
    /// the interrupted run held, bit for bit (`tests/sim.rs`).
    pub(crate) fn recompute_at_checkpoint(&mut self, tree: &Tree) {
        let balsara = self
            .balsara_factors_missing()
            .then_some(&self.particles.velocities_m_s[..]);
        let d = self.densities(tree, None, balsara);
        let all = vec![true; self.len()];
        if let Some(fresh) = d.support {
            self.scheme.take_support(fresh, &all);
        }
        if let Some(sums) = &d.velocity {
            self.update_balsara_factors(sums, &all);
        }
    }

    /// The interface scheme's densities of the selected particles predicted to the
    /// evaluation's time, as the EOS reads them.
    fn predict_evolved_densities(&mut self, sel: &Selection) {
        if let Some(e) = &self.evolved_density {
            let rho = &mut self.particles.densities_kg_m3;
            for i in (0..rho.len()).filter(|&i| sel.mask[i]) {
                rho[i] = e.predicted(i, sel.lead_s[i]);
            }
        }
    }

    /// The energy scheme's hook, then pressures and sound speeds of the selected particles
    /// at the u they have at the evaluation's time.
    fn eos_pass(&mut self, sel: &Selection) -> Result<(), RunError> {
        let mask = sel.mask;
        self.scheme
            .before_eos(&mut self.particles, &self.eos_index, mask)?;
        let u_pred = self.predicted_energies(sel.lead_s);
        let states: Vec<_> = (0..self.len())
            .into_par_iter()
            .map(|i| {
                mask[i].then(|| {
                    self.eos[self.eos_index[i]].state(self.particles.densities_kg_m3[i], u_pred[i])
                })
            })
            .collect();
        let p = &mut self.particles;
        let mut floors = FloorCounts::default();
        for (i, s) in states.into_iter().enumerate() {
            let Some(s) = s else { continue };
            p.pressures_pa[i] = s.pressure_pa;
            self.sound_speed_m_s[i] = s.sound_speed_m_s;
            floors.pressure_floor += s.pressure_floored as u64;
            floors.min_sound_speed += s.sound_speed_floored as u64;
            floors.off_table += s.off_table as u64;
        }
        self.floors.pressure_floor += floors.pressure_floor;
        self.floors.min_sound_speed += floors.min_sound_speed;
        self.floors.off_table += floors.off_table;
        Ok(())
    }

    /// Velocities (m/s) predicted `lead[i]` seconds ahead with the last acceleration. After a
    /// KDK half kick and drift, v and u are half a step behind the positions; the pressure
    /// work, the viscosity and the EOS want them at the positions' time, or the energy
    /// equation is only first order in Δt (measured: the energy error of an expanding
    /// vapour ball halved with Δt). With no lead the state is used as it is.
    fn predicted_velocities(&self, lead: &[f64]) -> Vec<[f64; 3]> {
        let p = &self.particles;
        if lead.iter().all(|&l| l == 0.0) {
            return p.velocities_m_s.clone();
        }
        (0..p.len())
            .map(|i| {
                let (v, a) = (p.velocities_m_s[i], self.acc_m_s2[i]);
                [
                    v[0] + lead[i] * a[0],
                    v[1] + lead[i] * a[1],
                    v[2] + lead[i] * a[2],
                ]
            })
            .collect()
    }

    /// The specific energies (J/kg) the EOS reads: predicted `lead[i]` seconds ahead with the
    /// last heating rate as the velocities are ([`Self::predicted_velocities`]) where the
    /// scheme predicts them, as they are otherwise.
    fn predicted_energies(&self, lead: &[f64]) -> Vec<f64> {
        let p = &self.particles;
        if !self.scheme.predicts_energy() || lead.iter().all(|&l| l == 0.0) {
            return p.internal_energies_j_kg.clone();
        }
        // A prediction is not the state: one below zero (a particle whose u the next kick
        // would take there, where the run then stops or the energy floor acts, and is
        // counted) is read by the EOS as zero, the edge of its domain.
        (0..p.len())
            .map(|i| (p.internal_energies_j_kg[i] + lead[i] * self.du_dt[i]).max(0.0))
            .collect()
    }

    /// Hydrodynamic accelerations into `acc`, the scheme's du/dt and each particle's
    /// Courant signal speed, for the selected particles; returns the limiter's wake-up rungs.
    fn hydro_pass(
        &mut self,
        tree: &Tree,
        sel: &Selection,
        active: Option<&[bool]>,
        v_pred: &[[f64; 3]],
        acc: &mut [[f64; 3]],
    ) -> Vec<u32> {
        let ph = self.physics;
        let p = &self.particles;
        let factors = self.scheme.force_factors(p);
        let wake: Vec<AtomicU32> = match sel.rungs {
            Some(_) => (0..p.len()).map(|_| AtomicU32::new(0)).collect(),
            None => Vec::new(),
        };
        let started = Instant::now();
        let input = HydroInput {
            limiter: sel.rungs.map(|rungs| Limiter { rungs, wake: &wake }),
            pressure: match (&factors, ph.evolved_density()) {
                (Some(f), _) => PressureForm::Variational {
                    own: &f.own,
                    support: &f.support,
                    imbalance: &f.imbalance,
                },
                (None, true) => PressureForm::Interface,
                (None, false) => PressureForm::Symmetric,
            },
            tree,
            velocities_m_s: v_pred,
            masses_kg: &p.masses_kg,
            h_m: &p.smoothing_lengths_m,
            rho_kg_m3: &p.densities_kg_m3,
            p_pa: &p.pressures_pa,
            c_m_s: &self.sound_speed_m_s,
            kernel: ph.kernel,
            viscosity: ph.viscosity(),
            signal_approach_weight: ph.courant_approach_weight,
            active,
            balsara: self.balsara_factors.as_deref(),
        };
        let mut out = hydro_forces(&input);
        self.ranks.count_busy(started);
        let mut wake: Vec<u32> = wake.into_iter().map(AtomicU32::into_inner).collect();
        self.gather_hydro(&mut out, &mut wake);
        self.scheme.close_steps(
            &self.particles,
            &StepEnd {
                work_j_kg_s: &out.du_dt_pressure,
                heating_j_kg_s: &out.du_dt_viscous,
                opening_du_dt: &self.du_dt,
                half_step_s: sel.lead_s,
                mask: sel.mask,
            },
        );
        let p = &self.particles;
        for i in (0..p.len()).filter(|&i| sel.mask[i]) {
            acc[i] = out.acc_m_s2[i];
            self.du_dt[i] = self
                .scheme
                .du_dt(out.du_dt_pressure[i], out.du_dt_viscous[i]);
            self.courant_signal_m_s[i] = courant_signal(&ph, self.sound_speed_m_s[i], &out, i);
        }
        if let (Some(e), Some(rate)) = (self.evolved_density.as_mut(), &out.density_rate_per_s) {
            for i in (0..rate.len()).filter(|&i| sel.mask[i]) {
                e.set_rate(i, rate[i]);
            }
        }
        wake
    }

    /// Every rank's hydro rows, and the largest wake-up rung any rank asks of each particle,
    /// on every rank.
    fn gather_hydro(&self, out: &mut HydroOutput, wake: &mut [u32]) {
        let r = &self.ranks;
        r.sum_vectors(&mut out.acc_m_s2);
        for v in [
            &mut out.du_dt_pressure,
            &mut out.du_dt_viscous,
            &mut out.max_mu_m_s,
            &mut out.max_signal_m_s,
        ] {
            r.sum(v);
        }
        if let Some(rate) = out.density_rate_per_s.as_mut() {
            r.sum(rate);
        }
        r.max(wake);
    }

    /// Gravitational accelerations added into `acc` and potentials of the selected particles.
    fn gravity_pass(
        &mut self,
        tree: &Tree,
        solver: GravitySolver,
        mask: &[bool],
        active: Option<&[bool]>,
        acc: &mut [[f64; 3]],
    ) {
        let softening = self.physics.softening();
        let p = &self.particles;
        let n = p.len();
        let soft: Vec<f64> = p
            .smoothing_lengths_m
            .iter()
            .map(|&h| softening.length(h))
            .collect();
        let (a, phi) = match solver {
            GravitySolver::Tree { theta, tolerance } => {
                let opening = Opening {
                    theta,
                    relative: tolerance.zip(self.gravity_m_s2.as_deref()).map(
                        |(tolerance, previous_m_s2)| RelativeError {
                            tolerance,
                            previous_m_s2,
                        },
                    ),
                };
                walk_tree(&mut self.ranks, tree, (&p.masses_kg, &soft), |g| {
                    g.accelerations(opening, active)
                })
            }
            GravitySolver::Fmm { theta } => {
                walk_tree(&mut self.ranks, tree, (&p.masses_kg, &soft), |g| {
                    g.mutual_accelerations(theta, active)
                })
            }
            GravitySolver::Direct => direct(&p.positions_m, &p.masses_kg, &soft),
        };
        let p = &mut self.particles;
        let pot = p.potentials_j_kg.get_or_insert_with(|| vec![0.0; n]);
        for i in (0..n).filter(|&i| mask[i]) {
            for k in 0..3 {
                acc[i][k] += a[i][k];
            }
            pot[i] = phi[i];
        }
        if let Some(g) = self.gravity_m_s2.as_mut() {
            for i in (0..n).filter(|&i| mask[i]) {
                g[i] = norm(a[i]);
            }
        }
    }
}

/// The field `walk` computes on `tree` with the particles' masses and softening lengths
/// (this rank's rows), summed over the ranks.
fn walk_tree(
    ranks: &mut Ranks,
    tree: &Tree,
    (masses_kg, soft_m): (&[f64], &[f64]),
    walk: impl FnOnce(&GravityTree) -> (Vec<[f64; 3]>, Vec<f64>),
) -> (Vec<[f64; 3]>, Vec<f64>) {
    let started = Instant::now();
    let (mut a, mut phi) = walk(&GravityTree::new(tree, masses_kg, soft_m));
    ranks.count_busy(started);
    ranks.sum_vectors(&mut a);
    ranks.sum(&mut phi);
    (a, phi)
}

/// The signal speed particle `i`'s Courant condition divides by (m/s): with the viscous
/// condition c + 1.2(α c + β max μ) (Monaghan 1992), with the signal-velocity one the
/// largest v_sig over its pairs (Monaghan 1997, with the approach weight of the physics).
fn courant_signal(ph: &Physics, c: f64, out: &HydroOutput, i: usize) -> f64 {
    match ph.courant_condition {
        CourantCondition::Viscous => {
            let (alpha, beta) = ph.viscosity().map_or((0.0, 0.0), |v| (v.alpha, v.beta));
            c + 1.2 * (alpha * c + beta * out.max_mu_m_s[i])
        }
        CourantCondition::SignalVelocity => out.max_signal_m_s[i],
    }
}

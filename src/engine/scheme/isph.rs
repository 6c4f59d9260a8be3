//! ISPH (the paper's §4): each particle carries the label of its isentrope (u at ρ0; for a
//! tabulated material too, see [`IsentropeTable::of_table`]); u
//! follows that isentrope as the density changes, and only viscous heating moves a particle
//! to another one (a relabel after each kick). u cannot fall below the cold curve.
//!
//! With the variational pressure force ([`crate::sph::variational`]) the force is minus the
//! gradient of the energy the isentropes assign, so the work it does is what the isentropes
//! take; the scheme then holds that force's support terms from the last density pass.
//!
//! **Closing heated steps on the work** (`isph_relabel = "work"`). With such a force (the
//! variational one, or the interface scheme's on its evolved density) the force's work rate
//! on particle i is exactly the rate at which u moves along its isentrope. A KDK step still
//! splits the two: the kicks change the kinetic energy by the trapezoid of the work,
//! Δt/2 (w_open + w_close), while u moves along the isentrope by the exact integral. Classic
//! SPH integrates u by the same trapezoid as the kinetic energy, so its error does not build
//! up; ISPH's difference e_i = Δu_isentrope − Δt/2 (w_open + w_close), third order in Δt a
//! step, builds up where the compression is stiff. With `"work"` a particle that viscosity
//! heats in a step takes −e_i with its heating at the closing kick: its u changes by the
//! force's work and the heat, as classic SPH's does, and its label by the rest. −e_i is
//! bounded by the step's heat Δt/2 (q_open + q_close), so no step lowers a label, and a
//! particle no viscosity heats follows its isentrope exactly, as with `"heat"`.
//!
//! Measured (ΔE over the run, ISPH with "heat" / "work", classic SPH on the same case;
//! `cargo test --release --test isph_shocks -- --nocapture`): head-on 0.01 M⊕ planets at
//! 15 km/s with global steps, variational force, +4.4e-4 / +1.5e-4 (+5.3e-5) with the density
//! correction and +2.5e-4 / +7.7e-5 (+6.3e-5) without; on the evolved density +6.6e-5 /
//! +2.1e-5 (+4.4e-5). ISPH's error then follows classic SPH's in every shock case measured,
//! which is also where it loses what "heat" gained over classic SPH: 20 km/s slabs without
//! the correction −3.1e-4 / −8.0e-4 (−7.6e-4), and the head-on planets on block steps
//! −1.7e-3 / −2.0e-3 (−1.5e-3). A planet at rest drifts more with it
//! (`examples/equilibrium/rest_isph.toml`, 30 min: variational +8.9e-5 / +1.7e-4, evolved
//! −4.4e-6 / −1.3e-5; classic SPH −1.2e-6): steps closed on the work in some particles and
//! on the isentrope in the others do not cancel as classic SPH's do in all. So `"heat"`,
//! the paper's, is the default.

use super::{all_or_first_bad, Scheme, StepEnd};
use crate::engine::RunError;
use crate::eos::{IsentropeTable, MaterialEos};
use crate::sph::variational::{ForceFactors, SupportTerms};
use crate::tree::permute;
use gi_analysis::snapshot::Particles;
use rayon::prelude::*;

/// ISPH tabulates isentropes with labels (u at ρ0) up to this multiple of u_s'. Labels of
/// hot expanded states are large: vapour at u = 20 u_s' (a 20 km/s impact's ½v²) expanded
/// to 1e-12 ρ0 lies on the isentrope with v ≈ 2e7 u_s' (u ∝ ρ^a along the expanded-state
/// adiabat); a particle heated past the largest label stops the run with a clear error.
pub const ISPH_LABEL_MAX_FACTOR: f64 = 1e9;

/// ISPH's state: one isentrope table per material, and the variational force's terms.
pub(crate) struct Isph {
    /// By material, in the engine's EOS order.
    isentropes: Vec<IsentropeTable>,
    /// The pressure force is the variational one.
    variational: bool,
    /// The force's work is what the isentropes take: the variational force, or the
    /// interface scheme's force on its evolved density (`sph::evolved`).
    consistent_force: bool,
    /// Each particle's α, support-radius share and imbalance gradient from its last
    /// evaluation (variational force only; `None` before the first one).
    support: Option<SupportTerms>,
    /// Heated steps are closed on the force's work (`isph_relabel = "work"`, module doc).
    closes_on_work: bool,
    /// Where each particle's step opened, where they are closed on the work (`None` before
    /// the first evaluation or kick).
    open: Option<OpenSteps>,
    /// A checkpoint's step work, until the first evaluation or kick takes it.
    restored_work: Option<Vec<f64>>,
}

/// What ISPH closes each particle's step on (module doc), in the engine's order.
struct OpenSteps {
    /// u after the particle's last kick (J/kg); NaN before its first.
    u_j_kg: Vec<f64>,
    /// The pressure work of its last evaluation (J/kg/s); NaN before its first.
    work_j_kg_s: Vec<f64>,
    /// The change of u (J/kg) its next kick adds to the heating's: −e, bounded by the heat.
    closing_j_kg: Vec<f64>,
}

impl OpenSteps {
    fn new(n: usize, work_j_kg_s: Option<Vec<f64>>) -> Self {
        OpenSteps {
            u_j_kg: vec![f64::NAN; n],
            work_j_kg_s: work_j_kg_s.unwrap_or_else(|| vec![f64::NAN; n]),
            closing_j_kg: vec![0.0; n],
        }
    }
}

impl Isph {
    /// The isentrope tables of the materials `eos`, each labelled by u at ρ0 on its adiabats
    /// du = P/ρ² dρ (for a table too: [`IsentropeTable::of_table`]).
    /// `variational`: the pressure force is the variational one; `consistent_force`: its
    /// work is what the isentropes take (the variational force, or the interface scheme's);
    /// `closing`: `Some` where heated steps are closed on that work (`isph_relabel =
    /// "work"`), with a checkpoint's step work if it has one.
    pub(crate) fn new(
        eos: &[MaterialEos],
        variational: bool,
        consistent_force: bool,
        closing: Option<Option<Vec<f64>>>,
    ) -> Result<Self, RunError> {
        let isentropes = eos
            .iter()
            .map(|e| IsentropeTable::for_material(e, ISPH_LABEL_MAX_FACTOR))
            .collect();
        Ok(Isph {
            isentropes,
            variational,
            consistent_force,
            support: None,
            closes_on_work: closing.is_some(),
            open: None,
            restored_work: closing.flatten(),
        })
    }

    /// The label of the current (ρ, u) of each particle `which` selects, e.g. after viscous
    /// heating moved it to another isentrope; the others keep theirs (with no labels yet,
    /// every particle must be selected).
    fn relabel(
        &self,
        p: &mut Particles,
        eos_index: &[usize],
        which: impl Fn(usize) -> bool + Sync,
        failure: &str,
    ) -> Result<(), RunError> {
        let old = p.isentrope_labels_j_kg.as_deref();
        let labels: Vec<Option<f64>> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                let table = &self.isentropes[eos_index[i]];
                let (rho, u) = (p.densities_kg_m3[i], p.internal_energies_j_kg[i]);
                match (which(i), old) {
                    (false, Some(old)) => Some(old[i]),
                    (true, Some(old)) => table.relabel(rho, u, old[i]),
                    (true, None) => table.label(rho, u),
                    (false, None) => unreachable!("without labels every particle is selected"),
                }
            })
            .collect();
        p.isentrope_labels_j_kg = Some(all_or_first_bad(p, labels, failure)?);
        Ok(())
    }
}

impl Isph {
    /// The open steps of `n` particles, where heated steps are closed on the work.
    fn open_steps(&mut self, n: usize) -> Option<&mut OpenSteps> {
        if !self.closes_on_work {
            return None;
        }
        let restored = &mut self.restored_work;
        Some(
            self.open
                .get_or_insert_with(|| OpenSteps::new(n, restored.take())),
        )
    }
}

impl Scheme for Isph {
    fn support_terms(&self) -> bool {
        self.variational
    }

    fn stiffness(&self, i: usize, h_m: f64) -> f64 {
        self.support.as_ref().map_or(1.0, |t| t.stiffness(i, h_m))
    }

    fn take_support(&mut self, fresh: SupportTerms, mask: &[bool]) {
        match &mut self.support {
            Some(terms) => terms.update_from(&fresh, |i| mask[i]),
            None => self.support = Some(fresh),
        }
    }

    fn check_resumable(&self, particles: &Particles) -> Result<(), RunError> {
        match particles.isentrope_labels_j_kg {
            Some(_) => Ok(()),
            None => Err(RunError::Checkpoint(
                "an ISPH run's checkpoint lacks the isentrope labels".into(),
            )),
        }
    }

    /// With labels known, puts u on each particle's isentrope at its new density; without
    /// (the first evaluation), finds the labels of the current (ρ, u).
    fn before_eos(
        &self,
        p: &mut Particles,
        eos_index: &[usize],
        mask: &[bool],
    ) -> Result<(), RunError> {
        let Some(labels) = &p.isentrope_labels_j_kg else {
            return self.relabel(p, eos_index, |_| true, "a state outside its isentrope table (below the cold curve, or hotter than its largest label)");
        };
        let u: Vec<Option<f64>> = (0..p.len())
            .into_par_iter()
            .map(|i| match mask[i] {
                true => self.isentropes[eos_index[i]].energy(p.densities_kg_m3[i], labels[i]),
                false => Some(p.internal_energies_j_kg[i]),
            })
            .collect();
        p.internal_energies_j_kg = all_or_first_bad(p, u, "a density outside its isentrope table")?;
        Ok(())
    }

    /// ISPH's du/dt is the heating alone (u is on the isentrope at the new density
    /// already). With a force whose work is what the isentropes take (the variational one,
    /// or the interface scheme's) the pressure then includes the entropy gained by the
    /// evaluation's time, so the trapezoid of the force's work over a drift uses the
    /// entropy of the drift's isentrope (without it ISPH's energy error on 20 km/s slabs is
    /// first order in Δt, +4.9e-3 at C = 0.3 with the variational force, +3.8e-3 with the
    /// evolved density). With the symmetric force on eq. 7's density, whose work is not
    /// what the isentropes take, the same prediction makes the loss larger (−1.2e-2 against
    /// −8.2e-3 there), so u is kept as it is.
    fn predicts_energy(&self) -> bool {
        self.consistent_force
    }

    fn force_factors(&self, p: &Particles) -> Option<ForceFactors> {
        self.support
            .as_ref()
            .map(|t| t.force_factors(&p.pressures_pa, &p.densities_kg_m3))
    }

    /// u moves along isentropes by itself; only viscous heating is integrated.
    fn du_dt(&self, _pressure_work: f64, viscous_heating: f64) -> f64 {
        viscous_heating
    }

    /// Each closing step's e (module doc), taken with the heating by the next kick.
    fn close_steps(&mut self, p: &Particles, end: &StepEnd) {
        let u = &p.internal_energies_j_kg;
        let Some(open) = self.open_steps(u.len()) else {
            return;
        };
        open.closing_j_kg
            .par_iter_mut()
            .zip(open.work_j_kg_s.par_iter_mut())
            .enumerate()
            .filter(|&(i, _)| end.mask[i])
            .for_each(|(i, (closing, work))| {
                let half = end.half_step_s[i];
                // Before a particle's first kick u_j_kg is NaN, and so is e: nothing closes.
                let e = u[i] - open.u_j_kg[i] - half * (*work + end.work_j_kg_s[i]);
                // ISPH's du/dt is the heating.
                let heat = half * (end.opening_du_dt[i] + end.heating_j_kg_s[i]);
                if e.is_finite() && heat > 0.0 {
                    *closing = -e.clamp(-heat, heat);
                }
                *work = end.work_j_kg_s[i];
            });
    }

    fn step_work(&self) -> Option<&[f64]> {
        match &self.open {
            Some(open) => Some(&open.work_j_kg_s),
            None => self.restored_work.as_deref(),
        }
    }

    /// Adds each kicked particle's closing change to its heating; the particles these moved
    /// need a new label.
    fn after_kick(
        &mut self,
        p: &mut Particles,
        eos_index: &[usize],
        dt: &(dyn Fn(usize) -> f64 + Sync),
        du_dt: &[f64],
    ) -> Result<bool, RunError> {
        let n = p.len();
        let mut moved: Vec<bool> = (0..n).map(|i| dt(i) != 0.0 && du_dt[i] != 0.0).collect();
        if let Some(open) = self.open_steps(n) {
            let u = &mut p.internal_energies_j_kg;
            for i in (0..n).filter(|&i| dt(i) != 0.0) {
                if open.closing_j_kg[i] != 0.0 {
                    u[i] += open.closing_j_kg[i];
                    open.closing_j_kg[i] = 0.0;
                    moved[i] = true;
                }
                open.u_j_kg[i] = u[i];
            }
        }
        if !moved.contains(&true) {
            return Ok(false);
        }
        self.relabel(
            p,
            eos_index,
            |i| moved[i],
            "a state outside its isentrope table after viscous heating",
        )?;
        Ok(true)
    }

    fn permute(&mut self, order: &[usize]) {
        if let Some(open) = &mut self.open {
            for v in [
                &mut open.u_j_kg,
                &mut open.work_j_kg_s,
                &mut open.closing_j_kg,
            ] {
                *v = permute(v, order);
            }
        }
        if let Some(terms) = &self.support {
            self.support = Some(terms.permuted(order));
        }
    }
}

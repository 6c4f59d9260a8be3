//! Time integration: kick–drift–kick leapfrog with a global time step or hierarchical block
//! steps, every physical effect of [`Physics`] a runtime choice that costs nothing when off.
//!
//! One step of length Δt: v += ½aΔt, u += ½(du/dt)Δt; x += vΔt; recompute a and du/dt;
//! v += ½aΔt, u += ½(du/dt)Δt. Δt is the smallest of the Courant condition the physics
//! names ([`CourantCondition`]: with the viscosity term, Δt_C = C h/(c + 1.2(α c + β max μ)),
//! Monaghan 1992, h = H/2; or by the signal velocity, Δt_C = C H / max v_sig, Monaghan 1997)
//! and the acceleration condition √(η ε / |a|) (ε the softening).

use crate::eos::{Eos, IsentropeTable, MaterialEos};
use crate::gravity::{direct, GravityTree};
use crate::physics::{
    CourantCondition, EnergyScheme, GravitySolver, Physics, PhysicsError, PressureForce, Softening,
};
use crate::sph::forces::{hydro_forces, HydroInput, Limiter, PressureForm};
use crate::sph::surface::SurfaceCorrection;
use crate::sph::variational::{support_accelerations, SupportTerms};
use crate::sph::{smoothing_lengths_and_densities, DensityOptions};
use crate::tree::{permute, Tree};
use gi_analysis::material::{MaterialError, MaterialTable};
use gi_analysis::snapshot::Particles;
use rayon::prelude::*;
use std::sync::atomic::AtomicU32;
use std::time::Instant;

mod phases;
use phases::Phase;
pub use phases::PhaseTimes;

/// ISPH tabulates isentropes with labels (u at ρ0) up to this multiple of u_s'. Labels of
/// hot expanded states are large: vapour at u = 20 u_s' (a 20 km/s impact's ½v²) expanded
/// to 1e-12 ρ0 lies on the isentrope with v ≈ 2e7 u_s' (u ∝ ρ^a along the expanded-state
/// adiabat); a particle heated past the largest label stops the run with a clear error.
pub const ISPH_LABEL_MAX_FACTOR: f64 = 1e9;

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

/// Which particles a force evaluation is for.
#[derive(Debug, Clone, Copy)]
enum Evaluation {
    /// Every particle, with v and u predicted `lead_s` (s) ahead.
    All { lead_s: f64 },
    /// Block steps: the particles whose step ends at this substep (of `substep_s` s each).
    StepsEndingAt { substep: u64, substep_s: f64 },
}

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

/// Counts of floors acting (physics, not errors, but visible).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FloorCounts {
    pub pressure_floor: u64,
    pub min_sound_speed: u64,
    /// EOS evaluations off a tabulated material's grid (given the grid edge's values).
    pub off_table: u64,
    /// Density evaluations whose linear surface estimate fell back to the uniform one.
    pub surface_fallback: u64,
}

/// A running simulation.
pub struct Simulation {
    pub particles: Particles,
    pub physics: Physics,
    pub time_s: f64,
    /// EOS of each particle's material, by index into `eos`.
    eos: Vec<MaterialEos>,
    eos_index: Vec<usize>,
    /// Isentrope tables by material (ISPH only; never built otherwise).
    isentropes: Vec<IsentropeTable>,
    surface: SurfaceCorrection,
    pub acc_m_s2: Vec<[f64; 3]>,
    pub du_dt: Vec<f64>,
    pub sound_speed_m_s: Vec<f64>,
    /// The signal speed (m/s) each particle's Courant condition divides by (see
    /// [`Simulation::time_step_limits`]), from its last evaluation.
    courant_signal_m_s: Vec<f64>,
    pub floors: FloorCounts,
    /// Each particle's block time-step rung (0 with global steps).
    rungs: Vec<u32>,
    /// The substeps of the block at which each particle's current step began and ends
    /// (0 with global steps).
    step_start: Vec<u64>,
    step_end: Vec<u64>,
    /// Particles on each rung (0 = the longest step) in the last step.
    pub rung_counts: Vec<u64>,
    /// ISPH's variational pressure force: each particle's plain density, ∂ρ/∂H and support
    /// pair from its last evaluation (`None` for classic SPH, and before the first one).
    support: Option<SupportTerms>,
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
    pub floors: FloorCounts,
}

/// The EOS of each material present, and each particle's index into them.
fn eos_of(
    particles: &Particles,
    table: &MaterialTable,
) -> Result<(Vec<MaterialEos>, Vec<usize>), RunError> {
    let mut ids: Vec<i32> = particles.material_ids.clone();
    ids.sort_unstable();
    ids.dedup();
    let eos = ids
        .iter()
        .map(|&id| {
            let m = table.by_id(id).map_err(|_| RunError::UnknownMaterial(id))?;
            MaterialEos::new(m).map_err(RunError::Material)
        })
        .collect::<Result<Vec<_>, RunError>>()?;
    let eos_index = particles
        .material_ids
        .iter()
        .map(|id| ids.binary_search(id).expect("collected above"))
        .collect();
    Ok((eos, eos_index))
}

/// ISPH's isentrope table of each material (none for classic SPH).
fn isentrope_tables(
    eos: &[MaterialEos],
    physics: Physics,
) -> Result<Vec<IsentropeTable>, RunError> {
    match physics.energy {
        EnergyScheme::Isph => eos
            .iter()
            .map(|e| {
                let t = e.tillotson().ok_or_else(|| {
                    RunError::Material(MaterialError::NotTillotson {
                        name: e.name().to_string(),
                        purpose: "ISPH's isentrope labels".into(),
                    })
                })?;
                Ok(IsentropeTable::new(
                    t,
                    ISPH_LABEL_MAX_FACTOR * t.params().us2_j_kg,
                ))
            })
            .collect(),
        EnergyScheme::Classic => Ok(Vec::new()),
    }
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl Simulation {
    /// Sets up a run of `particles` (their densities, pressures and smoothing lengths are
    /// recomputed) and evaluates the forces at the start.
    pub fn new(
        particles: Particles,
        table: &MaterialTable,
        physics: Physics,
    ) -> Result<Self, RunError> {
        let n = particles.len();
        let mut particles = particles;
        // Labels are (re)computed from the initial state.
        particles.isentrope_labels_j_kg = None;
        let at_rest = IntegratorState {
            time_s: 0.0,
            acc_m_s2: vec![[0.0; 3]; n],
            du_dt: vec![0.0; n],
            sound_speed_m_s: vec![0.0; n],
            courant_signal_m_s: vec![0.0; n],
            floors: FloorCounts::default(),
        };
        let mut sim = Self::assemble(particles, table, physics, at_rest)?;
        sim.compute_forces()?;
        // The profile is of the steps; the set-up's evaluation is not one.
        sim.phases = PhaseTimes::default();
        Ok(sim)
    }

    /// The integrator state a checkpoint stores with the particles.
    pub fn integrator_state(&self) -> IntegratorState {
        IntegratorState {
            time_s: self.time_s,
            acc_m_s2: self.acc_m_s2.clone(),
            du_dt: self.du_dt.clone(),
            sound_speed_m_s: self.sound_speed_m_s.clone(),
            courant_signal_m_s: self.courant_signal_m_s.clone(),
            floors: self.floors,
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
        ];
        if lengths.iter().any(|&l| l != n) {
            return Err(RunError::Checkpoint(format!(
                "integrator state has {lengths:?} entries for {n} particles"
            )));
        }
        if physics.energy == EnergyScheme::Isph && particles.isentrope_labels_j_kg.is_none() {
            return Err(RunError::Checkpoint(
                "an ISPH run's checkpoint lacks the isentrope labels".into(),
            ));
        }
        let mut sim = Self::assemble(particles, table, physics, state)?;
        if sim.variational() {
            sim.recompute_support();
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
        physics.check()?;
        let n = particles.len();
        let (eos, eos_index) = eos_of(&particles, table)?;
        let isentropes = isentrope_tables(&eos, physics)?;
        Ok(Simulation {
            particles,
            physics,
            time_s: state.time_s,
            eos,
            eos_index,
            isentropes,
            surface: SurfaceCorrection::new(physics.kernel, physics.surface_estimator),
            acc_m_s2: state.acc_m_s2,
            du_dt: state.du_dt,
            sound_speed_m_s: state.sound_speed_m_s,
            courant_signal_m_s: state.courant_signal_m_s,
            floors: state.floors,
            rungs: vec![0; n],
            step_start: vec![0; n],
            step_end: vec![0; n],
            rung_counts: Vec::new(),
            support: None,
            phases: PhaseTimes::default(),
        })
    }

    /// Smoothing lengths, densities, EOS, hydrodynamic forces and gravity at the current
    /// positions.
    pub fn compute_forces(&mut self) -> Result<(), RunError> {
        self.compute_forces_for(Evaluation::All { lead_s: 0.0 })
            .map(drop)
    }

    /// Velocities (m/s) and, for classic SPH, specific energies (J/kg) predicted `lead[i]`
    /// seconds ahead with the last acceleration and heating rate. After a KDK half kick and
    /// drift, v and u are half a step behind the positions; the pressure work, the viscosity
    /// and the EOS want them at the positions' time, or the energy equation is only first
    /// order in Δt (measured: the energy error of an expanding vapour ball halved with Δt).
    /// With no lead the state is used as it is.
    fn predicted(&self, lead: &[f64]) -> (Vec<[f64; 3]>, Vec<f64>) {
        let p = &self.particles;
        if lead.iter().all(|&l| l == 0.0) {
            return (p.velocities_m_s.clone(), p.internal_energies_j_kg.clone());
        }
        let v = (0..p.len())
            .map(|i| {
                let (v, a) = (p.velocities_m_s[i], self.acc_m_s2[i]);
                [
                    v[0] + lead[i] * a[0],
                    v[1] + lead[i] * a[1],
                    v[2] + lead[i] * a[2],
                ]
            })
            .collect();
        // Classic SPH's du/dt is the pressure work and the heating; ISPH's is the heating
        // alone (u is on the isentrope at the new density already). With the variational
        // force the pressure then includes the entropy gained by the evaluation's time, so
        // the trapezoid of the force's work over a drift uses the entropy of the drift's
        // isentrope (without it ISPH's energy error on 20 km/s slabs is first order in Δt,
        // +4.9e-3 at C = 0.3). With the symmetric force, whose work is not what the
        // isentropes take, the same prediction makes the loss larger (−1.2e-2 against
        // −8.2e-3 there), so ISPH keeps u as it is.
        let u = match (self.physics.energy, self.variational()) {
            (EnergyScheme::Isph, false) => p.internal_energies_j_kg.clone(),
            _ => (0..p.len())
                .map(|i| (p.internal_energies_j_kg[i] + lead[i] * self.du_dt[i]).max(0.0))
                .collect(),
        };
        (v, u)
    }

    /// As [`Simulation::compute_forces`], for the particles `evaluation` names only; the
    /// others keep their smoothing lengths, densities, pressures, accelerations and heating
    /// rates. The tree is rebuilt (and the particles reordered) every time. Returns, for block
    /// steps, the rung the time-step limiter asks each particle (in the new order) to wake
    /// to (0: none); empty where no limiter ran.
    fn compute_forces_for(&mut self, evaluation: Evaluation) -> Result<Vec<u32>, RunError> {
        // A NaN or infinity that a kick or drift produced must stop the run here, naming
        // the particle, before it reaches the tree and the neighbour searches.
        self.check_state()?;
        let n = self.particles.len();
        let ph = self.physics;
        // Every evaluation follows a drift, so the tree is rebuilt rather than refitted: the
        // build (a parallel Morton sort) costs 0.5 % of a step at 1e5 particles (2 ms of
        // 431 ms, `cargo bench --bench engine`), and it keeps the particles in curve order.
        let started = Instant::now();
        let tree = self.curve_ordered_tree();
        self.phases.add(Phase::Tree, started);
        // Masks and leads are taken after the reorder, in the order the passes use.
        let (mask, lead): (Vec<bool>, Vec<f64>) = match evaluation {
            Evaluation::All { lead_s } => (vec![true; n], vec![lead_s; n]),
            Evaluation::StepsEndingAt { substep, substep_s } => (0..n)
                .map(|i| match self.step_end[i] == substep {
                    // v and u are those of the step's midpoint: predict them half a step.
                    true => (
                        true,
                        0.5 * (substep - self.step_start[i]) as f64 * substep_s,
                    ),
                    false => (false, 0.0),
                })
                .unzip(),
        };
        let lead = &lead[..];
        let all = mask.iter().all(|&a| a);
        let mask_opt = (!all).then_some(mask.as_slice());
        // Smoothing lengths are needed by hydro, and by gravity softened with them; a run
        // with neither makes no pass over the neighbours.
        let needs_h = ph.hydro
            || matches!(
                (ph.gravity_solver(), ph.softening()),
                (Some(_), Softening::TiedToSmoothingLength(_))
            );
        self.phases.evaluations += 1;
        self.phases.active_particles += mask.iter().filter(|&&a| a).count() as u64;
        let started = Instant::now();
        let d = needs_h.then(|| {
            smoothing_lengths_and_densities(
                &tree,
                &self.particles.smoothing_lengths_m,
                ph.neighbours,
                &self.particles.masses_kg,
                ph.kernel,
                DensityOptions {
                    // Only hydro reads the corrected density; without it no estimator runs.
                    surface: ph.surface_correction().map(|_| &self.surface),
                    active: mask_opt,
                    support_terms: self.variational(),
                },
            )
        });
        // The estimates are copied into the particles and released here, before the forces
        // and gravity allocate theirs (at 6.4e6 particles they are 200 MB).
        if let Some(mut d) = d {
            // Without the correction the corrected density is the plain one (and 0 fell back).
            self.floors.surface_fallback += d.surface_fallbacks as u64;
            if let Some(fresh) = d.support.take() {
                match &mut self.support {
                    Some(terms) => terms.update_from(&fresh, |i| mask[i]),
                    None => self.support = Some(fresh),
                }
            }
            let p = &mut self.particles;
            for i in (0..n).filter(|&i| mask[i]) {
                p.smoothing_lengths_m[i] = d.h_m[i];
                if ph.hydro {
                    p.densities_kg_m3[i] = d.rho_corrected_kg_m3[i];
                }
            }
        }
        self.phases.add(Phase::Density, started);
        let mut acc = vec![[0.0; 3]; n];
        let mut woken = Vec::new();
        if ph.hydro {
            let started = Instant::now();
            if ph.energy == EnergyScheme::Isph {
                self.follow_isentropes(&mask)?;
            }
            let (v_pred, u_pred) = self.predicted(lead);
            let states: Vec<_> = (0..n)
                .into_par_iter()
                .map(|i| {
                    mask[i].then(|| {
                        self.eos[self.eos_index[i]]
                            .state(self.particles.densities_kg_m3[i], u_pred[i])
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
            self.phases.add(Phase::Eos, started);
            let started = Instant::now();
            let factors = self
                .support
                .as_ref()
                .map(|t| t.force_factors(&p.pressures_pa, &p.densities_kg_m3, &p.masses_kg));
            let wake: Vec<AtomicU32> = match evaluation {
                Evaluation::StepsEndingAt { .. } => (0..n).map(|_| AtomicU32::new(0)).collect(),
                Evaluation::All { .. } => Vec::new(),
            };
            let out = hydro_forces(&HydroInput {
                limiter: (!wake.is_empty()).then_some(Limiter {
                    rungs: &self.rungs,
                    wake: &wake,
                }),
                pressure: factors.as_ref().map_or(PressureForm::Symmetric, |f| {
                    PressureForm::Variational {
                        own: &f.own,
                        imbalance: &f.imbalance,
                    }
                }),
                tree: &tree,
                velocities_m_s: &v_pred,
                masses_kg: &p.masses_kg,
                h_m: &p.smoothing_lengths_m,
                rho_kg_m3: &p.densities_kg_m3,
                p_pa: &p.pressures_pa,
                c_m_s: &self.sound_speed_m_s,
                kernel: ph.kernel,
                viscosity: ph.viscosity(),
                active: mask_opt,
            });
            woken = wake.into_iter().map(AtomicU32::into_inner).collect();
            let support = match (&self.support, &factors) {
                (Some(t), Some(f)) => {
                    Some(support_accelerations(t, f, &p.positions_m, &p.masses_kg))
                }
                _ => None,
            };
            for i in (0..n).filter(|&i| mask[i]) {
                acc[i] = out.acc_m_s2[i];
                if let Some(a) = &support {
                    for k in 0..3 {
                        acc[i][k] += a[i][k];
                    }
                }
                // ISPH moves u along isentropes itself; only viscous heating is integrated.
                self.du_dt[i] = match ph.energy {
                    EnergyScheme::Classic => out.du_dt_pressure[i] + out.du_dt_viscous[i],
                    EnergyScheme::Isph => out.du_dt_viscous[i],
                };
                self.courant_signal_m_s[i] = match ph.courant_condition {
                    CourantCondition::Viscous => {
                        let c = self.sound_speed_m_s[i];
                        let (alpha, beta) =
                            ph.viscosity().map_or((0.0, 0.0), |v| (v.alpha, v.beta));
                        c + 1.2 * (alpha * c + beta * out.max_mu_m_s[i])
                    }
                    CourantCondition::SignalVelocity => out.max_signal_m_s[i],
                };
            }
            self.phases.add(Phase::Hydro, started);
        }
        if let Some(g) = ph.gravity_solver() {
            let started = Instant::now();
            let p = &mut self.particles;
            let soft: Vec<f64> = p
                .smoothing_lengths_m
                .iter()
                .map(|&h| ph.softening().length(h))
                .collect();
            let (a, phi) = match g {
                GravitySolver::Tree { theta } => {
                    GravityTree::new(&tree, &p.masses_kg, &soft).accelerations(theta, mask_opt)
                }
                GravitySolver::Direct => direct(&p.positions_m, &p.masses_kg, &soft),
            };
            let pot = p.potentials_j_kg.get_or_insert_with(|| vec![0.0; n]);
            for i in (0..n).filter(|&i| mask[i]) {
                for k in 0..3 {
                    acc[i][k] += a[i][k];
                }
                pot[i] = phi[i];
            }
            self.phases.add(Phase::Gravity, started);
        }
        for i in (0..n).filter(|&i| mask[i]) {
            self.acc_m_s2[i] = acc[i];
        }
        self.check_state()?;
        Ok(woken)
    }

    /// ISPH: with labels known, puts u on each particle's isentrope at its new density;
    /// without (the first evaluation), finds the labels of the current (ρ, u).
    /// Only the particles in `mask` (those whose density was just recomputed) move.
    fn follow_isentropes(&mut self, mask: &[bool]) -> Result<(), RunError> {
        let Some(labels) = &self.particles.isentrope_labels_j_kg else {
            return self.relabel(|_| true, "a state outside its isentrope table (below the cold curve, or hotter than its largest label)");
        };
        let p = &self.particles;
        let u: Vec<Option<f64>> = (0..p.len())
            .into_par_iter()
            .map(|i| match mask[i] {
                true => self.isentropes[self.eos_index[i]].energy(p.densities_kg_m3[i], labels[i]),
                false => Some(p.internal_energies_j_kg[i]),
            })
            .collect();
        self.particles.internal_energies_j_kg =
            self.all_or_first_bad(u, "a density outside its isentrope table")?;
        Ok(())
    }

    /// ISPH: the label of the current (ρ, u) of each particle `which` selects, e.g. after
    /// viscous heating moved it to another isentrope; the others keep theirs (with no labels
    /// yet, every particle must be selected).
    fn relabel(
        &mut self,
        which: impl Fn(usize) -> bool + Sync,
        failure: &str,
    ) -> Result<(), RunError> {
        let p = &self.particles;
        let old = p.isentrope_labels_j_kg.as_deref();
        let labels: Vec<Option<f64>> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                let table = &self.isentropes[self.eos_index[i]];
                let (rho, u) = (p.densities_kg_m3[i], p.internal_energies_j_kg[i]);
                match (which(i), old) {
                    (false, Some(old)) => Some(old[i]),
                    (true, Some(old)) => table.relabel(rho, u, old[i]),
                    (true, None) => table.label(rho, u),
                    (false, None) => unreachable!("without labels every particle is selected"),
                }
            })
            .collect();
        self.particles.isentrope_labels_j_kg = Some(self.all_or_first_bad(labels, failure)?);
        Ok(())
    }

    /// The values, or the bad state of the first particle (lowest index, so the error does
    /// not depend on thread scheduling) that has none.
    fn all_or_first_bad(&self, values: Vec<Option<f64>>, what: &str) -> Result<Vec<f64>, RunError> {
        match values.iter().position(Option::is_none) {
            Some(i) => Err(self.bad_state(i, what)),
            None => Ok(values.into_iter().flatten().collect()),
        }
    }

    fn bad_state(&self, i: usize, what: &str) -> RunError {
        let p = &self.particles;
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

    /// Puts every per-particle array in the tree's Morton order, so neighbour and gravity walks
    /// touch memory in order (and a future domain is a contiguous range of the curve).
    fn reorder(&mut self, order: &[usize]) {
        self.particles.permute(order);
        self.eos_index = permute(&self.eos_index, order);
        self.acc_m_s2 = permute(&self.acc_m_s2, order);
        self.du_dt = permute(&self.du_dt, order);
        self.sound_speed_m_s = permute(&self.sound_speed_m_s, order);
        self.courant_signal_m_s = permute(&self.courant_signal_m_s, order);
        self.rungs = permute(&self.rungs, order);
        self.step_start = permute(&self.step_start, order);
        self.step_end = permute(&self.step_end, order);
        if let Some(terms) = &self.support {
            self.support = Some(terms.permuted(order));
        }
    }

    /// The tree of the current positions, with every per-particle array put in its order.
    fn curve_ordered_tree(&mut self) -> Tree {
        let mut tree = Tree::build(&self.particles.positions_m);
        if !tree.is_identity_order() {
            self.reorder(&tree.order);
            tree.adopt_order();
        }
        tree
    }

    /// Whether the pressure force is the variational one ([`crate::sph::variational`]),
    /// whose work is what ISPH's isentropes take.
    fn variational(&self) -> bool {
        self.physics.hydro && self.physics.pressure_force == PressureForce::Variational
    }

    /// The support terms of every particle at the current positions and support radii. A
    /// checkpoint is written between steps, where every particle was just evaluated at the
    /// positions it stores, so these are the terms the interrupted run held, bit for bit
    /// (`tests/sim.rs`).
    fn recompute_support(&mut self) {
        let tree = self.curve_ordered_tree();
        let d = smoothing_lengths_and_densities(
            &tree,
            &self.particles.smoothing_lengths_m,
            self.physics.neighbours,
            &self.particles.masses_kg,
            self.physics.kernel,
            DensityOptions {
                surface: self.physics.surface_correction().map(|_| &self.surface),
                active: None,
                support_terms: true,
            },
        );
        self.support = d.support;
    }

    /// A NaN or infinity anywhere, or a negative internal energy, stops the run.
    fn check_state(&self) -> Result<(), RunError> {
        let p = &self.particles;
        for i in 0..p.len() {
            let finite = p.positions_m[i]
                .iter()
                .chain(&p.velocities_m_s[i])
                .chain(&self.acc_m_s2[i])
                .all(|v| v.is_finite())
                && p.internal_energies_j_kg[i].is_finite()
                && self.du_dt[i].is_finite();
            let what = if !finite {
                Some("a non-finite position, velocity, acceleration or energy")
            } else if p.internal_energies_j_kg[i] < 0.0 {
                Some("a negative internal energy")
            } else {
                None
            };
            if let Some(what) = what {
                return Err(self.bad_state(i, what));
            }
        }
        Ok(())
    }

    /// The time step particle `i` allows (s).
    fn particle_time_step(&self, i: usize) -> f64 {
        let (courant, acceleration) = self.time_step_limits(i);
        courant.min(acceleration)
    }

    /// The Courant and the acceleration time step of particle `i` (s; infinite where the
    /// condition does not apply).
    fn time_step_limits(&self, i: usize) -> (f64, f64) {
        let ph = self.physics;
        let p = &self.particles;
        let mut courant = f64::INFINITY;
        if ph.hydro {
            // Monaghan (1992) is written with h = H/2, Monaghan (1997) with the support H.
            let length = match ph.courant_condition {
                CourantCondition::Viscous => 0.5 * p.smoothing_lengths_m[i],
                CourantCondition::SignalVelocity => p.smoothing_lengths_m[i],
            };
            courant = ph.courant * length / self.courant_signal_m_s[i];
        }
        let a = norm(self.acc_m_s2[i]);
        let mut acceleration = f64::INFINITY;
        if a > 0.0 {
            let eps = ph.softening().length(p.smoothing_lengths_m[i]);
            acceleration = (ph.accel_eta * eps / a).sqrt();
        }
        (courant, acceleration)
    }

    /// The global time step (s): the smallest any particle allows.
    pub fn time_step(&self) -> f64 {
        (0..self.particles.len())
            .into_par_iter()
            .map(|i| self.particle_time_step(i))
            .reduce(|| f64::INFINITY, f64::min)
    }

    /// Kicks particle i by `dt(i)` (s; 0 leaves it alone).
    fn kick(&mut self, dt: impl Fn(usize) -> f64 + Sync) -> Result<(), RunError> {
        let tau = self.physics.damping_timescale_s;
        let p = &mut self.particles;
        let (acc, du_dt) = (&self.acc_m_s2, &self.du_dt);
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
        if self.physics.energy == EnergyScheme::Isph {
            // Only particles viscous heating just moved need a new label.
            let moved: Vec<bool> = (0..self.du_dt.len())
                .map(|i| dt(i) != 0.0 && self.du_dt[i] != 0.0)
                .collect();
            if moved.contains(&true) {
                let started = Instant::now();
                self.relabel(
                    |i| moved[i],
                    "a state outside its isentrope table after viscous heating",
                )?;
                self.phases.add(Phase::Eos, started);
            }
        }
        Ok(())
    }

    fn drift(&mut self, dt: f64) {
        let p = &mut self.particles;
        p.positions_m
            .par_iter_mut()
            .zip(&p.velocities_m_s)
            .for_each(|(x, v)| {
                for k in 0..3 {
                    x[k] += v[k] * dt;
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
        self.rung_counts = vec![self.particles.len() as u64];
        self.check_state()?;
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
        let n = self.particles.len();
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
        self.rungs = dts.iter().map(|&dt| ladder.rung_for(dt)).collect();
        self.rung_counts = vec![0; k_max as usize + 1];
        for &k in &self.rungs {
            self.rung_counts[k as usize] += 1;
        }
        self.step_start = vec![0; n];
        self.step_end = self.rungs.iter().map(|&k| ladder.stride(k)).collect();
        let half: Vec<f64> = self
            .step_end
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
        self.rungs = vec![0; n];
        self.step_start = vec![0; n];
        self.step_end = vec![0; n];
        self.time_s += ladder.seconds(ladder.substeps);
        self.check_state()?;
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
        let mut kicks = vec![0.0; self.particles.len()];
        for (i, kick) in kicks.iter_mut().enumerate() {
            let (start, end) = (self.step_start[i], self.step_end[i]);
            let wake = woken.get(i).copied().unwrap_or(0);
            if end == s {
                *kick = 0.5 * ladder.seconds(end - start);
                if s < ladder.substeps {
                    let wanted = ladder.rung_for(self.particle_time_step(i).min(max_delta_s));
                    let k = ladder.aligned_rung(wanted.max(wake), s);
                    self.rungs[i] = k;
                    self.step_start[i] = s;
                    self.step_end[i] = s + ladder.stride(k);
                    *kick += 0.5 * ladder.seconds(ladder.stride(k));
                }
            } else if wake > self.rungs[i] {
                let k = wake;
                // The next boundary of rung k after s (start is one, being a boundary of a
                // longer rung).
                let new_end = (s / ladder.stride(k) + 1) * ladder.stride(k);
                if new_end < end {
                    *kick = -0.5 * ladder.seconds(end - new_end);
                    self.rungs[i] = k;
                    self.step_end[i] = new_end;
                }
            }
        }
        kicks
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
        let p = &self.particles;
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

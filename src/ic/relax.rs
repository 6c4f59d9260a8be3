//! Relaxation with the profile's state held (`gi planet --relax-s T`, a body's `relax_s`;
//! off by default).
//!
//! The force balance ([`super::balance_forces`]) moves whole shells, and the shells nearest
//! the centre (HEALPix's coarsest, 12 to a few hundred particles, whose kernels reach across
//! the hollow centre) do not stay where it puts them: under the run's own forces they break
//! up into a glassy cluster within about ten kernel sound-crossing times. Eq. 7's density
//! follows the new arrangement. The interface scheme's evolved density integrates the move
//! instead: its volume-weighted rate makes ρ_i(t)/ρ_i(0) follow
//! Σ_j V_j W_ij(t) / Σ_j V_j W_ij(0), and the BALLIC centre starts at Σ_j V_j W_ij = 0.92
//! (the hollow) and relaxes to about 1, so the centre's shells of a 1e5 Earth read +6 %
//! after 600 s (`examples/interfaces/README.md`).
//!
//! Here the particles run under the run's physics with their velocities damped (v ← v
//! e^(−Δt/τ), τ the body's shortest kernel sound-crossing time H/c, which is the centre's),
//! in rounds of [`ROUND_TAUS`] τ. After each round every particle's velocity is set to zero
//! and its state (ρ, u, P, T) to the profile's at its radius, in its own layer, so the
//! arrangement settles into equilibrium with the profile's state, not with a density that
//! drifted while it moved. Masses, IDs and materials are untouched; the particles come back
//! in their original order.
//!
//! It costs the steps of the relaxed time under the run's physics. An Earth's centre
//! settles in about 30 H/c, coarser bodies take longer; the last round's density change
//! ([`Relaxation::density_change`]) says whether it settled (`examples/interfaces/README.md`
//! has the figures).

use super::{adopt_profile_state, IcError};
use crate::engine::Simulation;
use crate::eos::MaterialTable;
use crate::physics::Physics;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::Particles;

/// A round's length in damping timescales.
pub const ROUND_TAUS: f64 = 2.0;
/// Deepest block rung of the relaxation's steps (the scenes' default).
const MAX_RUNGS: u32 = 8;

/// What the relaxation did.
#[derive(Debug, Clone, PartialEq)]
pub struct Relaxation {
    /// The damping timescale τ (s): the shortest H/c of the particles.
    pub damping_timescale_s: f64,
    /// Each round's length (s), [`ROUND_TAUS`] τ, and the rounds run.
    pub round_s: f64,
    pub rounds: usize,
    /// Each round's largest |ρ/ρ_profile − 1| before its reset: the density the run's
    /// scheme gave a particle at the round's end against the profile's at its radius. With
    /// the evolved density it is the drift the round's moves caused, and falls round by
    /// round as the arrangement settles; with eq. 7's it is that estimate's own error.
    pub density_change: Vec<f64>,
    /// Each round's RMS speed (m/s) before its reset.
    pub v_rms_m_s: Vec<f64>,
    /// Particles the last round left outside their layer's radial range (beyond the
    /// surface, or across an interface); each was given its layer's nearest state.
    pub outside_layer: usize,
}

/// Relaxes `particles` of `profile` under `physics` for at least `duration_s` (s) with the
/// profile's state held (see the module notes).
pub fn relax(
    profile: &RadialProfile,
    particles: &mut Particles,
    table: &MaterialTable,
    physics: Physics,
    duration_s: f64,
) -> Result<Relaxation, IcError> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(IcError::Invalid(format!(
            "relaxation: the duration must be positive and finite, got {duration_s} s"
        )));
    }
    let failed = |e: crate::engine::RunError| IcError::Invalid(format!("relaxation: {e}"));
    // The first round's set-up evaluation also gives τ; damping acts only in the kicks.
    let mut first = Simulation::new(particles.clone(), table, physics).map_err(failed)?;
    let tau = shortest_crossing_time(&first);
    if !(tau.is_finite() && tau > 0.0) {
        return Err(IcError::Invalid(format!(
            "relaxation: no particle has a positive kernel sound-crossing time H/c (got {tau} s)"
        )));
    }
    let damped = Physics {
        damping_timescale_s: Some(tau),
        ..physics
    };
    first.state.physics = damped;
    let round_s = ROUND_TAUS * tau;
    let rounds = (duration_s / round_s).ceil() as usize;
    let mut report = Relaxation {
        damping_timescale_s: tau,
        round_s,
        rounds,
        density_change: Vec::with_capacity(rounds),
        v_rms_m_s: Vec::with_capacity(rounds),
        outside_layer: 0,
    };
    let labels = particles.isentrope_labels_j_kg.clone();
    let (mut sim, mut round) = (first, 1);
    let mut current = loop {
        while sim.time_s < round_s {
            sim.step_block_within(MAX_RUNGS, round_s - sim.time_s)
                .map_err(failed)?;
        }
        let mut current = sim.state.particles;
        let held = hold_profile_state(profile, &mut current);
        report.density_change.push(held.density_change);
        report.v_rms_m_s.push(held.v_rms_m_s);
        report.outside_layer = held.outside_layer;
        if round == rounds {
            break current;
        }
        round += 1;
        sim = Simulation::new(current, table, damped).map_err(failed)?;
    };
    let mut order: Vec<usize> = (0..current.len()).collect();
    order.sort_by_key(|&i| current.ids[i]);
    current.permute(&order);
    current.isentrope_labels_j_kg = labels;
    *particles = current;
    Ok(report)
}

/// min_i H_i/c_i (s) of an evaluated simulation.
fn shortest_crossing_time(sim: &Simulation) -> f64 {
    let p = &sim.state.particles;
    p.smoothing_lengths_m
        .iter()
        .zip(&sim.state.sound_speed_m_s)
        .filter(|(_, &c)| c > 0.0)
        .map(|(h, c)| h / c)
        .fold(f64::INFINITY, f64::min)
}

/// What one reset found.
struct Held {
    density_change: f64,
    v_rms_m_s: f64,
    outside_layer: usize,
}

/// Stops every particle and gives it the profile's state at its radius; returns the largest
/// |ρ/ρ_profile − 1| and the RMS speed (m/s) it had, and how many particles lay outside
/// their layer's radial range.
fn hold_profile_state(profile: &RadialProfile, p: &mut Particles) -> Held {
    let (mut change, mut v2, mut outside): (f64, f64, usize) = (0.0, 0.0, 0);
    for i in 0..p.len() {
        let [x, y, z] = p.positions_m[i];
        let r = (x * x + y * y + z * z).sqrt();
        let rows = profile.layer_rows(p.material_ids[i]);
        if rows.is_empty() || r < profile.r_m[rows.start] || r > profile.r_m[rows.end - 1] {
            outside += 1;
        }
        let rho = p.densities_kg_m3[i];
        v2 += p.velocities_m_s[i].iter().map(|v| v * v).sum::<f64>();
        p.velocities_m_s[i] = [0.0; 3];
        adopt_profile_state(profile, p, i, r);
        change = change.max((rho / p.densities_kg_m3[i] - 1.0).abs());
    }
    Held {
        density_change: change,
        v_rms_m_s: (v2 / p.len().max(1) as f64).sqrt(),
        outside_layer: outside,
    }
}

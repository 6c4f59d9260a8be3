//! The whole placement of a planet's particles, as `gi planet` and scene bodies run it:
//! generate ([`generate`]), then optionally balance the shells' forces ([`balance_forces`]),
//! match the density ([`match_density`]) and relax with the profile's state held
//! ([`relax`]); and writing the result as initial conditions.

use super::{
    balance_forces, generate, match_density, relax, DensityMatch, ForceBalance, IcError, IcOptions,
    IcReport, Relaxation, Settling,
};
use crate::physics::Physics;
use gi_analysis::material::MaterialTable;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::{write_swift_ics, Particles, Snapshot, SnapshotError, WriteOptions};
use std::path::Path;

/// What to do after the particles are placed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Refinement {
    /// Move BALLIC shells until the engine's net radial force on each, under this physics
    /// (the run's), vanishes; `None`: not balanced.
    pub balance_forces: Option<Physics>,
    /// Move every particle until the interior's SPH density matches the model.
    pub match_density: bool,
    /// Run the particles, damped, under this physics (the run's) for this long with the
    /// profile's state held, last; `None`: not relaxed.
    pub relax: Option<RelaxFor>,
    /// Settle every particle on the engine's forces under this physics (the run's) for this
    /// many force evaluations, after balancing and matching and before relaxing; `None`: not
    /// settled.
    pub settle: Option<SettleFor>,
}

/// A settling's physics and iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleFor {
    pub physics: Physics,
    pub iterations: usize,
}

/// A relaxation's physics and length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaxFor {
    pub physics: Physics,
    /// Relaxed time (s), rounded up to whole rounds.
    pub duration_s: f64,
}

/// The particles of a profile and what each stage did.
#[derive(Debug, Clone)]
pub struct Realisation {
    pub particles: Particles,
    pub report: IcReport,
    /// The force balance, when asked for.
    pub balance: Option<ForceBalance>,
    /// The density matching, when asked for.
    pub matched: Option<DensityMatch>,
    /// The settling, when asked for.
    pub settled: Option<Settling>,
    /// The relaxation, when asked for.
    pub relaxed: Option<Relaxation>,
}

/// Which stage is running, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stage {
    Placing,
    Balancing,
    /// Density matching: the iteration and the interior scatter of ρ_SPH/ρ_model − 1.
    Matching {
        iteration: usize,
        scatter: f64,
    },
    Settling,
    Relaxing,
}

/// Places the particles of `profile` and refines them as asked; `on_stage` hears of each
/// stage as it starts (and of every matching iteration).
pub fn realise(
    profile: &RadialProfile,
    opts: &IcOptions,
    refine: Refinement,
    table: &MaterialTable,
    mut on_stage: impl FnMut(Stage),
) -> Result<Realisation, IcError> {
    on_stage(Stage::Placing);
    let (mut particles, mut report) = generate(profile, opts)?;
    let balance = match refine.balance_forces {
        Some(physics) => {
            on_stage(Stage::Balancing);
            Some(balance_forces(
                profile,
                &mut particles,
                &mut report,
                table,
                physics,
            )?)
        }
        None => None,
    };
    let matched = if refine.match_density {
        on_stage(Stage::Matching {
            iteration: 0,
            scatter: f64::NAN,
        });
        Some(match_density(
            profile,
            &mut particles,
            |iteration, scatter| on_stage(Stage::Matching { iteration, scatter }),
        )?)
    } else {
        None
    };
    let settled = match refine.settle {
        Some(SettleFor {
            physics,
            iterations,
        }) => {
            on_stage(Stage::Settling);
            Some(super::settle(
                profile,
                &mut particles,
                table,
                physics,
                iterations,
            )?)
        }
        None => None,
    };
    let relaxed = match refine.relax {
        Some(RelaxFor {
            physics,
            duration_s,
        }) => {
            on_stage(Stage::Relaxing);
            Some(relax(profile, &mut particles, table, physics, duration_s)?)
        }
        None => None,
    };
    Ok(Realisation {
        particles,
        report,
        balance,
        matched,
        settled,
        relaxed,
    })
}

/// Layout of an initial-conditions file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// gi's snapshot schema (with the material table and the profile).
    Gi,
    /// SWIFT's initial-conditions layout (box-centred, SWIFT's h = H/1.936492).
    Swift,
}

/// Writes `particles` (drawn from `profile`) at t = 0 to `path` in `format`; returns the
/// snapshot written.
pub fn write_initial_conditions(
    particles: Particles,
    profile: &RadialProfile,
    table: &MaterialTable,
    path: &Path,
    format: Format,
) -> Result<Snapshot, SnapshotError> {
    let mut snap = Snapshot::new(0.0, particles, table);
    snap.profile = Some(profile.clone());
    match format {
        Format::Gi => snap.write(path, &WriteOptions::default())?,
        Format::Swift => {
            let edge = snap.box_size_m.iter().copied().fold(0.0, f64::max);
            write_swift_ics(&snap, path, edge)?
        }
    }
    Ok(snap)
}

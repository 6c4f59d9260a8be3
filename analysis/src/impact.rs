//! An impact's analysis as `gi analyze bound|disc` reports it: for one snapshot the bound
//! analysis, the collision outcome and the disc; for a run directory the same for every
//! snapshot, as a time series, so that the disc settling, material falling back and a second
//! remnant re-impacting can be followed.

use crate::bound::{self, BoundOptions, BoundReport};
use crate::disc::{self, DiscOptions, DiscReport};
use crate::outcome::{self, Outcome, Regime};
use crate::run_dir::RunDir;
use crate::snapshot::{Snapshot, SnapshotError};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One snapshot's bound analysis, outcome and disc.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImpactAnalysis {
    pub time_s: f64,
    pub bound: BoundReport,
    pub outcome: Outcome,
    pub disc: DiscReport,
}

/// Analyses one snapshot.
pub fn analyse(
    snap: &Snapshot,
    bound_opts: &BoundOptions,
    disc_opts: &DiscOptions,
) -> ImpactAnalysis {
    let p = &snap.particles;
    let b = bound::analyse(p, bound_opts);
    let o = outcome::outcome(p, &b);
    let d = disc::analyse(p, &b, &snap.materials, disc_opts);
    ImpactAnalysis {
        time_s: snap.time_s,
        bound: b,
        outcome: o,
        disc: d,
    }
}

/// The quantities of one snapshot in a time series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimelineRow {
    pub snapshot: PathBuf,
    pub time_s: f64,
    pub particles: usize,
    pub regime: Regime,
    pub largest_mass_kg: f64,
    pub largest_radius_m: f64,
    /// 0 when there is no second remnant.
    pub second_mass_kg: f64,
    /// Distance between the two remnants (m); None without a second.
    pub separation_m: Option<f64>,
    pub orbiting_mass_kg: f64,
    pub escaping_mass_kg: f64,
    pub disc_mass_kg: f64,
    pub disc_angular_momentum_kg_m2_s: f64,
    pub disc_specific_angular_momentum_m2_s: f64,
    pub satellite_mass_ida_kg: f64,
    pub satellite_mass_sc12_kg: f64,
    /// Of the disc's Tillotson mass; `None` where it has none.
    pub disc_vapour_fraction: Option<f64>,
    pub disc_impactor_fraction: Option<f64>,
    pub spin_period_s: Option<f64>,
    pub bound_angular_momentum_l_em: f64,
}

impl TimelineRow {
    fn new(snapshot: PathBuf, particles: usize, a: &ImpactAnalysis) -> Self {
        TimelineRow {
            snapshot,
            time_s: a.time_s,
            particles,
            regime: a.outcome.regime,
            largest_mass_kg: a.bound.largest.mass_kg,
            largest_radius_m: a.bound.largest.radius_m,
            second_mass_kg: a.bound.second.as_ref().map_or(0.0, |s| s.mass_kg),
            separation_m: a.outcome.mutual_orbit.map(|o| o.separation_m),
            orbiting_mass_kg: a.bound.totals.orbiting_kg,
            escaping_mass_kg: a.bound.totals.escaping_kg,
            disc_mass_kg: a.disc.disc_mass_kg,
            disc_angular_momentum_kg_m2_s: a.disc.disc_angular_momentum_kg_m2_s,
            disc_specific_angular_momentum_m2_s: a.disc.disc_specific_angular_momentum_m2_s,
            satellite_mass_ida_kg: a.disc.predicted_satellite_mass_kg,
            satellite_mass_sc12_kg: a.disc.predicted_satellite_mass_sc12_kg,
            disc_vapour_fraction: a.disc.vapour_fraction,
            disc_impactor_fraction: a.disc.composition.disc_impactor_fraction,
            spin_period_s: a.outcome.spin.map(|s| s.period_s),
            bound_angular_momentum_l_em: a.outcome.bound_angular_momentum_l_em,
        }
    }
}

/// The time series of every snapshot of the run directory `dir`, in time order. Snapshots
/// are read and analysed in parallel; a snapshot that cannot be read is an error naming it.
pub fn timeline(
    dir: &Path,
    bound_opts: &BoundOptions,
    disc_opts: &DiscOptions,
) -> Result<Vec<TimelineRow>, SnapshotError> {
    let paths = RunDir::new(dir).snapshots()?;
    let mut rows = paths
        .into_par_iter()
        .map(|path| {
            let snap = Snapshot::read(&path)?;
            let a = analyse(&snap, bound_opts, disc_opts);
            Ok(TimelineRow::new(path, snap.particles.len(), &a))
        })
        .collect::<Result<Vec<_>, SnapshotError>>()?;
    rows.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(rows)
}

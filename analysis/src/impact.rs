//! An impact's analysis as `gi analyze bound|disc` reports it: for one snapshot the bound
//! analysis, the collision outcome and the disc; for a run directory the same for every
//! snapshot, as a time series, so that the disc settling, material falling back and a second
//! remnant re-impacting can be followed.

use crate::bound::{self, BoundOptions, BoundReport};
use crate::disc::{self, DiscOptions, DiscReport};
use crate::outcome::{self, MutualOrbit, Outcome, Regime};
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
    /// The second remnant's orbit about the largest; `None` without a second.
    pub mutual_orbit: Option<MutualOrbit>,
    pub orbiting_mass_kg: f64,
    pub escaping_mass_kg: f64,
    /// The clumps beyond the second remnant that will fall onto the largest
    /// ([`crate::bound::FallingClump`]), together (kg).
    pub falling_mass_kg: f64,
    pub disc_mass_kg: f64,
    pub disc_angular_momentum_kg_m2_s: f64,
    pub disc_specific_angular_momentum_m2_s: f64,
    /// The disc's RMS height (m) and that over its mean radius.
    pub disc_scale_height_m: f64,
    pub disc_aspect_ratio: f64,
    /// The disc's mass-weighted mean temperature (K); `None` where the file has none.
    pub disc_mean_temperature_k: Option<f64>,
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
            mutual_orbit: a.outcome.mutual_orbit,
            orbiting_mass_kg: a.bound.totals.orbiting_kg,
            escaping_mass_kg: a.bound.totals.escaping_kg,
            falling_mass_kg: a.bound.falling.iter().fold(0.0, |m, c| m + c.mass_kg),
            disc_mass_kg: a.disc.disc_mass_kg,
            disc_angular_momentum_kg_m2_s: a.disc.disc_angular_momentum_kg_m2_s,
            disc_specific_angular_momentum_m2_s: a.disc.disc_specific_angular_momentum_m2_s,
            disc_scale_height_m: a.disc.scale_height_m,
            disc_aspect_ratio: a.disc.aspect_ratio,
            disc_mean_temperature_k: a.disc.mean_temperature_k,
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
    timeline_read_by(dir, bound_opts, disc_opts, |path: &Path| {
        Snapshot::read(path)
    })
}

/// [`timeline`] with each snapshot read by `read` (a caller that completes what the file
/// lacks, such as temperatures from its own EOS).
pub fn timeline_read_by(
    dir: &Path,
    bound_opts: &BoundOptions,
    disc_opts: &DiscOptions,
    read: impl Fn(&Path) -> Result<Snapshot, SnapshotError> + Sync,
) -> Result<Vec<TimelineRow>, SnapshotError> {
    let paths = RunDir::new(dir).snapshots()?;
    let mut rows = paths
        .into_par_iter()
        .map(|path| {
            let snap = read(&path)?;
            let a = analyse(&snap, bound_opts, disc_opts);
            Ok(TimelineRow::new(path, snap.particles.len(), &a))
        })
        .collect::<Result<Vec<_>, SnapshotError>>()?;
    rows.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(rows)
}

/// A second remnant a run loses: present in one snapshot and absent from the next.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SecondRemnantLoss {
    /// The last snapshot time it was seen (s).
    pub last_seen_s: f64,
    /// The next snapshot's time (s), without it.
    pub gone_s: f64,
    /// Its mass when last seen (kg).
    pub mass_kg: f64,
    /// Its orbit about the largest remnant when last seen.
    pub orbit: Option<MutualOrbit>,
    /// What its last orbit says became of it.
    pub fate: LossFate,
}

/// What became of a second remnant between the last snapshot that has it and the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LossFate {
    /// Bound, on an orbit whose periapsis lies inside R_lr + R_slr: it fell back onto the
    /// largest remnant (a re-impact), at its next periapsis if it was receding.
    Reimpacted,
    /// Unbound, on such an orbit and closing: the bodies' first collision.
    Collided,
    /// Otherwise: dispersed, escaping, or no longer found by the fit.
    Gone,
}

/// Every second remnant the rows (in time order) lose, in order: the first collision, the
/// re-impacts of an impactor remnant, and the bound clumps that come and go.
pub fn second_remnant_losses(rows: &[TimelineRow]) -> Vec<SecondRemnantLoss> {
    rows.windows(2)
        .filter(|w| w[0].second_mass_kg > 0.0 && w[1].second_mass_kg == 0.0)
        .map(|w| {
            let orbit = w[0].mutual_orbit;
            SecondRemnantLoss {
                last_seen_s: w[0].time_s,
                gone_s: w[1].time_s,
                mass_kg: w[0].second_mass_kg,
                orbit,
                fate: match orbit {
                    Some(o) if o.bound && o.collides() => LossFate::Reimpacted,
                    Some(o) if o.approaching() => LossFate::Collided,
                    _ => LossFate::Gone,
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(time_s: f64, second_mass_kg: f64, orbit: Option<MutualOrbit>) -> TimelineRow {
        TimelineRow {
            snapshot: PathBuf::from(format!("snap_{time_s}.h5")),
            time_s,
            particles: 100,
            regime: Regime::Undetermined,
            largest_mass_kg: 6e24,
            largest_radius_m: 6.4e6,
            second_mass_kg,
            mutual_orbit: orbit,
            orbiting_mass_kg: 0.0,
            escaping_mass_kg: 0.0,
            falling_mass_kg: 0.0,
            disc_mass_kg: 0.0,
            disc_angular_momentum_kg_m2_s: 0.0,
            disc_specific_angular_momentum_m2_s: 0.0,
            disc_scale_height_m: 0.0,
            disc_aspect_ratio: 0.0,
            disc_mean_temperature_k: None,
            satellite_mass_ida_kg: 0.0,
            satellite_mass_sc12_kg: 0.0,
            disc_vapour_fraction: None,
            disc_impactor_fraction: None,
            spin_period_s: None,
            bound_angular_momentum_l_em: 0.0,
        }
    }

    fn orbit(bound: bool, closing: bool, periapsis_m: f64) -> Option<MutualOrbit> {
        Some(MutualOrbit {
            separation_m: 3e7,
            relative_speed_m_s: 2e3,
            specific_energy_j_kg: if bound { -1e6 } else { 1e6 },
            periapsis_m,
            contact_distance_m: 1e7,
            bound,
            closing,
        })
    }

    #[test]
    fn a_lost_remnant_on_a_colliding_orbit_collided_or_fell_back() {
        let rows = [
            // The impactor on its way in, and the impact.
            row(0.0, 1e24, orbit(false, true, 3e6)),
            row(1800.0, 0.0, None),
            row(3600.0, 5e23, orbit(true, true, 5e6)),
            // Receding when last seen, but on a colliding orbit.
            row(7200.0, 5e23, orbit(true, false, 5e6)),
            row(10800.0, 0.0, None),
            // A clump that is found once and then not, on an orbit that misses.
            row(14400.0, 2e22, orbit(true, true, 2e7)),
            row(18000.0, 0.0, None),
            // One that leaves.
            row(21600.0, 4e23, orbit(false, false, 8e6)),
            row(25200.0, 0.0, None),
        ];
        let losses = second_remnant_losses(&rows);
        let seen: Vec<_> = losses
            .iter()
            .map(|l| (l.last_seen_s, l.gone_s, l.mass_kg, l.fate))
            .collect();
        assert_eq!(
            seen,
            [
                (0.0, 1800.0, 1e24, LossFate::Collided),
                (7200.0, 10800.0, 5e23, LossFate::Reimpacted),
                (14400.0, 18000.0, 2e22, LossFate::Gone),
                (21600.0, 25200.0, 4e23, LossFate::Gone),
            ]
        );
    }

    #[test]
    fn a_remnant_still_there_at_the_end_is_not_lost() {
        let rows = [
            row(0.0, 5e23, orbit(true, true, 5e6)),
            row(3600.0, 5e23, orbit(true, true, 5e6)),
        ];
        assert!(second_remnant_losses(&rows).is_empty());
    }
}

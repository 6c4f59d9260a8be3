//! Snapshots: one HDF5 file per output, laid out as SWIFT lays out its snapshots.
//!
//! Layout written by gi (SI values throughout):
//! - `/Header` attributes `Time`, `NumPart_ThisFile`, `NumPart_Total`,
//!   `NumPart_Total_HighWord`, `BoxSize`, `Dimension`, `Code` = "gi", and the other attributes
//!   SWIFT writes that readers such as swiftsimio expect.
//! - `/Units` and `/InternalCodeUnits`: U_M = 1000 g, U_L = 100 cm, U_t = 1 s (i.e. SI).
//! - `/PartType0/` datasets (see [`schema`]), each with SWIFT's unit attributes and `Unit (SI)`.
//! - `/Materials/<name>`: every constant of each material present, as attributes named like the
//!   fields of [`crate::material::Tillotson`] (SI units in the names).
//! - `/Scene` attribute `TOML`: the scene that produced the file, when there is one.
//! - `/Profile`: the radial profile initial conditions were drawn from, when there is one
//!   (datasets `r_m`, `m_kg`, `rho_kg_m3`, `P_Pa`, `u_J_kg`, `T_K`, `material`).
//! - `/HydroScheme` attribute `Kernel gamma` = 1: gi's `SmoothingLengths` are kernel support
//!   radii H.
//!
//! gi stores coordinates centred on the origin (so they round-trip bit for bit); SWIFT stores
//! them box-centred, and the reader subtracts BoxSize/2 for files whose `Code` is SWIFT.
//! Reading converts any file's units to SI through its `/Units` group.

mod fields;
mod read;
pub mod schema;
mod swift_ics;
mod write;

use crate::material::{MaterialError, MaterialTable};
use crate::profile::RadialProfile;
use std::path::PathBuf;

pub use fields::{Column, ColumnMut, Particles, FIELDS};
pub use swift_ics::{write_swift_ics, SWIFT_WENDLAND_C2_GAMMA};
pub use write::{temporary_name, WriteOptions};

impl Particles {
    /// Checks that every field has one entry per particle, every float is finite, masses are
    /// positive and particle IDs are unique. Errors name `path`, the field and the first bad
    /// particle index.
    pub fn validate(&self, path: &std::path::Path) -> Result<(), SnapshotError> {
        let n = self.len();
        let invalid = |dataset: &str, message: String| SnapshotError::Invalid {
            path: path.to_path_buf(),
            dataset: format!("/PartType0/{dataset}"),
            message,
        };
        for (spec, column) in self.columns() {
            let Some(column) = column else { continue };
            if column.len() != n {
                return Err(invalid(
                    spec.name,
                    format!("{} values for {n} particles", column.len()),
                ));
            }
            let columns = if matches!(column, Column::Vector(_)) {
                3
            } else {
                1
            };
            let values = column.floats().unwrap_or_default();
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(SnapshotError::NonFinite {
                    path: path.to_path_buf(),
                    dataset: format!("/PartType0/{}", spec.name),
                    index: i / columns,
                    value: values[i],
                });
            }
        }
        if let Some(i) = self.masses_kg.iter().position(|&m| m <= 0.0) {
            return Err(invalid(
                schema::MASSES.name,
                format!(
                    "particle index {i} has non-positive mass {}",
                    self.masses_kg[i]
                ),
            ));
        }
        let mut sorted: Vec<(u64, usize)> = self.ids.iter().copied().zip(0..).collect();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(invalid(
                schema::PARTICLE_IDS.name,
                format!(
                    "ID {} appears at particle indices {} and {}",
                    w[0].0, w[0].1, w[1].1
                ),
            ));
        }
        Ok(())
    }
}

/// Which code wrote a snapshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    Gi,
    Swift,
}

/// One snapshot in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Simulated time (s).
    pub time_s: f64,
    /// Edge lengths of the box enclosing the particles (m); for SWIFT compatibility only.
    pub box_size_m: [f64; 3],
    pub particles: Particles,
    /// The materials of the particles, with every EOS constant.
    pub materials: MaterialTable,
    /// The scene (TOML) that produced this snapshot, if any.
    pub scene_toml: Option<String>,
    /// The radial profile the particles were drawn from (initial conditions), if any.
    pub profile: Option<RadialProfile>,
    /// Which code wrote the file.
    pub origin: Origin,
    /// Things the reader had to interpret (e.g. a SWIFT material without a gi counterpart);
    /// callers print them.
    pub warnings: Vec<String>,
}

/// Errors reading or writing snapshots. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    #[error("{path}: {context}: {message}")]
    Hdf5 {
        path: PathBuf,
        context: String,
        message: String,
    },
    #[error("{path}: missing {what}")]
    Missing { path: PathBuf, what: String },
    #[error("{path}: dataset {dataset} has shape {found:?}, expected {expected:?}")]
    Shape {
        path: PathBuf,
        dataset: String,
        expected: Vec<usize>,
        found: Vec<usize>,
    },
    #[error(
        "{path}: dataset {dataset} holds a non-finite value {value} at particle index {index}"
    )]
    NonFinite {
        path: PathBuf,
        dataset: String,
        index: usize,
        value: f64,
    },
    #[error("{path}: {dataset}: {message}")]
    Invalid {
        path: PathBuf,
        dataset: String,
        message: String,
    },
    #[error("{path}: {source}")]
    Material {
        path: PathBuf,
        #[source]
        source: MaterialError,
    },
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
}

impl Snapshot {
    /// A gi snapshot of `particles` at `time_s`, storing the materials it uses from `table`.
    pub fn new(time_s: f64, particles: Particles, table: &MaterialTable) -> Self {
        let materials = table.subset(&particles.material_ids);
        let box_size_m = enclosing_box(&particles.positions_m);
        Snapshot {
            time_s,
            box_size_m,
            particles,
            materials,
            scene_toml: None,
            profile: None,
            origin: Origin::Gi,
            warnings: Vec::new(),
        }
    }

    /// Writes the snapshot atomically: to a temporary name in the same folder, then renamed.
    pub fn write(
        &self,
        path: &std::path::Path,
        options: &WriteOptions,
    ) -> Result<(), SnapshotError> {
        write::write_atomic(self, path, options)
    }

    /// As [`Snapshot::write`], with `extra` adding groups of its own (e.g. a checkpoint's
    /// integrator state) to the file before it takes its final name.
    pub fn write_with(
        &self,
        path: &std::path::Path,
        options: &WriteOptions,
        extra: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
    ) -> Result<(), SnapshotError> {
        write::write_atomic_with(self, path, options, extra)
    }

    /// Reads and validates a snapshot written by gi or by SWIFT.
    pub fn read(path: &std::path::Path) -> Result<Self, SnapshotError> {
        read::read(path)
    }
}

/// The simulated time (s) of the snapshot at `path`, reading its header only.
pub fn read_time(path: &std::path::Path) -> Result<f64, SnapshotError> {
    read::read_time(path)
}

/// A cube-free box (per axis) that holds every particle with a 10 % margin, at least 1 m.
pub fn enclosing_box(positions_m: &[[f64; 3]]) -> [f64; 3] {
    let mut half = [0.5f64; 3];
    for p in positions_m {
        for k in 0..3 {
            half[k] = half[k].max(p[k].abs());
        }
    }
    half.map(|h| 2.2 * h)
}

/// The stored names of a profile's float columns, in the order of the fields below.
const PROFILE_COLUMNS: [&str; 6] = ["r_m", "m_kg", "rho_kg_m3", "P_Pa", "u_J_kg", "T_K"];

/// The float columns of a profile with their stored names (one list for writer and reader).
fn profile_columns(p: &RadialProfile) -> [(&'static str, &Vec<f64>); 6] {
    let cols = [&p.r_m, &p.m_kg, &p.rho_kg_m3, &p.p_pa, &p.u_j_kg, &p.t_k];
    std::array::from_fn(|k| (PROFILE_COLUMNS[k], cols[k]))
}

/// As [`profile_columns`], to fill a profile being read.
fn profile_columns_mut(
    p: &mut RadialProfile,
) -> impl Iterator<Item = (&'static str, &mut Vec<f64>)> {
    PROFILE_COLUMNS.into_iter().zip([
        &mut p.r_m,
        &mut p.m_kg,
        &mut p.rho_kg_m3,
        &mut p.p_pa,
        &mut p.u_j_kg,
        &mut p.t_k,
    ])
}

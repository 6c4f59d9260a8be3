//! Checkpoints: a complete snapshot (every optional field, the resolved scene) plus the
//! integrator state in `/Checkpoint`, written atomically, from which `gi sim --restart`
//! continues bit for bit.

use crate::engine::{FloorCounts, IntegratorState, Simulation};
use crate::sph::evolved::EvolvedDensity;
use anyhow::Context;
use gi_analysis::material::MaterialTable;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::{Particles, Snapshot, WriteOptions};
use hdf5::Group;
use ndarray::{Array1, Array2};
use std::path::Path;

/// The interface scheme's evolved densities (kg/m³) and their rates d ln ρ/dt (1/s).
const EVOLVED_DENSITIES: &str = "EvolvedDensities";
const DENSITY_RATES: &str = "DensityRates";
/// ISPH's pressure work of each particle's last evaluation (J/kg/s).
const STEP_WORK: &str = "StepWork";
/// |a| from gravity at each particle's last evaluation (m/s²), for the relative opening
/// criterion.
const GRAVITY_ACCELERATIONS: &str = "GravityAccelerations";
/// Each particle's Balsara factor from its last evaluation.
const BALSARA_FACTORS: &str = "BalsaraFactors";

/// Where the loop stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Steps taken (block steps or global steps).
    pub steps: u64,
    /// Index of the next snapshot to write.
    pub next_snapshot: u32,
    /// Wall-clock and CPU time (s) the run has taken to reach here, set-up included, summed
    /// over every invocation (what a killed one did after its last checkpoint is not
    /// counted: it is done again). 0 in checkpoints written before they were kept. The CPU
    /// time is the process's: runs sharing one process (`gi cost`'s settings run one after
    /// another and are unaffected; concurrent tests are not) count each other's.
    pub wall_s: f64,
    pub cpu_s: f64,
}

/// A checkpoint read back.
pub struct Checkpoint {
    pub particles: Particles,
    pub materials: MaterialTable,
    pub scene_toml: String,
    pub profile: Option<RadialProfile>,
    pub state: IntegratorState,
    pub progress: Progress,
}

/// Writes `sim` and `progress` to `path`, atomically.
pub fn write(
    path: &Path,
    sim: &Simulation,
    table: &MaterialTable,
    scene_toml: &str,
    profile: Option<&RadialProfile>,
    progress: Progress,
) -> anyhow::Result<()> {
    let mut particles = sim.state.particles.clone();
    particles.temperatures_k = Some(sim.state.temperatures());
    let mut snap = Snapshot::new(sim.time_s, particles, table);
    snap.scene_toml = Some(scene_toml.to_string());
    snap.profile = profile.cloned();
    let state = sim.integrator_state();
    snap.write_with(path, &WriteOptions::default(), |file| {
        let g = file.create_group("Checkpoint")?;
        let n = state.acc_m_s2.len();
        let acc = Array2::from_shape_vec((n, 3), state.acc_m_s2.as_flattened().to_vec())
            .map_err(|e| hdf5::Error::from(e.to_string()))?;
        g.new_dataset_builder()
            .with_data(&acc)
            .create("Accelerations")?;
        for (name, v) in [
            ("DuDt", &state.du_dt),
            ("SoundSpeeds", &state.sound_speed_m_s),
            ("CourantSignals", &state.courant_signal_m_s),
        ] {
            g.new_dataset_builder()
                .with_data(&Array1::from(v.clone()))
                .create(name)?;
        }
        if let Some(e) = &state.evolved_density {
            for (name, v) in [
                (EVOLVED_DENSITIES, &e.rho_kg_m3),
                (DENSITY_RATES, &e.rate_per_s),
            ] {
                g.new_dataset_builder()
                    .with_data(&Array1::from(v.clone()))
                    .create(name)?;
            }
        }
        for (name, values) in [
            (STEP_WORK, &state.step_work_j_kg_s),
            (GRAVITY_ACCELERATIONS, &state.gravity_m_s2),
            (BALSARA_FACTORS, &state.balsara_factors),
        ] {
            if let Some(v) = values {
                g.new_dataset_builder()
                    .with_data(&Array1::from(v.clone()))
                    .create(name)?;
            }
        }
        let scalar = |name: &str, v: u64| -> hdf5::Result<()> {
            g.new_attr::<u64>().create(name)?.write_scalar(&v)
        };
        scalar("Steps", progress.steps)?;
        scalar("NextSnapshot", progress.next_snapshot as u64)?;
        scalar("PressureFloorEvents", state.floors.pressure_floor)?;
        scalar("MinSoundSpeedEvents", state.floors.min_sound_speed)?;
        scalar("SurfaceFallbackEvents", state.floors.surface_fallback)?;
        scalar("OffTableEvents", state.floors.off_table)?;
        scalar("EnergyFloorEvents", state.floors.energy_floor)?;
        let real = |name: &str, v: f64| -> hdf5::Result<()> {
            g.new_attr::<f64>().create(name)?.write_scalar(&v)
        };
        real("EnergyFloorAddedEnergy", state.floors.energy_floor_added_j)?;
        real("WallSeconds", progress.wall_s)?;
        real("CpuSeconds", progress.cpu_s)?;
        real("Time", state.time_s)
    })?;
    Ok(())
}

/// The scalar attribute `name` of `g`, or zero where an older checkpoint has none.
fn optional<T: hdf5::H5Type + Default>(g: &Group, name: &str) -> hdf5::Result<T> {
    g.attr(name)
        .map_or(Ok(T::default()), |a| a.read_scalar::<T>())
}

fn read_group(g: &Group, n: usize) -> hdf5::Result<(IntegratorState, Progress)> {
    // Each dataset's extent is checked before its buffer is allocated: a damaged file must
    // not size an allocation.
    let values = |name: &str, per_particle: usize| -> hdf5::Result<Vec<f64>> {
        let ds = g.dataset(name)?;
        if ds.size() != per_particle * n {
            return Err(format!(
                "/Checkpoint/{name} has {} values for {n} particles",
                ds.size()
            )
            .into());
        }
        ds.read_raw::<f64>()
    };
    let acc = values("Accelerations", 3)?;
    let vec = |name: &str| values(name, 1);
    let scalar = |name: &str| g.attr(name)?.read_scalar::<u64>();
    Ok((
        IntegratorState {
            time_s: g.attr("Time")?.read_scalar::<f64>()?,
            acc_m_s2: acc.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            du_dt: vec("DuDt")?,
            sound_speed_m_s: vec("SoundSpeeds")?,
            courant_signal_m_s: vec("CourantSignals")?,
            // Only runs of the interface scheme have them.
            evolved_density: match g.link_exists(EVOLVED_DENSITIES) {
                true => Some(EvolvedDensity::new(
                    vec(EVOLVED_DENSITIES)?,
                    vec(DENSITY_RATES)?,
                )),
                false => None,
            },
            // Only ISPH runs with a consistent force have it; a checkpoint written before
            // ISPH closed its steps on the work resumes without (its next step unclosed).
            step_work_j_kg_s: match g.link_exists(STEP_WORK) {
                true => Some(vec(STEP_WORK)?),
                false => None,
            },
            // Only runs with the relative opening criterion have them.
            gravity_m_s2: match g.link_exists(GRAVITY_ACCELERATIONS) {
                true => Some(vec(GRAVITY_ACCELERATIONS)?),
                false => None,
            },
            // Only runs with the Balsara switch have them; a checkpoint written before they
            // were kept resumes with every particle's computed at its next evaluation.
            balsara_factors: match g.link_exists(BALSARA_FACTORS) {
                true => Some(vec(BALSARA_FACTORS)?),
                false => None,
            },
            floors: FloorCounts {
                pressure_floor: scalar("PressureFloorEvents")?,
                min_sound_speed: scalar("MinSoundSpeedEvents")?,
                // Checkpoints written before the linear surface estimator have none.
                surface_fallback: optional(g, "SurfaceFallbackEvents")?,
                // Checkpoints written before tabulated materials have none.
                off_table: optional(g, "OffTableEvents")?,
                // Checkpoints written before the energy floor have none.
                energy_floor: optional(g, "EnergyFloorEvents")?,
                energy_floor_added_j: optional(g, "EnergyFloorAddedEnergy")?,
            },
        },
        Progress {
            steps: scalar("Steps")?,
            next_snapshot: scalar("NextSnapshot")? as u32,
            // Checkpoints written before the run's time was kept have none.
            wall_s: optional(g, "WallSeconds")?,
            cpu_s: optional(g, "CpuSeconds")?,
        },
    ))
}

/// Reads the checkpoint at `path`.
pub fn read(path: &Path) -> anyhow::Result<Checkpoint> {
    let snap = Snapshot::read(path)?;
    let scene_toml = snap
        .scene_toml
        .clone()
        .with_context(|| format!("{}: no /Scene: not a gi checkpoint", path.display()))?;
    let file = hdf5::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let group = file.group("Checkpoint").with_context(|| {
        format!(
            "{}: no /Checkpoint group: a snapshot, not a checkpoint",
            path.display()
        )
    })?;
    let (state, progress) = read_group(&group, snap.particles.len())
        .with_context(|| format!("{}: reading /Checkpoint", path.display()))?;
    Ok(Checkpoint {
        particles: snap.particles,
        materials: snap.materials,
        scene_toml,
        profile: snap.profile,
        state,
        progress,
    })
}

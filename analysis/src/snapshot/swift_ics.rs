//! Initial conditions in SWIFT's input layout, so a planet made by gi runs in SWIFT.
//!
//! SWIFT reads `/Header` (`BoxSize`, `NumPart_Total`, `NumPart_Total_HighWord`,
//! `NumPart_ThisFile`, `MassTable`, `Time`, `Dimension`, `Flag_Entropy_ICs`,
//! `NumFilesPerSnapshot`), `/Units`, and `/PartType0` with the input names `Coordinates`,
//! `Velocities`, `Masses`, `InternalEnergy`, `SmoothingLength`, `Density`, `ParticleIDs`,
//! `MaterialIDs`. Coordinates are box-centred (shifted by BoxSize/2), and `SmoothingLength` is
//! SWIFT's h = H/γ_K for the Wendland C2 kernel SWIFT's planetary examples use
//! (γ_K = [`SWIFT_WENDLAND_C2_GAMMA`]). Only SWIFT's own materials (SWIFT's IDs and constants,
//! [`crate::material::swift_materials`]) can be written: a planet of the paper's Table A1
//! granite (gi's ID 151) would run in SWIFT with another EOS or not at all, so it is refused,
//! naming the material and SWIFT's nearest one.

use super::write::{array_attr, atomically, close_fully, write_units};
use super::{schema::UnitSystem, Snapshot, SnapshotError};
use std::path::Path;

/// SWIFT's ratio of kernel support to smoothing length for Wendland C2 in 3-D.
pub const SWIFT_WENDLAND_C2_GAMMA: f64 = 1.936492;

/// Writes `snap` as SWIFT initial conditions at `path` (atomically), in a cubic box of edge
/// `box_size_m` that must contain every particle.
pub fn write_swift_ics(snap: &Snapshot, path: &Path, box_size_m: f64) -> Result<(), SnapshotError> {
    let p = &snap.particles;
    p.validate(path)?;
    if let Some(i) = p
        .positions_m
        .iter()
        .position(|x| x.iter().any(|c| c.abs() >= 0.5 * box_size_m))
    {
        return Err(SnapshotError::Invalid {
            path: path.to_path_buf(),
            dataset: "/PartType0/Coordinates".into(),
            message: format!("particle index {i} lies outside the {box_size_m:e} m box"),
        });
    }
    check_swift_materials(snap, path)?;
    atomically(path, |tmp| {
        let file = write(snap, tmp, box_size_m).map_err(|e| SnapshotError::Hdf5 {
            path: path.to_path_buf(),
            context: "writing SWIFT initial conditions".into(),
            message: e.to_string(),
        })?;
        close_fully(file, tmp)
    })
}

/// Every particle's material must be one SWIFT has under that ID.
fn check_swift_materials(snap: &Snapshot, path: &Path) -> Result<(), SnapshotError> {
    let swift = crate::material::swift_materials();
    let mut ids = snap.particles.material_ids.clone();
    ids.sort_unstable();
    ids.dedup();
    for id in ids {
        if swift.iter().any(|m| m.id() == id) {
            continue;
        }
        let name = snap.materials.by_id(id).map_or_else(
            |_| "an unknown material".to_string(),
            |m| m.name().to_string(),
        );
        let swift_names: Vec<String> = swift
            .iter()
            .map(|m| format!("{} ({})", m.name(), m.id()))
            .collect();
        return Err(SnapshotError::Invalid {
            path: path.to_path_buf(),
            dataset: "/PartType0/MaterialIDs".into(),
            message: format!(
                "material {name} (ID {id}) is not one of SWIFT's; SWIFT's materials are {}: build the planet with those to run it in SWIFT",
                swift_names.join(", ")
            ),
        });
    }
    Ok(())
}

/// Writes the file's groups and datasets; returns the file with every group closed.
fn write(snap: &Snapshot, path: &Path, box_size_m: f64) -> hdf5::Result<hdf5::File> {
    let p = &snap.particles;
    let n = p.len() as u64;
    let file = hdf5::File::create(path)?;
    let h = file.create_group("Header")?;
    let mut count = [0u32; 6];
    count[0] = (n & 0xffff_ffff) as u32;
    let mut high = [0u32; 6];
    high[0] = (n >> 32) as u32;
    array_attr(&h, "BoxSize", &[box_size_m; 3])?;
    array_attr(&h, "NumPart_Total", &count)?;
    array_attr(&h, "NumPart_Total_HighWord", &high)?;
    array_attr(&h, "NumPart_ThisFile", &count)?;
    array_attr(&h, "MassTable", &[0.0f64; 6])?;
    array_attr(&h, "Time", &[snap.time_s])?;
    array_attr(&h, "Dimension", &[3i32])?;
    array_attr(&h, "Flag_Entropy_ICs", &[0i32])?;
    array_attr(&h, "NumFilesPerSnapshot", &[1i32])?;
    write_units(&file.create_group("Units")?, UnitSystem::SI)?;
    let g = file.create_group("PartType0")?;
    let shifted: Vec<f64> = p
        .positions_m
        .iter()
        .flat_map(|x| x.map(|c| c + 0.5 * box_size_m))
        .collect();
    let rows = |flat: &[f64]| {
        ndarray::Array2::from_shape_vec((p.len(), 3), flat.to_vec())
            .map_err(|e| hdf5::Error::from(e.to_string()))
    };
    g.new_dataset_builder()
        .with_data(&rows(&shifted)?)
        .create("Coordinates")?;
    g.new_dataset_builder()
        .with_data(&rows(p.velocities_m_s.as_flattened())?)
        .create("Velocities")?;
    g.new_dataset_builder()
        .with_data(&p.masses_kg[..])
        .create("Masses")?;
    g.new_dataset_builder()
        .with_data(&p.internal_energies_j_kg[..])
        .create("InternalEnergy")?;
    let h_swift: Vec<f64> = p
        .smoothing_lengths_m
        .iter()
        .map(|h| h / SWIFT_WENDLAND_C2_GAMMA)
        .collect();
    g.new_dataset_builder()
        .with_data(&h_swift[..])
        .create("SmoothingLength")?;
    g.new_dataset_builder()
        .with_data(&p.densities_kg_m3[..])
        .create("Density")?;
    g.new_dataset_builder()
        .with_data(&p.ids[..])
        .create("ParticleIDs")?;
    g.new_dataset_builder()
        .with_data(&p.material_ids[..])
        .create("MaterialIDs")?;
    drop((g, h));
    Ok(file)
}

//! Snapshot schema tests: round trip of every field, atomic writes, the promised errors for
//! damaged files, and reading a real SWIFT planetary snapshot.

mod common;

use common::{sample_snapshot, swift_sample_snapshot};
use gi_analysis::material::MaterialTable;
use gi_analysis::snapshot::{Origin, Snapshot, SnapshotError, WriteOptions};
use std::path::{Path, PathBuf};

fn tmpdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

#[test]
fn every_field_round_trips_exactly() {
    for compression_level in [0, 4] {
        let dir = tmpdir();
        let path = dir.path().join("snap_0001.h5");
        let snap = sample_snapshot(1000);
        snap.write(&path, &WriteOptions { compression_level })
            .unwrap();
        let back = Snapshot::read(&path).unwrap();
        assert_eq!(back, snap, "compression level {compression_level}");
        assert_eq!(back.origin, Origin::Gi);
        // The materials stored are exactly those used, with every constant.
        let names = back.materials.names();
        assert_eq!(names.len(), 2, "{names:?}");
        assert_eq!(back.materials.by_id(150).unwrap().name(), "iron");
    }
}

#[test]
fn swift_and_tabulated_materials_round_trip() {
    let dir = tmpdir();
    let path = dir.path().join("snap_0001.h5");
    let mut snap = sample_snapshot(30);
    for (i, id) in snap.particles.material_ids.iter_mut().enumerate() {
        *id = [101, 400, 102][i % 3];
    }
    let snap = Snapshot::new(
        snap.time_s,
        snap.particles.clone(),
        &MaterialTable::builtin(),
    );
    snap.write(&path, &WriteOptions::default()).unwrap();
    let back = Snapshot::read(&path).unwrap();
    assert_eq!(back.materials, snap.materials);
    let kinds: Vec<&str> = back
        .materials
        .materials()
        .iter()
        .map(|m| m.kind())
        .collect();
    assert_eq!(kinds.len(), 3);
    assert!(
        kinds.contains(&"table") && kinds.contains(&"Tillotson"),
        "{kinds:?}"
    );
}

#[test]
fn write_is_atomic_and_a_failed_write_keeps_the_last_good_file() {
    let dir = tmpdir();
    let path = dir.path().join("snap_0002.h5");
    let good = sample_snapshot(50);
    good.write(&path, &WriteOptions::default()).unwrap();
    let leftovers: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p != &path)
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    let mut bad = sample_snapshot(50);
    bad.particles.densities_kg_m3[17] = f64::NAN;
    let err = bad.write(&path, &WriteOptions::default()).unwrap_err();
    match &err {
        SnapshotError::NonFinite { dataset, index, .. } => {
            assert_eq!(dataset, "/PartType0/Densities");
            assert_eq!(*index, 17);
        }
        other => panic!("expected a NonFinite error, got {other}"),
    }
    assert_eq!(Snapshot::read(&path).unwrap(), good);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Writes a good snapshot, then lets `damage` change the file through HDF5.
fn damaged(damage: impl FnOnce(&hdf5::File)) -> (tempfile::TempDir, PathBuf) {
    let dir = tmpdir();
    let path = dir.path().join("damaged.h5");
    sample_snapshot(100)
        .write(&path, &WriteOptions::default())
        .unwrap();
    let f = hdf5::File::open_rw(&path).unwrap();
    damage(&f);
    f.close().unwrap();
    (dir, path)
}

fn read_error(path: &Path) -> String {
    let msg = Snapshot::read(path).unwrap_err().to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "error must name the file: {msg}"
    );
    msg
}

#[test]
fn missing_dataset_is_named() {
    let (_d, path) = damaged(|f| f.group("PartType0").unwrap().unlink("Densities").unwrap());
    let msg = read_error(&path);
    assert!(
        msg.contains("missing dataset /PartType0/Densities"),
        "{msg}"
    );
}

#[test]
fn wrong_shape_is_named() {
    let (_d, path) = damaged(|f| {
        let g = f.group("PartType0").unwrap();
        g.unlink("Velocities").unwrap();
        g.new_dataset_builder()
            .with_data(&ndarray::Array2::<f64>::zeros((100, 2)))
            .create("Velocities")
            .unwrap();
    });
    let msg = read_error(&path);
    assert!(
        msg.contains("/PartType0/Velocities") && msg.contains("[100, 2]"),
        "{msg}"
    );
}

#[test]
fn mismatched_particle_count_is_named() {
    let (_d, path) = damaged(|f| {
        let g = f.group("PartType0").unwrap();
        g.unlink("Masses").unwrap();
        g.new_dataset_builder()
            .with_data(&ndarray::Array1::<f64>::ones(99))
            .create("Masses")
            .unwrap();
    });
    let msg = read_error(&path);
    assert!(
        msg.contains("/PartType0/Masses") && msg.contains("[99]"),
        "{msg}"
    );
}

#[test]
fn a_header_that_disagrees_with_itself_or_the_file_is_named() {
    // NumPart_Total against NumPart_ThisFile.
    let (_d, path) = damaged(|f| {
        let h = f.group("Header").unwrap();
        h.delete_attr("NumPart_Total").unwrap();
        h.new_attr_builder()
            .with_data(&[101u32, 0, 0, 0, 0, 0])
            .create("NumPart_Total")
            .unwrap();
    });
    let msg = read_error(&path);
    assert!(
        msg.contains("/Header/NumPart_Total") && msg.contains("101"),
        "{msg}"
    );
    // A particle count no file of this size could hold, in both places: refused before any
    // dataset is read.
    let (_d, path) = damaged(|f| {
        let h = f.group("Header").unwrap();
        for name in ["NumPart_Total", "NumPart_ThisFile"] {
            h.delete_attr(name).unwrap();
            h.new_attr_builder()
                .with_data(&[4_000_000_000u32, 0, 0, 0, 0, 0])
                .create(name)
                .unwrap();
        }
    });
    let msg = read_error(&path);
    assert!(
        msg.contains("/Header/NumPart_ThisFile") && msg.contains("cannot be stored"),
        "{msg}"
    );
}

#[test]
fn nan_in_a_file_is_named_with_its_index() {
    let (_d, path) = damaged(|f| {
        let ds = f.dataset("PartType0/InternalEnergies").unwrap();
        let mut v = ds.read_raw::<f64>().unwrap();
        v[63] = f64::NAN;
        ds.write_raw(&v).unwrap();
    });
    match Snapshot::read(&path).unwrap_err() {
        SnapshotError::NonFinite { dataset, index, .. } => {
            assert_eq!(dataset, "/PartType0/InternalEnergies");
            assert_eq!(index, 63);
        }
        other => panic!("expected NonFinite, got {other}"),
    }
}

#[test]
fn unknown_material_id_is_named() {
    let (_d, path) = damaged(|f| {
        let ds = f.dataset("PartType0/MaterialIDs").unwrap();
        let mut v = ds.read_raw::<i32>().unwrap();
        v[5] = 777;
        ds.write_raw(&v).unwrap();
    });
    let msg = read_error(&path);
    assert!(
        msg.contains("777") && msg.contains("particle index 5"),
        "{msg}"
    );
}

#[test]
fn truncated_and_corrupted_files_are_errors_naming_the_file() {
    let dir = tmpdir();
    let good = dir.path().join("good.h5");
    sample_snapshot(2000)
        .write(&good, &WriteOptions::default())
        .unwrap();
    let bytes = std::fs::read(&good).unwrap();

    let truncated = dir.path().join("truncated.h5");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    read_error(&truncated);

    // Overwrite the superblock signature and, separately, a stretch of the data.
    let mut sig = bytes.clone();
    sig[..8].copy_from_slice(b"garbage!");
    let corrupted = dir.path().join("corrupted.h5");
    std::fs::write(&corrupted, &sig).unwrap();
    read_error(&corrupted);

    let empty = dir.path().join("empty.h5");
    std::fs::write(&empty, b"").unwrap();
    read_error(&empty);

    let missing = dir.path().join("absent.h5");
    assert!(read_error(&missing).contains("no such file"));
    // A run directory where a snapshot was meant.
    assert!(read_error(dir.path()).contains("a directory, not a snapshot file"));
}

fn swift_snapshot() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/swift/swift_impact_n14k_t5400s.hdf5");
    if p.exists() {
        Some(p)
    } else {
        common::skip_loudly(&format!(
            "{} is absent (no ../shared beside this clone)",
            p.display()
        ));
        None
    }
}

#[test]
fn reads_a_real_swift_planetary_snapshot_in_si() {
    let Some(path) = swift_snapshot() else { return };
    let snap = Snapshot::read(&path).unwrap();
    let p = &snap.particles;
    assert_eq!(snap.origin, Origin::Swift);
    assert_eq!(p.len(), 13_919);
    assert_eq!(snap.time_s, 5400.0);
    // A 1 M⊕ target plus a 0.1 M⊕ impactor (the data README).
    let earth = 5.972e24;
    let total: f64 = p.masses_kg.iter().sum();
    assert!(
        (total / earth - 1.1).abs() < 0.02,
        "total mass {:.4} M⊕",
        total / earth
    );
    let target: f64 = p
        .ids
        .iter()
        .zip(&p.masses_kg)
        .filter(|(id, _)| **id < 12_334)
        .map(|(_, m)| m)
        .sum();
    assert!(
        (target / earth - 1.0).abs() < 0.02,
        "target {:.4} M⊕",
        target / earth
    );
    // Coordinates re-centred: the centre of mass lies near the origin, well inside R⊕.
    let mut com = [0.0; 3];
    for (x, m) in p.positions_m.iter().zip(&p.masses_kg) {
        for k in 0..3 {
            com[k] += x[k] * m / total;
        }
    }
    let r_com = com.iter().map(|c| c * c).sum::<f64>().sqrt();
    assert!(
        r_com < 6.371e6,
        "centre of mass {r_com:e} m from the origin"
    );
    // Materials: SWIFT 100 and 101 are SWIFT's Til_iron and Til_granite, with SWIFT's constants.
    let mut names = snap.materials.names();
    names.sort();
    assert_eq!(names, ["Til_granite", "Til_iron"]);
    let granite = snap.materials.by_id(101).unwrap();
    assert_eq!(granite.rho0_kg_m3(), 2680.0);
    // Densities in SI: iron core material denser than ρ0 of granite.
    let iron = p.material_ids.iter().position(|&m| m == 100).unwrap();
    assert!(p.densities_kg_m3[iron] > 5000.0 && p.densities_kg_m3[iron] < 2e4);
    // Smoothing lengths became support radii: γ_K·h with Wendland C2's γ_K = 1.936.
    let median_h = {
        let mut h = p.smoothing_lengths_m.clone();
        h.sort_by(f64::total_cmp);
        h[h.len() / 2]
    };
    assert!(
        median_h > 1e5 && median_h < 3e6,
        "median support radius {median_h:e} m"
    );
}

#[test]
fn swift_smoothing_lengths_convert_by_the_kernel_gamma_both_ways() {
    use gi_analysis::snapshot::{write_swift_ics, SWIFT_WENDLAND_C2_GAMMA};
    // SWIFT's Wendland C2 kernel gamma: support radius H = γ_K h.
    assert_eq!(SWIFT_WENDLAND_C2_GAMMA, 1.936492);
    // Reading a SWIFT snapshot: H = h × /HydroScheme/Kernel gamma × the file's length unit.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/swift_impact_n200.hdf5");
    let file = hdf5::File::open(&path).unwrap();
    let gamma = file
        .group("HydroScheme")
        .unwrap()
        .attr("Kernel gamma")
        .unwrap()
        .read_raw::<f64>()
        .unwrap()[0];
    assert!(
        (gamma - SWIFT_WENDLAND_C2_GAMMA).abs() < 1e-6,
        "γ_K = {gamma}"
    );
    let length_cm = file
        .group("Units")
        .unwrap()
        .attr("Unit length in cgs (U_L)")
        .unwrap()
        .read_raw::<f64>()
        .unwrap()[0];
    let h_raw = file
        .group("PartType0")
        .unwrap()
        .dataset("SmoothingLengths")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    let snap = Snapshot::read(&path).unwrap();
    for (read, raw) in snap.particles.smoothing_lengths_m.iter().zip(&h_raw) {
        let want = raw * (length_cm / 100.0) * gamma;
        assert!(
            (read / want - 1.0).abs() < 1e-15,
            "H {read} m, want {want} m"
        );
    }
    // Writing SWIFT initial conditions: h = H / γ_K, exactly.
    let dir = tmpdir();
    let out = dir.path().join("ics.hdf5");
    let gi_snap = swift_sample_snapshot(100);
    write_swift_ics(&gi_snap, &out, 1e8).unwrap();
    let written = hdf5::File::open(&out)
        .unwrap()
        .group("PartType0")
        .unwrap()
        .dataset("SmoothingLength")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    for (h, big_h) in written.iter().zip(&gi_snap.particles.smoothing_lengths_m) {
        assert_eq!(*h, big_h / SWIFT_WENDLAND_C2_GAMMA);
        assert!((h * SWIFT_WENDLAND_C2_GAMMA / big_h - 1.0).abs() < 1e-15);
    }
}

#[test]
fn swift_initial_conditions_read_back_as_written() {
    // The layout WoMa, SEAGen and `gi planet --format swift` write: no Header/Code, SWIFT's
    // IC dataset names, box-centred coordinates, SWIFT's h, no pressures.
    use gi_analysis::snapshot::write_swift_ics;
    let dir = tmpdir();
    let path = dir.path().join("ics.hdf5");
    let snap = sample_snapshot(200);
    let edge = 1e8;
    // The paper's iron and granite (gi's IDs) are not SWIFT's materials: refused by name.
    let err = write_swift_ics(&snap, &path, edge).unwrap_err().to_string();
    assert!(
        err.contains("iron (ID 150)") && err.contains("Til_iron (100)"),
        "{err}"
    );
    assert!(!path.exists());
    // SWIFT's own Tillotson iron and granite.
    let snap = swift_sample_snapshot(200);
    write_swift_ics(&snap, &path, edge).unwrap();
    let back = Snapshot::read(&path).unwrap();
    assert_eq!(back.origin, Origin::Swift);
    let (a, b) = (&snap.particles, &back.particles);
    assert_eq!(b.ids, a.ids);
    assert_eq!(b.material_ids, a.material_ids);
    assert_eq!(b.masses_kg, a.masses_kg);
    assert_eq!(b.internal_energies_j_kg, a.internal_energies_j_kg);
    assert_eq!(b.densities_kg_m3, a.densities_kg_m3);
    assert!(b.pressures_pa.iter().all(|&p| p == 0.0));
    for i in 0..a.len() {
        for k in 0..3 {
            // Shifted by half the box and back: rounding of the box's size.
            assert!((b.positions_m[i][k] - a.positions_m[i][k]).abs() <= 1e-15 * edge);
        }
        let h = b.smoothing_lengths_m[i] / a.smoothing_lengths_m[i];
        assert!((h - 1.0).abs() < 1e-15, "support radius ratio {h}");
    }
    assert!(
        back.warnings.iter().any(|w| w.contains("Pressures"))
            && back.warnings.iter().any(|w| w.contains("1.936492 h")),
        "{:?}",
        back.warnings
    );
}

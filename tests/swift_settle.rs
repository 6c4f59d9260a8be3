//! SWIFT's own planet settles in gi with SWIFT's Tillotson constants: the 12,334-particle
//! iron/granite Earth WoMa and SEAGen built for SWIFT (material IDs 100/101, which gi reads as
//! SWIFT's Til_iron and Til_granite) is left alone for one simulated hour with the settings of
//! `examples/swift-settle/signal_velocity.toml`, once as SWIFT defines its materials and once
//! with the same file read under the paper's Table A1 constants (`read_ids_as`). The planet
//! was built on SWIFT's constants, so it must be at least as quiet under them.
//!
//! The file is in the development checkout's `../shared/data` only: without it the test says
//! so and passes.

use gi::run::{start, RunOptions};
use gi::scene::LoadedScene;
use gi_analysis::run_dir::RunDir;
use std::path::Path;

const SETTLE_S: f64 = 3600.0;

/// The example's scene, run for [`SETTLE_S`], its body's IDs read as `read_ids_as` says.
fn settle_scene(file: &Path, read_ids_as: &str) -> LoadedScene {
    let example =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/swift-settle/signal_velocity.toml");
    let text = std::fs::read_to_string(&example).unwrap();
    let text = text
        .replace("end_time_s = 7200.0", &format!("end_time_s = {SETTLE_S}"))
        .replace(
            "file = \"../../../shared/data/swift/til_target_n40.hdf5\"",
            &format!("file = \"{}\"\n{read_ids_as}", file.display()),
        );
    assert!(
        text.contains(&format!("end_time_s = {SETTLE_S}")) && text.contains(read_ids_as),
        "{} no longer has the lines this test replaces",
        example.display()
    );
    LoadedScene::from_str(&text, "swift-settle-test.toml", ".".into()).unwrap()
}

#[test]
fn swifts_planet_settles_at_least_as_quietly_with_swifts_constants() {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/swift/til_target_n40.hdf5");
    if !file.exists() {
        eprintln!(
            "SKIPPED: {} is absent (it is in the development checkout's shared data only)",
            file.display()
        );
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let settle = |name: &str, read_ids_as: &str| {
        let dir = tmp.path().join(name);
        let run = start(
            &settle_scene(&file, read_ids_as),
            &RunOptions {
                out_dir: dir.clone(),
                ..RunOptions::default()
            },
        )
        .unwrap();
        let s = RunDir::new(&dir).summary().unwrap();
        println!(
            "{name}: v_RMS max {:.1} m/s, at {:.0} s {:.1} m/s, energy drift {:.1e}, {} steps, {:.0} s wall",
            s.v_rms_max_m_s, s.end_time_s, s.v_rms_end_m_s, s.energy_drift_end, run.steps, run.wall_s
        );
        assert!((s.end_time_s - SETTLE_S).abs() < 1e-6 * SETTLE_S);
        s
    };
    let swift = settle("swift-constants", "");
    let paper = settle(
        "paper-constants",
        "read_ids_as = { 100 = \"iron\", 101 = \"granite\" }",
    );
    assert!(
        swift.v_rms_max_m_s <= paper.v_rms_max_m_s,
        "v_RMS peak with SWIFT's constants {} m/s, with the paper's {} m/s",
        swift.v_rms_max_m_s,
        paper.v_rms_max_m_s
    );
    assert!(
        swift.v_rms_end_m_s <= paper.v_rms_end_m_s,
        "v_RMS after 1 h with SWIFT's constants {} m/s, with the paper's {} m/s",
        swift.v_rms_end_m_s,
        paper.v_rms_end_m_s
    );
}

//! `gi sim`'s loop: snapshots land exactly on the cadence, the log records every step,
//! an interrupted run restarted from its checkpoint ends bit for bit where an uninterrupted
//! one does, and a bad particle state stops the run naming the particle.

use gi::run::{restart, restart_with, start, RunOptions, StopRequest};
use gi::scene::LoadedScene;
use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::Snapshot;
use std::sync::Arc;

const SCENE: &str = r#"
name = "restart-test"

[run]
end_time_s = 600.0
snapshot_interval_s = 200.0
time_steps = "block"
output_fields = ["potential", "temperature", "isentrope_label"]

[physics]
gravity = "tree"
energy = "isph"

[[body]]
name = "planet"
mass_earth = 0.1
particles = 1500
layers = [{ material = "granite", mass_fraction = 1.0 }]
"#;

fn scene() -> LoadedScene {
    LoadedScene::from_str(SCENE, "restart-test.toml", ".".into()).unwrap()
}

fn opts(dir: &std::path::Path) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        ..RunOptions::default()
    }
}

#[test]
fn snapshots_on_cadence_and_a_restart_is_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let full = start(&scene(), &opts(&a)).unwrap();
    assert!(!full.interrupted);
    for k in 0..4u32 {
        let s = Snapshot::read(&RunDir::new(&a).snapshot(k)).unwrap();
        assert_eq!(s.time_s, 200.0 * k as f64, "snapshot {k} off its time");
        assert!(s.scene_toml.as_deref().unwrap().contains("restart-test"));
        assert!(
            s.particles.temperatures_k.is_some() && s.particles.isentrope_labels_j_kg.is_some()
        );
    }
    assert!(!RunDir::new(&a).snapshot(4).exists());
    // One log row per step, plus the initial state.
    let log = std::fs::read_to_string(a.join("log.csv")).unwrap();
    assert_eq!(log.lines().count() as u64, full.steps + 2);
    println!("energy drift over the run: {:.3e}", full.energy_drift);
    // Measured: −8.1e-4 (ISPH with the density correction).
    assert!(
        full.energy_drift.abs() < 2.5e-3,
        "energy drift {}",
        full.energy_drift
    );

    // Interrupted after its first step (as by Ctrl-C), then restarted, and stopped again by
    // --until half way, then restarted to the end.
    let stop = Arc::new(StopRequest::default());
    assert!(!stop.ask(), "a run not yet stepping cannot finish a step");
    let first = start(
        &scene(),
        &RunOptions {
            stop: Some(stop),
            ..opts(&b)
        },
    )
    .unwrap();
    assert!(first.interrupted && first.steps == 1);
    let second = restart(
        &b,
        &RunOptions {
            until_s: Some(400.0),
            ..opts(&b)
        },
    )
    .unwrap();
    assert!((second.time_s - 400.0).abs() < 1e-6);
    let last = restart(&b, &opts(&b)).unwrap();
    assert_eq!(last.steps, full.steps);
    let (x, y) = (
        Snapshot::read(&RunDir::new(&a).snapshot(3)).unwrap(),
        Snapshot::read(&RunDir::new(&b).snapshot(3)).unwrap(),
    );
    assert_eq!(x.time_s, y.time_s);
    assert!(
        x.particles == y.particles,
        "restarted run differs from the uninterrupted one"
    );
    let log_b = std::fs::read_to_string(b.join("log.csv")).unwrap();
    assert_eq!(log, log_b, "the logs differ");
    // The run's time is kept across its invocations: at least their steps' wall time, and
    // what the last checkpoint holds.
    let steps_wall = first.wall_s + second.wall_s + last.wall_s;
    assert!(
        last.run_wall_s >= steps_wall,
        "{} < {steps_wall}",
        last.run_wall_s
    );
    assert!(
        last.run_wall_s < steps_wall + 60.0,
        "set-up is seconds here"
    );
    assert!(last.run_cpu_s > 0.0 && last.run_cpu_s.is_finite());
    let kept = gi::run::checkpoint::read(&RunDir::new(&b).checkpoint())
        .unwrap()
        .progress;
    assert_eq!((kept.wall_s, kept.cpu_s), (last.run_wall_s, last.run_cpu_s));

    // An --until past the scene's end goes on at the scene's cadence, and stops there.
    let longer = restart(
        &b,
        &RunOptions {
            until_s: Some(1000.0),
            ..opts(&b)
        },
    )
    .unwrap();
    assert!((longer.time_s - 1000.0).abs() < 1e-6);
    for k in 4..6u32 {
        let s = Snapshot::read(&RunDir::new(&b).snapshot(k)).unwrap();
        assert_eq!(s.time_s, 200.0 * k as f64, "snapshot {k} off its time");
    }
    assert!(!RunDir::new(&b).snapshot(6).exists());
    assert!(
        longer.steps < 3 * full.steps,
        "{} steps for 400 s after {} for 600 s",
        longer.steps,
        full.steps
    );
}

#[test]
fn a_finished_run_goes_on_with_a_changed_end_time_and_physics() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let short = scene()
        .with_values(&[("end_time_s".into(), "200.0".into())], "short")
        .unwrap();
    start(&short, &opts(&dir)).unwrap();
    let set = |k: &str, v: &str| (k.to_string(), v.to_string());
    // A body is the particles already; an unknown key is named.
    for (bad, named) in [
        (
            set("impact.impact_parameter", "0.5"),
            "impact.impact_parameter",
        ),
        (set("physics.no_such_key", "1"), "no_such_key"),
        (set("physics.energy_floor", "zero"), "energy_floor"),
    ] {
        let e = format!("{:#}", restart_with(&dir, &opts(&dir), &[bad]).unwrap_err());
        println!("refused: {e}");
        assert!(e.contains(named), "{e}");
    }
    let changes = [
        set("run.end_time_s", "400.0"),
        set("physics.opening_angle", "0.5"),
    ];
    let summary = restart_with(&dir, &opts(&dir), &changes).unwrap();
    assert_eq!(summary.time_s, 400.0);
    let last = Snapshot::read(&RunDir::new(&dir).snapshot(2)).unwrap();
    assert_eq!(last.time_s, 400.0);
    let recorded = std::fs::read_to_string(RunDir::new(&dir).scene()).unwrap();
    for text in [last.scene_toml.unwrap(), recorded] {
        assert!(
            text.contains("end_time_s = 400.0") && text.contains("opening_angle = 0.5"),
            "{text}"
        );
    }
}

#[test]
fn a_restart_with_the_variational_force_is_bit_for_bit() {
    // The support terms (α, ∂ρ_c/∂H·η, βf̂) that inactive particles' forces read on the
    // next block step are recomputed at the restart from the stored positions.
    restart_mid_collision_is_bit_for_bit(
        "energy = \"isph\"\npressure_force = \"variational\"\n",
        "",
        90.0,
    );
}

#[test]
fn a_restart_closing_isph_steps_on_the_work_is_bit_for_bit() {
    // The pressure work of each particle's last evaluation, which its next step is closed
    // on, is in the checkpoint (/Checkpoint/StepWork).
    restart_mid_collision_is_bit_for_bit(
        "energy = \"isph\"\npressure_force = \"variational\"\nisph_relabel = \"work\"\n",
        "",
        90.0,
    );
}

#[test]
fn a_restart_with_an_evolved_density_is_bit_for_bit() {
    // The evolved densities and their rates are the interface scheme's state: the checkpoint
    // carries them (the run's densities cannot be recomputed from the positions).
    restart_mid_collision_is_bit_for_bit("density = \"evolved\"\n", "", 90.0);
}

#[test]
fn a_restart_with_the_relative_opening_criterion_is_bit_for_bit() {
    // Each particle's last |a| from gravity, which its next walk opens nodes against, is in
    // the checkpoint (/Checkpoint/GravityAccelerations).
    restart_mid_collision_is_bit_for_bit(
        "opening_angle = 0.9\ngravity_tolerance = 0.003\n",
        "",
        90.0,
    );
}

#[test]
fn a_restart_with_mutual_gravity_is_bit_for_bit() {
    // The fast multipole method keeps no state between evaluations: its pairs and expansions
    // come from the positions alone.
    restart_mid_collision_is_bit_for_bit("gravity = \"fmm\"\nopening_angle = 0.5\n", "", 90.0);
}

#[test]
fn a_restart_with_the_balsara_switch_is_bit_for_bit() {
    // Each particle's Balsara factor from its last evaluation, which its pairs read while it
    // is inactive, is in the checkpoint (/Checkpoint/BalsaraFactors).
    restart_mid_collision_is_bit_for_bit("balsara = true\n", "", 90.0);
}

#[test]
fn a_restart_with_the_energy_floor_is_bit_for_bit() {
    // The floor's count and booked energy are in the checkpoint and carry on in the log.
    let log = restart_mid_collision_is_bit_for_bit(
        "energy_floor = \"cold_curve\"\n",
        // Planets at 50 K on the surface, whose outer layers lie close to the cold curve.
        "surface_temperature_k = 50.0\n",
        180.0,
    );
    let header: Vec<&str> = log.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // The row of the interruption, whose counts the checkpoint kept.
    let row: Vec<&str> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|r| r[column("time_s")].parse::<f64>().unwrap() == 90.0)
        .unwrap();
    let (events, added): (u64, f64) = (
        row[column("energy_floor_events")].parse().unwrap(),
        row[column("energy_floor_added_j")].parse().unwrap(),
    );
    println!("energy floor at the interruption: {events} raises, {added:e} J");
    assert!(
        events > 0 && added > 0.0,
        "the floor had not acted by the interruption: {events}, {added}"
    );
}

/// Two small planets meeting head-on with the `[physics]` lines `physics`, so that the
/// block steps span several rungs: a run stopped mid-collision and restarted ends where the
/// uninterrupted one does, bit for bit. `bodies`: further lines of each `[[body]]`; the run
/// ends at `end_s` (s) and is stopped half way. Returns the log.
fn restart_mid_collision_is_bit_for_bit(physics: &str, bodies: &str, end_s: f64) -> String {
    let body = |name: &str| {
        format!("[[body]]\nname = \"{name}\"\nmass_earth = 0.01\nparticles = 500\nlayers = [{{ material = \"granite\", mass_fraction = 1.0 }}]\n{bodies}")
    };
    let text = format!(
        "name = \"variational-restart\"\n[run]\nend_time_s = {end_s}\nsnapshot_interval_s = {}\ntime_steps = \"block\"\n[physics]\n{physics}{}{}[impact]\ntarget = \"a\"\nimpactor = \"b\"\nimpact_parameter = 0.0\ncontact_speed_m_s = 15000.0\ntime_before_contact_s = 10.0\n",
        0.5 * end_s,
        body("a"),
        body("b")
    );
    let scene = LoadedScene::from_str(&text, "variational-restart.toml", ".".into()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    start(&scene, &opts(&a)).unwrap();
    // Stopped mid-collision, where the rungs are spread.
    start(
        &scene,
        &RunOptions {
            until_s: Some(0.5 * end_s),
            ..opts(&b)
        },
    )
    .unwrap();
    restart(&b, &opts(&b)).unwrap();
    let log = std::fs::read_to_string(a.join("log.csv")).unwrap();
    let (x, y) = (
        Snapshot::read(&RunDir::new(&a).snapshot(2)).unwrap(),
        Snapshot::read(&RunDir::new(&b).snapshot(2)).unwrap(),
    );
    assert!(
        x.particles == y.particles,
        "restarted run differs from the uninterrupted one"
    );
    assert_eq!(
        log,
        std::fs::read_to_string(b.join("log.csv")).unwrap(),
        "the logs differ"
    );
    // The check means something only if the block steps used several rungs.
    let header: Vec<&str> = log.lines().next().unwrap().split(',').collect();
    let rungs: Vec<usize> = (0..header.len())
        .filter(|&k| header[k].starts_with("rung_"))
        .collect();
    let several = log.lines().skip(1).any(|row| {
        let v: Vec<&str> = row.split(',').collect();
        rungs
            .iter()
            .filter(|&&k| v[k].parse::<f64>().is_ok_and(|n| n > 0.0))
            .count()
            > 1
    });
    assert!(several, "a single rung throughout:\n{log}");
    log
}

#[test]
fn a_bad_particle_state_stops_the_run_naming_the_particle() {
    let tmp = tempfile::tempdir().unwrap();
    // A body file with one particle whose internal energy is negative.
    let ic = tmp.path().join("ic.h5");
    let loaded = scene();
    let init = gi::scene::bodies::build(&loaded).unwrap();
    let mut p = init.particles.clone();
    p.internal_energies_j_kg[7] = -1.0;
    let bad_id = p.ids[7];
    Snapshot::new(0.0, p, &init.table)
        .write(&ic, &Default::default())
        .unwrap();
    let text = format!(
        "[run]\nend_time_s = 100.0\nsnapshot_interval_s = 50.0\n\n[[body]]\nname = \"bad\"\nfile = \"{}\"\n",
        ic.display()
    );
    let s = LoadedScene::from_str(&text, "bad.toml", tmp.path().into()).unwrap();
    let e = format!(
        "{:#}",
        start(&s, &opts(&tmp.path().join("out"))).unwrap_err()
    );
    assert!(e.contains(&format!("ID {bad_id}")), "{e}");
    assert!(!RunDir::new(tmp.path().join("out")).snapshot(0).exists());
}

#[test]
fn rerun_recording_holds_every_snapshot_and_step() {
    let tmp = tempfile::tempdir().unwrap();
    let rrd = tmp.path().join("run.rrd");
    let summary = start(
        &scene(),
        &RunOptions {
            rerun: Some(gi::run::RerunTarget::Save(rrd.clone())),
            until_s: Some(400.0),
            ..opts(&tmp.path().join("out"))
        },
    )
    .unwrap();
    let c = gi_analysis::recording::contents(&rrd).unwrap();
    assert_eq!(c.rows.get("particles"), Some(&summary.snapshots.len()));
    assert_eq!(
        c.rows.get("energy/total"),
        Some(&(summary.steps as usize + 1))
    );
}

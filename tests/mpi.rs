//! One scene on 1, 2 and 3 MPI ranks (`--features mpi`, `mpirun` oversubscribed on two
//! cores): every rank count steps the same particles bit for bit (`engine::ranks`), writes
//! one log and one snapshot per output, and a checkpoint written by 2 ranks restarts on 3.
//! The set-up (`scripts/setup.sh`) installs Open MPI; without `mpirun` these tests fail
//! saying so.
#![cfg(feature = "mpi")]

#[path = "common/stopped.rs"]
mod stopped;

use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::Snapshot;
use std::path::Path;
use std::process::Command;

/// Two 0.01 M⊕ granite planets of 1000 particles meeting head-on at 15 km/s, ISPH, tree
/// gravity and block steps: a shock, the limiter waking particles, and rungs that differ.
const SCENE: &str = r#"
name = "mpi-test"
[run]
time_steps = "block"
end_time_s = 300.0
snapshot_interval_s = 150.0
[physics]
energy = "isph"
[[body]]
name = "a"
mass_earth = 0.01
particles = 1000
layers = [{ material = "granite", mass_fraction = 1.0 }]
[[body]]
name = "b"
mass_earth = 0.01
particles = 1000
layers = [{ material = "granite", mass_fraction = 1.0 }]
[impact]
target = "a"
impactor = "b"
impact_parameter = 0.0
contact_speed_m_s = 15000.0
time_before_contact_s = 30.0
"#;

/// `mpirun -n RANKS gi` for the arguments that follow.
fn mpirun(ranks: usize) -> Command {
    let mut c = Command::new("mpirun");
    // Root in containers and CI; more ranks than cores; rayon threads unpinned.
    c.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .args([
            "--oversubscribe",
            "--bind-to",
            "none",
            "-n",
            &ranks.to_string(),
        ])
        .arg(env!("CARGO_BIN_EXE_gi"));
    c
}

/// `gi sim ARGS` on `ranks` MPI ranks (one rayon thread each), or as a plain process
/// without mpirun when `ranks` is `None`.
fn gi_sim(ranks: Option<usize>, args: &[&str]) {
    let mut cmd = match ranks {
        None => Command::new(env!("CARGO_BIN_EXE_gi")),
        Some(n) => mpirun(n),
    };
    let out = cmd
        .env("RAYON_NUM_THREADS", "1")
        .arg("sim")
        .args(args)
        .output()
        .unwrap_or_else(|e| {
            panic!("running {ranks:?} ranks of gi sim: {e} (mpirun comes with Open MPI, which scripts/setup.sh installs)")
        });
    assert!(
        out.status.success(),
        "gi sim {args:?} on {ranks:?} ranks failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The largest difference between two runs' snapshots `k`, over the positions relative to
/// their extent, and the velocities and energies relative to their largest.
fn largest_difference(a: &Path, b: &Path, k: u32) -> f64 {
    let read = |dir: &Path| Snapshot::read(&RunDir::new(dir).snapshot(k)).unwrap();
    let (a, b) = (read(a), read(b));
    assert_eq!(a.time_s, b.time_s);
    assert_eq!(a.particles.ids, b.particles.ids);
    let rel = |x: &[[f64; 3]], y: &[[f64; 3]]| {
        let scale = x.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        x.iter()
            .flatten()
            .zip(y.iter().flatten())
            .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs() / scale))
    };
    let (pa, pb) = (&a.particles, &b.particles);
    let u = |p: &gi_analysis::snapshot::Particles| -> Vec<[f64; 3]> {
        p.internal_energies_j_kg
            .iter()
            .map(|&u| [u, 0.0, 0.0])
            .collect()
    };
    rel(&pa.positions_m, &pb.positions_m)
        .max(rel(&pa.velocities_m_s, &pb.velocities_m_s))
        .max(rel(&u(pa), &u(pb)))
}

/// The exit of `child`, started at `started`; kills it and fails saying `what` if it is
/// still running 120 s after.
fn exit_within_120_s(
    child: &mut std::process::Child,
    started: std::time::Instant,
    what: &str,
) -> std::process::ExitStatus {
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if started.elapsed().as_secs() > 120 {
            let _ = child.kill();
            panic!("{what} within 120 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// The processes named `gi` whose parent is `parent` (from /proc: stat's second field is
/// the name in parentheses, its fourth the parent's pid).
fn children_named_gi(parent: u32) -> Vec<i32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| {
            let pid: i32 = e.ok()?.file_name().to_str()?.parse().ok()?;
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
            let (name, rest) = stat.split_once(") ")?;
            let ppid: u32 = rest.split_whitespace().nth(1)?.parse().ok()?;
            (name.ends_with("(gi") && ppid == parent).then_some(pid)
        })
        .collect()
}

fn log(dir: &Path) -> String {
    std::fs::read_to_string(RunDir::new(dir).log()).unwrap()
}

#[test]
fn a_scene_on_one_two_and_three_ranks_steps_the_same_particles() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let scene = scene.to_str().unwrap();
    let run = |name: &str, ranks: Option<usize>| {
        let dir = tmp.path().join(name);
        gi_sim(ranks, &[scene, "--out", dir.to_str().unwrap()]);
        dir
    };
    let alone = run("alone", None);
    let steps = log(&alone).lines().count() - 1;
    assert!(
        steps >= 20,
        "the run took {steps} steps; the check wants 20 or more"
    );
    for ranks in [1, 2, 3] {
        let dir = run(&format!("ranks{ranks}"), Some(ranks));
        let d = largest_difference(&alone, &dir, 2);
        println!(
            "{ranks} ranks: largest relative difference from one process {d:e} after {steps} steps"
        );
        // Measured: 0 (each rank computes its rows exactly as one process does).
        assert!(d <= 1e-10, "{ranks} ranks: {d:e}");
        // The same schedule, energies, momenta and floor counts, step by step.
        assert_eq!(log(&alone), log(&dir), "{ranks} ranks: the logs differ");
        let written = std::fs::read_dir(&dir).unwrap().count();
        // scene.toml, log.csv, checkpoint.h5 and three snapshots: one file each.
        assert_eq!(written, 6, "{ranks} ranks wrote {written} files");
    }
}

#[test]
fn a_checkpoint_written_by_two_ranks_restarts_on_three() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let (alone, split) = (tmp.path().join("alone"), tmp.path().join("split"));
    let path = |p: &Path| p.to_str().unwrap().to_string();
    gi_sim(None, &[&path(&scene), "--out", &path(&alone)]);
    gi_sim(
        Some(2),
        &[&path(&scene), "--out", &path(&split), "--until", "150"],
    );
    gi_sim(Some(3), &["--restart", &path(&split)]);
    let d = largest_difference(&alone, &split, 2);
    assert!(d <= 1e-10, "restarted on 3 ranks: {d:e}");
    assert_eq!(log(&alone), log(&split), "the restarted run's log differs");
}

#[test]
fn ranks_interrupted_at_different_times_stop_after_the_same_step() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    // The same impact run on to 3000 s, so that it is still going when interrupted.
    std::fs::write(
        &scene,
        SCENE.replace("end_time_s = 300.0", "end_time_s = 3000.0"),
    )
    .unwrap();
    let (alone, split) = (tmp.path().join("alone"), tmp.path().join("split"));
    let path = |p: &Path| p.to_str().unwrap().to_string();
    let mut mpirun = mpirun(2)
        .env("RAYON_NUM_THREADS", "1")
        .args(["sim", &path(&scene), "--out", &path(&split)])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("running mpirun (scripts/setup.sh installs Open MPI)");
    // Once the run is under way, Ctrl-C reaches one rank 0.3 s before the other (as a
    // signal sent to each process does).
    let started = std::time::Instant::now();
    stopped::wait_for(&RunDir::new(&split).snapshot(1));
    let ranks = children_named_gi(mpirun.id());
    assert_eq!(ranks.len(), 2, "mpirun's gi processes: {ranks:?}");
    // Rank 1 first: stopping alone, it would end the job (mpirun aborts the others) with
    // rank 0's checkpoint left at the last snapshot, not where the ranks stopped.
    let rank_of = |pid: &i32| {
        let env = std::fs::read(format!("/proc/{pid}/environ")).unwrap_or_default();
        env.split(|&b| b == 0)
            .find_map(|v| v.strip_prefix(b"OMPI_COMM_WORLD_RANK=").map(|r| r.to_vec()))
            .unwrap_or_default()
    };
    let mut ranks = ranks;
    ranks.sort_by_key(|pid| std::cmp::Reverse(rank_of(pid)));
    for pid in ranks {
        stopped::send(pid, libc::SIGINT);
        std::thread::sleep(std::time::Duration::from_millis(300));
    }
    // A rank that stopped alone would leave the other waiting in its next sum for ever.
    let status = exit_within_120_s(
        &mut mpirun,
        started,
        "the interrupted ranks did not all stop",
    );
    assert_eq!(
        status.code(),
        Some(130),
        "the interrupted run's exit: {status}"
    );
    let stopped_s = stopped::stopped_with_checkpoint_s(&split, 3000.0);
    // The checkpoint is where every rank stopped: restarted on 3 ranks to the next snapshot
    // but one, the run is the one-process run to the bit.
    let k = (stopped_s / 150.0).floor() as u32 + 2;
    let until = format!("{}", 150 * k);
    gi_sim(Some(3), &["--restart", &path(&split), "--until", &until]);
    gi_sim(
        None,
        &[&path(&scene), "--out", &path(&alone), "--until", &until],
    );
    assert!(largest_difference(&alone, &split, k) <= 1e-10);
    assert_eq!(log(&alone), log(&split));
}

#[test]
fn a_rank_that_fails_stops_every_rank_and_the_last_good_files_stay() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let dir = tmp.path().join("run");
    // Rank 0 cannot write the second snapshot (a directory is in its place), while rank 1,
    // which writes nothing, goes on into the next step and its first sum.
    let blocked = RunDir::new(&dir).snapshot(2);
    std::fs::create_dir_all(&blocked).unwrap();
    let started = std::time::Instant::now();
    let mut run = mpirun(2)
        .env("RAYON_NUM_THREADS", "1")
        .args([
            "sim",
            scene.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let status = exit_within_120_s(&mut run, started, "the ranks did not stop after one failed");
    let mut err = String::new();
    std::io::Read::read_to_string(&mut run.stderr.take().unwrap(), &mut err).unwrap();
    assert!(!status.success());
    assert!(err.contains("error on rank 0 of 2"), "{err}");
    assert!(err.contains(&*blocked.to_string_lossy()), "{err}");
    // The last good snapshot and the checkpoint written with it are there and whole.
    let last = Snapshot::read(&RunDir::new(&dir).snapshot(1)).unwrap();
    let checkpoint = gi::run::checkpoint::read(&RunDir::new(&dir).checkpoint()).unwrap();
    assert_eq!((last.time_s, checkpoint.state.time_s), (150.0, 150.0));
}

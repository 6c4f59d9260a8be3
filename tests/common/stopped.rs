//! What the tests of a stopped `gi sim` share (`tests/cli.rs`, `tests/mpi.rs`): waiting for a
//! run to get under way, signalling it, and checking that it stopped with its checkpoint at
//! its last logged step.

use gi_analysis::run_dir::RunDir;
use std::path::Path;

/// Waits until `path` exists (a snapshot a running `gi sim` writes); fails after 120 s.
pub fn wait_for(path: &Path) {
    let started = std::time::Instant::now();
    while !path.exists() {
        assert!(
            started.elapsed().as_secs() < 120,
            "no {} after 120 s",
            path.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Sends `signal` to process `pid`, a child of the test.
pub fn send(pid: i32, signal: i32) {
    // SAFETY: kill(2) on this test's own child process; no memory is involved.
    unsafe { libc::kill(pid, signal) };
}

/// The time (s) of the last step logged in run directory `dir`: before `end_s` (the run
/// was stopped), and where its checkpoint is (the stop wrote one after the step under way).
pub fn stopped_with_checkpoint_s(dir: &Path, end_s: f64) -> f64 {
    let run = RunDir::new(dir);
    let log = std::fs::read_to_string(run.log()).unwrap();
    let stopped_s: f64 = log
        .lines()
        .last()
        .and_then(|row| row.split(',').nth(1)?.parse().ok())
        .unwrap();
    assert!(stopped_s < end_s, "the run was not stopped");
    let checkpoint = gi::run::checkpoint::read(&run.checkpoint()).unwrap();
    // (The log prints 13 digits.)
    assert!(
        (checkpoint.state.time_s - stopped_s).abs() <= 1e-11 * stopped_s,
        "the checkpoint ({} s) is not where the run stopped ({stopped_s} s)",
        checkpoint.state.time_s
    );
    stopped_s
}

//! `gi sim`: run a scene.

use crate::engine::ranks;
use crate::run::{restart_with, start, RerunTarget, RunOptions, RunSummary, StopRequest};
use crate::scene::{LoadedScene, BUILTIN_SCENE};
use anyhow::bail;
use std::path::PathBuf;
use std::sync::Arc;

/// Run a scene (TOML): snapshots snap_NNNN.h5, log.csv of conserved quantities per step, and a
/// checkpoint in --out.
///
/// Without a scene, runs the built-in small Moon-forming impact (the paper's simulation 1 at
/// 22,000 particles, 2 simulated hours). Ctrl-C (or SIGTERM) writes a checkpoint and stops;
/// `gi sim --restart DIR` continues from it bit for bit. During set-up (building and settling
/// the bodies), or on a second Ctrl-C, it stops at once.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Scene file (TOML); the built-in impact when absent.
    scene: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/sim")]
    out: PathBuf,
    /// Print the resolved scene with every default filled in, and exit.
    #[arg(long)]
    dry_run: bool,
    /// Continue the run in DIR from its checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "dry_run"])]
    restart: Option<PathBuf>,
    /// With --restart: go on with this `[run]` or `[physics]` value of the scene changed
    /// (KEY as in `gi cost --vary`, e.g. physics.energy_floor=zero or run.end_time_s=1e6);
    /// the run's later snapshots, checkpoints and scene.toml record the changed scene.
    #[arg(long, value_name = "KEY=VALUE", requires = "restart")]
    set: Vec<String>,
    /// End at this simulated time (s) instead of the scene's end_time_s.
    #[arg(long, value_name = "S")]
    until: Option<f64>,
    /// Also write a checkpoint after the first step that ends this many wall-clock seconds
    /// after the last one (besides every snapshot), so a run killed outright (SIGKILL, a lost
    /// machine) loses at most this much work; 0 writes one after every step.
    #[arg(long, value_name = "S", default_value_t = 900.0)]
    checkpoint_wall_s: f64,
    /// Stream particles (every snapshot) and conserved quantities (every step) to a running
    /// rerun viewer (start one with `rerun`).
    #[arg(long)]
    rerun: bool,
    /// The viewer's address for --rerun (default rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", requires = "rerun")]
    rerun_url: Option<String>,
    /// Save the rerun recording to this file instead.
    #[arg(long, value_name = "FILE.rrd", conflicts_with = "rerun")]
    rerun_save: Option<PathBuf>,
}

pub fn run(args: SimArgs) -> anyhow::Result<()> {
    if let Some(t) = args.until {
        if !(t.is_finite() && t > 0.0) {
            bail!("--until must be a simulated time > 0 s, got {t}");
        }
    }
    if !(args.checkpoint_wall_s.is_finite() && args.checkpoint_wall_s >= 0.0) {
        bail!(
            "--checkpoint-wall-s must be a wall-clock interval ≥ 0 s, got {}",
            args.checkpoint_wall_s
        );
    }
    // Under mpirun (with `--features mpi`) the ranks share each evaluation; MPI stays
    // initialised until `session` is dropped, after the run.
    let session = ranks::join().map_err(anyhow::Error::msg)?;
    let result = run_on(&args, session.ranks.is_root());
    if let Err(e) = &result {
        session.abort_others(e);
    }
    result
}

/// The run `args` ask for; the rank that writes (`reports`) prints its summary.
fn run_on(args: &SimArgs, reports: bool) -> anyhow::Result<()> {
    let stop = Arc::new(StopRequest::default());
    let request = stop.clone();
    ctrlc::set_handler(move || {
        if request.ask() {
            eprintln!("\ninterrupt: finishing this step and writing a checkpoint");
        } else {
            eprintln!("\ninterrupt: stopping now (during set-up, or a second interrupt); the files written so far are kept");
            std::process::exit(130);
        }
    })?;
    let opts = RunOptions {
        out_dir: args.out.clone(),
        progress: true,
        until_s: args.until,
        stop: Some(stop),
        checkpoint_wall_s: Some(args.checkpoint_wall_s),
        rerun: match (&args.rerun_save, args.rerun) {
            (Some(path), _) => Some(RerunTarget::Save(path.clone())),
            (None, true) => Some(RerunTarget::Connect(args.rerun_url.clone())),
            (None, false) => None,
        },
    };
    let summary = match &args.restart {
        Some(dir) => restart_with(dir, &opts, &changes(&args.set)?)?,
        None => {
            let loaded = match &args.scene {
                Some(path) => LoadedScene::from_file(path)?,
                None => LoadedScene::from_str(BUILTIN_SCENE, "<built-in scene>", ".".into())?,
            };
            if args.dry_run {
                print!("{}", loaded.resolved_toml());
                return Ok(());
            }
            start(&loaded, &opts)?
        }
    };
    // A restarted run writes into its own directory, not into --out.
    if reports {
        report(&summary, args.restart.as_ref().unwrap_or(&opts.out_dir));
    }
    if summary.interrupted {
        std::process::exit(130);
    }
    Ok(())
}

/// The `--set KEY=VALUE` pairs.
fn changes(set: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    set.iter()
        .map(|kv| match kv.split_once('=') {
            Some((k, v)) if !k.is_empty() && !v.is_empty() => Ok((k.to_string(), v.to_string())),
            _ => bail!("--set '{kv}': expected KEY=VALUE"),
        })
        .collect()
}

fn report(s: &RunSummary, out_dir: &std::path::Path) {
    println!(
        "{}: t = {:.1} s after {} steps in {:.1} s wall; {} snapshots written, energy drift {:+.3e}; the whole run to its checkpoint {:.1} s wall, {:.1} CPU-s (set-up and every invocation); log {}",
        if s.interrupted { "interrupted" } else { "done" },
        s.time_s,
        s.steps,
        s.wall_s,
        s.snapshots.len(),
        s.energy_drift,
        s.run_wall_s,
        s.run_cpu_s,
        gi_analysis::run_dir::RunDir::new(out_dir).log().display()
    );
    if s.floors.energy_floor > 0 {
        println!(
            "the energy floor raised u {} times, adding {:.3e} J ({:+.3e} of |E(0)|; the drift without it {:+.3e})",
            s.floors.energy_floor,
            s.floors.energy_floor_added_j,
            s.energy_floor_added,
            s.energy_drift - s.energy_floor_added
        );
    }
    if s.steps > 0 {
        println!("where the steps' wall time went:\n{}", s.phases);
    }
    if s.ranks.size() > 1 {
        let shares: Vec<String> = s
            .ranks
            .shares()
            .iter()
            .map(|f| format!("{:.1} %", 100.0 * f))
            .collect();
        println!(
            "{} MPI ranks; their last shares of the active particles {}, rebalanced {} times",
            s.ranks.size(),
            shares.join(" / "),
            s.ranks.rebalancings()
        );
    }
}

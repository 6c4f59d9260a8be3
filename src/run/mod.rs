//! Running a scene: the loop behind `gi sim`. It builds the bodies, steps the simulation to
//! the scene's end time, writes `snap_NNNN.h5` at the scene's cadence (exactly on the
//! snapshot times), logs conserved quantities every step to `log.csv`, keeps a checkpoint
//! beside the snapshots (at every snapshot, and at the end of the first step past a wall-clock
//! interval, so a run killed outright loses at most that interval), and stops cleanly on a
//! request (Ctrl-C) or a bad particle state, keeping everything written before.

pub mod checkpoint;
mod log;

use crate::engine::Simulation;
use crate::scene::{bodies, LoadedScene, OutputField, Scene, TimeSteps};
use anyhow::Context;
use checkpoint::Progress;
use gi_analysis::material::MaterialTable;
use gi_analysis::recording::{Colouring, Recorder};
use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::{Snapshot, WriteOptions};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How a run is driven (not physics: that is the scene's).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Directory of snapshots, log and checkpoint.
    pub out_dir: PathBuf,
    /// Show a progress bar on standard error.
    pub progress: bool,
    /// End the run at this simulated time (s) instead of the scene's end time.
    pub until_s: Option<f64>,
    /// Asked (e.g. by Ctrl-C) to stop after the current step with a checkpoint.
    pub stop: Option<Arc<StopRequest>>,
    /// Stream particles (at every snapshot) and conserved quantities (every step) to rerun.
    pub rerun: Option<RerunTarget>,
    /// Also write a checkpoint after the first step that ends this much wall-clock time (s)
    /// after the last one; `None`: at snapshots and at the end only. A step ends with every
    /// particle synchronised, so a restart from such a checkpoint is bit for bit.
    pub checkpoint_wall_s: Option<f64>,
}

/// A request to stop a run (Ctrl-C, SIGTERM), and whether the run has reached its steps,
/// where it can stop cleanly: after the step it is in, with a checkpoint there. Before that
/// (building and settling the bodies, which can take minutes) there is nothing to keep, and a
/// request left until the first step would go unanswered all that while.
#[derive(Debug, Default)]
pub struct StopRequest {
    asked: AtomicBool,
    stepping: AtomicBool,
}

impl StopRequest {
    /// Asks the run to stop. True where it will, after its step; false where the asker
    /// should end the process itself: the run is still being set up, or this is the second
    /// request (the first not yet answered, the step perhaps stuck), and the last checkpoint
    /// written is what is kept.
    pub fn ask(&self) -> bool {
        let first = !self.asked.swap(true, Ordering::SeqCst);
        first && self.stepping.load(Ordering::SeqCst)
    }

    fn asked(&self) -> bool {
        self.asked.load(Ordering::SeqCst)
    }
}

/// Where a run's rerun recording goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RerunTarget {
    /// Save to this .rrd file.
    Save(PathBuf),
    /// Stream to a viewer (its rerun+http:// address, or the default local one).
    Connect(Option<String>),
}

/// The rerun recording `target` names, on the rank that writes (`writes`).
fn open_recorder(target: &Option<RerunTarget>, writes: bool) -> anyhow::Result<Option<Recorder>> {
    Ok(match target {
        _ if !writes => None,
        None => None,
        Some(RerunTarget::Save(path)) => Some(Recorder::save("gi", path)?),
        Some(RerunTarget::Connect(url)) => Some(Recorder::connect("gi", url.as_deref())?),
    })
}

/// (user + system) CPU seconds of this process so far.
pub fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name in parentheses: utime and stime are the 12th and 13th.
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (ticks(11) + ticks(12)) / 100.0
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub steps: u64,
    /// Simulated time reached (s).
    pub time_s: f64,
    /// Wall-clock time of this invocation's steps (s).
    pub wall_s: f64,
    /// Wall-clock and CPU time (s) of the whole run to its last checkpoint, set-up included,
    /// over every invocation (the checkpoint's [`Progress`]).
    pub run_wall_s: f64,
    pub run_cpu_s: f64,
    /// Snapshots written by this invocation.
    pub snapshots: Vec<PathBuf>,
    /// Stopped on request before the end time.
    pub interrupted: bool,
    /// Relative change of the total energy since t = 0 (from the log).
    pub energy_drift: f64,
    /// The counts of the floors that acted since t = 0, and the energy the energy floor
    /// added relative to |E(0)| (which `energy_drift` includes).
    pub floors: crate::engine::FloorCounts,
    pub energy_floor_added: f64,
    /// Wall time of this invocation's steps by phase.
    pub phases: crate::engine::PhaseTimes,
    /// The ranks the run was shared among, and their last shares.
    pub ranks: crate::engine::ranks::Ranks,
}

/// Runs a scene from t = 0 into `opts.out_dir`.
pub fn start(loaded: &LoadedScene, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    let invoked = Invocation::now();
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("creating {}", opts.out_dir.display()))?;
    let init = bodies::build(loaded)?;
    for w in &init.warnings {
        eprintln!("warning: {w}");
    }
    let dir = RunDir::new(&opts.out_dir);
    let scene_toml = loaded.resolved_toml();
    let scene = &loaded.scene;
    let sim = Simulation::new(init.particles, &init.table, scene.physics)
        .with_context(|| format!("{}: initial state", loaded.source))?;
    let writes = sim.state.ranks.is_root();
    if writes {
        std::fs::write(dir.scene(), &scene_toml)
            .with_context(|| format!("writing {}", dir.scene().display()))?;
    }
    let profile = match init.bodies.as_slice() {
        [only] => only.profile.clone(),
        _ => None,
    };
    let mut driver = Driver {
        scene,
        scene_toml,
        table: init.table,
        profile,
        sim,
        opts,
        progress: Progress {
            steps: 0,
            next_snapshot: 0,
            wall_s: 0.0,
            cpu_s: 0.0,
        },
        invoked,
        log: match writes {
            true => log::Log::create(&dir.log(), scene.run.max_rungs)?,
            false => log::Log::unwritten(&dir.log(), scene.run.max_rungs),
        },
        dir,
        summary: RunSummary::default(),
        checkpoint_time_s: None,
        recorder: open_recorder(&opts.rerun, writes)?,
    };
    driver.write_snapshot()?;
    driver.write_checkpoint()?;
    driver.log_step(0, 0.0)?;
    driver.run()
}

/// Continues the run in `dir` from its checkpoint.
pub fn restart(dir: &Path, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    restart_with(dir, opts, &[])
}

/// [`restart`] with the scene's `[run]` and `[physics]` values `changes` (key, value) set
/// ([`LoadedScene::with_values`]): from the checkpoint on the run goes on with them, and its
/// snapshots, checkpoints and `scene.toml` record the changed scene.
pub fn restart_with(
    dir: &Path,
    opts: &RunOptions,
    changes: &[(String, String)],
) -> anyhow::Result<RunSummary> {
    let invoked = Invocation::now();
    let run_dir = RunDir::new(dir);
    let path = run_dir.checkpoint();
    let mut cp = checkpoint::read(&path)?;
    let source = format!("{} (/Scene)", path.display());
    let mut loaded = LoadedScene::from_str(&cp.scene_toml, &source, dir.into())?;
    if !changes.is_empty() {
        loaded = loaded.with_values(changes, &format!("{source} with --set"))?;
        cp.scene_toml = loaded.resolved_toml();
    }
    let scene = &loaded.scene;
    let mut table = MaterialTable::builtin();
    for m in cp.materials.materials() {
        if table.by_id(m.id()).is_err() {
            table.add(m.clone())?;
        }
    }
    let checkpoint_time_s = Some(cp.state.time_s);
    let sim = Simulation::resume(cp.particles, &table, scene.physics, cp.state)
        .with_context(|| format!("{}: resuming", path.display()))?;
    let writes = sim.state.ranks.is_root();
    if writes && !changes.is_empty() {
        std::fs::write(run_dir.scene(), &cp.scene_toml)
            .with_context(|| format!("writing {}", run_dir.scene().display()))?;
    }
    let log = match writes {
        true => log::Log::reopen(&run_dir.log(), scene.run.max_rungs, cp.progress.steps)?,
        false => log::Log::unwritten(&run_dir.log(), scene.run.max_rungs),
    };
    let opts = RunOptions {
        out_dir: dir.to_path_buf(),
        ..opts.clone()
    };
    let mut driver = Driver {
        scene,
        scene_toml: cp.scene_toml.clone(),
        table,
        profile: cp.profile,
        sim,
        opts: &opts,
        progress: cp.progress,
        invoked: invoked.after(&cp.progress),
        log,
        dir: run_dir,
        summary: RunSummary::default(),
        checkpoint_time_s,
        recorder: open_recorder(&opts.rerun, writes)?,
    };
    driver.run()
}

impl Default for RunSummary {
    fn default() -> Self {
        RunSummary {
            steps: 0,
            time_s: 0.0,
            wall_s: 0.0,
            run_wall_s: 0.0,
            run_cpu_s: 0.0,
            snapshots: Vec::new(),
            interrupted: false,
            energy_drift: 0.0,
            floors: Default::default(),
            energy_floor_added: 0.0,
            phases: Default::default(),
            ranks: Default::default(),
        }
    }
}

/// When this invocation began, by the wall clock and the process's CPU time, and the run's
/// times before it (from its checkpoint).
#[derive(Debug, Clone, Copy)]
struct Invocation {
    at: Instant,
    cpu_s: f64,
    /// The run's wall and CPU time (s) before this invocation.
    before_s: (f64, f64),
}

impl Invocation {
    fn now() -> Self {
        Invocation {
            at: Instant::now(),
            cpu_s: process_cpu_seconds(),
            before_s: (0.0, 0.0),
        }
    }

    /// Continuing a run that had taken `progress`'s times.
    fn after(self, progress: &Progress) -> Self {
        Invocation {
            before_s: (progress.wall_s, progress.cpu_s),
            ..self
        }
    }

    /// The run's wall time (s) up to now.
    fn run_wall_s(&self) -> f64 {
        self.before_s.0 + self.at.elapsed().as_secs_f64()
    }

    /// The run's wall and CPU time (s) up to now.
    fn run_times_s(&self) -> (f64, f64) {
        (
            self.run_wall_s(),
            self.before_s.1 + (process_cpu_seconds() - self.cpu_s),
        )
    }
}

struct Driver<'a> {
    scene: &'a Scene,
    scene_toml: String,
    table: MaterialTable,
    profile: Option<gi_analysis::profile::RadialProfile>,
    sim: Simulation,
    opts: &'a RunOptions,
    /// Its times at the start of this invocation are those of the checkpoint it began from.
    progress: Progress,
    invoked: Invocation,
    log: log::Log,
    dir: RunDir,
    summary: RunSummary,
    /// Simulated time (s) of the last checkpoint written.
    checkpoint_time_s: Option<f64>,
    recorder: Option<Recorder>,
}

impl Driver<'_> {
    /// This process writes the run's files and progress (one rank of several writes).
    fn writes(&self) -> bool {
        self.sim.state.ranks.is_root()
    }

    fn end_time(&self) -> f64 {
        self.opts.until_s.unwrap_or(self.scene.run.end_time_s)
    }

    /// Simulated time of snapshot `k` (s): the cadence, and the scene's end, or an --until
    /// past it (the run goes on at the scene's cadence).
    fn snapshot_time(&self, k: u32) -> f64 {
        (k as f64 * self.scene.run.snapshot_interval_s)
            .min(self.scene.run.end_time_s.max(self.end_time()))
    }

    /// Times closer than this (s) count as equal: what rounding leaves after a step
    /// sized to end on a snapshot.
    fn tolerance(&self) -> f64 {
        1e-9 * self.scene.run.snapshot_interval_s
    }

    fn run(&mut self) -> anyhow::Result<RunSummary> {
        let wall = Instant::now();
        let end = self.end_time();
        let bar = self.progress_bar(end);
        let result = self.run_loop(end, &bar, wall);
        bar.finish_and_clear();
        if let Some(r) = &self.recorder {
            r.flush()?;
        }
        self.summary.wall_s = wall.elapsed().as_secs_f64();
        self.summary.time_s = self.sim.time_s;
        self.summary.steps = self.progress.steps;
        self.summary.energy_drift = self.log.energy_drift();
        self.summary.floors = self.sim.state.floors;
        self.summary.energy_floor_added = self
            .log
            .relative_to_first(self.sim.state.floors.energy_floor_added_j);
        self.summary.run_wall_s = self.progress.wall_s;
        self.summary.run_cpu_s = self.progress.cpu_s;
        self.summary.phases = self.sim.phases;
        self.summary.ranks = self.sim.state.ranks.clone();
        result.map(|()| self.summary.clone())
    }

    fn run_loop(
        &mut self,
        end: f64,
        bar: &indicatif::ProgressBar,
        wall: Instant,
    ) -> anyhow::Result<()> {
        let first_step = self.progress.steps;
        if let Some(stop) = &self.opts.stop {
            stop.stepping.store(true, Ordering::SeqCst);
        }
        while self.sim.time_s < end - self.tolerance() {
            let t_next = self.snapshot_time(self.progress.next_snapshot);
            // An --until off the cadence shortens the last step (so only an --until on a
            // snapshot time leaves a run that continues bit for bit).
            let room = t_next.min(end) - self.sim.time_s;
            let dt = match self.scene.run.time_steps {
                TimeSteps::Global => {
                    let dt = self.sim.time_step().min(room);
                    self.sim.step(dt).map(|()| dt)
                }
                TimeSteps::Block => self.sim.step_block_within(self.scene.run.max_rungs, room),
            }
            .map_err(|e| self.stopped(e))?;
            if dt.is_nan() || dt <= 0.0 {
                return Err(self.stopped(format!(
                    "a step from t = {} s towards {} s did not advance the time (Δt = {dt:e} s)",
                    self.sim.time_s, t_next
                )));
            }
            self.progress.steps += 1;
            self.log_step(self.progress.steps, dt)?;
            if self.sim.time_s >= t_next - self.tolerance() {
                self.write_snapshot()
                    .and_then(|()| self.write_checkpoint())
                    .map_err(|e| self.stopped(e))?;
                let written = self
                    .summary
                    .snapshots
                    .last()
                    .map(|p| p.display().to_string());
                self.report_progress(&written.unwrap_or_default());
            } else if self.checkpoint_due() {
                self.write_checkpoint().map_err(|e| self.stopped(e))?;
                self.report_progress("checkpoint");
            }
            let taken = (self.progress.steps - first_step) as f64;
            bar.set_position(self.sim.time_s as u64);
            bar.set_message(format!(
                "step {} (Δt {:.2e} s), {:.2} steps/s",
                self.progress.steps,
                dt,
                taken / wall.elapsed().as_secs_f64()
            ));
            let asked = self.opts.stop.as_ref().is_some_and(|s| s.asked());
            // Every rank stops after the same step (a signal reaches each at its own time; a
            // rank that went on alone would wait in its next sum for ever).
            if self.sim.state.ranks.any(asked) {
                self.summary.interrupted = true;
                break;
            }
        }
        if self.checkpoint_time_s != Some(self.sim.time_s) {
            self.write_checkpoint().map_err(|e| self.stopped(e))?;
        }
        Ok(())
    }

    /// The wall-clock interval since the last checkpoint (whose run time `progress` holds)
    /// has passed (on any rank: every rank decides alike, as for a stop).
    fn checkpoint_due(&self) -> bool {
        let due = self
            .opts
            .checkpoint_wall_s
            .is_some_and(|s| self.invoked.run_wall_s() - self.progress.wall_s >= s);
        self.sim.state.ranks.any(due)
    }

    /// A run error (a bad particle state, or a snapshot or checkpoint that could not be
    /// written), with what was kept: both are written atomically, so the last complete ones
    /// survive a failed write.
    fn stopped(&self, e: impl std::fmt::Display) -> anyhow::Error {
        let kept = self.summary.snapshots.last().map_or_else(
            || "the snapshots written before".to_string(),
            |p| p.display().to_string(),
        );
        let checkpoint = self.checkpoint_time_s.map_or_else(
            || "no checkpoint was written".to_string(),
            |t| {
                format!(
                    "{} holds the last checkpoint (t = {t:.6e} s)",
                    self.dir.checkpoint().display()
                )
            },
        );
        anyhow::anyhow!(
            "run stopped at t = {:.6e} s after {} steps: {e:#}; the last good snapshot is {kept}, and {checkpoint}",
            self.sim.time_s,
            self.progress.steps,
        )
    }

    /// Where the run stands, as one line on standard error after `written` (a snapshot or
    /// checkpoint), where the progress bar cannot be drawn: standard error not a terminal,
    /// as under nohup or a batch system, where the bar shows nothing.
    fn report_progress(&self, written: &str) {
        if self.opts.progress && self.writes() && !std::io::stderr().is_terminal() {
            eprintln!(
                "t = {:.6e} s after {} steps, {:.0} s of the run's wall: wrote {written}",
                self.sim.time_s,
                self.progress.steps,
                self.invoked.run_wall_s()
            );
        }
    }

    fn progress_bar(&self, end: f64) -> indicatif::ProgressBar {
        if !(self.opts.progress && self.writes()) {
            return indicatif::ProgressBar::hidden();
        }
        let bar = indicatif::ProgressBar::new(end.ceil() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} s simulated, {elapsed} wall, ETA {eta} | {msg}",
            )
            .expect("a valid template"),
        );
        bar.set_position(self.sim.time_s as u64);
        bar
    }

    /// The log row of step `step`, and its conserved quantities to rerun.
    fn log_step(&mut self, step: u64, dt: f64) -> anyhow::Result<()> {
        let c = self.log.row(&self.sim, step, dt)?;
        if let Some(r) = &self.recorder {
            r.log_conserved(step as i64, self.sim.time_s, c)?;
        }
        Ok(())
    }

    fn write_snapshot(&mut self) -> anyhow::Result<()> {
        let path = self.dir.snapshot(self.progress.next_snapshot);
        if self.writes() {
            self.write_snapshot_file(&path)?;
        }
        self.summary.snapshots.push(path);
        self.progress.next_snapshot += 1;
        Ok(())
    }

    fn write_snapshot_file(&mut self, path: &Path) -> anyhow::Result<()> {
        let run = &self.scene.run;
        let mut particles = self.sim.state.particles.clone();
        let wants = |f: OutputField| run.output_fields.contains(&f);
        if !wants(OutputField::Potential) {
            particles.potentials_j_kg = None;
        }
        if !wants(OutputField::IsentropeLabel) {
            particles.isentrope_labels_j_kg = None;
        }
        particles.temperatures_k =
            wants(OutputField::Temperature).then(|| self.sim.state.temperatures());
        let mut snap = Snapshot::new(self.sim.time_s, particles, &self.table);
        snap.scene_toml = Some(self.scene_toml.clone());
        snap.profile = self.profile.clone();
        snap.write(
            path,
            &WriteOptions {
                compression_level: run.compression_level,
            },
        )?;
        if let Some(r) = &self.recorder {
            r.log_particles(
                self.progress.next_snapshot as i64,
                self.sim.time_s,
                &snap.particles,
                Colouring::Density,
            )?;
        }
        Ok(())
    }

    fn write_checkpoint(&mut self) -> anyhow::Result<()> {
        (self.progress.wall_s, self.progress.cpu_s) = self.invoked.run_times_s();
        if self.writes() {
            self.log.flush()?;
            checkpoint::write(
                &self.dir.checkpoint(),
                &self.sim,
                &self.table,
                &self.scene_toml,
                self.profile.as_ref(),
                self.progress,
            )?;
        }
        self.checkpoint_time_s = Some(self.sim.time_s);
        Ok(())
    }
}

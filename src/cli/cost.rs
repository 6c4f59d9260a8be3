//! `gi cost`: what accuracy costs in time. One scene, run once per setting of the knobs
//! asked, each run timed (wall, CPU, peak memory, steps) and its errors measured against a
//! reference setting; results as a Markdown table, JSON and log–log PNGs of error against
//! wall time. Every setting's result is kept in its own directory, so an interrupted sweep
//! resumes where it stopped.

use crate::run::{start, RunOptions};
use crate::scene::slabs::SlabCollision;
use crate::scene::{EnergyKind, LoadedScene, Scene, TimeSteps};
use crate::sph::surface::SurfaceEstimator;
use anyhow::{bail, Context};
use gi_analysis::bound::{self, BoundOptions};
use gi_analysis::disc::{self, DiscDefinition};
use gi_analysis::plot::series::{draw_points, Series};
use gi_analysis::runlog::RunLog;
use gi_analysis::snapshot::Snapshot;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Sweep a scene's accuracy knobs and measure what each setting costs.
///
/// Knobs (--vary KNOB=V1,V2,...; several --vary give every combination): particles (a
/// factor on every planet body's particle number), opening_angle, neighbours, kernel,
/// courant, accel_eta, energy (classic|isph), surface_correction (true|false),
/// surface_estimator (linear|paper), time_steps
/// (block|global), threads (of the run's thread pool). Each setting runs to --until (s) in
/// DIR/<setting>/; measured: wall time (s, split into set-up and steps), CPU time (s), peak
/// resident memory (MB), steps, wall time per step and per simulated hour; errors: energy
/// drift and angular-momentum drift over the run, the tree-gravity force error against
/// direct summation (over at most 5000 sampled particles) and the interior density error of a single planet against
/// its profile at the end, for colliding slabs the largest relative error of the shocked
/// state and the shock speed against the Rankine–Hugoniot jump, and, against the reference
/// setting, the relative differences of the bound (remnant) mass and the disc mass at the
/// end. Where settings differ only in particles (or only in threads), the report fits how
/// the cost per step grows with N (the exponent of N) and gives the parallel efficiency.
#[derive(Debug, clap::Args)]
pub struct CostArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// KNOB=V1,V2,... (repeatable).
    #[arg(long = "vary", value_name = "KNOB=V1,V2", required = true)]
    vary: Vec<String>,
    /// The setting the others are compared with, KNOB=V[,KNOB=V...]; default the scene's own.
    #[arg(long, value_name = "KNOB=V")]
    reference: Option<String>,
    /// Simulated time (s) each run is cut to.
    #[arg(long, value_name = "S")]
    until: f64,
    /// Output directory (one sub-directory per setting, report.md, cost.json, PNGs).
    #[arg(long, value_name = "DIR", default_value = "out/cost")]
    out: PathBuf,
    /// Print the raw numbers as JSON.
    #[arg(long)]
    json: bool,
}

/// One knob setting: (knob, value) pairs.
type Setting = Vec<(String, String)>;

/// What one run cost and how accurate it was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    pub setting: String,
    pub particles: usize,
    /// Threads of the run's pool.
    #[serde(default)]
    pub threads: usize,
    /// Simulated time reached (s).
    #[serde(default)]
    pub simulated_s: f64,
    /// Wall time (s) in all, and of the set-up before the first step (bodies, tables,
    /// initial forces).
    pub wall_s: f64,
    #[serde(default)]
    pub setup_wall_s: f64,
    pub cpu_s: f64,
    pub peak_memory_mb: f64,
    pub steps: u64,
    pub energy_drift: f64,
    pub angular_momentum_drift: f64,
    /// Bound (remnant) and disc mass at the end (kg); `None` without self-gravity.
    pub remnant_mass_kg: Option<f64>,
    pub disc_mass_kg: Option<f64>,
    /// RMS relative tree-gravity force error against direct summation at the end, over at
    /// most FORCE_ERROR_SAMPLES particles (None without tree gravity).
    #[serde(default)]
    pub gravity_force_error: Option<f64>,
    /// RMS of ρ_SPH/ρ_model − 1 in the interior at the end (a single planet with its
    /// profile: how far an equilibrium planet has moved from its model).
    #[serde(default)]
    pub density_error: Option<f64>,
    /// Largest relative error of the shocked density, pressure, energy and front speed
    /// against the Rankine–Hugoniot jump (colliding slabs only).
    #[serde(default)]
    pub rankine_hugoniot_error: Option<f64>,
    /// Relative differences against the reference (filled in after the sweep).
    #[serde(default)]
    pub remnant_mass_error: Option<f64>,
    #[serde(default)]
    pub disc_mass_error: Option<f64>,
}

/// Most particles whose tree force is compared with direct summation (each costs O(N)).
const FORCE_ERROR_SAMPLES: usize = 5_000;

const KNOBS: [&str; 11] = [
    "particles",
    "opening_angle",
    "neighbours",
    "kernel",
    "courant",
    "accel_eta",
    "energy",
    "surface_correction",
    "surface_estimator",
    "time_steps",
    "threads",
];

fn parse_vary(s: &str) -> anyhow::Result<(String, Vec<String>)> {
    let (knob, values) = s
        .split_once('=')
        .with_context(|| format!("--vary '{s}': expected KNOB=V1,V2,..."))?;
    if !KNOBS.contains(&knob) {
        bail!(
            "--vary '{s}': unknown knob '{knob}' (knobs: {})",
            KNOBS.join(", ")
        );
    }
    let values: Vec<String> = values.split(',').map(str::to_string).collect();
    if values.iter().any(|v| v.is_empty()) {
        bail!("--vary '{s}': empty value");
    }
    Ok((knob.to_string(), values))
}

/// Every combination of the knobs' values.
fn combinations(knobs: &[(String, Vec<String>)]) -> Vec<Setting> {
    knobs.iter().fold(vec![Vec::new()], |acc, (knob, values)| {
        acc.iter()
            .flat_map(|s| {
                values.iter().map(move |v| {
                    let mut s = s.clone();
                    s.push((knob.clone(), v.clone()));
                    s
                })
            })
            .collect()
    })
}

fn name_of(setting: &Setting) -> String {
    setting
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The scene with `setting` applied.
fn apply(scene: &Scene, setting: &Setting) -> anyhow::Result<Scene> {
    let mut s = scene.clone();
    let bad = |k: &str, v: &str| anyhow::anyhow!("knob {k}: '{v}' is not a valid value");
    for (k, v) in setting {
        let num = || v.parse::<f64>().map_err(|_| bad(k, v));
        let ph = &mut s.physics;
        match k.as_str() {
            "particles" => {
                let f = num()?;
                for b in &mut s.bodies {
                    if let Some(n) = b.particles.as_mut() {
                        *n = ((*n as f64) * f).round().max(10.0) as usize;
                    }
                }
            }
            "opening_angle" => ph.opening_angle = num()?,
            "neighbours" => ph.neighbours = v.parse().map_err(|_| bad(k, v))?,
            "kernel" => {
                ph.kernel = toml::Value::String(v.clone())
                    .try_into()
                    .map_err(|_| bad(k, v))?
            }
            "courant" => ph.courant = num()?,
            "accel_eta" => ph.accel_eta = num()?,
            "energy" => {
                ph.energy = match v.as_str() {
                    "classic" => EnergyKind::Classic,
                    "isph" => EnergyKind::Isph,
                    _ => return Err(bad(k, v)),
                }
            }
            "surface_correction" => ph.surface_correction = v.parse().map_err(|_| bad(k, v))?,
            "surface_estimator" => {
                ph.surface_estimator = toml::Value::String(v.clone())
                    .try_into()
                    .map_err(|_| bad(k, v))?
            }
            "time_steps" => {
                s.run.time_steps = match v.as_str() {
                    "block" => TimeSteps::Block,
                    "global" => TimeSteps::Global,
                    _ => return Err(bad(k, v)),
                }
            }
            // The run's thread pool, not the scene: applied in measure_run.
            "threads" => {}
            _ => unreachable!("knobs are checked when parsed"),
        }
    }
    Ok(s)
}

/// The threads a setting asks for (None: rayon's default pool).
fn threads_of(setting: &Setting) -> anyhow::Result<Option<usize>> {
    setting
        .iter()
        .find(|(k, _)| k == "threads")
        .map(|(_, v)| match v.parse::<usize>() {
            Ok(n) if n > 0 => Ok(n),
            _ => bail!("knob threads: '{v}' is not a thread count ≥ 1"),
        })
        .transpose()
}

/// (user + system) CPU seconds of this process so far.
fn cpu_seconds() -> f64 {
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

/// Peak resident memory (MB) since the last reset.
fn peak_memory_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// The largest error against the Rankine–Hugoniot jump of a slab collision, over the run's
/// snapshots (fronts' speed through all, shocked state of the last); `None` for other
/// scenes or before a shocked band has formed.
fn rankine_hugoniot_error(
    loaded: &LoadedScene,
    snapshots: &[PathBuf],
) -> anyhow::Result<Option<f64>> {
    let Some(slabs) = SlabCollision::of(&loaded.scene) else {
        return Ok(None);
    };
    let snaps = snapshots
        .iter()
        .map(|p| Snapshot::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let jump = slabs.jump(&snaps[0].materials)?;
    let states: Vec<_> = snaps.iter().map(|s| (s.time_s, &s.particles)).collect();
    Ok(slabs.compare(&jump, &states).map(|e| e.largest()))
}

fn measure_run(
    loaded: &LoadedScene,
    dir: &Path,
    name: &str,
    threads: Option<usize>,
) -> anyhow::Result<Cost> {
    let result = dir.join("cost.json");
    if let Ok(text) = std::fs::read_to_string(&result) {
        if let Ok(c) = serde_json::from_str::<Cost>(&text) {
            eprintln!("{name}: done before, kept");
            return Ok(c);
        }
    }
    // Reset the high-water mark so each run's peak is its own.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("building the thread pool")?;
    let (wall, cpu0) = (Instant::now(), cpu_seconds());
    let summary = pool
        .install(|| {
            start(
                loaded,
                &RunOptions {
                    out_dir: dir.to_path_buf(),
                    ..RunOptions::default()
                },
            )
        })
        .with_context(|| format!("setting {name}"))?;
    let (wall_s, cpu_s, peak) = (
        wall.elapsed().as_secs_f64(),
        cpu_seconds() - cpu0,
        peak_memory_mb(),
    );
    let log = RunLog::read(&dir.join("log.csv"))?;
    let last = summary
        .snapshots
        .last()
        .context("the run wrote no snapshot")?;
    let snap = Snapshot::read(last)?;
    // The change of L_z relative to |L_z(0)|, or, for a body without spin (L = 0), to
    // Σ m |x||v| at the end: the angular momentum the motions could carry.
    let l = &log.angular_momentum_z_kg_m2_s;
    let n = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let budget: f64 = (0..snap.particles.len())
        .map(|i| {
            let (x, v) = (
                snap.particles.positions_m[i],
                snap.particles.velocities_m_s[i],
            );
            snap.particles.masses_kg[i] * n(x) * n(v)
        })
        .sum();
    // Without spin and without motion at the end L_z is exactly zero throughout.
    let l_drift = match (l.first(), l.last()) {
        (Some(&a), Some(&b)) if a.abs().max(budget) > 0.0 => (b - a) / a.abs().max(budget),
        _ => 0.0,
    };
    let physics = loaded.scene.physics();
    // Bound and disc masses mean something only under self-gravity (not for slabs).
    let (remnant_mass_kg, disc_mass_kg) = match physics.gravity {
        Some(_) => {
            let b = bound::analyse(&snap.particles, &BoundOptions::default());
            let d = disc::analyse(
                &snap.particles,
                &b,
                &snap.materials,
                DiscDefinition::Density,
                1,
            );
            (Some(b.remnant_mass_kg), Some(d.disc_mass_kg))
        }
        None => (None, None),
    };
    let p = &snap.particles;
    let gravity_force_error = match physics.gravity {
        Some(crate::integrate::Gravity::Tree { theta }) => {
            let soft: Vec<f64> = p
                .smoothing_lengths_m
                .iter()
                .map(|&h| physics.softening.length(h))
                .collect();
            Some(crate::gravity::tree_force_error(
                &p.positions_m,
                &p.masses_kg,
                &soft,
                theta,
                FORCE_ERROR_SAMPLES,
            ))
        }
        _ => None,
    };
    let density_error = snap
        .profile
        .as_ref()
        .and_then(|_| crate::ic::quality::measure(&snap, physics.kernel, physics.neighbours).ok())
        .map(|q| {
            let used = match (physics.surface_correction, physics.surface_estimator) {
                (false, _) => q.plain,
                (true, SurfaceEstimator::Paper) => q.paper_corrected,
                (true, SurfaceEstimator::Linear) => q.linear_corrected,
            };
            used.interior.rms
        });
    let cost = Cost {
        setting: name.to_string(),
        particles: snap.particles.len(),
        threads: pool.current_num_threads(),
        simulated_s: summary.time_s,
        wall_s,
        setup_wall_s: wall_s - summary.wall_s,
        cpu_s,
        peak_memory_mb: peak,
        steps: summary.steps,
        energy_drift: log.energy_drift().last().copied().unwrap_or(0.0),
        angular_momentum_drift: l_drift,
        remnant_mass_kg,
        disc_mass_kg,
        gravity_force_error,
        density_error,
        rankine_hugoniot_error: rankine_hugoniot_error(loaded, &summary.snapshots)?,
        remnant_mass_error: None,
        disc_mass_error: None,
    };
    std::fs::write(&result, serde_json::to_string_pretty(&cost)?)
        .with_context(|| format!("writing {}", result.display()))?;
    Ok(cost)
}

fn optional(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{x:.2e}"))
}

impl Cost {
    /// Wall time of the steps (s).
    fn stepping_wall_s(&self) -> f64 {
        self.wall_s - self.setup_wall_s
    }

    /// Wall time per step (s).
    fn wall_per_step_s(&self) -> f64 {
        self.stepping_wall_s() / self.steps.max(1) as f64
    }

    /// Wall time of the steps per simulated hour (s).
    fn wall_per_simulated_hour_s(&self) -> f64 {
        self.stepping_wall_s() / self.simulated_s * 3600.0
    }
}

/// What a setting is, besides its knobs: the reference, and/or the scene's own setting.
fn marks(setting: &str, reference: &str, as_scene: &[String]) -> &'static str {
    match (setting == reference, as_scene.iter().any(|s| s == setting)) {
        (true, true) => " (reference; the scene's own)",
        (true, false) => " (reference)",
        (false, true) => " (the scene's own)",
        (false, false) => "",
    }
}

fn markdown(costs: &[Cost], reference: &str, as_scene: &[String]) -> String {
    let mut s = format!(
        "# What accuracy costs\n\nReference setting: `{reference}`; \"the scene's own\" marks the setting that changes nothing in the scene (its defaults). Wall time is split into set-up (bodies, tables, initial forces) and steps; per step and per simulated hour count the steps only. Errors: energy drift and angular-momentum drift over the run (L_z change relative to |L_z(0)|, or for a body without spin to Σ m|x||v| at the end); tree-gravity force error (RMS relative, against direct summation over at most 5000 evenly sampled particles) and the interior density error of a single planet against its profile at the end; for colliding slabs the largest relative error of the shocked ρ, P, u and the front speed against the Rankine–Hugoniot jump; remnant and disc mass relative to the reference's (relative to its remnant mass).\n\n| setting | N | threads | wall (s) | set-up (s) | CPU (s) | peak memory (MB) | steps | wall/step (s) | wall/simulated h (s) | energy drift | L drift | force error | density error | RH error | remnant mass error | disc mass error |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for c in costs {
        s.push_str(&format!(
            "| `{}`{} | {} | {} | {:.2} | {:.2} | {:.2} | {:.0} | {} | {:.3e} | {:.3e} | {:.2e} | {:.2e} | {} | {} | {} | {} | {} |\n",
            c.setting,
            marks(&c.setting, reference, as_scene),
            c.particles,
            c.threads,
            c.wall_s,
            c.setup_wall_s,
            c.cpu_s,
            c.peak_memory_mb,
            c.steps,
            c.wall_per_step_s(),
            c.wall_per_simulated_hour_s(),
            c.energy_drift,
            c.angular_momentum_drift,
            optional(c.gravity_force_error),
            optional(c.density_error),
            optional(c.rankine_hugoniot_error),
            optional(c.remnant_mass_error),
            optional(c.disc_mass_error)
        ));
    }
    s.push_str(&scaling(costs));
    s
}

/// The settings grouped by every knob but `knob`: the groups in which only `knob` varies.
fn groups_varying<'a>(costs: &'a [Cost], knob: &str) -> Vec<(String, Vec<&'a Cost>)> {
    let mut groups: Vec<(String, Vec<&Cost>)> = Vec::new();
    for c in costs {
        let rest: Vec<&str> = c
            .setting
            .split(',')
            .filter(|kv| !kv.starts_with(&format!("{knob}=")))
            .collect();
        let key = if rest.is_empty() {
            "the scene".to_string()
        } else {
            format!("`{}`", rest.join(","))
        };
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(c),
            None => groups.push((key, vec![c])),
        }
    }
    groups.retain(|(_, g)| g.len() > 1);
    groups
}

/// The exponent k of y ∝ x^k: the least-squares slope in log–log.
fn power_law_exponent(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let (xm, ym) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    logs.iter().map(|p| (p.0 - xm) * (p.1 - ym)).sum::<f64>()
        / logs.iter().map(|p| (p.0 - xm).powi(2)).sum::<f64>()
}

/// The report's scaling section: how the cost per step and per simulated hour grow with N
/// where only N varies (N log N has a local exponent of 1 + 1/ln N ≈ 1.1), and the parallel
/// efficiency t(1 thread)/(n t(n threads)) where only the threads vary.
fn scaling(costs: &[Cost]) -> String {
    let mut s = String::new();
    let by_n = groups_varying(costs, "particles");
    if !by_n.is_empty() {
        s.push_str("\n## Scaling with N\n\nExponent k of cost ∝ N^k (least squares in log–log; N log N gives k ≈ 1.1 over 1e4–1e6, N² gives 2). Per simulated hour also counts the steps, which grow as N^(1/3) when Δt follows the smoothing length.\n\n| other knobs | N | k per step | k per simulated hour |\n|---|---|---|---|\n");
        for (key, g) in &by_n {
            let per = |f: fn(&Cost) -> f64| {
                power_law_exponent(
                    &g.iter()
                        .map(|c| (c.particles as f64, f(c)))
                        .collect::<Vec<_>>(),
                )
            };
            let (lo, hi) = g.iter().fold((usize::MAX, 0), |(lo, hi), c| {
                (lo.min(c.particles), hi.max(c.particles))
            });
            s.push_str(&format!(
                "| {key} | {lo}–{hi} | {:.3} | {:.3} |\n",
                per(Cost::wall_per_step_s),
                per(Cost::wall_per_simulated_hour_s)
            ));
        }
    }
    let by_threads = groups_varying(costs, "threads");
    if !by_threads.is_empty() {
        s.push_str("\n## Scaling with threads\n\nSpeed-up of the steps against the fewest threads, and parallel efficiency (speed-up per thread added).\n\n| other knobs | threads | wall/step (s) | speed-up | efficiency |\n|---|---|---|---|---|\n");
        for (key, g) in &by_threads {
            let base = g
                .iter()
                .min_by_key(|c| c.threads)
                .expect("a group has members");
            for c in g {
                let speed_up = base.wall_per_step_s() / c.wall_per_step_s();
                s.push_str(&format!(
                    "| {key} | {} | {:.3e} | {speed_up:.2} | {:.2} |\n",
                    c.threads,
                    c.wall_per_step_s(),
                    speed_up * base.threads as f64 / c.threads as f64
                ));
            }
        }
    }
    s
}

pub fn run(args: CostArgs) -> anyhow::Result<()> {
    if !(args.until.is_finite() && args.until > 0.0) {
        bail!("--until must be a simulated time > 0 s, got {}", args.until);
    }
    let loaded = LoadedScene::from_file(&args.scene)?;
    let knobs = args
        .vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut settings = combinations(&knobs);
    let reference: Setting = match &args.reference {
        Some(r) => r
            .split(',')
            .map(|kv| {
                let (k, v) = kv
                    .split_once('=')
                    .with_context(|| format!("--reference '{r}': expected KNOB=V[,KNOB=V]"))?;
                if !KNOBS.contains(&k) {
                    bail!("--reference '{r}': unknown knob '{k}'");
                }
                Ok((k.to_string(), v.to_string()))
            })
            .collect::<anyhow::Result<_>>()?,
        None => Vec::new(),
    };
    if !settings.contains(&reference) {
        settings.push(reference.clone());
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut costs = Vec::new();
    // The settings that change nothing: the scene's own (its defaults), marked in the report.
    let mut as_scene = Vec::new();
    let all_threads = rayon::current_num_threads();
    for setting in &settings {
        let name = if setting.is_empty() {
            "scene".to_string()
        } else {
            name_of(setting)
        };
        let mut scene = apply(&loaded.scene, setting)?;
        if scene == loaded.scene && threads_of(setting)?.is_none_or(|n| n == all_threads) {
            as_scene.push(name.clone());
        }
        // Cut the scene itself, so that its last snapshot (the state measured) is at the cut.
        scene.run.end_time_s = scene.run.end_time_s.min(args.until);
        let text = toml::to_string_pretty(&scene)?;
        let variant = LoadedScene::from_str(
            &text,
            &format!("{} [{name}]", loaded.source),
            loaded.base_dir.clone(),
        )?;
        let dir = args.out.join(name.replace(['=', ','], "_"));
        costs.push(measure_run(&variant, &dir, &name, threads_of(setting)?)?);
    }
    let ref_name = if reference.is_empty() {
        "scene".to_string()
    } else {
        name_of(&reference)
    };
    let r = costs
        .iter()
        .find(|c| c.setting == ref_name)
        .cloned()
        .expect("the reference is one of the settings");
    if let (Some(r_remnant), Some(r_disc)) = (r.remnant_mass_kg, r.disc_mass_kg) {
        let total = r_remnant.max(1.0);
        for c in &mut costs {
            c.remnant_mass_error = c.remnant_mass_kg.map(|m| (m - r_remnant) / total);
            c.disc_mass_error = c.disc_mass_kg.map(|m| (m - r_disc) / total);
        }
    }
    let md = markdown(&costs, &ref_name, &as_scene);
    std::fs::write(args.out.join("report.md"), &md)?;
    std::fs::write(
        args.out.join("cost.json"),
        serde_json::to_string_pretty(&costs)?,
    )?;
    for (metric, get) in [
        (
            "energy_drift",
            (|c: &Cost| c.energy_drift.abs()) as fn(&Cost) -> f64,
        ),
        ("angular_momentum_drift", |c: &Cost| {
            c.angular_momentum_drift.abs()
        }),
        ("gravity_force_error", |c: &Cost| {
            c.gravity_force_error.unwrap_or(0.0)
        }),
        ("density_error", |c: &Cost| c.density_error.unwrap_or(0.0)),
        ("rankine_hugoniot_error", |c: &Cost| {
            c.rankine_hugoniot_error.unwrap_or(0.0)
        }),
    ] {
        // A metric the scene has no value for gets no figure.
        if costs.iter().all(|c| get(c) == 0.0) {
            continue;
        }
        let series: Vec<Series> = costs
            .iter()
            .map(|c| Series {
                label: format!("{}{}", c.setting, marks(&c.setting, &ref_name, &as_scene)),
                points: vec![(c.wall_s, get(c))],
            })
            .collect();
        let png = args.out.join(format!("{metric}_vs_wall.png"));
        if let Err(e) = draw_points(
            &png,
            &format!("{metric} against wall time"),
            "wall time (s)",
            metric,
            &series,
        ) {
            eprintln!("warning: {e}");
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&costs)?);
    } else {
        print!("{md}");
    }
    Ok(())
}

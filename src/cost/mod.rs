//! What accuracy costs in time: one scene run once per setting of the knobs asked, each run
//! timed (wall, CPU, peak memory, steps) and its errors measured against a reference
//! setting; results as a Markdown table, JSON and log–log PNGs of error against wall time.
//! Every setting's result is kept in its own directory, so an interrupted sweep resumes
//! where it stopped.
//!
//! A knob is any key of the scene by its TOML path (`physics.opening_angle`,
//! `run.time_steps`; a bare key names the one `[run]` or `[physics]` key of that name), so a
//! new physics setting is a knob without code here. Two knobs are not scene keys:
//! `particles`, a factor on every planet body's particle number, and `threads`, the run's
//! thread pool.

mod measure;
mod report;

use crate::scene::{keys, LoadedScene, Scene};
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub use measure::FORCE_ERROR_SAMPLES;
pub use report::markdown;

/// A sweep: the scene, the knobs and their values, the reference, the cut.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub scene: LoadedScene,
    /// Each knob (as typed: see [`knob`]) with its values; every combination is run.
    pub knobs: Vec<(String, Vec<String>)>,
    /// The setting the others are compared with (empty: the scene's own).
    pub reference: Setting,
    /// Simulated time (s) each run is cut to.
    pub until_s: f64,
    /// One sub-directory per setting, `report.md`, `cost.json` and the PNGs.
    pub out_dir: PathBuf,
}

/// What a knob changes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Knob {
    /// A factor on every planet body's particle number.
    Particles,
    /// Threads of the run's pool.
    Threads,
    /// A scene key by its TOML path, e.g. `["physics", "opening_angle"]`.
    Key(Vec<String>),
}

/// One setting: (knob as typed, value) pairs.
pub type Setting = Vec<(String, String)>;

/// The sweep's results, in the order run, and its report.
#[derive(Debug, Clone)]
pub struct SweepResult {
    pub costs: Vec<Cost>,
    /// The report's Markdown (also written to `report.md`).
    pub report: String,
}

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
    /// most [`FORCE_ERROR_SAMPLES`] particles (None without tree gravity).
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

/// The knob `name` of `scene`: `particles`, `threads`, a dotted TOML path, or a bare key
/// found in exactly one of the scene's `[run]` and `[physics]` tables.
pub fn knob(scene: &Scene, name: &str) -> anyhow::Result<Knob> {
    match name {
        "particles" => return Ok(Knob::Particles),
        "threads" => return Ok(Knob::Threads),
        _ => {}
    }
    Ok(Knob::Key(keys::key_path(scene, name).with_context(
        || format!("unknown knob '{name}' (knobs: particles, threads, or a scene key)"),
    )?))
}

/// Parses `KNOB=V1,V2,...` against `scene`.
pub fn parse_vary(scene: &Scene, s: &str) -> anyhow::Result<(String, Vec<String>)> {
    let (name, values) = s
        .split_once('=')
        .with_context(|| format!("--vary '{s}': expected KNOB=V1,V2,..."))?;
    knob(scene, name).with_context(|| format!("--vary '{s}'"))?;
    let values: Vec<String> = values.split(',').map(str::to_string).collect();
    if values.iter().any(|v| v.is_empty()) {
        bail!("--vary '{s}': empty value");
    }
    Ok((name.to_string(), values))
}

/// Parses `KNOB=V[,KNOB=V...]` against `scene`.
pub fn parse_reference(scene: &Scene, r: &str) -> anyhow::Result<Setting> {
    r.split(',')
        .map(|kv| {
            let (k, v) = kv
                .split_once('=')
                .with_context(|| format!("--reference '{r}': expected KNOB=V[,KNOB=V]"))?;
            knob(scene, k).with_context(|| format!("--reference '{r}'"))?;
            Ok((k.to_string(), v.to_string()))
        })
        .collect()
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

/// A setting's name in the report and its directory ("scene" for the scene's own).
fn name_of(setting: &Setting) -> String {
    if setting.is_empty() {
        return "scene".into();
    }
    setting
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The scene with `setting` applied (threads are the run's, not the scene's).
fn apply(scene: &Scene, setting: &Setting) -> anyhow::Result<Scene> {
    let mut resolved = toml::Table::try_from(scene)?;
    let mut factor = None;
    for (name, v) in setting {
        match knob(scene, name)? {
            Knob::Threads => {}
            Knob::Particles => {
                factor = Some(
                    v.parse::<f64>()
                        .ok()
                        .filter(|f| f.is_finite() && *f > 0.0)
                        .with_context(|| format!("knob particles: '{v}' is not a factor > 0"))?,
                )
            }
            Knob::Key(path) => keys::set_value(&mut resolved, &path, v)?,
        }
    }
    let mut s: Scene = resolved
        .try_into()
        .with_context(|| format!("setting {}", name_of(setting)))?;
    if let Some(f) = factor {
        for b in &mut s.bodies {
            if let Some(n) = b.particles.as_mut() {
                *n = ((*n as f64) * f).round().max(10.0) as usize;
            }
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

/// Runs every setting of the sweep (keeping those done before), compares them with the
/// reference and writes `report.md`, `cost.json` and the error-against-wall-time PNGs.
pub fn sweep(sw: &Sweep) -> anyhow::Result<SweepResult> {
    if !(sw.until_s.is_finite() && sw.until_s > 0.0) {
        bail!("--until must be a simulated time > 0 s, got {}", sw.until_s);
    }
    let mut settings = combinations(&sw.knobs);
    if !settings.contains(&sw.reference) {
        settings.push(sw.reference.clone());
    }
    std::fs::create_dir_all(&sw.out_dir)
        .with_context(|| format!("creating {}", sw.out_dir.display()))?;
    let loaded = &sw.scene;
    let mut costs = Vec::new();
    // The settings that change nothing: the scene's own (its defaults), marked in the report.
    let mut as_scene = Vec::new();
    let all_threads = rayon::current_num_threads();
    for setting in &settings {
        let name = name_of(setting);
        let mut scene = apply(&loaded.scene, setting)?;
        if scene == loaded.scene && threads_of(setting)?.is_none_or(|n| n == all_threads) {
            as_scene.push(name.clone());
        }
        // Cut the scene itself, so that its last snapshot (the state measured) is at the cut.
        scene.run.end_time_s = scene.run.end_time_s.min(sw.until_s);
        let text = toml::to_string_pretty(&scene)?;
        let variant = LoadedScene::from_str(
            &text,
            &format!("{} [{name}]", loaded.source),
            loaded.base_dir.clone(),
        )?;
        let dir = sw.out_dir.join(name.replace(['=', ','], "_"));
        costs.push(measure::measure_run(
            &variant,
            &dir,
            &name,
            threads_of(setting)?,
        )?);
    }
    let ref_name = name_of(&sw.reference);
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
    std::fs::write(sw.out_dir.join("report.md"), &md)?;
    std::fs::write(
        sw.out_dir.join("cost.json"),
        serde_json::to_string_pretty(&costs)?,
    )?;
    report::plots(&costs, &ref_name, &as_scene, &sw.out_dir);
    Ok(SweepResult { costs, report: md })
}

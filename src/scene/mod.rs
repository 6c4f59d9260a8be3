//! Scenes: what to simulate and which effects it needs, read from TOML.
//!
//! A scene has four parts: `[run]` (end time, snapshot cadence, time stepping), `[physics]`
//! (every effect, each switchable; what is off is never computed), `[[body]]` (a planet
//! built from a specification, or an initial-conditions file), and an optional `[impact]`
//! that puts two bodies on their two-body orbit. Every key is in SI and says its unit in its
//! name; an unknown key, a value of the wrong type or an impossible value is an error naming
//! the file, the line and the key. [`LoadedScene::resolved_toml`] writes the scene back with every
//! default filled in; that text is stored in every snapshot.

pub mod bodies;
pub mod impact;
pub mod keys;
pub mod slabs;

use crate::ic::{Centre, Method};
use crate::physics::Physics;
use crate::planet::Thermal;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A scene, as read (defaults filled in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A title for logs and plots.
    #[serde(default = "default_name")]
    pub name: String,
    /// TOML file of user materials (`[[material]]`), relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub materials_file: Option<PathBuf>,
    #[serde(default)]
    pub run: RunSpec,
    #[serde(default)]
    pub physics: Physics,
    #[serde(rename = "body")]
    pub bodies: Vec<BodySpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact: Option<ImpactSpec>,
}

fn default_name() -> String {
    "scene".into()
}

/// How time advances and what is written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSpec {
    /// Simulated time at which the run ends (s).
    pub end_time_s: f64,
    /// Simulated time between snapshots (s); snapshot 0 is the initial state.
    pub snapshot_interval_s: f64,
    /// "block" (hierarchical, powers of two) or "global".
    pub time_steps: TimeSteps,
    /// Deepest block rung: the longest step is at most 2^max_rungs the shortest.
    pub max_rungs: u32,
    /// Optional per-particle fields written to snapshots besides the standard ones:
    /// "potential", "temperature", "isentrope_label".
    pub output_fields: Vec<OutputField>,
    /// Deflate level of snapshots (0 = uncompressed).
    pub compression_level: u8,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            end_time_s: 3600.0,
            snapshot_interval_s: 600.0,
            time_steps: TimeSteps::Block,
            max_rungs: 8,
            output_fields: vec![OutputField::Potential, OutputField::Temperature],
            compression_level: 0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeSteps {
    Block,
    Global,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputField {
    Potential,
    Temperature,
    IsentropeLabel,
}

/// One body: a planet from a specification, or particles from a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub name: String,
    /// Initial-conditions file (gi or SWIFT), relative to the scene file; replaces the
    /// planet keys below.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// A file body only: read the file's material IDs (keys) as these materials of gi's table
    /// (values), e.g. `read_ids_as = { 100 = "iron", 101 = "granite" }` runs a SWIFT file's
    /// Til_iron and Til_granite with the paper's Table A1 constants instead of SWIFT's.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub read_ids_as: BTreeMap<String, String>,
    /// Total mass in Earth masses (5.972e24 kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_earth: Option<f64>,
    /// Layers from the centre out.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<LayerEntry>,
    /// Requested particle number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<usize>,
    #[serde(default = "default_surface_pressure")]
    pub surface_pressure_pa: f64,
    #[serde(default = "default_surface_temperature")]
    pub surface_temperature_k: f64,
    #[serde(default = "default_method")]
    pub method: Method,
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// BALLIC planets only: how the centre inside the finer shells is filled (`gi planet
    /// --centre`; `src/ic/centre.rs`); absent = shells.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<Centre>,
    /// BALLIC planets only: move the shells until the engine's net radial force on each
    /// vanishes (`gi planet --balance-forces`; up to 30 force evaluations).
    #[serde(default)]
    pub balance_forces: bool,
    /// Move every particle until its SPH density matches the model's (`gi planet
    /// --match-density`; up to 40 density evaluations); not with `balance_forces`.
    #[serde(default)]
    pub match_density: bool,
    /// Relax the placed particles for this long (s) under the scene's physics, damped, with
    /// the profile's state held (`gi planet --relax-s`; `src/ic/relax.rs`); absent = not
    /// relaxed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax_s: Option<f64>,
    /// Settle every particle on the scene's forces for this many force evaluations (`gi
    /// planet --settle-iterations`; `src/ic/settle.rs`), after balancing or matching and
    /// before relaxing; absent = not settled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_iterations: Option<usize>,
    /// A body of uniform density and energy on a cubic lattice (test problems: slabs,
    /// uniform spheres), of the material `material`; replaces the planet keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice: Option<LatticeSpec>,
    /// Material of a lattice body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// Centre-of-mass position (m) when there is no `[impact]`.
    #[serde(default)]
    pub position_m: [f64; 3],
    /// Centre-of-mass velocity (m/s) when there is no `[impact]`.
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
}

impl BodySpec {
    /// `read_ids_as` with its keys read as material IDs.
    pub fn id_remap(&self) -> Result<Vec<(i32, &str)>, String> {
        self.read_ids_as
            .iter()
            .map(|(id, name)| {
                id.trim()
                    .parse::<i32>()
                    .map(|id| (id, name.as_str()))
                    .map_err(|_| format!("'{id}' is not a material ID (an integer)"))
            })
            .collect()
    }
}

fn default_surface_pressure() -> f64 {
    1e5
}
fn default_surface_temperature() -> f64 {
    2000.0
}
fn default_method() -> Method {
    Method::Ballic
}
fn default_seed() -> u64 {
    1
}

/// A uniform body on a cubic lattice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeSpec {
    /// "sphere" (with radius_m) or "box" (with size_m).
    pub shape: LatticeShape,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Edge lengths of a box (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_m: Option<[f64; 3]>,
    /// Lattice spacing (m).
    pub spacing_m: f64,
    pub density_kg_m3: f64,
    /// Specific internal energy (J/kg).
    pub energy_j_kg: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatticeShape {
    Sphere,
    Box,
}

/// Most particles a lattice body may have.
const MAX_LATTICE_PARTICLES: f64 = 1e8;

/// One layer of a planet body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerEntry {
    pub material: String,
    pub mass_fraction: f64,
    #[serde(default = "default_thermal")]
    pub thermal: Thermal,
}

fn default_thermal() -> Thermal {
    Thermal::Isentropic
}

/// A two-body impact between two of the bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpactSpec {
    /// Name of the target body.
    pub target: String,
    /// Name of the impactor body.
    pub impactor: String,
    /// b = sin(impact angle).
    pub impact_parameter: f64,
    /// Relative speed at contact (m/s).
    pub contact_speed_m_s: f64,
    /// Start this long before contact (s) ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_before_contact_s: Option<f64>,
    /// ... or at this centre-to-centre separation (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_separation_m: Option<f64>,
}

/// A scene that cannot be used, with where it went wrong.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}, line {line}: key `{key}`: {message}")]
    Value {
        path: String,
        line: usize,
        key: String,
        message: String,
    },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
    #[error("{0}")]
    Io(String),
}

/// A parsed scene with where it came from (for relative paths and error lines).
#[derive(Debug, Clone)]
pub struct LoadedScene {
    pub scene: Scene,
    /// The file it was read from (`<built-in>` for the built-in one).
    pub source: String,
    /// Directory relative paths are taken from.
    pub base_dir: PathBuf,
    text: String,
}

impl LoadedScene {
    /// Reads and checks a scene file.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::Io(format!("{}: {e}", path.display())))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_str(&text, &path.display().to_string(), base)
    }

    /// Parses and checks scene text; `source` names it in errors.
    pub fn from_str(text: &str, source: &str, base_dir: PathBuf) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: source.into(),
            message: e.to_string(),
        })?;
        let loaded = LoadedScene {
            scene,
            source: source.into(),
            base_dir,
            text: text.into(),
        };
        loaded.check()?;
        Ok(loaded)
    }

    /// The scene with the `[run]` and `[physics]` values `changes` (key by TOML path or
    /// bare name, [`keys::key_path`]; value as TOML or a bare string) set, checked as a scene
    /// file is; `source` names it in errors.
    pub fn with_values(
        &self,
        changes: &[(String, String)],
        source: &str,
    ) -> anyhow::Result<LoadedScene> {
        let mut resolved = toml::Table::try_from(&self.scene)?;
        for (name, value) in changes {
            let path = keys::key_path(&self.scene, name)?;
            if !matches!(path[0].as_str(), "run" | "physics") || path.len() != 2 {
                anyhow::bail!(
                    "{name}: only a [run] or [physics] value can change (the bodies are the particles already)"
                );
            }
            keys::set_value(&mut resolved, &path, value)?;
        }
        let text = toml::to_string_pretty(&resolved)?;
        Ok(LoadedScene::from_str(&text, source, self.base_dir.clone())?)
    }

    /// The scene with every default filled in, as TOML.
    pub fn resolved_toml(&self) -> String {
        toml::to_string_pretty(&self.scene).expect("a scene always serialises")
    }

    /// A path of the scene, relative to its file.
    pub fn resolve_path(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }

    /// An error at `key` of the `occurrence`-th table named `table` (0 for a single table).
    fn value_error(
        &self,
        table: &str,
        occurrence: usize,
        key: &str,
        message: String,
    ) -> SceneError {
        SceneError::Value {
            path: self.source.clone(),
            line: line_of(&self.text, table, occurrence, key),
            key: if table.is_empty() {
                key.into()
            } else {
                format!("{table}.{key}")
            },
            message,
        }
    }

    fn check(&self) -> Result<(), SceneError> {
        let s = &self.scene;
        let positive = |table: &str, occ: usize, key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.value_error(table, occ, key, format!("must be finite and > 0, got {v}")))
            }
        };
        positive("run", 0, "end_time_s", s.run.end_time_s)?;
        positive("run", 0, "snapshot_interval_s", s.run.snapshot_interval_s)?;
        if s.run.max_rungs > 30 {
            return Err(self.value_error(
                "run",
                0,
                "max_rungs",
                format!("at most 30, got {}", s.run.max_rungs),
            ));
        }
        if s.run.compression_level > 9 {
            return Err(self.value_error("run", 0, "compression_level", "0 to 9".into()));
        }
        s.physics
            .check()
            .map_err(|e| self.value_error("physics", 0, e.key, e.message))?;
        if s.bodies.is_empty() {
            return Err(SceneError::Invalid {
                path: self.source.clone(),
                message: "no [[body]]: a scene needs at least one body".into(),
            });
        }
        for (k, b) in s.bodies.iter().enumerate() {
            self.check_body(k, b)?;
        }
        // The planets' particles together, before any is built (lattice bodies have their
        // own cap, file bodies the size of their file).
        let planets: f64 = s
            .bodies
            .iter()
            .filter_map(|b| b.particles)
            .map(|n| n as f64)
            .sum();
        crate::engine::memory::check_fits(planets, "the scene's planets").map_err(|message| {
            SceneError::Invalid {
                path: self.source.clone(),
                message,
            }
        })?;
        if let Some(imp) = &s.impact {
            self.check_impact(imp)?;
        }
        Ok(())
    }

    fn check_body(&self, k: usize, b: &BodySpec) -> Result<(), SceneError> {
        if self.scene.bodies[..k].iter().any(|o| o.name == b.name) {
            return Err(self.value_error(
                "body",
                k,
                "name",
                format!("two bodies are named '{}'", b.name),
            ));
        }
        let planet_keys = b.mass_earth.is_some()
            || !b.layers.is_empty()
            || b.particles.is_some()
            || b.balance_forces
            || b.match_density
            || b.relax_s.is_some()
            || b.settle_iterations.is_some()
            || b.centre.is_some();
        if b.file.is_some() {
            if planet_keys || b.lattice.is_some() {
                return Err(self.value_error(
                    "body",
                    k,
                    "file",
                    "a body from a file takes no mass_earth, layers, particles, balance_forces, match_density, relax_s, settle_iterations, centre or lattice".into(),
                ));
            }
            return self.check_read_ids_as(k, b);
        }
        if !b.read_ids_as.is_empty() {
            return Err(self.value_error(
                "body",
                k,
                "read_ids_as",
                "read_ids_as belongs to bodies read from a file".into(),
            ));
        }
        if let Some(l) = &b.lattice {
            if planet_keys {
                return Err(self.value_error(
                    "body",
                    k,
                    "lattice",
                    "a lattice body takes no mass_earth, layers, particles, balance_forces, match_density, relax_s, settle_iterations or centre"
                        .into(),
                ));
            }
            return self.check_lattice(k, b, l);
        }
        if b.material.is_some() {
            return Err(self.value_error(
                "body",
                k,
                "material",
                "material belongs to lattice bodies; a planet's materials are in its layers".into(),
            ));
        }
        let mass = b.mass_earth.ok_or_else(|| {
            self.value_error(
                "body",
                k,
                "mass_earth",
                format!("body '{}' needs mass_earth (or a file)", b.name),
            )
        })?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(self.value_error(
                "body",
                k,
                "mass_earth",
                format!("must be > 0, got {mass}"),
            ));
        }
        if b.layers.is_empty() {
            return Err(self.value_error(
                "body",
                k,
                "layers",
                format!("body '{}' needs at least one layer", b.name),
            ));
        }
        let total: f64 = b.layers.iter().map(|l| l.mass_fraction).sum();
        if (total - 1.0).abs() > 1e-9 || b.layers.iter().any(|l| l.mass_fraction <= 0.0) {
            return Err(self.value_error(
                "body",
                k,
                "layers",
                format!("mass fractions must be > 0 and sum to 1, they sum to {total}"),
            ));
        }
        if b.balance_forces && b.method != Method::Ballic {
            return Err(self.value_error(
                "body",
                k,
                "balance_forces",
                format!(
                    "balances BALLIC shells; body '{}' uses method {:?}",
                    b.name, b.method
                ),
            ));
        }
        if b.centre == Some(Centre::Lattice) && b.method != Method::Ballic {
            return Err(self.value_error(
                "body",
                k,
                "centre",
                format!(
                    "a lattice centre replaces BALLIC's innermost shells; body '{}' uses method {:?}",
                    b.name, b.method
                ),
            ));
        }
        if b.balance_forces && b.match_density {
            return Err(self.value_error(
                "body",
                k,
                "match_density",
                "moves the particles the force balance placed; choose balance_forces or match_density".into(),
            ));
        }
        if let Some(t) = b.relax_s {
            if !(t.is_finite() && t > 0.0) {
                return Err(self.value_error(
                    "body",
                    k,
                    "relax_s",
                    format!("must be > 0 s, got {t}"),
                ));
            }
        }
        if b.settle_iterations == Some(0) {
            return Err(self.value_error(
                "body",
                k,
                "settle_iterations",
                "must be ≥ 1 (leave the key out for no settling)".into(),
            ));
        }
        match b.particles {
            Some(n) if n >= 10 => Ok(()),
            other => Err(self.value_error(
                "body",
                k,
                "particles",
                format!("body '{}' needs particles ≥ 10, got {other:?}", b.name),
            )),
        }
    }

    fn check_read_ids_as(&self, k: usize, b: &BodySpec) -> Result<(), SceneError> {
        b.id_remap()
            .map(|_| ())
            .map_err(|message| self.value_error("body", k, "read_ids_as", message))
    }

    fn check_lattice(&self, k: usize, b: &BodySpec, l: &LatticeSpec) -> Result<(), SceneError> {
        if b.material.is_none() {
            return Err(self.value_error(
                "body",
                k,
                "material",
                format!("lattice body '{}' needs a material", b.name),
            ));
        }
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.value_error("body", k, key, format!("must be finite and > 0, got {v}")))
            }
        };
        positive("spacing_m", l.spacing_m)?;
        positive("density_kg_m3", l.density_kg_m3)?;
        if !(l.energy_j_kg.is_finite() && l.energy_j_kg >= 0.0) {
            return Err(self.value_error(
                "body",
                k,
                "energy_j_kg",
                format!("must be ≥ 0, got {}", l.energy_j_kg),
            ));
        }
        let volume = match (l.shape, l.radius_m, l.size_m) {
            (LatticeShape::Sphere, Some(r), None) => {
                positive("radius_m", r)?;
                4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
            }
            (LatticeShape::Box, None, Some(s)) => {
                for v in s {
                    positive("size_m", v)?;
                }
                s[0] * s[1] * s[2]
            }
            _ => {
                return Err(self.value_error(
                    "body",
                    k,
                    "shape",
                    "a sphere takes radius_m, a box size_m".into(),
                ))
            }
        };
        let n = volume / l.spacing_m.powi(3);
        if !(1.0..=MAX_LATTICE_PARTICLES).contains(&n) {
            return Err(self.value_error(
                "body",
                k,
                "spacing_m",
                format!("gives {n:.3e} particles; 1 to {MAX_LATTICE_PARTICLES:e} allowed"),
            ));
        }
        crate::engine::memory::check_fits(n, &format!("lattice body '{}'", b.name))
            .map_err(|message| self.value_error("body", k, "spacing_m", message))?;
        Ok(())
    }

    fn check_impact(&self, imp: &ImpactSpec) -> Result<(), SceneError> {
        for (key, name) in [("target", &imp.target), ("impactor", &imp.impactor)] {
            if !self.scene.bodies.iter().any(|b| &b.name == name) {
                let names: Vec<&str> = self.scene.bodies.iter().map(|b| b.name.as_str()).collect();
                return Err(self.value_error(
                    "impact",
                    0,
                    key,
                    format!("no body named '{name}' (bodies: {})", names.join(", ")),
                ));
            }
        }
        if imp.target == imp.impactor {
            return Err(self.value_error(
                "impact",
                0,
                "impactor",
                "target and impactor must differ".into(),
            ));
        }
        if !(0.0..=1.0).contains(&imp.impact_parameter) {
            return Err(self.value_error(
                "impact",
                0,
                "impact_parameter",
                format!(
                    "b = sin(angle) lies in [0, 1], got {}",
                    imp.impact_parameter
                ),
            ));
        }
        if !(imp.contact_speed_m_s.is_finite() && imp.contact_speed_m_s > 0.0) {
            return Err(self.value_error(
                "impact",
                0,
                "contact_speed_m_s",
                format!("must be > 0 m/s, got {}", imp.contact_speed_m_s),
            ));
        }
        match (imp.time_before_contact_s, imp.initial_separation_m) {
            (Some(_), Some(_)) => Err(self.value_error(
                "impact",
                0,
                "initial_separation_m",
                "give time_before_contact_s or initial_separation_m, not both".into(),
            )),
            (None, None) => Err(self.value_error(
                "impact",
                0,
                "time_before_contact_s",
                "give time_before_contact_s or initial_separation_m".into(),
            )),
            _ => Ok(()),
        }
    }

    /// Where the `[impact]` starts.
    pub fn impact_start(imp: &ImpactSpec) -> impact::Start {
        match (imp.time_before_contact_s, imp.initial_separation_m) {
            (Some(t), _) => impact::Start::TimeBeforeContact(t),
            (None, Some(r)) => impact::Start::Separation(r),
            (None, None) => unreachable!("checked when the scene was read"),
        }
    }
}

/// The 1-based line of `key` inside the `occurrence`-th `[table]` / `[[table]]` of `text`
/// (a top-level key when `table` is empty), or of the table header when the key is absent
/// (a default that a check refused), or 1.
fn line_of(text: &str, table: &str, occurrence: usize, key: &str) -> usize {
    let header = |l: &str| {
        let t = l.trim();
        t == format!("[{table}]") || t == format!("[[{table}]]")
    };
    let is_key = |l: &str| {
        let t = l.trim_start();
        t.strip_prefix(key)
            .is_some_and(|rest| rest.trim_start().starts_with('='))
    };
    let mut seen = 0usize;
    let mut inside = table.is_empty();
    let mut header_line = None;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            inside = header(l) && {
                seen += 1;
                seen == occurrence + 1
            };
            if inside {
                header_line = Some(i + 1);
            }
            continue;
        }
        if inside && is_key(l) {
            return i + 1;
        }
    }
    header_line.unwrap_or(1)
}

/// The built-in small Moon-forming impact that `gi sim` runs without a scene: simulation 1
/// of the paper (0.997 + 0.099 M⊕ granite, b = 0.71, v_imp = 10 km/s) at a few 1e4
/// particles, for a few simulated hours.
pub const BUILTIN_SCENE: &str = include_str!("builtin.toml");

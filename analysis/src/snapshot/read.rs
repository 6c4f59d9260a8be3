//! Reading and validating snapshots written by gi or by SWIFT.

use super::schema::{self, FieldSpec, Kind, UnitSystem};
use super::{ColumnMut, Origin, Particles, Snapshot, SnapshotError, SWIFT_WENDLAND_C2_GAMMA};
use crate::material::{Material, MaterialTable};
use hdf5::types::{FixedAscii, VarLenUnicode};
use hdf5::{Group, Location};
use std::cell::Cell;
use std::panic::AssertUnwindSafe;
use std::path::Path;
use std::sync::Once;

/// The most a deflated dataset can expand on reading (zlib's limit is 1032:1).
const DEFLATE_MAX_RATIO: u64 = 1032;

/// Values an attribute gi reads may hold (BoxSize, NumPart_*, unit factors, material
/// constants: a few each); a larger one is damaged.
const MAX_ATTRIBUTE_VALUES: usize = 64;

/// The file being read: what to call HDF5 errors in context, and its size, which bounds
/// every buffer a read allocates.
struct Ctx<'a> {
    path: &'a Path,
    file_bytes: u64,
}

impl<'a> Ctx<'a> {
    fn new(path: &'a Path) -> Self {
        let file_bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        Ctx { path, file_bytes }
    }

    /// Refuses a read of `c` (`element_bytes` each) that the file could not hold: a
    /// dataspace or size field damaged in the file would otherwise size the buffer.
    fn bounded(
        &self,
        name: &str,
        c: &hdf5::Container,
        element_bytes: usize,
        deflated: bool,
    ) -> Result<(), SnapshotError> {
        let bytes = (c.size() as u64).saturating_mul(element_bytes as u64);
        let room = self
            .file_bytes
            .saturating_mul(if deflated { DEFLATE_MAX_RATIO } else { 1 });
        if bytes > room {
            return Err(self.invalid(
                name,
                format!(
                    "{} values of {element_bytes} bytes cannot be stored in a file of {} bytes",
                    c.size(),
                    self.file_bytes
                ),
            ));
        }
        Ok(())
    }

    /// A dataset's values, read after its extent is checked against the file.
    fn dataset_values<T: hdf5::H5Type>(
        &self,
        name: &str,
        ds: &hdf5::Dataset,
    ) -> Result<Vec<T>, SnapshotError> {
        self.bounded(name, ds, std::mem::size_of::<T>(), !ds.filters().is_empty())?;
        ds.read_raw::<T>()
            .map_err(self.hdf5(format!("reading {name}")))
    }

    /// An attribute's values (`where_` names its group), read after its extent is checked.
    fn attribute_values<T: hdf5::H5Type>(
        &self,
        loc: &Location,
        where_: &str,
        name: &str,
    ) -> Result<Vec<T>, SnapshotError> {
        let label = format!("{where_}/{name}");
        let a = loc
            .attr(name)
            .map_err(self.hdf5(format!("opening attribute {label}")))?;
        if a.size() > MAX_ATTRIBUTE_VALUES {
            return Err(self.invalid(
                &label,
                format!(
                    "attribute holds {} values; at most {MAX_ATTRIBUTE_VALUES} expected",
                    a.size()
                ),
            ));
        }
        a.read_raw::<T>()
            .map_err(self.hdf5(format!("reading attribute {label}")))
    }

    fn hdf5(&self, context: impl Into<String>) -> impl FnOnce(hdf5::Error) -> SnapshotError + '_ {
        let context = context.into();
        move |e| SnapshotError::Hdf5 {
            path: self.path.to_path_buf(),
            context,
            message: e.to_string(),
        }
    }

    fn missing(&self, what: impl Into<String>) -> SnapshotError {
        SnapshotError::Missing {
            path: self.path.to_path_buf(),
            what: what.into(),
        }
    }

    fn invalid(&self, dataset: &str, message: impl Into<String>) -> SnapshotError {
        SnapshotError::Invalid {
            path: self.path.to_path_buf(),
            dataset: dataset.to_string(),
            message: message.into(),
        }
    }

    fn group(&self, parent: &Group, name: &str) -> Result<Group, SnapshotError> {
        if !parent.link_exists(name) {
            return Err(self.missing(format!("group /{name}")));
        }
        parent
            .group(name)
            .map_err(self.hdf5(format!("opening /{name}")))
    }

    /// A numeric attribute stored as a one-element (or longer) array, as SWIFT does.
    fn f64_attrs(
        &self,
        loc: &Location,
        where_: &str,
        name: &str,
    ) -> Result<Vec<f64>, SnapshotError> {
        // Opened by name, not found by listing: listing decodes every attribute's name, and
        // a damaged name length there sized an allocation that aborted the process.
        if loc.attr(name).is_err() {
            return Err(self.missing(format!("attribute {where_}/{name}")));
        }
        self.attribute_values::<f64>(loc, where_, name)
    }

    fn f64_attr(&self, loc: &Location, where_: &str, name: &str) -> Result<f64, SnapshotError> {
        self.f64_attrs(loc, where_, name)?
            .first()
            .copied()
            .ok_or_else(|| self.invalid(where_, format!("attribute {name} is empty")))
    }
}

/// Reads a string attribute whether it is stored fixed-length (SWIFT) or variable-length (gi).
fn string_attr(loc: &Location, name: &str) -> Option<String> {
    let attr = loc.attr(name).ok()?;
    if let Ok(s) = attr.read_scalar::<VarLenUnicode>() {
        return Some(s.as_str().to_string());
    }
    attr.read_scalar::<FixedAscii<1024>>()
        .ok()
        .map(|s| s.as_str().trim_end_matches('\0').to_string())
}

thread_local! {
    /// Set while this thread reads a file under [`guarded`].
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

/// Runs `read` so that a panic inside the HDF5 bindings on a damaged file (seen in their
/// attribute iteration: a capacity overflow) becomes an error naming the file, without the
/// panic's message: the process-wide panic hook is wrapped once to stay silent for guarded
/// reads on the reading thread and to behave as before everywhere else.
fn guarded<T>(
    path: &Path,
    read: impl FnOnce() -> Result<T, SnapshotError>,
) -> Result<T, SnapshotError> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info)
            }
        }));
    });
    let outer = GUARDED.with(|g| g.replace(true));
    let finished = watchdog(path);
    let result = std::panic::catch_unwind(AssertUnwindSafe(read));
    let _ = finished.send(());
    GUARDED.with(|g| g.set(outer));
    result.unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(SnapshotError::Hdf5 {
            path: path.to_path_buf(),
            context: "reading a damaged file".into(),
            message: format!("the HDF5 bindings failed ({message})"),
        })
    })
}

/// Starts a watchdog on a read of `path`; the read sends on the returned channel when done.
/// A damaged global heap can send the HDF5 library into an endless loop (seen in
/// H5HG__cache_heap_deserialize while reading a variable-length string), which no Rust code
/// can interrupt: past a time no read of a file this size needs (a minute, or 20 MB/s), the
/// process stops with an error naming the file, exit code 2, as for any other bad file.
fn watchdog(path: &Path) -> std::sync::mpsc::Sender<()> {
    let (done, finished) = std::sync::mpsc::channel::<()>();
    let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
    let limit = std::time::Duration::from_secs(60.max(bytes / 20_000_000));
    let name = path.display().to_string();
    std::thread::spawn(move || {
        if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(limit) {
            eprintln!(
                "error: {name}: reading has not finished in {} s: the HDF5 library is stuck on a damaged file",
                limit.as_secs()
            );
            std::process::exit(2);
        }
    });
    done
}

/// The simulated time (s) of a snapshot, from its header alone.
pub(super) fn read_time(path: &Path) -> Result<f64, SnapshotError> {
    guarded(path, || read_time_unguarded(path))
}

/// A snapshot, read and validated.
pub(super) fn read(path: &Path) -> Result<Snapshot, SnapshotError> {
    guarded(path, || read_unguarded(path))
}

fn read_time_unguarded(path: &Path) -> Result<f64, SnapshotError> {
    let ctx = Ctx::new(path);
    let file = hdf5::File::open(path)
        .map_err(ctx.hdf5("not a readable HDF5 file (truncated or corrupted?)"))?;
    let header = ctx.group(&file, "Header")?;
    let time = ctx.f64_attr(&header, "/Header", "Time")?;
    Ok(time * read_units(&ctx, &file)?.time_s)
}

fn read_unguarded(path: &Path) -> Result<Snapshot, SnapshotError> {
    let ctx = Ctx::new(path);
    if !path.exists() {
        return Err(SnapshotError::Io {
            path: path.to_path_buf(),
            message: "no such file".into(),
        });
    }
    if path.is_dir() {
        return Err(SnapshotError::Io {
            path: path.to_path_buf(),
            message: "a directory, not a snapshot file (give one of its snap_*.h5)".into(),
        });
    }
    let file = hdf5::File::open(path)
        .map_err(ctx.hdf5("not a readable HDF5 file (truncated or corrupted?)"))?;
    let header = ctx.group(&file, "Header")?;
    let origin = match string_attr(&header, "Code").as_deref() {
        Some("SWIFT") => Origin::Swift,
        _ => Origin::Gi,
    };
    let time_s_raw = ctx.f64_attr(&header, "/Header", "Time")?;
    let counts = ctx.f64_attrs(&header, "/Header", "NumPart_ThisFile")?;
    let count = counts.first().copied().unwrap_or(0.0);
    // Every particle takes at least a byte of the file, however well it compresses.
    if !(count >= 0.0 && count.fract() == 0.0 && count <= ctx.file_bytes as f64) {
        return Err(ctx.invalid(
            "/Header/NumPart_ThisFile",
            format!(
                "{count} particles cannot be stored in a file of {} bytes",
                ctx.file_bytes
            ),
        ));
    }
    let n = count as usize;
    // A single-file snapshot's total is its own count: a header that disagrees with itself
    // is damaged.
    let files = ctx
        .f64_attrs(&header, "/Header", "NumFilesPerSnapshot")
        .ok()
        .and_then(|f| f.first().copied())
        .unwrap_or(1.0);
    let total = ctx.f64_attrs(&header, "/Header", "NumPart_Total");
    if let (true, Ok(total)) = (files == 1.0, total) {
        let high = ctx
            .f64_attrs(&header, "/Header", "NumPart_Total_HighWord")
            .ok()
            .and_then(|h| h.first().copied())
            .unwrap_or(0.0);
        let total_0 = total.first().copied().unwrap_or(0.0) + high * 4_294_967_296.0;
        if total_0 != count {
            return Err(ctx.invalid(
                "/Header/NumPart_Total",
                format!("{total_0} gas particles in total, but NumPart_ThisFile says {count}"),
            ));
        }
    }
    if counts.iter().skip(1).any(|&c| c != 0.0) {
        return Err(ctx.invalid(
            "/Header/NumPart_ThisFile",
            format!("only gas particles (PartType0) are supported, counts are {counts:?}"),
        ));
    }
    let box_raw = ctx.f64_attrs(&header, "/Header", "BoxSize")?;
    let units = read_units(&ctx, &file)?;
    let length_to_si = units.to_si(schema::COORDINATES.dimension);
    let box_size_m = match box_raw.as_slice() {
        [b] => [*b * length_to_si; 3],
        [x, y, z] => [x * length_to_si, y * length_to_si, z * length_to_si],
        other => {
            return Err(ctx.invalid(
                "/Header/BoxSize",
                format!("expected 1 or 3 values, got {other:?}"),
            ))
        }
    };
    let time_s = time_s_raw * units.time_s;
    let part = ctx.group(&file, "PartType0")?;
    let mut warnings = Vec::new();
    // SWIFT initial conditions as WoMa, SEAGen and `gi planet --format swift` write them:
    // no Code, SWIFT's IC dataset names, box-centred, SWIFT's h.
    // (WoMa may write both the IC and the snapshot dataset names; no /Materials group tells
    // that it is not gi's.)
    let ics = origin == Origin::Gi
        && string_attr(&header, "Code").is_none()
        && part.link_exists("InternalEnergy")
        && (!part.link_exists(schema::INTERNAL_ENERGIES.name) || !file.link_exists("Materials"));
    let origin = if ics { Origin::Swift } else { origin };
    let mut particles = read_particles(&ctx, &part, n, &units, ics, &mut warnings)?;
    let kernel_gamma = match file.group("HydroScheme") {
        Ok(h) if h.attr("Kernel gamma").is_ok() => {
            ctx.f64_attr(&h, "/HydroScheme", "Kernel gamma")?
        }
        _ if ics => {
            warnings.push(format!(
                "SWIFT initial conditions: SmoothingLength taken as SWIFT's h of a Wendland C2 kernel (support radius {SWIFT_WENDLAND_C2_GAMMA} h)"
            ));
            SWIFT_WENDLAND_C2_GAMMA
        }
        _ => {
            warnings.push(
                "no /HydroScheme/Kernel gamma: SmoothingLengths taken as support radii".into(),
            );
            1.0
        }
    };
    if kernel_gamma != 1.0 {
        particles
            .smoothing_lengths_m
            .iter_mut()
            .for_each(|h| *h *= kernel_gamma);
    }
    let materials = match origin {
        Origin::Swift => {
            for p in &mut particles.positions_m {
                for k in 0..3 {
                    p[k] -= 0.5 * box_size_m[k];
                }
            }
            swift_materials(&particles, &mut warnings)
        }
        Origin::Gi => read_materials(&ctx, &file)?,
    };
    check_materials_known(&ctx, &particles, &materials, origin)?;
    let scene_toml = file
        .group("Scene")
        .ok()
        .and_then(|g| string_attr(&g, "TOML"));
    let profile = read_profile(&ctx, &file)?;
    Ok(Snapshot {
        time_s,
        profile,
        box_size_m,
        particles,
        materials,
        scene_toml,
        origin,
        warnings,
    })
}

fn read_units(ctx: &Ctx, file: &hdf5::File) -> Result<UnitSystem, SnapshotError> {
    let g = ctx.group(file, "Units")?;
    Ok(UnitSystem {
        mass_g: ctx.f64_attr(&g, "/Units", "Unit mass in cgs (U_M)")?,
        length_cm: ctx.f64_attr(&g, "/Units", "Unit length in cgs (U_L)")?,
        time_s: ctx.f64_attr(&g, "/Units", "Unit time in cgs (U_t)")?,
        temperature_k: ctx.f64_attr(&g, "/Units", "Unit temperature in cgs (U_T)")?,
    })
}

/// Opens a dataset and checks its shape is (n) or (n, columns).
fn open_checked(
    ctx: &Ctx,
    g: &Group,
    spec: &FieldSpec,
    n: usize,
) -> Result<hdf5::Dataset, SnapshotError> {
    let name = format!("/PartType0/{}", spec.name);
    if !g.link_exists(spec.name) {
        return Err(ctx.missing(format!("dataset {name}")));
    }
    let ds = g
        .dataset(spec.name)
        .map_err(ctx.hdf5(format!("opening {name}")))?;
    let expected = match spec.kind {
        Kind::Float { columns } if columns > 1 => vec![n, columns],
        _ => vec![n],
    };
    let found = ds.shape();
    if found != expected {
        return Err(SnapshotError::Shape {
            path: ctx.path.to_path_buf(),
            dataset: name,
            expected,
            found,
        });
    }
    // Where the file states the dimension, it must be the one this field has.
    for (attr, want) in [
        ("U_M exponent", spec.dimension.mass),
        ("U_L exponent", spec.dimension.length),
        ("U_t exponent", spec.dimension.time),
        ("U_T exponent", spec.dimension.temperature),
    ] {
        if let Ok(v) = ctx.attribute_values::<f32>(&ds, &name, attr) {
            if v.first().is_some_and(|&e| e != want) {
                return Err(ctx.invalid(&name, format!("{attr} is {v:?}, expected {want}")));
            }
        }
    }
    Ok(ds)
}

fn read_floats(
    ctx: &Ctx,
    g: &Group,
    spec: &FieldSpec,
    n: usize,
    units: &UnitSystem,
) -> Result<Vec<f64>, SnapshotError> {
    let name = format!("/PartType0/{}", spec.name);
    let ds = open_checked(ctx, g, spec, n)?;
    let mut values: Vec<f64> = ctx.dataset_values(&name, &ds)?;
    let factor = units.to_si(spec.dimension);
    if factor != 1.0 {
        values.iter_mut().for_each(|v| *v *= factor);
    }
    let columns = values.len() / n.max(1);
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(SnapshotError::NonFinite {
            path: ctx.path.to_path_buf(),
            dataset: name,
            index: i / columns.max(1),
            value: values[i],
        });
    }
    Ok(values)
}

fn triples(flat: Vec<f64>) -> Vec<[f64; 3]> {
    flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The name SWIFT's initial-conditions layout gives a field (`None`: ICs do not carry it).
fn swift_ics_name(spec: &FieldSpec) -> Option<&'static str> {
    match spec.name {
        "InternalEnergies" => Some("InternalEnergy"),
        "Densities" => Some("Density"),
        "SmoothingLengths" => Some("SmoothingLength"),
        "Pressures" | "Temperatures" | "Potentials" | "IsentropeLabels" => None,
        name => Some(name),
    }
}

fn read_particles(
    ctx: &Ctx,
    g: &Group,
    n: usize,
    units: &UnitSystem,
    ics: bool,
    warnings: &mut Vec<String>,
) -> Result<Particles, SnapshotError> {
    let mut particles = Particles::default();
    for (schema_spec, column) in particles.columns_mut() {
        let renamed;
        let spec = match (ics, swift_ics_name(schema_spec)) {
            (false, _) => schema_spec,
            (true, Some(name)) => {
                renamed = FieldSpec {
                    name,
                    ..*schema_spec
                };
                &renamed
            }
            (true, None) => {
                // Initial conditions carry no pressures; a run recomputes them from ρ and u.
                if let ColumnMut::Float(v) = column {
                    *v = vec![0.0; n];
                    warnings.push(format!(
                        "SWIFT initial conditions carry no {}: set to 0 (gi sim recomputes them)",
                        schema_spec.name
                    ));
                }
                continue;
            }
        };
        let floats = || read_floats(ctx, g, spec, n, units);
        let what = || format!("/PartType0/{}", spec.name);
        match column {
            ColumnMut::Float(v) => *v = floats()?,
            ColumnMut::Vector(v) => *v = triples(floats()?),
            ColumnMut::OptionalFloat(v) => {
                *v = if g.link_exists(spec.name) {
                    Some(floats()?)
                } else {
                    None
                }
            }
            ColumnMut::U64(v) => {
                *v = ctx.dataset_values(&what(), &open_checked(ctx, g, spec, n)?)?
            }
            ColumnMut::I32(v) => {
                *v = ctx.dataset_values(&what(), &open_checked(ctx, g, spec, n)?)?
            }
        }
    }
    particles.validate(ctx.path)?;
    Ok(particles)
}

/// gi's materials for a SWIFT file: gi's built-in materials of the same IDs, so SWIFT's IDs
/// carry the EOS SWIFT used (its Tillotson constants, its tables) and gi's own IDs (in ICs
/// that `gi planet --format swift` writes) gi's.
fn swift_materials(particles: &Particles, warnings: &mut Vec<String>) -> MaterialTable {
    let table = MaterialTable::builtin().subset(&particles.material_ids);
    let names: Vec<String> = table
        .materials()
        .iter()
        .map(|m| format!("{} ({}, {})", m.name(), m.id(), m.kind()))
        .collect();
    warnings.push(format!(
        "SWIFT snapshot: materials taken as SWIFT defines their IDs: {}",
        names.join(", ")
    ));
    table
}

/// Attributes of a material group that hold integers, not floats.
const INTEGER_MATERIAL_FIELDS: [&str; 2] = ["id", "version_date"];

fn read_materials(ctx: &Ctx, file: &hdf5::File) -> Result<MaterialTable, SnapshotError> {
    let g = ctx.group(file, "Materials")?;
    let mut materials = Vec::new();
    for name in g.member_names().map_err(ctx.hdf5("listing /Materials"))? {
        let at = format!("/Materials/{name}");
        let mg = g.group(&name).map_err(ctx.hdf5(format!("opening {at}")))?;
        // A material's attributes are its fields; a missing or unknown one is named by the
        // deserialiser below.
        let mut record = serde_json::Map::new();
        for attr in mg
            .attr_names()
            .map_err(ctx.hdf5(format!("listing the attributes of {at}")))?
        {
            let value = if let Some(s) = string_attr(&mg, &attr) {
                serde_json::Value::String(s)
            } else if INTEGER_MATERIAL_FIELDS.contains(&attr.as_str()) {
                let v = ctx.attribute_values::<i64>(&mg, &at, &attr)?;
                serde_json::Value::from(v.first().copied().unwrap_or_default())
            } else {
                serde_json::Value::from(ctx.f64_attr(&mg, &at, &attr)?)
            };
            record.insert(attr, value);
        }
        let m = Material::from_record(record).map_err(|e| ctx.invalid(&at, e))?;
        materials.push(m);
    }
    MaterialTable::from_materials(materials).map_err(|source| SnapshotError::Material {
        path: ctx.path.to_path_buf(),
        source,
    })
}

/// Every particle's material must be in the table, or analysis could not interpret it.
fn check_materials_known(
    ctx: &Ctx,
    p: &Particles,
    table: &MaterialTable,
    origin: Origin,
) -> Result<(), SnapshotError> {
    let Some(i) = p
        .material_ids
        .iter()
        .position(|id| table.by_id(*id).is_err())
    else {
        return Ok(());
    };
    let known = match origin {
        Origin::Swift => MaterialTable::builtin()
            .materials()
            .iter()
            .map(|m| format!("{} ({})", m.id(), m.name()))
            .collect::<Vec<_>>()
            .join(", "),
        Origin::Gi => table.names().join(", "),
    };
    Err(ctx.invalid(
        "/PartType0/MaterialIDs",
        format!(
            "particle index {i} (ID {}) has material ID {} that the file does not describe; known: {known}",
            p.ids[i], p.material_ids[i]
        ),
    ))
}

fn read_profile(
    ctx: &Ctx,
    file: &hdf5::File,
) -> Result<Option<crate::profile::RadialProfile>, SnapshotError> {
    let Ok(g) = file.group("Profile") else {
        return Ok(None);
    };
    let column = |name: &str| -> Result<Vec<f64>, SnapshotError> {
        if !g.link_exists(name) {
            return Err(ctx.missing(format!("dataset /Profile/{name}")));
        }
        let ds = g
            .dataset(name)
            .map_err(ctx.hdf5(format!("opening /Profile/{name}")))?;
        ctx.dataset_values::<f64>(&format!("/Profile/{name}"), &ds)
    };
    let mut p = crate::profile::RadialProfile::default();
    for (name, col) in super::profile_columns_mut(&mut p) {
        *col = column(name)?;
    }
    if !g.link_exists("material") {
        return Err(ctx.missing("dataset /Profile/material"));
    }
    let ds = g
        .dataset("material")
        .map_err(ctx.hdf5("opening /Profile/material"))?;
    p.material_id = ctx.dataset_values::<i32>("/Profile/material", &ds)?;
    let n = p.r_m.len();
    for (name, v) in super::profile_columns(&p) {
        if v.len() != n {
            return Err(ctx.invalid(
                &format!("/Profile/{name}"),
                format!("{} rows, r_m has {n}", v.len()),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(SnapshotError::NonFinite {
                path: ctx.path.to_path_buf(),
                dataset: format!("/Profile/{name}"),
                index: i,
                value: v[i],
            });
        }
    }
    if p.material_id.len() != n {
        return Err(ctx.invalid(
            "/Profile/material",
            format!("{} rows, r_m has {n}", p.material_id.len()),
        ));
    }
    Ok(Some(p))
}

//! Writing snapshots in SWIFT's layout, atomically.

use super::schema::{self, FieldSpec, Kind, UnitSystem};
use super::{Column, Particles, Snapshot, SnapshotError};
use hdf5::types::{FixedAscii, VarLenUnicode};
use hdf5::{Group, H5Type, Location};
use std::path::{Path, PathBuf};

/// How datasets are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    /// Deflate level 1–9 with byte shuffling, or 0 for uncompressed contiguous datasets.
    pub compression_level: u8,
}

impl Default for WriteOptions {
    /// Uncompressed: snapshots of a running simulation are written often and read soon.
    fn default() -> Self {
        WriteOptions {
            compression_level: 0,
        }
    }
}

/// Particles per chunk when compressing.
const CHUNK_ROWS: usize = 65_536;

pub(super) fn write_atomic(
    snap: &Snapshot,
    path: &Path,
    options: &WriteOptions,
) -> Result<(), SnapshotError> {
    write_atomic_with(snap, path, options, |_| Ok(()))
}

pub(super) fn write_atomic_with(
    snap: &Snapshot,
    path: &Path,
    options: &WriteOptions,
    extra: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), SnapshotError> {
    snap.particles.validate(path)?;
    atomically(path, |tmp| write_file(snap, tmp, options, extra))
}

/// Runs `write` on a temporary name beside `path`, makes the result durable, and renames it
/// into place; on failure nothing is left under either name.
pub(super) fn atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), SnapshotError>,
) -> Result<(), SnapshotError> {
    let tmp = temporary_name(path);
    let result = write(&tmp).and_then(|()| {
        // Make the data durable before it takes the final name.
        std::fs::File::open(&tmp)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&tmp, path))
            .map_err(|e| SnapshotError::Io {
                path: path.to_path_buf(),
                message: format!("could not move {} into place: {e}", tmp.display()),
            })
    });
    if result.is_err() {
        // A failed write leaves nothing under either name; an older file at `path` survives.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The hidden, per-process name beside `path` that a file is written under before it is
/// renamed into place (an atomic replacement).
pub fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "snapshot".into());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

fn write_file(
    snap: &Snapshot,
    path: &Path,
    options: &WriteOptions,
    extra: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), SnapshotError> {
    let err = |context: &str| {
        let context = context.to_string();
        move |e: hdf5::Error| SnapshotError::Hdf5 {
            path: path.to_path_buf(),
            context: context.clone(),
            message: e.to_string(),
        }
    };
    let file = hdf5::File::create(path).map_err(err("creating file"))?;
    write_header(&file, snap).map_err(err("writing /Header"))?;
    write_metadata_groups(&file).map_err(err("writing metadata groups"))?;
    {
        let part = file
            .create_group("PartType0")
            .map_err(err("creating /PartType0"))?;
        write_particles(&part, &snap.particles, options).map_err(err("writing /PartType0"))?;
    }
    write_materials(&file, snap).map_err(err("writing /Materials"))?;
    if let Some(scene) = &snap.scene_toml {
        let g = file.create_group("Scene").map_err(err("creating /Scene"))?;
        string_attr(&g, "TOML", scene).map_err(err("writing /Scene"))?;
    }
    if let Some(profile) = &snap.profile {
        write_profile(&file, profile).map_err(err("writing /Profile"))?;
    }
    extra(&file).map_err(err("writing extra groups"))?;
    close_fully(file, path)
}

/// Closes `file` (written at `path`; every object handle in it already closed), so that HDF5
/// writes out what it still holds and reports a failed write (a full disk, a file-size limit)
/// here rather than in a destructor that would drop the error.
pub(super) fn close_fully(file: hdf5::File, path: &Path) -> Result<(), SnapshotError> {
    let err = |context: &str, e: hdf5::Error| SnapshotError::Hdf5 {
        path: path.to_path_buf(),
        context: context.into(),
        message: e.to_string(),
    };
    file.flush().map_err(|e| err("writing the file out", e))?;
    file.close().map_err(|e| err("closing the file", e))
}

pub(super) fn array_attr<T: H5Type>(loc: &Location, name: &str, values: &[T]) -> hdf5::Result<()> {
    loc.new_attr_builder().with_data(values).create(name)?;
    Ok(())
}

/// A fixed-length ASCII attribute, as SWIFT writes them (readers decode them as bytes).
fn ascii_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v = FixedAscii::<256>::from_ascii(value.as_bytes())
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    loc.new_attr::<FixedAscii<256>>()
        .create(name)?
        .write_scalar(&v)
}

/// A variable-length UTF-8 attribute, for long texts (scenes, sources).
fn string_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e:?}")))?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&v)
}

fn write_header(file: &hdf5::File, snap: &Snapshot) -> hdf5::Result<()> {
    let h = file.create_group("Header")?;
    let n = snap.particles.len() as u64;
    let mut this_file = [0i64; 7];
    this_file[0] = n as i64;
    let mut total = [0u32; 7];
    total[0] = (n & 0xffff_ffff) as u32;
    let mut high = [0u32; 7];
    high[0] = (n >> 32) as u32;
    array_attr(&h, "Time", &[snap.time_s])?;
    array_attr(&h, "NumPart_ThisFile", &this_file)?;
    array_attr(&h, "NumPart_Total", &total)?;
    array_attr(&h, "NumPart_Total_HighWord", &high)?;
    array_attr(&h, "TotalNumberOfParticles", &this_file)?;
    array_attr(&h, "BoxSize", &snap.box_size_m)?;
    array_attr(&h, "Dimension", &[3i32])?;
    ascii_attr(&h, "Code", "gi")?;
    array_attr(&h, "MassTable", &[0.0f64; 7])?;
    array_attr(&h, "InitialMassTable", &[0.0f64; 7])?;
    array_attr(&h, "Flag_Entropy_ICs", &[0u32; 7])?;
    array_attr(&h, "NumFilesPerSnapshot", &[1i32])?;
    array_attr(&h, "ThisFile", &[0i32])?;
    array_attr(&h, "NumPartTypes", &[7i32])?;
    array_attr(&h, "CanHaveTypes", &[1i32, 0, 0, 0, 0, 0, 0])?;
    array_attr(&h, "Redshift", &[0.0f64])?;
    array_attr(&h, "Scale-factor", &[1.0f64])?;
    array_attr(&h, "Shift", &[0.0f64; 3])?;
    array_attr(&h, "Virtual", &[0i32])?;
    ascii_attr(&h, "OutputType", "FullVolume")?;
    ascii_attr(&h, "SelectOutput", "Default")?;
    ascii_attr(&h, "RunName", "gi simulation")?;
    ascii_attr(&h, "System", "gi")?;
    let names = [
        "Gas",
        "DM",
        "DMBackground",
        "Sink",
        "Stars",
        "BH",
        "Neutrino",
    ]
    .map(|s| FixedAscii::<128>::from_ascii(s).expect("ASCII part type names"));
    h.new_dataset_builder()
        .with_data(&names[..])
        .create("PartTypeNames")?;
    Ok(())
}

pub(super) fn write_units(g: &Group, u: UnitSystem) -> hdf5::Result<()> {
    array_attr(g, "Unit mass in cgs (U_M)", &[u.mass_g])?;
    array_attr(g, "Unit length in cgs (U_L)", &[u.length_cm])?;
    array_attr(g, "Unit time in cgs (U_t)", &[u.time_s])?;
    array_attr(g, "Unit current in cgs (U_I)", &[1.0f64])?;
    array_attr(g, "Unit temperature in cgs (U_T)", &[u.temperature_k])
}

/// The groups SWIFT always writes; readers such as swiftsimio look for them.
fn write_metadata_groups(file: &hdf5::File) -> hdf5::Result<()> {
    write_units(&file.create_group("Units")?, UnitSystem::SI)?;
    write_units(&file.create_group("InternalCodeUnits")?, UnitSystem::SI)?;
    let code = file.create_group("Code")?;
    ascii_attr(&code, "Code", "gi")?;
    ascii_attr(&code, "Code Version", env!("CARGO_PKG_VERSION"))?;
    let cosmo = file.create_group("Cosmology")?;
    array_attr(&cosmo, "Cosmological run", &[0i32])?;
    array_attr(&cosmo, "Redshift", &[0.0f64])?;
    array_attr(&cosmo, "Scale-factor", &[1.0f64])?;
    array_attr(&cosmo, "h", &[1.0f64])?;
    array_attr(&cosmo, "Omega_b", &[0.0f64])?;
    array_attr(&cosmo, "Omega_m", &[0.0f64])?;
    array_attr(&cosmo, "Omega_lambda", &[0.0f64])?;
    array_attr(&cosmo, "Omega_r", &[0.0f64])?;
    array_attr(&cosmo, "Omega_k", &[0.0f64])?;
    array_attr(&cosmo, "w_0", &[-1.0f64])?;
    array_attr(&cosmo, "w_a", &[0.0f64])?;
    array_attr(&cosmo, "T_CMB_0 [K]", &[0.0f64])?;
    let hydro = file.create_group("HydroScheme")?;
    array_attr(&hydro, "Kernel gamma", &[1.0f64])?;
    array_attr(&hydro, "Dimension", &[3i32])?;
    ascii_attr(&hydro, "Equation of state", "Tillotson")?;
    let policy = file.create_group("Policy")?;
    array_attr(&policy, "hydro", &[1i32])?;
    array_attr(&policy, "cosmological integration", &[0i32])?;
    let params = file.create_group("Parameters")?;
    ascii_attr(&params, "MetaData:run_name", "gi simulation")?;
    for group in ["GravityScheme", "SubgridScheme", "RecordingTriggers"] {
        file.create_group(group)?;
    }
    Ok(())
}

/// SWIFT's unit attributes on one dataset.
fn unit_attrs(ds: &Location, spec: &FieldSpec) -> hdf5::Result<()> {
    let d = spec.dimension;
    let to_cgs = UnitSystem::SI.to_cgs(d);
    array_attr(ds, "U_M exponent", &[d.mass])?;
    array_attr(ds, "U_L exponent", &[d.length])?;
    array_attr(ds, "U_t exponent", &[d.time])?;
    array_attr(ds, "U_I exponent", &[0.0f32])?;
    array_attr(ds, "U_T exponent", &[d.temperature])?;
    array_attr(ds, "a-scale exponent", &[spec.a_exponent])?;
    array_attr(ds, "h-scale exponent", &[0.0f32])?;
    array_attr(
        ds,
        "Conversion factor to CGS (not including cosmological corrections)",
        &[to_cgs],
    )?;
    array_attr(
        ds,
        "Conversion factor to physical CGS (including cosmological corrections)",
        &[to_cgs],
    )?;
    array_attr(ds, "Value stored as physical", &[1u8])?;
    array_attr(ds, "Property can be converted to comoving", &[0u8])?;
    ascii_attr(
        ds,
        "Expression for physical CGS units",
        &schema::cgs_expression(d, spec.a_exponent),
    )?;
    ascii_attr(ds, "Lossy compression filter", "None")?;
    ascii_attr(ds, "Description", spec.description)?;
    ascii_attr(ds, "Unit (SI)", spec.unit_si)
}

fn dataset<T: H5Type>(
    g: &Group,
    spec: &FieldSpec,
    flat: &[T],
    options: &WriteOptions,
) -> hdf5::Result<()> {
    let columns = match spec.kind {
        Kind::Float { columns } => columns,
        Kind::U64 | Kind::I32 => 1,
    };
    let rows = flat.len() / columns;
    let builder = g.new_dataset_builder();
    let ds = if columns == 1 {
        let view = ndarray::ArrayView1::from(flat);
        compressed(builder.with_data(view), options, &[rows])?.create(spec.name)?
    } else {
        let view = ndarray::ArrayView2::from_shape((rows, columns), flat)
            .map_err(|e| hdf5::Error::from(e.to_string()))?;
        compressed(builder.with_data(view), options, &[rows, columns])?.create(spec.name)?
    };
    unit_attrs(&ds, spec)
}

fn compressed<'d, T: H5Type, D: ndarray::Dimension>(
    b: hdf5::DatasetBuilderData<'d, T, D>,
    options: &WriteOptions,
    shape: &[usize],
) -> hdf5::Result<hdf5::DatasetBuilderData<'d, T, D>> {
    if options.compression_level == 0 || shape[0] == 0 {
        return Ok(b);
    }
    let mut chunk = shape.to_vec();
    chunk[0] = chunk[0].min(CHUNK_ROWS);
    Ok(b.chunk(chunk)
        .shuffle()
        .deflate(options.compression_level.min(9)))
}

fn write_particles(g: &Group, p: &Particles, options: &WriteOptions) -> hdf5::Result<()> {
    for (spec, column) in p.columns() {
        match column {
            None => {}
            Some(Column::Float(v)) => dataset(g, spec, v, options)?,
            Some(Column::Vector(v)) => dataset(g, spec, v.as_flattened(), options)?,
            Some(Column::U64(v)) => dataset(g, spec, v, options)?,
            Some(Column::I32(v)) => dataset(g, spec, v, options)?,
        }
    }
    Ok(())
}

/// Each material as a group of attributes named like its fields (`eos` says which kind).
fn write_materials(file: &hdf5::File, snap: &Snapshot) -> hdf5::Result<()> {
    let g = file.create_group("Materials")?;
    for m in snap.materials.materials() {
        let mg = g.create_group(m.name())?;
        let value = serde_json::to_value(m).map_err(|e| hdf5::Error::from(e.to_string()))?;
        let fields = value
            .as_object()
            .ok_or_else(|| hdf5::Error::from("material is not a record"))?;
        for (key, v) in fields {
            match v {
                serde_json::Value::String(s) => string_attr(&mg, key, s)?,
                serde_json::Value::Number(x) if x.is_i64() => {
                    array_attr(&mg, key, &[x.as_i64().unwrap_or_default()])?
                }
                serde_json::Value::Number(x) => {
                    array_attr(&mg, key, &[x.as_f64().unwrap_or(f64::NAN)])?
                }
                other => {
                    return Err(hdf5::Error::from(format!(
                        "material field {key} has an unsupported value {other}"
                    )))
                }
            }
        }
    }
    Ok(())
}

/// The profile's columns, named with their units as in the CSV.
fn write_profile(file: &hdf5::File, p: &crate::profile::RadialProfile) -> hdf5::Result<()> {
    let g = file.create_group("Profile")?;
    for (name, values) in super::profile_columns(p) {
        g.new_dataset_builder().with_data(values).create(name)?;
    }
    g.new_dataset_builder()
        .with_data(&p.material_id[..])
        .create("material")?;
    Ok(())
}

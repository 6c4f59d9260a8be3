//! `gi eos`: evaluate a material's EOS at one state or on a grid, or draw its u–ρ or T–ρ plane.

use super::phase_plot::PlaneArg;
use crate::eos::{Eos, MaterialEos, DEFAULT_MIN_SOUND_SPEED_M_S};
use crate::reports::phase::logspace;
use anyhow::{bail, Context};
use gi_analysis::plot::phase::{PhaseRanges, Plane};
use std::path::PathBuf;

/// Evaluate a material's equation of state (Tillotson or tabulated).
///
/// One state: `--density` with `--energy` or `--temperature`. A grid: `--csv` with
/// `--density-range`, `--energy-range` and `--points` (log-spaced). A plot of the material's
/// u–ρ plane (Tillotson regions and cold curve, or a table's domain and isotherms), or with
/// `--plane t-rho` its T–ρ plane: `--plot FILE.png`.
#[derive(Debug, clap::Args)]
pub struct EosArgs {
    /// Material name: the paper's granite, basalt, iron, ice, olivine, water; SWIFT's
    /// Til_iron, Til_granite, Til_water, Til_basalt, Til_ice; the tables ANEOS_forsterite,
    /// ANEOS_iron, ANEOS_Fe85Si15, SESAME_iron, SESAME_basalt, SESAME_water, SS08_water,
    /// AQUA (fetched by scripts/fetch-eos-tables.sh); or one from --materials-file.
    #[arg(long)]
    material: String,
    /// TOML file of user-defined materials (`[[material]]` tables with every Tillotson field,
    /// or `eos = "table"` with a table file).
    #[arg(long, value_name = "FILE")]
    materials_file: Option<PathBuf>,
    /// Density ρ (kg/m³) of the single state.
    #[arg(long, value_name = "KG_M3", allow_negative_numbers = true)]
    density: Option<f64>,
    /// Specific internal energy u (J/kg) of the single state.
    #[arg(
        long,
        value_name = "J_KG",
        allow_negative_numbers = true,
        conflicts_with = "temperature"
    )]
    energy: Option<f64>,
    /// Temperature T (K) of the single state, instead of --energy.
    #[arg(long, value_name = "K", allow_negative_numbers = true)]
    temperature: Option<f64>,
    /// Print the single state as one JSON object (SI units).
    #[arg(long)]
    json: bool,
    /// Print a CSV table over the density and energy ranges.
    #[arg(long)]
    csv: bool,
    /// Density range "MIN,MAX" (kg/m³) of the table or plot.
    #[arg(long, value_name = "MIN,MAX", value_parser = parse_range)]
    density_range: Option<(f64, f64)>,
    /// Energy range "MIN,MAX" (J/kg) of the table or of the u–ρ plot.
    #[arg(long, value_name = "MIN,MAX", value_parser = parse_range)]
    energy_range: Option<(f64, f64)>,
    /// Temperature range "MIN,MAX" (K) of the T–ρ plot.
    #[arg(long, value_name = "MIN,MAX", value_parser = parse_range)]
    temperature_range: Option<(f64, f64)>,
    /// Log-spaced points per axis of the table.
    #[arg(long, default_value_t = 50)]
    points: usize,
    /// Draw the material's phase plane to this PNG file.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// The plane --plot draws.
    #[arg(long, value_enum, default_value_t = PlaneArg::URho, requires = "plot")]
    plane: PlaneArg,
    /// Minimum sound speed (m/s) used where the pressure is floored or c² ≤ 0.
    #[arg(long, value_name = "M_S", default_value_t = DEFAULT_MIN_SOUND_SPEED_M_S)]
    min_sound_speed: f64,
}

fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected MIN,MAX, got '{s}'"));
    };
    let parse = |x: &str| {
        x.trim()
            .parse::<f64>()
            .map_err(|e| format!("'{x}' is not a number: {e}"))
    };
    let (lo, hi) = (parse(a)?, parse(b)?);
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(format!("need 0 < MIN < MAX, got {lo},{hi}"));
    }
    Ok((lo, hi))
}

/// One evaluated state, as printed.
#[derive(Debug, serde::Serialize)]
struct StateReport {
    material: String,
    density: f64,
    energy: f64,
    pressure: f64,
    sound_speed: f64,
    temperature: f64,
    /// Specific entropy (J/K/kg), where the EOS defines one (tables).
    entropy: Option<f64>,
    /// The Tillotson region (Tillotson materials).
    region: Option<String>,
    pressure_floored: bool,
    sound_speed_floored: bool,
    /// The state lies off the table's grid: the values are the grid edge's.
    off_table: bool,
}

fn evaluate(eos: &MaterialEos, rho: f64, u: f64) -> StateReport {
    let s = eos.state(rho, u);
    StateReport {
        material: eos.name().to_string(),
        density: rho,
        energy: u,
        pressure: s.pressure_pa,
        sound_speed: s.sound_speed_m_s,
        temperature: eos.temperature(rho, u),
        entropy: eos.entropy(rho, u),
        region: eos.region(rho, u).map(|r| r.to_string()),
        pressure_floored: s.pressure_floored,
        sound_speed_floored: s.sound_speed_floored,
        off_table: s.off_table,
    }
}

pub fn run(args: EosArgs) -> anyhow::Result<()> {
    let table = super::load_materials(args.materials_file.as_deref())?;
    let material = table.by_name(&args.material)?;
    if !(args.min_sound_speed.is_finite() && args.min_sound_speed > 0.0) {
        bail!(
            "--min-sound-speed must be > 0 m/s, got {}",
            args.min_sound_speed
        );
    }
    let eos = MaterialEos::new(material)?.with_min_sound_speed(args.min_sound_speed);
    if args.temperature_range.is_some() && args.plane != PlaneArg::TRho {
        bail!("--temperature-range (K) sets the T–ρ plot: give it with --plot and --plane t-rho");
    }
    let density_range = |w: PhaseRanges| args.density_range.unwrap_or(w.density_kg_m3);
    let window = PhaseRanges::around_material(material, Plane::EnergyDensity);
    let ranges = PhaseRanges {
        density_kg_m3: density_range(window),
        vertical: args.energy_range.unwrap_or(window.vertical),
        ..window
    };
    let mut did_something = false;
    if let Some(path) = &args.plot {
        let plane = Plane::from(args.plane);
        let plot_ranges = match plane {
            Plane::EnergyDensity => ranges,
            Plane::TemperatureDensity => {
                let window = PhaseRanges::around_material(material, plane);
                PhaseRanges {
                    density_kg_m3: density_range(window),
                    vertical: args.temperature_range.unwrap_or(window.vertical),
                    ..window
                }
            }
        };
        crate::reports::phase::draw(path, &eos, plot_ranges, &[]).with_context(|| {
            format!(
                "drawing the {} plane of {}",
                plane.as_str(),
                material.name()
            )
        })?;
        eprintln!("wrote {}", path.display());
        did_something = true;
    }
    if args.csv {
        if args.points < 2 {
            bail!("--points must be at least 2, got {}", args.points);
        }
        print_table(&eos, ranges, args.points)?;
        did_something = true;
    }
    let energy = match (args.density, args.temperature) {
        (Some(rho), Some(t)) => {
            if !(t.is_finite() && t >= 0.0) {
                bail!("--temperature must be a finite temperature >= 0 K, got {t}");
            }
            Some(eos.energy_at_temperature(rho, t))
        }
        _ => args.energy,
    };
    match (args.density, energy) {
        (Some(rho), Some(u)) => {
            if !(rho.is_finite() && rho > 0.0) {
                bail!("--density must be a finite density > 0 kg/m^3, got {rho}");
            }
            if !(u.is_finite() && u >= 0.0) {
                bail!("--energy must be a finite specific energy >= 0 J/kg, got {u}");
            }
            let state = evaluate(&eos, rho, u);
            if !(state.pressure.is_finite() && state.sound_speed.is_finite()) {
                bail!(
                    "{}: ρ = {rho:e} kg/m^3, u = {u:e} J/kg is beyond what the EOS evaluates in double precision (pressure {:e} Pa, sound speed {:e} m/s)",
                    state.material,
                    state.pressure,
                    state.sound_speed
                );
            }
            print_state(&state, args.json)?;
        }
        (None, None) if did_something => {}
        (None, None) => bail!("nothing to do: give --density and --energy, --csv, or --plot"),
        _ => bail!(
            "a single state needs --density (kg/m^3) and --energy (J/kg) or --temperature (K)"
        ),
    }
    Ok(())
}

fn print_state(r: &StateReport, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(r)?);
        return Ok(());
    }
    println!("material     {}", r.material);
    println!("density      {:.6e} kg/m^3", r.density);
    println!("energy       {:.6e} J/kg", r.energy);
    println!(
        "pressure     {:.6e} Pa{}",
        r.pressure,
        if r.pressure_floored {
            "  (tension floored to 0)"
        } else {
            ""
        }
    );
    println!(
        "sound speed  {:.6e} m/s{}",
        r.sound_speed,
        if r.sound_speed_floored {
            "  (minimum sound speed)"
        } else {
            ""
        }
    );
    println!(
        "temperature  {:.6e} K{}",
        r.temperature,
        if r.temperature < 0.0 {
            "  (below the cold curve: unphysical state)"
        } else {
            ""
        }
    );
    if let Some(s) = r.entropy {
        println!("entropy      {s:.6e} J/K/kg");
    }
    if let Some(region) = &r.region {
        println!("region       {region}");
    }
    if r.off_table {
        println!("(off the table's grid: values at its edge)");
    }
    Ok(())
}

fn print_table(eos: &MaterialEos, ranges: PhaseRanges, n: usize) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(
        out,
        "density_kg_m3,energy_j_kg,pressure_pa,sound_speed_m_s,temperature_k,region,pressure_floored"
    )?;
    for rho in logspace(ranges.density_kg_m3, n) {
        for u in logspace(ranges.vertical, n) {
            let r = evaluate(eos, rho, u);
            writeln!(
                out,
                "{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{}",
                r.density,
                r.energy,
                r.pressure,
                r.sound_speed,
                r.temperature,
                r.region.as_deref().unwrap_or(""),
                r.pressure_floored
            )?;
        }
    }
    out.flush()
}

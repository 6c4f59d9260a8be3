//! `gi planet`: a hydrostatic planet model and its particle realisation.

use crate::eos::MaterialTable;
use crate::ic::{
    realise, write_initial_conditions, Centre, Format, IcOptions, Method, Realisation, Refinement,
    RelaxFor, SettleFor, Stage, MATCH_ITERATIONS,
};
use crate::physics::{DensityEstimate, Physics};
use crate::planet::{solve, LayerSpec, PlanetSpec, Surface, Thermal, EARTH_MASS_KG};
use anyhow::{bail, Context};
use std::path::PathBuf;

/// Build a planet in hydrostatic equilibrium and place its particles.
///
/// Layers are listed from the centre outwards as MATERIAL:MASS_FRACTION[:THERMAL], MATERIAL
/// any of the material table's (Tillotson or tabulated), THERMAL one of isentropic (default:
/// the adiabat du/dρ = P/ρ²), isothermal, uniform-energy, entropy (a table's own isentrope) or
/// power=ALPHA (T ∝ ρ^ALPHA from the layer's top, as WoMa's power-law layers); e.g.
/// `--layer iron:0.3 --layer basalt:0.7` or `--layer ANEOS_iron:0.3 --layer
/// ANEOS_forsterite:0.7`. Masses are in Earth masses (1 M⊕ = 5.972e24 kg). The surface is either
/// (--surface-pressure, --surface-temperature) or (--surface-density, --surface-energy), the
/// paper's ρ(R) = ρ0 on a chosen isentrope.
#[derive(Debug, clap::Args)]
#[command(group(
    clap::ArgGroup::new("run_forces")
        .args(["balance_forces", "relax_s"])
        .multiple(true)
))]
pub struct PlanetArgs {
    /// A layer MATERIAL:MASS_FRACTION[:THERMAL], centre first; repeat for more layers.
    #[arg(
        long = "layer",
        required = true,
        value_name = "MATERIAL:FRACTION[:THERMAL]"
    )]
    layers: Vec<String>,
    /// Total mass in Earth masses (M⊕ = 5.972e24 kg).
    #[arg(long, value_name = "EARTH_MASSES")]
    mass: f64,
    /// Requested particle number (the exact number follows from the tessellation).
    #[arg(long, default_value_t = 100_000, requires = "out")]
    particles: usize,
    /// Surface pressure (Pa).
    #[arg(long, value_name = "PA", default_value_t = 1e5)]
    surface_pressure: f64,
    /// Surface temperature (K).
    #[arg(long, value_name = "K", default_value_t = 2000.0)]
    surface_temperature: f64,
    /// Surface density (kg/m³); with --surface-energy replaces pressure and temperature.
    #[arg(long, value_name = "KG_M3", requires = "surface_energy")]
    surface_density: Option<f64>,
    /// Surface specific internal energy (J/kg); with --surface-density.
    #[arg(long, value_name = "J_KG", requires = "surface_density")]
    surface_energy: Option<f64>,
    /// Particle placement.
    #[arg(long, value_enum, default_value_t = Method::Ballic, requires = "out")]
    method: Method,
    /// Lattice only: uniform u (the profile's mass-weighted mean) instead of u(r).
    #[arg(long, requires = "out")]
    lattice_uniform_energy: bool,
    /// Put one particle at the centre.
    #[arg(long, requires = "out")]
    central_particle: bool,
    /// BALLIC only: how the centre inside the finer shells is filled; `lattice` puts a
    /// close-packed ball in place of the shells of at most 192 particles (`src/ic/centre.rs`).
    #[arg(long, value_enum, default_value_t = Centre::Shells, requires = "out")]
    centre: Centre,
    /// BALLIC only: move each shell outside the core (by at most 0.45 of its gap to the shells
    /// beside it) so that its mean SPH density (Wendland C2, 80 neighbours) matches the model:
    /// no shell-to-shell density oscillation, but a larger first kick in an equilibrium run.
    #[arg(long, conflicts_with = "balance_forces", requires = "out")]
    tune_radii: bool,
    /// BALLIC only: move each shell below the outermost three radially until the engine's
    /// net radial force on it (tree gravity, SPH pressure with the free-surface correction,
    /// or the interface scheme's with --density evolved) vanishes: a quieter start for an
    /// equilibrium run. Up to 30 force evaluations.
    #[arg(long, requires = "out")]
    balance_forces: bool,
    /// The density the run will use, whose forces --balance-forces balances and --relax-s
    /// relaxes under: summation (eq. 7) or evolved (the interface scheme).
    #[arg(long, value_enum, default_value = "summation", requires = "run_forces")]
    density: DensityEstimate,
    /// Move every particle (those at the surface only along it, none out of its layer) until
    /// the interior's SPH density (Wendland C2, 80 neighbours) matches the model: the
    /// quietest density, at one density evaluation an iteration, up to 40. Any --method.
    #[arg(long, conflicts_with_all = ["balance_forces", "tune_radii"], requires = "out")]
    match_density: bool,
    /// Last, run the particles for this long (s) under the engine's forces (those of
    /// --density), damped on the shortest kernel sound-crossing time H/c, in rounds of two
    /// such times; after each round every particle is stopped and given the profile's state
    /// at its radius. The arrangement settles into equilibrium with the profile's state: an
    /// evolved density that then stays on the profile at the centre (1e5 Earth: 1200 s,
    /// about 4 min on two cores).
    #[arg(long, value_name = "SECONDS", requires = "out")]
    relax_s: Option<f64>,
    /// After balancing or matching, move every particle towards where the engine's force on
    /// it vanishes (those of --density), for this many force evaluations: a coarse radial
    /// step from the linearised hydrostatic equation (the planet's breathing mode) and a
    /// particle-scale step, with u on each layer's isentrope at the particle's density
    /// (`src/ic/settle.rs`; 8 on a 1e5 Earth, ~5.5 s on two cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..), requires = "out")]
    settle_iterations: Option<u64>,
    /// Seed of the shell rotations and random placements.
    #[arg(long, default_value_t = 1, requires = "out")]
    seed: u64,
    /// Radial integration steps of the hydrostatic solver.
    #[arg(long, default_value_t = 4000)]
    radial_steps: usize,
    /// Initial-conditions file to write (HDF5).
    #[arg(long, value_name = "FILE.h5")]
    out: Option<PathBuf>,
    /// Layout of --out.
    #[arg(long, value_enum, default_value_t = Format::Gi, requires = "out")]
    format: Format,
    /// Write the profile table (r_m, m_kg, rho_kg_m3, P_Pa, u_J_kg, T_K, material) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    profile_out: Option<PathBuf>,
    /// Draw ρ(r), P(r), T(r) to this PNG.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// TOML file of user-defined materials.
    #[arg(long, value_name = "FILE")]
    materials_file: Option<PathBuf>,
}

fn parse_layer(table: &MaterialTable, s: &str) -> anyhow::Result<LayerSpec> {
    let parts: Vec<&str> = s.split(':').collect();
    if !(2..=3).contains(&parts.len()) {
        bail!("--layer '{s}': expected MATERIAL:MASS_FRACTION[:THERMAL]");
    }
    let material = table.by_name(parts[0])?.clone();
    let mass_fraction: f64 = parts[1]
        .parse()
        .with_context(|| format!("--layer '{s}': '{}' is not a mass fraction", parts[1]))?;
    let thermal: Thermal = parts
        .get(2)
        .copied()
        .unwrap_or("isentropic")
        .parse()
        .map_err(|e| anyhow::anyhow!("--layer '{s}': {e}"))?;
    Ok(LayerSpec {
        material,
        mass_fraction,
        thermal,
    })
}

pub fn run(args: PlanetArgs) -> anyhow::Result<()> {
    let table = super::load_materials(args.materials_file.as_deref())?;
    let layers = args
        .layers
        .iter()
        .map(|l| parse_layer(&table, l))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if !(args.mass.is_finite() && args.mass > 0.0) {
        bail!("--mass must be > 0 Earth masses, got {}", args.mass);
    }
    let surface = match (args.surface_density, args.surface_energy) {
        (Some(density_kg_m3), Some(energy_j_kg)) => Surface::DensityEnergy {
            density_kg_m3,
            energy_j_kg,
        },
        _ => Surface::PressureTemperature {
            pressure_pa: args.surface_pressure,
            temperature_k: args.surface_temperature,
        },
    };
    let spec = PlanetSpec {
        layers,
        mass_kg: args.mass * EARTH_MASS_KG,
        surface,
        radial_steps: args.radial_steps,
    };
    let pb = super::spinner("solving hydrostatic equilibrium");
    let planet = solve(&spec)?;
    pb.finish_and_clear();
    for w in &planet.warnings {
        eprintln!("warning: {w}");
    }
    let prof = &planet.profile;
    println!(
        "planet: M = {:.6e} kg ({} M⊕), R = {:.6e} m, ρ_c = {:.1} kg/m^3, P_c = {:.4e} Pa, T_c = {:.0} K, P_s = {:.4e} Pa, mass closure {:.1e}",
        prof.mass_kg(),
        args.mass,
        prof.radius_m(),
        prof.rho_kg_m3[0],
        prof.p_pa[0],
        prof.t_k[0],
        planet.surface_pressure_pa,
        planet.central_mass_residual
    );
    let name = |id: i32| {
        table
            .by_id(id)
            .map(|m| m.name().to_string())
            .unwrap_or_else(|_| id.to_string())
    };
    if let Some(path) = &args.profile_out {
        prof.write_csv(path, name)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "{} M⊕ planet: R = {:.0} km",
            args.mass,
            prof.radius_m() / 1e3
        );
        gi_analysis::plot::profile::draw_profile(path, prof, &title)?;
        eprintln!("wrote {}", path.display());
    }
    let Some(out) = &args.out else {
        return Ok(());
    };
    if args.balance_forces && args.method != Method::Ballic {
        let method = clap::ValueEnum::to_possible_value(&args.method).map_or_else(
            || format!("{:?}", args.method),
            |v| v.get_name().to_string(),
        );
        bail!("--balance-forces moves BALLIC shells; --method {method} has none");
    }
    let pb = super::spinner("placing particles");
    let opts = IcOptions {
        method: args.method,
        particles: args.particles,
        seed: args.seed,
        central_particle: args.central_particle,
        centre: args.centre,
        lattice_uniform_energy: args.lattice_uniform_energy,
        tune_radii: args.tune_radii,
        first_id: 0,
    };
    let physics = Physics {
        density: args.density,
        ..Physics::default()
    };
    let refine = Refinement {
        balance_forces: args.balance_forces.then_some(physics),
        match_density: args.match_density,
        relax: args.relax_s.map(|duration_s| RelaxFor {
            physics,
            duration_s,
        }),
        settle: args.settle_iterations.map(|n| SettleFor {
            physics,
            iterations: n as usize,
        }),
    };
    let Realisation {
        particles,
        report,
        balance,
        matched,
        settled,
        relaxed,
    } = realise(prof, &opts, refine, &table, |stage| {
        pb.set_message(match stage {
            Stage::Placing => "placing particles".to_string(),
            Stage::Balancing => "balancing the shells' radial forces".to_string(),
            Stage::Matching { iteration: 0, .. } => "matching the density".to_string(),
            Stage::Matching { iteration, scatter } => format!(
                "matching the density: iteration {iteration}/{MATCH_ITERATIONS}, interior scatter {:.3} %",
                100.0 * scatter
            ),
            Stage::Settling => "settling every particle on the engine's forces".to_string(),
            Stage::Relaxing => "relaxing with the profile's state held".to_string(),
        })
    })?;
    pb.set_message(format!("writing {}", out.display()));
    let snap = write_initial_conditions(particles, prof, &table, out, args.format)?;
    pb.finish_and_clear();
    println!(
        "particles: {} ({:?}), m = {:.6e} kg each, {} shells; wrote {}",
        snap.particles.len(),
        args.method,
        report.particle_mass_kg,
        report.shells.len(),
        out.display()
    );
    if let Some(c) = &report.lattice_centre {
        println!(
            "  centre: {} particles on a face-centred cubic lattice, {:.1} km between neighbours",
            c.particles,
            c.cube_side_m / std::f64::consts::SQRT_2 / 1e3
        );
    }
    if let Some(t) = &report.radii {
        println!(
            "  shell radii tuned on the SPH density: {} shells, spread of their mean ρ_SPH/ρ_model {:.3} % → {:.3} %{}",
            t.tuned_shells,
            100.0 * t.scatter_before,
            100.0 * t.scatter_after,
            if t.shells_at_bound > 0 {
                format!(
                    " ({} shells stopped at the largest move, {} of their room)",
                    t.shells_at_bound,
                    crate::ic::RADII_MAX_SHIFT
                )
            } else {
                String::new()
            }
        );
    }
    if let Some(b) = &balance {
        println!(
            "  shell radii balanced on the net radial force in {} iterations: ⟨a_r⟩/g RMS {:.4} → {:.4}, largest {:.3} → {:.3}",
            b.iterations, b.rms_before, b.rms_after, b.max_before, b.max_after
        );
    }
    if let Some(m) = &matched {
        println!(
            "  particles matched to the model density in {} iterations ({} steps undone): scatter of ρ_SPH/ρ_model over {} particles {:.3} % → {:.3} %, largest {:.2} % → {:.2} %{}",
            m.iterations,
            m.rejected,
            m.matched_particles,
            100.0 * m.std_before,
            100.0 * m.std_after,
            100.0 * m.max_before,
            100.0 * m.max_after,
            if m.clamped_moves > 0 {
                format!(", {} moves cut back to the particle's layer", m.clamped_moves)
            } else {
                String::new()
            }
        );
    }
    if let Some(s) = &settled {
        let first = s.residual_m_s.first().copied().unwrap_or(f64::NAN);
        let last = s.residual_m_s.last().copied().unwrap_or(f64::NAN);
        println!(
            "  settled in {} force evaluations: RMS |a| H/c {:.2} → {:.2} m/s, coarse radial steps {}",
            s.iterations,
            first,
            last,
            s.coarse_step_m
                .iter()
                .map(|x| format!("{:.0}", x / 1e3))
                .collect::<Vec<_>>()
                .join(", ")
                + " km"
        );
    }
    if let Some(r) = &relaxed {
        let first = |v: &[f64]| v.first().copied().unwrap_or(f64::NAN);
        let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
        println!(
            "  relaxed for {} rounds of {:.1} s (damping timescale {:.1} s): at the last round's end v_RMS {:.2} m/s, largest |ρ/ρ_profile − 1| {:.3} % (first round: {:.2} m/s, {:.3} %)",
            r.rounds,
            r.round_s,
            r.damping_timescale_s,
            last(&r.v_rms_m_s),
            100.0 * last(&r.density_change),
            first(&r.v_rms_m_s),
            100.0 * first(&r.density_change),
        );
        if r.outside_layer > 0 {
            eprintln!(
                "warning: relaxation: {} particles ended outside their layer's radial range (beyond the surface or across an interface) and were given its nearest state",
                r.outside_layer
            );
        }
    }
    for (id, err) in &report.layer_mass_error_kg {
        println!(
            "  layer {}: particle mass − model mass = {err:+.3e} kg",
            name(*id)
        );
        let rows = prof.layer_rows(*id);
        let layer_mass = prof.m_kg[rows.end - 1] - prof.m_kg[rows.start];
        if (err / layer_mass).abs() > 0.01 {
            eprintln!(
                "warning: layer {}: its particles carry {:+.1} % more mass than the model layer: too few particles for a layer this thin (each shell holds 12 n_side² particles)",
                name(*id),
                100.0 * err / layer_mass
            );
        }
    }
    Ok(())
}

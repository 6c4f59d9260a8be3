//! `gi analyze bound|disc|log|slabs`: what a snapshot (or every snapshot of a run) says about
//! the remnants, the collision's outcome and the disc, and what a run's log says. bound, disc and log work on gi snapshots and SWIFT
//! planetary snapshots alike (through gi-analysis only); slabs (in `super::slabs`) also
//! reads the scene stored in a gi run and solves the jump with gi's EOS.

use super::read_snapshot;
use anyhow::Context;
use gi_analysis::bound::{BoundOptions, FateMasses, OriginRule, Remnant, RemnantRadius};
use gi_analysis::clumps::DEFAULT_LINKING;
use gi_analysis::composition::Composition;
use gi_analysis::disc::{self, DiscDefinition, DiscOptions};
use gi_analysis::impact::{ImpactAnalysis, LossFate, TimelineRow};
use gi_analysis::outcome::{MutualOrbit, Outcome};
use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::Snapshot;
use gi_analysis::surface::DEFAULT_SURFACE_FRACTION;
use std::path::{Path, PathBuf};

/// Analyse snapshots and runs: remnants and outcome, disc, log, slabs.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// The largest and second-largest remnants (mass, radius measured from the density
    /// profile, spin), their mutual orbit, the collision regime (Leinhardt & Stewart 2012)
    /// with the numbers that decide it, the angular momentum in L_EM, and the remnant,
    /// orbiting and escaping mass per material and per body of origin. Given a run
    /// directory: these for every snapshot, against time (with the second remnant's distance
    /// and whether it is bound), and each second remnant the run loses, with what its last
    /// orbit says of it: the first collision, a re-impact, or a clump that disperses.
    ///
    /// Iterative criterion: start from the most massive friends-of-friends clump; with its
    /// mass M and centre of mass, a particle is escaping if its two-body energy about M is
    /// ≥ 0, remnant if bound with periapsis inside the remnant radius, orbiting otherwise;
    /// repeat until no particle changes class. The radius is that of the remnant's material
    /// inside the first shell whose density falls below --surface-fraction of its
    /// outer-mantle density (or a sphere at --remnant-density). The second remnant is found
    /// the same way among the rest.
    Bound {
        #[command(flatten)]
        common: Common,
    },
    /// The disc: mass, angular momentum, j(r) against Keplerian, scale height and its ratio
    /// to the mean radius, mean temperature (K, where the snapshot carries temperatures),
    /// predicted satellite mass (Ida et al. 1997; Salmon & Canup 2012), vapour fraction, and what
    /// every class is made of (by material and origin; the disc's impactor fraction and
    /// δf_T). Given a run directory: the disc of every snapshot, against time.
    Disc {
        #[command(flatten)]
        common: Common,
        /// Which particles are the disc: `periapsis` (default), bound material whose
        /// periapsis lies outside the planet's measured radius (Canup 2004), which holds for
        /// planets with warm surfaces; `density`, the paper's bound material with density
        /// below its material's ρ0, made for planets whose surface density is ρ0 (it counts a
        /// warm planet's own surface layer as disc).
        #[arg(long, value_enum, default_value_t = Definition::Periapsis)]
        definition: Definition,
        /// Radial bins of the j(r) profile.
        #[arg(long, default_value_t = 20)]
        bins: usize,
        /// Draw j(r) against the Keplerian curve and the scale height to this PNG (for a run
        /// directory: every quantity against time).
        #[arg(long, value_name = "FILE.png")]
        plot: Option<PathBuf>,
        /// Another snapshot whose disc is reported too and drawn beside the first in --plot's
        /// figure, each against its own planet's Keplerian j (the paper's Fig. 11: ISPH's disc
        /// against classic SPH's at one time); after a run directory, another run directory,
        /// whose series is drawn in the same panels (disc mass, flatness and temperature of
        /// both runs against time); repeat for more.
        #[arg(long, value_name = "SNAPSHOT|DIR", requires = "plot")]
        compare: Vec<PathBuf>,
    },
    /// The conserved quantities of runs: v_RMS = √(2 E_kin/M), the energy drift against
    /// time and how far the centre of mass's velocity |p − p_0|/M (m/s) moved, from each
    /// run's log.csv (M from its first snapshot); with --plot, v_RMS(t) of
    /// every run in one figure against the 50 m/s "relaxed" bound (the paper's Fig. 2).
    Log {
        /// Run directories (log.csv and snap_*.h5).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Draw v_RMS(t) of every run to this PNG.
        #[arg(long, value_name = "FILE.png")]
        plot: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// A colliding-slabs run against the Rankine–Hugoniot jump solved with the same EOS:
    /// the shocked density (kg/m³), pressure (Pa) and energy (J/kg) near the axis, between
    /// the wall-heated contact and the front, and the fronts' speed (m/s, lab frame) fitted
    /// through every snapshot before the fronts near the slabs' back surfaces.
    Slabs {
        /// The run directory (snap_*.h5; the scene is read from them).
        run: PathBuf,
        /// Draw ρ, P and u along the axis in the measured snapshot against the jump.
        #[arg(long, value_name = "FILE.png")]
        plot: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Definition {
    Periapsis,
    Density,
}

#[derive(Debug, clap::Args)]
struct Common {
    /// Snapshot (gi or SWIFT), or a run directory of snap_*.h5 for a time series.
    snapshot: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Mean density of each remnant (kg/m³) that sets its radius, instead of measuring it.
    #[arg(long, value_name = "KG_M3")]
    remnant_density: Option<f64>,
    /// A remnant's surface is the first shell whose density falls below this fraction of
    /// its outer-mantle density (the mean density between 80 % and 90 % of its mass).
    #[arg(long, default_value_t = DEFAULT_SURFACE_FRACTION)]
    surface_fraction: f64,
    /// Which particle IDs were the impactor's, for files whose IDs do not say (SWIFT's):
    /// FROM..TO (TO excluded), FROM.., or @FILE listing IDs and ranges. Default: gi's
    /// convention, body k has IDs from k·1e12.
    #[arg(long, value_name = "FROM..TO|@FILE", value_parser = super::parse_origin)]
    impactor_ids: Option<OriginRule>,
    /// Friends-of-friends linking length as a fraction of the kernel support H.
    #[arg(long, default_value_t = DEFAULT_LINKING)]
    linking: f64,
}

impl Common {
    fn options(&self) -> anyhow::Result<BoundOptions> {
        let radius = match self.remnant_density {
            Some(rho) => {
                anyhow::ensure!(
                    rho.is_finite() && rho > 0.0,
                    "--remnant-density must be > 0 kg/m³, got {rho}"
                );
                RemnantRadius::MeanDensity { density_kg_m3: rho }
            }
            None => {
                let f = self.surface_fraction;
                anyhow::ensure!(
                    f > 0.0 && f <= 1.0,
                    "--surface-fraction must lie in (0, 1], got {f}"
                );
                RemnantRadius::Measured {
                    surface_fraction: f,
                }
            }
        };
        anyhow::ensure!(
            self.linking.is_finite() && self.linking > 0.0,
            "--linking must be > 0, got {}",
            self.linking
        );
        Ok(BoundOptions {
            radius,
            linking: self.linking,
            origin: self.impactor_ids.clone().unwrap_or_default(),
            ..BoundOptions::default()
        })
    }
}

/// v_RMS bound of a relaxed planet (m/s), the paper's.
const RELAXED_V_RMS_M_S: f64 = 50.0;

fn run_logs(runs: &[PathBuf], plot: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let mut series = Vec::new();
    let mut rows = Vec::new();
    for dir in runs {
        let summary = RunDir::new(dir).summary()?;
        rows.push(serde_json::json!({
            "run": dir.display().to_string(),
            "end_time_s": summary.end_time_s,
            "steps": summary.steps,
            "v_rms_max_m_s": summary.v_rms_max_m_s,
            "v_rms_end_m_s": summary.v_rms_end_m_s,
            "energy_drift_end": summary.energy_drift_end,
            "com_velocity_change_max_m_s": summary.com_velocity_change_max_m_s,
            "com_velocity_change_end_m_s": summary.com_velocity_change_end_m_s,
        }));
        series.push(gi_analysis::plot::series::Series {
            label: dir.display().to_string(),
            points: summary.v_rms_m_s,
        });
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        for r in &rows {
            println!(
                "{}: t = {:.1} h after {} steps, v_RMS max {:.2} m/s, at the end {:.2} m/s, energy drift {:+.3e}, centre-of-mass velocity moved {:.3} m/s (largest {:.3} m/s)",
                r["run"].as_str().unwrap_or(""),
                r["end_time_s"].as_f64().unwrap_or(0.0) / 3600.0,
                r["steps"],
                r["v_rms_max_m_s"].as_f64().unwrap_or(0.0),
                r["v_rms_end_m_s"].as_f64().unwrap_or(0.0),
                r["energy_drift_end"].as_f64().unwrap_or(0.0),
                r["com_velocity_change_end_m_s"].as_f64().unwrap_or(0.0),
                r["com_velocity_change_max_m_s"].as_f64().unwrap_or(0.0)
            );
        }
    }
    if let Some(path) = plot {
        gi_analysis::plot::series::draw_series(
            path,
            "RMS velocity of the particles",
            "v_RMS (m/s)",
            &series,
            Some((RELAXED_V_RMS_M_S, "50 m/s: relaxed")),
        )?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

pub fn run(args: AnalyzeArgs) -> anyhow::Result<()> {
    match args.what {
        What::Log { runs, plot, json } => run_logs(&runs, plot.as_deref(), json),
        What::Slabs { run, plot, json } => super::slabs::run(&run, plot.as_deref(), json),
        What::Bound { common } => {
            impact(&common, &DiscOptions::default(), (None, &[]), Report::Bound)
        }
        What::Disc {
            common,
            definition,
            bins,
            plot,
            compare,
        } => {
            anyhow::ensure!(bins > 0, "--bins must be at least 1");
            let disc = DiscOptions {
                definition: match definition {
                    Definition::Density => DiscDefinition::Density,
                    Definition::Periapsis => DiscDefinition::Periapsis,
                },
                bins,
                origin: common.options()?.origin,
            };
            impact(&common, &disc, (plot.as_deref(), &compare), Report::Disc)
        }
    }
}

/// Which report `gi analyze` prints.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Report {
    Bound,
    Disc,
}

/// `gi analyze bound|disc` on a snapshot or, for a directory, on each of its snapshots; with
/// `plot` a figure, with the discs of the snapshots `compare` beside the first.
fn impact(
    common: &Common,
    disc: &DiscOptions,
    (plot, compare): (Option<&Path>, &[PathBuf]),
    report: Report,
) -> anyhow::Result<()> {
    let path = &common.snapshot;
    // Snapshots are compared with snapshots, runs with runs.
    if let Some(other) = compare.iter().find(|p| p.is_dir() != path.is_dir()) {
        anyhow::bail!(
            "--compare takes {} like {}, and {} is {}",
            if path.is_dir() {
                "run directories"
            } else {
                "snapshots"
            },
            path.display(),
            other.display(),
            if other.is_dir() {
                "a run directory"
            } else {
                "a snapshot"
            },
        );
    }
    if path.is_dir() {
        return timelines(common, disc, (plot, compare), report);
    }
    let opts = common.options()?;
    let (mut discs, mut json) = (Vec::new(), Vec::new());
    for path in std::iter::once(path).chain(compare) {
        let snap = read_snapshot(path)?;
        let a = gi_analysis::impact::analyse(&snap, &opts, disc);
        match (report, common.json) {
            (Report::Bound, true) => json.push(serde_json::json!({
                "time_s": a.time_s,
                "bound": a.bound,
                "outcome": a.outcome,
            })),
            (Report::Disc, true) => json.push(serde_json::to_value(&a.disc)?),
            (Report::Bound, false) => print_bound(path, &snap, &a),
            (Report::Disc, false) => print_disc(path, &snap, &a.disc),
        }
        discs.push((
            format!("{} at t = {:.2} h", path.display(), snap.time_s / 3600.0),
            a.disc,
        ));
    }
    // One snapshot's report alone, several (--compare) as an array in their order.
    match json.as_slice() {
        [] => {}
        [one] => println!("{}", serde_json::to_string_pretty(one)?),
        _ => println!("{}", serde_json::to_string_pretty(&json)?),
    }
    if let Some(png) = plot {
        let title = match discs.as_slice() {
            [(only, _)] => format!("disc of {only}"),
            _ => "discs".to_string(),
        };
        let labelled: Vec<(&str, &gi_analysis::disc::DiscReport)> =
            discs.iter().map(|(l, d)| (l.as_str(), d)).collect();
        gi_analysis::plot::disc::draw_discs(png, &labelled, &title)
            .with_context(|| "drawing the disc")?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}

/// `gi analyze bound|disc` on run directories: every snapshot of the run `common` names
/// and of the runs `compare`, each run's table (or JSON) in turn, and with `plot` one figure
/// of every run against time.
fn timelines(
    common: &Common,
    disc: &DiscOptions,
    (plot, compare): (Option<&Path>, &[PathBuf]),
    report: Report,
) -> anyhow::Result<()> {
    let opts = common.options()?;
    let dirs: Vec<&PathBuf> = std::iter::once(&common.snapshot).chain(compare).collect();
    let mut runs = Vec::new();
    for dir in &dirs {
        let rows = gi_analysis::impact::timeline_read_by(dir, &opts, disc, super::read_snapshot)?;
        if !common.json {
            print_timeline(dir, &rows, report);
        }
        runs.push((dir.display().to_string(), rows));
    }
    if common.json {
        // One run's rows alone, several runs' as an array of {run, rows} in their order.
        let json = match runs.as_slice() {
            [(_, rows)] => serde_json::to_value(rows)?,
            _ => serde_json::Value::Array(
                runs.iter()
                    .map(|(run, rows)| Ok(serde_json::json!({ "run": run, "rows": rows })))
                    .collect::<anyhow::Result<_>>()?,
            ),
        };
        println!("{}", serde_json::to_string_pretty(&json)?);
    }
    if let Some(png) = plot {
        let title = match runs.as_slice() {
            [(run, _)] => format!("{run}: the impact against time"),
            _ => "the impacts against time".to_string(),
        };
        let labelled: Vec<(&str, &[TimelineRow])> = runs
            .iter()
            .map(|(l, r)| (l.as_str(), r.as_slice()))
            .collect();
        gi_analysis::plot::timeline::draw_timelines(png, &title, &labelled)
            .with_context(|| "drawing the time series")?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}

const EARTH_MASS_KG: f64 = 5.972e24;
const LUNAR_MASS_KG: f64 = 7.342e22;

fn fate_row(label: &str, f: &FateMasses) {
    println!(
        "  {label:<16} remnant {:.4e} kg  second {:.4e} kg  orbiting {:.4e} kg  escaping {:.4e} kg",
        f.remnant_kg, f.second_remnant_kg, f.orbiting_kg, f.escaping_kg
    );
}

fn body_name(body: u64) -> String {
    match body {
        0 => "target".to_string(),
        1 => "impactor".to_string(),
        k => format!("body {k}"),
    }
}

fn material_name(snap: &Snapshot, id: i32) -> String {
    snap.materials
        .by_id(id)
        .map_or_else(|_| id.to_string(), |m| format!("{} ({id})", m.name()))
}

fn print_remnant(label: &str, r: &Remnant) {
    let radius = match r.measured_radius {
        Some(m) => format!(
            "R = {:.1} km (where its density falls below {} × its outer mantle's {:.0} kg/m³)",
            r.radius_m / 1e3,
            m.surface_fraction,
            m.outer_mantle_density_kg_m3
        ),
        None => format!("R = {:.1} km", r.radius_m / 1e3),
    };
    println!(
        "{label}: M = {:.5e} kg ({:.4} M⊕), {radius}, {} particles, centre {:?} m, velocity {:?} m/s; {} iterations{}",
        r.mass_kg,
        r.mass_kg / EARTH_MASS_KG,
        r.particles,
        r.centre_m.map(|c| c.round()),
        r.velocity_m_s.map(|c| (c * 1e3).round() / 1e3),
        r.iterations,
        if r.converged { "" } else { " (NOT converged)" }
    );
}

/// A duration in hours, fixed-point unless it is huge (the spin of a body barely turning).
fn hours(s: f64) -> String {
    let h = s / 3600.0;
    if h.abs() < 1e4 {
        format!("{h:.3}")
    } else {
        format!("{h:.3e}")
    }
}

fn print_outcome(o: &Outcome) {
    let ratio = |x: Option<f64>| x.map_or("unknown".to_string(), |v| format!("{v:.4}"));
    println!(
        "regime: {} (M_lr/M_tot = {:.4}, M_lr/M_target = {}, M_slr/M_impactor = {}, escaping {:.3e} of M_tot)",
        o.regime.as_str(),
        o.largest_fraction,
        ratio(o.largest_over_target),
        ratio(o.second_over_impactor),
        o.escaping_fraction
    );
    if let Some(m) = o.mutual_orbit {
        println!(
            "mutual orbit: separation {:.1} km, relative speed {:.1} m/s, specific energy {:.4e} J/kg ({}), periapsis {:.1} km against R_lr + R_slr = {:.1} km",
            m.separation_m / 1e3,
            m.relative_speed_m_s,
            m.specific_energy_j_kg,
            boundness(&m),
            m.periapsis_m / 1e3,
            m.contact_distance_m / 1e3
        );
    }
    if let Some(s) = o.spin {
        println!(
            "spin of the largest remnant: period {} h, L = {:.4e} kg m²/s, I = {:.4e} kg m²",
            hours(s.period_s),
            s.angular_momentum_kg_m2_s,
            s.moment_of_inertia_kg_m2
        );
    }
    println!(
        "angular momentum: largest remnant and what orbits it {:.4e} kg m²/s ({:.3} L_EM), all particles {:.4e} kg m²/s ({:.3} L_EM)",
        o.bound_angular_momentum_kg_m2_s,
        o.bound_angular_momentum_l_em,
        o.total_angular_momentum_kg_m2_s,
        o.total_angular_momentum_l_em
    );
}

fn print_bound(path: &Path, snap: &Snapshot, a: &ImpactAnalysis) {
    let b = &a.bound;
    println!(
        "{}: t = {:.1} s ({:.2} h), {} particles",
        path.display(),
        snap.time_s,
        snap.time_s / 3600.0,
        snap.particles.len()
    );
    print_remnant("largest remnant", &b.largest);
    match &b.second {
        Some(s) => print_remnant("second remnant", s),
        None => println!("second remnant: none"),
    }
    for c in &b.falling {
        println!(
            "falling back (counted in the largest remnant): M = {:.4e} kg, {} particles, {:.1} km from its centre, radial speed {:+.1} m/s",
            c.mass_kg,
            c.particles,
            c.distance_m / 1e3,
            c.radial_speed_m_s
        );
    }
    println!(
        "orbiting {:.4e} kg ({:.3} lunar masses), escaping {:.4e} kg",
        b.totals.orbiting_kg,
        b.totals.orbiting_kg / LUNAR_MASS_KG,
        b.totals.escaping_kg
    );
    print_outcome(&a.outcome);
    println!("by material:");
    for (id, f) in &b.by_material {
        fate_row(&material_name(snap, *id), f);
    }
    println!("by origin:");
    for (body, f) in &b.by_origin {
        fate_row(&body_name(*body), f);
    }
}

fn print_composition(snap: &Snapshot, c: &Composition) {
    println!("composition:");
    for (class, m) in &c.classes {
        let materials: Vec<String> = m
            .by_material_kg
            .iter()
            .map(|(id, kg)| format!("{} {kg:.3e}", material_name(snap, *id)))
            .collect();
        let origins: Vec<String> = m
            .by_origin_kg
            .iter()
            .map(|(body, kg)| format!("{} {kg:.3e}", body_name(*body)))
            .collect();
        println!(
            "  {:<15} {:.4e} kg; by material: {}; by origin: {}",
            format!("{class:?}"),
            m.total_kg,
            materials.join(", "),
            origins.join(", ")
        );
    }
    let show = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v:+.4}"));
    println!(
        "disc impactor fraction {}, δf_T (disc silicate against the planet's mantle) {}",
        c.disc_impactor_fraction
            .map_or("none".to_string(), |v| format!("{v:.4}")),
        show(c.delta_f_t)
    );
}

fn print_disc(path: &Path, snap: &Snapshot, d: &disc::DiscReport) {
    println!(
        "{}: t = {:.2} h, disc by the {} definition",
        path.display(),
        snap.time_s / 3600.0,
        match d.definition {
            DiscDefinition::Periapsis => "periapsis",
            DiscDefinition::Density => "density (ρ < ρ0)",
        }
    );
    println!(
        "planet: M_p = {:.5e} kg ({:.4} M⊕), R_p = {:.1} km, Roche radius {:.1} km",
        d.planet_mass_kg,
        d.planet_mass_kg / EARTH_MASS_KG,
        d.planet_radius_m / 1e3,
        d.roche_radius_m / 1e3
    );
    println!(
        "disc: M_D = {:.4e} kg ({:.3} lunar masses), L_D = {:.4e} kg m²/s, L_D/M_D = {:.4e} m²/s, RMS height {:.1} km",
        d.disc_mass_kg,
        d.disc_mass_kg / LUNAR_MASS_KG,
        d.disc_angular_momentum_kg_m2_s,
        d.disc_specific_angular_momentum_m2_s,
        d.scale_height_m / 1e3
    );
    println!(
        "disc shape: mean radius {:.1} km, RMS height / mean radius {:.4}; mean temperature {}",
        d.mean_radius_m / 1e3,
        d.aspect_ratio,
        d.mean_temperature_k
            .map_or("not in the file".to_string(), |t| format!("{t:.0} K"))
    );
    for (source, m) in [
        (disc::IDA_1997.source, d.predicted_satellite_mass_kg),
        (
            disc::SALMON_CANUP_2012.source,
            d.predicted_satellite_mass_sc12_kg,
        ),
    ] {
        println!(
            "predicted satellite mass, {source}: {m:.4e} kg ({:.3} lunar masses){}",
            m / LUNAR_MASS_KG,
            if m < 0.0 {
                ": negative, no satellite outside the Roche limit"
            } else {
                ""
            }
        );
    }
    match (d.vapour_fraction, d.partial_vapour_fraction) {
        (Some(full), Some(partial)) => println!(
            "vapour: {full:.4} of the disc's Tillotson mass at or above u_s', {partial:.4} at or above u_s"
        ),
        _ => println!(
            "vapour: not measured (no disc mass is a Tillotson material, and SESAME-style tables carry no phase)"
        ),
    }
    print_composition(snap, &d.composition);
    println!(
        "{:>12} {:>12} {:>12} {:>14} {:>14} {:>8} {:>12}",
        "r_in_km", "r_out_km", "mass_kg", "j_m2_s", "j_kepler_m2_s", "j/j_K", "height_km"
    );
    for b in &d.profile {
        println!(
            "{:>12.1} {:>12.1} {:>12.4e} {:>14.5e} {:>14.5e} {:>8.3} {:>12.1}",
            b.r_inner_m / 1e3,
            b.r_outer_m / 1e3,
            b.mass_kg,
            b.j_m2_s,
            b.j_kepler_m2_s,
            b.j_m2_s / b.j_kepler_m2_s,
            b.scale_height_m / 1e3
        );
    }
}

fn boundness(o: &MutualOrbit) -> &'static str {
    if o.bound {
        "bound"
    } else {
        "unbound"
    }
}

/// Each second remnant the run lost between two snapshots, and what its last orbit makes of it.
fn print_second_remnant_losses(rows: &[TimelineRow]) {
    for l in gi_analysis::impact::second_remnant_losses(rows) {
        let orbit = l.orbit.map_or(String::new(), |o| {
            format!(
                ", {} with periapsis {:.1} km against R_lr + R_slr = {:.1} km",
                boundness(&o),
                o.periapsis_m / 1e3,
                o.contact_distance_m / 1e3
            )
        });
        let fate = match l.fate {
            LossFate::Reimpacted => "re-impacted",
            LossFate::Collided => "collided",
            LossFate::Gone => "gone (dispersed, escaping, or no longer found)",
        };
        println!(
            "second remnant of {:.4e} kg, last seen at {:.3} h{orbit}: {fate} by {:.3} h",
            l.mass_kg,
            l.last_seen_s / 3600.0,
            l.gone_s / 3600.0
        );
    }
}

fn print_timeline(dir: &Path, rows: &[TimelineRow], report: Report) {
    println!("{}: {} snapshots", dir.display(), rows.len());
    let name = |r: &TimelineRow| {
        r.snapshot
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned())
    };
    match report {
        Report::Bound => {
            println!(
                "{:>14} {:>9} {:>12} {:>12} {:>12} {:>12} {:>9} {:>12} {:>12} {:>12} {:>10} {:>9}  regime",
                "snapshot",
                "t_h",
                "M_lr_kg",
                "R_lr_km",
                "M_slr_kg",
                "d_slr_km",
                "slr",
                "orbiting_kg",
                "escaping_kg",
                "falling_kg",
                "spin_h",
                "L_L_EM"
            );
            for r in rows {
                let (distance, orbit) = r
                    .mutual_orbit
                    .map_or((f64::NAN, "-"), |o| (o.separation_m / 1e3, boundness(&o)));
                println!(
                    "{:>14} {:>9.3} {:>12.4e} {:>12.1} {:>12.4e} {:>12.1} {:>9} {:>12.4e} {:>12.4e} {:>12.4e} {:>10} {:>9.4}  {}",
                    name(r),
                    r.time_s / 3600.0,
                    r.largest_mass_kg,
                    r.largest_radius_m / 1e3,
                    r.second_mass_kg,
                    distance,
                    orbit,
                    r.orbiting_mass_kg,
                    r.escaping_mass_kg,
                    r.falling_mass_kg,
                    r.spin_period_s.map_or("none".to_string(), hours),
                    r.bound_angular_momentum_l_em,
                    r.regime.as_str()
                );
            }
            print_second_remnant_losses(rows);
        }
        Report::Disc => {
            println!(
                "{:>14} {:>9} {:>12} {:>12} {:>10} {:>8} {:>8} {:>12} {:>12} {:>12} {:>9} {:>9}",
                "snapshot",
                "t_h",
                "M_D_kg",
                "L_D/M_D",
                "H_km",
                "H/r",
                "T_K",
                "M_s_Ida_kg",
                "M_s_SC12_kg",
                "M_slr_kg",
                "vapour",
                "f_imp"
            );
            for r in rows {
                println!(
                    "{:>14} {:>9.3} {:>12.4e} {:>12.4e} {:>10.1} {:>8.4} {:>8.0} {:>12.4e} {:>12.4e} {:>12.4e} {:>9.4} {:>9.4}",
                    name(r),
                    r.time_s / 3600.0,
                    r.disc_mass_kg,
                    r.disc_specific_angular_momentum_m2_s,
                    r.disc_scale_height_m / 1e3,
                    r.disc_aspect_ratio,
                    r.disc_mean_temperature_k.unwrap_or(f64::NAN),
                    r.satellite_mass_ida_kg,
                    r.satellite_mass_sc12_kg,
                    r.second_mass_kg,
                    r.disc_vapour_fraction.unwrap_or(f64::NAN),
                    r.disc_impactor_fraction.unwrap_or(f64::NAN)
                );
            }
        }
    }
}

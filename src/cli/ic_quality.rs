//! `gi ic-quality`: how quiet a planet's particles are (see `crate::ic::quality`).

use crate::ic::quality::{measure, radial_forces, EstimatorQuality};
use crate::kernel::Kernel;
use gi_analysis::snapshot::Snapshot;
use std::path::PathBuf;

/// Compare the SPH density of every particle with the profile the file records.
///
/// Gather density with the given kernel and neighbour number (the particle itself counted),
/// plain (eq. 7), with the paper's free-surface correction (eqs. 3–6) and with gi's linear
/// one (a geometric surface, a density linear across it), and the densities the file
/// carries (a run's snapshot: what its EOS read). δ = ρ/ρ_model − 1. The two shells on
/// either side of each layer interface are reported.
/// Interior: kernel support inside the planet. Outermost shell: particles within half a
/// spacing of the outermost radius. Radial scatter: standard deviation of the interior shells'
/// mean δ; angular scatter: mean standard deviation within a shell.
#[derive(Debug, clap::Args)]
pub struct IcQualityArgs {
    /// Initial conditions written by `gi planet`, or a snapshot of a run of them (both carry
    /// /Profile).
    file: PathBuf,
    /// Kernel of the density estimate.
    #[arg(long, value_enum, default_value_t = Kernel::WendlandC2)]
    kernel: Kernel,
    /// Neighbours inside each kernel support, the particle itself included.
    #[arg(long, default_value_t = 80)]
    neighbours: usize,
    /// For a snapshot of a run: group the particles by the shells of these initial
    /// conditions (the run's snap_0000.h5), followed by particle ID.
    #[arg(long, value_name = "IC.h5")]
    shells_of: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Draw ρ_SPH and the model against r (the paper's Fig. 4) to this PNG.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// Also compute every particle's acceleration with the engine (tree gravity, hydro with
    /// the paper's free-surface correction) and report each shell's mean radial acceleration
    /// over the model's g: the force a quiet planet must not have (one force evaluation).
    #[arg(long)]
    forces: bool,
}

/// The report, with the radial forces when asked for (JSON: `radial_forces`).
#[derive(serde::Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    quality: &'a crate::ic::quality::QualityReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    radial_forces: Option<crate::ic::quality::RadialForces>,
}

fn print_estimator(name: &str, q: &EstimatorQuality) {
    println!("{name}");
    for (label, s) in [
        ("interior", &q.interior),
        ("outermost shell", &q.outer_shell),
    ] {
        println!(
            "  {label:<16} n = {:>7}  mean {:+.4} %  std {:.4} %  rms {:.4} %  max |δ| {:.4} %",
            s.particles,
            100.0 * s.mean,
            100.0 * s.std,
            100.0 * s.rms,
            100.0 * s.max_abs
        );
    }
    println!(
        "  radial scatter {:.4} %  angular scatter {:.4} %",
        100.0 * q.radial_scatter,
        100.0 * q.angular_scatter
    );
    println!(
        "  outer-shell mass below the model {:.1} %, below ρ0 {:.1} %",
        100.0 * q.outer_mass_below_model,
        100.0 * q.outer_mass_below_rho0
    );
    for (inner, outer) in &q.boundary_shells {
        println!(
            "  interface at {:.0} km: inner shell (material {}) mean {:+.4} %, max |δ| {:.4} %; outer shell (material {}) mean {:+.4} %, max |δ| {:.4} %",
            0.5e-3 * (inner.r_m + outer.r_m),
            inner.material_id,
            100.0 * inner.delta.mean,
            100.0 * inner.delta.max_abs,
            outer.material_id,
            100.0 * outer.delta.mean,
            100.0 * outer.delta.max_abs
        );
    }
}

pub fn run(args: IcQualityArgs) -> anyhow::Result<()> {
    let snap = Snapshot::read(&args.file)?;
    let pb = super::spinner("measuring SPH densities");
    let first = args
        .shells_of
        .as_ref()
        .map(|f| Snapshot::read(f))
        .transpose()?;
    let report = measure(&snap, args.kernel, args.neighbours, first.as_ref())
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.file.display()))?;
    let forces = if args.forces {
        pb.set_message("computing the accelerations");
        Some(
            radial_forces(&snap, args.kernel, args.neighbours)
                .map_err(|e| anyhow::anyhow!("{}: {e}", args.file.display()))?,
        )
    } else {
        None
    };
    pb.finish_and_clear();
    if let (Some(path), Some(profile)) = (&args.plot, &snap.profile) {
        let title = format!("{}: SPH density against the model", args.file.display());
        gi_analysis::plot::profile::draw_density_check(path, &report.points, profile, &title)?;
        eprintln!("wrote {}", path.display());
    }
    if args.json {
        let out = Report {
            quality: &report,
            radial_forces: forces,
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}: {} particles, {:?} with {} neighbours",
        args.file.display(),
        report.particles,
        report.kernel,
        report.neighbours
    );
    print_estimator("plain estimator (eq. 7)", &report.plain);
    print_estimator(
        "free-surface corrected, paper (eqs. 3-6)",
        &report.paper_corrected,
    );
    print_estimator(
        "free-surface corrected, linear (gi)",
        &report.linear_corrected,
    );
    print_estimator(
        "densities the file carries (a run's own: an evolved density's)",
        &report.stored,
    );
    if report.linear_fallbacks > 0 {
        println!(
            "  {} particles' linear estimate fell back to the uniform one",
            report.linear_fallbacks
        );
    }
    if let Some(f) = forces {
        println!(
            "net radial acceleration of the interior shells: ⟨a_r⟩/g RMS {:.4}, largest {:.4}, mean {:+.4} (negative: the planet contracts into its breathing mode)",
            f.interior_rms_per_g, f.interior_max_per_g, f.interior_mean_per_g
        );
    }
    Ok(())
}

//! The command-line interface. Every flag says its unit; values are SI unless a flag's name
//! or help says otherwise.

mod analyze;
mod converge;
mod cost;
mod eos;
mod ic_quality;
mod info;
mod phase_plot;
mod planet;
mod render;
mod sim;
mod slabs;
mod view;

use clap::{Parser, Subcommand};

/// gi — giant-impact SPH simulations (Tillotson EOS, self-gravity) and their analysis.
///
/// Units are SI throughout (m, kg, s, J/kg, Pa, K) unless a flag says otherwise.
#[derive(Debug, Parser)]
#[command(name = "gi", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate a material's equation of state (Tillotson or tabulated): one state, a grid,
    /// or its u–ρ or T–ρ plane.
    Eos(eos::EosArgs),
    /// Summarise a snapshot (gi or SWIFT): header, materials, field ranges in SI.
    Info(info::InfoArgs),
    /// Run a scene (TOML), or the built-in small Moon-forming impact.
    Sim(sim::SimArgs),
    /// Build a planet in hydrostatic equilibrium and its particles (masses in Earth masses).
    Planet(planet::PlanetArgs),
    /// Compare the SPH density of initial conditions with their profile (the paper's Fig. 4).
    IcQuality(ic_quality::IcQualityArgs),
    /// Analyse a snapshot (gi or SWIFT): `bound` mass, `disc` properties; or runs: `log`.
    Analyze(analyze::AnalyzeArgs),
    /// u–ρ or T–ρ phase diagram of a snapshot's planet, remnant, arm or disc over its
    /// materials' regions or table domains.
    PhasePlot(phase_plot::PhasePlotArgs),
    /// Resolution-convergence report across runs of one scene.
    Converge(converge::ConvergeArgs),
    /// Render a slice or projection of a snapshot, or a run's frames.
    Render(render::RenderArgs),
    /// A run's snapshots and log as a rerun recording (saved .rrd or streamed to a viewer).
    View(view::ViewArgs),
    /// What accuracy costs in time: a scene swept over its accuracy knobs.
    Cost(cost::CostArgs),
}

/// The built-in materials plus those of a user TOML file, if one is given.
pub fn load_materials(file: Option<&std::path::Path>) -> anyhow::Result<crate::eos::MaterialTable> {
    let mut table = crate::eos::MaterialTable::builtin();
    if let Some(path) = file {
        table.load_toml_file(path)?;
    }
    Ok(table)
}

/// `--impactor-ids` for clap: `FROM..TO`, `FROM..`, an ID, or `@FILE`.
pub(crate) fn parse_origin(spec: &str) -> Result<gi_analysis::origin::OriginRule, String> {
    gi_analysis::origin::OriginRule::parse(spec).map_err(|e| e.to_string())
}

/// `N` comma-separated finite numbers in one argument (`--range 0,2700`, `--centre X,Y,Z`).
pub(crate) fn parse_numbers<const N: usize>(spec: &str) -> Result<[f64; N], String> {
    let values: Vec<f64> = spec
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{v:?} is not a finite number"))
        })
        .collect::<Result<_, _>>()?;
    values
        .try_into()
        .map_err(|v: Vec<f64>| format!("{N} comma-separated numbers expected, got {}", v.len()))
}

/// A part of an impact snapshot, as `gi phase-plot --region` and `gi render --zoom` name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum RegionArg {
    /// Material between the planet and the impactor remnant.
    Arm,
    /// The impactor remnant: the second most massive self-bound clump.
    Remnant,
    /// The disc: bound material below ρ0 (`gi analyze disc`).
    Disc,
    /// The planet: the most massive self-bound clump.
    Planet,
    /// Every particle.
    All,
}

impl From<RegionArg> for gi_analysis::regions::Region {
    fn from(r: RegionArg) -> Self {
        use gi_analysis::regions::Region;
        match r {
            RegionArg::Arm => Region::Arm,
            RegionArg::Remnant => Region::Remnant,
            RegionArg::Disc => Region::Disc,
            RegionArg::Planet => Region::Planet,
            RegionArg::All => Region::All,
        }
    }
}

/// Reads a snapshot and prints what the reader had to interpret; temperatures the file lacks
/// (SWIFT's planetary snapshots have none) are computed from each particle's (ρ, u) with
/// its material's EOS, and said so. A material whose EOS cannot be built (a table not
/// installed) leaves the temperatures out, with a warning, rather than the whole analysis.
/// The reader's own error, so that `gi_analysis::impact::timeline_read_by` takes it too.
pub(crate) fn read_snapshot(
    path: &std::path::Path,
) -> Result<gi_analysis::snapshot::Snapshot, gi_analysis::snapshot::SnapshotError> {
    let mut snap = gi_analysis::snapshot::Snapshot::read(path)?;
    for w in &snap.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    if snap.particles.temperatures_k.is_none() {
        match crate::eos::temperatures_of(&snap.particles, &snap.materials) {
            Ok(t) => {
                snap.particles.temperatures_k = Some(t);
                eprintln!(
                    "note: {}: no Temperatures; each particle's is its material's EOS at its (ρ, u)",
                    path.display()
                );
            }
            Err(e) => eprintln!(
                "warning: {}: no Temperatures, and none computed: {e}",
                path.display()
            ),
        }
    }
    Ok(snap)
}

/// A spinner on standard error for a step that may take more than a second (hidden when
/// standard error is not a terminal).
pub(crate) fn spinner(msg: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_message(msg.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
    pb
}

/// A progress bar of `len` items on standard error (hidden when it is not a terminal).
pub(crate) fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {what}, ETA {{eta}}"
        ))
        .expect("a valid template"),
    );
    pb
}

/// Runs one command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Eos(args) => eos::run(args),
        Command::Info(args) => info::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Planet(args) => planet::run(args),
        Command::IcQuality(args) => ic_quality::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::PhasePlot(args) => phase_plot::run(args),
        Command::Converge(args) => converge::run(args),
        Command::Render(args) => render::run(args),
        Command::View(args) => view::run(args),
        Command::Cost(args) => cost::run(args),
    }
}

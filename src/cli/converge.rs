//! `gi converge`: one scene at several resolutions, compared at matched times.

use crate::eos::TillotsonEos;
use anyhow::Context;
use gi_analysis::bound::BoundOptions;
use gi_analysis::clumps::DEFAULT_LINKING;
use gi_analysis::converge::{compare, markdown, TimeReport};
use gi_analysis::plot::converge::draw_convergence;
use gi_analysis::plot::phase::{self, PhaseRanges, PointSet};
use gi_analysis::snapshot::Snapshot;
use plotters::style::{Color, Palette, Palette99};
use std::path::{Path, PathBuf};

/// Resolution convergence of one scene run at several particle numbers.
///
/// At every simulated time all runs have a snapshot for: bound, orbiting and escaping masses,
/// disc mass and angular momentum (bound material below ρ0), remnant radius, impactor remnant
/// mass, and the arm's density and energy (median, interquartile range), with the relative
/// differences between successive resolutions and a verdict per quantity. Writes
/// DIR/report.md, DIR/convergence_tNNNN.png per time and DIR/arm_phase.png (the arm of every
/// run over the Tillotson regions at the last time, the paper's Fig. 10).
#[derive(Debug, clap::Args)]
pub struct ConvergeArgs {
    /// Run directories (snap_*.h5), any order; at least two.
    #[arg(required = true, num_args = 2..)]
    runs: Vec<PathBuf>,
    /// Largest relative difference between the two finest runs that counts as converged.
    #[arg(long, default_value_t = 0.05)]
    tolerance: f64,
    /// Output directory of the report and figures.
    #[arg(long, value_name = "DIR", default_value = "out/converge")]
    out: PathBuf,
    /// Print the numbers as JSON too.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ConvergeArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.tolerance > 0.0, "--tolerance must be > 0");
    let opts = BoundOptions {
        linking: DEFAULT_LINKING,
        ..BoundOptions::default()
    };
    let pb = super::spinner("measuring every matched snapshot");
    let reports = compare(&args.runs, &opts, args.tolerance)?;
    pb.finish_and_clear();
    anyhow::ensure!(
        !reports.is_empty(),
        "the runs share no snapshot time: nothing to compare"
    );
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut figures = Vec::new();
    for (k, r) in reports.iter().enumerate() {
        let name = format!("convergence_t{k:04}.png");
        draw_convergence(&args.out.join(&name), r)?;
        figures.push((
            format!("quantities against N at t = {:.2} h", r.time_s / 3600.0),
            name,
        ));
    }
    let last = reports.last().expect("checked non-empty");
    if let Some(name) = arm_phase(&args.out, last, &args.runs)? {
        figures.push((
            "the arm of each run over the Tillotson regions (Fig. 10)".into(),
            name,
        ));
    }
    let md = markdown(&reports, args.tolerance, &figures);
    let report = args.out.join("report.md");
    std::fs::write(&report, &md).with_context(|| format!("writing {}", report.display()))?;
    print!("{md}");
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    }
    eprintln!("wrote {}", report.display());
    Ok(())
}

/// The arm of every run at `r`'s time in one phase diagram, if there is an arm.
fn arm_phase(out: &Path, r: &TimeReport, runs: &[PathBuf]) -> anyhow::Result<Option<String>> {
    let Some(id) = r.runs.iter().rev().find_map(|m| m.arm_material) else {
        return Ok(None);
    };
    // The material's constants come with any of the runs' snapshots.
    let first = gi_analysis::converge::run_snapshots(&runs[0])?;
    let snap = Snapshot::read(&first[0].0)?;
    let m = snap.materials.by_id(id)?.clone();
    let eos = TillotsonEos::new(m.clone());
    let ranges = PhaseRanges::around(&m);
    let cold = super::eos::cold_curve_points(&eos, ranges);
    let sets: Vec<PointSet> = r
        .runs
        .iter()
        .enumerate()
        .filter(|(_, run)| run.arm_material == Some(id))
        .map(|(k, run)| PointSet {
            label: format!(
                "N = {} ({} arm particles)",
                run.particles,
                run.arm_points.len()
            ),
            points: &run.arm_points,
            color: {
                let (r, g, b) = Palette99::pick(k).to_rgba().rgb();
                plotters::style::RGBColor(r, g, b)
            },
        })
        .collect();
    let name = "arm_phase.png".to_string();
    phase::draw(&out.join(&name), &m, &cold, ranges, &sets)?;
    Ok(Some(name))
}

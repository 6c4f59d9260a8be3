//! A resolution-convergence report written to a directory: the comparison of
//! [`gi_analysis::converge`], one figure of the quantities against N per matched time, the
//! arm of every run over the Tillotson regions at the last time (the paper's Fig. 10), and
//! the Markdown report linking them.

use anyhow::Context;
use gi_analysis::bound::BoundOptions;
use gi_analysis::converge::{compare, markdown, TimeReport};
use gi_analysis::plot::converge::draw_convergence;
use gi_analysis::plot::phase::{PhaseRanges, Plane, PointSet};
use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::Snapshot;
use plotters::style::{Color, Palette, Palette99};
use std::path::{Path, PathBuf};

/// What was compared and written.
#[derive(Debug, Clone)]
pub struct ConvergenceReport {
    pub times: Vec<TimeReport>,
    pub markdown: String,
    /// The report file (`report.md` in the output directory).
    pub path: PathBuf,
}

/// Compares `runs` at every time they share, with `tolerance` the largest relative
/// difference between the two finest runs that counts as converged, and writes the report
/// and figures into `out`.
pub fn write_report(
    runs: &[PathBuf],
    opts: &BoundOptions,
    tolerance: f64,
    out: &Path,
) -> anyhow::Result<ConvergenceReport> {
    anyhow::ensure!(tolerance > 0.0, "the tolerance must be > 0");
    let times = compare(runs, opts, tolerance)?;
    anyhow::ensure!(
        !times.is_empty(),
        "the runs share no snapshot time: nothing to compare"
    );
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut figures = Vec::new();
    for (k, r) in times.iter().enumerate() {
        let name = format!("convergence_t{k:04}.png");
        draw_convergence(&out.join(&name), r)?;
        figures.push((
            format!("quantities against N at t = {:.2} h", r.time_s / 3600.0),
            name,
        ));
    }
    let last = times.last().expect("checked non-empty");
    if let Some(name) = arm_phase(out, last, &runs[0])? {
        figures.push((
            "the arm of each run over the Tillotson regions (Fig. 10)".into(),
            name,
        ));
    }
    let md = markdown(&times, tolerance, &figures);
    let path = out.join("report.md");
    std::fs::write(&path, &md).with_context(|| format!("writing {}", path.display()))?;
    Ok(ConvergenceReport {
        times,
        markdown: md,
        path,
    })
}

/// The arm of every run at `r`'s time in one phase diagram, if there is an arm; the
/// material's constants are read from a snapshot of `any_run`.
fn arm_phase(out: &Path, r: &TimeReport, any_run: &Path) -> anyhow::Result<Option<String>> {
    let Some(id) = r.runs.iter().rev().find_map(|m| m.arm_material) else {
        return Ok(None);
    };
    let first = RunDir::new(any_run).snapshots()?;
    let snap = Snapshot::read(&first[0])?;
    let m = snap.materials.by_id(id)?;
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
    let eos = crate::eos::MaterialEos::new(m)?;
    super::phase::draw(
        &out.join(&name),
        &eos,
        PhaseRanges::around_material(m, Plane::EnergyDensity),
        &sets,
    )?;
    Ok(Some(name))
}

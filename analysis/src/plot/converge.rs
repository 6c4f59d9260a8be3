//! Quantities of a convergence report against particle number, each relative to its value
//! in the finest run.

use super::{register_fonts, PlotError, FONT};
use crate::converge::TimeReport;
use plotters::prelude::*;
use std::path::Path;

/// Draws every quantity of `r` (value / finest value) against N to a PNG at `path`.
pub fn draw_convergence(path: &Path, r: &TimeReport) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    register_fonts();
    let n: Vec<f64> = r.runs.iter().map(|m| m.particles as f64).collect();
    let (n_lo, n_hi) = (n[0] / 1.5, n[n.len() - 1] * 1.5);
    let curves: Vec<(&str, Vec<(f64, f64)>)> = r
        .verdicts
        .iter()
        .filter_map(|v| {
            let last = *v.values.last()?;
            (last != 0.0).then(|| {
                (
                    v.quantity,
                    n.iter()
                        .zip(&v.values)
                        .map(|(&x, &y)| (x, y / last))
                        .collect(),
                )
            })
        })
        .collect();
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .fold((0.8f64, 1.2f64), |(a, b), y| (a.min(y), b.max(y)));
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("convergence at t = {:.2} h", r.time_s / 3600.0),
            (FONT, 22),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((n_lo..n_hi).log_scale(), lo..hi)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("particle number N")
        .y_desc("value / value at the finest N")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, (name, pts)) in curves.into_iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, colour.filled())))
            .map_err(|e| err(e.to_string()))?;
    }
    super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

//! Time series of several runs in one panel (e.g. v_RMS(t) of a BALLIC and a lattice planet,
//! the paper's Fig. 2).

use super::{register_fonts, PlotError, FONT};
use plotters::prelude::*;
use std::path::Path;

/// One curve: a label and (t in hours, value) points.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Draws `series` against time (h) with a log y axis labelled `y_label`, and an optional
/// horizontal reference line (value, label).
pub fn draw_series(
    path: &Path,
    title: &str,
    y_label: &str,
    series: &[Series],
    reference: Option<(f64, &str)>,
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    let pts = || series.iter().flat_map(|s| s.points.iter());
    let t_max = pts().map(|p| p.0).fold(0.0, f64::max).max(1e-6);
    let positive: Vec<f64> = pts().map(|p| p.1).filter(|v| *v > 0.0).collect();
    if positive.is_empty() {
        return Err(err("no positive value to draw on a log axis".into()));
    }
    let lo = positive.iter().copied().fold(f64::INFINITY, f64::min) / 2.0;
    let hi = positive
        .iter()
        .copied()
        .chain(reference.map(|r| r.0))
        .fold(0.0, f64::max)
        * 2.0;
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..t_max, (lo..hi).log_scale())
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("simulated time t (h)")
        .y_desc(y_label)
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, s) in series.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let line: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.1 > 0.0).collect();
        chart
            .draw_series(LineSeries::new(line, colour.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    if let Some((value, label)) = reference {
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, value), (t_max, value)],
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(|e| err(e.to_string()))?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

/// A point log axes can show: both coordinates positive and finite (an infinite one would
/// make the axis range infinite).
fn drawable(p: (f64, f64)) -> bool {
    p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()
}

/// Draws each series' points (x, y > 0) on log–log axes, one colour and legend entry a
/// series (e.g. error against wall time, one point a setting: a Pareto plot). Points with
/// a coordinate ≤ 0 or not finite cannot be shown on log axes and are counted in the title.
pub fn draw_points(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    let shown: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|&p| drawable(p))
        .collect();
    let hidden = series.iter().map(|s| s.points.len()).sum::<usize>() - shown.len();
    if shown.is_empty() {
        return Err(err(
            "no point with positive coordinates to draw on log axes".into(),
        ));
    }
    let range = |f: fn(&(f64, f64)) -> f64| {
        let lo = shown.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = shown.iter().map(f).fold(0.0, f64::max);
        (lo / 2.0, hi * 2.0)
    };
    let ((x0, x1), (y0, y1)) = (range(|p| p.0), range(|p| p.1));
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let caption = if hidden > 0 {
        format!("{title} ({hidden} zero or non-finite values not shown)")
    } else {
        title.to_string()
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, (FONT, 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| format!("{v:.1e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, s) in series.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        chart
            .draw_series(
                s.points
                    .iter()
                    .filter(|&&p| drawable(p))
                    .map(|&p| Circle::new(p, 6, colour.filled())),
            )
            .map_err(|e| err(e.to_string()))?
            .label(s.label.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
    }
    super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

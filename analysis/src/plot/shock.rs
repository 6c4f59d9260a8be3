//! Profiles along a planar shock against the jump it should reach (colliding slabs against
//! Rankine–Hugoniot): one panel a quantity, particles as points, the jump as a line.

use super::{register_fonts, PlotError, FONT};
use plotters::prelude::*;
use std::path::Path;

/// One quantity: its axis label, (position, value) points and the value the jump gives.
pub struct ShockPanel {
    pub y_label: String,
    pub points: Vec<(f64, f64)>,
    pub jump: f64,
}

/// Draws `panels` stacked, sharing the x axis (`x_label`), each with its jump as a line.
pub fn draw_shock_profiles(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[ShockPanel],
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let x_max = panels
        .iter()
        .flat_map(|p| p.points.iter().filter(finite))
        .map(|p| p.0)
        .fold(0.0, f64::max);
    if x_max <= 0.0 {
        return Err(err("no point to draw".into()));
    }
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 300 * panels.len() as u32 + 60)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, (FONT, 22))
        .map_err(|e| err(e.to_string()))?;
    for (panel, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
        let values = || panel.points.iter().filter(finite).map(|p| p.1);
        let hi = values()
            .chain([panel.jump])
            .fold(f64::NEG_INFINITY, f64::max);
        let lo = values().chain([panel.jump]).fold(f64::INFINITY, f64::min);
        let pad = 0.05 * (hi - lo).max(hi.abs() * 1e-3).max(f64::MIN_POSITIVE);
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..x_max * 1.02, (lo - pad)..(hi + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label.as_str())
            .y_label_formatter(&|v| format!("{v:.3e}"))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(
                panel
                    .points
                    .iter()
                    .filter(finite)
                    .map(|&p| Circle::new(p, 2, BLUE.mix(0.5).filled())),
            )
            .map_err(|e| err(e.to_string()))?
            .label("particles near the axis")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.filled()));
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, panel.jump), (x_max * 1.02, panel.jump)],
                RED.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?
            .label("Rankine–Hugoniot jump")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

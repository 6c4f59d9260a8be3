//! The specific angular momentum j(r) of one disc or several (the paper's Fig. 11 sets the
//! ISPH disc beside the classic one) against the Keplerian √(GM r) of each one's planet, and
//! their scale heights.

use super::{register_fonts, PlotError, FONT};
use crate::disc::DiscReport;
use plotters::prelude::*;
use std::path::Path;

/// Colours of the discs, in the order given.
const DISC_COLOURS: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// Draws j(r) and h(r) of every disc of `discs` (label, report) to a PNG at `path`: each
/// disc's bins as points and its planet's Keplerian curve as a line, in the disc's colour.
pub fn draw_discs(
    path: &Path,
    discs: &[(&str, &DiscReport)],
    title: &str,
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    if discs.is_empty() {
        return Err(err("no disc to draw".into()));
    }
    if let Some((label, _)) = discs.iter().find(|(_, d)| d.profile.is_empty()) {
        return Err(err(format!(
            "the disc of {label} is empty: nothing to draw"
        )));
    }
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, (FONT, 24))
        .map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((2, 1));
    let bins = || discs.iter().flat_map(|(_, d)| &d.profile);
    let r_max = bins().map(|b| b.r_outer_m / 1e3).fold(1.0, f64::max);
    let j_hi = bins()
        .flat_map(|b| [b.j_m2_s, b.j_kepler_m2_s])
        .fold(0.0, f64::max)
        * 1.1;
    let j_lo = bins().map(|b| b.j_m2_s).fold(0.0, f64::min);
    let h_hi = bins().map(|b| b.scale_height_m / 1e3).fold(1e-3, f64::max) * 1.1;
    let mut j_chart = ChartBuilder::on(&panels[0])
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..r_max, j_lo..j_hi)
        .map_err(|e| err(e.to_string()))?;
    j_chart
        .configure_mesh()
        .x_desc("cylindrical radius r (km)")
        .y_desc("specific angular momentum j (m²/s)")
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let mut h_chart = ChartBuilder::on(&panels[1])
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..r_max, 0.0..h_hi)
        .map_err(|e| err(e.to_string()))?;
    h_chart
        .configure_mesh()
        .x_desc("cylindrical radius r (km)")
        .y_desc("RMS height above the plane (km)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    // One disc alone is named by what its marks are; several by their labels.
    let named = |what: &str, label: &str| match discs.len() {
        1 => what.to_string(),
        _ => format!("{label}: {what}"),
    };
    for (k, (label, d)) in discs.iter().enumerate() {
        let c = DISC_COLOURS[k % DISC_COLOURS.len()];
        let r_km = || d.profile.iter().map(|b| b.r_mean_m / 1e3);
        j_chart
            .draw_series(LineSeries::new(
                r_km().zip(d.profile.iter().map(|b| b.j_kepler_m2_s)),
                c.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?
            .label(named("Keplerian √(G M_p r)", label))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        j_chart
            .draw_series(
                r_km()
                    .zip(d.profile.iter().map(|b| b.j_m2_s))
                    .map(|(r, v)| Circle::new((r, v), 4, c.filled())),
            )
            .map_err(|e| err(e.to_string()))?
            .label(named("disc, mass-weighted mean per bin", label))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        let r_p = d.planet_radius_m / 1e3;
        j_chart
            .draw_series(LineSeries::new(
                vec![(r_p, j_lo), (r_p, j_hi)],
                c.mix(0.5).stroke_width(1),
            ))
            .map_err(|e| err(e.to_string()))?
            .label(named("planet radius", label))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.mix(0.5)));
        h_chart
            .draw_series(LineSeries::new(
                r_km().zip(d.profile.iter().map(|b| b.scale_height_m / 1e3)),
                c.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
    }
    super::draw_legend(&mut j_chart, SeriesLabelPosition::UpperLeft).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

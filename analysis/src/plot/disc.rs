//! The disc's specific angular momentum j(r) against the Keplerian √(GM r) (the paper's
//! Fig. 11), and its scale height.

use super::{register_fonts, PlotError, FONT};
use crate::disc::DiscReport;
use plotters::prelude::*;
use std::path::Path;

/// Draws j(r) and h(r) of `d` to a PNG at `path`.
pub fn draw_disc(path: &Path, d: &DiscReport, title: &str) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    if d.profile.is_empty() {
        return Err(err("the disc is empty: nothing to draw".into()));
    }
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, (FONT, 24))
        .map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((2, 1));
    let r_km: Vec<f64> = d.profile.iter().map(|b| b.r_mean_m / 1e3).collect();
    let r_max = d.profile.last().map_or(1.0, |b| b.r_outer_m / 1e3);
    let j: Vec<f64> = d.profile.iter().map(|b| b.j_m2_s).collect();
    let jk: Vec<f64> = d.profile.iter().map(|b| b.j_kepler_m2_s).collect();
    let hs: Vec<f64> = d.profile.iter().map(|b| b.scale_height_m / 1e3).collect();
    let j_hi = j.iter().chain(&jk).copied().fold(0.0, f64::max) * 1.1;
    let j_lo = j.iter().copied().fold(0.0, f64::min);
    let mut chart = ChartBuilder::on(&panels[0])
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..r_max, j_lo..j_hi)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("cylindrical radius r (km)")
        .y_desc("specific angular momentum j (m²/s)")
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(LineSeries::new(
            r_km.iter().copied().zip(jk.iter().copied()),
            BLUE.stroke_width(2),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("Keplerian √(G M_p r)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(
            r_km.iter()
                .zip(&j)
                .map(|(&r, &v)| Circle::new((r, v), 4, RED.filled())),
        )
        .map_err(|e| err(e.to_string()))?
        .label("disc, mass-weighted mean per bin")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, RED.filled()));
    let r_p = d.planet_radius_m / 1e3;
    chart
        .draw_series(LineSeries::new(
            vec![(r_p, j_lo), (r_p, j_hi)],
            BLACK.mix(0.5).stroke_width(1),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("planet radius")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    super::draw_legend(&mut chart, SeriesLabelPosition::LowerRight).map_err(&err)?;
    let h_hi = hs.iter().copied().fold(0.0, f64::max).max(1e-3) * 1.1;
    let mut chart = ChartBuilder::on(&panels[1])
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..r_max, 0.0..h_hi)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("cylindrical radius r (km)")
        .y_desc("RMS height above the plane (km)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    chart
        .draw_series(LineSeries::new(
            r_km.iter().copied().zip(hs.iter().copied()),
            RGBColor(0, 130, 0).stroke_width(2),
        ))
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

//! Figures of a planet's radial structure: ρ(r), P(r), T(r), and SPH densities of particles
//! against the model (the paper's Fig. 4).

use super::{register_fonts, PlotError, FONT};
use crate::profile::RadialProfile;
use plotters::prelude::*;
use std::path::Path;

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    r_km: &[f64],
    values: &[f64],
    y_desc: &str,
    color: RGBColor,
) -> Result<(), String> {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let pad = 0.05 * (hi - lo).max(hi.abs() * 1e-6).max(1e-30);
    let r_max = r_km.iter().copied().fold(0.0, f64::max);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..r_max * 1.02, (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("radius r (km)")
        .y_desc(y_desc)
        .y_label_formatter(&|v| format!("{v:.3e}"))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(
            r_km.iter().copied().zip(values.iter().copied()),
            color.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// Three stacked panels: density (kg/m³), pressure (Pa), temperature (K) against radius.
pub fn draw_profile(path: &Path, p: &RadialProfile, title: &str) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    register_fonts();
    let root = BitMapBackend::new(path, (900, 1100)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, (FONT, 24))
        .map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((3, 1));
    let r_km: Vec<f64> = p.r_m.iter().map(|r| r / 1e3).collect();
    panel(&areas[0], &r_km, &p.rho_kg_m3, "density ρ (kg/m³)", BLUE).map_err(&err)?;
    panel(&areas[1], &r_km, &p.p_pa, "pressure P (Pa)", RED).map_err(&err)?;
    panel(
        &areas[2],
        &r_km,
        &p.t_k,
        "temperature T (K)",
        RGBColor(0, 130, 0),
    )
    .map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

/// SPH densities of particles, (r in m, then densities in kg/m³: plain, paper-corrected,
/// linear-corrected), against the model ρ(r).
pub fn draw_density_check(
    path: &Path,
    points: &[[f64; 4]],
    p: &RadialProfile,
    title: &str,
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let r_max = p.radius_m() / 1e3 * 1.02;
    let hi = points
        .iter()
        .flat_map(|q| q[1..].iter().copied())
        .chain(p.rho_kg_m3.iter().copied())
        .fold(0.0, f64::max)
        * 1.05;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..r_max, 0.0..hi)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("radius r (km)")
        .y_desc("density ρ (kg/m³)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (column, colour, label) in [
        (1, RGBColor(150, 150, 150), "SPH, plain estimator (eq. 7)"),
        (
            2,
            RGBColor(230, 140, 0),
            "SPH, paper's surface correction (eqs. 3-6)",
        ),
        (3, RED, "SPH, linear surface estimator"),
    ] {
        chart
            .draw_series(
                points
                    .iter()
                    .map(|q| Circle::new((q[0] / 1e3, q[column]), 1, colour.filled())),
            )
            .map_err(|e| err(e.to_string()))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    }
    chart
        .draw_series(LineSeries::new(
            p.r_m
                .iter()
                .zip(&p.rho_kg_m3)
                .map(|(r, rho)| (r / 1e3, *rho)),
            BLUE.stroke_width(2),
        ))
        .map_err(|e| err(e.to_string()))?
        .label("model ρ(r)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    super::draw_legend(&mut chart, SeriesLabelPosition::LowerLeft).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))
}

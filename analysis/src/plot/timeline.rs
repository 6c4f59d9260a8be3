//! An impact's time series ([`crate::impact::timeline`]) as a grid of panels against time:
//! the remnants', orbiting, escaping and disc masses; the predicted satellite masses; the
//! disc's specific angular momentum; its flatness and mean temperature; its vapour and
//! impactor fractions.

use super::series::Series;
use super::{register_fonts, PlotError, FONT};
use crate::impact::TimelineRow;
use plotters::prelude::*;
use std::path::Path;

/// One panel: a y-axis label and its curves (t in hours, value).
struct Panel {
    y_label: &'static str,
    series: Vec<Series>,
}

fn curve(rows: &[TimelineRow], label: &str, f: impl Fn(&TimelineRow) -> Option<f64>) -> Series {
    Series {
        label: label.to_string(),
        points: rows
            .iter()
            .filter_map(|r| f(r).map(|v| (r.time_s / 3600.0, v)))
            .filter(|p| p.1.is_finite())
            .collect(),
    }
}

fn panels(rows: &[TimelineRow]) -> Vec<Panel> {
    vec![
        Panel {
            y_label: "mass (kg)",
            series: vec![
                curve(rows, "largest remnant", |r| Some(r.largest_mass_kg)),
                curve(rows, "second remnant", |r| Some(r.second_mass_kg)),
                curve(rows, "orbiting", |r| Some(r.orbiting_mass_kg)),
                curve(rows, "escaping", |r| Some(r.escaping_mass_kg)),
                curve(rows, "disc", |r| Some(r.disc_mass_kg)),
            ],
        },
        Panel {
            y_label: "predicted satellite mass (kg)",
            series: vec![
                curve(rows, "Ida et al. 1997", |r| Some(r.satellite_mass_ida_kg)),
                curve(rows, "Salmon & Canup 2012", |r| {
                    Some(r.satellite_mass_sc12_kg)
                }),
            ],
        },
        Panel {
            y_label: "disc L_D/M_D (m²/s)",
            series: vec![curve(rows, "disc", |r| {
                Some(r.disc_specific_angular_momentum_m2_s)
            })],
        },
        Panel {
            y_label: "disc RMS height / mean radius",
            series: vec![curve(rows, "disc", |r| {
                (r.disc_mass_kg > 0.0).then_some(r.disc_aspect_ratio)
            })],
        },
        Panel {
            y_label: "disc mean temperature (K)",
            series: vec![curve(rows, "disc", |r| r.disc_mean_temperature_k)],
        },
        Panel {
            y_label: "fraction of the disc mass",
            series: vec![
                curve(rows, "vapour (u ≥ u_s')", |r| r.disc_vapour_fraction),
                curve(rows, "from the impactor", |r| r.disc_impactor_fraction),
            ],
        },
    ]
}

/// The (lo, hi) range of a panel's values, widened where it is a single value.
fn value_range(panel: &Panel) -> (f64, f64) {
    let values = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
    };
    let lo = values().fold(f64::INFINITY, f64::min);
    let hi = values().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.05 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Draws the time series of one run or more (`runs`: a label and its rows) to `path`,
/// titled `title`: every panel holds each run's curves, labelled with the run where there
/// are several (the paper's Figs. 11 and 12 compare classic SPH's run with ISPH's).
pub fn draw_timelines(
    path: &Path,
    title: &str,
    runs: &[(&str, &[TimelineRow])],
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    let times = || {
        runs.iter()
            .flat_map(|(_, rows)| rows.iter().map(|r| r.time_s / 3600.0))
    };
    if times().next().is_none() {
        return Err(err("no snapshot to draw".into()));
    }
    let t_min = times().fold(f64::INFINITY, f64::min);
    let t_max = times().fold(f64::NEG_INFINITY, f64::max);
    let t_max = if t_max > t_min { t_max } else { t_min + 1e-3 };
    let panels = merged_panels(runs);
    register_fonts();
    let grid_rows = panels.len().div_ceil(2);
    let root = BitMapBackend::new(path, (1400, 470 * grid_rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, (FONT, 22))
        .map_err(|e| err(e.to_string()))?;
    for (area, panel) in root.split_evenly((grid_rows, 2)).iter().zip(panels) {
        let (lo, hi) = value_range(&panel);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(85)
            .build_cartesian_2d(t_min..t_max, lo..hi)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("simulated time t (h)")
            .y_desc(panel.y_label)
            .y_label_formatter(&|v| format!("{v:.2e}"))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (k, s) in panel.series.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(s.points.clone(), colour.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| err(e.to_string()))?;
        }
        super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// Each panel with every run's curves, each labelled "run: curve" where there are several
/// runs.
fn merged_panels(runs: &[(&str, &[TimelineRow])]) -> Vec<Panel> {
    let mut merged: Vec<Panel> = Vec::new();
    for (run, rows) in runs {
        for (k, panel) in panels(rows).into_iter().enumerate() {
            let labelled = panel.series.into_iter().map(|mut s| {
                if runs.len() > 1 {
                    s.label = format!("{run}: {}", s.label);
                }
                s
            });
            match merged.get_mut(k) {
                Some(m) => m.series.extend(labelled),
                None => merged.push(Panel {
                    y_label: panel.y_label,
                    series: labelled.collect(),
                }),
            }
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn several_runs_share_every_panel_with_their_curves_labelled() {
        // No rows are needed: the panels and their curves are the same for every run.
        let rows: [TimelineRow; 0] = [];
        let one = merged_panels(&[("a", &rows)]);
        let two = merged_panels(&[("isph", &rows), ("classic", &rows)]);
        assert_eq!(one.len(), two.len());
        for (p1, p2) in one.iter().zip(&two) {
            assert_eq!(2 * p1.series.len(), p2.series.len(), "{}", p1.y_label);
            assert!(p2.series[0].label.starts_with("isph: "));
            assert!(p2.series.last().unwrap().label.starts_with("classic: "));
        }
        assert!(one.iter().all(|p| !p.series[0].label.contains(": ")));
    }
}

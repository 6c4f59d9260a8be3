//! A rendered image (see [`crate::render`]) as a PNG with axes in km and a colour bar with
//! the field's unit (a legend of materials for material images).

use super::{register_fonts, PlotError, FONT};
use crate::material::MaterialTable;
use crate::render::{Field, Image};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// Colours of materials, in the order of their IDs.
const MATERIAL_COLOURS: [RGBColor; 6] = [
    RGBColor(166, 86, 40),
    RGBColor(55, 126, 184),
    RGBColor(228, 26, 28),
    RGBColor(77, 175, 74),
    RGBColor(152, 78, 163),
    RGBColor(255, 127, 0),
];

/// How values map to colours between the two ends of a range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColourScale {
    /// Logarithmic (the range must be positive).
    #[default]
    Log,
    /// Linear (the paper's Fig. 9: density 0 to 2.7 g cm⁻³).
    Linear,
}

impl ColourScale {
    /// Where `value` lies between `lo` and `hi` on this scale, in [0, 1].
    fn fraction(self, value: f64, (lo, hi): (f64, f64)) -> f64 {
        let a = |v: f64| self.axis_of(v);
        ((a(value) - a(lo)) / (a(hi) - a(lo))).clamp(0.0, 1.0)
    }

    /// Where `value` lies on an axis that runs evenly on this scale (a log scale takes a
    /// value ≤ 0 as its smallest positive one).
    fn axis_of(self, value: f64) -> f64 {
        match self {
            ColourScale::Log => value.max(1e-300).log10(),
            ColourScale::Linear => value,
        }
    }

    /// The value at `y` on such an axis.
    fn value_at(self, y: f64) -> f64 {
        match self {
            ColourScale::Log => 10f64.powf(y),
            ColourScale::Linear => y,
        }
    }
}

/// The colour range of an image: from the 1st to the 99.5th percentile of its finite,
/// positive values.
pub fn auto_range(values: &[f64]) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q) as usize];
    let (lo, hi) = (at(0.01), at(0.995));
    Some(if hi > lo { (lo, hi) } else { (lo, lo * 10.0) })
}

/// Draws `img` with the colour range `range` on `scale` (ignored for materials).
pub fn draw_image(
    path: &Path,
    img: &Image,
    title: &str,
    (range, scale): ((f64, f64), ColourScale),
    materials: &MaterialTable,
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    register_fonts();
    let n = img.view.pixels;
    let root = BitMapBackend::new(path, (n as u32 + 330, n as u32 + 120)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (main, bar) = root.split_horizontally(n as u32 + 140);
    let v = img.view;
    let (ih, iv, _) = v.axis.components();
    let km = |m: f64| m / 1e3;
    let (xl, xh) = (
        km(v.centre_m[ih] - v.half_width_m),
        km(v.centre_m[ih] + v.half_width_m),
    );
    let (yl, yh) = (
        km(v.centre_m[iv] - v.half_width_m),
        km(v.centre_m[iv] + v.half_width_m),
    );
    let names = ["x", "y", "z"];
    let mut chart = ChartBuilder::on(&main)
        .caption(title, (FONT, 20))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(xl..xh, yl..yh)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_desc(format!("{} (km)", names[ih]))
        .y_desc(format!("{} (km)", names[iv]))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let ids: Vec<i32> = materials.materials().iter().map(|m| m.id()).collect();
    let colour = |value: f64| -> Option<RGBColor> {
        if !value.is_finite() {
            return None;
        }
        Some(match img.field {
            Field::Material => {
                let k = ids.iter().position(|&i| i as f64 == value).unwrap_or(0);
                MATERIAL_COLOURS[k % MATERIAL_COLOURS.len()]
            }
            _ => ViridisRGB::get_color(scale.fraction(value, range)),
        })
    };
    let pix = (xh - xl) / n as f64;
    chart
        .draw_series((0..n * n).filter_map(|at| {
            let (row, col) = (at / n, at % n);
            colour(img.values[at]).map(|c| {
                let x = xl + col as f64 * pix;
                let y = yh - row as f64 * pix;
                Rectangle::new([(x, y), (x + pix, y - pix)], c.filled())
            })
        }))
        .map_err(|e| err(e.to_string()))?;
    match img.field {
        Field::Material => draw_material_legend(&bar, materials, &ids).map_err(&err)?,
        _ => draw_colour_bar(&bar, img.field.label(v.projection), range, scale).map_err(&err)?,
    }
    root.present().map_err(|e| err(e.to_string()))
}

fn draw_colour_bar(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    label: &str,
    (lo, hi): (f64, f64),
    scale: ColourScale,
) -> Result<(), String> {
    // The bar's axis runs evenly on the scale (log10 of the value for a log scale), and its
    // labels show the values themselves.
    let (ylo, yhi) = (scale.axis_of(lo), scale.axis_of(hi));
    let mut chart = ChartBuilder::on(area)
        .margin_top(50)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, ylo..yhi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&|y| format!("{:.2e}", scale.value_at(*y)))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 200;
    let edge = |k: i32| ylo + (yhi - ylo) * k as f64 / steps as f64;
    chart
        .draw_series((0..steps).map(|k| {
            Rectangle::new(
                [(0.0, edge(k)), (1.0, edge(k + 1))],
                ViridisRGB::get_color((k as f64 + 0.5) / steps as f64).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn draw_material_legend(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    materials: &MaterialTable,
    ids: &[i32],
) -> Result<(), String> {
    for (k, m) in materials.materials().iter().enumerate() {
        let y = 80 + 30 * k as i32;
        let c = MATERIAL_COLOURS
            [ids.iter().position(|&i| i == m.id()).unwrap_or(0) % MATERIAL_COLOURS.len()];
        area.draw(&Rectangle::new([(10, y), (30, y + 20)], c.filled()))
            .map_err(|e| e.to_string())?;
        area.draw(&Text::new(
            format!("{} ({})", m.name(), m.id()),
            (40, y + 3),
            (FONT, 16),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::ColourScale;

    #[test]
    fn a_linear_scale_puts_the_mean_and_a_log_scale_the_geometric_mean_half_way() {
        let f = |scale: ColourScale, v: f64| scale.fraction(v, (100.0, 2700.0));
        assert!((f(ColourScale::Linear, 1400.0) - 0.5).abs() < 1e-12);
        assert!((f(ColourScale::Log, (100.0f64 * 2700.0).sqrt()) - 0.5).abs() < 1e-12);
        // Outside the range, the ends' colours.
        for scale in [ColourScale::Linear, ColourScale::Log] {
            assert_eq!((f(scale, 0.0), f(scale, 1e6)), (0.0, 1.0));
        }
        // A linear range may start at zero.
        assert!((ColourScale::Linear.fraction(675.0, (0.0, 2700.0)) - 0.25).abs() < 1e-12);
    }
}

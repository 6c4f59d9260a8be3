//! The u–ρ plane of one material, and optionally particles scattered over it (the paper's
//! Figs. 5 and 10): a Tillotson material's four regions and cold curve, or a tabulated
//! material's grid domain and isotherms (SESAME-style tables carry no phase boundary).
//!
//! The curves are passed in by the caller (they need the EOS, which lives in the simulator);
//! this module only draws.

use super::{register_fonts, PlotError, FONT};
use crate::material::{Material, Region, Tillotson};
use plotters::prelude::*;
use std::path::Path;

/// Axis ranges of a phase diagram: density (kg/m³) and specific energy (J/kg), both > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseRanges {
    pub density_kg_m3: (f64, f64),
    pub energy_j_kg: (f64, f64),
}

impl PhaseRanges {
    /// The paper's Fig. 5 window: 0.01 ρ0 to 3 ρ0, and 1e3 J/kg to 10 u_s'.
    pub fn around(m: &Tillotson) -> Self {
        PhaseRanges {
            density_kg_m3: (0.01 * m.rho0_kg_m3, 3.0 * m.rho0_kg_m3),
            energy_j_kg: (1e3, 10.0 * m.us2_j_kg),
        }
    }

    /// [`Self::around`] for a Tillotson material; for a tabulated one, 0.01 ρ0 to 3 ρ0 and
    /// 1e3 J/kg to 1e8 J/kg (beyond complete vaporisation of silicates and iron).
    pub fn around_material(m: &Material) -> Self {
        match m {
            Material::Tillotson(t) => Self::around(t),
            Material::Table(t) => PhaseRanges {
                density_kg_m3: (0.01 * t.rho0_kg_m3, 3.0 * t.rho0_kg_m3),
                energy_j_kg: (1e3, 1e8),
            },
        }
    }
}

/// A set of particles to scatter, with a legend label.
pub struct PointSet<'a> {
    pub label: String,
    /// (ρ in kg/m³, u in J/kg).
    pub points: &'a [(f64, f64)],
    pub color: RGBColor,
}

/// What the particles are drawn over.
pub enum Backdrop<'a> {
    /// A Tillotson material's regions and its cold curve ((ρ, u_c) pairs).
    Tillotson {
        material: &'a Tillotson,
        cold: &'a [(f64, f64)],
    },
    /// A tabulated material: the lowest and highest u its grid holds at each density
    /// ((ρ, u_min, u_max)), and isotherms (T in K, (ρ, u) pairs).
    Table {
        name: &'a str,
        id: i32,
        domain: &'a [(f64, f64, f64)],
        isotherms: &'a [(f64, Vec<(f64, f64)>)],
    },
}

impl Backdrop<'_> {
    fn caption(&self) -> String {
        match self {
            Backdrop::Tillotson { material, .. } => format!(
                "{} (ID {}): Tillotson regions and cold curve",
                material.name, material.id
            ),
            Backdrop::Table { name, id, .. } => {
                format!("{name} (ID {id}): the table's domain and isotherms")
            }
        }
    }
}

/// Grey of the plane outside a table's grid.
const OFF_TABLE: RGBColor = RGBColor(225, 225, 225);

fn region_color(r: Region) -> RGBColor {
    match r {
        Region::I => RGBColor(222, 235, 247),
        Region::II => RGBColor(229, 245, 224),
        Region::III => RGBColor(254, 230, 206),
        Region::IV => RGBColor(252, 224, 221),
    }
}

/// Draws `backdrop` and `sets` of particles to a PNG at `path`. Curve points with u ≤ 0
/// cannot be shown on a log axis and are left out.
pub fn draw(
    path: &Path,
    backdrop: &Backdrop,
    ranges: PhaseRanges,
    sets: &[PointSet],
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    let (r0, r1) = ranges.density_kg_m3;
    let (u0, u1) = ranges.energy_j_kg;
    if !(r0 > 0.0 && r1 > r0 && u0 > 0.0 && u1 > u0) {
        return Err(err(format!(
            "axis ranges must be positive and increasing, got density {r0}..{r1} kg/m^3, energy {u0}..{u1} J/kg"
        )));
    }
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 750)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(backdrop.caption(), (FONT, 26))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((r0..r1).log_scale(), (u0..u1).log_scale())
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("density ρ (kg/m³)")
        .y_desc("specific internal energy u (J/kg)")
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 20))
        .draw()
        .map_err(|e| err(e.to_string()))?;

    match backdrop {
        Backdrop::Tillotson { material, cold } => {
            draw_regions(&mut chart, material, cold, ranges).map_err(&err)?
        }
        Backdrop::Table {
            domain, isotherms, ..
        } => draw_table_domain(&mut chart, domain, isotherms, ranges).map_err(&err)?,
    }
    for set in sets {
        let color = set.color;
        chart
            .draw_series(
                set.points
                    .iter()
                    .filter(|&&(r, u)| r >= r0 && r <= r1 && u >= u0 && u <= u1)
                    .map(|&p| Circle::new(p, 2, color.filled())),
            )
            .map_err(|e| err(e.to_string()))?
            .label(set.label.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
    }
    // A table's isotherms run high across the low densities, where a Tillotson diagram's
    // region IV is empty: each legend goes where its diagram has room.
    let corner = match backdrop {
        Backdrop::Tillotson { .. } => SeriesLabelPosition::UpperRight,
        Backdrop::Table { .. } => SeriesLabelPosition::LowerLeft,
    };
    super::draw_legend(&mut chart, corner).map_err(&err)?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// The chart [`draw`] draws on.
type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<
        plotters::coord::combinators::LogCoord<f64>,
        plotters::coord::combinators::LogCoord<f64>,
    >,
>;

/// Curve points that a log–log window over `ranges` can show.
fn visible(points: impl Iterator<Item = (f64, f64)>, ranges: PhaseRanges) -> Vec<(f64, f64)> {
    let ((r0, r1), (u0, u1)) = (ranges.density_kg_m3, ranges.energy_j_kg);
    points
        .filter(|&(r, u)| u > 0.0 && r >= r0 && r <= r1 && u <= u1)
        .map(|(r, u)| (r, u.max(u0)))
        .collect()
}

/// A Tillotson material's four regions, their boundaries and its cold curve.
fn draw_regions(
    chart: &mut Chart,
    m: &Tillotson,
    cold: &[(f64, f64)],
    ranges: PhaseRanges,
) -> Result<(), String> {
    let ((r0, r1), (u0, u1)) = (ranges.density_kg_m3, ranges.energy_j_kg);
    let rho0 = m.rho0_kg_m3.clamp(r0, r1);
    let (us, us2) = (m.us_j_kg.clamp(u0, u1), m.us2_j_kg.clamp(u0, u1));
    let boxes = [
        (Region::I, (rho0, u0), (r1, u1)),
        (Region::II, (r0, u0), (rho0, us)),
        (Region::III, (r0, us), (rho0, us2)),
        (Region::IV, (r0, us2), (rho0, u1)),
    ];
    for (region, a, b) in boxes {
        if a.0 >= b.0 || a.1 >= b.1 {
            continue;
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [a, b],
                region_color(region).filled(),
            )))
            .map_err(|e| e.to_string())?;
        // Label at the geometric centre of the box (log axes).
        let centre = ((a.0 * b.0).sqrt(), (a.1 * b.1).sqrt());
        chart
            .draw_series(std::iter::once(Text::new(
                region.as_str().to_string(),
                centre,
                (FONT, 28).into_font().color(&BLACK.mix(0.6)),
            )))
            .map_err(|e| e.to_string())?;
    }
    // Region boundaries: ρ = ρ0, and u = u_s, u = u_s' below ρ0.
    let boundaries = [
        vec![(rho0, u0), (rho0, u1)],
        vec![(r0, us), (rho0, us)],
        vec![(r0, us2), (rho0, us2)],
    ];
    for line in boundaries {
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(1)))
            .map_err(|e| e.to_string())?;
    }
    chart
        .draw_series(LineSeries::new(
            visible(cold.iter().copied(), ranges),
            BLUE.stroke_width(3),
        ))
        .map_err(|e| e.to_string())?
        .label("cold curve u_c(ρ) (C)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
    Ok(())
}

/// A table's grid domain (grey outside it) and its isotherms.
fn draw_table_domain(
    chart: &mut Chart,
    domain: &[(f64, f64, f64)],
    isotherms: &[(f64, Vec<(f64, f64)>)],
    ranges: PhaseRanges,
) -> Result<(), String> {
    let ((r0, r1), (u0, u1)) = (ranges.density_kg_m3, ranges.energy_j_kg);
    let inside: Vec<&(f64, f64, f64)> = domain
        .iter()
        .filter(|&&(r, _, _)| r >= r0 && r <= r1)
        .collect();
    if let (Some(first), Some(last)) = (inside.first(), inside.last()) {
        // The plane below the grid's lowest u and above its highest, each as one polygon
        // closed along the window's edge.
        let edge = |pick: fn(&(f64, f64, f64)) -> f64, u_edge: f64| {
            let mut outline: Vec<(f64, f64)> = inside
                .iter()
                .map(|&&d| (d.0, pick(&d).clamp(u0, u1)))
                .collect();
            outline.push((last.0, u_edge));
            outline.push((first.0, u_edge));
            outline
        };
        for (k, outline) in [edge(|d| d.1, u0), edge(|d| d.2, u1)]
            .into_iter()
            .enumerate()
        {
            let series = chart
                .draw_series(std::iter::once(Polygon::new(outline, OFF_TABLE.filled())))
                .map_err(|e| e.to_string())?;
            if k == 0 {
                series.label("off the table's grid").legend(|(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], OFF_TABLE.filled())
                });
            }
        }
    }
    for (k, (t_k, points)) in isotherms.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                visible(points.iter().copied(), ranges),
                color.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(format!("T = {t_k:.0} K"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    Ok(())
}

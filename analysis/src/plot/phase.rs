//! Phase diagrams of one material, and optionally particles scattered over them (the paper's
//! Figs. 5 and 10), on the u–ρ plane or the T–ρ plane: a Tillotson material's four regions
//! (with its cold curve on the u–ρ plane), or a tabulated material's grid domain and reference
//! curves (SESAME-style tables carry no phase boundary).
//!
//! The curves are passed in by the caller in the plane's own coordinates (they need the EOS,
//! which lives in the simulator); this module only draws.

use super::{register_fonts, PlotError, FONT};
use crate::material::{Material, Region, Tillotson};
use plotters::prelude::*;
use std::path::Path;

/// Which plane a phase diagram shows: density against specific energy, or against
/// temperature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plane {
    /// u–ρ: specific internal energy (J/kg) against density (kg/m³).
    #[default]
    EnergyDensity,
    /// T–ρ: temperature (K) against density (kg/m³).
    TemperatureDensity,
}

impl Plane {
    /// The plane's name, as figures and messages write it.
    pub fn as_str(self) -> &'static str {
        match self {
            Plane::EnergyDensity => "u–ρ",
            Plane::TemperatureDensity => "T–ρ",
        }
    }

    /// The symbol of the vertical axis's quantity.
    pub fn vertical_symbol(self) -> &'static str {
        match self {
            Plane::EnergyDensity => "u",
            Plane::TemperatureDensity => "T",
        }
    }

    /// The unit of the vertical axis.
    pub fn vertical_unit(self) -> &'static str {
        match self {
            Plane::EnergyDensity => "J/kg",
            Plane::TemperatureDensity => "K",
        }
    }

    fn vertical_desc(self) -> &'static str {
        match self {
            Plane::EnergyDensity => "specific internal energy u (J/kg)",
            Plane::TemperatureDensity => "temperature T (K)",
        }
    }
}

/// Axis ranges of a phase diagram, both > 0 (log axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseRanges {
    pub plane: Plane,
    pub density_kg_m3: (f64, f64),
    /// The vertical axis: u (J/kg) on the u–ρ plane, T (K) on the T–ρ plane.
    pub vertical: (f64, f64),
}

impl PhaseRanges {
    /// The paper's Fig. 5 window: 0.01 ρ0 to 3 ρ0, and 1e3 J/kg to 10 u_s' (on the T–ρ
    /// plane, 100 K to the temperature 10 u_s' above the cold curve, 10 u_s'/c_v).
    pub fn around(m: &Tillotson, plane: Plane) -> Self {
        PhaseRanges {
            plane,
            density_kg_m3: (0.01 * m.rho0_kg_m3, 3.0 * m.rho0_kg_m3),
            vertical: match plane {
                Plane::EnergyDensity => (1e3, 10.0 * m.us2_j_kg),
                Plane::TemperatureDensity => (1e2, 10.0 * m.us2_j_kg / m.cv_j_kg_k),
            },
        }
    }

    /// [`Self::around`] for a Tillotson material; for a tabulated one, 0.01 ρ0 to 3 ρ0, and
    /// 1e3 J/kg to 1e8 J/kg (beyond complete vaporisation of silicates and iron) or 100 K to
    /// 1e5 K.
    pub fn around_material(m: &Material, plane: Plane) -> Self {
        match m {
            Material::Tillotson(t) => Self::around(t, plane),
            Material::Table(t) => PhaseRanges {
                plane,
                density_kg_m3: (0.01 * t.rho0_kg_m3, 3.0 * t.rho0_kg_m3),
                vertical: match plane {
                    Plane::EnergyDensity => (1e3, 1e8),
                    Plane::TemperatureDensity => (1e2, 1e5),
                },
            },
        }
    }

    /// Whether (ρ, v) lies in the window.
    fn holds(&self, (rho, v): (f64, f64)) -> bool {
        let ((r0, r1), (v0, v1)) = (self.density_kg_m3, self.vertical);
        rho >= r0 && rho <= r1 && v >= v0 && v <= v1
    }
}

/// A set of particles to scatter, with a legend label.
pub struct PointSet<'a> {
    pub label: String,
    /// (ρ in kg/m³, u in J/kg or T in K, as the plane is).
    pub points: &'a [(f64, f64)],
    pub color: RGBColor,
}

/// What the particles are drawn over, in the plane's coordinates ((ρ, u) or (ρ, T)).
pub enum Backdrop<'a> {
    /// A Tillotson material's regions: the boundaries u = u_s (`incipient`) and u = u_s'
    /// (`complete`) below ρ0 as curves ordered by density (two points each on the u–ρ plane),
    /// and its cold curve where the plane can show it (u–ρ; on the T–ρ plane it is T = 0).
    Tillotson {
        material: &'a Tillotson,
        incipient: &'a [(f64, f64)],
        complete: &'a [(f64, f64)],
        cold: Option<&'a [(f64, f64)]>,
    },
    /// A tabulated material: the lowest and highest value its grid holds at each density
    /// ((ρ, low, high)), and labelled reference curves (isotherms, isentropes).
    Table {
        name: &'a str,
        id: i32,
        domain: &'a [(f64, f64, f64)],
        curves: &'a [(String, Vec<(f64, f64)>)],
    },
}

impl Backdrop<'_> {
    fn caption(&self, plane: Plane) -> String {
        match self {
            Backdrop::Tillotson { material, cold, .. } => format!(
                "{} (ID {}), {}: Tillotson regions{}",
                material.name,
                material.id,
                plane.as_str(),
                if cold.is_some() {
                    " and cold curve"
                } else {
                    ""
                }
            ),
            Backdrop::Table { name, id, .. } => {
                format!("{name} (ID {id}), {}: the table's domain", plane.as_str())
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

/// Draws `backdrop` and `sets` of particles to a PNG at `path`. Curve points with a
/// vertical value ≤ 0 cannot be shown on a log axis and are left out.
pub fn draw(
    path: &Path,
    backdrop: &Backdrop,
    ranges: PhaseRanges,
    sets: &[PointSet],
) -> Result<(), PlotError> {
    let err = PlotError::at(path);
    let (r0, r1) = ranges.density_kg_m3;
    let (v0, v1) = ranges.vertical;
    if !(r0 > 0.0 && r1 > r0 && v0 > 0.0 && v1 > v0) {
        return Err(err(format!(
            "axis ranges must be positive and increasing, got density {r0}..{r1} kg/m^3, vertical {v0}..{v1} {}",
            ranges.plane.vertical_unit()
        )));
    }
    register_fonts();
    let root = BitMapBackend::new(path, (1000, 750)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(backdrop.caption(ranges.plane), (FONT, 26))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((r0..r1).log_scale(), (v0..v1).log_scale())
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("density ρ (kg/m³)")
        .y_desc(ranges.plane.vertical_desc())
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 20))
        .draw()
        .map_err(|e| err(e.to_string()))?;

    match backdrop {
        Backdrop::Tillotson {
            material,
            incipient,
            complete,
            cold,
        } => draw_regions(&mut chart, material, [incipient, complete], *cold, ranges)
            .map_err(&err)?,
        Backdrop::Table { domain, curves, .. } => {
            draw_table_domain(&mut chart, domain, curves, ranges).map_err(&err)?
        }
    }
    for set in sets {
        let color = set.color;
        chart
            .draw_series(
                set.points
                    .iter()
                    .filter(|&&p| ranges.holds(p))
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
    // A legend box with no entries would be an empty frame (a T–ρ plane of Tillotson regions
    // alone labels nothing).
    let labelled = !sets.is_empty()
        || matches!(
            backdrop,
            Backdrop::Table { .. } | Backdrop::Tillotson { cold: Some(_), .. }
        );
    if labelled {
        super::draw_legend(&mut chart, corner).map_err(&err)?;
    }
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

/// Curve points that a log–log window over `ranges` can show, pulled up to its bottom edge.
fn visible(points: impl Iterator<Item = (f64, f64)>, ranges: PhaseRanges) -> Vec<(f64, f64)> {
    let ((r0, r1), (v0, v1)) = (ranges.density_kg_m3, ranges.vertical);
    points
        .filter(|&(r, v)| v > 0.0 && r >= r0 && r <= r1 && v <= v1)
        .map(|(r, v)| (r, v.max(v0)))
        .collect()
}

/// The part of a region boundary below ρ0 inside the window, clamped to its vertical edges,
/// from its low-density end to ρ0.
fn boundary_below(curve: &[(f64, f64)], rho0: f64, ranges: PhaseRanges) -> Vec<(f64, f64)> {
    let ((r0, _), (v0, v1)) = (ranges.density_kg_m3, ranges.vertical);
    curve
        .iter()
        .filter(|&&(r, v)| r >= r0 && r <= rho0 && v.is_finite())
        .map(|&(r, v)| (r, v.clamp(v0, v1)))
        .collect()
}

/// The boundary's value at the density nearest `rho` (log distance).
fn value_near(curve: &[(f64, f64)], rho: f64) -> Option<f64> {
    curve
        .iter()
        .min_by(|a, b| (a.0 / rho).ln().abs().total_cmp(&(b.0 / rho).ln().abs()))
        .map(|p| p.1)
}

/// A Tillotson material's four regions, their boundaries ([incipient, complete] vaporisation
/// below ρ0) and, where given, its cold curve.
fn draw_regions(
    chart: &mut Chart,
    m: &Tillotson,
    [incipient, complete]: [&[(f64, f64)]; 2],
    cold: Option<&[(f64, f64)]>,
    ranges: PhaseRanges,
) -> Result<(), String> {
    let ((r0, r1), (v0, v1)) = (ranges.density_kg_m3, ranges.vertical);
    let rho0 = m.rho0_kg_m3.clamp(r0, r1);
    let low = boundary_below(incipient, rho0, ranges);
    let high = boundary_below(complete, rho0, ranges);
    let reversed = |c: &[(f64, f64)]| c.iter().rev().copied().collect::<Vec<_>>();
    // Each region's outline, with the density at its label and the values its label sits
    // between there.
    let centre = (r0 * rho0).sqrt();
    let (at_low, at_high) = (value_near(&low, centre), value_near(&high, centre));
    let regions = [
        (
            Region::I,
            vec![(rho0, v0), (r1, v0), (r1, v1), (rho0, v1)],
            (rho0 * r1).sqrt(),
            Some((v0, v1)),
        ),
        (
            Region::II,
            [vec![(rho0, v0), (r0, v0)], low.clone()].concat(),
            centre,
            at_low.map(|l| (v0, l)),
        ),
        (
            Region::III,
            [low.clone(), reversed(&high)].concat(),
            centre,
            at_low.zip(at_high),
        ),
        (
            Region::IV,
            [high.clone(), vec![(rho0, v1), (r0, v1)]].concat(),
            centre,
            at_high.map(|h| (h, v1)),
        ),
    ];
    for (region, outline, label_rho, between) in regions {
        if outline.len() < 3 {
            continue;
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                region_color(region).filled(),
            )))
            .map_err(|e| e.to_string())?;
        // The label sits midway (log axes) between the region's lower and upper edges.
        let Some((a, b)) = between.filter(|(a, b)| b > a) else {
            continue;
        };
        chart
            .draw_series(std::iter::once(Text::new(
                region.as_str().to_string(),
                (label_rho, (a * b).sqrt()),
                (FONT, 28).into_font().color(&BLACK.mix(0.6)),
            )))
            .map_err(|e| e.to_string())?;
    }
    // Region boundaries: ρ = ρ0, and the vaporisation boundaries below ρ0.
    for line in [vec![(rho0, v0), (rho0, v1)], low, high] {
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(1)))
            .map_err(|e| e.to_string())?;
    }
    if let Some(cold) = cold {
        chart
            .draw_series(LineSeries::new(
                visible(cold.iter().copied(), ranges),
                BLUE.stroke_width(3),
            ))
            .map_err(|e| e.to_string())?
            .label("cold curve u_c(ρ) (C)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
    }
    Ok(())
}

/// A table's grid domain (grey outside it) and its reference curves.
fn draw_table_domain(
    chart: &mut Chart,
    domain: &[(f64, f64, f64)],
    curves: &[(String, Vec<(f64, f64)>)],
    ranges: PhaseRanges,
) -> Result<(), String> {
    let ((r0, r1), (v0, v1)) = (ranges.density_kg_m3, ranges.vertical);
    let inside: Vec<&(f64, f64, f64)> = domain
        .iter()
        .filter(|&&(r, _, _)| r >= r0 && r <= r1)
        .collect();
    if let (Some(first), Some(last)) = (inside.first(), inside.last()) {
        // The plane below the grid's lowest value and above its highest, each as one
        // polygon closed along the window's edge.
        let edge = |pick: fn(&(f64, f64, f64)) -> f64, v_edge: f64| {
            let mut outline: Vec<(f64, f64)> = inside
                .iter()
                .map(|&&d| (d.0, pick(&d).clamp(v0, v1)))
                .collect();
            outline.push((last.0, v_edge));
            outline.push((first.0, v_edge));
            outline
        };
        for (k, outline) in [edge(|d| d.1, v0), edge(|d| d.2, v1)]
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
    for (k, (label, points)) in curves.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                visible(points.iter().copied(), ranges),
                color.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    Ok(())
}

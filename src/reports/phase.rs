//! u–ρ phase diagrams (the paper's Figs. 5 and 10): chosen particles over their material's
//! map of the plane, one figure per material: a Tillotson material's four regions and cold
//! curve, or a tabulated material's grid domain and isotherms.

use crate::eos::{Eos, MaterialEos};
use anyhow::bail;
use gi_analysis::bound::{BoundOptions, OriginRule};
use gi_analysis::plot::phase::{self, Backdrop, PhaseRanges, PointSet};
use gi_analysis::regions::{self, Region};
use gi_analysis::snapshot::{Particles, Snapshot};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// Densities at which the cold curve, a table's domain and its isotherms are drawn across a
/// diagram's window.
const CURVE_POINTS: usize = 400;
/// The isotherms drawn over a tabulated material (K): from a planet's surface to vapour.
const ISOTHERMS_K: [f64; 6] = [1e3, 2e3, 5e3, 1e4, 2e4, 5e4];

/// How particles are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourBy {
    Material,
    /// Target or impactor, from the particle IDs.
    Origin,
}

/// What to draw.
#[derive(Debug, Clone)]
pub struct PhasePlot {
    pub region: Region,
    pub colour_by: ColourBy,
    /// How clumps, the disc and the bodies of origin are found.
    pub bound: BoundOptions,
    /// The PNG; with several materials each figure's name gets the material's name.
    pub out: PathBuf,
}

/// One figure drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseFigure {
    pub material: String,
    /// Particles of the material in the region.
    pub particles: usize,
    /// Of them, below the cold curve.
    pub below_cold_curve: usize,
    /// Of them, with u ≤ 0 (not drawn on the log axis; counted, not hidden).
    pub not_drawn: usize,
    pub path: PathBuf,
}

const ORIGIN_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(80, 80, 80),
];

/// The cold curve (ρ, u_c) at `n` log-spaced densities over `density_kg_m3`, for drawing.
pub fn cold_curve_points(eos: &dyn Eos, density_kg_m3: (f64, f64), n: usize) -> Vec<(f64, f64)> {
    logspace(density_kg_m3, n)
        .map(|rho| (rho, eos.cold_energy(rho)))
        .collect()
}

/// `n` log-spaced values from `lo` to `hi`.
pub fn logspace((lo, hi): (f64, f64), n: usize) -> impl Iterator<Item = f64> {
    let step = if n > 1 {
        (hi / lo).ln() / (n - 1) as f64
    } else {
        0.0
    };
    (0..n).map(move |i| lo * (step * i as f64).exp())
}

/// Draws `sets` of one material (its EOS `eos`) over its map of the u–ρ plane to `path`.
pub fn draw(
    path: &Path,
    eos: &MaterialEos,
    ranges: PhaseRanges,
    sets: &[PointSet],
) -> anyhow::Result<()> {
    match eos {
        MaterialEos::Tillotson(t) => {
            let cold = cold_curve_points(t, ranges.density_kg_m3, CURVE_POINTS);
            let backdrop = Backdrop::Tillotson {
                material: t.params(),
                cold: &cold,
            };
            phase::draw(path, &backdrop, ranges, sets)?;
        }
        MaterialEos::Table(t) => {
            let densities: Vec<f64> = logspace(ranges.density_kg_m3, CURVE_POINTS).collect();
            let domain: Vec<(f64, f64, f64)> = densities
                .iter()
                .map(|&rho| {
                    let (lo, hi) = t.table().energy_range(rho);
                    (rho, lo, hi)
                })
                .collect();
            let isotherms: Vec<(f64, Vec<(f64, f64)>)> = ISOTHERMS_K
                .iter()
                .map(|&t_k| {
                    let points = densities
                        .iter()
                        .map(|&rho| (rho, t.energy_at_temperature(rho, t_k)))
                        .collect();
                    (t_k, points)
                })
                .collect();
            let backdrop = Backdrop::Table {
                name: &t.material().name,
                id: t.material().id,
                domain: &domain,
                isotherms: &isotherms,
            };
            phase::draw(path, &backdrop, ranges, sets)?;
        }
    }
    Ok(())
}

/// The region's particles of every material in `snap`, one figure each.
pub fn draw_region(snap: &Snapshot, plot: &PhasePlot) -> anyhow::Result<Vec<PhaseFigure>> {
    let p = &snap.particles;
    let chosen = regions::select(p, &snap.materials, plot.region, &plot.bound)?;
    if chosen.is_empty() {
        bail!("the {:?} region holds no particles", plot.region);
    }
    let mut ids: Vec<i32> = chosen.iter().map(|&i| p.material_ids[i]).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut figures = Vec::new();
    for &id in &ids {
        let m = snap.materials.by_id(id)?;
        let eos = MaterialEos::new(m)?;
        let of_material: Vec<usize> = chosen
            .iter()
            .copied()
            .filter(|&i| p.material_ids[i] == id)
            .collect();
        let groups = groups_of(plot, m.name(), p, &of_material);
        let ranges = ranges_holding(
            PhaseRanges::around_material(m),
            groups.iter().flat_map(|g| g.points.iter()),
        );
        let sets: Vec<PointSet> = groups
            .iter()
            .map(|g| PointSet {
                label: format!("{} ({} particles)", g.label, g.points.len()),
                points: &g.points,
                color: g.colour,
            })
            .collect();
        let out = path_for(&plot.out, m.name(), ids.len() > 1);
        draw(&out, &eos, ranges, &sets)?;
        figures.push(PhaseFigure {
            material: m.name().to_string(),
            particles: of_material.len(),
            below_cold_curve: of_material
                .iter()
                .filter(|&&i| p.internal_energies_j_kg[i] < eos.cold_energy(p.densities_kg_m3[i]))
                .count(),
            not_drawn: of_material
                .iter()
                .filter(|&&i| p.internal_energies_j_kg[i] <= 0.0)
                .count(),
            path: out,
        });
    }
    Ok(figures)
}

fn path_for(out: &Path, material: &str, several: bool) -> PathBuf {
    if !several {
        return out.to_path_buf();
    }
    let stem = out
        .file_stem()
        .map_or("phase".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}_{material}.png"))
}

/// Particles of one colour in the diagram.
struct Group {
    label: String,
    colour: RGBColor,
    /// (ρ kg/m³, u J/kg)
    points: Vec<(f64, f64)>,
}

fn groups_of(plot: &PhasePlot, name: &str, p: &Particles, of_material: &[usize]) -> Vec<Group> {
    match plot.colour_by {
        ColourBy::Material => vec![Group {
            label: name.to_string(),
            colour: ORIGIN_COLOURS[0],
            points: points(p, of_material),
        }],
        ColourBy::Origin => {
            let rule: &OriginRule = &plot.bound.origin;
            (0..3u64)
                .map(|body| {
                    let members: Vec<usize> = of_material
                        .iter()
                        .copied()
                        .filter(|&i| rule.body(p.ids[i]).min(2) == body)
                        .collect();
                    Group {
                        label: ["target", "impactor", "other bodies"][body as usize].into(),
                        colour: ORIGIN_COLOURS[body as usize],
                        points: points(p, &members),
                    }
                })
                .filter(|g| !g.points.is_empty())
                .collect()
        }
    }
}

fn points(p: &Particles, members: &[usize]) -> Vec<(f64, f64)> {
    members
        .iter()
        .filter(|&&i| p.internal_energies_j_kg[i] > 0.0)
        .map(|&i| (p.densities_kg_m3[i], p.internal_energies_j_kg[i]))
        .collect()
}

/// The material's default window widened to hold every point.
fn ranges_holding<'a>(base: PhaseRanges, pts: impl Iterator<Item = &'a (f64, f64)>) -> PhaseRanges {
    let (mut r, mut u) = (base.density_kg_m3, base.energy_j_kg);
    for &(rho, e) in pts {
        r = (r.0.min(rho / 1.2), r.1.max(rho * 1.2));
        u = (u.0.min(e / 1.2), u.1.max(e * 1.2));
    }
    PhaseRanges {
        density_kg_m3: r,
        energy_j_kg: u,
    }
}

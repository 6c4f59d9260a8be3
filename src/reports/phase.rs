//! Phase diagrams (the paper's Figs. 5 and 10), on the u–ρ or the T–ρ plane: chosen particles
//! over their material's map of the plane, one figure per material. A Tillotson material shows
//! its four regions (and on the u–ρ plane its cold curve); a tabulated material its grid
//! domain with isotherms on the u–ρ plane, and level sets of the table's own entropy on the
//! T–ρ plane (which below ρ0, where a table's pressure is clipped at zero, are not the
//! adiabats du = P/ρ² dρ that ISPH follows, `src/eos/isentrope.rs`).

use crate::eos::TabulatedEos;
use crate::eos::{Eos, MaterialEos};
use anyhow::bail;
use gi_analysis::bound::{BoundOptions, OriginRule};
use gi_analysis::plot::phase::{self, Backdrop, PhaseRanges, Plane, PointSet};
use gi_analysis::regions::{self, Region};
use gi_analysis::snapshot::{Particles, Snapshot};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// Densities at which the cold curve, a table's domain and its isotherms are drawn across a
/// diagram's window.
const CURVE_POINTS: usize = 400;
/// The isotherms drawn over a tabulated material's u–ρ plane (K), from a planet's surface to
/// vapour; on its T–ρ plane, the isentropes through these temperatures at ρ0.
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
    pub plane: Plane,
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
    /// Of them, with u ≤ 0 (or T ≤ 0 on the T–ρ plane): not drawn on the log axis; counted,
    /// not hidden.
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

/// Draws `sets` of one material (its EOS `eos`) over its map of the plane `ranges` names
/// to `path`.
pub fn draw(
    path: &Path,
    eos: &MaterialEos,
    ranges: PhaseRanges,
    sets: &[PointSet],
) -> anyhow::Result<()> {
    let (r0, r1) = ranges.density_kg_m3;
    let densities: Vec<f64> = logspace(ranges.density_kg_m3, CURVE_POINTS).collect();
    match eos {
        MaterialEos::Tillotson(t) => {
            let m = t.params();
            // The vaporisation boundaries u = u_s and u = u_s' below ρ0: straight on the
            // u–ρ plane, T(ρ, u_s) on the T–ρ plane.
            let below_rho0: Vec<f64> =
                logspace((r0, m.rho0_kg_m3.clamp(r0, r1)), CURVE_POINTS).collect();
            let boundary = |u: f64| -> Vec<(f64, f64)> {
                below_rho0
                    .iter()
                    .map(|&rho| (rho, vertical(eos, ranges.plane, rho, u)))
                    .collect()
            };
            let (incipient, complete) = (boundary(m.us_j_kg), boundary(m.us2_j_kg));
            let cold = (ranges.plane == Plane::EnergyDensity)
                .then(|| cold_curve_points(t, ranges.density_kg_m3, CURVE_POINTS));
            let backdrop = Backdrop::Tillotson {
                material: m,
                incipient: &incipient,
                complete: &complete,
                cold: cold.as_deref(),
            };
            phase::draw(path, &backdrop, ranges, sets)?;
        }
        MaterialEos::Table(t) => {
            let (domain, curves) = match ranges.plane {
                Plane::EnergyDensity => (energy_domain(t, &densities), isotherms(t, &densities)),
                Plane::TemperatureDensity => {
                    (temperature_domain(t, &densities), isentropes(t, &densities))
                }
            };
            let backdrop = Backdrop::Table {
                name: &t.material().name,
                id: t.material().id,
                domain: &domain,
                curves: &curves,
            };
            phase::draw(path, &backdrop, ranges, sets)?;
        }
    }
    Ok(())
}

/// A state's value on the plane's vertical axis: u (J/kg) or T (K).
fn vertical(eos: &MaterialEos, plane: Plane, rho_kg_m3: f64, u_j_kg: f64) -> f64 {
    match plane {
        Plane::EnergyDensity => u_j_kg,
        Plane::TemperatureDensity => eos.temperature(rho_kg_m3, u_j_kg),
    }
}

/// The lowest and highest u the table's grid holds at each density.
fn energy_domain(t: &TabulatedEos, densities: &[f64]) -> Vec<(f64, f64, f64)> {
    densities
        .iter()
        .map(|&rho| {
            let (lo, hi) = t.table().energy_range(rho);
            (rho, lo, hi)
        })
        .collect()
}

/// The table's temperature axis at each of the densities its density axis spans.
fn temperature_domain(t: &TabulatedEos, densities: &[f64]) -> Vec<(f64, f64, f64)> {
    let table = t.table();
    // A table's axes hold at least two nodes each (checked on reading).
    let (rho, temps) = (table.densities_kg_m3(), table.temperatures_k());
    let (t_lo, t_hi) = (temps[0], temps[temps.len() - 1]);
    let (rho_lo, rho_hi) = (rho[0], rho[rho.len() - 1]);
    densities
        .iter()
        .filter(|&&r| r >= rho_lo && r <= rho_hi)
        .map(|&r| (r, t_lo, t_hi))
        .collect()
}

/// The isotherms of [`ISOTHERMS_K`] on the u–ρ plane.
fn isotherms(t: &TabulatedEos, densities: &[f64]) -> Vec<(String, Vec<(f64, f64)>)> {
    ISOTHERMS_K
        .iter()
        .map(|&t_k| {
            let points = densities
                .iter()
                .map(|&rho| (rho, t.energy_at_temperature(rho, t_k)))
                .collect();
            (format!("T = {t_k:.0} K"), points)
        })
        .collect()
}

/// The isentropes of the table's entropy through (ρ0, T) for T in [`ISOTHERMS_K`], on the
/// T–ρ plane. Densities where the isentrope leaves the grid are left out, not drawn along its
/// edge.
fn isentropes(t: &TabulatedEos, densities: &[f64]) -> Vec<(String, Vec<(f64, f64)>)> {
    let table = t.table();
    let rho0 = t.material().rho0_kg_m3;
    ISOTHERMS_K
        .iter()
        .map(|&t_k| {
            let u0 = t.energy_at_temperature(rho0, t_k);
            let s = table.state(rho0, u0).entropy_j_kg_k;
            let points = densities
                .iter()
                .filter_map(|&rho| {
                    let (u, off) = table.energy_at_entropy(rho, s);
                    let state = table.state(rho, u);
                    (!off.any() && !state.off_grid.any()).then_some((rho, state.temperature_k))
                })
                .collect();
            (format!("s = {s:.0} J/K/kg ({t_k:.0} K at ρ0)"), points)
        })
        .collect()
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
        let on_plane = |members: &[usize]| points(p, members, &eos, plot.plane);
        let groups = groups_of(plot, m.name(), p, &of_material, on_plane);
        let ranges = ranges_holding(
            PhaseRanges::around_material(m, plot.plane),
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
            // The groups hold every drawable particle of the material once.
            not_drawn: of_material.len() - groups.iter().map(|g| g.points.len()).sum::<usize>(),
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
    /// (ρ kg/m³, u J/kg or T K)
    points: Vec<(f64, f64)>,
}

/// The particles `of_material` in colour groups, placed on the plane by `on_plane`.
fn groups_of(
    plot: &PhasePlot,
    name: &str,
    p: &Particles,
    of_material: &[usize],
    on_plane: impl Fn(&[usize]) -> Vec<(f64, f64)>,
) -> Vec<Group> {
    match plot.colour_by {
        ColourBy::Material => vec![Group {
            label: name.to_string(),
            colour: ORIGIN_COLOURS[0],
            points: on_plane(of_material),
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
                        points: on_plane(&members),
                    }
                })
                .filter(|g| !g.points.is_empty())
                .collect()
        }
    }
}

/// The members' places on the plane, (ρ, u) or (ρ, T), leaving out those a log axis cannot
/// show (u ≤ 0, or T ≤ 0 below a Tillotson cold curve).
pub fn points(
    p: &Particles,
    members: &[usize],
    eos: &MaterialEos,
    plane: Plane,
) -> Vec<(f64, f64)> {
    members
        .iter()
        .map(|&i| {
            let (rho, u) = (p.densities_kg_m3[i], p.internal_energies_j_kg[i]);
            (rho, u, vertical(eos, plane, rho, u))
        })
        .filter(|&(_, u, v)| u > 0.0 && v > 0.0)
        .map(|(rho, _, v)| (rho, v))
        .collect()
}

/// The material's default window widened to hold every point.
fn ranges_holding<'a>(base: PhaseRanges, pts: impl Iterator<Item = &'a (f64, f64)>) -> PhaseRanges {
    let (mut r, mut v) = (base.density_kg_m3, base.vertical);
    for &(rho, e) in pts {
        r = (r.0.min(rho / 1.2), r.1.max(rho * 1.2));
        v = (v.0.min(e / 1.2), v.1.max(e * 1.2));
    }
    PhaseRanges {
        density_kg_m3: r,
        vertical: v,
        ..base
    }
}

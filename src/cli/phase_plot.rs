//! `gi phase-plot`: u–ρ scatter of chosen particles over the Tillotson regions and the cold
//! curve of their material (the paper's Figs. 5 and 10).

use super::analyze::read_snapshot;
use crate::eos::{Eos, TillotsonEos};
use anyhow::bail;
use gi_analysis::bound::{self, BoundOptions, OriginRule};
use gi_analysis::clumps::DEFAULT_LINKING;
use gi_analysis::disc::{self, DiscDefinition};
use gi_analysis::plot::phase::{self, PhaseRanges, PointSet};
use gi_analysis::regions;
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum RegionArg {
    /// Material between the planet and the impactor remnant.
    Arm,
    /// The impactor remnant: the second most massive self-bound clump.
    Remnant,
    /// The disc: bound material below ρ0 (`gi analyze disc`).
    Disc,
    /// The planet: the most massive self-bound clump.
    Planet,
    /// Every particle.
    All,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ColourBy {
    Material,
    /// Target or impactor, from the particle IDs.
    Origin,
}

/// u–ρ phase diagram of a snapshot's particles over the four Tillotson regions and the cold
/// curve.
///
/// Regions of the snapshot: the planet and the impactor remnant are the two most massive
/// self-bound clumps (friends-of-friends with linking length --linking × H, then particles
/// unbound to the clump's mass removed until none leaves); the arm is the material of neither
/// clump, outside both, whose projection on the line between their centres falls between them, within the
/// larger clump radius of that line; the disc is the bound material below its reference
/// density ρ0 (the paper's definition, as `gi analyze disc`). One PNG per material: with
/// several, the material's name is added to the file name.
#[derive(Debug, clap::Args)]
pub struct PhasePlotArgs {
    /// Snapshot (gi or SWIFT).
    snapshot: PathBuf,
    /// Which particles to show.
    #[arg(long, value_enum, default_value_t = RegionArg::All)]
    region: RegionArg,
    /// Colour the particles by material or by body of origin.
    #[arg(long = "colour-by", alias = "color-by", value_enum, default_value_t = ColourBy::Origin)]
    colour_by: ColourBy,
    /// Friends-of-friends linking length as a fraction of the support H.
    #[arg(long, default_value_t = DEFAULT_LINKING)]
    linking: f64,
    /// Particle IDs at or above this are the impactor's (SWIFT set-ups); default gi's
    /// convention (body k has IDs from k·1e12).
    #[arg(long, value_name = "ID")]
    impactor_ids_from: Option<u64>,
    /// Output PNG.
    #[arg(long, value_name = "FILE.png", default_value = "phase.png")]
    out: PathBuf,
}

const ORIGIN_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(80, 80, 80),
];

fn selected(
    args: &PhasePlotArgs,
    snap: &gi_analysis::snapshot::Snapshot,
) -> anyhow::Result<Vec<usize>> {
    let p = &snap.particles;
    let need_regions = matches!(
        args.region,
        RegionArg::Arm | RegionArg::Remnant | RegionArg::Planet
    );
    if need_regions {
        let Some(r) = regions::find(p, args.linking) else {
            bail!("{}: no self-bound clump found", args.snapshot.display());
        };
        return Ok(match args.region {
            RegionArg::Planet => r.planet.members,
            RegionArg::Remnant | RegionArg::Arm if r.remnant.is_none() => bail!(
                "{}: only one self-bound clump: the impactor has merged, there is no remnant or arm",
                args.snapshot.display()
            ),
            RegionArg::Remnant => r.remnant.map(|c| c.members).unwrap_or_default(),
            _ => r.arm,
        });
    }
    Ok(match args.region {
        RegionArg::Disc => {
            let b = bound::analyse(p, &options(args));
            disc::analyse(p, &b, &snap.materials, DiscDefinition::Density, 1).members
        }
        _ => (0..p.len()).collect(),
    })
}

fn options(args: &PhasePlotArgs) -> BoundOptions {
    BoundOptions {
        linking: args.linking,
        origin: origin_rule(args),
        ..BoundOptions::default()
    }
}

fn origin_rule(args: &PhasePlotArgs) -> OriginRule {
    args.impactor_ids_from
        .map_or(OriginRule::BodyIdStride, OriginRule::ImpactorIdsFrom)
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

pub fn run(args: PhasePlotArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.linking > 0.0, "--linking must be > 0");
    let snap = read_snapshot(&args.snapshot)?;
    let p = &snap.particles;
    let chosen = selected(&args, &snap)?;
    if chosen.is_empty() {
        bail!(
            "{}: the {:?} region holds no particles",
            args.snapshot.display(),
            args.region
        );
    }
    let mut ids: Vec<i32> = chosen.iter().map(|&i| p.material_ids[i]).collect();
    ids.sort_unstable();
    ids.dedup();
    for &id in &ids {
        let m = snap.materials.by_id(id)?;
        let eos = TillotsonEos::new(m.clone());
        let of_material: Vec<usize> = chosen
            .iter()
            .copied()
            .filter(|&i| p.material_ids[i] == id)
            .collect();
        // u ≤ 0 cannot sit on a log axis: counted, not hidden.
        let hidden = of_material
            .iter()
            .filter(|&&i| p.internal_energies_j_kg[i] <= 0.0)
            .count();
        let groups = groups_of(&args, m, p, &of_material);
        let ranges = ranges_holding(
            PhaseRanges::around(m),
            groups.iter().flat_map(|g| g.points.iter()),
        );
        let cold = super::eos::cold_curve_points(&eos, ranges);
        let sets: Vec<PointSet> = groups
            .iter()
            .map(|g| PointSet {
                label: format!("{} ({} particles)", g.label, g.points.len()),
                points: &g.points,
                color: g.colour,
            })
            .collect();
        let below_cold = of_material
            .iter()
            .filter(|&&i| p.internal_energies_j_kg[i] < eos.cold_energy(p.densities_kg_m3[i]))
            .count();
        let out = path_for(&args.out, &m.name, ids.len() > 1);
        phase::draw(&out, m, &cold, ranges, &sets)?;
        println!(
            "{}: {:?} region, {} {} particles; {} below the cold curve{}; wrote {}",
            args.snapshot.display(),
            args.region,
            of_material.len(),
            m.name,
            below_cold,
            if hidden > 0 {
                format!(", {hidden} with u ≤ 0 not drawn (log axis)")
            } else {
                String::new()
            },
            out.display()
        );
    }
    Ok(())
}

/// Particles of one colour in the diagram.
struct Group {
    label: String,
    colour: RGBColor,
    /// (ρ kg/m³, u J/kg)
    points: Vec<(f64, f64)>,
}

fn groups_of(
    args: &PhasePlotArgs,
    m: &gi_analysis::material::Tillotson,
    p: &gi_analysis::snapshot::Particles,
    of_material: &[usize],
) -> Vec<Group> {
    match args.colour_by {
        ColourBy::Material => vec![Group {
            label: m.name.clone(),
            colour: ORIGIN_COLOURS[0],
            points: points(p, of_material),
        }],
        ColourBy::Origin => {
            let rule = origin_rule(args);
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

fn points(p: &gi_analysis::snapshot::Particles, members: &[usize]) -> Vec<(f64, f64)> {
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

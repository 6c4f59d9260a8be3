//! `gi phase-plot`: u–ρ or T–ρ scatter of chosen particles over their material's map of the
//! plane (the paper's Figs. 5 and 10), drawn by [`crate::reports::phase`].

use super::{read_snapshot, RegionArg};
use crate::reports::phase::{draw_region, ColourBy as Colouring, PhasePlot};
use anyhow::Context;
use gi_analysis::bound::{BoundOptions, OriginRule};
use gi_analysis::clumps::DEFAULT_LINKING;
use gi_analysis::plot::phase::Plane;
use std::path::PathBuf;

/// The plane of a phase diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum PlaneArg {
    /// Specific internal energy u (J/kg) against density ρ (kg/m³).
    URho,
    /// Temperature T (K) against density ρ (kg/m³); a Tillotson material's T is
    /// (u − u_c(ρ))/c_v, a table's its own.
    TRho,
}

impl From<PlaneArg> for Plane {
    fn from(p: PlaneArg) -> Plane {
        match p {
            PlaneArg::URho => Plane::EnergyDensity,
            PlaneArg::TRho => Plane::TemperatureDensity,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ColourBy {
    Material,
    /// Target or impactor, from the particle IDs.
    Origin,
}

/// Phase diagram (u–ρ, or T–ρ with --plane t-rho) of a snapshot's particles over their
/// material's map of the plane: a Tillotson material's four regions (and on the u–ρ plane its
/// cold curve), a tabulated material's grid domain with isotherms (u–ρ) or level sets of its
/// own entropy (T–ρ).
///
/// Regions of the snapshot: the planet and the impactor remnant are the two most massive
/// self-bound clumps (friends-of-friends with linking length --linking × H, then particles
/// unbound to the clump's mass removed until none leaves); the arm is the material of neither
/// clump, outside both, whose projection on the line between their centres falls between them, within the
/// larger clump radius of that line; the disc is `gi analyze disc`'s default, the bound
/// material whose periapsis lies outside the planet's measured radius. One PNG per material: with
/// several, the material's name is added to the file name.
#[derive(Debug, clap::Args)]
pub struct PhasePlotArgs {
    /// Snapshot (gi or SWIFT).
    snapshot: PathBuf,
    /// Which particles to show.
    #[arg(long, value_enum, default_value_t = RegionArg::All)]
    region: RegionArg,
    /// Which plane to draw.
    #[arg(long, value_enum, default_value_t = PlaneArg::URho)]
    plane: PlaneArg,
    /// Colour the particles by material or by body of origin.
    #[arg(long = "colour-by", alias = "color-by", value_enum, default_value_t = ColourBy::Origin)]
    colour_by: ColourBy,
    /// Friends-of-friends linking length as a fraction of the support H.
    #[arg(long, default_value_t = DEFAULT_LINKING)]
    linking: f64,
    /// Which particle IDs were the impactor's (SWIFT set-ups): FROM..TO (TO excluded),
    /// FROM.., or @FILE; default gi's convention (body k has IDs from k·1e12).
    #[arg(long, value_name = "FROM..TO|@FILE", value_parser = super::parse_origin)]
    impactor_ids: Option<OriginRule>,
    /// Output PNG.
    #[arg(long, value_name = "FILE.png", default_value = "phase.png")]
    out: PathBuf,
}

pub fn run(args: PhasePlotArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.linking > 0.0, "--linking must be > 0");
    let snap = read_snapshot(&args.snapshot)?;
    let plot = PhasePlot {
        region: args.region.into(),
        plane: args.plane.into(),
        colour_by: match args.colour_by {
            ColourBy::Material => Colouring::Material,
            ColourBy::Origin => Colouring::Origin,
        },
        bound: BoundOptions {
            linking: args.linking,
            origin: args.impactor_ids.clone().unwrap_or_default(),
            ..BoundOptions::default()
        },
        out: args.out,
    };
    let figures = draw_region(&snap, &plot).with_context(|| args.snapshot.display().to_string())?;
    for f in figures {
        println!(
            "{}: {:?} region, {} plane, {} {} particles; {} below the cold curve{}; wrote {}",
            args.snapshot.display(),
            args.region,
            Plane::from(args.plane).as_str(),
            f.particles,
            f.material,
            f.below_cold_curve,
            if f.not_drawn > 0 {
                format!(
                    ", {} with {} ≤ 0 not drawn (log axis)",
                    f.not_drawn,
                    Plane::from(args.plane).vertical_symbol()
                )
            } else {
                String::new()
            },
            f.path.display()
        );
    }
    Ok(())
}

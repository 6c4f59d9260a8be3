//! `gi render`: slices and projections of snapshots, one picture or a movie's frames.

use super::{parse_numbers, read_snapshot, RegionArg};
use anyhow::{bail, Context};
use gi_analysis::bound::BoundOptions;
use gi_analysis::plot::image::{auto_range, draw_image, ColourScale};
use gi_analysis::render::{mass_centre_and_radius, render, Axis, Field, View};
use gi_analysis::run_dir::RunDir;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FieldArg {
    Density,
    Temperature,
    /// Specific internal energy.
    U,
    Material,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ScaleArg {
    Log,
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum AxisArg {
    X,
    Y,
    Z,
}

/// Render a slice or a projection of a snapshot (the paper's Figs. 9 and 12), with a colour
/// bar in SI units.
///
/// A slice through the plane normal to the axis (through the centre) shows the SPH
/// interpolant (density: the SPH sum; other fields: Shepard-normalised); a projection shows
/// the column density (kg/m²) or mass-weighted means along the line of sight. Colours are
/// logarithmic (or --scale linear), from the 1st to the 99.5th percentile unless --range says
/// otherwise. The paper's Fig. 9 is `--range 0,2700 --scale linear`, and its zoom on the arm
/// `--zoom arm`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Snapshot to render (gi or SWIFT); omit with --frames.
    #[arg(required_unless_present = "frames")]
    snapshot: Option<PathBuf>,
    /// Every snap_*.h5 of this run directory, as numbered frames in --out (a directory).
    #[arg(long, value_name = "DIR", conflicts_with = "snapshot")]
    frames: Option<PathBuf>,
    /// Field to show.
    #[arg(long, value_enum, default_value_t = FieldArg::Density)]
    field: FieldArg,
    /// Slice normal to this axis (the default, along z).
    #[arg(long, value_enum, conflicts_with = "project")]
    slice: Option<AxisArg>,
    /// Project along this axis instead of slicing.
    #[arg(long, value_enum)]
    project: Option<AxisArg>,
    /// Image centre x,y,z (m); default the centre of mass (of --zoom's region, if given).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_numbers::<3>)]
    centre: Option<[f64; 3]>,
    /// Image edge (m); default 2.4 × the radius holding 95 % of the mass (of --zoom's region,
    /// if given), and at least 2.4 × the largest smoothing length there.
    #[arg(long, value_name = "M")]
    width: Option<f64>,
    /// Centre and size the view on this region's particles (`gi phase-plot --region`'s
    /// regions, friends-of-friends linking 0.5 H); every particle is still drawn.
    #[arg(long, value_enum, value_name = "REGION")]
    zoom: Option<RegionArg>,
    /// Pixels per edge.
    #[arg(long, default_value_t = 600)]
    pixels: usize,
    /// Colour range LO,HI in the field's SI unit (e.g. 0,2700 for density in kg/m³).
    #[arg(long, value_name = "LO,HI", value_parser = parse_numbers::<2>)]
    range: Option<[f64; 2]>,
    /// Colour scale between the range's ends.
    #[arg(long, value_enum, default_value_t = ScaleArg::Log)]
    scale: ScaleArg,
    /// Output PNG (or directory of frames with --frames).
    #[arg(long, value_name = "FILE.png|DIR")]
    out: PathBuf,
}

/// The particles the view is framed on: --zoom's region, or all.
fn framed(args: &RenderArgs, snap: &gi_analysis::snapshot::Snapshot) -> anyhow::Result<Vec<usize>> {
    let p = &snap.particles;
    let Some(region) = args.zoom else {
        return Ok((0..p.len()).collect());
    };
    let members =
        gi_analysis::regions::select(p, &snap.materials, region.into(), &BoundOptions::default())
            .with_context(|| format!("--zoom {region:?}"))?;
    if members.is_empty() {
        bail!("--zoom {region:?}: the region holds no particles at this time");
    }
    Ok(members)
}

fn view_for(args: &RenderArgs, snap: &gi_analysis::snapshot::Snapshot) -> anyhow::Result<View> {
    let (axis, projection) = match (args.slice, args.project) {
        (_, Some(a)) => (a, true),
        (Some(a), None) => (a, false),
        (None, None) => (AxisArg::Z, false),
    };
    let axis = match axis {
        AxisArg::X => Axis::X,
        AxisArg::Y => Axis::Y,
        AxisArg::Z => Axis::Z,
    };
    let p = &snap.particles;
    let members = framed(args, snap)?;
    let (com, r95) = mass_centre_and_radius(p, &members, 0.95);
    // A region of one particle (or of particles at one place) is framed by its support.
    let support = members
        .iter()
        .map(|&i| p.smoothing_lengths_m[i])
        .fold(0.0, f64::max);
    let centre_m = args.centre.unwrap_or(com);
    let width = args.width.unwrap_or(2.4 * r95.max(support));
    if !(width.is_finite() && width > 0.0) {
        bail!("--width must be > 0 m, got {width}");
    }
    if !(16..=4000).contains(&args.pixels) {
        bail!("--pixels must lie in 16..=4000, got {}", args.pixels);
    }
    Ok(View {
        axis,
        projection,
        centre_m,
        half_width_m: 0.5 * width,
        pixels: args.pixels,
    })
}

fn field(args: &RenderArgs) -> Field {
    match args.field {
        FieldArg::Density => Field::Density,
        FieldArg::Temperature => Field::Temperature,
        FieldArg::U => Field::InternalEnergy,
        FieldArg::Material => Field::Material,
    }
}

/// The colour range and scale: --range, or the image's own percentiles.
fn range_of(args: &RenderArgs, values: &[f64]) -> anyhow::Result<((f64, f64), ColourScale)> {
    let scale = match args.scale {
        ScaleArg::Log => ColourScale::Log,
        ScaleArg::Linear => ColourScale::Linear,
    };
    let range = match (args.range, scale) {
        (Some([lo, hi]), ColourScale::Log) if lo > 0.0 && hi > lo => (lo, hi),
        (Some([lo, hi]), ColourScale::Linear) if hi > lo => (lo, hi),
        (Some([lo, hi]), ColourScale::Log) => {
            bail!("--range must be 0 < LO < HI on a log scale, got {lo},{hi}")
        }
        (Some([lo, hi]), ColourScale::Linear) => bail!("--range must be LO < HI, got {lo},{hi}"),
        (None, _) => auto_range(values).unwrap_or((1.0, 10.0)),
    };
    Ok((range, scale))
}

fn title(path: &Path, time_s: f64, v: &View) -> String {
    format!(
        "{} at t = {:.2} h, {} {}",
        path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into()
        ),
        time_s / 3600.0,
        if v.projection {
            "projected along"
        } else {
            "slice normal to"
        },
        v.axis.name()
    )
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    match (&args.snapshot, &args.frames) {
        (Some(path), _) => {
            let snap = read_snapshot(path)?;
            let view = view_for(&args, &snap)?;
            let img = render(&snap.particles, field(&args), view, path)?;
            let range = range_of(&args, &img.values)?;
            draw_image(
                &args.out,
                &img,
                &title(path, snap.time_s, &view),
                range,
                &snap.materials,
            )?;
            eprintln!("wrote {}", args.out.display());
            Ok(())
        }
        (None, Some(dir)) => frames(&args, dir),
        (None, None) => unreachable!("clap requires one"),
    }
}

/// Every snapshot of `dir` with one view and one colour range (those of the last snapshot
/// unless given), so that frames compare.
fn frames(args: &RenderArgs, dir: &Path) -> anyhow::Result<()> {
    let snaps = RunDir::new(dir).snapshots()?;
    let last = snaps
        .last()
        .expect("a run directory's snapshots are never empty");
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let last_snap = read_snapshot(last)?;
    let view = view_for(args, &last_snap)?;
    let range = range_of(
        args,
        &render(&last_snap.particles, field(args), view, last)?.values,
    )?;
    let bar = super::progress_bar(snaps.len() as u64, "frames");
    for (k, path) in snaps.iter().enumerate() {
        let snap = read_snapshot(path)?;
        let img = render(&snap.particles, field(args), view, path)?;
        let out = args.out.join(format!("frame_{k:04}.png"));
        draw_image(
            &out,
            &img,
            &title(path, snap.time_s, &view),
            range,
            &snap.materials,
        )?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    eprintln!("wrote {} frames to {}", snaps.len(), args.out.display());
    Ok(())
}

//! rerun recordings of snapshots and conserved quantities: live to a viewer, or saved to an
//! .rrd file.
//!
//! Entities: `particles` (Points3D; positions and radii in km, rerun's scene unit here, the
//! radius being half the kernel support; colour by log density on the viridis scale, or by
//! material), and the scalar series `energy/kinetic`, `energy/internal`, `energy/potential`,
//! `energy/total` (J) and `momentum/angular_z` (kg m²/s). Timelines: `sim_time` (simulated
//! seconds) and `frame` (snapshot index) for particles, `step` for the series.

use crate::snapshot::Particles;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// Errors of a recording, naming where it goes.
#[derive(Debug, thiserror::Error)]
#[error("rerun recording {target}: {message}")]
pub struct RecordingError {
    pub target: String,
    pub message: String,
}

/// Entity path of the particles.
pub const PARTICLES: &str = "particles";

/// One sample of the conserved quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conserved {
    pub kinetic_j: f64,
    pub internal_j: f64,
    pub potential_j: f64,
    pub angular_momentum_z_kg_m2_s: f64,
}

/// A rerun recording stream.
pub struct Recorder {
    rec: rerun::RecordingStream,
    target: String,
}

/// Colours of material IDs (repeating).
const MATERIAL_COLOURS: [[u8; 3]; 6] = [
    [166, 86, 40],
    [55, 126, 184],
    [228, 26, 28],
    [77, 175, 74],
    [152, 78, 163],
    [255, 127, 0],
];

/// How particles are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colouring {
    /// log ρ from 1e-3 to 1e4 kg/m³ on viridis.
    Density,
    /// One colour per material ID.
    Material,
}

impl Recorder {
    /// A recording saved to `path` (.rrd).
    pub fn save(app: &'static str, path: &Path) -> Result<Recorder, RecordingError> {
        let target = path.display().to_string();
        let rec = rerun::RecordingStreamBuilder::new(app)
            .save(path)
            .map_err(|e| RecordingError {
                target: target.clone(),
                message: e.to_string(),
            })?;
        Ok(Recorder { rec, target })
    }

    /// A recording streamed to a viewer at `url` (a rerun+http:// address; `None` = the
    /// default local viewer, started with `rerun`).
    pub fn connect(app: &'static str, url: Option<&str>) -> Result<Recorder, RecordingError> {
        let builder = rerun::RecordingStreamBuilder::new(app);
        let target = url.unwrap_or("the local rerun viewer").to_string();
        let rec = match url {
            Some(u) => builder.connect_grpc_opts(u),
            None => builder.connect_grpc(),
        }
        .map_err(|e| RecordingError {
            target: target.clone(),
            message: e.to_string(),
        })?;
        Ok(Recorder { rec, target })
    }

    fn err(&self) -> impl Fn(rerun::RecordingStreamError) -> RecordingError + '_ {
        move |e| RecordingError {
            target: self.target.clone(),
            message: e.to_string(),
        }
    }

    /// Logs the particles of snapshot `frame` at simulated time `time_s`.
    pub fn log_particles(
        &self,
        frame: i64,
        time_s: f64,
        p: &Particles,
        colouring: Colouring,
    ) -> Result<(), RecordingError> {
        self.rec.set_time_sequence("frame", frame);
        self.rec.set_duration_secs("sim_time", time_s);
        let km = |v: f64| (v / 1e3) as f32;
        let positions = p.positions_m.iter().map(|x| [km(x[0]), km(x[1]), km(x[2])]);
        let radii = p.smoothing_lengths_m.iter().map(|&h| km(0.5 * h));
        let colours: Vec<rerun::Color> = match colouring {
            Colouring::Density => p
                .densities_kg_m3
                .iter()
                .map(|&rho| {
                    let t = ((rho.max(1e-300).log10() + 3.0) / 7.0).clamp(0.0, 1.0);
                    let c = ViridisRGB::get_color(t);
                    rerun::Color::from_rgb(c.0, c.1, c.2)
                })
                .collect(),
            Colouring::Material => {
                let mut ids: Vec<i32> = p.material_ids.clone();
                ids.sort_unstable();
                ids.dedup();
                p.material_ids
                    .iter()
                    .map(|id| {
                        let k = ids.binary_search(id).unwrap_or(0) % MATERIAL_COLOURS.len();
                        let [r, g, b] = MATERIAL_COLOURS[k];
                        rerun::Color::from_rgb(r, g, b)
                    })
                    .collect()
            }
        };
        self.rec
            .log(
                PARTICLES,
                &rerun::Points3D::new(positions)
                    .with_radii(radii)
                    .with_colors(colours),
            )
            .map_err(self.err())
    }

    /// Logs the conserved quantities after step `step` at simulated time `time_s`.
    pub fn log_conserved(
        &self,
        step: i64,
        time_s: f64,
        c: Conserved,
    ) -> Result<(), RecordingError> {
        self.rec.set_time_sequence("step", step);
        self.rec.set_duration_secs("sim_time", time_s);
        for (path, v) in [
            ("energy/kinetic", c.kinetic_j),
            ("energy/internal", c.internal_j),
            ("energy/potential", c.potential_j),
            ("energy/total", c.kinetic_j + c.internal_j + c.potential_j),
            ("momentum/angular_z", c.angular_momentum_z_kg_m2_s),
        ] {
            self.rec
                .log(path, &rerun::Scalars::new([v]))
                .map_err(self.err())?;
        }
        Ok(())
    }

    /// Writes everything logged so far.
    pub fn flush(&self) -> Result<(), RecordingError> {
        self.rec.flush_blocking().map_err(|e| RecordingError {
            target: self.target.clone(),
            message: e.to_string(),
        })
    }
}

/// What a recording holds: rows logged per entity path, and the timelines used.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Contents {
    pub rows: std::collections::BTreeMap<String, usize>,
    pub timelines: std::collections::BTreeSet<String>,
}

/// Reads an .rrd file back.
pub fn contents(path: &Path) -> Result<Contents, RecordingError> {
    let err = |message: String| RecordingError {
        target: path.display().to_string(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut out = Contents::default();
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        if let re_log_types::LogMsg::ArrowMsg(_, arrow) = msg.map_err(|e| err(e.to_string()))? {
            let chunk = re_chunk::Chunk::from_arrow_msg(&arrow).map_err(|e| err(e.to_string()))?;
            // Entity paths print with a leading '/'; they are logged without.
            let entity = chunk.entity_path().to_string();
            let entity = entity.trim_start_matches('/').to_string();
            *out.rows.entry(entity).or_insert(0) += chunk.num_rows();
            out.timelines
                .extend(chunk.timelines().keys().map(|t| t.to_string()));
        }
    }
    Ok(out)
}

//! Pictures of a snapshot (the paper's Figs. 9 and 12): a field interpolated onto a pixel
//! grid, as a thin slice or a projection along an axis.
//!
//! - Slice through the plane `axis = at`: the SPH interpolant with the Wendland C2 kernel
//!   (support H). Density is the SPH sum ρ(x) = Σ m_j W(|x − x_j|, H_j); other fields are
//!   Shepard-normalised, f(x) = Σ V_j f_j W / Σ V_j W with V_j = m_j/ρ_j; material is the
//!   material of the largest Σ V_j W.
//! - Projection along the axis: each particle spread over the image plane with the 2-D
//!   Wendland C2 kernel (∫W₂ dA = 1, so mass is conserved pixel by pixel). Density becomes
//!   the column density Σ m_j W₂ (kg/m²); other fields are mass-weighted means along the
//!   line of sight; material is the material of the largest projected mass.
//!
//! The kernel is written here (not taken from the simulator) because this crate must read
//! any snapshot without the simulator; it is the one formula both share.

use crate::snapshot::{Particles, SnapshotError};
use crate::vector::{dot, sub};
use std::collections::BTreeMap;

/// What to show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    Density,
    Temperature,
    InternalEnergy,
    Material,
}

impl Field {
    /// The colour-bar label with its unit, for a slice or a projection.
    pub fn label(self, projection: bool) -> &'static str {
        match (self, projection) {
            (Field::Density, false) => "density ρ (kg/m³)",
            (Field::Density, true) => "column density Σ (kg/m²)",
            (Field::Temperature, _) => "temperature T (K)",
            (Field::InternalEnergy, _) => "specific internal energy u (J/kg)",
            (Field::Material, _) => "material",
        }
    }
}

/// The axis looked along; the image shows the other two (x–y for z, x–z for y, y–z for x).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// (horizontal, vertical, depth) coordinate indices.
    pub fn components(self) -> (usize, usize, usize) {
        match self {
            Axis::X => (1, 2, 0),
            Axis::Y => (0, 2, 1),
            Axis::Z => (0, 1, 2),
        }
    }

    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.components().2]
    }
}

/// How the image is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub axis: Axis,
    /// Slice (false) or projection (true).
    pub projection: bool,
    /// Image centre (m); the slice plane passes through it.
    pub centre_m: [f64; 3],
    /// Half the image's edge (m).
    pub half_width_m: f64,
    /// Pixels along each edge.
    pub pixels: usize,
}

/// An image: `values[row * pixels + column]`, row 0 at the top; NaN where no particle
/// reaches. For [`Field::Material`] the values are material IDs.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub view: View,
    pub field: Field,
    pub values: Vec<f64>,
}

/// Wendland C2 in 3-D, support `h`.
fn w3(r: f64, h: f64) -> f64 {
    let q = r / h;
    if q >= 1.0 {
        return 0.0;
    }
    21.0 / (2.0 * std::f64::consts::PI * h * h * h) * (1.0 - q).powi(4) * (1.0 + 4.0 * q)
}

/// Wendland C2 in 2-D, support `h`.
fn w2(r: f64, h: f64) -> f64 {
    let q = r / h;
    if q >= 1.0 {
        return 0.0;
    }
    7.0 / (std::f64::consts::PI * h * h) * (1.0 - q).powi(4) * (1.0 + 4.0 * q)
}

/// The field value of every particle, or an error naming the missing dataset.
fn particle_values(
    p: &Particles,
    field: Field,
    path: &std::path::Path,
) -> Result<Vec<f64>, SnapshotError> {
    Ok(match field {
        Field::Density => p.densities_kg_m3.clone(),
        Field::InternalEnergy => p.internal_energies_j_kg.clone(),
        Field::Material => p.material_ids.iter().map(|&m| m as f64).collect(),
        Field::Temperature => p.temperatures_k.clone().ok_or_else(|| SnapshotError::Missing {
            path: path.to_path_buf(),
            what: "dataset /PartType0/Temperatures (gi writes it when the scene's output_fields include \"temperature\")".into(),
        })?,
    })
}

/// Renders `field` of `p` (read from `path`, named in errors) as `view` shows it.
pub fn render(
    p: &Particles,
    field: Field,
    view: View,
    path: &std::path::Path,
) -> Result<Image, SnapshotError> {
    let f = particle_values(p, field, path)?;
    let n_pix = view.pixels;
    let (ih, iv, id) = view.axis.components();
    let pixel = 2.0 * view.half_width_m / n_pix as f64;
    let (x0, y0) = (
        view.centre_m[ih] - view.half_width_m,
        view.centre_m[iv] + view.half_width_m,
    );
    // Per pixel: Σ weight, Σ weight × value; per material Σ weight for material images.
    let mut wsum = vec![0.0; n_pix * n_pix];
    let mut fsum = vec![0.0; n_pix * n_pix];
    let mut by_material: BTreeMap<i32, Vec<f64>> = BTreeMap::new();
    for (j, &fj) in f.iter().enumerate() {
        let x = p.positions_m[j];
        let h = p.smoothing_lengths_m[j];
        let dz = x[id] - view.centre_m[id];
        if !view.projection && dz.abs() >= h {
            continue;
        }
        let c_lo = (((x[ih] - h - x0) / pixel).floor().max(0.0)) as usize;
        let c_hi = (((x[ih] + h - x0) / pixel).ceil().min(n_pix as f64)) as usize;
        let r_lo = (((y0 - x[iv] - h) / pixel).floor().max(0.0)) as usize;
        let r_hi = (((y0 - x[iv] + h) / pixel).ceil().min(n_pix as f64)) as usize;
        // Weight: mass for projections and slice densities, volume m/ρ otherwise.
        let weight = match (view.projection, field) {
            (true, _) | (false, Field::Density) => p.masses_kg[j],
            (false, _) => p.masses_kg[j] / p.densities_kg_m3[j],
        };
        for row in r_lo..r_hi {
            let py = y0 - (row as f64 + 0.5) * pixel;
            for col in c_lo..c_hi {
                let px = x0 + (col as f64 + 0.5) * pixel;
                let d2 = (px - x[ih]).powi(2) + (py - x[iv]).powi(2);
                let k = if view.projection {
                    w2(d2.sqrt(), h)
                } else {
                    w3((d2 + dz * dz).sqrt(), h)
                };
                if k == 0.0 {
                    continue;
                }
                let at = row * n_pix + col;
                wsum[at] += weight * k;
                fsum[at] += weight * k * fj;
                if field == Field::Material {
                    by_material
                        .entry(p.material_ids[j])
                        .or_insert_with(|| vec![0.0; n_pix * n_pix])[at] += weight * k;
                }
            }
        }
    }
    let values = (0..n_pix * n_pix)
        .map(|at| {
            if wsum[at] == 0.0 {
                return f64::NAN;
            }
            match field {
                Field::Density => wsum[at],
                Field::Material => by_material
                    .iter()
                    .max_by(|a, b| a.1[at].total_cmp(&b.1[at]))
                    .map_or(f64::NAN, |(&id, _)| id as f64),
                _ => fsum[at] / wsum[at],
            }
        })
        .collect();
    Ok(Image {
        view,
        field,
        values,
    })
}

/// Centre of mass (m) of the particles `members` and the radius (m) about it holding
/// `fraction` of their mass.
pub fn mass_centre_and_radius(p: &Particles, members: &[usize], fraction: f64) -> ([f64; 3], f64) {
    let (m, c, _) = crate::bound::centre_of_mass(p, members);
    let mut by_r: Vec<(f64, f64)> = members
        .iter()
        .map(|&i| {
            let d = sub(p.positions_m[i], c);
            (dot(d, d).sqrt(), p.masses_kg[i])
        })
        .collect();
    by_r.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut acc = 0.0;
    for (r, mi) in &by_r {
        acc += mi;
        if acc >= fraction * m {
            return (c, *r);
        }
    }
    (c, by_r.last().map_or(1.0, |r| r.0))
}

//! The circum-planetary disc: mass, angular momentum, the specific angular momentum profile
//! j(r) against the Keplerian √(GM r) (the paper's Fig. 11), vertical structure, and the
//! satellite mass the standard scaling predicts.
//!
//! Definitions (of [`crate::bound`]'s classes):
//! - density (the paper's, §5): bound material (ε < 0 about the remnant) whose density is
//!   below the reference density ρ0 of its material; the planet is the bound material at or
//!   above ρ0;
//! - periapsis: the orbiting class (ε < 0, periapsis outside the remnant's radius); the
//!   planet is the remnant class.
//!
//! Angular momenta are about the remnant's centre of mass, along the axis of the bound
//! material's total angular momentum; r is the cylindrical radius about that axis and z the
//! height above the plane through the centre.
//!
//! Predicted satellite mass (Ida, Canup & Stewart 1997, eq. 4; as used by Canup & Asphaug
//! 2001 and Canup 2004): M_s = 1.9 L_D/√(G M_p a_R) − 1.1 M_D − 1.9 M_esc, with a_R = 2.9 R_p
//! the Roche radius and M_esc the disc mass lost during accretion, taken as 0.05 M_D
//! (Canup 2004). A negative value means the disc holds too little angular momentum to make
//! a satellite outside the Roche limit; it is reported as it is.

use crate::bound::{BoundReport, Fate, G};
use crate::material::MaterialTable;
use crate::snapshot::Particles;
use serde::Serialize;

/// Fraction of the disc mass assumed to escape during accretion (Canup 2004).
pub const ESCAPING_DISC_FRACTION: f64 = 0.05;
/// The Roche radius in planet radii (Ida et al. 1997, for a satellite of lunar density).
pub const ROCHE_RADII: f64 = 2.9;

/// Which particles are the disc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscDefinition {
    /// Bound, with density below ρ0 (the paper's).
    Density,
    /// Bound, with periapsis outside the remnant.
    Periapsis,
}

/// One radial bin of the disc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiscBin {
    pub r_inner_m: f64,
    pub r_outer_m: f64,
    pub mass_kg: f64,
    /// Mass-weighted mean specific angular momentum along the axis (m²/s).
    pub j_m2_s: f64,
    /// √(G M_p r) at the mass-weighted mean radius of the bin (m²/s).
    pub j_kepler_m2_s: f64,
    /// Mass-weighted mean cylindrical radius (m).
    pub r_mean_m: f64,
    /// Mass-weighted RMS height above the plane (m).
    pub scale_height_m: f64,
}

/// The disc of one snapshot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscReport {
    pub definition: DiscDefinition,
    pub planet_mass_kg: f64,
    pub planet_radius_m: f64,
    pub disc_mass_kg: f64,
    /// Disc angular momentum along the axis (kg m²/s).
    pub disc_angular_momentum_kg_m2_s: f64,
    /// L_D / M_D (m²/s).
    pub disc_specific_angular_momentum_m2_s: f64,
    /// Unit vector of the axis.
    pub axis: [f64; 3],
    /// Mass-weighted RMS height of the whole disc (m).
    pub scale_height_m: f64,
    pub roche_radius_m: f64,
    /// Ida et al. (1997) satellite mass (kg); negative: no satellite.
    pub predicted_satellite_mass_kg: f64,
    pub profile: Vec<DiscBin>,
    /// Indices of the disc particles.
    #[serde(skip)]
    pub members: Vec<usize>,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// One disc particle: cylindrical radius (m), height (m), specific angular momentum along
/// the axis (m²/s) and mass (kg).
#[derive(Debug, Clone, Copy)]
struct DiscRow {
    r: f64,
    z: f64,
    j: f64,
    m: f64,
}

/// Mass-weighted mean of `f` over `rows` (0 for none).
fn mean_of(rows: &[DiscRow], f: impl Fn(&DiscRow) -> f64) -> f64 {
    let m: f64 = rows.iter().map(|r| r.m).sum();
    if m > 0.0 {
        rows.iter().map(|r| r.m * f(r)).sum::<f64>() / m
    } else {
        0.0
    }
}

/// Relative position and velocity of particle `i` to the remnant.
fn relative(p: &Particles, b: &BoundReport, i: usize) -> ([f64; 3], [f64; 3]) {
    let (x, v) = (p.positions_m[i], p.velocities_m_s[i]);
    let (c, w) = (b.remnant_centre_m, b.remnant_velocity_m_s);
    (
        [x[0] - c[0], x[1] - c[1], x[2] - c[2]],
        [v[0] - w[0], v[1] - w[1], v[2] - w[2]],
    )
}

/// The disc of `p`, given its bound analysis, with `bins` radial bins out to the farthest
/// disc particle.
pub fn analyse(
    p: &Particles,
    bound: &BoundReport,
    materials: &MaterialTable,
    definition: DiscDefinition,
    bins: usize,
) -> DiscReport {
    let n = p.len();
    let rho0 = |i: usize| {
        materials
            .by_id(p.material_ids[i])
            .map_or(f64::INFINITY, |m| m.rho0_kg_m3)
    };
    let bound_i = |i: usize| bound.fates[i] != Fate::Escaping;
    let in_disc = |i: usize| match definition {
        DiscDefinition::Density => bound_i(i) && p.densities_kg_m3[i] < rho0(i),
        DiscDefinition::Periapsis => bound.fates[i] == Fate::Orbiting,
    };
    let members: Vec<usize> = (0..n).filter(|&i| in_disc(i)).collect();
    let planet_mass_kg: f64 = (0..n)
        .filter(|&i| match definition {
            DiscDefinition::Density => bound_i(i) && !in_disc(i),
            DiscDefinition::Periapsis => bound.fates[i] == Fate::Remnant,
        })
        .map(|i| p.masses_kg[i])
        .sum();
    // The axis: the bound material's angular momentum about the remnant.
    let mut l_total = [0.0; 3];
    for i in (0..n).filter(|&i| bound_i(i)) {
        let (dx, dv) = relative(p, bound, i);
        let l = cross(dx, dv);
        for k in 0..3 {
            l_total[k] += p.masses_kg[i] * l[k];
        }
    }
    let norm = dot(l_total, l_total).sqrt();
    let axis = if norm > 0.0 {
        l_total.map(|c| c / norm)
    } else {
        [0.0, 0.0, 1.0]
    };
    // Per disc particle: cylindrical radius, height, specific angular momentum, mass.
    let rows: Vec<DiscRow> = members
        .iter()
        .map(|&i| {
            let (dx, dv) = relative(p, bound, i);
            let z = dot(dx, axis);
            DiscRow {
                r: (dot(dx, dx) - z * z).max(0.0).sqrt(),
                z,
                j: dot(cross(dx, dv), axis),
                m: p.masses_kg[i],
            }
        })
        .collect();
    let disc_mass_kg: f64 = rows.iter().map(|r| r.m).sum();
    let disc_l: f64 = rows.iter().map(|r| r.m * r.j).sum();
    let scale_height_m = mean_of(&rows, |r| r.z * r.z).sqrt();
    let r_max = rows.iter().map(|r| r.r).fold(0.0, f64::max);
    let bins = bins.max(1);
    let width = r_max / bins as f64;
    // Each particle in bin ⌊r/width⌋, the farthest in the last bin.
    let bin_of = |r: f64| {
        if width > 0.0 {
            ((r / width) as usize).min(bins - 1)
        } else {
            0
        }
    };
    let profile = (0..bins)
        .filter_map(|k| {
            let (lo, hi) = (k as f64 * width, (k + 1) as f64 * width);
            let inside: Vec<DiscRow> = rows.iter().copied().filter(|r| bin_of(r.r) == k).collect();
            let m: f64 = inside.iter().map(|r| r.m).sum();
            (m > 0.0).then(|| {
                let r_mean = mean_of(&inside, |r| r.r);
                DiscBin {
                    r_inner_m: lo,
                    r_outer_m: hi,
                    mass_kg: m,
                    j_m2_s: mean_of(&inside, |r| r.j),
                    j_kepler_m2_s: (G * planet_mass_kg * r_mean).sqrt(),
                    r_mean_m: r_mean,
                    scale_height_m: mean_of(&inside, |r| r.z * r.z).sqrt(),
                }
            })
        })
        .collect();
    let roche_radius_m = ROCHE_RADII * bound.remnant_radius_m;
    let predicted_satellite_mass_kg = 1.9 * disc_l / (G * planet_mass_kg * roche_radius_m).sqrt()
        - 1.1 * disc_mass_kg
        - 1.9 * ESCAPING_DISC_FRACTION * disc_mass_kg;
    DiscReport {
        definition,
        planet_mass_kg,
        planet_radius_m: bound.remnant_radius_m,
        disc_mass_kg,
        disc_angular_momentum_kg_m2_s: disc_l,
        disc_specific_angular_momentum_m2_s: if disc_mass_kg > 0.0 {
            disc_l / disc_mass_kg
        } else {
            0.0
        },
        axis,
        scale_height_m,
        roche_radius_m,
        predicted_satellite_mass_kg,
        profile,
        members,
    }
}

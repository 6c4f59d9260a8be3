//! The circum-planetary disc: mass, angular momentum, the specific angular momentum profile
//! j(r) against the Keplerian √(GM r) (the paper's Fig. 11), vertical structure, and the
//! satellite mass the standard scaling predicts.
//!
//! Definitions (of [`crate::bound`]'s classes):
//! - periapsis (the default; Canup 2004 and later work): the orbiting class, bound material
//!   whose periapsis lies outside the planet, with the planet's radius measured from its own
//!   density profile ([`crate::surface`]); the planet is the largest remnant's class. It holds
//!   for planets whose surface is warm and expanded (ρ_s < ρ0) as for cold ones;
//! - density (the paper's, §5): bound material (ε < 0 about the largest remnant, not the
//!   second remnant) whose density is below the reference density ρ0 of its material; the
//!   planet is the bound material at or above ρ0. Made for planets with ρ_s = ρ0, it counts a
//!   warm planet's own expanded surface layer as disc.
//!
//! Angular momenta are about the remnant's centre of mass, along the axis of the bound
//! material's total angular momentum; r is the cylindrical radius about that axis and z the
//! height above the plane through the centre.
//!
//! Predicted satellite mass, M_s = a L_D/√(G M_p a_R) − b M_D − c M_esc, with a_R = 2.9 R_p
//! the Roche radius and M_esc the disc mass lost during accretion, taken as 0.05 M_D
//! (Canup 2004), by two fits of N-body accretion of discs:
//! - Ida, Canup & Stewart (1997), eq. 4 (as used by Canup & Asphaug 2001 and Canup 2004):
//!   a = 1.9, b = 1.1, c = 1.9;
//! - Salmon & Canup (2012), whose hybrid fluid/N-body model lets the Roche-interior disc
//!   spread and lose mass to the planet: a = 1.14, b = 0.67, c = 2.3.
//!
//! A negative value means the disc holds too little angular momentum to make a satellite
//! outside the Roche limit; it is reported as it is.
//!
//! Vapour: the disc's mass fraction whose specific energy is at or above its material's
//! complete-vaporisation energy u_s' (Tillotson region IV's bound), and at or above the
//! incipient-vaporisation energy u_s, as proxies for the vapour fraction.

use crate::bound::{angular_momentum, BoundReport, Fate, G};
use crate::composition::{self, Class, Composition};
use crate::material::{Material, MaterialTable};
use crate::origin::OriginRule;
use crate::snapshot::Particles;
use crate::vector::{cross, dot, sub};
use serde::Serialize;

/// Fraction of the disc mass assumed to escape during accretion (Canup 2004).
pub const ESCAPING_DISC_FRACTION: f64 = 0.05;
/// The Roche radius in planet radii (Ida et al. 1997, for a satellite of lunar density).
pub const ROCHE_RADII: f64 = 2.9;

/// A satellite-mass scaling M_s = a L_D/√(G M_p a_R) − b M_D − c M_esc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SatelliteScaling {
    pub source: &'static str,
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

/// Ida, Canup & Stewart (1997), eq. 4.
pub const IDA_1997: SatelliteScaling = SatelliteScaling {
    source: "Ida et al. (1997)",
    a: 1.9,
    b: 1.1,
    c: 1.9,
};

/// Salmon & Canup (2012).
pub const SALMON_CANUP_2012: SatelliteScaling = SatelliteScaling {
    source: "Salmon & Canup (2012)",
    a: 1.14,
    b: 0.67,
    c: 2.3,
};

impl SatelliteScaling {
    /// The satellite mass (kg) from a disc of mass `m_d` (kg) and angular momentum `l_d`
    /// (kg m²/s) about a planet of mass `m_p` (kg) with Roche radius `a_r` (m).
    pub fn satellite_mass_kg(&self, l_d: f64, m_d: f64, m_p: f64, a_r: f64) -> f64 {
        if m_p <= 0.0 || a_r <= 0.0 {
            return 0.0;
        }
        self.a * l_d / (G * m_p * a_r).sqrt() - self.b * m_d - self.c * ESCAPING_DISC_FRACTION * m_d
    }
}

/// Which particles are the disc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscDefinition {
    /// Bound, with periapsis outside the planet (its radius measured).
    #[default]
    Periapsis,
    /// Bound, with density below ρ0 (the paper's).
    Density,
}

/// Options of the disc analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscOptions {
    pub definition: DiscDefinition,
    /// Radial bins of the j(r) profile.
    pub bins: usize,
    /// Which body each particle came from (for the composition).
    pub origin: OriginRule,
}

impl Default for DiscOptions {
    fn default() -> Self {
        DiscOptions {
            definition: DiscDefinition::default(),
            bins: 20,
            origin: OriginRule::default(),
        }
    }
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
    /// Mass-weighted mean cylindrical radius of the disc (m).
    pub mean_radius_m: f64,
    /// How flat the disc is: its RMS height over its mean radius (0 without a disc).
    pub aspect_ratio: f64,
    /// Mass-weighted mean temperature of the disc (K), from the snapshot's temperatures;
    /// `None` where the file has none (SWIFT's) or there is no disc.
    pub mean_temperature_k: Option<f64>,
    pub roche_radius_m: f64,
    /// Ida et al. (1997) satellite mass (kg); negative: no satellite.
    pub predicted_satellite_mass_kg: f64,
    /// Salmon & Canup (2012) satellite mass (kg); negative: no satellite.
    pub predicted_satellite_mass_sc12_kg: f64,
    /// Mass fraction of the disc at or above its material's u_s' (vapour), of the disc mass
    /// whose material is Tillotson; `None` where none is (SESAME-style tables carry no phase
    /// to test against).
    pub vapour_fraction: Option<f64>,
    /// Mass fraction of the disc at or above its material's u_s (at least partly vapour), of
    /// the same mass.
    pub partial_vapour_fraction: Option<f64>,
    pub profile: Vec<DiscBin>,
    /// What the planet, second remnant, disc, other bound and escaping material are made of.
    pub composition: Composition,
    /// Indices of the disc particles.
    #[serde(skip)]
    pub members: Vec<usize>,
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
    let (c, w) = (b.largest.centre_m, b.largest.velocity_m_s);
    (sub(x, c), sub(v, w))
}

/// Each particle's class under `definition`.
fn classes(
    p: &Particles,
    bound: &BoundReport,
    materials: &MaterialTable,
    definition: DiscDefinition,
) -> Vec<Class> {
    let rho0 = |i: usize| {
        materials
            .by_id(p.material_ids[i])
            .map_or(f64::INFINITY, |m| m.rho0_kg_m3())
    };
    (0..p.len())
        .map(|i| match (bound.fates[i], definition) {
            (Fate::SecondRemnant, _) => Class::SecondRemnant,
            (Fate::Escaping, _) => Class::Escaping,
            (Fate::Remnant | Fate::Orbiting, DiscDefinition::Density)
                if p.densities_kg_m3[i] < rho0(i) =>
            {
                Class::Disc
            }
            (Fate::Remnant, _) => Class::Planet,
            (Fate::Orbiting, DiscDefinition::Periapsis) => Class::Disc,
            (Fate::Orbiting, DiscDefinition::Density) => Class::OtherBound,
        })
        .collect()
}

/// Mass fractions of `members` at or above u_s' and at or above u_s of their materials, of
/// the members whose material is Tillotson; `None` when none is.
pub(crate) fn vapour_fractions(
    p: &Particles,
    members: &[usize],
    materials: &MaterialTable,
) -> Option<(f64, f64)> {
    let (mut total, mut full, mut partial) = (0.0, 0.0, 0.0);
    for &i in members {
        let m = p.masses_kg[i];
        if let Ok(Material::Tillotson(mat)) = materials.by_id(p.material_ids[i]) {
            total += m;
            let u = p.internal_energies_j_kg[i];
            full += if u >= mat.us2_j_kg { m } else { 0.0 };
            partial += if u >= mat.us_j_kg { m } else { 0.0 };
        }
    }
    (total > 0.0).then(|| (full / total, partial / total))
}

/// The disc of `p`, given its bound analysis.
pub fn analyse(
    p: &Particles,
    bound: &BoundReport,
    materials: &MaterialTable,
    opts: &DiscOptions,
) -> DiscReport {
    let n = p.len();
    let definition = opts.definition;
    let class_of = classes(p, bound, materials, definition);
    let bound_i = |i: usize| matches!(bound.fates[i], Fate::Remnant | Fate::Orbiting);
    let members: Vec<usize> = (0..n).filter(|&i| class_of[i] == Class::Disc).collect();
    let planet_mass_kg: f64 = (0..n)
        .filter(|&i| class_of[i] == Class::Planet)
        .map(|i| p.masses_kg[i])
        .sum();
    // The axis: the bound material's angular momentum about the remnant.
    let l_total = angular_momentum(
        p,
        bound_i,
        bound.largest.centre_m,
        bound.largest.velocity_m_s,
    );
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
    let disc_mass_kg = rows.iter().fold(0.0, |a, r| a + r.m);
    let disc_l = rows.iter().fold(0.0, |a, r| a + r.m * r.j);
    let scale_height_m = mean_of(&rows, |r| r.z * r.z).sqrt();
    let mean_radius_m = mean_of(&rows, |r| r.r);
    let mean_temperature_k = p
        .temperatures_k
        .as_deref()
        .filter(|_| disc_mass_kg > 0.0)
        .map(|t| members.iter().map(|&i| p.masses_kg[i] * t[i]).sum::<f64>() / disc_mass_kg);
    let r_max = rows.iter().map(|r| r.r).fold(0.0, f64::max);
    let bins = opts.bins.max(1);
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
    let roche_radius_m = ROCHE_RADII * bound.largest.radius_m;
    let satellite = |s: SatelliteScaling| {
        s.satellite_mass_kg(disc_l, disc_mass_kg, planet_mass_kg, roche_radius_m)
    };
    let vapour = vapour_fractions(p, &members, materials);
    let (vapour_fraction, partial_vapour_fraction) = (vapour.map(|v| v.0), vapour.map(|v| v.1));
    DiscReport {
        definition,
        planet_mass_kg,
        planet_radius_m: bound.largest.radius_m,
        disc_mass_kg,
        disc_angular_momentum_kg_m2_s: disc_l,
        disc_specific_angular_momentum_m2_s: if disc_mass_kg > 0.0 {
            disc_l / disc_mass_kg
        } else {
            0.0
        },
        axis,
        scale_height_m,
        mean_radius_m,
        aspect_ratio: if mean_radius_m > 0.0 {
            scale_height_m / mean_radius_m
        } else {
            0.0
        },
        mean_temperature_k,
        roche_radius_m,
        predicted_satellite_mass_kg: satellite(IDA_1997),
        predicted_satellite_mass_sc12_kg: satellite(SALMON_CANUP_2012),
        vapour_fraction,
        partial_vapour_fraction,
        profile,
        composition: composition::composition(p, &class_of, &opts.origin, materials),
        members,
    }
}

//! The parts of an impact a phase diagram looks at (the paper's Figs. 5 and 10):
//!
//! - planet: the most massive self-bound clump, with any clump centred inside it (a core);
//! - remnant: the second most massive self-bound clump (the impactor's remnant);
//! - arm: the material of neither clump lying between them: outside both clumps' radii, its
//!   projection on the line from the planet's centre to the remnant's falls strictly between
//!   the two centres, and it lies within the larger clump radius of that line.
//!
//! A clump is a friends-of-friends group ([`crate::clumps`]) stripped of the particles not
//! bound to it: with the clump's mass M and centre of mass, a particle stays while
//! ½|Δv|² − GM/|Δx| < 0, repeated until none leaves. An arm whose particles are friends
//! joins the remnant to the planet in one group; the particles the planet's unbinding sheds
//! from it are then linked again among themselves, and their clumps are candidates too. A
//! clump's radius is that of a sphere of its mass at its particles' mass-weighted mean
//! density.

use crate::bound::{centre_of_mass, G};
use crate::clumps::{clumps_among, friends_of_friends, Clumps};
use crate::snapshot::Particles;
use crate::vector::{dot, sub};

/// Iterations of the unbinding of a clump.
const UNBIND_ITERATIONS: usize = 50;

/// The most massive friends-of-friends clumps that are unbound into candidates.
const CANDIDATE_CLUMPS: usize = 8;

/// One self-bound clump.
#[derive(Debug, Clone, PartialEq)]
pub struct Clump {
    pub members: Vec<usize>,
    pub mass_kg: f64,
    pub centre_m: [f64; 3],
    pub velocity_m_s: [f64; 3],
    pub radius_m: f64,
}

/// Planet, impactor remnant and arm of a snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct Regions {
    pub planet: Clump,
    /// `None` when only one clump survives (the bodies have merged).
    pub remnant: Option<Clump>,
    pub arm: Vec<usize>,
}

/// The self-bound part of `members`, or `None` if nothing stays bound.
pub fn self_bound(p: &Particles, mut members: Vec<usize>) -> Option<Clump> {
    for _ in 0..UNBIND_ITERATIONS {
        if members.is_empty() {
            return None;
        }
        let (m, x, v) = centre_of_mass(p, &members);
        let kept: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| {
                let dx = sub(p.positions_m[i], x);
                let dv = sub(p.velocities_m_s[i], v);
                let r = dot(dx, dx).sqrt();
                // A lone member at the centre of mass is bound by definition.
                r == 0.0 || 0.5 * dot(dv, dv) - G * m / r < 0.0
            })
            .collect();
        if kept.len() == members.len() {
            let rho = members
                .iter()
                .map(|&i| p.masses_kg[i] * p.densities_kg_m3[i])
                .sum::<f64>()
                / m;
            return Some(Clump {
                radius_m: crate::surface::sphere_radius_m(m / rho),
                members,
                mass_kg: m,
                centre_m: x,
                velocity_m_s: v,
            });
        }
        members = kept;
    }
    None
}

/// The self-bound clumps, centred outside `planet`, among the particles of the planet's
/// friends-of-friends clump that are not bound to the planet.
fn shed_clumps(p: &Particles, clumps: &Clumps, planet: &Clump, linking: f64) -> Vec<Clump> {
    let Some(&first) = planet.members.first() else {
        return Vec::new();
    };
    let group = clumps.of_particle[first];
    let mut in_planet = vec![false; p.len()];
    for &i in &planet.members {
        in_planet[i] = true;
    }
    let shed: Vec<usize> = (0..p.len())
        .filter(|&i| clumps.of_particle[i] == group && !in_planet[i])
        .collect();
    clumps_among(p, &shed, linking)
        .into_iter()
        .take(CANDIDATE_CLUMPS)
        .filter_map(|g| self_bound(p, g))
        .filter(|c| {
            let d = sub(c.centre_m, planet.centre_m);
            dot(d, d).sqrt() >= planet.radius_m
        })
        .collect()
}

/// Finds planet, remnant and arm with friends-of-friends linking `linking` × H.
pub fn find(p: &Particles, linking: f64) -> Option<Regions> {
    let clumps = friends_of_friends(
        &p.positions_m,
        &p.smoothing_lengths_m,
        &p.masses_kg,
        linking,
    );
    // The two most massive self-bound clumps (unbinding can reorder them).
    let mut bound: Vec<Clump> = (0..clumps.masses_kg.len().min(CANDIDATE_CLUMPS))
        .filter_map(|k| self_bound(p, clumps.members(k)))
        .collect();
    bound.sort_by(|a, b| b.mass_kg.total_cmp(&a.mass_kg));
    let mut it = bound.into_iter();
    let mut planet = it.next()?;
    // A clump centred inside the planet is part of it: a dense core whose particles sit
    // farther from the mantle's than the linking length (a layered planet's initial shells)
    // links on its own.
    let (inside, outside): (Vec<Clump>, Vec<Clump>) = it.partition(|c| {
        let d = sub(c.centre_m, planet.centre_m);
        dot(d, d).sqrt() < planet.radius_m
    });
    if !inside.is_empty() {
        let members = planet
            .members
            .iter()
            .copied()
            .chain(inside.into_iter().flat_map(|c| c.members))
            .collect();
        planet = self_bound(p, members)?;
    }
    // The impactor remnant may hang on the planet's clump by the arm: linked among
    // themselves, the particles the planet's unbinding shed from its clump give it back.
    let mut outside = outside;
    outside.extend(shed_clumps(p, &clumps, &planet, linking));
    outside.sort_by(|a, b| b.mass_kg.total_cmp(&a.mass_kg));
    let remnant = outside.into_iter().next();
    let arm = match &remnant {
        None => Vec::new(),
        Some(r) => {
            let axis = sub(r.centre_m, planet.centre_m);
            let len2 = dot(axis, axis);
            let width = planet.radius_m.max(r.radius_m);
            let mut in_clump = vec![false; p.len()];
            for &i in planet.members.iter().chain(&r.members) {
                in_clump[i] = true;
            }
            (0..p.len())
                .filter(|&i| !in_clump[i])
                .filter(|&i| {
                    let d = sub(p.positions_m[i], planet.centre_m);
                    let t = dot(d, axis) / len2;
                    let off = sub(d, axis.map(|a| a * t));
                    let e = sub(p.positions_m[i], r.centre_m);
                    t > 0.0
                        && t < 1.0
                        && dot(off, off).sqrt() < width
                        && dot(d, d).sqrt() > planet.radius_m
                        && dot(e, e).sqrt() > r.radius_m
                })
                .collect()
        }
    };
    Some(Regions {
        planet,
        remnant,
        arm,
    })
}

/// A part of a snapshot to select.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// Material between the planet and the impactor remnant.
    Arm,
    /// The impactor remnant: the second most massive self-bound clump.
    Remnant,
    /// The disc: `gi analyze disc`'s default, bound material whose periapsis lies outside the
    /// planet's measured radius.
    Disc,
    /// The planet: the most massive self-bound clump.
    Planet,
    /// Every particle.
    All,
}

/// Why a region could not be selected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegionError {
    #[error("no self-bound clump found")]
    NoClump,
    #[error("only one self-bound clump: the impactor has merged, there is no remnant or arm")]
    Merged,
}

/// The particles of `region` in a snapshot of `p` with `materials`; clumps are found with
/// `opts.linking` and the disc with the bound-mass analysis under `opts`.
pub fn select(
    p: &Particles,
    materials: &crate::material::MaterialTable,
    region: Region,
    opts: &crate::bound::BoundOptions,
) -> Result<Vec<usize>, RegionError> {
    match region {
        Region::All => Ok((0..p.len()).collect()),
        Region::Disc => {
            let b = crate::bound::analyse(p, opts);
            let opts = crate::disc::DiscOptions {
                bins: 1,
                origin: opts.origin.clone(),
                ..Default::default()
            };
            Ok(crate::disc::analyse(p, &b, materials, &opts).members)
        }
        Region::Planet | Region::Remnant | Region::Arm => {
            let r = find(p, opts.linking).ok_or(RegionError::NoClump)?;
            match (region, r.remnant) {
                (Region::Planet, _) => Ok(r.planet.members),
                (_, None) => Err(RegionError::Merged),
                (Region::Remnant, Some(c)) => Ok(c.members),
                _ => Ok(r.arm),
            }
        }
    }
}

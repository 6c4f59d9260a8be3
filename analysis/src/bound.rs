//! The largest and second-largest remnants and what orbits or escapes them, by the usual
//! iterative criterion (Canup & Asphaug 2001; Canup 2004):
//!
//! 1. Start from the most massive friends-of-friends clump.
//! 2. With the remnant's mass M, centre of mass and velocity, give every particle its
//!    two-body orbit about a point mass M: specific energy ε = ½|Δv|² − GM/|Δx| and
//!    periapsis q = h²/(GM(1 + e)), e = √(1 + 2εh²/(GM)²).
//! 3. The remnant's radius R is measured from its own density profile (see
//!    [`crate::surface`]), or is that of a sphere of mass M at a density the caller gives.
//! 4. ε ≥ 0: escaping; ε < 0 and q < R: remnant (it is, or falls back onto, the planet);
//!    ε < 0 and q ≥ R: orbiting. Repeat from 2 with the new remnant until no particle
//!    changes class.
//!
//! The second-largest remnant (a hit-and-run impactor, or one about to re-impact) is found
//! the same way from the second friends-of-friends clump, among the particles that are not
//! the largest remnant's (fitted with that clump held out, since a bound impactor on its way
//! back would otherwise count as material falling onto the planet). Where an arm joins the
//! second body to the planet's clump, the particles of that clump the largest remnant's fit
//! does not keep are linked again among themselves, and their most massive clump is the
//! seed instead. The second remnant's fit must keep at
//! least [`BoundOptions::min_remnant_particles`] particles bound to it, and it must be
//! centred outside the largest remnant. The largest remnant is then fitted again over every
//! other particle.

use crate::clumps::{clumps_among, friends_of_friends, Clumps, DEFAULT_LINKING};
pub use crate::origin::OriginRule;
use crate::snapshot::Particles;
use crate::surface::{self, MeasuredRadius, DEFAULT_SURFACE_FRACTION};
use crate::vector::{cross, dot, sub};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// Newton's constant (m³ kg⁻¹ s⁻²), the value the simulator uses.
pub const G: f64 = 6.674e-11;

/// Iterations before giving up on convergence.
const MAX_ITERATIONS: usize = 200;

/// The fate of a particle relative to the largest remnant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Fate {
    /// The largest remnant (or falling back onto it).
    Remnant,
    /// The second-largest remnant.
    SecondRemnant,
    /// Bound to the largest remnant, periapsis outside it.
    Orbiting,
    /// Unbound from the largest remnant.
    Escaping,
}

/// How a remnant's radius is set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RemnantRadius {
    /// Measured from the remnant's density profile: inside the first shell whose volumetric
    /// density falls below this fraction of its outer-mantle density ([`crate::surface`]).
    Measured { surface_fraction: f64 },
    /// A sphere of the remnant's mass at this mean density (kg/m³).
    MeanDensity { density_kg_m3: f64 },
}

impl Default for RemnantRadius {
    fn default() -> Self {
        RemnantRadius::Measured {
            surface_fraction: DEFAULT_SURFACE_FRACTION,
        }
    }
}

/// Fewest particles a second remnant keeps.
pub const MIN_REMNANT_PARTICLES: usize = 20;

/// Options of the bound-mass analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundOptions {
    /// How each remnant's radius is set.
    pub radius: RemnantRadius,
    /// Friends-of-friends linking factor on the support radius H.
    pub linking: f64,
    /// Which body each particle came from.
    pub origin: OriginRule,
    /// Fewest particles a second remnant keeps (fewer: there is none).
    pub min_remnant_particles: usize,
}

impl Default for BoundOptions {
    fn default() -> Self {
        BoundOptions {
            radius: RemnantRadius::default(),
            linking: DEFAULT_LINKING,
            origin: OriginRule::BodyIdStride,
            min_remnant_particles: MIN_REMNANT_PARTICLES,
        }
    }
}

/// Masses (kg) by fate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct FateMasses {
    pub remnant_kg: f64,
    pub second_remnant_kg: f64,
    pub orbiting_kg: f64,
    pub escaping_kg: f64,
}

impl FateMasses {
    fn add(&mut self, fate: Fate, m: f64) {
        match fate {
            Fate::Remnant => self.remnant_kg += m,
            Fate::SecondRemnant => self.second_remnant_kg += m,
            Fate::Orbiting => self.orbiting_kg += m,
            Fate::Escaping => self.escaping_kg += m,
        }
    }

    /// The mass of every class together (kg).
    pub fn total_kg(&self) -> f64 {
        self.remnant_kg + self.second_remnant_kg + self.orbiting_kg + self.escaping_kg
    }
}

/// One remnant: a body held together by its own gravity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Remnant {
    pub mass_kg: f64,
    pub radius_m: f64,
    /// The density-profile measurement behind the radius, when it was measured.
    pub measured_radius: Option<MeasuredRadius>,
    pub centre_m: [f64; 3],
    pub velocity_m_s: [f64; 3],
    pub particles: usize,
    pub iterations: usize,
    pub converged: bool,
}

/// A clump apart from the largest remnant whose particles are bound to it on orbits that
/// plunge inside its radius: material that will re-impact (the fit counts it in the
/// largest remnant's mass already), beside the second remnant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FallingClump {
    pub mass_kg: f64,
    pub particles: usize,
    /// Distance of its centre of mass from the largest remnant's (m).
    pub distance_m: f64,
    /// The rate that distance changes (m/s; negative: approaching).
    pub radial_speed_m_s: f64,
}

/// The result of the analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundReport {
    pub largest: Remnant,
    /// The second-largest remnant, if one with enough particles holds together.
    pub second: Option<Remnant>,
    /// The other clumps (friends of friends) of at least `min_remnant_particles` particles,
    /// centred outside the largest remnant, whose particles will fall onto it; most
    /// massive first.
    pub falling: Vec<FallingClump>,
    pub totals: FateMasses,
    /// By material ID.
    pub by_material: BTreeMap<i32, FateMasses>,
    /// By body of origin (0 target, 1 impactor, ...).
    pub by_origin: BTreeMap<u64, FateMasses>,
    /// Each particle's fate, in the snapshot's order.
    #[serde(skip)]
    pub fates: Vec<Fate>,
    /// Each particle's specific orbital energy about the largest remnant (J/kg).
    #[serde(skip)]
    pub orbital_energy_j_kg: Vec<f64>,
}

/// Mass (kg), centre of mass (m) and velocity (m/s) of the particles `members`.
pub fn centre_of_mass(p: &Particles, members: &[usize]) -> (f64, [f64; 3], [f64; 3]) {
    let m: f64 = members.iter().map(|&i| p.masses_kg[i]).sum();
    let (mut x, mut v) = ([0.0; 3], [0.0; 3]);
    for &i in members {
        let w = p.masses_kg[i] / m;
        for k in 0..3 {
            x[k] += w * p.positions_m[i][k];
            v[k] += w * p.velocities_m_s[i][k];
        }
    }
    (m, x, v)
}

/// Angular momentum (kg m²/s) of the particles with `select(i)` about `centre` moving with
/// `velocity`.
pub fn angular_momentum(
    p: &Particles,
    select: impl Fn(usize) -> bool,
    centre: [f64; 3],
    velocity: [f64; 3],
) -> [f64; 3] {
    let mut l = [0.0; 3];
    for i in (0..p.len()).filter(|&i| select(i)) {
        let h = cross(
            sub(p.positions_m[i], centre),
            sub(p.velocities_m_s[i], velocity),
        );
        for k in 0..3 {
            l[k] += p.masses_kg[i] * h[k];
        }
    }
    l
}

/// The two-body orbit of a particle at relative position `dx` and velocity `dv` about a point
/// mass `m`: (specific energy J/kg, periapsis m).
pub fn orbit_about(m: f64, dx: [f64; 3], dv: [f64; 3]) -> (f64, f64) {
    let gm = G * m;
    let r = dot(dx, dx).sqrt();
    let eps = 0.5 * dot(dv, dv) - gm / r;
    let h = cross(dx, dv);
    let h2 = dot(h, h);
    if h2 == 0.0 {
        // A radial orbit (or a particle at the centre) passes through the centre.
        return (eps, 0.0);
    }
    let e = (1.0 + 2.0 * eps * h2 / (gm * gm)).max(0.0).sqrt();
    (eps, h2 / (gm * (1.0 + e)))
}

/// A remnant fitted about a seed, and every eligible particle's class about it.
struct Fit {
    remnant: Remnant,
    /// Remnant, Orbiting or Escaping about this remnant, for eligible particles.
    fates: Vec<Fate>,
    energies: Vec<f64>,
}

/// The radius of the remnant of `members` (mass `m`, centre `x`).
fn remnant_radius(
    p: &Particles,
    members: &[usize],
    m: f64,
    x: [f64; 3],
    radius: RemnantRadius,
) -> (f64, Option<MeasuredRadius>) {
    match radius {
        RemnantRadius::Measured { surface_fraction } => {
            match surface::measure(p, members, x, surface_fraction) {
                Some(r) => (r.radius_m, Some(r)),
                None => (0.0, None),
            }
        }
        RemnantRadius::MeanDensity { density_kg_m3 } => {
            (surface::sphere_radius_m(m / density_kg_m3), None)
        }
    }
}

/// Iterates the classification about the remnant grown from `seed`, over the particles
/// with `eligible[i]` (the others keep `Fate::Escaping` and energy 0 and are ignored, in the
/// seed too: a planet's clump that an arm joined to the second remnant holds it).
fn fit_remnant(p: &Particles, seed: Vec<usize>, eligible: &[bool], radius: RemnantRadius) -> Fit {
    let n = p.len();
    let mut members: Vec<usize> = seed.into_iter().filter(|&i| eligible[i]).collect();
    let mut fates = vec![Fate::Escaping; n];
    for &i in &members {
        fates[i] = Fate::Remnant;
    }
    let mut energies = vec![0.0; n];
    let mut remnant = Remnant {
        mass_kg: 0.0,
        radius_m: 0.0,
        measured_radius: None,
        centre_m: [0.0; 3],
        velocity_m_s: [0.0; 3],
        particles: 0,
        iterations: 0,
        converged: false,
    };
    while remnant.iterations < MAX_ITERATIONS && !members.is_empty() {
        remnant.iterations += 1;
        let (m, x, v) = centre_of_mass(p, &members);
        let (r, measured) = remnant_radius(p, &members, m, x, radius);
        remnant = Remnant {
            mass_kg: m,
            radius_m: r,
            measured_radius: measured,
            centre_m: x,
            velocity_m_s: v,
            particles: members.len(),
            ..remnant
        };
        // In place (no per-iteration copy of n classes), noting whether any changed.
        let changed = fates
            .par_iter_mut()
            .zip(energies.par_iter_mut())
            .enumerate()
            .filter(|(i, _)| eligible[*i])
            .map(|(i, (fate, energy))| {
                let (eps, q) =
                    orbit_about(m, sub(p.positions_m[i], x), sub(p.velocities_m_s[i], v));
                let new = match (eps < 0.0, q < r) {
                    (false, _) => Fate::Escaping,
                    (true, true) => Fate::Remnant,
                    (true, false) => Fate::Orbiting,
                };
                let changed = new != *fate;
                (*fate, *energy) = (new, eps);
                changed
            })
            .reduce(|| false, |a, b| a || b);
        members = (0..n).filter(|&i| fates[i] == Fate::Remnant).collect();
        if !changed {
            remnant.converged = true;
            break;
        }
    }
    Fit {
        remnant,
        fates,
        energies,
    }
}

/// Whether the clump `b` is centred outside the sphere at clump `a`'s mass-weighted mean
/// density: a quick test that spares fitting a ring or disc about the planet as a second
/// remnant (the fit's own test below is the exact one).
fn centred_apart(p: &Particles, a: &[usize], b: &[usize]) -> bool {
    let (m, xa, _) = centre_of_mass(p, a);
    let (_, xb, _) = centre_of_mass(p, b);
    let rho: f64 = a
        .iter()
        .map(|&i| p.masses_kg[i] * p.densities_kg_m3[i])
        .sum::<f64>()
        / m;
    let d = sub(xb, xa);
    dot(d, d).sqrt() >= surface::sphere_radius_m(m / rho)
}

/// The second remnant fitted from `seed`, with `seed` held out of the largest remnant's fit
/// from `planet_clump` (a bound impactor on its way back would otherwise count as material
/// falling onto the planet); `None` if it is too small, not centred apart or not bound.
fn second_remnant(
    p: &Particles,
    planet_clump: &[usize],
    seed: Vec<usize>,
    opts: &BoundOptions,
) -> Option<Fit> {
    if seed.len() < opts.min_remnant_particles || !centred_apart(p, planet_clump, &seed) {
        return None;
    }
    let mut held_out = vec![true; p.len()];
    seed.iter().for_each(|&i| held_out[i] = false);
    let first = fit_remnant(p, planet_clump.to_vec(), &held_out, opts.radius);
    let outside: Vec<bool> = (0..p.len())
        .map(|i| !held_out[i] || first.fates[i] != Fate::Remnant)
        .collect();
    let second = fit_remnant(p, seed, &outside, opts.radius);
    // A body centred inside the largest remnant (a ring about it) is not a second; nor is a
    // clump none of whose particles its fit kept (a cloud of debris that is not bound to
    // itself: its last estimate still holds the particles it started from).
    let d = sub(second.remnant.centre_m, first.remnant.centre_m);
    let kept = second.fates.iter().filter(|&&f| f == Fate::Remnant).count();
    (kept >= opts.min_remnant_particles && dot(d, d).sqrt() >= first.remnant.radius_m)
        .then_some(second)
}

/// The clumps of `clumps` beyond the planet's whose particles outside the second remnant
/// (`eligible`) the largest remnant's fit `first` counts in it, at least `min_particles` of
/// them, centred outside its radius: each is on its way to re-impact.
fn falling_clumps(
    p: &Particles,
    clumps: &Clumps,
    first: &Fit,
    eligible: &[bool],
    min_particles: usize,
) -> Vec<FallingClump> {
    let lr = &first.remnant;
    let mut falling: Vec<FallingClump> = clumps
        .members_of_clumps_of_at_least(min_particles)
        .into_iter()
        .filter(|&(k, _)| k > 0)
        .filter_map(|(_, members)| {
            let kept: Vec<usize> = members
                .into_iter()
                .filter(|&i| eligible[i] && first.fates[i] == Fate::Remnant)
                .collect();
            if kept.len() < min_particles {
                return None;
            }
            let (m, x, v) = centre_of_mass(p, &kept);
            let (dx, dv) = (sub(x, lr.centre_m), sub(v, lr.velocity_m_s));
            let distance_m = dot(dx, dx).sqrt();
            (distance_m > lr.radius_m).then(|| FallingClump {
                mass_kg: m,
                particles: kept.len(),
                distance_m,
                radial_speed_m_s: dot(dx, dv) / distance_m,
            })
        })
        .collect();
    falling.sort_by(|a, b| b.mass_kg.total_cmp(&a.mass_kg));
    falling
}

/// Classifies every particle of `p` relative to its largest and second-largest remnants.
pub fn analyse(p: &Particles, opts: &BoundOptions) -> BoundReport {
    let n = p.len();
    let clumps = friends_of_friends(
        &p.positions_m,
        &p.smoothing_lengths_m,
        &p.masses_kg,
        opts.linking,
    );
    let everyone = vec![true; n];
    let planet_clump = clumps.members(0);
    // The second clump, held out of the largest remnant's fit: a bound impactor on its way
    // back would otherwise count as material falling onto the planet.
    let seed = if clumps.masses_kg.len() > 1 {
        clumps.members(1)
    } else {
        Vec::new()
    };
    // The largest remnant's fit over every particle, where the search for a second made it
    // and found none: the final fit is the same.
    let mut fit_over_everyone = None;
    let second = second_remnant(p, &planet_clump, seed, opts).or_else(|| {
        // An arm whose particles are friends joins the second body to the planet's clump:
        // the particles of that clump the largest remnant's fit does not keep, linked among
        // themselves, seed it instead.
        let first = fit_remnant(p, planet_clump.clone(), &everyone, opts.radius);
        let shed: Vec<usize> = planet_clump
            .iter()
            .copied()
            .filter(|&i| first.fates[i] != Fate::Remnant)
            .collect();
        let seed = clumps_among(p, &shed, opts.linking)
            .into_iter()
            .next()
            .unwrap_or_default();
        let second = second_remnant(p, &planet_clump, seed, opts);
        if second.is_none() {
            fit_over_everyone = Some(first);
        }
        second
    });
    // The largest remnant among every particle but the second remnant's.
    let eligible: Vec<bool> = match &second {
        Some(s) => s.fates.iter().map(|&f| f != Fate::Remnant).collect(),
        None => everyone,
    };
    let first = match fit_over_everyone {
        Some(fit) => fit,
        None => fit_remnant(p, planet_clump, &eligible, opts.radius),
    };
    let falling = falling_clumps(p, &clumps, &first, &eligible, opts.min_remnant_particles);
    drop(clumps);
    let mut fates = first.fates;
    if second.is_some() {
        for (f, &e) in fates.iter_mut().zip(&eligible) {
            if !e {
                *f = Fate::SecondRemnant;
            }
        }
    }
    let mut totals = FateMasses::default();
    let mut by_material: BTreeMap<i32, FateMasses> = BTreeMap::new();
    let mut by_origin: BTreeMap<u64, FateMasses> = BTreeMap::new();
    for (i, &fate) in fates.iter().enumerate() {
        let mass = p.masses_kg[i];
        totals.add(fate, mass);
        by_material
            .entry(p.material_ids[i])
            .or_default()
            .add(fate, mass);
        by_origin
            .entry(opts.origin.body(p.ids[i]))
            .or_default()
            .add(fate, mass);
    }
    BoundReport {
        largest: first.remnant,
        second: second.map(|s| s.remnant),
        falling,
        totals,
        by_material,
        by_origin,
        fates,
        orbital_energy_j_kg: first.energies,
    }
}

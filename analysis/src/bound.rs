//! The largest remnant and what orbits or escapes it, by the usual iterative criterion
//! (Canup & Asphaug 2001; Canup 2004):
//!
//! 1. Start from the most massive friends-of-friends clump.
//! 2. With the remnant's mass M, centre of mass and velocity, give every particle its
//!    two-body orbit about a point mass M: specific energy ε = ½|Δv|² − GM/|Δx| and
//!    periapsis q = h²/(GM(1 + e)), e = √(1 + 2εh²/(GM)²).
//! 3. The remnant's radius is that of a sphere of mass M at the mass-weighted mean density
//!    of its particles (or a density the caller gives): R = (3M/4πρ̄)^(1/3).
//! 4. ε ≥ 0: escaping; ε < 0 and q < R: remnant (it is, or falls back onto, the planet);
//!    ε < 0 and q ≥ R: orbiting. Repeat from 2 with the new remnant until no particle
//!    changes class.

use crate::clumps::{friends_of_friends, DEFAULT_LINKING};
use crate::snapshot::schema::body_of_id;
use crate::snapshot::Particles;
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
    Remnant,
    Orbiting,
    Escaping,
}

/// Which body of the scene a particle came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OriginRule {
    /// gi's convention: body k has IDs from k·BODY_ID_STRIDE.
    BodyIdStride,
    /// IDs at or above this are the impactor's (body 1), as in many SWIFT set-ups.
    ImpactorIdsFrom(u64),
}

impl OriginRule {
    /// The body (0 target, 1 impactor, ...) of particle ID `id`.
    pub fn body(self, id: u64) -> u64 {
        match self {
            OriginRule::BodyIdStride => body_of_id(id),
            OriginRule::ImpactorIdsFrom(first) => (id >= first) as u64,
        }
    }
}

/// Options of the bound-mass analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundOptions {
    /// Mean density of the remnant (kg/m³) for its radius; `None` = its particles' mean.
    pub remnant_density_kg_m3: Option<f64>,
    /// Friends-of-friends linking factor on the support radius H.
    pub linking: f64,
    pub origin: OriginRule,
}

impl Default for BoundOptions {
    fn default() -> Self {
        BoundOptions {
            remnant_density_kg_m3: None,
            linking: DEFAULT_LINKING,
            origin: OriginRule::BodyIdStride,
        }
    }
}

/// Masses (kg) by fate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct FateMasses {
    pub remnant_kg: f64,
    pub orbiting_kg: f64,
    pub escaping_kg: f64,
}

impl FateMasses {
    fn add(&mut self, fate: Fate, m: f64) {
        match fate {
            Fate::Remnant => self.remnant_kg += m,
            Fate::Orbiting => self.orbiting_kg += m,
            Fate::Escaping => self.escaping_kg += m,
        }
    }
}

/// The result of the analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundReport {
    pub remnant_mass_kg: f64,
    pub remnant_radius_m: f64,
    pub remnant_centre_m: [f64; 3],
    pub remnant_velocity_m_s: [f64; 3],
    pub totals: FateMasses,
    /// By material ID.
    pub by_material: BTreeMap<i32, FateMasses>,
    /// By body of origin (0 target, 1 impactor, ...).
    pub by_origin: BTreeMap<u64, FateMasses>,
    pub iterations: usize,
    pub converged: bool,
    /// Each particle's fate, in the snapshot's order.
    #[serde(skip)]
    pub fates: Vec<Fate>,
    /// Each particle's specific orbital energy about the remnant (J/kg).
    #[serde(skip)]
    pub orbital_energy_j_kg: Vec<f64>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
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

/// The two-body orbit of a particle at relative position `dx` and velocity `dv` about a point
/// mass `m`: (specific energy J/kg, periapsis m).
pub fn orbit_about(m: f64, dx: [f64; 3], dv: [f64; 3]) -> (f64, f64) {
    let gm = G * m;
    let r = dot(dx, dx).sqrt();
    let eps = 0.5 * dot(dv, dv) - gm / r;
    let h = [
        dx[1] * dv[2] - dx[2] * dv[1],
        dx[2] * dv[0] - dx[0] * dv[2],
        dx[0] * dv[1] - dx[1] * dv[0],
    ];
    let h2 = dot(h, h);
    if h2 == 0.0 {
        // A radial orbit (or a particle at the centre) passes through the centre.
        return (eps, 0.0);
    }
    let e = (1.0 + 2.0 * eps * h2 / (gm * gm)).max(0.0).sqrt();
    (eps, h2 / (gm * (1.0 + e)))
}

/// Classifies every particle of `p` relative to its largest remnant.
pub fn analyse(p: &Particles, opts: &BoundOptions) -> BoundReport {
    let n = p.len();
    let clumps = friends_of_friends(
        &p.positions_m,
        &p.smoothing_lengths_m,
        &p.masses_kg,
        opts.linking,
    );
    let mut members = clumps.members(0);
    let mut fates = vec![Fate::Escaping; n];
    for &i in &members {
        fates[i] = Fate::Remnant;
    }
    let mut energies = vec![0.0; n];
    let mut state = (0.0, 0.0, [0.0; 3], [0.0; 3]);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let (m, x, v) = centre_of_mass(p, &members);
        let rho_mean = opts.remnant_density_kg_m3.unwrap_or_else(|| {
            members
                .iter()
                .map(|&i| p.masses_kg[i] * p.densities_kg_m3[i])
                .sum::<f64>()
                / m
        });
        let radius = (3.0 * m / (4.0 * std::f64::consts::PI * rho_mean)).cbrt();
        state = (m, radius, x, v);
        let mut changed = false;
        for i in 0..n {
            let (eps, q) = orbit_about(m, sub(p.positions_m[i], x), sub(p.velocities_m_s[i], v));
            energies[i] = eps;
            let fate = match (eps < 0.0, q < radius) {
                (false, _) => Fate::Escaping,
                (true, true) => Fate::Remnant,
                (true, false) => Fate::Orbiting,
            };
            changed |= fate != fates[i];
            fates[i] = fate;
        }
        members = (0..n).filter(|&i| fates[i] == Fate::Remnant).collect();
        if !changed {
            converged = true;
            break;
        }
        if members.is_empty() {
            break;
        }
    }
    let (m, radius, x, v) = state;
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
        remnant_mass_kg: m,
        remnant_radius_m: radius,
        remnant_centre_m: x,
        remnant_velocity_m_s: v,
        totals,
        by_material,
        by_origin,
        iterations,
        converged,
        fates,
        orbital_energy_j_kg: energies,
    }
}

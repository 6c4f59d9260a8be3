//! The outcome of a collision from its bound analysis: the mutual orbit of the two largest
//! remnants, the regime in the sense of Leinhardt & Stewart (2012) with the numbers that
//! decide it, the largest remnant's spin, and the angular momentum in units of the present
//! Earth–Moon system's, L_EM.
//!
//! The regime, decided in this order (M_lr, M_slr the largest and second remnants' masses,
//! M_tot the total, M_t and M_i the target's and the impactor's masses from the particles'
//! origin):
//! 1. A second remnant of at least [`SURVIVING_IMPACTOR_FRACTION`] M_i (of any mass when the
//!    origin is unknown) survives: **approaching** when the two close in on an unbound orbit
//!    whose periapsis lies inside the two radii' sum (the impact is still to come);
//!    **hit-and-run** otherwise when its orbit about the largest is unbound;
//!    **graze-and-merge** when bound with periapsis inside the two radii' sum (it will
//!    re-impact); **binary** when bound and it will not touch.
//! 2. Otherwise **merger** when at most [`MERGER_ESCAPING_FRACTION`] of M_tot escapes.
//! 3. **super-catastrophic** when M_lr < [`SUPER_CATASTROPHIC_FRACTION`] M_tot;
//!    **partial accretion** when M_lr > M_t; **erosion** when M_lr ≤ M_t;
//!    **undetermined** when the target's mass is unknown (all particles of one body: give the
//!    impactor's IDs).

use crate::bound::{angular_momentum, orbit_about, BoundReport, Fate, Remnant};
use crate::snapshot::Particles;
use crate::vector::{dot, norm, sub};
use serde::Serialize;

/// The present Earth–Moon system's angular momentum (kg m²/s).
pub const L_EM_KG_M2_S: f64 = 3.5e34;
/// The largest escaping fraction of the total mass that is still a merger.
pub const MERGER_ESCAPING_FRACTION: f64 = 0.01;
/// Below this fraction of the total mass the largest remnant is super-catastrophic.
pub const SUPER_CATASTROPHIC_FRACTION: f64 = 0.1;
/// The smallest fraction of the impactor's mass a surviving second remnant holds.
pub const SURVIVING_IMPACTOR_FRACTION: f64 = 0.1;

/// Leinhardt & Stewart (2012) collision regimes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    Approaching,
    Merger,
    GrazeAndMerge,
    Binary,
    HitAndRun,
    PartialAccretion,
    Erosion,
    SuperCatastrophic,
    Undetermined,
}

impl Regime {
    /// The name as printed.
    pub fn as_str(self) -> &'static str {
        match self {
            Regime::Approaching => "approaching (the impact is still to come)",
            Regime::Merger => "merger",
            Regime::GrazeAndMerge => "graze-and-merge",
            Regime::Binary => "binary",
            Regime::HitAndRun => "hit-and-run",
            Regime::PartialAccretion => "partial accretion",
            Regime::Erosion => "erosion",
            Regime::SuperCatastrophic => "super-catastrophic",
            Regime::Undetermined => "undetermined (the target's mass is unknown)",
        }
    }
}

/// The two-body orbit of the second remnant about the largest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MutualOrbit {
    pub separation_m: f64,
    pub relative_speed_m_s: f64,
    /// Specific orbital energy about M_lr + M_slr (J/kg); negative: bound.
    pub specific_energy_j_kg: f64,
    pub periapsis_m: f64,
    /// R_lr + R_slr (m): a periapsis inside it is a collision.
    pub contact_distance_m: f64,
    pub bound: bool,
    /// Whether the separation is shrinking.
    pub closing: bool,
}

impl MutualOrbit {
    /// Its periapsis lies inside R_lr + R_slr: the two meet at the next periapsis.
    pub fn collides(&self) -> bool {
        self.periapsis_m < self.contact_distance_m
    }

    /// Unbound, closing and colliding: the bodies on their way in to a first impact.
    pub fn approaching(&self) -> bool {
        !self.bound && self.closing && self.collides()
    }
}

/// A remnant's rotation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spin {
    /// Spin angular momentum about the remnant's centre of mass (kg m²/s).
    pub angular_momentum_kg_m2_s: f64,
    pub axis: [f64; 3],
    /// Moment of inertia about the axis (kg m²).
    pub moment_of_inertia_kg_m2: f64,
    /// 2π I / L (s).
    pub period_s: f64,
}

/// The outcome of the collision.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub regime: Regime,
    pub total_mass_kg: f64,
    /// Mass of body 0 (kg); None when every particle is of one body.
    pub target_mass_kg: Option<f64>,
    /// Mass of the other bodies (kg); None when every particle is of one body.
    pub impactor_mass_kg: Option<f64>,
    /// M_lr / M_tot.
    pub largest_fraction: f64,
    /// M_lr / M_t.
    pub largest_over_target: Option<f64>,
    /// M_slr / M_i.
    pub second_over_impactor: Option<f64>,
    /// Escaping mass / M_tot.
    pub escaping_fraction: f64,
    pub mutual_orbit: Option<MutualOrbit>,
    /// The largest remnant's spin.
    pub spin: Option<Spin>,
    /// Angular momentum of the largest remnant and what orbits it, about the largest
    /// remnant's centre (kg m²/s).
    pub bound_angular_momentum_kg_m2_s: f64,
    /// Angular momentum of every particle about the centre of mass (kg m²/s).
    pub total_angular_momentum_kg_m2_s: f64,
    /// The two above in units of L_EM.
    pub bound_angular_momentum_l_em: f64,
    pub total_angular_momentum_l_em: f64,
}

/// The spin of the largest remnant (the particles of fate Remnant).
fn spin(p: &Particles, bound: &BoundReport) -> Option<Spin> {
    let r = &bound.largest;
    let is_remnant = |i: usize| bound.fates[i] == Fate::Remnant;
    let l = angular_momentum(p, is_remnant, r.centre_m, r.velocity_m_s);
    let l_norm = norm(l);
    if l_norm == 0.0 {
        return None;
    }
    let axis = l.map(|c| c / l_norm);
    let inertia: f64 = (0..p.len())
        .filter(|&i| is_remnant(i))
        .map(|i| {
            let d = sub(p.positions_m[i], r.centre_m);
            let z = dot(d, axis);
            p.masses_kg[i] * (dot(d, d) - z * z)
        })
        .sum();
    Some(Spin {
        angular_momentum_kg_m2_s: l_norm,
        axis,
        moment_of_inertia_kg_m2: inertia,
        period_s: std::f64::consts::TAU * inertia / l_norm,
    })
}

/// The orbit of `second` about `largest`.
fn mutual_orbit(largest: &Remnant, second: &Remnant) -> MutualOrbit {
    let dx = sub(second.centre_m, largest.centre_m);
    let dv = sub(second.velocity_m_s, largest.velocity_m_s);
    let (eps, q) = orbit_about(largest.mass_kg + second.mass_kg, dx, dv);
    MutualOrbit {
        separation_m: norm(dx),
        relative_speed_m_s: norm(dv),
        specific_energy_j_kg: eps,
        periapsis_m: q,
        contact_distance_m: largest.radius_m + second.radius_m,
        bound: eps < 0.0,
        closing: dot(dx, dv) < 0.0,
    }
}

/// The outcome of the collision in `p`, given its bound analysis.
pub fn outcome(p: &Particles, bound: &BoundReport) -> Outcome {
    let total = bound.totals.total_kg();
    let target = bound.by_origin.get(&0).map_or(0.0, |f| f.total_kg());
    let known = bound.by_origin.len() > 1;
    let (target_mass_kg, impactor_mass_kg) = if known {
        (Some(target), Some(total - target))
    } else {
        (None, None)
    };
    let m_lr = bound.largest.mass_kg;
    let escaping_fraction = bound.totals.escaping_kg / total;
    let orbit = bound
        .second
        .as_ref()
        .map(|s| mutual_orbit(&bound.largest, s));
    let second_over_impactor = match (&bound.second, impactor_mass_kg) {
        (Some(s), Some(mi)) if mi > 0.0 => Some(s.mass_kg / mi),
        _ => None,
    };
    let survives = bound.second.is_some()
        && second_over_impactor.is_none_or(|f| f >= SURVIVING_IMPACTOR_FRACTION);
    let regime = match orbit {
        Some(o) if survives && o.approaching() => Regime::Approaching,
        Some(o) if survives && !o.bound => Regime::HitAndRun,
        Some(o) if survives && o.collides() => Regime::GrazeAndMerge,
        Some(_) if survives => Regime::Binary,
        _ if escaping_fraction <= MERGER_ESCAPING_FRACTION => Regime::Merger,
        _ if m_lr < SUPER_CATASTROPHIC_FRACTION * total => Regime::SuperCatastrophic,
        _ => match target_mass_kg {
            Some(mt) if m_lr > mt => Regime::PartialAccretion,
            Some(_) => Regime::Erosion,
            None => Regime::Undetermined,
        },
    };
    let r = &bound.largest;
    let is_bound = |i: usize| matches!(bound.fates[i], Fate::Remnant | Fate::Orbiting);
    let l_bound = norm(angular_momentum(p, is_bound, r.centre_m, r.velocity_m_s));
    let all = (0..p.len()).collect::<Vec<_>>();
    let (_, x, v) = crate::bound::centre_of_mass(p, &all);
    let l_total = norm(angular_momentum(p, |_| true, x, v));
    Outcome {
        regime,
        total_mass_kg: total,
        target_mass_kg,
        impactor_mass_kg,
        largest_fraction: m_lr / total,
        largest_over_target: target_mass_kg.map(|mt| m_lr / mt),
        second_over_impactor,
        escaping_fraction,
        mutual_orbit: orbit,
        spin: spin(p, bound),
        bound_angular_momentum_kg_m2_s: l_bound,
        total_angular_momentum_kg_m2_s: l_total,
        bound_angular_momentum_l_em: l_bound / L_EM_KG_M2_S,
        total_angular_momentum_l_em: l_total / L_EM_KG_M2_S,
    }
}

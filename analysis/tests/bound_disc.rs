//! Bound mass and disc on constructed snapshots whose answers are known: a uniform planet,
//! a ring of test particles on circular Kepler orbits (the disc), particles on bound orbits
//! whose periapsis lies inside the planet (they fall back: remnant), and escaping ones.

mod common;

use common::{lattice_sphere, push_particle};
use gi_analysis::bound::{self, BoundOptions, Fate, G};
use gi_analysis::clumps::friends_of_friends;
use gi_analysis::disc::{
    self, DiscDefinition, DiscOptions, ESCAPING_DISC_FRACTION, IDA_1997, ROCHE_RADII,
    SALMON_CANUP_2012,
};
use gi_analysis::material::MaterialTable;
use gi_analysis::snapshot::schema::BODY_ID_STRIDE;
use gi_analysis::snapshot::Particles;

const R_P: f64 = 6.0e6;
const RHO_P: f64 = 3000.0;

struct Scene {
    p: Particles,
    planet_mass: f64,
    ring: Vec<usize>,
    fallback: Vec<usize>,
    escaping: Vec<usize>,
    ring_radius: f64,
    ring_height: f64,
}

/// The planet (body 0) at rest at `centre` moving with `bulk` velocity, plus body-1
/// particles: a ring at 3 R_p at heights ±ring_height, fallbacks and escapers.
fn scene(centre: [f64; 3], bulk: [f64; 3]) -> Scene {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R_P, RHO_P, 12, centre, bulk, 0);
    let planet_mass: f64 = p.masses_kg.iter().sum();
    // Test particles: tiny masses, tiny smoothing lengths (no friends).
    let mt = 1e-9 * planet_mass;
    let add = |v: [f64; 3]| [v[0] + bulk[0], v[1] + bulk[1], v[2] + bulk[2]];
    let at = |x: [f64; 3]| [x[0] + centre[0], x[1] + centre[1], x[2] + centre[2]];
    let mut next = BODY_ID_STRIDE;
    let mut id1 = || {
        next += 1;
        next
    };
    let ring_radius = 3.0 * R_P;
    let ring_height = 0.05 * R_P;
    let mut ring = Vec::new();
    for k in 0..64 {
        let phi = k as f64 * std::f64::consts::TAU / 64.0;
        let (c, s) = (phi.cos(), phi.sin());
        let z = if k % 2 == 0 {
            ring_height
        } else {
            -ring_height
        };
        let v = (G * planet_mass / ring_radius).sqrt();
        let x = at([ring_radius * c, ring_radius * s, z]);
        ring.push(push_particle(
            &mut p,
            x,
            add([-v * s, v * c, 0.0]),
            mt,
            100.0,
            1.0,
            id1(),
            151,
        ));
    }
    let mut fallback = Vec::new();
    for k in 0..10 {
        // At 2 R_p, slow and tangential: apoapsis here, periapsis well inside R_p.
        let v = 0.3 * (G * planet_mass / (2.0 * R_P)).sqrt();
        let y = (k as f64 - 4.5) * 0.1 * R_P;
        let x = at([2.0 * R_P, y, 0.0]);
        fallback.push(push_particle(
            &mut p,
            x,
            add([0.0, v, 0.0]),
            mt,
            RHO_P,
            1.0,
            id1(),
            151,
        ));
    }
    let mut escaping = Vec::new();
    for k in 0..10 {
        let r = 4.0 * R_P;
        let v = 1.5 * (2.0 * G * planet_mass / r).sqrt();
        let z = (k as f64 - 4.5) * 0.2 * R_P;
        let x = at([0.0, -r, z]);
        escaping.push(push_particle(
            &mut p,
            x,
            add([0.0, -v, 0.0]),
            mt,
            100.0,
            1.0,
            id1(),
            151,
        ));
    }
    Scene {
        p,
        planet_mass,
        ring,
        fallback,
        escaping,
        ring_radius,
        ring_height,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn fates_match_the_constructed_orbits_in_any_frame() {
    for (centre, bulk) in [([0.0; 3], [0.0; 3]), ([3e7, -1e7, 5e6], [2e3, -1e3, 500.0])] {
        let s = scene(centre, bulk);
        let b = bound::analyse(&s.p, &BoundOptions::default());
        assert!(
            b.largest.converged,
            "did not converge in {} iterations",
            b.largest.iterations
        );
        for &i in &s.ring {
            assert_eq!(b.fates[i], Fate::Orbiting, "ring particle {i}");
        }
        for &i in &s.fallback {
            assert_eq!(b.fates[i], Fate::Remnant, "fallback particle {i}");
        }
        for &i in &s.escaping {
            assert_eq!(b.fates[i], Fate::Escaping, "escaping particle {i}");
        }
        let mt = s.p.masses_kg[s.ring[0]];
        let expected_remnant = s.planet_mass + mt * s.fallback.len() as f64;
        assert!(rel(b.largest.mass_kg, expected_remnant) < 1e-12);
        assert!(b.second.is_none(), "test particles are no second remnant");
        assert!(rel(b.totals.orbiting_kg, mt * s.ring.len() as f64) < 1e-9);
        assert!(rel(b.totals.escaping_kg, mt * s.escaping.len() as f64) < 1e-9);
        // The radius measured from the density profile: the lattice sphere's, to its
        // surface roughness (the fallbacks at 2 R_p, dense but few, do not move it).
        assert!(
            rel(b.largest.radius_m, R_P) < 0.02,
            "R = {}",
            b.largest.radius_m
        );
        for k in 0..3 {
            assert!((b.largest.centre_m[k] - centre[k]).abs() < 1e-6 * R_P);
            assert!((b.largest.velocity_m_s[k] - bulk[k]).abs() < 1e-3);
        }
        // By origin: the planet is body 0, the test particles body 1.
        let o1 = b.by_origin[&1];
        assert!(rel(o1.orbiting_kg, b.totals.orbiting_kg) < 1e-12);
        assert_eq!(b.by_origin[&0].orbiting_kg, 0.0);
        assert!(rel(b.by_material[&151].remnant_kg, b.largest.mass_kg) < 1e-12);
    }
}

#[test]
fn disc_angular_momentum_is_keplerian() {
    let s = scene([1e6, 0.0, 0.0], [0.0, 300.0, 0.0]);
    let b = bound::analyse(&s.p, &BoundOptions::default());
    let table = MaterialTable::builtin();
    for def in [DiscDefinition::Density, DiscDefinition::Periapsis] {
        let opts = DiscOptions {
            definition: def,
            bins: 10,
            ..DiscOptions::default()
        };
        let d = disc::analyse(&s.p, &b, &table, &opts);
        let mt = s.p.masses_kg[s.ring[0]];
        let m_disc = mt * s.ring.len() as f64;
        assert!(
            rel(d.disc_mass_kg, m_disc) < 1e-9,
            "{def:?}: {}",
            d.disc_mass_kg
        );
        assert!(d.axis[2] > 1.0 - 1e-9, "axis {:?}", d.axis);
        // Circular orbits about M_p at radius r: j = √(G M_p r).
        let m_p = b.largest.mass_kg;
        let j = (G * m_p * s.ring_radius).sqrt();
        assert!(
            rel(d.disc_specific_angular_momentum_m2_s, j) < 1e-6,
            "{def:?}"
        );
        assert_eq!(d.profile.len(), 1, "one ring, one bin");
        let bin = d.profile[0];
        assert!(rel(bin.j_m2_s, bin.j_kepler_m2_s) < 1e-6);
        assert!(rel(bin.scale_height_m, s.ring_height) < 1e-9);
        assert!(rel(d.scale_height_m, s.ring_height) < 1e-9);
        let a_r = ROCHE_RADII * b.largest.radius_m;
        for (scaling, predicted) in [
            (IDA_1997, d.predicted_satellite_mass_kg),
            (SALMON_CANUP_2012, d.predicted_satellite_mass_sc12_kg),
        ] {
            let m_s = scaling.a * m_disc * j / (G * d.planet_mass_kg * a_r).sqrt()
                - (scaling.b + scaling.c * ESCAPING_DISC_FRACTION) * m_disc;
            assert!(
                rel(predicted, m_s) < 1e-6,
                "{def:?} {}: {predicted} against {m_s}",
                scaling.source
            );
        }
        // The ring is cold (u = 1e6 J/kg, below granite's u_s): no vapour.
        assert_eq!(d.vapour_fraction, Some(0.0));
    }
    // The ring's shape, and its temperature once the file carries one: alternating 2000 and
    // 3000 K on equal masses.
    let d = disc::analyse(&s.p, &b, &table, &DiscOptions::default());
    assert!(rel(d.mean_radius_m, s.ring_radius) < 1e-6);
    assert!(rel(d.aspect_ratio, s.ring_height / s.ring_radius) < 1e-6);
    assert_eq!(d.mean_temperature_k, None, "the file has no temperatures");
    let mut warm = s.p.clone();
    let mut temperatures = vec![300.0; warm.len()];
    for (k, &i) in s.ring.iter().enumerate() {
        temperatures[i] = if k % 2 == 0 { 2000.0 } else { 3000.0 };
    }
    warm.temperatures_k = Some(temperatures);
    let t = disc::analyse(&warm, &b, &table, &DiscOptions::default()).mean_temperature_k;
    assert!(rel(t.unwrap(), 2500.0) < 1e-12, "{t:?}");
    // A ring of a tabulated material (ANEOS forsterite, 400) has no u_s' to test against: its
    // vapour fraction is not measured, rather than reported as zero.
    let mut tabulated = s.p.clone();
    for &i in &s.ring {
        tabulated.material_ids[i] = 400;
    }
    let d = disc::analyse(&tabulated, &b, &table, &DiscOptions::default());
    assert!(
        rel(
            d.disc_mass_kg,
            s.p.masses_kg[s.ring[0]] * s.ring.len() as f64
        ) < 1e-9
    );
    assert_eq!((d.vapour_fraction, d.partial_vapour_fraction), (None, None));
}

#[test]
fn friends_of_friends_separates_bodies_and_ranks_by_mass() {
    let mut big = scene([0.0; 3], [0.0; 3]).p;
    let mut small = scene([5.0 * R_P, 0.0, 0.0], [0.0; 3]).p;
    // Make the second body lighter and keep IDs unique.
    for m in &mut small.masses_kg {
        *m *= 0.5;
    }
    for id in &mut small.ids {
        *id += 10 * BODY_ID_STRIDE;
    }
    let n_big = big.len();
    big.append(small);
    let c = friends_of_friends(
        &big.positions_m,
        &big.smoothing_lengths_m,
        &big.masses_kg,
        0.5,
    );
    // The two lattices are the two largest clumps; the test particles are singletons.
    assert_eq!(c.of_particle[0], 0);
    assert_eq!(c.of_particle[n_big], 1);
    assert!(c.masses_kg[0] > c.masses_kg[1] && c.masses_kg[1] > c.masses_kg[2]);
    assert!(rel(c.masses_kg[1], 0.5 * c.masses_kg[0]) < 1e-6);
}

/// Beside the planet, a clump leaving on an escaping orbit (the second remnant) and a smaller
/// clump falling straight back: the second is the leaving one, the falling one is reported
/// with its mass, distance and approach, and its mass is in the largest remnant's.
#[test]
fn a_clump_falling_back_beside_the_second_remnant_is_reported() {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R_P, RHO_P, 12, [0.0; 3], [0.0; 3], 0);
    let planet_mass: f64 = p.masses_kg.iter().sum();
    let n_planet = p.len();
    let escape = |r: f64| (2.0 * G * planet_mass / r).sqrt();
    // Clumps of the planet's particle spacing, so that each holds together as friends.
    let (r_leave, r_fall) = (6.0 * R_P, 4.0 * R_P);
    lattice_sphere(
        &mut p,
        0.3 * R_P,
        RHO_P,
        4,
        [0.0, r_leave, 0.0],
        [0.0, 2.0 * escape(r_leave), 0.0],
        BODY_ID_STRIDE,
    );
    let n_leave = p.len() - n_planet;
    lattice_sphere(
        &mut p,
        0.25 * R_P,
        RHO_P,
        3,
        [r_fall, 0.0, 0.0],
        [-0.5 * escape(r_fall), 0.0, 0.0],
        BODY_ID_STRIDE + 10_000,
    );
    let falling_mass: f64 = p.masses_kg[n_planet + n_leave..].iter().sum();
    let b = bound::analyse(&p, &BoundOptions::default());
    let second = b
        .second
        .as_ref()
        .expect("the leaving clump is the second remnant");
    assert_eq!(second.particles, n_leave);
    assert_eq!(b.falling.len(), 1, "{:?}", b.falling);
    let f = b.falling[0];
    println!("falling: {f:?}");
    assert!(rel(f.mass_kg, falling_mass) < 1e-12);
    // Measured from the largest remnant's centre and velocity, which hold the clump's mass.
    let planet_share = planet_mass / (planet_mass + falling_mass);
    assert!(
        rel(f.distance_m, r_fall * planet_share) < 1e-9,
        "{}",
        f.distance_m
    );
    assert!(rel(f.radial_speed_m_s, -0.5 * escape(r_fall) * planet_share) < 1e-9);
    assert!(rel(b.largest.mass_kg, planet_mass + falling_mass) < 1e-12);
}

//! The collision outcome, composition and time series on constructed snapshots whose answers
//! are known: two lattice bodies on escaping, colliding and circular mutual orbits, one body
//! with escaping material of chosen mass, a rigidly spinning planet, a warm-surface planet at
//! rest, and a planet with a ring of known make-up.

mod common;

use common::{lattice_sphere, push_particle, skip_loudly};
use gi_analysis::bound::{self, BoundOptions, Fate, G};
use gi_analysis::composition::Class;
use gi_analysis::disc::{self, DiscDefinition, DiscOptions};
use gi_analysis::impact;
use gi_analysis::material::MaterialTable;
use gi_analysis::outcome::{self, Regime, L_EM_KG_M2_S};
use gi_analysis::snapshot::schema::BODY_ID_STRIDE;
use gi_analysis::snapshot::{Particles, Snapshot};

const R1: f64 = 6.0e6;
const R2: f64 = 3.0e6;
const RHO: f64 = 3000.0;

fn mass(p: &Particles) -> f64 {
    p.masses_kg.iter().sum()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A target (body 0) at the origin at rest and an impactor (body 1) at 4 R1 along x moving
/// with `v` (m/s); returns the particles and the two masses.
fn pair(v: [f64; 3]) -> (Particles, f64, f64) {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R1, RHO, 10, [0.0; 3], [0.0; 3], 0);
    let m1 = mass(&p);
    lattice_sphere(&mut p, R2, RHO, 7, [4.0 * R1, 0.0, 0.0], v, BODY_ID_STRIDE);
    let m2 = mass(&p) - m1;
    (p, m1, m2)
}

#[test]
fn two_bodies_give_the_regime_their_mutual_orbit_implies() {
    let (_, m1, m2) = pair([0.0; 3]);
    let d = 4.0 * R1;
    let v_esc = (2.0 * G * (m1 + m2) / d).sqrt();
    let v_circ = (G * (m1 + m2) / d).sqrt();
    for (v, regime) in [
        ([2.0 * v_esc, 0.0, 0.0], Regime::HitAndRun),
        ([-0.5 * v_esc, 0.0, 0.0], Regime::GrazeAndMerge),
        ([-2.0 * v_esc, 0.0, 0.0], Regime::Approaching),
        ([0.0, v_circ, 0.0], Regime::Binary),
    ] {
        let (p, m1, m2) = pair(v);
        let b = bound::analyse(&p, &BoundOptions::default());
        let o = outcome::outcome(&p, &b);
        assert_eq!(o.regime, regime, "impactor at {v:?} m/s");
        let s = b.second.as_ref().expect("a second remnant");
        assert!(rel(b.largest.mass_kg, m1) < 1e-12, "{}", b.largest.mass_kg);
        assert!(rel(s.mass_kg, m2) < 1e-12, "{}", s.mass_kg);
        assert!(rel(s.radius_m, R2) < 0.03, "R2 = {}", s.radius_m);
        assert!((b.totals.second_remnant_kg - m2).abs() < 1e-12 * m2);
        assert_eq!(
            b.by_origin[&1].second_remnant_kg,
            b.totals.second_remnant_kg
        );
        let orbit = o.mutual_orbit.unwrap();
        assert!(rel(orbit.separation_m, d) < 1e-9);
        let eps = 0.5 * (v[0] * v[0] + v[1] * v[1]) - G * (m1 + m2) / d;
        assert!(rel(orbit.specific_energy_j_kg, eps) < 1e-9);
        assert_eq!(orbit.bound, eps < 0.0);
        assert!(rel(o.second_over_impactor.unwrap(), 1.0) < 1e-12);
        assert!(rel(o.largest_over_target.unwrap(), 1.0) < 1e-12);
        // The second remnant is neither disc nor escaping material of the largest.
        assert_eq!(b.totals.orbiting_kg, 0.0);
        assert_eq!(b.totals.escaping_kg, 0.0);
    }
}

/// An arm whose particles are friends joins the impactor remnant to the planet in one
/// friends-of-friends clump (as in an impact's first hours); the remnant is found all the
/// same, by the bound-mass analysis and by the regions of `gi phase-plot`.
#[test]
fn an_arm_of_friends_between_the_bodies_does_not_hide_the_second_remnant() {
    let (_, m1, m2) = pair([0.0; 3]);
    let v_esc = (2.0 * G * (m1 + m2) / (4.0 * R1)).sqrt();
    let v = 2.0 * v_esc;
    let (mut p, m1, m2) = pair([v, 0.0, 0.0]);
    let impactor: Vec<usize> = (0..p.len())
        .filter(|&i| p.ids[i] >= BODY_ID_STRIDE)
        .collect();
    // From the planet's surface lattice row to the impactor's, 0.25 km apart where the
    // linking length is 0.5 km, stretched from the planet's velocity to the impactor's.
    let (x0, x1) = (R1 - 0.05e6, 4.0 * R1 - R2 + 0.1e6);
    let steps = ((x1 - x0) / 2.5e5) as usize;
    for k in 0..=steps {
        let f = k as f64 / steps as f64;
        let x = [x0 + f * (x1 - x0), 0.03 * R1, 0.03 * R1];
        push_particle(
            &mut p,
            x,
            [f * v, 0.0, 0.0],
            1e19,
            10.0,
            1e6,
            2 * BODY_ID_STRIDE + k as u64,
            151,
        );
    }
    let clumps = gi_analysis::clumps::friends_of_friends(
        &p.positions_m,
        &p.smoothing_lengths_m,
        &p.masses_kg,
        0.5,
    );
    assert!(
        impactor.iter().all(|&i| clumps.of_particle[i] == 0),
        "the arm must join the bodies for this test to mean anything"
    );
    let b = bound::analyse(&p, &BoundOptions::default());
    let s = b.second.as_ref().expect("a second remnant behind the arm");
    assert!(rel(s.mass_kg, m2) < 3e-3, "{} against {m2}", s.mass_kg);
    assert!(
        rel(b.largest.mass_kg, m1) < 3e-3,
        "{} against {m1}",
        b.largest.mass_kg
    );
    assert!(impactor.iter().all(|&i| b.fates[i] == Fate::SecondRemnant));
    assert_eq!(outcome::outcome(&p, &b).regime, Regime::HitAndRun);
    let r = gi_analysis::regions::find(&p, 0.5).expect("clumps");
    let remnant = r.remnant.expect("the remnant behind the arm");
    assert!(rel(remnant.mass_kg, m2) < 3e-3, "{}", remnant.mass_kg);
    assert!(impactor.iter().all(|i| remnant.members.contains(i)));
    assert!(!r.arm.is_empty(), "the arm's middle lies between them");
}

/// A clump of debris beside a planet is not a second remnant unless it holds together: the
/// impactor-sized lattice of [`pair`], at rest as a whole but its particles flying apart at
/// 20 km/s in scattered directions (its own escape speed is 3.9 km/s), is a friends-of-friends
/// clump that no particle of is bound to. It used to be reported as a second remnant of its
/// full mass with none of its particles classed as one, and the regime followed it.
#[test]
fn a_clump_not_bound_to_itself_is_no_second_remnant() {
    let (mut p, m1, m2) = pair([0.0; 3]);
    let first_of_clump = p.ids.iter().position(|&id| id >= BODY_ID_STRIDE).unwrap();
    let speed = 20e3;
    for (k, i) in (first_of_clump..p.len()).enumerate() {
        // Directions spread over the sphere (a golden-angle spiral).
        let z = 1.0 - 2.0 * ((k as f64 * 0.618_034).fract());
        let phi = k as f64 * 2.399_963;
        let s = (1.0 - z * z).sqrt();
        p.velocities_m_s[i] = [speed * s * phi.cos(), speed * s * phi.sin(), speed * z];
    }
    let clump_escape = (2.0 * G * m2 / R2).sqrt();
    assert!(speed > 5.0 * clump_escape, "{clump_escape} m/s");
    let b = bound::analyse(&p, &BoundOptions::default());
    assert!(b.second.is_none(), "{:?}", b.second);
    assert_eq!(b.totals.second_remnant_kg, 0.0);
    assert!(rel(b.largest.mass_kg, m1) < 1e-12, "{}", b.largest.mass_kg);
    // Every particle of the cloud is classed: orbiting the planet or escaping it.
    let cloud = b.totals.orbiting_kg + b.totals.escaping_kg;
    assert!(rel(cloud, m2) < 1e-12, "{cloud} of {m2} kg");
    let o = outcome::outcome(&p, &b);
    assert!(
        !matches!(
            o.regime,
            Regime::GrazeAndMerge | Regime::HitAndRun | Regime::Binary
        ),
        "{:?}",
        o.regime
    );
}

/// One lattice planet whose particles in the ball of radius 0.5 R1 about (0.4 R1, 0, 0) are
/// the impactor's (merged into it), plus target-origin test particles of total mass
/// `escaping_fraction` × the planet's, flying away at three times the escape speed.
fn merged(escaping_fraction: f64) -> Particles {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R1, RHO, 10, [0.0; 3], [0.0; 3], 0);
    for i in 0..p.len() {
        let x = p.positions_m[i];
        if ((x[0] - 0.4 * R1).powi(2) + x[1] * x[1] + x[2] * x[2]).sqrt() < 0.5 * R1 {
            p.ids[i] += BODY_ID_STRIDE;
        }
    }
    let m = mass(&p);
    let k = 40;
    for j in 0..k {
        let phi = j as f64 * std::f64::consts::TAU / k as f64;
        let r = 10.0 * R1;
        let v = 3.0 * (2.0 * G * m / r).sqrt();
        let dir = [phi.cos(), phi.sin(), 0.0];
        push_particle(
            &mut p,
            dir.map(|c| c * r),
            dir.map(|c| c * v),
            escaping_fraction * m / k as f64,
            10.0,
            1.0,
            1_000_000 + j as u64,
            101,
        );
    }
    p
}

#[test]
fn one_body_regimes_follow_the_escaping_mass() {
    // The impactor is 0.5³ / 1 ≈ 12.5 % of the planet; escaping target material E.
    for (e, regime) in [
        (0.0, Regime::Merger),
        (0.05, Regime::PartialAccretion),
        (0.5, Regime::Erosion),
        (20.0, Regime::SuperCatastrophic),
    ] {
        let p = merged(e);
        let b = bound::analyse(&p, &BoundOptions::default());
        let o = outcome::outcome(&p, &b);
        assert_eq!(o.regime, regime, "escaping fraction {e}");
        assert!(b.second.is_none());
        assert!(rel(o.escaping_fraction, e / (1.0 + e)) < 1e-9 || e == 0.0);
        let mt = o.target_mass_kg.unwrap();
        let expected = b.by_origin[&0].total_kg();
        assert!(rel(mt, expected) < 1e-12);
    }
    // Without the impactor's IDs the target is unknown and so is this regime.
    let mut p = merged(0.5);
    for id in &mut p.ids {
        *id %= BODY_ID_STRIDE;
    }
    let b = bound::analyse(&p, &BoundOptions::default());
    assert_eq!(outcome::outcome(&p, &b).regime, Regime::Undetermined);
}

#[test]
fn spin_period_and_angular_momentum_of_a_rigid_rotator() {
    let omega = std::f64::consts::TAU / (5.0 * 3600.0);
    let mut p = Particles::default();
    lattice_sphere(&mut p, R1, RHO, 10, [0.0; 3], [0.0; 3], 0);
    let mut inertia = 0.0;
    for i in 0..p.len() {
        let x = p.positions_m[i];
        p.velocities_m_s[i] = [-omega * x[1], omega * x[0], 0.0];
        inertia += p.masses_kg[i] * (x[0] * x[0] + x[1] * x[1]);
    }
    let b = bound::analyse(&p, &BoundOptions::default());
    assert!(b.fates.iter().all(|&f| f == Fate::Remnant));
    let o = outcome::outcome(&p, &b);
    let s = o.spin.unwrap();
    assert!(rel(s.period_s, 5.0 * 3600.0) < 1e-9, "{}", s.period_s);
    assert!(s.axis[2] > 1.0 - 1e-12);
    assert!(rel(o.bound_angular_momentum_kg_m2_s, inertia * omega) < 1e-9);
    assert!(
        rel(
            o.total_angular_momentum_l_em,
            inertia * omega / L_EM_KG_M2_S
        ) < 1e-9
    );
}

/// A deterministic velocity jitter in [−a, a) per component.
fn jitter(i: usize, a: f64) -> [f64; 3] {
    let mut s = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    [0; 3].map(|_| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * a
    })
}

#[test]
fn a_warm_surface_planet_at_rest_has_no_disc() {
    // Granite (ρ0 = 2680 kg/m³): a compressed interior at 3000 kg/m³ under a warm, expanded
    // outer tenth of the radius at 1500 kg/m³, ringing at 50 m/s.
    let mut p = Particles::default();
    lattice_sphere(&mut p, R1, RHO, 14, [0.0; 3], [0.0; 3], 0);
    for i in 0..p.len() {
        let x = p.positions_m[i];
        if (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() > 0.9 * R1 {
            p.densities_kg_m3[i] = 1500.0;
        }
        p.velocities_m_s[i] = jitter(i, 50.0);
    }
    let table = MaterialTable::builtin();
    let m = mass(&p);
    let b = bound::analyse(&p, &BoundOptions::default());
    let by = |definition| {
        let opts = DiscOptions {
            definition,
            ..DiscOptions::default()
        };
        disc::analyse(&p, &b, &table, &opts).disc_mass_kg / m
    };
    assert!(
        by(DiscDefinition::Periapsis) < 1e-4,
        "{}",
        by(DiscDefinition::Periapsis)
    );
    // The paper's definition counts the warm layer as disc.
    assert!(
        by(DiscDefinition::Density) > 0.1,
        "{}",
        by(DiscDefinition::Density)
    );
    // The radius reaches the warm layer's top, not the dense interior's.
    assert!(b.largest.radius_m > 0.95 * R1, "R = {}", b.largest.radius_m);

    // The WoMa/SEAGen planet SWIFT users start from (warm surface, ρ_s ≈ 2270 kg/m³).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/swift/til_target_n40.hdf5");
    if !path.exists() {
        skip_loudly(&format!("{} is absent", path.display()));
        return;
    }
    let snap = Snapshot::read(&path).unwrap();
    let a = impact::analyse(&snap, &BoundOptions::default(), &DiscOptions::default());
    let m = mass(&snap.particles);
    assert!(a.disc.disc_mass_kg < 1e-4 * m, "{}", a.disc.disc_mass_kg);
    assert_eq!(a.outcome.regime, Regime::Merger);
}

/// A target planet at rest with a ring of test particles at 3 R1 on circular orbits; the
/// planet's particles with x > `impactor_x` are the impactor's.
fn ringed(impactor_x: f64) -> Particles {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R1, RHO, 10, [0.0; 3], [0.0; 3], 0);
    for i in 0..p.len() {
        if p.positions_m[i][0] > impactor_x {
            p.ids[i] += BODY_ID_STRIDE;
        }
    }
    let m = mass(&p);
    for k in 0..64 {
        let phi = k as f64 * std::f64::consts::TAU / 64.0;
        let (c, s) = (phi.cos(), phi.sin());
        let r = 3.0 * R1;
        let v = (G * m / r).sqrt();
        let material = if k % 4 == 0 { 100 } else { 101 };
        push_particle(
            &mut p,
            [r * c, r * s, 0.0],
            [-v * s, v * c, 0.0],
            1e-6 * m,
            100.0,
            1.0,
            2_000_000 + k,
            material,
        );
    }
    p
}

#[test]
fn composition_sums_to_the_totals_and_dft_compares_disc_with_mantle() {
    let table = MaterialTable::builtin();
    for (impactor_x, expect_zero) in [(f64::INFINITY, true), (0.6 * R1, false)] {
        let p = ringed(impactor_x);
        let b = bound::analyse(&p, &BoundOptions::default());
        let d = disc::analyse(&p, &b, &table, &DiscOptions::default());
        let c = &d.composition;
        let mut all = 0.0;
        for (class, m) in &c.classes {
            let by_material: f64 = m.by_material_kg.values().sum();
            let by_origin: f64 = m.by_origin_kg.values().sum();
            assert!(rel(by_material, m.total_kg) < 1e-12, "{class:?}");
            assert!(rel(by_origin, m.total_kg) < 1e-12, "{class:?}");
            all += m.total_kg;
        }
        assert!(rel(all, mass(&p)) < 1e-12);
        let disc = &c.classes[&Class::Disc];
        assert!(rel(disc.total_kg, d.disc_mass_kg) < 1e-12);
        // A quarter of the ring is iron: the mantle (silicate) part is the rest.
        assert!(rel(disc.mantle_kg, 0.75 * disc.total_kg) < 1e-9);
        assert_eq!(c.disc_impactor_fraction, Some(0.0));
        let planet = &c.classes[&Class::Planet];
        let f_mantle = planet.target_mantle_kg / planet.mantle_kg;
        let dft = c.delta_f_t.unwrap();
        if expect_zero {
            assert_eq!(dft, 0.0);
        } else {
            assert!(
                f_mantle < 0.95,
                "impactor share of the mantle: {}",
                1.0 - f_mantle
            );
            assert!(rel(dft, 1.0 / f_mantle - 1.0) < 1e-12, "{dft}");
        }
    }
}

#[test]
fn a_run_directory_gives_one_row_per_snapshot_in_time_order() {
    let dir = tempfile::tempdir().unwrap();
    let table = MaterialTable::builtin();
    // Snapshot numbers out of time order, to see the rows sorted by time.
    for (k, t) in [(0, 0.0), (1, 7200.0), (2, 3600.0)] {
        let snap = Snapshot::new(t, ringed(f64::INFINITY), &table);
        snap.write(
            &dir.path().join(format!("snap_{k:04}.h5")),
            &Default::default(),
        )
        .unwrap();
    }
    let rows = impact::timeline(
        dir.path(),
        &BoundOptions::default(),
        &DiscOptions::default(),
    )
    .unwrap();
    assert_eq!(rows.len(), 3);
    assert!(rows.windows(2).all(|w| w[0].time_s < w[1].time_s));
    let ring = 64e-6 * mass(&ringed(f64::INFINITY)) / (1.0 + 64e-6);
    for r in &rows {
        assert!(rel(r.disc_mass_kg, ring) < 1e-9, "{}", r.disc_mass_kg);
        assert_eq!(r.regime, Regime::Merger);
    }
    let png = dir.path().join("timeline.png");
    gi_analysis::plot::timeline::draw_timelines(&png, "test", &[("run", &rows)]).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // A snapshot that cannot be read names itself.
    std::fs::write(dir.path().join("snap_0003.h5"), b"not hdf5").unwrap();
    let err = impact::timeline(
        dir.path(),
        &BoundOptions::default(),
        &DiscOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("snap_0003.h5"), "{err}");
}

//! Pictures and regions on constructed snapshots: a slice of a uniform sphere shows its
//! density, a projection conserves its mass, materials are told apart; two separated bodies
//! with material strung between them give planet, remnant and arm.

mod common;

use common::{lattice_sphere, push_particle};
use gi_analysis::regions;
use gi_analysis::render::{render, Axis, Field, View};
use gi_analysis::snapshot::Particles;
use std::path::Path;

const R: f64 = 6.0e6;
const RHO: f64 = 3000.0;

fn sphere() -> Particles {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R, RHO, 12, [0.0; 3], [0.0; 3], 0);
    p
}

fn view(projection: bool, pixels: usize) -> View {
    View {
        axis: Axis::Z,
        projection,
        centre_m: [0.0; 3],
        half_width_m: 1.2 * R,
        pixels,
    }
}

#[test]
fn slice_of_a_uniform_sphere_shows_its_density() {
    let p = sphere();
    let img = render(&p, Field::Density, view(false, 120), Path::new("t.h5")).unwrap();
    let n = img.view.pixels;
    let pixel = 2.0 * img.view.half_width_m / n as f64;
    let mut inner = Vec::new();
    for row in 0..n {
        for col in 0..n {
            let x = -1.2 * R + (col as f64 + 0.5) * pixel;
            let y = 1.2 * R - (row as f64 + 0.5) * pixel;
            let r = (x * x + y * y).sqrt();
            let v = img.values[row * n + col];
            if r < 0.6 * R {
                inner.push(v);
            }
            if r > 1.22 * R {
                assert!(
                    v.is_nan(),
                    "pixel at r = {r:e} m outside every kernel has {v}"
                );
            }
        }
    }
    let mean = inner.iter().sum::<f64>() / inner.len() as f64;
    let worst = inner
        .iter()
        .map(|v| (v - RHO).abs() / RHO)
        .fold(0.0, f64::max);
    assert!(
        ((mean - RHO) / RHO).abs() < 0.01,
        "mean slice density {mean}"
    );
    assert!(worst < 0.05, "slice density deviates by {worst}");
}

#[test]
fn projection_conserves_mass() {
    let p = sphere();
    let img = render(&p, Field::Density, view(true, 200), Path::new("t.h5")).unwrap();
    let pixel = 2.0 * img.view.half_width_m / img.view.pixels as f64;
    let mass: f64 = img
        .values
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| v * pixel * pixel)
        .sum();
    let total: f64 = p.masses_kg.iter().sum();
    assert!(
        ((mass - total) / total).abs() < 0.01,
        "projected {mass:e} kg of {total:e} kg"
    );
    // Mass-weighted mean of a constant field is that constant.
    let u = render(&p, Field::InternalEnergy, view(true, 50), Path::new("t.h5")).unwrap();
    for v in u.values.iter().filter(|v| v.is_finite()) {
        assert!((v - 1e6).abs() < 1e-6 * 1e6);
    }
}

#[test]
fn material_image_tells_materials_apart_and_missing_fields_are_named() {
    let mut p = sphere();
    for i in 0..p.len() {
        if p.positions_m[i][0] > 0.0 {
            p.material_ids[i] = 150;
        }
    }
    let img = render(&p, Field::Material, view(false, 60), Path::new("t.h5")).unwrap();
    let n = img.view.pixels;
    let mid = n / 2 * n;
    assert_eq!(img.values[mid + n / 4], 151.0, "left half is granite");
    assert_eq!(img.values[mid + 3 * n / 4], 150.0, "right half is iron");
    let e = render(&p, Field::Temperature, view(false, 60), Path::new("t.h5")).unwrap_err();
    assert!(e.to_string().contains("Temperatures") && e.to_string().contains("t.h5"));
}

#[test]
fn two_bodies_and_the_arm_between_them() {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R, RHO, 10, [0.0; 3], [0.0; 3], 0);
    let n_planet = p.len();
    let centre = [5.0 * R, 0.0, 0.0];
    lattice_sphere(&mut p, 0.5 * R, RHO, 6, centre, [0.0; 3], 1_000_000);
    let n_both = p.len();
    // An arm: light particles strung between the bodies, too far apart to be friends.
    let mut arm = Vec::new();
    for k in 0..20 {
        let x = [(1.5 + 0.15 * k as f64) * R, 0.1 * R, 0.0];
        arm.push(push_particle(
            &mut p,
            x,
            [0.0; 3],
            1e10,
            10.0,
            1e3,
            2_000_000 + k,
            101,
        ));
    }
    // Off-axis material is not arm.
    let off = push_particle(
        &mut p,
        [2.5 * R, 3.0 * R, 0.0],
        [0.0; 3],
        1e10,
        10.0,
        1e3,
        3_000_000,
        101,
    );
    // A fast particle inside the planet's volume is not bound to it.
    let fast = push_particle(
        &mut p,
        [0.3 * R, 0.0, 0.0],
        [0.0, 1e5, 0.0],
        1.0,
        RHO,
        2.5 * R / 10.0,
        3_000_001,
        101,
    );
    let r = regions::find(&p, 0.5).expect("clumps");
    let remnant = r.remnant.expect("two clumps");
    let mut planet = r.planet.members.clone();
    planet.sort_unstable();
    assert_eq!(
        planet,
        (0..n_planet).collect::<Vec<_>>(),
        "the planet is the first sphere"
    );
    let mut rem = remnant.members.clone();
    rem.sort_unstable();
    assert_eq!(rem, (n_planet..n_both).collect::<Vec<_>>());
    assert!((remnant.centre_m[0] - centre[0]).abs() < 1e-6 * R);
    assert!((remnant.radius_m - 0.5 * R).abs() < 0.05 * R);
    let mut got = r.arm.clone();
    got.sort_unstable();
    assert_eq!(got, arm, "the arm");
    assert!(!r.arm.contains(&off) && !r.planet.members.contains(&fast));
    // `gi render --zoom arm` frames the arm: its centre of mass (the middle of the string of
    // equal particles) and the distance to its ends, not the whole snapshot's.
    let (centre_m, r95) = gi_analysis::render::mass_centre_and_radius(&p, &r.arm, 0.95);
    let middle = 0.5 * (1.5 + 1.5 + 0.15 * 19.0) * R;
    assert!((centre_m[0] - middle).abs() < 1e-9 * R && (centre_m[1] - 0.1 * R).abs() < 1e-9 * R);
    assert!((r95 - 0.15 * 9.5 * R).abs() < 1e-9 * R, "{r95}");
}

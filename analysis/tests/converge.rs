//! Convergence reports on constructed runs: the same planet and disc at three resolutions
//! converge; a finest run whose disc holds twice the mass does not; runs are matched by
//! simulated time and ordered by particle number.

mod common;

use common::{lattice_sphere, push_particle};
use gi_analysis::bound::{BoundOptions, G};
use gi_analysis::converge::{compare, markdown};
use gi_analysis::material::MaterialTable;
use gi_analysis::snapshot::schema::BODY_ID_STRIDE;
use gi_analysis::snapshot::{Particles, Snapshot};

const R: f64 = 6.0e6;

/// A planet on a lattice of `cells` spacings per radius and a ring of 200 disc particles
/// holding `disc_fraction` of the planet's mass.
fn body(cells: i32, disc_fraction: f64) -> Particles {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R, 3000.0, cells, [0.0; 3], [0.0; 3], 0);
    // The same planet mass at every resolution (a cut lattice's mass varies by ~1 %).
    let m = 4.0 / 3.0 * std::f64::consts::PI * R.powi(3) * 3000.0;
    let scale = m / p.masses_kg.iter().sum::<f64>();
    for x in &mut p.masses_kg {
        *x *= scale;
    }
    for k in 0..200 {
        let phi = k as f64 * std::f64::consts::TAU / 200.0;
        let r = 3.0 * R;
        let v = (G * m / r).sqrt();
        push_particle(
            &mut p,
            [r * phi.cos(), r * phi.sin(), 0.0],
            [-v * phi.sin(), v * phi.cos(), 0.0],
            disc_fraction * m / 200.0,
            100.0,
            1.0,
            BODY_ID_STRIDE + k,
            101,
        );
    }
    p
}

fn write_run(dir: &std::path::Path, p: &Particles, times: &[f64]) {
    std::fs::create_dir_all(dir).unwrap();
    for (k, &t) in times.iter().enumerate() {
        Snapshot::new(t, p.clone(), &MaterialTable::builtin())
            .write(&dir.join(format!("snap_{k:04}.h5")), &Default::default())
            .unwrap();
    }
}

#[test]
fn runs_converge_or_not_as_constructed() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c, d) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
        tmp.path().join("d"),
    );
    write_run(&a, &body(8, 0.01), &[0.0, 100.0]);
    write_run(&b, &body(12, 0.01), &[0.0, 100.0, 200.0]);
    write_run(&c, &body(16, 0.01), &[0.0, 100.0]);
    write_run(&d, &body(16, 0.02), &[0.0, 100.0]);
    let opts = BoundOptions::default();
    // Given out of order: sorted by N.
    let reports = compare(&[c.clone(), a.clone(), b.clone()], &opts, 0.005).unwrap();
    assert_eq!(reports.len(), 2, "t = 200 s exists in one run only");
    let r = &reports[1];
    assert_eq!(r.time_s, 100.0);
    assert!(r.runs.windows(2).all(|w| w[0].particles < w[1].particles));
    for v in &r.verdicts {
        if v.quantity.contains("mass") || v.quantity.contains("angular") {
            assert!(v.converged, "{}: {:?}", v.quantity, v.differences);
        }
    }
    let disc = r
        .verdicts
        .iter()
        .find(|v| v.quantity.starts_with("disc mass"))
        .unwrap();
    let m_total = r.runs[2].total_mass_kg;
    assert!((disc.values[2] - 0.01 / 1.01 * m_total).abs() < 1e-6 * m_total);
    let bad = compare(&[a, b, d], &opts, 0.005).unwrap();
    let v = bad[0]
        .verdicts
        .iter()
        .find(|v| v.quantity.starts_with("disc mass"))
        .unwrap();
    assert!(
        !v.converged,
        "a doubled disc must not count as converged: {:?}",
        v.differences
    );
    let md = markdown(&bad, 0.005, &[]);
    assert!(md.contains("**not converged**") && md.contains("| disc mass"));
}

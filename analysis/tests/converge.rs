//! Convergence reports on constructed runs: the same planet and disc at three resolutions
//! differ by no more than the runs resolve; a finest run whose disc holds twice the mass is
//! not converged; runs are matched by simulated time and ordered by particle number. The
//! verdict logic on synthetic values: Richardson's order and extrapolation, the resolution
//! floor, a 15× difference.

mod common;

use common::{lattice_sphere, push_particle};
use gi_analysis::bound::{BoundOptions, G};
use gi_analysis::converge::{compare, judge, markdown, richardson, Verdict};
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
    assert_eq!(r.snapshot_times_s, vec![100.0; 3]);
    for v in &r.verdicts {
        if v.quantity.contains("mass") || v.quantity.contains("angular") {
            assert!(
                matches!(v.verdict, Verdict::Converged | Verdict::AtResolutionLimit),
                "{}: {:?}",
                v.quantity,
                v
            );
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
    assert_eq!(
        v.verdict,
        Verdict::NotConverged,
        "a doubled disc must not count as converged: {v:?}"
    );
    assert!((v.relative_difference.unwrap() - 0.5).abs() < 1e-6, "{v:?}");
    let md = markdown(&bad, 0.005, &[]);
    assert!(md.contains("**not converged**") && md.contains("| disc mass"));
    assert!(md.contains("relative difference, finest two") && md.contains("N = "));
}

/// Q(N) = Q∞ + c N^(−p/3) at three particle numbers of uneven ratios.
fn synthetic(q_inf: f64, c: f64, p: f64, n: [f64; 3]) -> [f64; 3] {
    n.map(|n| q_inf + c * n.powf(-p / 3.0))
}

#[test]
fn richardson_finds_the_order_and_the_limit() {
    let n = [8_808.0, 22_008.0, 100_000.0];
    // (Q∞, c, p, whether the extrapolation's error is within 5 % of Q∞): 0.4 %, 13 %, 97 %.
    for (q_inf, c, p, within) in [
        (6.2e24, -1.0e24, 1.0, true),
        (6.2e24, -3.0e25, 1.0, false),
        (3.0e22, 5.0e25, 2.0, false),
    ] {
        let q = synthetic(q_inf, c, p, n);
        let r = richardson(n, q).unwrap();
        assert!((r.order - p).abs() < 0.1, "p = {p}: found {}", r.order);
        assert!(
            (r.extrapolated - q_inf).abs() <= r.error,
            "Q∞ = {q_inf}: {} ± {}",
            r.extrapolated,
            r.error
        );
        let (_, _, rich, verdict) = judge(&q, &[8_808, 22_008, 100_000], 0.0, true, 0.05);
        assert_eq!(rich.unwrap().order, r.order);
        // The estimate's error decides (the two finest runs differ by 0.2 %, 7.6 %, 76 %).
        let want = if within {
            Verdict::Converged
        } else {
            Verdict::NotConverged
        };
        assert_eq!(verdict, want, "Q∞ = {q_inf}, p = {p}");
    }
    // Differences that change sign, and two equal runs, measure no order.
    assert!(richardson(n, [1.0, 2.0, 1.5]).is_err());
    assert!(richardson(n, [1.0, 1.0, 1.5]).is_err());
}

#[test]
fn verdicts_are_relative_to_the_quantity_and_its_resolution() {
    // The impactor remnant 15× apart at 8,808 and 22,008 particles (particle mass ~5e20 kg):
    // never converged, whatever the tolerance a total-mass normalisation would pass.
    let particle_kg = 6.6e24 / 22_008.0;
    let (rel, diff, rich, v) = judge(
        &[4.4e21, 3.0e20],
        &[8_808, 22_008],
        3.0 * particle_kg,
        true,
        0.05,
    );
    assert_eq!(v, Verdict::NotConverged);
    assert!((rel.unwrap() - (4.4e21 - 3.0e20) / 3.0e20).abs() < 1e-9);
    assert!((diff - 4.1e21).abs() < 1e9);
    assert_eq!(rich.unwrap_err(), "two runs: no order can be measured");
    // A difference of two particle masses with a floor of three: at the resolution limit,
    // even when it is 40 % of the quantity.
    let (_, _, _, v) = judge(
        &[5.0 * particle_kg, 7.0 * particle_kg],
        &[8_808, 22_008],
        3.0 * particle_kg,
        true,
        0.05,
    );
    assert_eq!(v, Verdict::AtResolutionLimit);
    // The same difference above a smaller floor is not converged; a small relative one is.
    let (_, _, _, v) = judge(&[5.0, 7.0], &[8_808, 22_008], 1.0, true, 0.05);
    assert_eq!(v, Verdict::NotConverged);
    let (_, _, _, v) = judge(&[100.0, 101.0], &[8_808, 22_008], 0.5, true, 0.05);
    assert_eq!(v, Verdict::Converged);
    // Too few particles overrides everything.
    let (_, _, _, v) = judge(&[100.0, 101.0], &[8_808, 22_008], 0.5, false, 0.05);
    assert_eq!(v, Verdict::TooFewParticles);
}

/// The impactor remnant's target fraction, and the arm's densest tenth and its mass in
/// Tillotson region IV (the paper's Fig. 10), on two bodies and an arm built to known values.
#[test]
fn the_remnants_make_up_and_the_arms_vapour_are_measured_as_built() {
    let mut p = Particles::default();
    lattice_sphere(&mut p, R, 3000.0, 10, [0.0; 3], [0.0; 3], 0);
    let m1: f64 = p.masses_kg.iter().sum();
    let centre = [4.0 * R, 0.0, 0.0];
    let first_impactor = p.len();
    let v = 2.0 * (2.0 * G * m1 / (4.0 * R)).sqrt();
    lattice_sphere(
        &mut p,
        0.5 * R,
        3000.0,
        7,
        centre,
        [v, 0.0, 0.0],
        BODY_ID_STRIDE,
    );
    let impactor = p.len() - first_impactor;
    // A tenth of the impactor's particles carry target IDs (body 0).
    let from_target = impactor / 10;
    for (k, id) in p.ids[first_impactor..first_impactor + from_target]
        .iter_mut()
        .enumerate()
    {
        *id = 1_000_000 + k as u64;
    }
    // An arm of 20 granite particles too far apart to be friends, densities 10 … 200 kg/m³,
    // every other one vapour (u = 3e7 J/kg ≥ granite's u_s' = 1.8e7) and the rest cold.
    for k in 0..20 {
        let x = [(1.5 + 0.1 * k as f64) * R, 0.05 * R, 0.0];
        let rho = 10.0 * (k + 1) as f64;
        let i = push_particle(
            &mut p,
            x,
            [0.0; 3],
            1e10,
            rho,
            1e3,
            2 * BODY_ID_STRIDE + k,
            151,
        );
        p.internal_energies_j_kg[i] = if k % 2 == 0 { 3e7 } else { 1e6 };
    }
    let snap = Snapshot::new(0.0, p, &MaterialTable::builtin());
    let m = gi_analysis::converge::measure(&snap, &BoundOptions::default());
    assert_eq!(m.impactor_remnant_particles, impactor);
    let expected = from_target as f64 / impactor as f64;
    assert!(
        (m.impactor_remnant_target_fraction - expected).abs() < 1e-12,
        "{} against {expected}",
        m.impactor_remnant_target_fraction
    );
    assert_eq!(m.arm_particles, 20);
    assert!(
        (m.arm_region_iv_fraction - 0.5).abs() < 1e-12,
        "{}",
        m.arm_region_iv_fraction
    );
    // The 90th percentile of 20 values 10 … 200: the 18th, 180 kg/m³.
    assert_eq!(m.arm_density_p90_kg_m3, 180.0);
}

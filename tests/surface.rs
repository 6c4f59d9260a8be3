//! The free-surface density correction at a flat free surface: a particle on the surface of a
//! half-space gets its density back, which the plain estimator (eq. 7) misses by tens of per
//! cent. The paper's estimator (eqs. 3–6) does this for a uniform half-space; gi's linear
//! estimator also where the density falls towards the surface, as it does in a planet.

use gi::kernel::Kernel;
use gi::sph::gather_density;
use gi::sph::surface::{SurfaceCorrection, SurfaceEstimator};

/// A cubic lattice of spacing 1 m filling |x|, |y| ≤ half_width, −depth ≤ z ≤ 0.
fn half_space(half_width: i64, depth: i64) -> Vec<[f64; 3]> {
    let mut x = Vec::new();
    for i in -half_width..=half_width {
        for j in -half_width..=half_width {
            for k in -depth..=0 {
                x.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    x
}

/// (plain, corrected) relative errors of the particle at the surface's centre against the
/// density `expected` there, and whether the particle 6 m down was left alone.
fn surface_errors(
    x: &[[f64; 3]],
    m: &[f64],
    kernel: Kernel,
    estimator: SurfaceEstimator,
    expected: f64,
) -> (f64, f64, bool) {
    let est = gather_density(x, m, None, kernel, 80, Some(estimator));
    let at = |p: [f64; 3]| x.iter().position(|q| *q == p).unwrap();
    let (top, deep) = (at([0.0, 0.0, 0.0]), at([0.0, 0.0, -6.0]));
    (
        est.rho_kg_m3[top] / expected - 1.0,
        est.rho_corrected_kg_m3[top] / expected - 1.0,
        est.rho_corrected_kg_m3[deep] == est.rho_kg_m3[deep],
    )
}

#[test]
fn flat_free_surface_density_is_recovered_by_both_estimators() {
    // Wendland C2 (the default) to 2 %; the cubic spline, stretched to 80 neighbours, to 4 %.
    let x = half_space(9, 12);
    let m = vec![1.0; x.len()];
    for (kernel, tolerance) in [(Kernel::WendlandC2, 0.02), (Kernel::CubicSpline, 0.04)] {
        // The bulk density the same estimator gives deep inside (the kernel's own bias).
        let bulk = gather_density(&x, &m, None, kernel, 80, Some(SurfaceEstimator::Paper))
            .rho_kg_m3[x.iter().position(|q| *q == [0.0, 0.0, -6.0]).unwrap()];
        for estimator in [SurfaceEstimator::Paper, SurfaceEstimator::Linear] {
            let (plain, corrected, deep_untouched) =
                surface_errors(&x, &m, kernel, estimator, bulk);
            println!(
                "{kernel:?} {estimator:?}: surface particle plain {:+.2} %, corrected {:+.2} %",
                100.0 * plain,
                100.0 * corrected
            );
            assert!(plain < -0.2, "{kernel:?}: plain estimator got {plain}");
            assert!(
                corrected.abs() < tolerance,
                "{kernel:?} {estimator:?}: corrected surface density off by {corrected}"
            );
            assert!(deep_untouched, "{kernel:?} {estimator:?} changed the bulk");
        }
    }
}

#[test]
fn linear_estimator_follows_a_density_falling_towards_the_surface() {
    // Masses growing with depth on the unit lattice: ρ(z) = 1 − g z kg/m³ (z ≤ 0), a planet's
    // outer layers in miniature (granite's density rises by ~50 % over the outermost kernel
    // of a 1e5-particle Earth). The surface particle's own density is 1 kg/m³.
    let g = 0.1;
    let x = half_space(9, 12);
    let m: Vec<f64> = x.iter().map(|p| 1.0 - g * p[2]).collect();
    let kernel = Kernel::WendlandC2;
    // Against 1 kg/m³ times the estimator's own bias 6 m down (where ρ = 1.6 kg/m³), as the
    // uniform test compares with the bulk.
    let deep = x.iter().position(|q| *q == [0.0, 0.0, -6.0]).unwrap();
    let bias = gather_density(&x, &m, None, kernel, 80, Some(SurfaceEstimator::Paper)).rho_kg_m3
        [deep]
        / (1.0 + 6.0 * g);
    let (plain, paper, _) = surface_errors(&x, &m, kernel, SurfaceEstimator::Paper, bias);
    let (_, linear, deep_untouched) =
        surface_errors(&x, &m, kernel, SurfaceEstimator::Linear, bias);
    println!(
        "gradient {g}/m (bias {bias:.4}): plain {:+.2} %, paper {:+.2} %, linear {:+.2} %",
        100.0 * plain,
        100.0 * paper,
        100.0 * linear
    );
    assert!(
        linear.abs() < 0.02,
        "linear estimator off by {linear} in a gradient"
    );
    // The paper's estimator reads the gradient as extra emptiness and overshoots.
    assert!(
        paper > 0.05,
        "the paper's estimator should overshoot here: {paper}"
    );
    assert!(deep_untouched);
}

#[test]
fn linear_estimator_falls_back_and_says_so_where_a_line_cannot_fit() {
    // An imbalance no filled half-space gives (the kernel's mass far below the particle, as
    // in a sparse spray) would need a density going negative inside the kernel: the estimator
    // returns the uniform estimate M0 / I0(d) instead and flags it.
    let s = SurfaceCorrection::new(Kernel::WendlandC2, SurfaceEstimator::Linear);
    let (rho, h, m) = (1000.0, 3.0, 1000.0); // spacing (m/ρ)^(1/3) = 1 m, H = 3 m
    let sane = s.linear(rho, 0.15, 0.0, m, h);
    assert!(!sane.fell_back && sane.rho_kg_m3 > rho, "{sane:?}");
    let wild = s.linear(rho, 0.6, 0.0, m, h);
    assert!(wild.fell_back, "{wild:?}");
    assert!(
        wild.rho_kg_m3 > rho && wild.rho_kg_m3 < 2.0 * rho,
        "{wild:?}"
    );
    // A whole kernel (the top neighbour a support radius up) is left at eq. 7.
    let whole = s.linear(rho, 0.02, 1.0, m, h);
    assert!((whole.rho_kg_m3 / rho - 1.0).abs() < 1e-4, "{whole:?}");
}

/// The core–mantle boundary of an iron/granite planet (a 2.6× density jump) is not a free
/// surface: eq. 4 weighs neighbours by mass, so the jump moves a kernel's centre of mass as a
/// cut does, and without the vacuum test the paper's correction fired there (measured at 2e4:
/// interior std 9.2 % against 7.3 % uncorrected, max 31 % against 18 %; with it 7.2 %, 18 %).
/// The interior error with the correction is never above the error without, for both
/// estimators.
#[test]
fn a_material_interface_is_not_corrected_as_a_free_surface() {
    use gi::ic::{generate, quality, IcOptions, Method};
    use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
    let table = gi::eos::MaterialTable::builtin();
    let layers = [("iron", 0.3), ("granite", 0.7)]
        .map(|(m, f)| (table.tillotson(m, "test").unwrap().clone(), f));
    let profile = solve(&PlanetSpec::isentropic(&layers, EARTH_MASS_KG))
        .unwrap()
        .profile;
    let (particles, _) = generate(&profile, &IcOptions::new(Method::Ballic, 20_000)).unwrap();
    let mut snap = gi_analysis::snapshot::Snapshot::new(0.0, particles, &table);
    snap.profile = Some(profile.clone());
    let q = quality::measure(&snap, Kernel::WendlandC2, 80, None).unwrap();
    let boundary = profile.r_m[profile.layer_rows(profile.material_id[0]).end - 1];
    for (name, corrected) in [
        ("paper", &q.paper_corrected),
        ("linear", &q.linear_corrected),
    ] {
        let (off, on) = (q.plain.interior, corrected.interior);
        println!(
            "{name}: interior std {:.3} % (uncorrected {:.3} %), max {:.2} % ({:.2} %)",
            100.0 * on.std,
            100.0 * off.std,
            100.0 * on.max_abs,
            100.0 * off.max_abs
        );
        assert!(
            on.std <= off.std * (1.0 + 1e-9),
            "{name}: {on:?} against {off:?}"
        );
        assert!(
            on.max_abs <= off.max_abs * (1.0 + 1e-9),
            "{name}: {on:?} against {off:?}"
        );
        // The shells on either side of the boundary are left as the plain estimate has them
        // (or moved towards the model).
        for (s_on, s_off) in corrected.shells.iter().zip(&q.plain.shells) {
            if (s_on.r_m / boundary - 1.0).abs() < 0.1 {
                assert!(
                    s_on.delta.mean.abs() <= s_off.delta.mean.abs() + 1e-12,
                    "{name}: shell at {:.0} km: {:+.4} against {:+.4} uncorrected",
                    s_on.r_m / 1e3,
                    s_on.delta.mean,
                    s_off.delta.mean
                );
            }
        }
    }
}

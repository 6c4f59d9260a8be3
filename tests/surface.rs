//! The free-surface density correction (eqs. 3–6) at a flat free surface: a particle on the
//! surface of a uniform half-space gets its bulk density back, which the plain estimator
//! (eq. 7) misses by tens of per cent.

use gi::kernel::Kernel;
use gi::sph::gather_density;

/// A cubic lattice of spacing 1 m filling |x|, |y| ≤ half_width, −depth ≤ z ≤ 0, unit masses.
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

#[test]
fn flat_free_surface_density_is_recovered_by_the_correction() {
    // Wendland C2 (the default) to 2 %; the cubic spline, stretched to 80 neighbours, to 4 %.
    for (kernel, tolerance) in [(Kernel::WendlandC2, 0.02), (Kernel::CubicSpline, 0.04)] {
        let x = half_space(9, 12);
        let m = vec![1.0; x.len()];
        let est = gather_density(&x, &m, kernel, 80);
        let at = |p: [f64; 3]| x.iter().position(|q| *q == p).unwrap();
        let bulk = est.rho_kg_m3[at([0.0, 0.0, -6.0])];
        let top = at([0.0, 0.0, 0.0]);
        let plain = est.rho_kg_m3[top] / bulk - 1.0;
        let corrected = est.rho_corrected_kg_m3[top] / bulk - 1.0;
        println!("{kernel:?}: surface particle plain {:+.2} %, corrected {:+.2} % (bulk {bulk:.4} kg/m³)", 100.0 * plain, 100.0 * corrected);
        assert!(
            plain < -0.2,
            "{kernel:?}: the plain estimator should miss the surface density, got {plain}"
        );
        assert!(
            corrected.abs() < tolerance,
            "{kernel:?}: corrected surface density off by {corrected}"
        );
        // Deep inside, the correction leaves the density alone.
        let deep = at([0.0, 0.0, -6.0]);
        assert_eq!(est.rho_corrected_kg_m3[deep], est.rho_kg_m3[deep]);
    }
}

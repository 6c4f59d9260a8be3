//! Kernels: normalisation, gradients, compact support; the free-surface law of Fig. 3
//! derived from a plane-cut kernel against the paper's coefficients.

use gi::kernel::{cut_kernel, CutMoments, Kernel, SurfaceFit};

#[test]
fn kernels_are_normalised_with_compact_support() {
    for k in Kernel::ALL {
        let h = 2.5;
        let n = 20_000;
        let dr = h / n as f64;
        let integral: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * std::f64::consts::PI * r * r * k.w(r, h) * dr
            })
            .sum();
        assert!((integral - 1.0).abs() < 1e-6, "{k:?}: ∫W dV = {integral}");
        assert_eq!(k.w(h, h), 0.0);
        assert_eq!(k.w(1.5 * h, h), 0.0);
        assert_eq!(k.dw_dr(1.2 * h, h), 0.0);
        assert!(k.w(0.0, h) > k.w(0.3 * h, h));
    }
}

#[test]
fn gradients_match_finite_differences() {
    for k in Kernel::ALL {
        let h = 1.7;
        for i in 1..40 {
            let r = h * i as f64 / 40.0;
            let e = 1e-6 * h;
            let fd = (k.w(r + e, h) - k.w(r - e, h)) / (2.0 * e);
            let an = k.dw_dr(r, h);
            assert!(
                (fd - an).abs() < 1e-6 * k.w(0.0, h) / h,
                "{k:?} r={r}: {an} vs {fd}"
            );
        }
    }
}

#[test]
fn plane_cut_kernel_is_half_filled_through_the_particle() {
    for k in Kernel::ALL {
        let (v, f) = cut_kernel(k, 0.0);
        assert!((v - 0.5).abs() < 1e-4, "{k:?}: v = {v}");
        assert!(f > 0.1 && f < 0.3, "{k:?}: f_imb = {f}");
        let (v_full, f_full) = cut_kernel(k, 1.0);
        assert!(
            (v_full - 1.0).abs() < 1e-4 && f_full < 1e-4,
            "{k:?}: {v_full} {f_full}"
        );
    }
}

#[test]
fn derived_surface_fit_reproduces_the_papers_coefficients() {
    for k in Kernel::ALL {
        let fit = SurfaceFit::derive(k);
        println!(
            "{k:?}: v_fac = {:.5} f_imb + {:.5} for {:.4} < f_imb < {:.4}",
            fit.a, fit.b, fit.f_min, fit.f_max
        );
        // The law is 1 without imbalance, ½ for a plane through the particle.
        assert_eq!(fit.v_fac(0.0), 1.0);
        assert!((fit.v_fac(fit.f_max) - 0.5).abs() < 0.01, "{k:?}");
        if let Some((a, b)) = k.paper_surface_fit() {
            assert!(
                (fit.a / a - 1.0).abs() < 0.02,
                "{k:?}: a = {} vs paper {a}",
                fit.a
            );
            assert!(
                (fit.b / b - 1.0).abs() < 0.01,
                "{k:?}: b = {} vs paper {b}",
                fit.b
            );
        }
    }
}

#[test]
fn cut_moments_agree_with_the_cut_kernel_and_the_whole_one() {
    for k in Kernel::ALL {
        let m = CutMoments::derive(k);
        for d in [0.0, 0.13, 0.5, 0.77] {
            let [i0, i1, _] = m.at(d);
            let (v, f) = cut_kernel(k, d);
            assert!((i0 - v).abs() < 1e-3, "{k:?} d = {d}: I0 {i0} vs v {v}");
            assert!((i1.abs() / i0 - f).abs() < 1e-3, "{k:?} d = {d}: f_imb");
        }
        // Whole kernel: normalised, centred, and I2 = <z²> = ∫ r² W dV / 3 by quadrature.
        let [i0, i1, i2] = m.at(1.0);
        let n = 20_000;
        let r2: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) / n as f64;
                4.0 * std::f64::consts::PI * r.powi(4) * k.w(r, 1.0) / n as f64
            })
            .sum();
        assert!(
            (i0 - 1.0).abs() < 1e-4 && i1.abs() < 1e-6,
            "{k:?}: {i0} {i1}"
        );
        assert!(
            (i2 / (r2 / 3.0) - 1.0).abs() < 1e-3,
            "{k:?}: I2 {i2} vs {}",
            r2 / 3.0
        );
    }
}

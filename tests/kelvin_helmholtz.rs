//! The Kelvin–Helmholtz check of the interface scheme: a shear layer at density ratios of 2
//! and 8 grows at the linear rate of its own profile within 20 % with the evolved density
//! (`tests/common/kelvin_helmholtz.rs` holds the layer and its linear theory;
//! `examples/kelvin_helmholtz.rs` reports every figure, eq. 7's summation density's too,
//! which the test leaves to the example: that run takes about 75 s).

use gi::physics::DensityEstimate;

#[path = "common/kelvin_helmholtz.rs"]
mod kelvin_helmholtz;
use kelvin_helmholtz::{run, Layer};

/// The growth rate over the linear rate, over 2.5 linear e-folding times.
fn growth_over_linear(ratio: f64, density: DensityEstimate) -> f64 {
    let r = run(&Layer::new(ratio, density), 2.5);
    r.growth_per_s() / r.linear_per_s
}

#[test]
fn shear_layers_grow_at_the_linear_rate_with_the_interface_scheme() {
    // Measured: 0.856 at a ratio of 2 and 0.834 at 8 with the evolved density (0.744 at 8
    // with eq. 7's, in the example).
    let evolved_2 = growth_over_linear(2.0, DensityEstimate::Evolved);
    let evolved_8 = growth_over_linear(8.0, DensityEstimate::Evolved);
    for (ratio, g) in [(2, evolved_2), (8, evolved_8)] {
        assert!(
            (g - 1.0).abs() <= 0.2,
            "density ratio {ratio}: growth {g:.3} of the linear rate with the evolved density"
        );
    }
}

//! A Kelvin–Helmholtz shear layer in a periodic box (`tests/common/kelvin_helmholtz.rs`), at
//! density ratios of 2 and 8: the growth rate of the seeded mode against the linear rate of
//! the layer's own profile, with the interface scheme (`density = "evolved"`,
//! `sph::evolved`) and eq. 7's summation density, on Wendland C4 with 200 neighbours; the
//! same with Wendland C2 and 80 neighbours; the interface scheme at ratio 8 at twice the
//! resolution; and the unseeded layer's mode on both kernels.
//!
//! ```sh
//! cargo run --release --example kelvin_helmholtz
//! ```
//!
//! What it measures is in `examples/README.md`.

use gi::kernel::Kernel;
use gi::physics::DensityEstimate;

#[path = "../tests/common/kelvin_helmholtz.rs"]
mod kelvin_helmholtz;
use kelvin_helmholtz::{run, Layer};

/// Linear e-folding times each seeded run covers.
const SPAN: f64 = 2.5;

fn wendland_c2(layer: Layer) -> Layer {
    Layer {
        kernel: Kernel::WendlandC2,
        neighbours: 80,
        ..layer
    }
}

fn report_growth(layer: &Layer) {
    let r = run(layer, SPAN);
    println!(
        "{:?} {} neighbours, {} spacings a wavelength, density ratio {}, {:?}: {} steps; growth {:.3e}/s, linear {:.3e}/s ({:.3} of the vortex sheet's); measured/linear {:.3}",
        layer.kernel,
        layer.neighbours,
        layer.spacings,
        layer.ratio,
        layer.density,
        r.history.len() - 1,
        r.growth_per_s(),
        r.linear_per_s,
        r.linear_per_s / r.sheet_per_s,
        r.growth_per_s() / r.linear_per_s
    );
}

fn report_unseeded(layer: &Layer) {
    let r = run(layer, 3.0);
    let last = r.history.last().expect("a run records its start").1;
    println!(
        "{:?} {} neighbours, density ratio {}, unseeded: the mode's amplitude {:.1e} m at the start, {:.1e} m after 3 linear e-folding times ({:.1e} of a 0.02 V seed's)",
        layer.kernel,
        layer.neighbours,
        layer.ratio,
        r.history[0].1,
        last,
        last / r.reference_amplitude_m
    );
}

fn main() {
    for ratio in [2.0, 8.0] {
        for density in [DensityEstimate::Evolved, DensityEstimate::Summation] {
            report_growth(&Layer::new(ratio, density));
        }
    }
    for ratio in [2.0, 8.0] {
        report_growth(&wendland_c2(Layer::new(ratio, DensityEstimate::Evolved)));
    }
    report_growth(&Layer {
        spacings: 96,
        ..Layer::new(8.0, DensityEstimate::Evolved)
    });
    let unseeded = Layer {
        seed: 0.0,
        ..Layer::new(8.0, DensityEstimate::Evolved)
    };
    report_unseeded(&unseeded);
    report_unseeded(&wendland_c2(unseeded));
}

//! Bracketed root finding: Brent's method from the `roots` crate, with a convergence test
//! relative to the size of x (the crate's default compares x and y against one absolute
//! epsilon, which cannot serve densities, energies and radii at once).

use roots::{find_root_brent, Convergency};

struct Relative {
    rel_x: f64,
    max_iter: usize,
}

impl Convergency<f64> for Relative {
    fn is_root_found(&mut self, y: f64) -> bool {
        y == 0.0
    }

    fn is_converged(&mut self, x1: f64, x2: f64) -> bool {
        (x1 - x2).abs() <= self.rel_x * x1.abs().max(x2.abs())
    }

    fn is_iteration_limit_reached(&mut self, iter: usize) -> bool {
        iter >= self.max_iter
    }
}

/// The root of `f` in [a, b] (f(a) and f(b) of opposite sign), to a relative precision of
/// `rel_x` in x. `None` when the interval does not bracket a root.
pub fn brent(f: impl FnMut(f64) -> f64, a: f64, b: f64, rel_x: f64) -> Option<f64> {
    let mut conv = Relative {
        rel_x,
        max_iter: 200,
    };
    find_root_brent(a, b, f, &mut conv).ok()
}

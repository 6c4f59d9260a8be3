//! SPH kernels in 3-D, written with the compact support radius H (the paper's h is half of
//! it, and its f_imb divides by H): W(r, H) = σ/H³ f(q), q = r/H, zero for q ≥ 1.
//!
//! Cubic spline (Monaghan & Lattanzio 1985) and Wendland C2, C4, C6 (Dehnen & Aly 2012).

use crate::fit::least_squares_line;

/// One of gi's kernels.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    CubicSpline,
    WendlandC2,
    WendlandC4,
    WendlandC6,
}

impl Kernel {
    /// All kernels.
    pub const ALL: [Kernel; 4] = [
        Kernel::CubicSpline,
        Kernel::WendlandC2,
        Kernel::WendlandC4,
        Kernel::WendlandC6,
    ];

    /// Normalisation σ with ∫ W dV = 1 for support radius 1.
    fn sigma(self) -> f64 {
        use std::f64::consts::PI;
        match self {
            Kernel::CubicSpline => 8.0 / PI,
            Kernel::WendlandC2 => 21.0 / (2.0 * PI),
            Kernel::WendlandC4 => 495.0 / (32.0 * PI),
            Kernel::WendlandC6 => 1365.0 / (64.0 * PI),
        }
    }

    /// The shape f(q) for q ≥ 0, zero from q = 1 on: t = 1 − q is clamped at zero rather
    /// than tested, so the hot loops have no branch at the kernel's edge to mispredict.
    #[inline(always)]
    fn shape(self, q: f64) -> f64 {
        let t = (1.0 - q).max(0.0);
        match self {
            Kernel::CubicSpline => {
                if q < 0.5 {
                    1.0 - 6.0 * q * q + 6.0 * q * q * q
                } else {
                    2.0 * t * t * t
                }
            }
            Kernel::WendlandC2 => t.powi(4) * (1.0 + 4.0 * q),
            Kernel::WendlandC4 => t.powi(6) * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q),
            Kernel::WendlandC6 => t.powi(8) * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q),
        }
    }

    /// df/dq for q ≥ 0, zero from q = 1 on (clamped like [`Kernel::shape`]).
    #[inline(always)]
    fn shape_derivative(self, q: f64) -> f64 {
        let t = (1.0 - q).max(0.0);
        match self {
            Kernel::CubicSpline => {
                if q < 0.5 {
                    -12.0 * q + 18.0 * q * q
                } else {
                    -6.0 * t * t
                }
            }
            Kernel::WendlandC2 => -20.0 * q * t.powi(3),
            Kernel::WendlandC4 => -56.0 / 3.0 * q * t.powi(5) * (1.0 + 5.0 * q),
            Kernel::WendlandC6 => -22.0 * q * t.powi(7) * (1.0 + 7.0 * q + 16.0 * q * q),
        }
    }

    /// `f` called with this kernel as a constant in each arm, so that a lane loop inside `f`
    /// is compiled once per kernel with no branch on the kind per pair.
    #[inline(always)]
    pub fn with_constant_kind<T>(self, f: impl Fn(Kernel) -> T) -> T {
        match self {
            Kernel::CubicSpline => f(Kernel::CubicSpline),
            Kernel::WendlandC2 => f(Kernel::WendlandC2),
            Kernel::WendlandC4 => f(Kernel::WendlandC4),
            Kernel::WendlandC6 => f(Kernel::WendlandC6),
        }
    }

    /// W(r, H) in m⁻³.
    #[inline]
    pub fn w(self, r: f64, h_support: f64) -> f64 {
        self.at_support(h_support).w(r)
    }

    /// ∂W/∂r (m⁻⁴).
    #[inline]
    pub fn dw_dr(self, r: f64, h_support: f64) -> f64 {
        self.at_support(h_support).dw_dr(r)
    }

    /// The kernel at one support radius H (m), its factors 1/H, σ/H³ and σ/H⁴ computed once:
    /// the form the hot loops evaluate, a multiply instead of two divisions per pair.
    #[inline]
    pub fn at_support(self, h_support: f64) -> ScaledKernel {
        let inv_h = 1.0 / h_support;
        let w_norm = self.sigma() * inv_h * inv_h * inv_h;
        ScaledKernel {
            kernel: self,
            inv_h,
            w_norm,
            dw_norm: w_norm * inv_h,
        }
    }

    /// The paper's fitted free-surface coefficients (a, b) of v_fac = a f_imb + b (Fig. 3),
    /// where it gives them.
    pub fn paper_surface_fit(self) -> Option<(f64, f64)> {
        match self {
            Kernel::WendlandC2 => Some((-2.52444, 1.0259)),
            Kernel::CubicSpline => Some((-2.39701, 1.02918)),
            _ => None,
        }
    }
}

/// A kernel at a fixed support radius (see [`Kernel::at_support`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaledKernel {
    kernel: Kernel,
    /// 1/H (m⁻¹).
    inv_h: f64,
    /// σ/H³ (m⁻³) and σ/H⁴ (m⁻⁴).
    w_norm: f64,
    dw_norm: f64,
}

impl ScaledKernel {
    /// W(r) in m⁻³.
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        self.w_norm * self.kernel.shape(r * self.inv_h)
    }

    /// ∂W/∂r (m⁻⁴).
    #[inline]
    pub fn dw_dr(&self, r: f64) -> f64 {
        self.dw_norm * self.kernel.shape_derivative(r * self.inv_h)
    }
}

/// How many pairs (SPH) or nodes (gravity) the hot loops evaluate side by side: four f64
/// lanes, one AVX2 register.
pub const LANES: usize = 4;

/// [`LANES`] values side by side.
pub type Lanes = [f64; LANES];

/// [`LANES`] kernels of one kind, each at its own support radius, side by side (the lane form
/// of [`ScaledKernel`]). Zeroed lanes give W = ∂W/∂r = 0 at every r: padding.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ScaledKernels {
    inv_h: Lanes,
    w_norm: Lanes,
    dw_norm: Lanes,
}

impl ScaledKernels {
    /// Every lane at `k`'s support radius.
    pub fn splat(k: &ScaledKernel) -> Self {
        ScaledKernels {
            inv_h: [k.inv_h; LANES],
            w_norm: [k.w_norm; LANES],
            dw_norm: [k.dw_norm; LANES],
        }
    }

    /// Lane `l` takes `k`'s support radius.
    #[inline(always)]
    pub fn set(&mut self, l: usize, k: &ScaledKernel) {
        self.inv_h[l] = k.inv_h;
        self.w_norm[l] = k.w_norm;
        self.dw_norm[l] = k.dw_norm;
    }

    /// Zeroes lane `l`: W = ∂W/∂r = 0 there at every r (padding).
    #[inline(always)]
    pub fn clear(&mut self, l: usize) {
        self.inv_h[l] = 0.0;
        self.w_norm[l] = 0.0;
        self.dw_norm[l] = 0.0;
    }

    /// W(r) (m⁻³) of lane l at r[l], for kernels of kind `kind` (as [`ScaledKernel::w`]).
    #[inline(always)]
    pub fn w(&self, kind: Kernel, r: &Lanes) -> Lanes {
        let mut w = [0.0; LANES];
        for l in 0..LANES {
            w[l] = self.w_norm[l] * kind.shape(r[l] * self.inv_h[l]);
        }
        w
    }

    /// ∂W/∂r (m⁻⁴) of lane l at r[l] (as [`ScaledKernel::dw_dr`]).
    #[inline(always)]
    pub fn dw_dr(&self, kind: Kernel, r: &Lanes) -> Lanes {
        let mut dw = [0.0; LANES];
        for l in 0..LANES {
            dw[l] = self.dw_norm[l] * kind.shape_derivative(r[l] * self.inv_h[l]);
        }
        dw
    }
}

/// Slab weights A(z) = 2π ∫_{|z|}^{1} W(r) r dr of a unit-support kernel at the midpoints of
/// `NZ` slabs spanning −1 < z < 1: the kernel's weight per unit height.
const NZ: usize = 4000;

fn slab_weights(kernel: Kernel) -> Vec<f64> {
    const NR: usize = 400;
    (0..NZ)
        .map(|k| {
            let z = -1.0 + (k as f64 + 0.5) * 2.0 / NZ as f64;
            let lo = z.abs();
            let dr = (1.0 - lo) / NR as f64;
            std::f64::consts::TAU
                * (0..NR)
                    .map(|i| {
                        let r = lo + (i as f64 + 0.5) * dr;
                        kernel.w(r, 1.0) * r * dr
                    })
                    .sum::<f64>()
        })
        .collect()
}

/// (v, f_imb) for a plane at `d` from the slab weights.
fn cut_from_slabs(slabs: &[f64], d: f64) -> (f64, f64) {
    let dz = 2.0 / NZ as f64;
    let (mut v, mut moment) = (0.0, 0.0);
    for (k, a) in slabs.iter().enumerate() {
        let z = -1.0 + (k as f64 + 0.5) * dz;
        if z > d {
            break;
        }
        v += a * dz;
        moment += z * a * dz;
    }
    (v, if v > 0.0 { moment.abs() / v } else { 0.0 })
}

/// The continuum kernel cut by a plane at signed distance `d` (in units of H) from the
/// particle, the material filling the side z < d: (v, f_imb), where v = ∫ W dV over the
/// filled side (the kernel's volume fraction, `v_fac` of eqs. 3–6) and
/// f_imb = |∫ z W dV| / (H v) (eq. 4 in the continuum). Midpoint quadrature in z of the slab
/// weights.
pub fn cut_kernel(kernel: Kernel, d: f64) -> (f64, f64) {
    cut_from_slabs(&slab_weights(kernel), d)
}

/// Moments of a unit-support kernel cut by a plane at height d above the particle (the
/// material filling z < d, z along the outward normal): I_k(d) = ∫_{z<d} z^k W dV for
/// k = 0, 1, 2, tabulated for 0 ≤ d ≤ 1 from the slab weights. They turn the masses and
/// first moment a particle's kernel holds into a density at the particle that is exact for a
/// density varying linearly across a plane surface (see `sph::surface`).
#[derive(Debug, Clone, PartialEq)]
pub struct CutMoments {
    /// [I0, I1, I2] at d = k / (len − 1).
    table: Vec<[f64; 3]>,
}

impl CutMoments {
    pub fn derive(kernel: Kernel) -> CutMoments {
        let slabs = slab_weights(kernel);
        let dz = 2.0 / NZ as f64;
        let mut sums = [0.0; 3];
        // Slab k ends at z = −1 + (k + 1) dz; the upper half ends at d = 0, dz, …, 1.
        let mut table = Vec::with_capacity(NZ / 2 + 1);
        for (k, a) in slabs.iter().enumerate() {
            let z = -1.0 + (k as f64 + 0.5) * dz;
            sums[0] += a * dz;
            sums[1] += z * a * dz;
            sums[2] += z * z * a * dz;
            if k + 1 >= NZ / 2 {
                table.push(sums);
            }
        }
        CutMoments { table }
    }

    /// [I0, I1, I2] at height d (units of H), linearly interpolated; d is taken to [0, 1]
    /// (above 1 the kernel is whole).
    pub fn at(&self, d: f64) -> [f64; 3] {
        let last = self.table.len() - 1;
        let t = d.clamp(0.0, 1.0) * last as f64;
        let k = (t as usize).min(last - 1);
        let w = t - k as f64;
        let (lo, hi) = (self.table[k], self.table[k + 1]);
        [0, 1, 2].map(|c| lo[c] + w * (hi[c] - lo[c]))
    }
}

/// The linear law v_fac = a f_imb + b and the range of f_imb over which it was fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceFit {
    pub a: f64,
    pub b: f64,
    /// f_imb below which v_fac = 1 (the fitted line reaches 1 there).
    pub f_min: f64,
    /// f_imb above which v_fac is held at its value there (a plane through the particle).
    pub f_max: f64,
}

/// Largest deviation (in v_fac) allowed between the fitted line and the computed curve.
pub const SURFACE_FIT_TOLERANCE: f64 = 0.005;

impl SurfaceFit {
    /// Derives the law from the computed (f_imb, v_fac) curve of a kernel cut by a plane
    /// (the paper's Fig. 3): planes from d = 0 (through the particle, the largest imbalance a
    /// flat free surface gives, v = ½) inwards to d = d_fit, with d_fit the deepest plane for
    /// which the least-squares line stays within [`SURFACE_FIT_TOLERANCE`] of the curve.
    pub fn derive(kernel: Kernel) -> SurfaceFit {
        let slabs = slab_weights(kernel);
        let curve = |d_fit: f64| -> Vec<(f64, f64)> {
            (0..=40)
                .map(|i| {
                    let (v, f) = cut_from_slabs(&slabs, d_fit * i as f64 / 40.0);
                    (f, v)
                })
                .collect()
        };
        let mut best = None;
        for step in 1..=18 {
            let d_fit = 0.05 * step as f64;
            let pts = curve(d_fit);
            let (a, b) = least_squares_line(&pts).expect("the cut curve has distinct imbalances");
            let worst = pts
                .iter()
                .map(|&(f, v)| (a * f + b - v).abs())
                .fold(0.0, f64::max);
            if worst > SURFACE_FIT_TOLERANCE {
                break;
            }
            best = Some((a, b, pts[0].0));
        }
        let (a, b, f_max) = best.expect("the first slab of the curve is linear to tolerance");
        SurfaceFit {
            a,
            b,
            f_min: ((1.0 - b) / a).max(0.0),
            f_max,
        }
    }

    /// v_fac for an imbalance f_imb: 1 below the range, the line inside it, and the line's
    /// value at f_max above it.
    pub fn v_fac(&self, f_imb: f64) -> f64 {
        let f = f_imb.min(self.f_max);
        (self.a * f + self.b).min(1.0)
    }
}

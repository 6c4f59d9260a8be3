//! The free-surface density correction: the paper's (eqs. 3–6) and gi's linear extension.
//!
//! A particle near vacuum has a kernel only partly filled, so eq. 7 underestimates its
//! density. The paper divides by the filled fraction v_fac read off the mass imbalance f_imb
//! through the line fitted to Fig. 3. Inside a planet the density also rises inwards across
//! the kernel, and that gradient moves the kernel's centre of mass as a cut does: f_imb is
//! inflated and the outermost shells of a BALLIC planet come out too dense (the
//! overcorrection the paper notes under Fig. 4).
//!
//! The linear estimator separates the two. The surface is put half a particle spacing above
//! the highest neighbour along the imbalance direction n (a geometric statement, blind to the
//! density), which fixes the cut height d; then the kernel's mass M0 = Σ m_j W_ij and first
//! moment M1 = Σ m_j W_ij n·(r_j − r_i)/H are matched by a density ρ_i + G z varying linearly
//! across the cut kernel, z = n·(r − r_i)/H:
//!   M0 = ρ_i I0(d) + G I1(d),  M1 = ρ_i I1(d) + G I2(d),
//! with I_k the kernel's moments over the filled side ([`CutMoments`]). A whole kernel (d ≥ 1)
//! has I1 = 0 and returns eq. 7 unchanged, so the interior is never touched; a uniform
//! half-space returns its density for any d.

use crate::kernel::{CutMoments, Kernel, SurfaceFit};
use serde::{Deserialize, Serialize};

/// Which free-surface estimator corrects the density.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceEstimator {
    /// Eqs. 3–6: ρ / v_fac(f_imb) with the line fitted to the plane-cut kernel (Fig. 3).
    Paper,
    /// A geometric surface and a density linear across it (this module's notes).
    Linear,
}

/// A surface estimator ready to use with one kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceCorrection {
    pub estimator: SurfaceEstimator,
    /// The fitted line of Fig. 3; its lower end f_min is also where both estimators start
    /// (below it an imbalance is noise, as the paper argues).
    pub fit: SurfaceFit,
    moments: CutMoments,
}

/// The linear estimator's answer for one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSurface {
    /// ρ_i (kg/m³).
    pub rho_kg_m3: f64,
    /// True when the fitted line would make the density negative somewhere in the kernel
    /// (a sparse, irregular neighbourhood): the uniform estimate M0 / I0(d) is used instead.
    pub fell_back: bool,
}

/// Most fixed-point iterations of the spacing s = (m/ρ)^(1/3) that places the surface; they
/// stop earlier once a step moves ρ by less than 1e-9 of itself.
const SPACING_ITERATIONS: usize = 8;

impl SurfaceCorrection {
    pub fn new(kernel: Kernel, estimator: SurfaceEstimator) -> SurfaceCorrection {
        SurfaceCorrection {
            estimator,
            fit: SurfaceFit::derive(kernel),
            moments: CutMoments::derive(kernel),
        }
    }

    /// True when a particle with imbalance `f_imb` is corrected at all.
    pub fn applies(&self, f_imb: f64) -> bool {
        f_imb > self.fit.f_min
    }

    /// The paper's corrected density (eq. 6) from the plain one (kg/m³).
    pub fn paper(&self, rho_kg_m3: f64, f_imb: f64) -> f64 {
        rho_kg_m3 / self.fit.v_fac(f_imb)
    }

    /// Whether a kernel that holds another material besides the particle's own reaches
    /// vacuum, so that its imbalance may be a free surface's: the gap between its highest
    /// neighbour along the imbalance, `top` (units of H), and its edge exceeds one particle
    /// spacing s = (m/ρ)^(1/3). Eq. 4 weighs neighbours by mass, so the density jump between
    /// two materials moves the kernel's centre of mass as a cut does; a filled kernel has a
    /// neighbour within a spacing of its edge in every direction. Without this test the
    /// paper's correction read a core–mantle boundary as a free surface (measured: the
    /// mantle's first shell of an iron/granite planet at 2e4 went from +17.7 % to +21.0 %,
    /// `gi ic-quality`). A kernel of one material is corrected as the paper does, by f_imb
    /// alone, so that ρ_c stays a differentiable function of the positions there (the
    /// variational force is its exact gradient).
    pub fn reaches_vacuum(top: f64, mass_kg: f64, rho_kg_m3: f64, h_m: f64) -> bool {
        top + (mass_kg / rho_kg_m3).cbrt() / h_m < 1.0
    }

    /// The linear estimator from the plain density `rho_kg_m3` (M0), the imbalance `f_imb`
    /// (eq. 4, so M1 = −f_imb M0), the height `top` of the highest neighbour along the
    /// imbalance (units of H, ≥ 0: the particle itself counts), the particle's mass (kg) and
    /// its support radius H (m).
    pub fn linear(
        &self,
        rho_kg_m3: f64,
        f_imb: f64,
        top: f64,
        mass_kg: f64,
        h_m: f64,
    ) -> LinearSurface {
        let (m0, m1) = (rho_kg_m3, -f_imb * rho_kg_m3);
        let cut_at = |rho: f64| top + 0.5 * (mass_kg / rho).cbrt() / h_m;
        let uniform = |d: f64| m0 / self.moments.at(d)[0];
        let mut rho = uniform(cut_at(m0));
        for _ in 0..SPACING_ITERATIONS {
            let d = cut_at(rho);
            if d >= 1.0 {
                // No surface inside the kernel: eq. 7 as it stands (I1 = 0).
                return LinearSurface {
                    rho_kg_m3: m0,
                    fell_back: false,
                };
            }
            let [i0, i1, i2] = self.moments.at(d);
            let det = i0 * i2 - i1 * i1;
            let rho_i = (m0 * i2 - m1 * i1) / det;
            let slope = (i0 * m1 - i1 * m0) / det;
            // ρ_i + G z ≥ 0 over the filled side −1 ≤ z ≤ d.
            let lowest = rho_i + slope.min(0.0) * d - slope.max(0.0);
            if !(det > 0.0 && rho_i > 0.0 && lowest >= 0.0) {
                return LinearSurface {
                    rho_kg_m3: uniform(d),
                    fell_back: true,
                };
            }
            let converged = (rho_i - rho).abs() <= 1e-9 * rho;
            rho = rho_i;
            if converged {
                break;
            }
        }
        LinearSurface {
            rho_kg_m3: rho,
            fell_back: false,
        }
    }
}

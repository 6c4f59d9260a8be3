//! The physics a run includes, defined once: the `[physics]` table of a scene deserialises
//! into [`Physics`], the engine runs with it, and `gi cost` varies any of its keys by TOML
//! path (`physics.opening_angle`). Every key carries its unit in its name; every effect can
//! be switched off, and what is off is never computed.
//!
//! The effects the engine asks about come out as `Option`s ([`Physics::viscosity`],
//! [`Physics::surface_correction`], [`Physics::gravity_solver`]): `None` is the effect
//! switched off. Gravity follows REBOUND's runtime `<concept>_<variant>` with an explicit
//! `"none"`.

use crate::gravity::DEFAULT_OPENING_ANGLE;
use crate::kernel::Kernel;
use crate::sph::forces::Viscosity;
use crate::sph::surface::SurfaceEstimator;
use crate::tree::PeriodicBox;
use serde::{Deserialize, Serialize};

/// How self-gravity is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Gravity {
    /// Barnes–Hut tree with quadrupoles at the opening angle `opening_angle`.
    Tree,
    /// The fast multipole method on the same tree (`gravity::mutual`): node pairs under
    /// `opening_angle` interact mutually, so momentum is conserved to round-off.
    Fmm,
    /// Direct summation: exact and symmetric (momentum to round-off), O(N²).
    Direct,
    /// No self-gravity.
    None,
}

/// The gravity solver the engine runs, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GravitySolver {
    /// Barnes–Hut tree at opening angle θ, and with a relative force error ε where the
    /// error-controlled criterion is on ([`crate::gravity::RelativeError`]).
    Tree { theta: f64, tolerance: Option<f64> },
    /// The fast multipole method at opening angle θ (of the two nodes' summed extents over
    /// their distance).
    Fmm { theta: f64 },
    /// Direct summation.
    Direct,
}

/// How the internal energy evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyScheme {
    /// Classic SPH: u is integrated with the full du/dt (pressure work and viscous heating).
    Classic,
    /// ISPH (the paper's §4): u moves along the particle's isentrope as its density changes,
    /// and only viscous heating moves it to another isentrope; it cannot fall below the cold
    /// curve.
    Isph,
}

/// What becomes of a classic-SPH particle whose kick leaves its internal energy below a
/// floor. Classic SPH's energy equation does not keep u on the material's isentropes, so
/// recompressed or re-expanded material can reach states below the cold curve and then
/// negative u, where the run stops (the paper's §1 crash, which ISPH cannot reach). A floor
/// lets such a run go on; every raise is counted and its energy booked (`log.csv`'s
/// `energy_floor_events` and `energy_floor_added_j`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyFloor {
    /// No floor: a negative u stops the run, naming the particle.
    None,
    /// u is raised to 0 J/kg, the edge of the EOS's domain: the least that lets the run go on.
    Zero,
    /// u is raised to the material's cold curve u_c(ρ) at the particle's density from its
    /// last evaluation: no state below zero temperature.
    ColdCurve,
}

/// How ISPH moves a particle that viscosity heats in a step to another isentrope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IsphRelabel {
    /// By the viscous heat alone (the paper's §4).
    Heat,
    /// So that its u changes over the step by the pressure force's work and the heat, as
    /// classic SPH's energy equation has it (`engine::scheme`'s ISPH module doc); with a force
    /// whose work is what the isentropes take only (`pressure_force = "variational"` or
    /// `density = "evolved"`).
    Work,
}

/// How the pressure force is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureForce {
    /// The symmetric equations of the paper (eqs. 8–10), with W̄_ij.
    Symmetric,
    /// ISPH only: the exact gradient of the energy the isentropes assign
    /// ([`crate::sph::variational`]), so that ISPH conserves energy through shocks.
    Variational,
}

/// How each particle's density is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum DensityEstimate {
    /// Eq. 7: the kernel sum over the neighbours, with the free-surface correction when it is
    /// on.
    Summation,
    /// The interface scheme ([`crate::sph::evolved`]): integrated by the continuity equation
    /// from each particle's initial density, with the pressure force conservative with it.
    /// Sharp at material interfaces and free surfaces; the free-surface correction does not
    /// apply.
    Evolved,
}

/// Which Courant condition limits each particle's step (with the courant factor C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CourantCondition {
    /// Monaghan (1992), the paper's: Δt = C h / (c + 1.2(α c + β max_j μ_ij)), h = H/2.
    Viscous,
    /// Monaghan (1997): Δt = C H / max_j v_sig,ij with the signal velocity
    /// v_sig,ij = c_i + c_j − K min(0, v_ij·r̂_ij), K the physics' `courant_approach_weight`
    /// (SWIFT's form has K = 3, and its CFL number 0.2 is C = 0.4 here).
    SignalVelocity,
}

/// The gravitational softening length (support radius, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Softening {
    /// This fraction of each particle's kernel support H.
    TiedToSmoothingLength(f64),
    /// The same length (m) for every particle: a run without hydro then needs no smoothing
    /// lengths at all.
    Fixed(f64),
}

impl Softening {
    /// The softening support (m) of a particle of kernel support `h_m` (m).
    pub fn length(self, h_m: f64) -> f64 {
        match self {
            Softening::TiedToSmoothingLength(f) => f * h_m,
            Softening::Fixed(eps) => eps,
        }
    }
}

/// The physical effects of a run, each a runtime choice (the scene's `[physics]` table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    /// "tree", "fmm", "direct" or "none".
    pub gravity: Gravity,
    /// Tree opening angle θ (radians of the cell's size over its distance); with
    /// `gravity_tolerance`, the cap on a node's size beside the error criterion.
    pub opening_angle: f64,
    /// The relative force error ε (dimensionless) a node taken whole may bring, against the
    /// particle's gravitational acceleration at its last evaluation (Salmon & Warren's
    /// bound, as SWIFT's adaptive opening criterion and Gadget-2's relative one use it;
    /// `gravity::RelativeError`); absent = θ alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity_tolerance: Option<f64>,
    /// Softening support as a fraction of each particle's kernel support H ...
    pub softening_fraction_of_h: f64,
    /// ... or one fixed softening support for all particles (m), overriding the fraction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub softening_m: Option<f64>,
    /// Pressure forces and pressure work (SPH).
    pub hydro: bool,
    /// Monaghan artificial viscosity, with coefficients α and β.
    pub viscosity: bool,
    pub viscosity_alpha: f64,
    pub viscosity_beta: f64,
    /// The Balsara switch on the viscosity.
    pub balsara: bool,
    /// The free-surface density correction ...
    pub surface_correction: bool,
    /// ... by "linear" (gi's, see `sph::surface`) or "paper" (eqs. 3–6).
    pub surface_estimator: SurfaceEstimator,
    /// "classic" (du/dt) or "isph" (u along isentropes, §4).
    pub energy: EnergyScheme,
    /// Classic SPH: "none", "zero" or "cold_curve" ([`EnergyFloor`]).
    pub energy_floor: EnergyFloor,
    /// "symmetric" (eqs. 8–10) or, with ISPH, "variational".
    pub pressure_force: PressureForce,
    /// ISPH: "heat" (the paper's) or "work" ([`IsphRelabel`]).
    pub isph_relabel: IsphRelabel,
    /// "summation" (eq. 7) or "evolved" (the interface scheme, `sph::evolved`).
    pub density: DensityEstimate,
    /// "wendland_c2", "wendland_c4", "wendland_c6" or "cubic_spline".
    pub kernel: Kernel,
    /// Neighbours inside each support radius, the particle included.
    pub neighbours: usize,
    /// Courant factor C.
    pub courant: f64,
    /// "viscous" (Monaghan 1992, the paper's) or "signal_velocity" (Monaghan 1997).
    pub courant_condition: CourantCondition,
    /// With the signal-velocity condition: the weight K of an approaching pair's speed in
    /// its signal velocity. K = 3 (Monaghan 1997, SWIFT) keeps the steps stable; the
    /// default 10 gives a strong shock about the steps of the paper's viscous condition
    /// (whose α c and β μ terms both grow with the approach speed there), so that the
    /// heating is integrated as accurately, while a quiet region keeps the signal
    /// velocity's 2.8× longer steps (`examples/cost/README.md`).
    pub courant_approach_weight: f64,
    /// With the variational force: each particle's Courant step divided by √s, s the
    /// stiffness of its density correction ([`crate::sph::variational::SupportTerms::stiffness`]).
    pub courant_stiffness: bool,
    /// Acceleration time-step factor η.
    pub accel_eta: f64,
    /// Velocity damping timescale τ (s) for relaxation runs: v ← v e^(−Δt/τ) at each kick;
    /// absent = no damping.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_timescale_s: Option<f64>,
    /// The edges (m) of a periodic box [0, L_x) × [0, L_y) × [0, L_z) the particles live in,
    /// its opposite faces joined (hydrodynamic tests; needs gravity = "none"); absent = open
    /// space.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub periodic_box_m: Option<[f64; 3]>,
}

impl Default for Physics {
    fn default() -> Self {
        let v = Viscosity::default();
        Physics {
            gravity: Gravity::Tree,
            opening_angle: DEFAULT_OPENING_ANGLE,
            gravity_tolerance: None,
            softening_fraction_of_h: 0.5,
            softening_m: None,
            hydro: true,
            viscosity: true,
            viscosity_alpha: v.alpha,
            viscosity_beta: v.beta,
            balsara: v.balsara,
            surface_correction: true,
            surface_estimator: SurfaceEstimator::Paper,
            energy: EnergyScheme::Classic,
            energy_floor: EnergyFloor::None,
            pressure_force: PressureForce::Symmetric,
            isph_relabel: IsphRelabel::Heat,
            density: DensityEstimate::Summation,
            kernel: Kernel::WendlandC2,
            neighbours: 80,
            courant: 0.3,
            courant_condition: CourantCondition::Viscous,
            courant_approach_weight: 10.0,
            courant_stiffness: false,
            accel_eta: 0.3,
            damping_timescale_s: None,
            periodic_box_m: None,
        }
    }
}

/// A physics setting that cannot be run: the key (as in the scene's `[physics]` table) and
/// why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("physics.{key}: {message}")]
pub struct PhysicsError {
    pub key: &'static str,
    pub message: String,
}

impl Physics {
    /// The gravity solver, or `None` without self-gravity.
    pub fn gravity_solver(&self) -> Option<GravitySolver> {
        match self.gravity {
            Gravity::Tree => Some(GravitySolver::Tree {
                theta: self.opening_angle,
                tolerance: self.gravity_tolerance,
            }),
            Gravity::Fmm => Some(GravitySolver::Fmm {
                theta: self.opening_angle,
            }),
            Gravity::Direct => Some(GravitySolver::Direct),
            Gravity::None => None,
        }
    }

    /// The artificial viscosity, or `None` when it is off.
    pub fn viscosity(&self) -> Option<Viscosity> {
        self.viscosity.then_some(Viscosity {
            alpha: self.viscosity_alpha,
            beta: self.viscosity_beta,
            balsara: self.balsara,
        })
    }

    /// Whether the Balsara switch scales the viscosity: asked for, with a viscosity to scale.
    pub fn balsara_switch(&self) -> bool {
        self.viscosity().is_some_and(|v| v.balsara)
    }

    /// The free-surface estimator that corrects the density the EOS reads, or `None` when
    /// the EOS reads the plain SPH density (no correction, or no hydro to read it) or an
    /// evolved one (which has no kernel deficit to correct).
    pub fn surface_correction(&self) -> Option<SurfaceEstimator> {
        (self.hydro && self.surface_correction && !self.evolved_density())
            .then_some(self.surface_estimator)
    }

    /// Whether the density is evolved by the continuity equation (the interface scheme).
    pub fn evolved_density(&self) -> bool {
        self.hydro && self.density == DensityEstimate::Evolved
    }

    /// The periodic box, or `None` in open space (an invalid box is refused by
    /// [`Physics::check`]).
    pub fn periodic_box(&self) -> Option<PeriodicBox> {
        self.periodic_box_m.and_then(|l| PeriodicBox::new(l).ok())
    }

    /// The gravitational softening.
    pub fn softening(&self) -> Softening {
        match self.softening_m {
            Some(e) => Softening::Fixed(e),
            None => Softening::TiedToSmoothingLength(self.softening_fraction_of_h),
        }
    }

    /// Checks that every value can be run: the one place physics settings are validated,
    /// for scenes and for any caller of the engine.
    pub fn check(&self) -> Result<(), PhysicsError> {
        let err = |key, message: String| Err(PhysicsError { key, message });
        let positive = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                err(key, format!("must be finite and > 0, got {v}"))
            }
        };
        positive("opening_angle", self.opening_angle)?;
        if self.opening_angle > 1.2 {
            return err(
                "opening_angle",
                format!(
                    "θ = {} is too large for meaningful forces (≤ 1.2)",
                    self.opening_angle
                ),
            );
        }
        if let Some(tolerance) = self.gravity_tolerance {
            positive("gravity_tolerance", tolerance)?;
            if self.gravity != Gravity::Tree {
                return err(
                    "gravity_tolerance",
                    "the error-controlled opening criterion is the tree's: set gravity = \"tree\" or remove it".into(),
                );
            }
        }
        positive("softening_fraction_of_h", self.softening_fraction_of_h)?;
        if let Some(e) = self.softening_m {
            positive("softening_m", e)?;
        }
        positive("viscosity_alpha", self.viscosity_alpha)?;
        if !(self.viscosity_beta.is_finite() && self.viscosity_beta >= 0.0) {
            return err("viscosity_beta", "must be ≥ 0".into());
        }
        if self.neighbours < 8 {
            return err("neighbours", format!("at least 8, got {}", self.neighbours));
        }
        positive("courant", self.courant)?;
        if !(self.courant_approach_weight.is_finite() && self.courant_approach_weight >= 0.0) {
            return err(
                "courant_approach_weight",
                format!(
                    "must be finite and ≥ 0, got {}",
                    self.courant_approach_weight
                ),
            );
        }
        positive("accel_eta", self.accel_eta)?;
        if let Some(t) = self.damping_timescale_s {
            positive("damping_timescale_s", t)?;
        }
        if let Some(edges) = self.periodic_box_m {
            PeriodicBox::new(edges).map_err(|message| PhysicsError {
                key: "periodic_box_m",
                message,
            })?;
            if self.gravity != Gravity::None {
                return err(
                    "periodic_box_m",
                    "self-gravity in a periodic box needs Ewald sums, which gi does not have: set gravity = \"none\"".into(),
                );
            }
        }
        if self.energy == EnergyScheme::Isph && !self.hydro {
            return err("energy", "ISPH needs hydro = true".into());
        }
        if self.energy_floor != EnergyFloor::None && self.energy != EnergyScheme::Classic {
            return err(
                "energy_floor",
                "ISPH keeps u on or above the cold curve; the floor is classic SPH's: set energy = \"classic\" or energy_floor = \"none\"".into(),
            );
        }
        if self.pressure_force == PressureForce::Variational && self.energy != EnergyScheme::Isph {
            return err(
                "pressure_force",
                "the variational force is ISPH's (its work is what the isentropes take): set energy = \"isph\"".into(),
            );
        }
        if self.isph_relabel == IsphRelabel::Work
            && !(self.energy == EnergyScheme::Isph
                && (self.pressure_force == PressureForce::Variational
                    || self.density == DensityEstimate::Evolved))
        {
            return err(
                "isph_relabel",
                "\"work\" closes ISPH's steps on a force whose work is what the isentropes take: set energy = \"isph\" with pressure_force = \"variational\" or density = \"evolved\"".into(),
            );
        }
        if self.courant_stiffness && self.pressure_force != PressureForce::Variational {
            return err(
                "courant_stiffness",
                "the stiffness is that of the variational force's density correction: set energy = \"isph\" with pressure_force = \"variational\"".into(),
            );
        }
        if self.density == DensityEstimate::Evolved && !self.hydro {
            return err("density", "an evolved density needs hydro = true".into());
        }
        if self.density == DensityEstimate::Evolved
            && self.pressure_force != PressureForce::Symmetric
        {
            return err(
                "pressure_force",
                "the variational force is the gradient of eq. 7's density; with density = \"evolved\" the force is the interface scheme's own: set pressure_force = \"symmetric\"".into(),
            );
        }
        Ok(())
    }
}

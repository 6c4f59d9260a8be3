//! Hydrostatic planet models (the paper's §2), of any material of the material table: a
//! Tillotson material or a tabulated one (ANEOS, SESAME), through the [`Eos`] interface.
//!
//! dP/dr = −G M(r) ρ/r² and dM/dr = 4π r² ρ, closed by each layer's EOS and thermal profile.
//! Along a layer's profile u = u(ρ), so dP/dr = (dP/dρ)_profile dρ/dr with
//! (dP/dρ)_profile = ∂P/∂ρ|_u + ∂P/∂u|_ρ (du/dρ)_profile, where (du/dρ)_profile is P/ρ² on an
//! isentrope (eq. 13), the isotherm's slope (∂u/∂ρ)_T, (∂u/∂ρ)_T + c_v α T/ρ on a power law
//! T ∝ ρ^α, the slope (∂u/∂ρ)_s of the table's own isentrope, or 0 for uniform u. A table's
//! partial derivatives are those of its interpolation, so the profile is hydrostatic in the
//! pressure the engine will evaluate.
//!
//! The system in (M, ρ, u) is integrated inwards from the surface state with fourth-order
//! Runge–Kutta; a step is halved where it and its two half steps disagree, which is where the
//! profile crosses a kink of its EOS (every node of a table; Tillotson's ρ0 and u_s), so the
//! kinks cost no order. The radius R is found by false position (the Illinois variant) so
//! that the mass left one step from the centre equals what a regular core of the local
//! density holds there, M(dr) = 4π/3 ρ(dr) dr³ (shooting on R). Matching at r = 0 itself
//! would not do: for any R but the root a point mass is left at the centre and ρ diverges as
//! 1/r² there. Layer interfaces are hit exactly in mass; P and T are continuous across them
//! and the density jumps.

use crate::eos::{Eos, Material, MaterialEos, MaterialError};
use gi_analysis::profile::RadialProfile;

/// Newton's constant (m³ kg⁻¹ s⁻²).
pub const G: f64 = 6.674e-11;
/// Earth's mass (kg), the unit of `gi planet --mass`.
pub const EARTH_MASS_KG: f64 = 5.972e24;
/// Surface pressures above this (Pa) are reported as far from zero: such a surface would
/// expand. The paper's boundary ρ(R) = ρ0 is one: on a warm isentrope it is far from P = 0
/// (granite at ρ0 and u = c_v·2000 K has P ≈ 7.2 GPa), while a surface given as (P_s, T_s)
/// lies below ρ0 (granite at 1e5 Pa and 2000 K: ρ_s ≈ 1.7e3 kg/m³, in region II).
pub const SURFACE_PRESSURE_WARNING_PA: f64 = 1e7;

/// How u varies with ρ inside one layer. Each starts from the state at the layer's top (the
/// surface, or the interface with the layer above, where P and T are continuous). Written in
/// scenes and on the command line by [`Thermal::name`] (`power=ALPHA` for the power law, as
/// WoMa's `T_rho_type` writes it).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Thermal {
    /// Along the adiabat du/dρ = P/ρ² (eq. 13): what adiabatic SPH flow keeps, for any EOS.
    Isentropic,
    /// At the temperature of the layer's top.
    Isothermal,
    /// At the specific energy of the layer's top.
    UniformEnergy,
    /// At the specific entropy of the layer's top, as the EOS tabulates it (a table's s, as
    /// WoMa's adiabatic layers): only for an EOS that defines an entropy.
    Entropy,
    /// T = T_top (ρ/ρ_top)^exponent, WoMa's power-law temperature profile (`power=ALPHA`):
    /// exponent 0 is isothermal.
    PowerLaw { exponent: f64 },
}

impl Thermal {
    /// The names [`Thermal::from_str`](std::str::FromStr) reads, for messages.
    pub const NAMES: &'static str = "isentropic, isothermal, uniform_energy, entropy, power=ALPHA";

    /// The name used on the command line and in scenes.
    pub fn name(self) -> String {
        match self {
            Thermal::Isentropic => "isentropic".into(),
            Thermal::Isothermal => "isothermal".into(),
            Thermal::UniformEnergy => "uniform_energy".into(),
            Thermal::Entropy => "entropy".into(),
            Thermal::PowerLaw { exponent } => format!("power={exponent}"),
        }
    }
}

impl std::fmt::Display for Thermal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl From<Thermal> for String {
    fn from(t: Thermal) -> String {
        t.name()
    }
}

impl TryFrom<String> for Thermal {
    type Error = String;

    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl std::str::FromStr for Thermal {
    type Err = String;

    /// A profile by [`Thermal::name`]; `uniform-energy` is read as `uniform_energy`.
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "isentropic" => Thermal::Isentropic,
            "isothermal" => Thermal::Isothermal,
            "uniform_energy" | "uniform-energy" => Thermal::UniformEnergy,
            "entropy" => Thermal::Entropy,
            _ => match s.strip_prefix("power=") {
                Some(alpha) => match alpha.parse::<f64>() {
                    Ok(exponent) if exponent.is_finite() => Thermal::PowerLaw { exponent },
                    _ => {
                        return Err(format!(
                            "thermal profile '{s}': '{alpha}' is not a finite exponent"
                        ))
                    }
                },
                None => {
                    return Err(format!(
                        "unknown thermal profile '{s}' ({})",
                        Thermal::NAMES
                    ))
                }
            },
        })
    }
}

/// One layer, listed from the centre outwards.
#[derive(Debug, Clone)]
pub struct LayerSpec {
    /// The layer's material (Tillotson or tabulated).
    pub material: Material,
    /// Fraction of the total mass (0, 1].
    pub mass_fraction: f64,
    pub thermal: Thermal,
}

/// The state at the planet's surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// Pressure (Pa) and temperature (K); the density is the densest root of P(ρ, T) = P_s.
    PressureTemperature {
        pressure_pa: f64,
        temperature_k: f64,
    },
    /// Density (kg/m³) and specific energy (J/kg), e.g. the paper's ρ(R) = ρ0 on an isentrope.
    DensityEnergy {
        density_kg_m3: f64,
        energy_j_kg: f64,
    },
}

/// What to build.
#[derive(Debug, Clone)]
pub struct PlanetSpec {
    /// Layers from the centre outwards; their mass fractions sum to 1.
    pub layers: Vec<LayerSpec>,
    /// Total mass (kg).
    pub mass_kg: f64,
    pub surface: Surface,
    /// Radial integration steps from the surface to the centre.
    pub radial_steps: usize,
}

impl PlanetSpec {
    /// Isentropic layers (material, mass fraction), centre first, with the surface at 1e5 Pa
    /// and 2000 K and 4000 radial steps: the paper's targets and impactors.
    pub fn isentropic<M: Clone + Into<Material>>(layers: &[(M, f64)], mass_kg: f64) -> Self {
        PlanetSpec {
            layers: layers
                .iter()
                .map(|(material, mass_fraction)| LayerSpec {
                    material: material.clone().into(),
                    mass_fraction: *mass_fraction,
                    thermal: Thermal::Isentropic,
                })
                .collect(),
            mass_kg,
            surface: Surface::PressureTemperature {
                pressure_pa: 1e5,
                temperature_k: 2000.0,
            },
            radial_steps: 4000,
        }
    }
}

/// A solved planet.
#[derive(Debug, Clone)]
pub struct Planet {
    pub profile: RadialProfile,
    /// Surface pressure (Pa) of the solution.
    pub surface_pressure_pa: f64,
    /// Enclosed mass left at r = 0, relative to the total: the mass closure.
    pub central_mass_residual: f64,
    /// Non-fatal findings (e.g. a surface pressure far from zero).
    pub warnings: Vec<String>,
}

/// Why no planet could be built.
#[derive(Debug, thiserror::Error)]
pub enum PlanetError {
    #[error("invalid planet specification: {0}")]
    Spec(String),
    #[error("surface state unreachable: {0}")]
    Surface(String),
    #[error("no hydrostatic solution: {0}")]
    NoSolution(String),
    #[error(transparent)]
    Material(#[from] MaterialError),
}

/// One layer with its EOS and the mass below its base.
struct Layer {
    eos: MaterialEos,
    thermal: Thermal,
    /// Enclosed mass at the layer's base (kg).
    base_mass_kg: f64,
}

/// The integrated variables.
#[derive(Debug, Clone, Copy)]
struct State {
    m: f64,
    rho: f64,
    u: f64,
}

/// Outcome of one inward integration for a trial radius.
enum Shot {
    /// Reached the last step before the centre with this much mass (kg) beyond what a
    /// regular core of the local density holds there (negative: too little).
    Centre { m_excess: f64, rows: Vec<Row> },
    /// The mass ran out before the centre; a regular core of the local density would have
    /// put `missing_kg` (kg) in the sphere left.
    Exhausted { missing_kg: f64 },
    /// The density passed the top of the EOS's table with mass still to place: the trial
    /// radius is too small.
    Overfull,
}

#[derive(Debug, Clone, Copy)]
struct Row {
    r: f64,
    s: State,
    layer: usize,
}

/// The values at a layer's top that its profile keeps.
#[derive(Debug, Clone, Copy)]
struct Top {
    rho_kg_m3: f64,
    t_k: f64,
    u_j_kg: f64,
}

impl Layer {
    /// (du/dρ) along the layer's thermal profile at (ρ, u), whose raw pressure is `raw_p_pa`.
    fn du_drho(&self, rho: f64, u: f64, raw_p_pa: f64) -> f64 {
        match self.thermal {
            // The work is done by the floored pressure (eq. 13 with the EOS's P).
            Thermal::Isentropic => raw_p_pa.max(self.eos.pressure_floor_pa()) / (rho * rho),
            Thermal::Isothermal => self.eos.temperature_law_slope(rho, u, 0.0),
            Thermal::UniformEnergy => 0.0,
            // Checked in `layers_of`: the EOS defines an entropy.
            Thermal::Entropy => self.eos.isentrope_slope(rho, u).unwrap_or(f64::NAN),
            Thermal::PowerLaw { exponent } => self.eos.temperature_law_slope(rho, u, exponent),
        }
    }

    /// d(M, ρ, u)/dr.
    fn derivatives(&self, r: f64, s: State) -> Result<State, Halt> {
        // A radius too small compresses the interior past a table's densest node, where its
        // edge values leave dP/dρ = 0: that trial has mass to spare, not a defect.
        if self
            .eos
            .density_limit_kg_m3()
            .is_some_and(|max| s.rho > max)
        {
            return Err(Halt::Overfull);
        }
        let d = self.eos.pressure_derivatives(s.rho, s.u);
        let du_drho = self.du_drho(s.rho, s.u, d.p);
        let dp_drho = d.dp_drho + d.dp_du * du_drho;
        if dp_drho.is_nan() || dp_drho <= 0.0 {
            return Err(Halt::Failed(PlanetError::NoSolution(format!(
                "{}: dP/dρ along the {} profile is {dp_drho:e} at ρ = {:.4e} kg/m^3, u = {:.4e} J/kg (the layer cannot be in stable equilibrium there)",
                self.eos.name(),
                self.thermal.name(),
                s.rho,
                s.u
            ))));
        }
        let drho = if r > 0.0 {
            -G * s.m * s.rho / (r * r * dp_drho)
        } else {
            0.0
        };
        Ok(State {
            m: 4.0 * std::f64::consts::PI * r * r * s.rho,
            rho: drho,
            u: du_drho * drho,
        })
    }

    /// Keeps u on the layer's profile where it is given by the top's values (isotherm, power
    /// law, uniform u); an isentrope, of either kind, is integrated.
    fn project(&self, s: State, top: Top) -> State {
        let u = match self.thermal {
            Thermal::Isentropic | Thermal::Entropy => s.u,
            Thermal::Isothermal => self.eos.energy_at_temperature(s.rho, top.t_k),
            Thermal::UniformEnergy => top.u_j_kg,
            Thermal::PowerLaw { exponent } => self
                .eos
                .energy_at_temperature(s.rho, top.t_k * (s.rho / top.rho_kg_m3).powf(exponent)),
        };
        State { u, ..s }
    }
}

/// Why an integration step stopped.
enum Halt {
    /// The density passed the top of the EOS's table (see [`Shot::Overfull`]).
    Overfull,
    Failed(PlanetError),
}

impl From<PlanetError> for Halt {
    fn from(e: PlanetError) -> Self {
        Halt::Failed(e)
    }
}

fn rk4(layer: &Layer, r: f64, s: State, h: f64) -> Result<State, Halt> {
    let add = |a: State, k: State, f: f64| State {
        m: a.m + f * k.m,
        rho: a.rho + f * k.rho,
        u: a.u + f * k.u,
    };
    let k1 = layer.derivatives(r, s)?;
    let k2 = layer.derivatives(r + 0.5 * h, add(s, k1, 0.5 * h))?;
    let k3 = layer.derivatives(r + 0.5 * h, add(s, k2, 0.5 * h))?;
    let k4 = layer.derivatives(r + h, add(s, k3, h))?;
    Ok(State {
        m: s.m + h / 6.0 * (k1.m + 2.0 * k2.m + 2.0 * k3.m + k4.m),
        rho: s.rho + h / 6.0 * (k1.rho + 2.0 * k2.rho + 2.0 * k3.rho + k4.rho),
        u: s.u + h / 6.0 * (k1.u + 2.0 * k2.u + 2.0 * k3.u + k4.u),
    })
}

/// The mass closure the radius search stops at: mass left at the centre, relative to the
/// total, far below the 1e-10 a solution must reach.
const CLOSURE_GOAL: f64 = 1e-13;

/// How far one RK4 step and two half steps may disagree, as a fraction of each variable's
/// change over the whole radial step (with a floor at round-off).
const STEP_TOLERANCE: f64 = 1e-7;
/// The most times one radial step is halved.
const MAX_HALVINGS: u32 = 30;

/// The largest disagreement allowed in (M, ρ, u) within one radial step from `start` whose
/// single-step estimate is `coarse`.
fn step_tolerance(start: State, coarse: State) -> State {
    let tol = |from: f64, to: f64| STEP_TOLERANCE * (to - from).abs() + 1e-14 * to.abs();
    State {
        m: tol(start.m, coarse.m),
        rho: tol(start.rho, coarse.rho),
        u: tol(start.u, coarse.u),
    }
}

/// One RK4 step of `h` from (r, s), its parts halved until one step and two half steps agree
/// to [`STEP_TOLERANCE`] of the whole step's change. Where the profile crosses a kink of its
/// EOS (every node of a table, whose interpolation is linear between nodes; Tillotson's ρ0
/// and u_s), RK4's error is first order in the step, so each halving halves it: the part that
/// holds the kink is halved until the kink costs no more than the tolerance. Elsewhere the
/// first test passes.
fn controlled_step(layer: &Layer, r: f64, s: State, h: f64) -> Result<State, Halt> {
    let coarse = rk4(layer, r, s, h)?;
    refine(layer, r, s, h, coarse, step_tolerance(s, coarse), 0)
}

/// [`controlled_step`]'s halving, given the single-step estimate `coarse`.
fn refine(
    layer: &Layer,
    r: f64,
    s: State,
    h: f64,
    coarse: State,
    tol: State,
    halvings: u32,
) -> Result<State, Halt> {
    let half = rk4(layer, r, s, 0.5 * h)?;
    let mid_r = r + 0.5 * h;
    let second = rk4(layer, mid_r, half, 0.5 * h)?;
    let agree = (coarse.m - second.m).abs() <= tol.m
        && (coarse.rho - second.rho).abs() <= tol.rho
        && (coarse.u - second.u).abs() <= tol.u;
    if agree || halvings >= MAX_HALVINGS {
        return Ok(second);
    }
    let mid = refine(layer, r, s, 0.5 * h, half, tol, halvings + 1)?;
    let coarse_second = rk4(layer, mid_r, mid, 0.5 * h)?;
    refine(layer, mid_r, mid, 0.5 * h, coarse_second, tol, halvings + 1)
}

/// The densest ρ at which `eos` has pressure `p_pa` with u = u(ρ) given by `u_of`, searching
/// down from 100 ρ0 to 1e-6 ρ0.
fn density_at_pressure(eos: &MaterialEos, p_pa: f64, u_of: impl Fn(f64) -> f64) -> Option<f64> {
    let f = |rho: f64| eos.pressure_derivatives(rho, u_of(rho)).p - p_pa;
    let rho0 = eos.rho0_kg_m3();
    let mut hi = 100.0 * rho0;
    if f(hi) <= 0.0 {
        return None;
    }
    while hi > 1e-6 * rho0 {
        let lo = hi * 0.97;
        if f(lo) <= 0.0 {
            return crate::roots::brent(f, lo, hi, 1e-14);
        }
        hi = lo;
    }
    None
}

fn validate(spec: &PlanetSpec) -> Result<(), PlanetError> {
    let bad = |m: String| Err(PlanetError::Spec(m));
    if spec.layers.is_empty() {
        return bad("at least one layer is needed".into());
    }
    if !(spec.mass_kg.is_finite() && spec.mass_kg > 0.0) {
        return bad(format!("total mass must be > 0 kg, got {}", spec.mass_kg));
    }
    if spec.radial_steps < 10 {
        return bad(format!(
            "radial steps must be at least 10, got {}",
            spec.radial_steps
        ));
    }
    let mut sum = 0.0;
    for l in &spec.layers {
        if !(l.mass_fraction > 0.0 && l.mass_fraction <= 1.0) {
            return bad(format!(
                "layer {}: mass fraction must be in (0, 1], got {}",
                l.material.name(),
                l.mass_fraction
            ));
        }
        sum += l.mass_fraction;
    }
    if (sum - 1.0).abs() > 1e-9 {
        return bad(format!("layer mass fractions sum to {sum}, not 1"));
    }
    Ok(())
}

/// The surface (ρ, u) and its pressure.
fn surface_state(outer: &Layer, surface: Surface) -> Result<(f64, f64, f64), PlanetError> {
    let eos = &outer.eos;
    match surface {
        Surface::PressureTemperature {
            pressure_pa,
            temperature_k,
        } => {
            if !(pressure_pa >= 0.0 && temperature_k >= 0.0) {
                return Err(PlanetError::Surface(format!(
                    "surface pressure ({pressure_pa} Pa) and temperature ({temperature_k} K) must be >= 0"
                )));
            }
            let u_of = |rho: f64| eos.energy_at_temperature(rho, temperature_k);
            let rho = density_at_pressure(eos, pressure_pa, u_of).ok_or_else(|| {
                PlanetError::Surface(format!(
                    "{} has no density with P = {pressure_pa} Pa at T = {temperature_k} K",
                    eos.name()
                ))
            })?;
            Ok((rho, u_of(rho), pressure_pa))
        }
        Surface::DensityEnergy {
            density_kg_m3,
            energy_j_kg,
        } => {
            if !(density_kg_m3 > 0.0 && energy_j_kg >= 0.0) {
                return Err(PlanetError::Surface(format!(
                    "surface density ({density_kg_m3} kg/m^3) must be > 0 and energy ({energy_j_kg} J/kg) >= 0"
                )));
            }
            let p = eos.pressure(density_kg_m3, energy_j_kg);
            Ok((density_kg_m3, energy_j_kg, p))
        }
    }
}

/// Integrates inwards from radius `r_surf` with the surface state.
fn shoot(layers: &[Layer], r_surf: f64, top: State, steps: usize) -> Result<Shot, PlanetError> {
    match integrate_inwards(layers, r_surf, top, steps) {
        Err(Halt::Overfull) => Ok(Shot::Overfull),
        Err(Halt::Failed(e)) => Err(e),
        Ok(shot) => Ok(shot),
    }
}

/// [`shoot`]'s integration.
fn integrate_inwards(
    layers: &[Layer],
    r_surf: f64,
    top: State,
    steps: usize,
) -> Result<Shot, Halt> {
    let h = -r_surf / steps as f64;
    let mut li = layers.len() - 1;
    let mut s = top;
    let mut r = r_surf;
    let mut kept = Top {
        rho_kg_m3: s.rho,
        t_k: layers[li].eos.temperature(s.rho, s.u),
        u_j_kg: s.u,
    };
    let mut rows = vec![Row { r, s, layer: li }];
    let r_stop = -h * 1.000_001;
    while r > r_stop {
        let layer = &layers[li];
        let step = if r + h < -h { -h - r } else { h };
        let mut next = layer.project(controlled_step(layer, r, s, step)?, kept);
        let mut r_next = (r + step).max(0.0);
        if !(next.rho.is_finite() && next.u.is_finite() && next.rho > 0.0) {
            return Err(PlanetError::NoSolution(format!(
                "the integration left the EOS's domain at r = {r_next:.4e} m (ρ = {:e}, u = {:e})",
                next.rho, next.u
            ))
            .into());
        }
        if next.m <= layer.base_mass_kg {
            if li == 0 {
                // Mass exhausted before the centre: the trial radius is too large.
                let w = (s.m / (s.m - next.m)).clamp(0.0, 1.0);
                let r_m = r + w * step;
                return Ok(Shot::Exhausted {
                    missing_kg: 4.0 / 3.0 * std::f64::consts::PI * s.rho * r_m.powi(3),
                });
            }
            // Land exactly on the interface mass.
            let target = layer.base_mass_kg;
            let (mut lo, mut hi) = (0.0, step.abs());
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                let trial = layer.project(controlled_step(layer, r, s, -mid)?, kept);
                if trial.m > target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            next = layer.project(controlled_step(layer, r, s, -hi)?, kept);
            next.m = target;
            r_next = r - hi;
            rows.push(Row {
                r: r_next,
                s: next,
                layer: li,
            });
            // P and T continue across the interface; the inner material's density jumps.
            let p = layer.eos.pressure(next.rho, next.u);
            let t = layer.eos.temperature(next.rho, next.u);
            li -= 1;
            let inner = &layers[li].eos;
            let u_of = |rho: f64| inner.energy_at_temperature(rho, t);
            let rho_in = density_at_pressure(inner, p, u_of).ok_or_else(|| {
                PlanetError::NoSolution(format!(
                    "{} cannot carry P = {p:e} Pa at T = {t:.1} K at its interface with {}",
                    inner.name(),
                    layer.eos.name()
                ))
            })?;
            next = State {
                m: target,
                rho: rho_in,
                u: u_of(rho_in),
            };
            kept = Top {
                rho_kg_m3: rho_in,
                t_k: t,
                u_j_kg: next.u,
            };
        }
        r = r_next;
        s = next;
        rows.push(Row { r, s, layer: li });
    }
    let core = 4.0 / 3.0 * std::f64::consts::PI * s.rho * r.powi(3);
    // The centre row: a regular core of radius dr, with dP = (2π/3) G ρ² dr² (uniform sphere).
    let layer = &layers[li];
    let d = layer.eos.pressure_derivatives(s.rho, s.u);
    let du_drho = layer.du_drho(s.rho, s.u, d.p);
    let dp_drho = d.dp_drho + d.dp_du * du_drho;
    let drho = 2.0 * std::f64::consts::PI / 3.0 * G * s.rho * s.rho * r * r / dp_drho;
    let centre = State {
        m: 0.0,
        rho: s.rho + drho,
        u: s.u + du_drho * drho,
    };
    rows.push(Row {
        r: 0.0,
        s: layer.project(centre, kept),
        layer: li,
    });
    Ok(Shot::Centre {
        m_excess: s.m - core,
        rows,
    })
}

/// Each layer's EOS (a table is read from its file) and the mass below its base.
fn layers_of(spec: &PlanetSpec) -> Result<Vec<Layer>, PlanetError> {
    let mut below = 0.0;
    let mut layers = Vec::with_capacity(spec.layers.len());
    for l in &spec.layers {
        let eos = MaterialEos::new(&l.material)?;
        let rho0 = eos.rho0_kg_m3();
        if l.thermal == Thermal::Entropy && eos.isentrope_slope(rho0, 0.0).is_none() {
            return Err(PlanetError::Spec(format!(
                "layer {}: an 'entropy' profile needs an EOS that tabulates entropy; {} is {} (use 'isentropic', its adiabat du/dρ = P/ρ²)",
                l.material.name(),
                l.material.name(),
                l.material.kind()
            )));
        }
        layers.push(Layer {
            eos,
            thermal: l.thermal,
            base_mass_kg: below * spec.mass_kg,
        });
        below += l.mass_fraction;
    }
    Ok(layers)
}

/// Builds the hydrostatic profile of `spec`.
pub fn solve(spec: &PlanetSpec) -> Result<Planet, PlanetError> {
    validate(spec)?;
    let layers = layers_of(spec)?;
    let outer = layers.last().expect("validated: at least one layer");
    let (rho_s, u_s, p_s) = surface_state(outer, spec.surface)?;
    let top = State {
        m: spec.mass_kg,
        rho: rho_s,
        u: u_s,
    };
    // At the surface density throughout, the mass would fill this radius exactly; the real
    // interior is denser, so the true radius is smaller.
    let r_uniform = (3.0 * spec.mass_kg / (4.0 * std::f64::consts::PI * rho_s)).cbrt();
    let residual = |r: f64| -> Result<(f64, Option<Vec<Row>>), PlanetError> {
        Ok(match shoot(&layers, r, top, spec.radial_steps)? {
            Shot::Centre { m_excess, rows } => (m_excess / spec.mass_kg, Some(rows)),
            Shot::Exhausted { missing_kg } => (-missing_kg / spec.mass_kg, None),
            Shot::Overfull => (1.0, None),
        })
    };
    let mut hi = r_uniform * 1.0001;
    let mut f_hi = residual(hi)?.0;
    if f_hi > 0.0 {
        return Err(PlanetError::NoSolution(format!(
            "even a radius of {hi:.4e} m leaves mass at the centre"
        )));
    }
    // A trial radius far below the root can compress a layer into a corner of its table that
    // no planet reaches (ANEOS forsterite below ~700 K at 5.6 ρ0, where dP/dρ along an
    // isotherm vanishes): that trial is too small, so it is retried halfway back towards the
    // radius above it, and its error stands only once the two are 1e-3 apart.
    let bracket_below = |lo: f64, hi: f64| -> Result<(f64, f64), PlanetError> {
        let mut lo = lo;
        loop {
            match residual(lo) {
                Ok((f, _)) => return Ok((lo, f)),
                Err(_) if hi - lo > 1e-3 * hi => lo = 0.5 * (lo + hi),
                Err(e) => return Err(e),
            }
        }
    };
    let (mut lo, mut f_lo) = bracket_below(0.7 * hi, hi)?;
    while f_lo <= 0.0 {
        hi = lo;
        f_hi = f_lo;
        (lo, f_lo) = bracket_below(0.7 * lo, hi)?;
        if lo < 1e-3 * r_uniform {
            return Err(PlanetError::NoSolution(
                "no radius brings the enclosed mass to zero at the centre (is the mass too small for these layers?)".into(),
            ));
        }
    }
    // The Illinois variant of false position: the residual is smooth near the root, so this
    // takes a few shots where bisection takes fifty (each shot integrates the whole planet).
    // An overfull trial (residual 1) is not smooth: bisect while one end is.
    let mut last_side = 0;
    for _ in 0..200 {
        if (hi - lo) <= 1e-15 * hi || f_lo <= CLOSURE_GOAL {
            break;
        }
        let false_position = lo + (hi - lo) * f_lo / (f_lo - f_hi);
        let mid = if f_lo < 1.0 && false_position > lo && false_position < hi {
            false_position
        } else {
            0.5 * (lo + hi)
        };
        let f = residual(mid)?.0;
        if f > 0.0 {
            (lo, f_lo) = (mid, f);
            if last_side == 1 {
                f_hi *= 0.5;
            }
            last_side = 1;
        } else {
            (hi, f_hi) = (mid, f);
            if last_side == -1 {
                f_lo *= 0.5;
            }
            last_side = -1;
        }
    }
    let (res, rows) = residual(lo)?;
    let rows = rows.expect("the lower bracket reaches the centre");
    if res.abs() > 1e-10 {
        return Err(PlanetError::NoSolution(format!(
            "the mass closes only to {res:e} of the total"
        )));
    }
    let (profile, off_table) = to_profile(&layers, rows);
    let mut warnings = Vec::new();
    if off_table > 0 {
        warnings.push(format!(
            "{off_table} of the profile's {} rows lie off their material's EOS table (the table's edge values were used there)",
            profile.len()
        ));
    }
    if p_s > SURFACE_PRESSURE_WARNING_PA {
        warnings.push(format!(
            "the surface pressure is {p_s:.3e} Pa, far from zero: such a surface would expand (choose the surface by pressure and temperature instead)"
        ));
    }
    Ok(Planet {
        profile,
        surface_pressure_pa: p_s,
        central_mass_residual: res,
        warnings,
    })
}

/// The profile, centre first, and how many of its rows lie off their EOS's table.
fn to_profile(layers: &[Layer], mut rows: Vec<Row>) -> (RadialProfile, usize) {
    rows.reverse();
    let mut p = RadialProfile::default();
    let mut off_table = 0;
    for row in rows {
        let eos = &layers[row.layer].eos;
        let state = eos.state(row.s.rho, row.s.u);
        off_table += usize::from(state.off_table);
        p.r_m.push(row.r);
        p.m_kg.push(row.s.m.max(0.0));
        p.rho_kg_m3.push(row.s.rho);
        p.p_pa.push(state.pressure_pa);
        p.u_j_kg.push(row.s.u);
        p.t_k.push(eos.temperature(row.s.rho, row.s.u));
        p.material_id.push(eos.id());
    }
    (p, off_table)
}

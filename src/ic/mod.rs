//! Particle realisations of a planet profile (the paper's §2, the BALLIC method).
//!
//! - [`Method::Ballic`]: concentric shells, each tessellated with HEALPix (RING scheme, any
//!   n_side, pixel centres from the `cdshealpix` crate), one equal-mass particle per pixel,
//!   each shell randomly rotated. Shell n_side and thickness are chosen so each cell is as
//!   wide as it is thick; the particle mass is then recomputed from the particle total and the
//!   shells re-cut with the same n_sides, so the total mass is exact and all masses are equal.
//! - [`Method::RandomShells`]: the same shells with particles placed at random on each shell
//!   (Marinova et al. 2011).
//! - [`Method::Lattice`]: a Cartesian lattice cut to the sphere, equal masses, with u from the
//!   profile (isentropic) or the profile's mass-weighted mean (uniform); the paper's Fig. 2.

mod balance;
mod centre;
mod core;
mod density_match;
mod pipeline;
pub mod quality;
mod radii;
mod relax;
mod settle;

pub use balance::{balance_forces, ForceBalance};
pub use centre::{Centre, LatticeCentre, LATTICE_CENTRE_MAX_FRACTION, LATTICE_CENTRE_MAX_SHELL};
pub use density_match::{match_density, DensityMatch, ITERATIONS as MATCH_ITERATIONS};
pub use pipeline::{
    realise, write_initial_conditions, Format, Realisation, Refinement, RelaxFor, SettleFor, Stage,
};
pub use radii::{RadiiTuning, MAX_SHIFT as RADII_MAX_SHIFT};
pub use relax::{relax, Relaxation};
pub use settle::{settle, Settling, DEFAULT_ITERATIONS as SETTLE_ITERATIONS};

use gi_analysis::profile::{ProfileState, RadialProfile};
use gi_analysis::snapshot::Particles;
use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Below this many particles' mass the centre is filled with 12-particle shells.
const CORE_BALL_PARTICLES: f64 = 60.0;

/// Neighbours inside the kernel support used for the initial smoothing lengths.
pub const INITIAL_NEIGHBOURS: f64 = 80.0;

/// How particles are placed.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// HEALPix shells, randomly rotated (quiet; needs no relaxation).
    Ballic,
    /// The same shells with random particle directions.
    #[value(name = "random", alias = "random-shells")]
    RandomShells,
    /// A Cartesian lattice cut to the sphere.
    Lattice,
}

/// Generation options.
#[derive(Debug, Clone, Copy)]
pub struct IcOptions {
    pub method: Method,
    /// Requested particle number (the exact number follows from the tessellation).
    pub particles: usize,
    /// Seed of the shell rotations and random placements.
    pub seed: u64,
    /// Put one particle at the centre (BALLIC and random shells).
    pub central_particle: bool,
    /// Lattice only: uniform u (the profile's mass-weighted mean) instead of u(r).
    pub lattice_uniform_energy: bool,
    /// BALLIC only: move every shell outside the core so that its mean SPH density matches
    /// the model (see `radii`). Removes the shell-to-shell density oscillation, but an
    /// equilibrium run starts with a larger kick (`examples/equilibrium/README.md`), so it is
    /// off by default.
    pub tune_radii: bool,
    /// BALLIC only: how the centre inside the finer shells is filled.
    pub centre: Centre,
    /// First particle ID.
    pub first_id: u64,
}

impl IcOptions {
    /// `particles` placed by `method`, seed 1, no central particle, u from the profile, shells
    /// at their mass midpoints (the core's tuned), IDs from 0.
    pub fn new(method: Method, particles: usize) -> Self {
        IcOptions {
            method,
            particles,
            seed: 1,
            central_particle: false,
            lattice_uniform_energy: false,
            tune_radii: false,
            centre: Centre::Shells,
            first_id: 0,
        }
    }
}

/// One shell: its radius, HEALPix resolution and material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shell {
    /// Radius of the particles (m): the shell's mass midpoint.
    pub r_m: f64,
    /// Inner and outer radius (m).
    pub r_in_m: f64,
    pub r_out_m: f64,
    /// HEALPix n_side; the shell has 12 n_side² particles (0 for the central particle).
    pub nside: u32,
    pub material_id: i32,
}

impl Shell {
    pub fn count(&self) -> usize {
        if self.nside == 0 {
            1
        } else {
            12 * (self.nside as usize).pow(2)
        }
    }

    /// Tangential cell size over radial thickness.
    pub fn axial_ratio(&self) -> f64 {
        let width = (4.0 * std::f64::consts::PI * self.r_m * self.r_m / self.count() as f64).sqrt();
        width / (self.r_out_m - self.r_in_m)
    }
}

/// What a generation produced besides the particles.
#[derive(Debug, Clone)]
pub struct IcReport {
    /// The shells (BALLIC and random shells), outermost first.
    pub shells: Vec<Shell>,
    /// Mass of each material in the particles minus the profile's (kg), by material ID.
    pub layer_mass_error_kg: Vec<(i32, f64)>,
    pub particle_mass_kg: f64,
    /// How the BALLIC shell radii were tuned on the density estimator (`None` unless asked
    /// for, or when no shell could be tuned).
    pub radii: Option<RadiiTuning>,
    /// The close-packed ball at the centre (`None` with shells there).
    pub lattice_centre: Option<LatticeCentre>,
}

/// Errors of particle generation.
#[derive(Debug, thiserror::Error)]
pub enum IcError {
    #[error("initial conditions: {0}")]
    Invalid(String),
}

/// Generates particles for `profile` (a hydrostatic solution, increasing in r).
pub fn generate(
    profile: &RadialProfile,
    opts: &IcOptions,
) -> Result<(Particles, IcReport), IcError> {
    if opts.particles < 20 {
        return Err(IcError::Invalid(format!(
            "at least 20 particles are needed, got {}",
            opts.particles
        )));
    }
    crate::engine::memory::check_fits(opts.particles as f64, "the planet")
        .map_err(IcError::Invalid)?;
    if profile.len() < 2 || profile.mass_kg() <= 0.0 {
        return Err(IcError::Invalid("the profile is empty".into()));
    }
    if opts.centre == Centre::Lattice && opts.method != Method::Ballic {
        return Err(IcError::Invalid(format!(
            "a lattice centre replaces BALLIC's innermost shells; the {:?} method has none",
            opts.method
        )));
    }
    let (positions, states, shells, m_p, radii, lattice_centre) = match opts.method {
        Method::Ballic | Method::RandomShells => {
            let mut shells = shell_layout(profile, opts)?;
            let m_p = profile.mass_kg() / shells.iter().map(Shell::count).sum::<usize>() as f64;
            let directions: Vec<Vec<Vector3<f64>>> = shells
                .par_iter()
                .enumerate()
                .map(|(k, shell)| shell_directions(shell, k, opts))
                .collect();
            // The core's coarse shells first, then (if asked) every other shell about them.
            let mut radii = None;
            if opts.method == Method::Ballic {
                core::optimise_core(profile, &mut shells, m_p, opts);
                if opts.tune_radii {
                    radii = radii::tune(profile, &mut shells, &directions, m_p);
                }
            }
            let (mut x, mut s) = place_on_shells(profile, &shells, &directions);
            let ball = (opts.centre == Centre::Lattice)
                .then(|| centre::fill_with_lattice(profile, &shells, opts.seed, &mut x, &mut s))
                .flatten();
            (x, s, shells, m_p, radii, ball)
        }
        Method::Lattice => {
            let (x, s, m_p) = lattice(profile, opts);
            (x, s, Vec::new(), m_p, None, None)
        }
    };
    let particles = to_particles(&positions, &states, m_p, opts.first_id);
    let layer_mass_error_kg = layer_mass_errors(profile, &particles);
    Ok((
        particles,
        IcReport {
            shells,
            layer_mass_error_kg,
            particle_mass_kg: m_p,
            radii,
            lattice_centre,
        },
    ))
}

/// (material ID, mass in particles − mass in the profile) for each layer.
fn layer_mass_errors(profile: &RadialProfile, p: &Particles) -> Vec<(i32, f64)> {
    let mut ids: Vec<i32> = profile.material_id.clone();
    ids.dedup();
    ids.iter()
        .map(|&id| {
            let rows = profile.layer_rows(id);
            let model = profile.m_kg[rows.end - 1] - profile.m_kg[rows.start];
            let have: f64 = p
                .material_ids
                .iter()
                .zip(&p.masses_kg)
                .filter(|(m, _)| **m == id)
                .map(|(_, m)| m)
                .sum();
            (id, have - model)
        })
        .collect()
}

/// The axial ratio of a shell of `n` particles cut from enclosed mass `m_top` downwards, and
/// the enclosed mass at its bottom.
fn shell_ratio(profile: &RadialProfile, m_top: f64, n: f64, m_p: f64) -> (f64, f64) {
    let m_bot = m_top - n * m_p;
    let r_top = profile.radius_enclosing(m_top);
    let r_bot = profile.radius_enclosing(m_bot.max(0.0));
    let r_mid = profile.radius_enclosing(0.5 * (m_top + m_bot.max(0.0)));
    let q = (4.0 * std::f64::consts::PI * r_mid * r_mid / n).sqrt() / (r_top - r_bot);
    (q, m_bot)
}

/// The n_side whose shell, cut from enclosed mass `m_top` downwards, has its cells closest to
/// cubic; with the shell's bottom mass.
fn best_nside(
    profile: &RadialProfile,
    m_top: f64,
    m_p: f64,
    floor_mass: f64,
) -> Option<(u32, f64)> {
    let r_top = profile.radius_enclosing(m_top);
    let rho = profile
        .state_in_layer(r_top, profile.material_at(r_top * 0.999_999))
        .rho_kg_m3;
    // Cells of volume m_p/ρ that are cubes: n = 4π r² (ρ/m_p)^(2/3).
    let n_est = 4.0 * std::f64::consts::PI * r_top * r_top * (rho / m_p).powf(2.0 / 3.0);
    let guess = (n_est / 12.0).sqrt().max(1.0) as u32;
    let mut best: Option<(u32, f64, f64)> = None;
    for nside in guess.saturating_sub(3).max(1)..=guess + 3 {
        let (q, m_bot) = shell_ratio(profile, m_top, 12.0 * (nside as f64).powi(2), m_p);
        if m_bot < floor_mass - 0.5 * m_p {
            break;
        }
        let score = q.ln().abs();
        if best.is_none_or(|b| score < b.2) {
            best = Some((nside, m_bot, score));
        }
    }
    best.map(|(n, m, _)| (n, m))
}

/// The n_side whose shell best holds `remaining` kg of particles.
fn fitted_nside(remaining: f64, m_p: f64) -> u32 {
    ((remaining / m_p / 12.0).sqrt().round() as u32).max(1)
}

/// Closes a layer above an interface: the remaining mass as one fitted shell, or as the
/// best-ratio shell plus a fitted one, whichever keeps the worse cell closer to cubic.
fn close_layer(
    profile: &RadialProfile,
    m_top: f64,
    remaining: f64,
    first: u32,
    m_p: f64,
) -> Vec<u32> {
    let worst = |shells: &[u32]| {
        let mut m = m_top;
        let mut w: f64 = 0.0;
        for &ns in shells {
            let (q, m_bot) = shell_ratio(profile, m, 12.0 * (ns as f64).powi(2), m_p);
            w = w.max(q.ln().abs());
            m = m_bot;
        }
        w
    };
    let one = vec![fitted_nside(remaining, m_p)];
    let rest = remaining - 12.0 * (first as f64).powi(2) * m_p;
    if rest < 6.0 * m_p {
        return one;
    }
    let two = vec![first, fitted_nside(rest, m_p)];
    if worst(&two) < worst(&one) {
        two
    } else {
        one
    }
}

/// Chooses the shells' n_sides layer by layer from the surface inwards, then re-cuts them with
/// the particle mass that makes the total exact.
fn shell_layout(profile: &RadialProfile, opts: &IcOptions) -> Result<Vec<Shell>, IcError> {
    let total = profile.mass_kg();
    let mut layers: Vec<i32> = profile.material_id.clone();
    layers.dedup();
    let mut m_p = total / opts.particles as f64;
    let mut nsides: Vec<(u32, i32)> = Vec::new();
    for (k, &id) in layers.iter().enumerate().rev() {
        let rows = profile.layer_rows(id);
        let base = profile.m_kg[rows.start];
        let mut m_top = profile.m_kg[rows.end - 1];
        let innermost = k == 0;
        let reserve = if innermost && opts.central_particle {
            m_p
        } else {
            0.0
        };
        loop {
            let remaining = m_top - base - reserve;
            if remaining < 6.0 * m_p {
                break;
            }
            // The last few dozen particles at the centre: HEALPix's coarsest shells (12, 48)
            // cannot fill a ball, so they become 12-particle shells, each at its own mass
            // midpoint, around the central particle (if asked for).
            if innermost && remaining < CORE_BALL_PARTICLES * m_p {
                let shells12 = ((remaining / m_p) / 12.0).round().max(1.0) as usize;
                nsides.extend(std::iter::repeat_n((1, id), shells12));
                break;
            }
            let Some((nside, m_bot)) = best_nside(profile, m_top, m_p, base + reserve) else {
                // Less than a 12-particle shell remains: close the layer with the shell that
                // best fits what is left.
                nsides.push((fitted_nside(remaining, m_p), id));
                break;
            };
            // If what would remain below cannot hold a reasonable shell, let this shell take
            // the whole rest of the layer (n_side fitted to it).
            // Above an interface, once what would remain cannot hold a reasonable shell, the
            // layer is closed with the remaining mass (see `close_layer`). Towards the centre
            // shells simply shrink to n_side = 1; what is left below six particles' mass is
            // spread over all particles when the mass is recomputed.
            let rest = m_bot - base - reserve;
            if !innermost && rest < 12.0 * (nside as f64).powi(2) * m_p {
                for ns in close_layer(profile, m_top, remaining, nside, m_p) {
                    nsides.push((ns, id));
                }
                break;
            }
            nsides.push((nside, id));
            m_top = m_bot;
        }
    }
    if opts.central_particle {
        nsides.push((0, layers[0]));
    }
    let count: usize = nsides
        .iter()
        .map(|&(n, _)| if n == 0 { 1 } else { 12 * (n as usize).pow(2) })
        .sum();
    m_p = total / count as f64;
    // Re-cut: each shell's boundaries from the enclosed mass, with the final particle mass.
    let mut shells = Vec::with_capacity(nsides.len());
    let mut m_top = total;
    for (nside, id) in nsides {
        let n = if nside == 0 {
            1.0
        } else {
            12.0 * (nside as f64).powi(2)
        };
        let m_bot = (m_top - n * m_p).max(0.0);
        let r_out = profile.radius_enclosing(m_top);
        let r_in = profile.radius_enclosing(m_bot);
        let r = if nside == 0 {
            0.0
        } else {
            profile.radius_enclosing(0.5 * (m_top + m_bot))
        };
        shells.push(Shell {
            r_m: r,
            r_in_m: r_in,
            r_out_m: r_out,
            nside,
            material_id: id,
        });
        m_top = m_bot;
    }
    Ok(shells)
}

/// The gather density (kg/m³) at a point from the squared distances `d2` (m²) of its
/// candidate neighbours, itself included, each of mass `m_p`: Wendland C2 with its support
/// halfway between the [`INITIAL_NEIGHBOURS`]-th neighbour and the next, the estimator
/// `gi ic-quality` reports. `None` with no more candidates than neighbours.
pub(super) fn sampled_density(d2: &mut [f64], m_p: f64) -> Option<f64> {
    let n_ngb = INITIAL_NEIGHBOURS as usize;
    if d2.len() <= n_ngb {
        return None;
    }
    let (_, &mut nth, rest) = d2.select_nth_unstable_by(n_ngb - 1, f64::total_cmp);
    let next = rest.iter().copied().fold(f64::INFINITY, f64::min);
    let kernel = crate::kernel::Kernel::WendlandC2.at_support(0.5 * (nth.sqrt() + next.sqrt()));
    Some(m_p * d2.iter().map(|&q| kernel.w(q.sqrt())).sum::<f64>())
}

/// The profile's gravity g = G m(r)/r² at radius `r` (m/s²).
pub(super) fn model_gravity(profile: &RadialProfile, r: f64) -> f64 {
    let m = profile.state_in_layer(r, profile.material_at(r)).m_kg;
    crate::planet::G * m / (r * r).max(f64::MIN_POSITIVE)
}

/// The smaller of shell `k`'s gaps to the shells (or the centre) beside it (m); `radii` is
/// outermost first.
pub(super) fn room(radii: &[f64], k: usize) -> f64 {
    let below = radii[k] - radii.get(k + 1).copied().unwrap_or(0.0);
    match k.checked_sub(1) {
        Some(o) => below.min(radii[o] - radii[k]),
        None => below,
    }
}

/// A uniformly random rotation (Shoemake 1992).
fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let q = nalgebra::Quaternion::new(
        u1.sqrt() * (tau * u3).cos(),
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
    );
    UnitQuaternion::from_quaternion(q)
}

/// A uniformly random direction.
fn random_direction(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let s = (1.0 - z * z).sqrt();
    Vector3::new(s * phi.cos(), s * phi.sin(), z)
}

/// The HEALPix pixel centre `hash` of `nside` as a unit vector.
fn pixel_direction(nside: u32, hash: u64) -> Vector3<f64> {
    let (lon, lat) = cdshealpix::ring::center(nside, hash);
    Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin())
}

type Placed = (Vec<[f64; 3]>, Vec<(ProfileState, i32)>);

/// Unit directions of shell `k`'s particles: its HEALPix pixel centres under the shell's
/// random rotation, or random directions; one random stream per shell, so the result does not
/// depend on thread scheduling.
fn shell_directions(shell: &Shell, k: usize, opts: &IcOptions) -> Vec<Vector3<f64>> {
    if shell.nside == 0 {
        return vec![Vector3::zeros()];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(k as u64);
    let rot = random_rotation(&mut rng);
    (0..shell.count() as u64)
        .map(|h| match opts.method {
            Method::RandomShells => random_direction(&mut rng),
            _ => rot * pixel_direction(shell.nside, h),
        })
        .collect()
}

fn place_on_shells(
    profile: &RadialProfile,
    shells: &[Shell],
    directions: &[Vec<Vector3<f64>>],
) -> Placed {
    let per_shell: Vec<Placed> = shells
        .par_iter()
        .zip(directions)
        .map(|(shell, dirs)| {
            let state = profile.state_in_layer(shell.r_m, shell.material_id);
            let x: Vec<[f64; 3]> = dirs.iter().map(|d| (d * shell.r_m).into()).collect();
            (x, vec![(state, shell.material_id); shell.count()])
        })
        .collect();
    let mut x = Vec::new();
    let mut s = Vec::new();
    for (xs, ss) in per_shell {
        x.extend(xs);
        s.extend(ss);
    }
    (x, s)
}

/// A cubic lattice through the origin, cut to the profile's radius.
fn lattice(
    profile: &RadialProfile,
    opts: &IcOptions,
) -> (Vec<[f64; 3]>, Vec<(ProfileState, i32)>, f64) {
    let radius = profile.radius_m();
    let spacing =
        (4.0 * std::f64::consts::PI * radius.powi(3) / (3.0 * opts.particles as f64)).cbrt();
    let k = (radius / spacing).ceil() as i64;
    let mean_u = {
        let mut acc = 0.0;
        for i in 1..profile.len() {
            let dm = profile.m_kg[i] - profile.m_kg[i - 1];
            acc += 0.5 * (profile.u_j_kg[i] + profile.u_j_kg[i - 1]) * dm;
        }
        acc / profile.mass_kg()
    };
    let mut x = Vec::new();
    let mut s = Vec::new();
    for i in -k..=k {
        for j in -k..=k {
            for l in -k..=k {
                let p = [i as f64 * spacing, j as f64 * spacing, l as f64 * spacing];
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                if r < radius {
                    let id = profile.material_at(r);
                    let mut state = profile.state_in_layer(r, id);
                    if opts.lattice_uniform_energy {
                        state.u_j_kg = mean_u;
                    }
                    x.push(p);
                    s.push((state, id));
                }
            }
        }
    }
    let m_p = profile.mass_kg() / x.len() as f64;
    (x, s, m_p)
}

fn to_particles(
    x: &[[f64; 3]],
    states: &[(ProfileState, i32)],
    m_p: f64,
    first_id: u64,
) -> Particles {
    let n = x.len();
    let h = |rho: f64| initial_support(m_p, rho);
    Particles {
        positions_m: x.to_vec(),
        velocities_m_s: vec![[0.0; 3]; n],
        masses_kg: vec![m_p; n],
        internal_energies_j_kg: states.iter().map(|(s, _)| s.u_j_kg).collect(),
        densities_kg_m3: states.iter().map(|(s, _)| s.rho_kg_m3).collect(),
        pressures_pa: states.iter().map(|(s, _)| s.p_pa).collect(),
        smoothing_lengths_m: states.iter().map(|(s, _)| h(s.rho_kg_m3)).collect(),
        ids: (first_id..first_id + n as u64).collect(),
        material_ids: states.iter().map(|(_, id)| *id).collect(),
        temperatures_k: Some(states.iter().map(|(s, _)| s.t_k).collect()),
        potentials_j_kg: None,
        isentrope_labels_j_kg: None,
    }
}

/// The kernel support (m) holding [`INITIAL_NEIGHBOURS`] particles of mass `m_p` (kg) at
/// density `rho` (kg/m³): the smoothing length a generated particle starts with.
fn initial_support(m_p: f64, rho: f64) -> f64 {
    (3.0 * INITIAL_NEIGHBOURS * m_p / (4.0 * std::f64::consts::PI * rho)).cbrt()
}

/// Gives particle `i`, moved to radius `r` (m), the profile's u, ρ, P, T and starting
/// smoothing length there, in its own layer.
pub(super) fn adopt_profile_state(profile: &RadialProfile, p: &mut Particles, i: usize, r: f64) {
    let state = profile.state_in_layer(r, p.material_ids[i]);
    p.internal_energies_j_kg[i] = state.u_j_kg;
    p.densities_kg_m3[i] = state.rho_kg_m3;
    p.pressures_pa[i] = state.p_pa;
    p.smoothing_lengths_m[i] = initial_support(p.masses_kg[i], state.rho_kg_m3);
    if let Some(t) = p.temperatures_k.as_mut() {
        t[i] = state.t_k;
    }
}

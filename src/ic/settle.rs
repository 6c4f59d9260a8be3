//! Settling on the engine's forces (`gi planet --settle-iterations N`, a body's
//! `settle_iterations`; off by default).
//!
//! A planet released from rest rings with whatever force its particles feel at t = 0. Two
//! parts of that force make the ringing, and each needs its own step:
//!
//! - **A coherent radial part.** The SPH pressure gradient of a discretised planet does not
//!   hold up the model's profile exactly: the balanced BALLIC Earth of 1e5 particles still
//!   feels ⟨a_r⟩ ≈ −1 % of g throughout its mantle, so it falls into its fundamental radial
//!   mode (period ~20 min) and contracts ~10 km in its first 600 s
//!   (`examples/equilibrium/README.md`). Moving each shell on its own stiffness (the force
//!   balance) converges this mode slowly, since all shells must move together. Here the mean
//!   radial acceleration f(r) in radial bins of equal particle count is the right-hand side
//!   of the linearised static radial force equation of a self-gravitating fluid sphere
//!   (Lagrangian displacement ξ, adiabatic):
//!
//!   Δa(ξ) = 4 g ξ / r + (1/ρ) d/dr [ ρc² r⁻² d(r² ξ)/dr ] = −f,  ξ(0) = 0,  ΔP(R) = 0,
//!
//!   the static part of the radial-oscillation equation (Cox 1980, §8), with ρ and ρc² the
//!   bins' own means. Its solution is a Newton step with the continuum Jacobian: every
//!   particle moves radially by ξ at its radius.
//! - **A particle-scale part**: each particle's acceleration less its bin's radial mean,
//!   moved on a Jacobi step β a H²/c² (H/c its kernel sound-crossing time, the timescale on
//!   which its neighbours answer), limited to [`MAX_LOCAL_STEP`] H.
//!
//! Before each evaluation every particle's u is put on its layer's profile u(ρ) (the
//! isentrope, in an isentropic layer) at the density it is about to have: the one it had,
//! times the coarse step's compression 1 − r⁻² d(r²ξ)/dr. So the settled state is in
//! equilibrium for the entropies a free run keeps. Holding the profile's u(r) instead, as
//! the damped relaxation ([`super::relax`]) does, brings the −1 % g back: the 1e5 Earth
//! relaxed so for 3000 s still reads ⟨a_r⟩/g RMS 0.011.
//!
//! It costs one force evaluation an iteration. Masses, IDs and materials are untouched.

use super::quality::radii_of;
use super::IcError;
use crate::engine::{forces_at_rest, norm, ParticleState};
use crate::eos::MaterialTable;
use crate::physics::Physics;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::Particles;
use nalgebra::{DMatrix, DVector};

/// Iterations a body's `settle_iterations` usually takes (the figures of
/// `examples/equilibrium/README.md`).
pub const DEFAULT_ITERATIONS: usize = 8;
/// The Jacobi factor β of the particle-scale step (0.3 diverges on a 1e5 Earth).
const LOCAL_STEP: f64 = 0.15;
/// Largest particle-scale move an iteration, as a fraction of the particle's support H.
const MAX_LOCAL_STEP: f64 = 0.05;
/// Radial bins of the coarse step (fewer where the particles are too few: at least
/// [`MIN_BIN_PARTICLES`] a bin).
const BINS: usize = 40;
const MIN_BIN_PARTICLES: usize = 100;
/// Radii within this fraction of the largest count as one shell's.
const SAME_SHELL: f64 = 1e-9;

/// What the settling did.
#[derive(Debug, Clone, PartialEq)]
pub struct Settling {
    pub iterations: usize,
    /// The mass-weighted RMS of |a| H/c (m/s) at each evaluation, the first before any move:
    /// the speed a particle's force gives it over its own crossing time.
    pub residual_m_s: Vec<f64>,
    /// The largest |ξ| (m) of each coarse step.
    pub coarse_step_m: Vec<f64>,
}

/// Moves `particles` of `profile` for `iterations` force evaluations under `physics` (see
/// the module notes).
pub fn settle(
    profile: &RadialProfile,
    particles: &mut Particles,
    table: &MaterialTable,
    physics: Physics,
    iterations: usize,
) -> Result<Settling, IcError> {
    let index = IdIndex::new(particles)?;
    let mut report = Settling {
        iterations,
        residual_m_s: Vec::with_capacity(iterations + 1),
        coarse_step_m: Vec::with_capacity(iterations),
    };
    for k in 0..=iterations {
        let st = forces_at_rest(particles.clone(), table, physics)
            .map_err(|e| IcError::Invalid(format!("settling: {e}")))?;
        report.residual_m_s.push(crossing_residual(&st));
        if k == iterations {
            adopt_evaluated_state(profile, particles, &index, &st);
            break;
        }
        let radii = radii_of(&st.particles.positions_m);
        let bins = RadialBins::of(
            &radii,
            &st.particles.material_ids,
            BINS.min(radii.len() / MIN_BIN_PARTICLES).max(1),
        );
        let means = bins.means(&st, &radii);
        let xi = coarse_displacement(profile, &bins.r_m, &means)?;
        report
            .coarse_step_m
            .push(xi.values.iter().fold(0.0, |m, x| m.max(x.abs())));
        let compression = xi.compression();
        let q = &st.particles;
        for (i, &r) in radii.iter().enumerate() {
            let j = index.of_id(q.ids[i]);
            let (x, h) = (q.positions_m[i], q.smoothing_lengths_m[i]);
            let rhat = if r > 0.0 { x.map(|c| c / r) } else { [0.0; 3] };
            let local = local_step(
                st.acc_m_s2[i],
                rhat,
                means.f[bins.of[i]],
                h,
                st.sound_speed_m_s[i],
            );
            let radial = xi.at(r);
            for d in 0..3 {
                particles.positions_m[j][d] = x[d] + local[d] + radial * rhat[d];
            }
            particles.smoothing_lengths_m[j] = h;
            // On the layer's isentrope at the density the coarse step will give it.
            let rho = q.densities_kg_m3[i] * (1.0 + compression.at(r));
            particles.internal_energies_j_kg[j] =
                profile.energy_at_density_in_layer(rho, q.material_ids[i]);
        }
    }
    Ok(report)
}

/// The last evaluation's density, pressure, temperature and support, and u on the layer's
/// isentrope at that density, so that the file written says what a run will start from.
fn adopt_evaluated_state(
    profile: &RadialProfile,
    particles: &mut Particles,
    index: &IdIndex,
    st: &ParticleState,
) {
    let q = &st.particles;
    for i in 0..q.len() {
        let j = index.of_id(q.ids[i]);
        particles.internal_energies_j_kg[j] =
            profile.energy_at_density_in_layer(q.densities_kg_m3[i], q.material_ids[i]);
        particles.densities_kg_m3[j] = q.densities_kg_m3[i];
        particles.pressures_pa[j] = q.pressures_pa[i];
        particles.smoothing_lengths_m[j] = q.smoothing_lengths_m[i];
        if let (Some(t), Some(tq)) = (particles.temperatures_k.as_mut(), q.temperatures_k.as_ref())
        {
            t[j] = tq[i];
        }
    }
}

/// The mass-weighted RMS of |a_i| H_i/c_i (m/s).
fn crossing_residual(st: &ParticleState) -> f64 {
    let q = &st.particles;
    let (mut s2, mut m) = (0.0, 0.0);
    for i in 0..q.len() {
        let t = q.smoothing_lengths_m[i] / st.sound_speed_m_s[i].max(f64::MIN_POSITIVE);
        s2 += q.masses_kg[i] * norm(st.acc_m_s2[i]).powi(2) * t * t;
        m += q.masses_kg[i];
    }
    (s2 / m).sqrt()
}

/// The particle-scale move (m): β (a − f r̂) H²/c², at most [`MAX_LOCAL_STEP`] H long.
fn local_step(a: [f64; 3], rhat: [f64; 3], f: f64, h: f64, c: f64) -> [f64; 3] {
    let scale = LOCAL_STEP * h * h / (c * c).max(f64::MIN_POSITIVE);
    let step: [f64; 3] = std::array::from_fn(|d| (a[d] - f * rhat[d]) * scale);
    let len = norm(step);
    if len > MAX_LOCAL_STEP * h {
        step.map(|s| s * MAX_LOCAL_STEP * h / len)
    } else {
        step
    }
}

/// Where particle IDs sit in the caller's order (the engine hands them back in its own).
struct IdIndex {
    first: u64,
    slot: Vec<usize>,
}

impl IdIndex {
    fn new(p: &Particles) -> Result<Self, IcError> {
        let first = p.ids.iter().copied().min().unwrap_or(0);
        let mut slot = vec![usize::MAX; p.len()];
        for (i, &id) in p.ids.iter().enumerate() {
            let k = (id - first) as usize;
            if k >= slot.len() || slot[k] != usize::MAX {
                return Err(IcError::Invalid(format!(
                    "settling: particle IDs must be {} consecutive numbers from {first}; ID {id} is not",
                    p.len()
                )));
            }
            slot[k] = i;
        }
        Ok(IdIndex { first, slot })
    }

    fn of_id(&self, id: u64) -> usize {
        self.slot[(id - self.first) as usize]
    }
}

/// Radial bins of about equal particle count, a shell of equal radii never split (BALLIC
/// shells sit at one radius) and a new bin begun wherever the material changes: each bin's
/// mean radius (m), increasing, and each particle's bin.
struct RadialBins {
    r_m: Vec<f64>,
    of: Vec<usize>,
}

/// A bin's means: radial acceleration f (m/s²), density (kg/m³) and ρc² (Pa).
struct BinMeans {
    f: Vec<f64>,
    rho_kg_m3: Vec<f64>,
    bulk_pa: Vec<f64>,
}

impl RadialBins {
    fn of(radii: &[f64], materials: &[i32], count: usize) -> Self {
        let mut order: Vec<usize> = (0..radii.len()).collect();
        order.sort_by(|&a, &b| radii[a].total_cmp(&radii[b]));
        let per = radii.len().div_ceil(count.max(1));
        // Radii closer than this are one shell's (BALLIC's differ by rounding, ~1e-13 R).
        let same = SAME_SHELL * radii.iter().copied().fold(0.0, f64::max);
        let mut of = vec![0; radii.len()];
        let (mut sum, mut n): (Vec<f64>, Vec<usize>) = (vec![0.0], vec![0]);
        let mut last = f64::NEG_INFINITY;
        let mut last_material = None;
        for &i in &order {
            let full = n[n.len() - 1] >= per && radii[i] > last + same;
            let boundary = last_material.is_some_and(|m| m != materials[i]);
            if full || boundary {
                sum.push(0.0);
                n.push(0);
            }
            let b = n.len() - 1;
            of[i] = b;
            sum[b] += radii[i];
            n[b] += 1;
            last = radii[i];
            last_material = Some(materials[i]);
        }
        let r_m = sum.iter().zip(&n).map(|(s, &c)| s / c as f64).collect();
        RadialBins { r_m, of }
    }

    fn means(&self, st: &ParticleState, radii: &[f64]) -> BinMeans {
        let q = &st.particles;
        let nb = self.r_m.len();
        let (mut f, mut rho, mut bulk, mut m) =
            (vec![0.0; nb], vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]);
        for (i, &r) in radii.iter().enumerate() {
            let (b, w) = (self.of[i], q.masses_kg[i]);
            if r > 0.0 {
                let (x, a) = (q.positions_m[i], st.acc_m_s2[i]);
                f[b] += w * (a[0] * x[0] + a[1] * x[1] + a[2] * x[2]) / r;
            }
            let (rho_i, c) = (q.densities_kg_m3[i], st.sound_speed_m_s[i]);
            rho[b] += w * rho_i;
            bulk[b] += w * rho_i * c * c;
            m[b] += w;
        }
        let per_mass = |v: Vec<f64>| v.iter().zip(&m).map(|(s, w)| s / w).collect();
        BinMeans {
            f: per_mass(f),
            rho_kg_m3: per_mass(rho),
            bulk_pa: per_mass(bulk),
        }
    }
}

/// ξ (m) at the bins' radii, linear between them (ξ ∝ r inside the first, constant beyond
/// the last), and its compression −r⁻² d(r²ξ)/dr.
struct RadialField {
    r_m: Vec<f64>,
    values: Vec<f64>,
}

impl RadialField {
    fn at(&self, r: f64) -> f64 {
        let (rs, v) = (&self.r_m, &self.values);
        let j = rs.partition_point(|&rb| rb < r);
        if j == 0 {
            v[0] * r / rs[0]
        } else if j == rs.len() {
            v[j - 1]
        } else {
            let t = (r - rs[j - 1]) / (rs[j] - rs[j - 1]);
            v[j - 1] + t * (v[j] - v[j - 1])
        }
    }

    /// −r⁻² d(r²ξ)/dr (Δρ/ρ) at the same radii, by central differences of r²ξ (0 at the
    /// centre; one-sided at the last bin).
    fn compression(&self) -> RadialField {
        let (rs, xi) = (&self.r_m, &self.values);
        let n = rs.len();
        let y = |b: usize| xi[b] * rs[b] * rs[b];
        let values = (0..n)
            .map(|b| {
                let (r0, y0) = if b == 0 {
                    (0.0, 0.0)
                } else {
                    (rs[b - 1], y(b - 1))
                };
                let (r1, y1) = if b + 1 < n {
                    (rs[b + 1], y(b + 1))
                } else {
                    (rs[b], y(b))
                };
                -(y1 - y0) / (r1 - r0) / (rs[b] * rs[b])
            })
            .collect();
        RadialField {
            r_m: rs.clone(),
            values,
        }
    }
}

/// The coarse step: ξ at the bins' radii from the linearised static radial force equation
/// (module notes), finite volumes in y = r²ξ with the bins' radii as nodes, the centre (y =
/// 0) the inner boundary and ΔP = 0 at the profile's surface.
fn coarse_displacement(
    profile: &RadialProfile,
    r: &[f64],
    means: &BinMeans,
) -> Result<RadialField, IcError> {
    let n = r.len();
    let surface = profile.radius_m().max(r[n - 1]);
    // Face b lies between node b − 1 (the centre for b = 0) and node b; face n is the surface.
    let face = |b: usize| match b {
        0 => 0.5 * r[0],
        b if b == n => surface,
        b => 0.5 * (r[b - 1] + r[b]),
    };
    // The pressure term's coupling across face b (1 ≤ b < n), per unit width and density.
    // ρc² across a face is the harmonic mean of the two sides' (the face midway), so that
    // ΔP = −ρc² ∇·ξ stays continuous where a material boundary makes ρc² jump.
    let coupling = |b: usize| {
        let (k0, k1) = (means.bulk_pa[b - 1], means.bulk_pa[b]);
        let k = 2.0 * k0 * k1 / (k0 + k1);
        k / ((r[b] - r[b - 1]) * face(b).powi(2))
    };
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut rhs = DVector::<f64>::zeros(n);
    for b in 0..n {
        let scale = 1.0 / (means.rho_kg_m3[b] * (face(b + 1) - face(b)));
        let g = super::model_gravity(profile, r[b]);
        a[(b, b)] = 4.0 * g / r[b].powi(3);
        // Across the inner face, to the centre (y = 0) or node b − 1.
        let inner = if b == 0 {
            means.bulk_pa[0] / (r[0] * face(0).powi(2))
        } else {
            coupling(b)
        };
        a[(b, b)] -= inner * scale;
        if b > 0 {
            a[(b, b - 1)] = inner * scale;
        }
        if b + 1 < n {
            let outer = coupling(b + 1) * scale;
            a[(b, b)] -= outer;
            a[(b, b + 1)] = outer;
        }
        rhs[b] = -means.f[b];
    }
    let y = a.lu().solve(&rhs).ok_or_else(|| {
        IcError::Invalid("settling: the linearised radial force equation is singular".into())
    })?;
    let values: Vec<f64> = (0..n).map(|b| y[b] / (r[b] * r[b])).collect();
    if values.iter().any(|v| !v.is_finite()) {
        return Err(IcError::Invalid(
            "settling: the coarse radial step is not finite (a bin with no density or sound speed?)"
                .into(),
        ));
    }
    Ok(RadialField {
        r_m: r.to_vec(),
        values,
    })
}

//! A Kelvin–Helmholtz shear layer in a periodic box and the linear theory of its own profile
//! (`tests/kelvin_helmholtz.rs`, `examples/kelvin_helmholtz.rs`).
//!
//! The layer: granite at ρ0 in the band |y − L_y/2| < L_y/4 moving at +V along x, granite at
//! ρ0/ratio outside it at −V, both profiles smooth over a half-thickness of 1/32 of the
//! wavelength, at one pressure (1 GPa), on one lattice of spacing 1 m (masses ∝ ρ), one
//! wavelength along x (48 spacings unless [`Layer::spacings`] says otherwise, so the
//! half-thickness is 1.5 spacings), V a fifth of the lower sound speed; the paper's viscosity
//! with the Balsara switch, signal-velocity time steps, gravity off.
//!
//! The linear rate is that of the incompressible equation for a stratified shear layer
//! without gravity, (ρ (U − c)² η')' = k² ρ (U − c)² η for the displacement amplitude η
//! (Drazin & Reid 1981, §44 with g = 0), solved here by shooting: a resolved layer grows more
//! slowly than a vortex sheet (Chandrasekhar 1961, §101: σ = k ΔU √(ρ_d ρ_l)/(ρ_d + ρ_l)),
//! to 0.72 of its rate at a density ratio of 2 and 0.87 at 8 for this profile. A run is
//! seeded with that mode's velocity field and measures the mode's amplitude by projection.
//!
//! The kernel matters: on a sheared lattice, Wendland C2 with 80 neighbours is not quiet.
//! The unseeded layer's mode grows from round-off to 2.2e-8 m over three linear e-folding
//! times (5.3e-14 m with Wendland C4 and 200 neighbours), and the seeded mode grows at
//! 0.6–0.7 of the linear rate against 0.83–0.86 with C4 (`examples/README.md`).

use gi::engine::Simulation;
use gi::eos::{Eos, MaterialTable};
use gi::fit::least_squares_line;
use gi::kernel::Kernel;
use gi::physics::{CourantCondition, DensityEstimate, Gravity, Physics};
use gi_analysis::snapshot::Particles;
use num_complex::Complex64;

#[path = "equilibrium.rs"]
mod equilibrium;
use equilibrium::energy_at_pressure;

/// The shear layer's half-thickness a over its wavelength: velocity V tanh(d/a) and density
/// ρ_l + (ρ_d − ρ_l)(1 + tanh(d/a))/2 at a signed distance d from the interface (d > 0 in
/// the dense band); 1.5 lattice spacings at 48 spacings a wavelength.
const HALF_THICKNESS_PER_WAVELENGTH: f64 = 1.5 / 48.0;

/// The layer's profile across an interface.
#[derive(Debug, Clone, Copy)]
struct Profile {
    /// Half-thickness a (m).
    a_m: f64,
    /// Densities far from the interface (kg/m³), light and dense.
    rho_l: f64,
    rho_d: f64,
}

impl Profile {
    /// dU/dd over V (1/m) at signed distance `d_m` (m) from an interface.
    fn shear_rate(&self, d_m: f64) -> f64 {
        let t = (d_m / self.a_m).tanh();
        (1.0 - t * t) / self.a_m
    }

    /// The eigenvalue c (m/s) of the vortex sheet with these densities and speeds ±`speed`
    /// (m/s): its growth rate is k Im c.
    fn vortex_sheet(&self, speed: f64) -> Complex64 {
        let (rho_l, rho_d) = (self.rho_l, self.rho_d);
        Complex64::new(
            (rho_d - rho_l) / (rho_d + rho_l) * speed,
            2.0 * speed * (rho_d * rho_l).sqrt() / (rho_d + rho_l),
        )
    }

    /// (U/V, ρ (kg/m³)) at signed distance `d_m` (m) from an interface.
    fn at(&self, d_m: f64) -> (f64, f64) {
        let t = (d_m / self.a_m).tanh();
        (t, self.rho_l + (self.rho_d - self.rho_l) * 0.5 * (1.0 + t))
    }
}

/// The growing eigenmode of the Rayleigh equation on the profile: the eigenvalue c (m/s;
/// growth rate k Im c) and the displacement amplitude η, η' on a grid of signed distances.
struct Mode {
    k: f64,
    c: Complex64,
    /// Signed distances (m), ascending, and η (m), η' there.
    d_m: Vec<f64>,
    eta: Vec<[Complex64; 2]>,
}

impl Mode {
    /// The growing mode of wavenumber `k` (1/m) on the profile with speed `speed` (m/s),
    /// with η ∝ e^(∓kd) beyond ±`reach_m`: found by shooting from both sides to d = 0
    /// (RK4) and a secant on c started from the vortex sheet's.
    fn growing(k: f64, speed: f64, profile: Profile, reach_m: f64) -> Mode {
        let steps = 4000;
        let coefficient = |d: f64, c: Complex64| {
            let (u, rho) = profile.at(d);
            let w = u * speed - c;
            rho * w * w
        };
        // (d, η, ψ = ρ W² η') from `start`, where η = 1 decays outwards, to d = 0.
        let shoot = |c: Complex64, start: f64| {
            let h = -start / steps as f64;
            let rhs = |d: f64, y: [Complex64; 2]| {
                let r = coefficient(d, c);
                [y[1] / r, k * k * r * y[0]]
            };
            let outward = if start < 0.0 { k } else { -k };
            let mut y = [Complex64::new(1.0, 0.0), coefficient(start, c) * outward];
            let mut path = vec![(start, y)];
            let add =
                |y: [Complex64; 2], s: [Complex64; 2], f: f64| [y[0] + s[0] * f, y[1] + s[1] * f];
            let mut d = start;
            for _ in 0..steps {
                let k1 = rhs(d, y);
                let k2 = rhs(d + 0.5 * h, add(y, k1, 0.5 * h));
                let k3 = rhs(d + 0.5 * h, add(y, k2, 0.5 * h));
                let k4 = rhs(d + h, add(y, k3, h));
                for m in 0..2 {
                    y[m] += (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]) * (h / 6.0);
                }
                d += h;
                path.push((d, y));
            }
            path
        };
        let mismatch = |c: Complex64| {
            let (below, above) = (shoot(c, -reach_m), shoot(c, reach_m));
            let (b, a) = (below[steps].1, above[steps].1);
            b[1] * a[0] - a[1] * b[0]
        };
        let sheet = profile.vortex_sheet(speed);
        let (mut c0, mut c1) = (sheet, 0.9 * sheet);
        let (mut f0, mut f1) = (mismatch(c0), mismatch(c1));
        for _ in 0..60 {
            if (c1 - c0).norm() <= 1e-12 * c1.norm() {
                break;
            }
            let c2 = c1 - f1 * (c1 - c0) / (f1 - f0);
            (c0, f0) = (c1, f1);
            (c1, f1) = (c2, mismatch(c2));
        }
        // Both halves joined at d = 0, the upper one scaled to the lower one's η there.
        let (below, above) = (shoot(c1, -reach_m), shoot(c1, reach_m));
        let scale = below[steps].1[0] / above[steps].1[0];
        let mut d_m = Vec::new();
        let mut eta = Vec::new();
        let halves = below.iter().map(|&(d, y)| (d, y, Complex64::new(1.0, 0.0)));
        let upper = above.iter().rev().skip(1).map(|&(d, y)| (d, y, scale));
        for (d, y, s) in halves.chain(upper) {
            d_m.push(d);
            eta.push([y[0] * s, y[1] * s / coefficient(d, c1)]);
        }
        Mode { k, c: c1, d_m, eta }
    }

    /// The growth rate k Im c (1/s).
    fn rate(&self) -> f64 {
        self.k * self.c.im
    }

    /// η and η' at signed distance `d_m` (m), linear between grid points (held beyond).
    fn at(&self, d_m: f64) -> [Complex64; 2] {
        let s = self
            .d_m
            .partition_point(|&d| d < d_m)
            .clamp(1, self.d_m.len() - 1);
        let (d0, d1) = (self.d_m[s - 1], self.d_m[s]);
        let f = ((d_m - d0) / (d1 - d0)).clamp(0.0, 1.0);
        let (a, b) = (self.eta[s - 1], self.eta[s]);
        [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f]
    }
}

/// What a run varies: the density ratio, the scheme's density, the kernel and its
/// neighbour count, the seed and the resolution.
#[derive(Debug, Clone, Copy)]
pub struct Layer {
    /// ρ_d/ρ_l.
    pub ratio: f64,
    pub density: DensityEstimate,
    pub kernel: Kernel,
    /// Neighbours inside each support radius.
    pub neighbours: usize,
    /// The seed's v_y amplitude over V (0: unseeded).
    pub seed: f64,
    /// Lattice spacings a wavelength, along x and (two layers) along y; the layer's
    /// half-thickness scales with it.
    pub spacings: usize,
}

impl Layer {
    /// The layer at `ratio` with `density`, Wendland C4 with 200 neighbours, seeded at 0.02 V,
    /// 48 lattice spacings a wavelength.
    pub fn new(ratio: f64, density: DensityEstimate) -> Layer {
        Layer {
            ratio,
            density,
            kernel: Kernel::WendlandC4,
            neighbours: 200,
            seed: 0.02,
            spacings: 48,
        }
    }

    /// The support radius (lattice spacings, m) holding `neighbours` lattice sites.
    fn support_m(&self) -> f64 {
        (3.0 * self.neighbours as f64 / (4.0 * std::f64::consts::PI)).cbrt()
    }

    /// Lattice spacings along z: the fewest that keep the support radius below half of it.
    fn depth(&self) -> usize {
        (2.0 * self.support_m()).floor() as usize + 1
    }
}

/// A run's record. The vortex sheet's rate and the reference amplitude are read by the
/// example's report only, not by the test.
#[derive(Debug, Clone)]
#[allow(dead_code)]
pub struct Run {
    /// The linear rate of the layer's profile and the vortex sheet's (1/s).
    pub linear_per_s: f64,
    pub sheet_per_s: f64,
    /// The displacement amplitude ε (m) a seed of 0.02 V gives, for scale.
    pub reference_amplitude_m: f64,
    /// (t (s), the mode's amplitude |A| (m)) after each step.
    pub history: Vec<(f64, f64)>,
}

impl Run {
    /// The least-squares growth rate (1/s) of ln |A| from half a linear e-folding time to the
    /// end, past the seed's adjustment to the discrete layer.
    pub fn growth_per_s(&self) -> f64 {
        let fit: Vec<(f64, f64)> = self
            .history
            .iter()
            .filter(|(t, _)| *t >= 0.5 / self.linear_per_s)
            .map(|&(t, a)| (t, a.ln()))
            .collect();
        least_squares_line(&fit)
            .expect("the fitted window holds many steps")
            .0
    }
}

/// Runs `layer` for `linear_times` linear e-folding times.
pub fn run(layer: &Layer, linear_times: f64) -> Run {
    let table = MaterialTable::builtin();
    let granite = table.by_name("granite").unwrap();
    let eos = gi::eos::MaterialEos::new(granite).unwrap();
    let (rho_d, p_pa) = (granite.rho0_kg_m3(), 1e9);
    let rho_l = rho_d / layer.ratio;
    let sound = |rho: f64| {
        eos.state(rho, energy_at_pressure(&eos, rho, p_pa))
            .sound_speed_m_s
    };
    let speed = 0.2 * sound(rho_d).min(sound(rho_l));
    let (n_xy, n_z) = (layer.spacings, layer.depth());
    let (lx, ly, lz) = (n_xy as f64, n_xy as f64, n_z as f64);
    let k = 2.0 * std::f64::consts::PI / lx;
    let profile = Profile {
        a_m: HALF_THICKNESS_PER_WAVELENGTH * lx,
        rho_l,
        rho_d,
    };
    let mode = Mode::growing(k, speed, profile, 0.25 * ly);
    // Signed distance into the dense band from the nearer interface, and its sign along y
    // (the upper interface's frame is the lower one's mirrored).
    let across = |y: f64| match y < 0.5 * ly {
        true => (y - 0.25 * ly, 1.0),
        false => (0.75 * ly - y, -1.0),
    };
    let i = Complex64::i();
    let c = mode.c;
    // The mode's velocity from its displacement amplitude η (the Rayleigh equation's
    // unknown): v_d = Re(ε ik (U − c) η e^(ikx)), and u = Re(−ε ((U − c) η)' e^(ikx)) from
    // incompressibility.
    let w = |d: f64| profile.at(d).0 * speed - c;
    let per_seed_m = speed / (k * (w(0.0) * mode.at(0.0)[0]).norm());
    let eps = layer.seed * per_seed_m;
    let mut p = Particles::default();
    for ix in 0..n_xy {
        for iy in 0..n_xy {
            for iz in 0..n_z {
                let x = [ix, iy, iz].map(|c| c as f64 + 0.5);
                let (d, sign) = across(x[1]);
                let (u, rho) = profile.at(d);
                let [eta, deta] = mode.at(d);
                let wave = (i * k * x[0]).exp() * eps;
                let shear = speed * profile.shear_rate(d);
                p.positions_m.push(x);
                p.velocities_m_s.push([
                    u * speed - ((shear * eta + w(d) * deta) * wave).re,
                    sign * (i * k * w(d) * eta * wave).re,
                    0.0,
                ]);
                p.masses_kg.push(rho);
                p.densities_kg_m3.push(rho);
                p.internal_energies_j_kg
                    .push(energy_at_pressure(&eos, rho, p_pa));
            }
        }
    }
    let n = p.positions_m.len();
    p.pressures_pa = vec![p_pa; n];
    p.smoothing_lengths_m = vec![layer.support_m(); n];
    p.ids = (0..n as u64).collect();
    p.material_ids = vec![granite.id(); n];
    let physics = Physics {
        gravity: Gravity::None,
        density: layer.density,
        kernel: layer.kernel,
        neighbours: layer.neighbours,
        balsara: true,
        surface_correction: false,
        courant_condition: CourantCondition::SignalVelocity,
        // SWIFT's weight: a shear layer has no strong shock to resolve.
        courant_approach_weight: 3.0,
        periodic_box_m: Some([lx, ly, lz]),
        ..Physics::default()
    };
    let mut sim = Simulation::new(p, &table, physics).unwrap();
    // The mode's amplitude |A| (m, ε at the start) from v_d ≈ Re(A g), g = ik (U − c) η e^(ikx):
    // A = 2 Σ conj(g) v_d / Σ |g|² over each interface's particles, averaged over both.
    let amplitude = |sim: &Simulation| {
        let p = &sim.state.particles;
        let mut sums = [(Complex64::new(0.0, 0.0), 0.0); 2];
        for (x, v) in p.positions_m.iter().zip(&p.velocities_m_s) {
            let (d, sign) = across(x[1]);
            let g = i * k * w(d) * mode.at(d)[0] * (i * k * x[0]).exp();
            let side = usize::from(sign < 0.0);
            sums[side].0 += g.conj() * (sign * v[1]);
            sums[side].1 += g.norm_sqr();
        }
        sums.iter().map(|(a, g2)| 2.0 * a.norm() / g2).sum::<f64>() / 2.0
    };
    let t_end = linear_times / mode.rate();
    let mut history = vec![(0.0, amplitude(&sim))];
    while sim.time_s < t_end {
        let dt = sim.time_step().min(t_end - sim.time_s);
        sim.step(dt).unwrap();
        history.push((sim.time_s, amplitude(&sim)));
    }
    Run {
        linear_per_s: mode.rate(),
        sheet_per_s: k * profile.vortex_sheet(speed).im,
        reference_amplitude_m: 0.02 * per_seed_m,
        history,
    }
}

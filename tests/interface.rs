//! The interface scheme (`density = "evolved"`, `sph::evolved`) at a core–mantle boundary:
//! the density on either side of an iron/granite boundary against the planet's profile,
//! against eq. 7's summation density, and a contact discontinuity in pressure equilibrium.

use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::ic::{generate, IcOptions, Method};
use gi::physics::{DensityEstimate, Gravity, Physics, PressureForce};
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::Particles;

fn iron_granite_planet(n: usize) -> (Particles, RadialProfile) {
    let table = MaterialTable::builtin();
    let layers = [("iron", 0.3), ("granite", 0.7)]
        .map(|(m, f)| (table.tillotson(m, "test").unwrap().clone(), f));
    let profile = solve(&PlanetSpec::isentropic(&layers, EARTH_MASS_KG))
        .unwrap()
        .profile;
    let (p, _) = generate(&profile, &IcOptions::new(Method::Ballic, n)).unwrap();
    (p, profile)
}

fn radius(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// Mean ρ/ρ_model − 1 of the particles `pick` selects, ρ_model in each particle's own layer
/// at its present radius.
fn mean_error(p: &Particles, profile: &RadialProfile, pick: &[bool]) -> f64 {
    let idx: Vec<usize> = (0..p.len()).filter(|&i| pick[i]).collect();
    idx.iter()
        .map(|&i| {
            let model = profile
                .state_in_layer(radius(p.positions_m[i]), p.material_ids[i])
                .rho_kg_m3;
            p.densities_kg_m3[i] / model - 1.0
        })
        .sum::<f64>()
        / idx.len() as f64
}

/// The core's outermost and the mantle's innermost shell of BALLIC particles, by ID.
fn boundary_shells(p: &Particles, profile: &RadialProfile) -> [Vec<u64>; 2] {
    let core = profile.material_id[0];
    let r: Vec<f64> = p.positions_m.iter().map(|&x| radius(x)).collect();
    let outer_core = (0..p.len())
        .filter(|&i| p.material_ids[i] == core)
        .map(|i| r[i])
        .fold(0.0, f64::max);
    let inner_mantle = (0..p.len())
        .filter(|&i| p.material_ids[i] != core)
        .map(|i| r[i])
        .fold(f64::INFINITY, f64::min);
    let shell = |at: f64| {
        (0..p.len())
            .filter(|&i| (r[i] / at - 1.0).abs() < 1e-9)
            .map(|i| p.ids[i])
            .collect()
    };
    [shell(outer_core), shell(inner_mantle)]
}

/// The two boundary shells' mean density errors and the planet's v_RMS (m/s) after
/// `seconds` of block steps with `density`, and the run's relative energy change.
fn settle(n: usize, density: DensityEstimate, seconds: f64) -> ([f64; 2], [f64; 2], f64, f64) {
    let (p, profile) = iron_granite_planet(n);
    let shells = boundary_shells(&p, &profile);
    let physics = Physics {
        density,
        ..Physics::default()
    };
    let mut sim = Simulation::new(p, &MaterialTable::builtin(), physics).unwrap();
    let energy = |s: &Simulation| {
        let (k, i, p) = s.state.energies();
        k + i + p
    };
    let e0 = energy(&sim);
    let errors = |s: &Simulation| {
        let p = &s.state.particles;
        shells.clone().map(|ids| {
            let pick: Vec<bool> = p.ids.iter().map(|id| ids.contains(id)).collect();
            mean_error(p, &profile, &pick)
        })
    };
    let start = errors(&sim);
    while sim.time_s < seconds {
        sim.step_block_within(4, seconds - sim.time_s).unwrap();
    }
    let (k, _, _) = sim.state.energies();
    let m: f64 = sim.state.particles.masses_kg.iter().sum();
    let e1 = energy(&sim);
    (
        start,
        errors(&sim),
        (2.0 * k / m).sqrt(),
        (e1 - e0) / e0.abs(),
    )
}

#[test]
fn the_core_mantle_boundary_keeps_its_density_with_the_evolved_scheme() {
    let (n, t) = (10_000, 600.0);
    let (sum0, sum1, sum_v, sum_e) = settle(n, DensityEstimate::Summation, t);
    let (evo0, evo1, evo_v, evo_e) = settle(n, DensityEstimate::Evolved, t);
    let pc = |e: [f64; 2]| format!("core {:+.2} %, mantle {:+.2} %", 100.0 * e[0], 100.0 * e[1]);
    println!(
        "summation: at 0 s {}, at {t} s {}; v_RMS {sum_v:.1} m/s, energy {sum_e:+.2e}",
        pc(sum0),
        pc(sum1)
    );
    println!(
        "evolved:   at 0 s {}, at {t} s {}; v_RMS {evo_v:.1} m/s, energy {evo_e:+.2e}",
        pc(evo0),
        pc(evo1)
    );
    let worst = |e: [f64; 2]| e[0].abs().max(e[1].abs());
    assert!(
        worst(evo0) < 1e-12,
        "the evolved density starts on the profile"
    );
    // Eq. 7 smooths the 2.6× jump over a kernel (measured: −7.5 % and +16.9 % at 1e4).
    assert!(worst(sum0) > 0.05, "summation {}", pc(sum0));
    // Measured at 600 s: 2.9 % evolved (the core's shell compressed), 16.0 % summation.
    assert!(worst(evo1) < 0.06, "evolved {}", pc(evo1));
    assert!(
        worst(evo1) < 0.4 * worst(sum1),
        "{} against {}",
        pc(evo1),
        pc(sum1)
    );
    assert!(evo_v < 1.2 * sum_v, "v_RMS {evo_v} against {sum_v}");
    // Measured: −3.1e-6 (summation −2.1e-6).
    assert!(evo_e.abs() < 1e-5, "energy {evo_e:e}");
}

/// The specific energy (J/kg) at which `eos` has pressure `p_pa` at density `rho` (bisection;
/// Tillotson's pressure rises with u at fixed ρ).
fn energy_at_pressure(eos: &gi::eos::MaterialEos, rho: f64, p_pa: f64) -> f64 {
    use gi::eos::Eos;
    let (mut lo, mut hi) = (0.0, 1e9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        match eos.pressure(rho, mid) < p_pa {
            true => lo = mid,
            false => hi = mid,
        }
    }
    0.5 * (lo + hi)
}

/// A cube of granite at ρ0 inside a cube of granite at ρ0/4, at one pressure (1 GPa), on one
/// lattice (so the masses differ 4×; Saitoh & Makino's square test in 3D), gravity off: the
/// accelerations at t = 0 of the particles within two kernel radii of the inner cube's faces
/// and more than two from the outer faces. Returns (mean |a| there, P/(ρ0 d) as the scale).
fn contact_accelerations(density: DensityEstimate) -> (f64, f64) {
    let table = MaterialTable::builtin();
    let granite = table.by_name("granite").unwrap();
    let eos = gi::eos::MaterialEos::new(granite).unwrap();
    let (rho0, p_pa, d) = (granite.rho0_kg_m3(), 1e9, 1.0);
    let (u_dense, u_light) = (
        energy_at_pressure(&eos, rho0, p_pa),
        energy_at_pressure(&eos, 0.25 * rho0, p_pa),
    );
    let (half, inner) = (14i64, 6.0);
    let mut p = Particles::default();
    for i in -half..half {
        for j in -half..half {
            for k in -half..half {
                let x = [i, j, k].map(|c| (c as f64 + 0.5) * d);
                let dense = x.iter().all(|c| c.abs() < inner * d);
                let rho = if dense { rho0 } else { 0.25 * rho0 };
                p.positions_m.push(x);
                p.masses_kg.push(rho * d * d * d);
                p.densities_kg_m3.push(rho);
                p.internal_energies_j_kg
                    .push(if dense { u_dense } else { u_light });
            }
        }
    }
    let n = p.positions_m.len();
    p.velocities_m_s = vec![[0.0; 3]; n];
    p.pressures_pa = vec![p_pa; n];
    p.smoothing_lengths_m = vec![2.5 * d; n];
    p.ids = (0..n as u64).collect();
    p.material_ids = vec![granite.id(); n];
    let physics = Physics {
        gravity: Gravity::None,
        density,
        viscosity: false,
        surface_correction: false,
        ..Physics::default()
    };
    let sim = Simulation::new(p, &table, physics).unwrap();
    let s = &sim.state;
    // The support radius of the interior (a corner particle's is larger).
    let h = s
        .particles
        .smoothing_lengths_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let near_contact = |x: [f64; 3]| {
        let to_face = x
            .iter()
            .map(|c| (c.abs() - inner * d).abs())
            .fold(f64::INFINITY, f64::min);
        let inside = x.iter().all(|c| c.abs() < inner * d + 2.0 * h);
        let to_outer = x
            .iter()
            .map(|c| half as f64 * d - c.abs())
            .fold(f64::INFINITY, f64::min);
        (to_face < 2.0 * h || inside) && to_outer > 2.0 * h
    };
    let picked: Vec<f64> = (0..n)
        .filter(|&i| near_contact(s.particles.positions_m[i]))
        .map(|i| {
            let a = s.acc_m_s2[i];
            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
        })
        .collect();
    (
        picked.iter().sum::<f64>() / picked.len() as f64,
        p_pa / (rho0 * d),
    )
}

#[test]
fn a_contact_in_pressure_equilibrium_feels_no_pressure_force() {
    let (classic, scale) = contact_accelerations(DensityEstimate::Summation);
    let (evolved, _) = contact_accelerations(DensityEstimate::Evolved);
    println!(
        "mean |a| at the contact over P/(ρ0 d): summation {:.3e}, evolved {:.3e}",
        classic / scale,
        evolved / scale
    );
    // Eq. 7 smooths the 4× jump, so its pressures blip and the contact is pushed apart.
    assert!(classic > 0.01 * scale, "summation {classic:e}");
    // On one lattice the volumes are equal on both sides, so Σ_j V_j ∇W̄_ij vanishes by
    // symmetry: round-off (measured 4.5e-16 of the scale).
    assert!(evolved < 1e-14 * scale, "evolved {evolved:e}");
}

#[test]
fn the_interface_scheme_refuses_what_it_cannot_run() {
    let bad = [
        Physics {
            density: DensityEstimate::Evolved,
            hydro: false,
            ..Physics::default()
        },
        Physics {
            density: DensityEstimate::Evolved,
            energy: gi::physics::EnergyScheme::Isph,
            pressure_force: PressureForce::Variational,
            ..Physics::default()
        },
    ];
    for physics in bad {
        let e = physics.check().unwrap_err();
        println!("{e}");
        assert!(["density", "pressure_force"].contains(&e.key), "{e}");
    }
    // A particle with no density cannot start an evolved run, and is named.
    let (mut p, _) = iron_granite_planet(2000);
    p.densities_kg_m3[7] = 0.0;
    let physics = Physics {
        density: DensityEstimate::Evolved,
        ..Physics::default()
    };
    let e = Simulation::new(p.clone(), &MaterialTable::builtin(), physics)
        .err()
        .expect("refused");
    let text = e.to_string();
    assert!(
        text.contains(&format!("particle ID {}", p.ids[7])) && text.contains("initial density"),
        "{text}"
    );
}

//! Conservation in the engine (release mode, CI-sized): momentum and angular momentum to
//! round-off with symmetric (direct) gravity (for eq. 7's density and the interface
//! scheme's), momentum to round-off with the fast multipole method, and the energy drift of
//! an isolated planet in equilibrium with tree gravity.

use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::ic::{generate, IcOptions, Method};
use gi::physics::{DensityEstimate, Gravity, Physics};
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi_analysis::snapshot::Particles;

fn granite_planet(n: usize) -> Particles {
    let granite = MaterialTable::builtin()
        .tillotson("granite", "test")
        .unwrap()
        .clone();
    let spec = PlanetSpec::isentropic(&[(granite, 1.0)], 0.997 * EARTH_MASS_KG);
    let profile = solve(&spec).unwrap().profile;
    let opts = IcOptions {
        seed: 5,
        ..IcOptions::new(Method::Ballic, n)
    };
    generate(&profile, &opts).unwrap().0
}

fn total_energy(sim: &Simulation) -> f64 {
    let (k, i, p) = sim.state.energies();
    k + i + p
}

#[test]
fn momentum_and_angular_momentum_are_conserved_to_round_off() {
    for density in [DensityEstimate::Summation, DensityEstimate::Evolved] {
        momenta_are_conserved_with(density, Gravity::Direct);
    }
    // The fast multipole method's interactions are mutual: momentum to round-off, but not
    // angular momentum (its multipole pairs are not central forces).
    momenta_are_conserved_with(DensityEstimate::Summation, Gravity::Fmm);
}

fn momenta_are_conserved_with(density: DensityEstimate, gravity: Gravity) {
    let mut p = granite_planet(2000);
    // Spin the planet and stir it, so both momenta and the viscosity are exercised.
    let omega = 2e-4;
    for (i, (x, v)) in p
        .positions_m
        .iter()
        .zip(p.velocities_m_s.iter_mut())
        .enumerate()
    {
        let wobble = [
            ((i * 7) % 11) as f64 - 5.0,
            ((i * 5) % 13) as f64 - 6.0,
            ((i * 3) % 7) as f64 - 3.0,
        ];
        *v = [
            -omega * x[1] + 30.0 * wobble[0],
            omega * x[0] + 30.0 * wobble[1],
            30.0 * wobble[2],
        ];
    }
    let physics = Physics {
        gravity,
        density,
        ..Physics::default()
    };
    let mut sim = Simulation::new(p, &MaterialTable::builtin(), physics).unwrap();
    let (p0, l0) = sim.state.momenta();
    let scale_p: f64 = sim
        .state
        .particles
        .masses_kg
        .iter()
        .zip(&sim.state.particles.velocities_m_s)
        .map(|(m, v)| m * (v[0].abs() + v[1].abs() + v[2].abs()))
        .sum();
    let scale_l: f64 = (0..sim.state.particles.len())
        .map(|i| {
            let (x, v) = (
                sim.state.particles.positions_m[i],
                sim.state.particles.velocities_m_s[i],
            );
            sim.state.particles.masses_kg[i]
                * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
                * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        })
        .sum();
    for _ in 0..10 {
        let dt = sim.time_step();
        sim.step(dt).unwrap();
    }
    let (p1, l1) = sim.state.momenta();
    for k in 0..3 {
        assert!(
            (p1[k] - p0[k]).abs() < 1e-12 * scale_p,
            "{gravity:?}, {density:?}: momentum {k}: {} → {}",
            p0[k],
            p1[k]
        );
        println!(
            "{gravity:?}, {density:?}: Δp_{k} {:.1e}, ΔL_{k} {:.1e}",
            (p1[k] - p0[k]).abs() / scale_p,
            (l1[k] - l0[k]).abs() / scale_l
        );
        if gravity == Gravity::Fmm {
            continue;
        }
        assert!(
            (l1[k] - l0[k]).abs() < 1e-12 * scale_l,
            "{density:?}: angular momentum {k}: {} → {}",
            l0[k],
            l1[k]
        );
    }
    // The stirring was damped: viscosity turned kinetic into internal energy.
    assert!(sim.state.du_dt.iter().any(|&d| d > 0.0));
}

#[test]
fn isolated_planet_energy_drift_over_two_hours_is_small() {
    let mut sim = Simulation::new(
        granite_planet(10_000),
        &MaterialTable::builtin(),
        Physics::default(),
    )
    .unwrap();
    let e0 = total_energy(&sim);
    let (k0, _, p0) = sim.state.energies();
    let mut steps = 0;
    let mut v_rms_max: f64 = 0.0;
    while sim.time_s < 2.0 * 3600.0 {
        let dt = sim.time_step();
        sim.step(dt).unwrap();
        steps += 1;
        let (k, _, _) = sim.state.energies();
        let m: f64 = sim.state.particles.masses_kg.iter().sum();
        v_rms_max = v_rms_max.max((2.0 * k / m).sqrt());
    }
    let drift = (total_energy(&sim) - e0) / e0.abs();
    println!(
        "{steps} global steps to {:.0} s: relative energy drift {drift:.3e} (E_kin0 {k0:.3e} J, E_pot0 {p0:.3e} J), max v_rms {v_rms_max:.1} m/s, floors {:?}",
        sim.time_s, sim.state.floors
    );
    // Measured: 1.07e-5 over the two hours.
    assert!(drift.abs() < 5e-5, "energy drift {drift:e}");
}

#[test]
fn block_time_steps_conserve_energy_and_span_several_rungs() {
    let mut sim = Simulation::new(
        granite_planet(5_000),
        &MaterialTable::builtin(),
        Physics::default(),
    )
    .unwrap();
    let e0 = total_energy(&sim);
    let (mut blocks, mut longest) = (0, 0.0f64);
    while sim.time_s < 0.5 * 3600.0 {
        let delta = sim.step_block(4).unwrap();
        longest = longest.max(delta);
        blocks += 1;
    }
    let drift = (total_energy(&sim) - e0) / e0.abs();
    println!("{blocks} block steps (longest {longest:.1} s) to {:.0} s: relative energy drift {drift:.3e}", sim.time_s);
    // Measured: −6.6e-7 over the half hour.
    assert!(
        drift.abs() < 2e-6,
        "energy drift with block steps {drift:e}"
    );
    // The planet's time steps differ by more than a factor two, so blocks hold several rungs.
    assert!(
        longest > 2.0 * sim.time_step(),
        "block {longest} vs smallest step {}",
        sim.time_step()
    );
}

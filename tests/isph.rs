//! ISPH in a purely adiabatic expansion (no viscosity, no gravity): every particle's u stays
//! on the isentrope through its initial state to the table's interpolation error and never
//! falls below the cold curve; classic SPH, integrating du/dt, wanders off (the paper's
//! Fig. 8).

#[path = "common/ball.rs"]
mod ball;

use gi::engine::Simulation;
use gi::eos::{integrate_isentrope, Eos, MaterialTable, TillotsonEos};
use gi::physics::{DensityEstimate, EnergyScheme, Gravity, Physics};
use gi_analysis::snapshot::Particles;
use std::collections::HashMap;

/// A compressed, warm granite ball, expanding homologously.
fn expanding_granite_ball(eos: &TillotsonEos) -> Particles {
    let rho = 1.3 * eos.params().rho0_kg_m3;
    let u = eos.cold_energy(rho) + eos.params().cv_j_kg_k * 1000.0;
    ball::expanding_ball(rho, u, eos.params().id)
}

/// Largest |u − u_isentrope(ρ)| / u over particles at `t_end_s`, with u_isentrope through
/// each particle's initial (ρ, u); and whether any u fell below the cold curve.
fn run(energy: EnergyScheme, density: DensityEstimate, t_end_s: f64) -> (f64, bool) {
    let table = MaterialTable::builtin();
    let eos = TillotsonEos::new(table.tillotson("granite", "test").unwrap().clone());
    let physics = Physics {
        gravity: Gravity::None,
        viscosity: false,
        energy,
        density,
        ..Physics::default()
    };
    let mut sim = Simulation::new(expanding_granite_ball(&eos), &table, physics).unwrap();
    let start: HashMap<u64, (f64, f64)> = (0..sim.state.particles.len())
        .map(|i| {
            let p = &sim.state.particles;
            (
                p.ids[i],
                (p.densities_kg_m3[i], p.internal_energies_j_kg[i]),
            )
        })
        .collect();
    while sim.time_s < t_end_s {
        let dt = sim.time_step().min(t_end_s - sim.time_s);
        sim.step(dt).unwrap();
    }
    let mean_rho =
        sim.state.particles.densities_kg_m3.iter().sum::<f64>() / sim.state.particles.len() as f64;
    assert!(
        mean_rho < 0.9 * 1.3 * 2700.0,
        "the ball must have expanded (mean ρ {mean_rho})"
    );
    let p = &sim.state.particles;
    let mut worst: f64 = 0.0;
    let mut below = false;
    for i in 0..p.len() {
        let (rho0, u0) = start[&p.ids[i]];
        let (rho, u) = (p.densities_kg_m3[i], p.internal_energies_j_kg[i]);
        let expected = integrate_isentrope(&eos, rho0, u0, rho, 400);
        worst = worst.max((u - expected).abs() / expected);
        below |= u < eos.cold_energy(rho) * (1.0 - 1e-9);
    }
    (worst, below)
}

#[test]
fn isph_keeps_u_on_the_isentrope_and_classic_sph_does_not() {
    let (isph, isph_below) = run(EnergyScheme::Isph, DensityEstimate::Summation, 100.0);
    let (classic, _) = run(EnergyScheme::Classic, DensityEstimate::Summation, 100.0);
    println!("largest departure from the isentrope: ISPH {isph:.2e}, classic SPH {classic:.2e}");
    assert!(!isph_below, "ISPH put a particle below the cold curve");
    // The table's error is largest where an isentrope has a kink (the tension floor switching
    // on below ρ0); tests/isentrope.rs bounds it there by 1e-3.
    assert!(isph < 1e-3, "ISPH departs from the isentrope by {isph:e}");
    assert!(
        classic > 10.0 * isph,
        "classic {classic:e} vs ISPH {isph:e}"
    );
}

#[test]
fn on_an_evolved_density_both_energy_equations_follow_the_isentrope() {
    // With density = "evolved" classic SPH's du/dt = (P/ρ) d ln ρ/dt is the isentrope's
    // du = (P/ρ²) dρ to the time step's error, since ρ is integrated from the same rate.
    let (isph, isph_below) = run(EnergyScheme::Isph, DensityEstimate::Evolved, 100.0);
    let (classic, _) = run(EnergyScheme::Classic, DensityEstimate::Evolved, 100.0);
    println!(
        "largest departure from the isentrope on the evolved density: ISPH {isph:.2e}, classic SPH {classic:.2e}"
    );
    assert!(!isph_below, "ISPH put a particle below the cold curve");
    assert!(isph < 1e-3, "ISPH departs from the isentrope by {isph:e}");
    // Measured: ISPH 3.5e-5, classic SPH 2.0e-3 (on eq. 7's density: 8.7e-5 and 0.63).
    assert!(
        classic < 6e-3,
        "classic SPH departs from the isentrope by {classic:e}"
    );
}

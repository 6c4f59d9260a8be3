//! Effects are runtime choices, and an effect that is off is not computed: a gravity-only
//! two-body orbit needs no smoothing lengths, and with everything off particles coast.

use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::physics::{Gravity, Physics};
use gi::planet::G;
use gi_analysis::snapshot::Particles;

fn two_particles(separation_m: f64, mass_kg: f64) -> Particles {
    // A circular orbit about the centre of mass.
    let v = (G * mass_kg / (2.0 * separation_m)).sqrt();
    let half = 0.5 * separation_m;
    Particles {
        positions_m: vec![[-half, 0.0, 0.0], [half, 0.0, 0.0]],
        velocities_m_s: vec![[0.0, -v, 0.0], [0.0, v, 0.0]],
        masses_kg: vec![mass_kg; 2],
        internal_energies_j_kg: vec![0.0; 2],
        densities_kg_m3: vec![2700.0; 2],
        pressures_pa: vec![0.0; 2],
        smoothing_lengths_m: vec![123.0; 2],
        ids: vec![1, 2],
        material_ids: vec![151; 2],
        temperatures_k: None,
        potentials_j_kg: None,
        isentrope_labels_j_kg: None,
    }
}

#[test]
fn gravity_only_orbit_keeps_its_radius_and_skips_hydro() {
    let (a, m) = (1e7, 1e24);
    let physics = Physics {
        gravity: Gravity::Direct,
        softening_m: Some(1e4),
        hydro: false,
        viscosity: false,
        accel_eta: 0.01,
        ..Physics::default()
    };
    let mut sim = Simulation::new(two_particles(a, m), &MaterialTable::builtin(), physics).unwrap();
    let period = 2.0 * std::f64::consts::PI * (a.powi(3) / (2.0 * G * m)).sqrt();
    let e0 = {
        let (k, _, p) = sim.state.energies();
        k + p
    };
    while sim.time_s < period {
        let dt = sim.time_step().min(period - sim.time_s);
        sim.step(dt).unwrap();
    }
    let x = &sim.state.particles.positions_m;
    let sep = ((x[0][0] - x[1][0]).powi(2) + (x[0][1] - x[1][1]).powi(2)).sqrt();
    assert!(
        (sep / a - 1.0).abs() < 1e-4,
        "separation after one period {sep:e}"
    );
    // Back where it started after one period (leapfrog phase error only).
    let back = ((x[1][0] - 0.5 * a).powi(2) + x[1][1].powi(2)).sqrt() / a;
    assert!(
        back < 1e-2,
        "particle 2 is {back:e} of the separation from its start"
    );
    let (k, _, p) = sim.state.energies();
    assert!(((k + p) / e0 - 1.0).abs() < 1e-6);
    // No hydro and a fixed softening: smoothing lengths and densities were never touched.
    assert_eq!(sim.state.particles.smoothing_lengths_m, vec![123.0; 2]);
    assert_eq!(sim.state.particles.densities_kg_m3, vec![2700.0; 2]);
}

#[test]
fn with_every_effect_off_particles_coast() {
    let physics = Physics {
        gravity: Gravity::None,
        hydro: false,
        viscosity: false,
        ..Physics::default()
    };
    let p0 = two_particles(1e7, 1e24);
    let mut sim = Simulation::new(p0.clone(), &MaterialTable::builtin(), physics).unwrap();
    assert_eq!(sim.time_step(), f64::INFINITY, "nothing limits the step");
    sim.step(100.0).unwrap();
    for i in 0..2 {
        let id = sim.state.particles.ids[i] as usize - 1;
        for k in 0..3 {
            let expected = p0.positions_m[id][k] + 100.0 * p0.velocities_m_s[id][k];
            assert_eq!(sim.state.particles.positions_m[i][k], expected);
        }
    }
    assert!(
        sim.state.particles.potentials_j_kg.is_none(),
        "gravity off: no potentials computed"
    );
}

/// The Balsara (1995) switch tells compression from shear: in a granite ball squeezed
/// uniformly (v = −x/τ, no curl) each interior particle's factor is about 1, in the same
/// ball turning rigidly (v = Ω × x, no divergence) about 0.
#[test]
fn the_balsara_factor_is_one_in_compression_and_zero_in_rotation() {
    let text = "[physics]\ngravity = \"none\"\nbalsara = true\n[[body]]\nname = \"ball\"\nmaterial = \"granite\"\nlattice = { shape = \"sphere\", radius_m = 1e4, spacing_m = 1e3, density_kg_m3 = 2700.0, energy_j_kg = 1e6 }\n";
    let loaded = gi::scene::LoadedScene::from_str(text, "balsara.toml", ".".into()).unwrap();
    let init = gi::scene::bodies::build(&loaded).unwrap();
    let interior_factors = |velocity: &dyn Fn([f64; 3]) -> [f64; 3]| {
        let mut p = init.particles.clone();
        p.velocities_m_s = p.positions_m.iter().map(|&x| velocity(x)).collect();
        let sim = Simulation::new(p, &init.table, loaded.scene.physics).unwrap();
        let f = sim.integrator_state().balsara_factors.unwrap();
        let x = &sim.state.particles.positions_m;
        // More than a support radius (~2.7 spacings) inside the surface.
        let interior: Vec<f64> = (0..f.len())
            .filter(|&i| x[i].iter().map(|c| c * c).sum::<f64>().sqrt() < 6e3)
            .map(|i| f[i])
            .collect();
        assert!(
            interior.len() > 500,
            "{} interior particles",
            interior.len()
        );
        let (lo, hi) = interior
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        (lo, hi)
    };
    // |∇·v| = 3/τ = 0.3/s against the switch's 1e-4 c/h ≈ 3e-4/s: f ≈ 0.999.
    let tau_s = 10.0;
    let (lo, hi) = interior_factors(&|x| x.map(|c| -c / tau_s));
    println!("compression: interior factors {lo:.6} to {hi:.6}");
    assert!(lo > 0.995 && hi <= 1.0, "compression: {lo} to {hi}");
    let omega = 0.01;
    let (lo, hi) = interior_factors(&|x| [-omega * x[1], omega * x[0], 0.0]);
    println!("rotation: interior factors {lo:.2e} to {hi:.2e}");
    assert!(hi < 0.01, "rotation: {lo} to {hi}");
}

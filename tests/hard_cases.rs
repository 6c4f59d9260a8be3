//! Hard cases that must stay numerically stable (CI-sized): in each, no NaN or infinity,
//! u ≥ 0 (the engine stops with the particle's ID otherwise, so finishing is the check),
//! linear momentum to round-off where the forces are symmetric, and energy within the bound
//! stated per case.

use gi::engine::Simulation;
use gi::scene::{bodies, LoadedScene};
use gi_analysis::material::MaterialTable;

/// A hard case run to its end.
struct Run {
    sim: Simulation,
    /// Total energy (J) and momentum (kg m/s) at the start.
    e0: f64,
    p0: [f64; 3],
    /// Σ m|v| at the start (kg m/s), the scale momentum changes are measured against.
    scale: f64,
    /// Steps (or blocks) taken.
    steps: u64,
}

/// Builds the scene `text` and runs it to `t_end_s` with its own time stepping.
fn run(text: &str, t_end_s: f64) -> Run {
    let loaded = LoadedScene::from_str(text, "hard-case.toml", ".".into()).unwrap();
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics).unwrap();
    let (k, i, p) = sim.state.energies();
    let (mom, _) = sim.state.momenta();
    let scale: f64 = (0..sim.state.particles.len())
        .map(|j| {
            let v = sim.state.particles.velocities_m_s[j];
            sim.state.particles.masses_kg[j] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        })
        .sum::<f64>()
        .max(1e-300);
    let block = loaded.scene.run.time_steps == gi::scene::TimeSteps::Block;
    let mut steps = 0;
    while sim.time_s < t_end_s {
        steps += 1;
        if block {
            sim.step_block_within(loaded.scene.run.max_rungs, t_end_s - sim.time_s)
                .unwrap();
        } else {
            let dt = sim.time_step().min(t_end_s - sim.time_s);
            sim.step(dt).unwrap();
        }
    }
    Run {
        sim,
        e0: k + i + p,
        p0: mom,
        scale,
        steps,
    }
}

fn energy_change(sim: &Simulation, e0: f64) -> f64 {
    let (k, i, p) = sim.state.energies();
    (k + i + p - e0) / e0.abs()
}

fn momentum_change(sim: &Simulation, p0: [f64; 3], scale: f64) -> f64 {
    let (p, _) = sim.state.momenta();
    (0..3).map(|k| (p[k] - p0[k]).abs()).fold(0.0, f64::max) / scale
}

fn all_finite_and_warm(sim: &Simulation) {
    let p = &sim.state.particles;
    for i in 0..p.len() {
        assert!(p.internal_energies_j_kg[i] >= 0.0 && p.densities_kg_m3[i].is_finite());
        assert!(p.positions_m[i]
            .iter()
            .chain(&p.velocities_m_s[i])
            .all(|x| x.is_finite()));
    }
}

const NO_GRAVITY: &str = "[physics]\ngravity = \"none\"\n";

fn lattice(
    name: &str,
    shape: &str,
    spacing: f64,
    rho: f64,
    u: f64,
    at: [f64; 3],
    v: [f64; 3],
) -> String {
    format!(
        "[[body]]\nname = \"{name}\"\nmaterial = \"granite\"\nlattice = {{ {shape}, spacing_m = {spacing}, density_kg_m3 = {rho}, energy_j_kg = {u} }}\nposition_m = [{}, {}, {}]\nvelocity_m_s = [{}, {}, {}]\n",
        at[0], at[1], at[2], v[0], v[1], v[2]
    )
}

/// Cold, expanded material (0.4 ρ0, no pressure: tension is floored) thrown at 3 km/s onto
/// a dense target: recompression takes classic SPH below the cold curve, never ISPH.
/// `physics` are further `[physics]` lines. Returns the particles below the cold curve, the
/// energy change and the steps taken.
fn reimpact(energy: &str, physics: &str) -> (usize, f64, u64) {
    let text = format!(
        "[run]\ntime_steps = \"global\"\n[physics]\ngravity = \"none\"\nenergy = \"{energy}\"\n{physics}{}{}",
        lattice("target", "shape = \"box\", size_m = [8e3, 2e4, 2e4]", 1e3, 2700.0, 1e4, [0.0; 3], [0.0; 3]),
        lattice("ejecta", "shape = \"sphere\", radius_m = 5e3", 1.36e3, 1080.0, 1e4, [1.1e4, 0.0, 0.0], [-3000.0, 0.0, 0.0]),
    );
    let Run { sim, e0, steps, .. } = run(&text, 3.0);
    all_finite_and_warm(&sim);
    (sim.state.below_cold_curve(), energy_change(&sim, e0), steps)
}

#[test]
fn reimpacting_ejecta_stay_above_the_cold_curve_with_isph() {
    let (isph_below, _, _) = reimpact("isph", "");
    let (classic_below, classic_de, _) = reimpact("classic", "");
    // Classic SPH's count is detected and reported (the log's below_cold_curve column); this
    // small case does not provoke it, so only ISPH's zero is asserted.
    println!("below the cold curve: ISPH {isph_below}, classic {classic_below}; classic ΔE/E {classic_de:.2e}");
    assert_eq!(isph_below, 0, "ISPH put particles below the cold curve");
    // Measured: 6.2e-5.
    assert!(classic_de.abs() < 3e-4, "classic ΔE/E {classic_de}");
}

/// The signal-velocity condition's approach weight sizes the steps in the shock: with the
/// default weight the re-impact's heating is integrated as accurately as with the paper's
/// condition, with SWIFT's weight of 3 it is not.
#[test]
fn the_approach_weight_keeps_a_shock_as_accurate_as_the_viscous_condition() {
    let signal = "courant_condition = \"signal_velocity\"\n";
    let (_, viscous_de, viscous_steps) = reimpact("classic", "");
    let (_, default_de, default_steps) = reimpact("classic", signal);
    let swift = format!("{signal}courant_approach_weight = 3.0\n");
    let (_, swift_de, swift_steps) = reimpact("classic", &swift);
    println!(
        "ΔE/E: viscous {viscous_de:.2e} in {viscous_steps} steps, signal velocity {default_de:.2e} in {default_steps}, with K = 3 {swift_de:.2e} in {swift_steps}"
    );
    // Measured: 6.2e-5 in 110 steps, 6.3e-5 in 102, 8.1e-4 in 39.
    assert!(
        default_de.abs() < 1.5 * viscous_de.abs(),
        "signal velocity ΔE/E {default_de:e} against viscous {viscous_de:e}"
    );
    assert!(
        swift_de.abs() > 5.0 * viscous_de.abs(),
        "K = 3: ΔE/E {swift_de:e} against viscous {viscous_de:e}"
    );
    assert!(swift_steps < default_steps && default_steps <= viscous_steps);
}

#[test]
fn hot_vapour_and_compressed_rock_expand_into_vacuum() {
    // Region IV vapour (u = 2 u_s') and granite compressed to 1.3 ρ0 (u above its cold curve,
    // u_c ≈ 3.5e5 J/kg there), each alone, no gravity.
    for (rho, u) in [(2700.0, 3.6e7), (3510.0, 1e6)] {
        let text = format!(
            "[run]\ntime_steps = \"block\"\n{NO_GRAVITY}{}",
            lattice(
                "ball",
                "shape = \"sphere\", radius_m = 8e3",
                1e3,
                rho,
                u,
                [0.0; 3],
                [0.0; 3]
            )
        );
        let Run { sim, e0, p0, .. } = run(&text, 2.0);
        all_finite_and_warm(&sim);
        let (k, _, _) = sim.state.energies();
        assert!(k > 1e-3 * e0.abs(), "the ball must expand");
        let de = energy_change(&sim, e0);
        // Block steps: energy to 1 % (7e-4 measured for the vapour); momentum relative to the
        // expansion's Σ m|v|.
        let scale: f64 = (0..sim.state.particles.len())
            .map(|j| {
                let v = sim.state.particles.velocities_m_s[j];
                sim.state.particles.masses_kg[j] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
            })
            .sum();
        let dp = momentum_change(&sim, p0, scale);
        println!("ρ {rho}, u {u}: ΔE/E {de:.2e}, Δp {dp:.2e}");
        assert!(de.abs() < 1e-2, "energy changed by {de}");
        // Block steps kick particles at different times: momentum holds to the integration
        // error, not to round-off as with global steps (the slab case below).
        assert!(dp < 1e-6, "momentum changed by {dp}");
    }
}

#[test]
fn slabs_at_20_km_s_stay_stable() {
    let text = format!(
        "[run]\ntime_steps = \"global\"\n{NO_GRAVITY}{}{}",
        lattice(
            "left",
            "shape = \"box\", size_m = [8e3, 1.6e4, 1.6e4]",
            1e3,
            2700.0,
            1e5,
            [-4e3, 0.0, 0.0],
            [1e4, 0.0, 0.0]
        ),
        lattice(
            "right",
            "shape = \"box\", size_m = [8e3, 1.6e4, 1.6e4]",
            1e3,
            2700.0,
            1e5,
            [4e3, 0.0, 0.0],
            [-1e4, 0.0, 0.0]
        ),
    );
    let Run {
        sim, e0, p0, scale, ..
    } = run(&text, 0.5);
    all_finite_and_warm(&sim);
    let (de, dp) = (energy_change(&sim, e0), momentum_change(&sim, p0, scale));
    println!("20 km/s slabs: ΔE/E {de:.2e}, Δp {dp:.2e}");
    // Measured: ΔE/E −6.5e-4.
    assert!(de.abs() < 2e-3 && dp < 1e-10, "ΔE/E {de}, Δp {dp}");
    // The collision heated the contact to the vapour region.
    let hottest = sim
        .state
        .particles
        .internal_energies_j_kg
        .iter()
        .copied()
        .fold(0.0, f64::max);
    assert!(hottest > 1e7, "hottest u {hottest}");
}

#[test]
fn close_particle_pairs_stay_finite() {
    let text = format!(
        "[run]\ntime_steps = \"global\"\n{NO_GRAVITY}{}",
        // Warm enough (u = 1e6 J/kg) that a doubled density is not below the cold curve.
        lattice(
            "ball",
            "shape = \"sphere\", radius_m = 6e3",
            1e3,
            2700.0,
            1e6,
            [0.0; 3],
            [0.0; 3]
        )
    );
    let loaded = LoadedScene::from_str(&text, "pairs.toml", ".".into()).unwrap();
    let mut init = bodies::build(&loaded).unwrap();
    // Put every tenth particle a millionth of a spacing from its neighbour.
    let p = &mut init.particles;
    for i in (0..p.len() - 1).step_by(10) {
        let x = p.positions_m[i + 1];
        p.positions_m[i] = [x[0] + 1e-3, x[1], x[2]];
    }
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics).unwrap();
    let (k, i, pot) = sim.state.energies();
    let e0 = k + i + pot;
    while sim.time_s < 0.5 {
        let dt = sim.time_step().min(0.5 - sim.time_s);
        assert!(dt > 0.0 && dt.is_finite());
        sim.step(dt).unwrap();
    }
    all_finite_and_warm(&sim);
    let de = energy_change(&sim, e0);
    println!("close pairs: ΔE/E {de:.2e}");
    // Measured: −1.2e-4.
    assert!(de.abs() < 5e-4, "energy changed by {de}");
}

#[test]
fn iron_core_granite_mantle_planet_stays_stable() {
    let text = "[run]\ntime_steps = \"block\"\n[[body]]\nname = \"planet\"\nmass_earth = 0.1\nparticles = 3000\nlayers = [{ material = \"iron\", mass_fraction = 0.3 }, { material = \"granite\", mass_fraction = 0.7 }]\n";
    let Run { sim, e0, .. } = run(text, 900.0);
    all_finite_and_warm(&sim);
    let de = energy_change(&sim, e0);
    println!("core-mantle planet: ΔE/E {de:.2e} over 900 s");
    // Measured: 1.7e-5.
    assert!(de.abs() < 6e-5, "energy changed by {de}");
    // The core stays a core: iron is still the densest material at the centre.
    let p = &sim.state.particles;
    let r = |i: usize| p.positions_m[i].iter().map(|x| x * x).sum::<f64>().sqrt();
    let mean_r = |id: i32| {
        let v: Vec<f64> = (0..p.len())
            .filter(|&i| p.material_ids[i] == id)
            .map(r)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let id = |name: &str| MaterialTable::builtin().by_name(name).unwrap().id();
    assert!(mean_r(id("iron")) < 0.6 * mean_r(id("granite")));
}

#[test]
fn a_bad_state_mid_run_stops_naming_the_particle() {
    // A compressed granite ball, a few steps in; then one particle's velocity is made NaN,
    // another's energy negative: each next step must stop and name that particle.
    let text = format!(
        "[run]\ntime_steps = \"global\"\n{NO_GRAVITY}{}",
        lattice(
            "ball",
            "shape = \"sphere\", radius_m = 5e3",
            1e3,
            3000.0,
            1e6,
            [0.0; 3],
            [0.0; 3]
        )
    );
    for (what, damage) in [
        (
            "non-finite",
            (|sim: &mut Simulation, k: usize| sim.state.particles.velocities_m_s[k][1] = f64::NAN)
                as fn(&mut Simulation, usize),
        ),
        ("infinite", |sim: &mut Simulation, k: usize| {
            sim.state.particles.positions_m[k][2] = f64::INFINITY
        }),
        (
            "negative internal energy",
            |sim: &mut Simulation, k: usize| sim.state.particles.internal_energies_j_kg[k] = -1e9,
        ),
    ] {
        let Run { mut sim, .. } = run(&text, 0.05);
        let k = sim.state.particles.len() / 3;
        let id = sim.state.particles.ids[k];
        damage(&mut sim, k);
        let dt = sim.time_step().min(1e-3);
        let err = sim
            .step(dt)
            .expect_err("a bad state must stop the run")
            .to_string();
        println!("{what}: {err}");
        assert!(
            err.contains(&format!("particle ID {id} ")),
            "{what}: the error names another particle: {err}"
        );
        let named = if what == "negative internal energy" {
            "negative internal energy"
        } else {
            "non-finite"
        };
        assert!(err.contains(named), "{what}: {err}");
    }
}

/// Granite compressed to 1.3 ρ0 below its cold curve (u = 1e5 J/kg, u_c ≈ 3.5e5 J/kg there)
/// expands into vacuum with classic SPH: its pressure work takes u below zero. The run
/// with `energy_floor` (a `[physics]` value, or none) to `t_end_s`: the simulation, its
/// starting total energy (J) and the steps taken, or the error it stopped on.
fn cold_compressed_ball(
    floor: Option<&str>,
    t_end_s: f64,
) -> Result<(Simulation, f64, u64), String> {
    let floor = floor.map_or(String::new(), |f| format!("energy_floor = \"{f}\"\n"));
    let text = format!(
        "[run]\ntime_steps = \"global\"\n{NO_GRAVITY}{floor}{}",
        lattice(
            "ball",
            "shape = \"sphere\", radius_m = 6e3",
            1e3,
            3510.0,
            1e5,
            [0.0; 3],
            [0.0; 3]
        )
    );
    let loaded = LoadedScene::from_str(&text, "cold-ball.toml", ".".into()).unwrap();
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics).unwrap();
    let (k, i, p) = sim.state.energies();
    let mut steps = 0;
    while sim.time_s < t_end_s {
        let dt = sim.time_step().min(t_end_s - sim.time_s);
        sim.step(dt).map_err(|e| e.to_string())?;
        steps += 1;
    }
    Ok((sim, k + i + p, steps))
}

#[test]
fn classic_sph_stops_on_negative_energy_unless_a_floor_books_it() {
    let t_end_s = 1.0;
    let err = match cold_compressed_ball(None, t_end_s) {
        Err(e) => e,
        Ok(_) => panic!("the expansion must take u below zero without a floor"),
    };
    println!("no floor: {err}");
    assert!(
        err.contains("negative internal energy") && err.contains("energy_floor"),
        "{err}"
    );
    let mut added = Vec::new();
    for floor in ["zero", "cold_curve"] {
        let (sim, e0, steps) = cold_compressed_ball(Some(floor), t_end_s).unwrap();
        all_finite_and_warm(&sim);
        let f = sim.state.floors;
        // The energy change the floor did not book: the integration's own.
        let (de, unbooked) = (
            energy_change(&sim, e0),
            energy_change(&sim, e0) - f.energy_floor_added_j / e0.abs(),
        );
        println!(
            "{floor}: {} raises adding {:.3e} J ({:.2e} of |E|) in {steps} steps; ΔE/E {de:.2e}, less the floor's {unbooked:.2e}; {} below the cold curve",
            f.energy_floor,
            f.energy_floor_added_j,
            f.energy_floor_added_j / e0.abs(),
            sim.state.below_cold_curve()
        );
        assert!(f.energy_floor > 0 && f.energy_floor_added_j > 0.0);
        // The floor's energy is what the total gained (it doubled it here), less the
        // integration's own error. Measured: −1.8e-3 (zero), −1.6e-3 (cold curve) of |E0|.
        assert!(de > 0.5, "{floor}: ΔE/E {de:e}");
        assert!(
            unbooked.abs() < 5e-3,
            "{floor}: {unbooked:e} of |E0| unbooked"
        );
        if floor == "cold_curve" {
            assert_eq!(sim.state.below_cold_curve(), 0);
        }
        added.push(f.energy_floor_added_j);
    }
    // The cold curve lies above zero: raising to it adds more.
    assert!(added[1] > added[0], "{added:?}");
}

//! Colliding granite slabs (the paper's §5 shock test, CI-sized): the shocked state near the
//! axis and the shock speed agree with the Rankine–Hugoniot jump solved with the same
//! Tillotson EOS, within 5 %, at two impact speeds.
//!
//! Each slab is 12 spacings thick and 40 wide; the state is measured between the contact
//! plane's first spacings (wall heating) and the shock front, within 8 spacings of the axis,
//! before the rarefactions from the slabs' sides reach it.

use gi::eos::hugoniot::shock;
use gi::eos::TillotsonEos;
use gi::integrate::Simulation;
use gi::scene::{bodies, LoadedScene};

const D: f64 = 1e3;

fn scene(u_p: f64) -> LoadedScene {
    let body = |name: &str, sign: f64| {
        format!(
            "[[body]]\nname = \"{name}\"\nmaterial = \"granite\"\nlattice = {{ shape = \"box\", size_m = [{}, {}, {}], spacing_m = {D}, density_kg_m3 = 2700.0, energy_j_kg = 0.0 }}\nposition_m = [{}, 0.0, 0.0]\nvelocity_m_s = [{}, 0.0, 0.0]\n",
            12.0 * D,
            40.0 * D,
            40.0 * D,
            sign * 6.0 * D,
            -sign * u_p
        )
    };
    let text = format!(
        "[run]\nend_time_s = 10.0\nsnapshot_interval_s = 1.0\ntime_steps = \"global\"\n[physics]\ngravity = \"none\"\nenergy = \"classic\"\n{}{}",
        body("left", -1.0),
        body("right", 1.0)
    );
    LoadedScene::from_str(&text, "slabs.toml", ".".into()).unwrap()
}

/// Mean (ρ, P, u) of particles with `lo` < |x| < `hi` within 8 spacings of the axis, and the
/// shock position: the largest |x| near the axis where ρ exceeds the midpoint of ρ0 and ρ1.
fn measure(sim: &Simulation, lo: f64, hi: f64, rho_mid: f64) -> ([f64; 3], f64) {
    let p = &sim.particles;
    let near_axis =
        |i: usize| p.positions_m[i][1].abs() < 8.0 * D && p.positions_m[i][2].abs() < 8.0 * D;
    let band: Vec<usize> = (0..p.len())
        .filter(|&i| near_axis(i) && (lo..hi).contains(&p.positions_m[i][0].abs()))
        .collect();
    let mean =
        |f: &dyn Fn(usize) -> f64| band.iter().map(|&i| f(i)).sum::<f64>() / band.len() as f64;
    let state = [
        mean(&|i| p.densities_kg_m3[i]),
        mean(&|i| p.pressures_pa[i]),
        mean(&|i| p.internal_energies_j_kg[i]),
    ];
    let front = (0..p.len())
        .filter(|&i| near_axis(i) && p.densities_kg_m3[i] > rho_mid)
        .map(|i| p.positions_m[i][0].abs())
        .fold(0.0, f64::max);
    (state, front)
}

fn slabs_match_rankine_hugoniot(u_p: f64) {
    let loaded = scene(u_p);
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics()).unwrap();
    let granite = init.table.by_name("granite").unwrap().clone();
    let jump = shock(&TillotsonEos::new(granite), 2700.0, 0.0, u_p).unwrap();
    let rho_mid = 0.5 * (2700.0 + jump.density_kg_m3);
    // In the lab frame the shocked material is at rest and the fronts move at U_s − u_p.
    let v_front = jump.shock_speed_m_s - u_p;
    let run_to = |sim: &mut Simulation, t: f64| {
        while sim.time_s < t {
            let dt = sim.time_step().min(t - sim.time_s);
            sim.step(dt).unwrap();
        }
    };
    let t1 = 4.0 * D / v_front;
    run_to(&mut sim, t1);
    let (_, x1) = measure(&sim, 0.0, 1.0, rho_mid);
    let t2 = 7.0 * D / v_front;
    run_to(&mut sim, t2);
    let (state, x2) = measure(&sim, 2.0 * D, 5.0 * D, rho_mid);
    let speed = (x2 - x1) / (t2 - t1);
    let expected = [jump.density_kg_m3, jump.pressure_pa, jump.energy_j_kg];
    println!(
        "u_p = {u_p} m/s: ρ {:.1} vs {:.1}, P {:.3e} vs {:.3e}, u {:.3e} vs {:.3e}, front {:.0} vs {:.0} m/s",
        state[0], expected[0], state[1], expected[1], state[2], expected[2], speed, v_front
    );
    for (name, got, want) in [
        ("density", state[0], expected[0]),
        ("pressure", state[1], expected[1]),
        ("energy", state[2], expected[2]),
        ("shock speed", speed, v_front),
    ] {
        assert!(
            ((got - want) / want).abs() < 0.05,
            "u_p = {u_p} m/s: {name} {got:.4e} vs Rankine–Hugoniot {want:.4e}"
        );
    }
}

#[test]
fn slabs_at_4_km_s_match_rankine_hugoniot() {
    slabs_match_rankine_hugoniot(2000.0);
}

#[test]
fn slabs_at_10_km_s_match_rankine_hugoniot() {
    slabs_match_rankine_hugoniot(5000.0);
}

//! Colliding granite slabs (the paper's §5 shock test, CI-sized): the shocked state near the
//! axis and the shock speed agree with the Rankine–Hugoniot jump solved with the same
//! Tillotson EOS, within 5 %, at an impact speed of 4 km/s. (At 6 and 10 km/s the shocked
//! state stays within 5 % but the front runs 6 % and 16 % slow at this width: material
//! leaves the column sideways; examples/slabs/README.md has the figures and the fix.)
//!
//! Each slab is 14 spacings thick and 48 wide; the state is measured between the contact
//! plane's first spacings (wall heating) and the shock front, within 8 spacings of the axis,
//! before the rarefactions from the slabs' sides reach it.

use gi::eos::hugoniot::shock;
use gi::eos::TillotsonEos;
use gi::integrate::Simulation;
use gi::scene::{bodies, LoadedScene};

const D: f64 = 1e3;
/// Initial specific energy (J/kg): warm enough (T ≈ 130 K) that the over-dense corners of
/// the lattice are not below the cold curve, where expansion would drive u negative.
const U0: f64 = 1e5;
/// Slab width (m) across the collision.
const WIDTH: f64 = 48.0 * D;

fn scene(u_p: f64) -> LoadedScene {
    let body = |name: &str, sign: f64| {
        format!(
            "[[body]]\nname = \"{name}\"\nmaterial = \"granite\"\nlattice = {{ shape = \"box\", size_m = [{}, {}, {}], spacing_m = {D}, density_kg_m3 = 2700.0, energy_j_kg = {U0} }}\nposition_m = [{}, 0.0, 0.0]\nvelocity_m_s = [{}, 0.0, 0.0]\n",
            14.0 * D,
            WIDTH,
            WIDTH,
            sign * 7.0 * D,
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

/// Particles within 8 spacings of the slabs' axis.
fn near_axis(sim: &Simulation) -> Vec<usize> {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&i| p.positions_m[i][1].abs() < 8.0 * D && p.positions_m[i][2].abs() < 8.0 * D)
        .collect()
}

/// Mean (ρ, P, u) of the near-axis particles with `lo` < |x| < `hi`.
fn state_between(sim: &Simulation, lo: f64, hi: f64) -> [f64; 3] {
    let p = &sim.particles;
    let band: Vec<usize> = near_axis(sim)
        .into_iter()
        .filter(|&i| (lo..hi).contains(&p.positions_m[i][0].abs()))
        .collect();
    let mean =
        |f: &dyn Fn(usize) -> f64| band.iter().map(|&i| f(i)).sum::<f64>() / band.len() as f64;
    [
        mean(&|i| p.densities_kg_m3[i]),
        mean(&|i| p.pressures_pa[i]),
        mean(&|i| p.internal_energies_j_kg[i]),
    ]
}

/// The shock front |x| (m): where the near-axis mean density, in bins of half a spacing in
/// |x|, falls through `rho_mid` for the last time, interpolated linearly within the bin.
fn front(sim: &Simulation, rho_mid: f64) -> f64 {
    let p = &sim.particles;
    let bin = 0.5 * D;
    let mut sum = vec![(0.0, 0usize); 64];
    for i in near_axis(sim) {
        let k = (p.positions_m[i][0].abs() / bin) as usize;
        if k < sum.len() {
            sum[k].0 += p.densities_kg_m3[i];
            sum[k].1 += 1;
        }
    }
    let rho: Vec<f64> = sum
        .iter()
        .map(|&(s, n)| if n > 0 { s / n as f64 } else { 0.0 })
        .collect();
    // The outermost crossing: the contact plane's wall-heated particles are under-dense too.
    let k = (1..rho.len())
        .rev()
        .find(|&k| rho[k - 1] >= rho_mid && rho[k] < rho_mid)
        .expect("a shock front");
    let t = (rho[k - 1] - rho_mid) / (rho[k - 1] - rho[k]);
    (k as f64 - 0.5 + t) * bin
}

fn slabs_match_rankine_hugoniot(u_p: f64) {
    let loaded = scene(u_p);
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics()).unwrap();
    let granite = init.table.by_name("granite").unwrap().clone();
    let jump = shock(&TillotsonEos::new(granite), 2700.0, U0, u_p).unwrap();
    let rho_mid = 0.5 * (2700.0 + jump.density_kg_m3);
    // In the lab frame the shocked material is at rest and the fronts move at U_s − u_p.
    let v_front = jump.shock_speed_m_s - u_p;
    let run_to = |sim: &mut Simulation, t: f64| {
        while sim.time_s < t {
            let dt = sim.time_step().min(t - sim.time_s);
            sim.step(dt).unwrap();
        }
    };
    // The front's speed from a least-squares line through its positions while it runs
    // from 3 to 8 spacings; the state between the wall-heated contact and the front's ramp.
    let (mut ts, mut xs) = (Vec::new(), Vec::new());
    for k in 0..6 {
        let t = (3.0 + k as f64) * D / v_front;
        run_to(&mut sim, t);
        ts.push(sim.time_s);
        xs.push(front(&sim, rho_mid));
    }
    let n = ts.len() as f64;
    let (tm, xm) = (ts.iter().sum::<f64>() / n, xs.iter().sum::<f64>() / n);
    let speed = ts
        .iter()
        .zip(&xs)
        .map(|(t, x)| (t - tm) * (x - xm))
        .sum::<f64>()
        / ts.iter().map(|t| (t - tm).powi(2)).sum::<f64>();
    let state = state_between(&sim, 2.5 * D, xs[5] - 2.5 * D);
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

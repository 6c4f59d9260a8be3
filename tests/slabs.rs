//! Colliding granite slabs (the paper's §5 shock test, CI-sized): the shocked state near the
//! axis and the shock speed agree with the Rankine–Hugoniot jump solved with the same
//! Tillotson EOS, within 5 %, at impact speeds of 4, 6 and 10 km/s.
//!
//! Each slab is 20 spacings thick and 48 wide; the state is measured between the contact
//! plane's first spacings (wall heating) and the shock front, within 8 spacings of the axis,
//! while the fronts run from 3 to 8 spacings: before the rarefactions from the slabs' sides
//! reach the axis, and before the fronts reach the slabs' back surfaces (which move in at
//! u_p: at 10 km/s the back of a 20-spacing slab is 9.4 spacings out when the front is at 8).

use gi::engine::Simulation;
use gi::scene::slabs::SlabCollision;
use gi::scene::{bodies, LoadedScene};

const D: f64 = 1e3;
/// Initial specific energy (J/kg): warm enough (T ≈ 130 K) that the over-dense corners of
/// the lattice are not below the cold curve, where expansion would drive u negative.
const U0: f64 = 1e5;
/// Slab width (m) across the collision.
const WIDTH: f64 = 48.0 * D;
/// Slab thickness (m) along the collision.
const THICKNESS: f64 = 20.0 * D;

fn scene(u_p: f64) -> LoadedScene {
    let body = |name: &str, sign: f64| {
        format!(
            "[[body]]\nname = \"{name}\"\nmaterial = \"granite\"\nlattice = {{ shape = \"box\", size_m = [{}, {}, {}], spacing_m = {D}, density_kg_m3 = 2700.0, energy_j_kg = {U0} }}\nposition_m = [{}, 0.0, 0.0]\nvelocity_m_s = [{}, 0.0, 0.0]\n",
            THICKNESS,
            WIDTH,
            WIDTH,
            sign * 0.5 * THICKNESS,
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

fn slabs_match_rankine_hugoniot(u_p: f64) {
    let loaded = scene(u_p);
    let slabs = SlabCollision::of(&loaded.scene).expect("the scene is a slab collision");
    assert_eq!(slabs.particle_speed_m_s, u_p);
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics).unwrap();
    let jump = slabs.jump(&init.table).unwrap();
    // In the lab frame the shocked material is at rest and the fronts move at U_s − u_p.
    let v_front = jump.shock_speed_m_s - u_p;
    let run_to = |sim: &mut Simulation, t: f64| {
        while sim.time_s < t {
            let dt = sim.time_step().min(t - sim.time_s);
            sim.step(dt).unwrap();
        }
    };
    // The fronts while they run from 3 to 8 spacings: their speed through all six, the
    // state between the wall-heated contact and the front's ramp in the last.
    let mut states = Vec::new();
    for k in 0..6 {
        run_to(&mut sim, (3.0 + k as f64) * D / v_front);
        states.push((sim.time_s, sim.state.particles.clone()));
    }
    let views: Vec<(f64, &gi_analysis::snapshot::Particles)> =
        states.iter().map(|(t, p)| (*t, p)).collect();
    let errors = slabs.compare(&jump, &views).expect("a shocked band");
    let speed = errors.front_speed.expect("fronts in every state");
    println!(
        "u_p = {u_p} m/s: errors ρ {:+.2e}, P {:+.2e}, u {:+.2e}, front speed {speed:+.2e}",
        errors.density, errors.pressure, errors.energy
    );
    for (name, err) in [
        ("density", errors.density),
        ("pressure", errors.pressure),
        ("energy", errors.energy),
        ("shock speed", speed),
    ] {
        assert!(
            err.abs() < 0.05,
            "u_p = {u_p} m/s: {name} off the Rankine–Hugoniot jump by {err:+.3e}"
        );
    }
}

#[test]
fn slabs_at_4_km_s_match_rankine_hugoniot() {
    slabs_match_rankine_hugoniot(2000.0);
}

#[test]
fn slabs_at_6_km_s_match_rankine_hugoniot() {
    slabs_match_rankine_hugoniot(3000.0);
}

#[test]
fn slabs_at_10_km_s_match_rankine_hugoniot() {
    slabs_match_rankine_hugoniot(5000.0);
}

#[test]
fn only_touching_head_on_slabs_are_slab_collisions() {
    assert!(SlabCollision::of(&scene(2000.0).scene).is_some());
    // Moving apart, or the built-in impact: no analytic jump.
    let apart = scene(-2000.0);
    assert!(SlabCollision::of(&apart.scene).is_none());
    let builtin = LoadedScene::from_str(gi::scene::BUILTIN_SCENE, "builtin", ".".into()).unwrap();
    assert!(SlabCollision::of(&builtin.scene).is_none());
}

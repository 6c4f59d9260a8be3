//! The paper's simulation 2 (`examples/sim2/scene.toml`) at CI size: the example scene itself
//! with its particle numbers cut 40-fold, run from 900 s before contact to 900 s after it.
//! The bodies touch when the set-up says, the collision conserves momentum and energy, and no
//! particle leaves the physical states.

use gi::run::{start, RunOptions};
use gi::scene::LoadedScene;
use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::{Particles, Snapshot};

/// Impactor particle IDs start here (the second body's offset).
const IMPACTOR_IDS: u64 = 1_000_000_000_000;

/// The example scene at CI size, with `physics` (TOML lines) added to its `[physics]`.
fn scene_at_ci_size(physics: &str) -> LoadedScene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sim2/scene.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in [
        ("particles = 81800", "particles = 2045"),
        ("particles = 18180", "particles = 455"),
        ("end_time_s = 86400.0", "end_time_s = 1800.0"),
        (
            "snapshot_interval_s = 3600.0",
            "snapshot_interval_s = 900.0",
        ),
    ] {
        assert!(
            text.contains(from),
            "{} no longer has '{from}'",
            path.display()
        );
        text = text.replace(from, to);
    }
    let text = text.replacen("[physics]\n", &format!("[physics]\n{physics}"), 1);
    LoadedScene::from_str(&text, "sim2-ci.toml", path.parent().unwrap().into()).unwrap()
}

/// Centre of mass (m) and the largest distance from it (m) of the particles `pick` selects.
fn centre_and_radius(p: &Particles, pick: impl Fn(u64) -> bool) -> ([f64; 3], f64) {
    let idx: Vec<usize> = (0..p.len()).filter(|&i| pick(p.ids[i])).collect();
    let m: f64 = idx.iter().map(|&i| p.masses_kg[i]).sum();
    let mut c = [0.0; 3];
    for &i in &idx {
        for (ck, xk) in c.iter_mut().zip(p.positions_m[i]) {
            *ck += p.masses_kg[i] * xk / m;
        }
    }
    let r = idx
        .iter()
        .map(|&i| {
            (0..3)
                .map(|k| (p.positions_m[i][k] - c[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    (c, r)
}

fn separation(p: &Particles) -> f64 {
    let (a, _) = centre_and_radius(p, |id| id < IMPACTOR_IDS);
    let (b, _) = centre_and_radius(p, |id| id >= IMPACTOR_IDS);
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Runs the CI-sized scene with `physics` added; returns its run directory and the relative
/// energy change over the run from the log.
fn run_at_ci_size(physics: &str) -> (tempfile::TempDir, f64) {
    let tmp = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out_dir: tmp.path().to_path_buf(),
        ..RunOptions::default()
    };
    let summary = start(&scene_at_ci_size(physics), &opts).unwrap();
    assert!(!summary.interrupted);
    let log = std::fs::read_to_string(tmp.path().join("log.csv")).unwrap();
    let e_tot: Vec<f64> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(6).unwrap().parse().unwrap())
        .collect();
    let drift = (e_tot[e_tot.len() - 1] - e_tot[0]) / e_tot[0].abs();
    (tmp, drift)
}

#[test]
fn simulation_2_at_ci_size_with_the_variational_force_conserves_energy() {
    let (_, drift) = run_at_ci_size("pressure_force = \"variational\"\n");
    println!("energy drift, variational force: {drift:.2e}");
    // Measured: −8.1e-4 (the symmetric force: +4.1e-3).
    assert!(drift.abs() < 3e-3, "energy drift {drift}");
}

#[test]
fn simulation_2_at_ci_size_with_stiffness_limited_steps_conserves_energy() {
    // The shock-case configuration of tests/isph_shocks.rs.
    let (_, drift) = run_at_ci_size(
        "pressure_force = \"variational\"\nisph_relabel = \"work\"\ncourant_stiffness = true\n",
    );
    println!("energy drift, variational force, \"work\", stiffness-limited steps: {drift:.2e}");
    // Measured: −2.7e-4 (the variational force with "heat" and signal-speed steps −8.1e-4).
    assert!(drift.abs() < 1e-3, "energy drift {drift}");
}

#[test]
fn simulation_2_at_ci_size_with_isph_on_an_evolved_density_conserves_energy() {
    let (_, drift) = run_at_ci_size("density = \"evolved\"\n");
    println!("energy drift, ISPH on the evolved density: {drift:.2e}");
    // Measured: −9.9e-5 (the variational force −8.1e-4).
    assert!(drift.abs() < 5e-4, "energy drift {drift}");
}

#[test]
fn simulation_2_at_ci_size_collides_on_time_and_conserves() {
    let (tmp, drift) = run_at_ci_size("");
    let snap = |k: u32| Snapshot::read(&RunDir::new(tmp.path()).snapshot(k)).unwrap();
    let (s0, s1, s2) = (snap(0), snap(1), snap(2));
    // Model radii: the outermost particles sit about half a spacing inside the surface, a
    // spacing being (4π/3 / N)^(1/3) of the radius for N equal-volume particles.
    let model_radius = |pick: &dyn Fn(u64) -> bool| {
        let (_, extent) = centre_and_radius(&s0.particles, pick);
        let n = s0.particles.ids.iter().filter(|&&id| pick(id)).count() as f64;
        extent * (1.0 + 0.5 * (4.0 * std::f64::consts::PI / 3.0 / n).cbrt())
    };
    let contact = model_radius(&|id| id < IMPACTOR_IDS) + model_radius(&|id| id >= IMPACTOR_IDS);
    let (d0, d1, d2) = (
        separation(&s0.particles),
        separation(&s1.particles),
        separation(&s2.particles),
    );
    println!(
        "separation {:.0} / {:.0} / {:.0} km at 0 / 900 / 1800 s, R_t + R_i = {:.0} km",
        d0 / 1e3,
        d1 / 1e3,
        d2 / 1e3,
        contact / 1e3
    );
    assert!(d0 > d1 && d1 > d2, "the impactor must close in");
    // Contact at 900 s (the set-up's time before contact): centres one sum of radii apart.
    assert!(
        (d1 / contact - 1.0).abs() < 0.05,
        "at contact time the centres are {d1} m apart, radii sum {contact} m"
    );
    // Momentum: the centre-of-mass frame stays at rest to round-off in the tree forces.
    let p = &s2.particles;
    let (mut mom, mut scale) = ([0.0; 3], 0.0);
    for i in 0..p.len() {
        for (mk, vk) in mom.iter_mut().zip(p.velocities_m_s[i]) {
            *mk += p.masses_kg[i] * vk;
        }
        scale += p.masses_kg[i]
            * (0..3)
                .map(|k| p.velocities_m_s[i][k].powi(2))
                .sum::<f64>()
                .sqrt();
    }
    let mom = (0..3).map(|k| mom[k] * mom[k]).sum::<f64>().sqrt();
    assert!(
        mom < 1e-3 * scale,
        "net momentum {mom} against Σ m|v| {scale}"
    );
    println!("energy drift {drift:.2e}");
    // Measured: +4.1e-3 (ISPH with the paper's symmetric force).
    assert!(drift.abs() < 1e-2, "energy drift {drift}");
    assert!(p
        .internal_energies_j_kg
        .iter()
        .all(|u| u.is_finite() && *u >= 0.0));
}

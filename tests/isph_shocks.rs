//! Experiment: ISPH vs classic energy in strong shocks.

use gi::integrate::Simulation;
use gi::scene::{bodies, LoadedScene};

fn run(text: &str, t_end_s: f64) -> f64 {
    let loaded = LoadedScene::from_str(text, "shock.toml", ".".into()).unwrap();
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics).unwrap();
    let (k, i, p) = sim.energies();
    let scale = k.abs() + i.abs() + p.abs();
    let e0 = k + i + p;
    let block = loaded.scene.run.time_steps == gi::scene::TimeSteps::Block;
    while sim.time_s < t_end_s {
        if block {
            sim.step_block_within(loaded.scene.run.max_rungs, t_end_s - sim.time_s)
                .unwrap();
        } else {
            let dt = sim.time_step().min(t_end_s - sim.time_s);
            sim.step(dt).unwrap();
            if std::env::var("GI_TRACE").is_ok() {
                let (k, i, p) = sim.energies();
                println!("    t {:.4} dt {:.2e} dE {:.3e}", sim.time_s, dt, (k + i + p - e0) / scale);
            }
        }
    }
    let (k, i, p) = sim.energies();
    (k + i + p - e0) / scale
}

fn slab(name: &str, x: f64, v: f64, n: usize) -> String {
    let s = 1e3;
    let w = n as f64 * s;
    format!(
        "[[body]]\nname = \"{name}\"\nmaterial = \"granite\"\nlattice = {{ shape = \"box\", size_m = [{}, {}, {}], spacing_m = {s}, density_kg_m3 = 2700.0, energy_j_kg = 1e5 }}\nposition_m = [{x}, 0.0, 0.0]\nvelocity_m_s = [{v}, 0.0, 0.0]\n",
        0.5 * w, w, w
    )
}

#[test]
#[ignore]
fn experiment_slabs() {
    let steps = "global";
    for courant in [0.3] {
        for corr in [true, false] {
            for energy in ["classic", "isph"] {
                let text = format!(
                    "[run]\ntime_steps = \"{steps}\"\n[physics]\ngravity = \"none\"\nenergy = \"{energy}\"\nsurface_correction = {corr}\ncourant = {courant}\n{}{}",
                    slab("left", -4e3, 1e4, 16),
                    slab("right", 4e3, -1e4, 16)
                );
                let de = run(&text, 0.5);
                println!("slabs C={courant} corr={corr} {energy}: dE/E {de:.3e}");
            }
        }
    }
}

#[test]
#[ignore]
fn experiment_density_rate() {
    use gi::kernel::Kernel;
    use gi::sph::gather_density;
    let text = format!(
        "[run]\ntime_steps = \"global\"\n[physics]\ngravity = \"none\"\nenergy = \"isph\"\nsurface_correction = false\n{}{}",
        slab("left", -4e3, 1e4, 16),
        slab("right", 4e3, -1e4, 16)
    );
    let loaded = LoadedScene::from_str(&text, "shock.toml", ".".into()).unwrap();
    let init = bodies::build(&loaded).unwrap();
    let mut sim = Simulation::new(init.particles, &init.table, loaded.scene.physics).unwrap();
    for t_stop in [0.05, 0.15, 0.3] {
    while sim.time_s < t_stop {
        let dt = sim.time_step().min(t_stop - sim.time_s);
        sim.step(dt).unwrap();
    }
    let p = &sim.particles;
    let n = p.len();
    let k = Kernel::WendlandC2;
    let d0 = gather_density(&p.positions_m, &p.masses_kg, k, 80, None);
    let eps = 1e-5;
    let moved: Vec<[f64; 3]> = (0..n)
        .map(|i| [0, 1, 2].map(|c| p.positions_m[i][c] + eps * p.velocities_m_s[i][c]))
        .collect();
    let d1 = gather_density(&moved, &p.masses_kg, k, 80, None);
    let est = Some(gi::sph::surface::SurfaceEstimator::Paper);
    let c0 = gather_density(&p.positions_m, &p.masses_kg, k, 80, est);
    let c1 = gather_density(&moved, &p.masses_kg, k, 80, est);
    let (mut ec_true, mut ec_frozen) = (0.0, 0.0);
    let (mut e_true, mut e_bar, mut e_own, mut e_omega, mut e_fixh) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut worst = (0.0f64, 0usize);
    for i in 0..n {
        let (hi, x, v) = (d0.h_m[i], p.positions_m[i], p.velocities_m_s[i]);
        let (mut bar, mut own, mut rw) = (0.0, 0.0, 0.0);
        for j in 0..n {
            let r = (0..3).map(|c| (x[c] - p.positions_m[j][c]).powi(2)).sum::<f64>().sqrt();
            if j == i || r >= hi.max(d0.h_m[j]) {
                continue;
            }
            let vr: f64 = (0..3).map(|c| (v[c] - p.velocities_m_s[j][c]) * (x[c] - p.positions_m[j][c])).sum();
            let wi = k.dw_dr(r, hi);
            let wj = k.dw_dr(r, d0.h_m[j]);
            bar += p.masses_kg[j] * 0.5 * (wi + wj) * vr / r;
            own += p.masses_kg[j] * wi * vr / r;
            rw -= p.masses_kg[j] * r * wi;
        }
        let rho = d0.rho_kg_m3[i];
        let omega = rw / (3.0 * rho);
        let mut dist: Vec<(f64, usize)> = (0..n).map(|j| ((0..3).map(|c| (x[c] - p.positions_m[j][c]).powi(2)).sum::<f64>().sqrt(), j)).collect();
        dist.sort_by(|a, b| a.0.total_cmp(&b.0));
        let rate = |(r, j): (f64, usize)| -> f64 { (0..3).map(|c| (x[c] - p.positions_m[j][c]) * (v[c] - p.velocities_m_s[j][c])).sum::<f64>() / r };
        let dhdt = 0.5 * (rate(dist[79]) + rate(dist[80]));
        let drho_dh = -(3.0 * rho - rw) / hi;
        let exact = own + drho_dh * dhdt;
        let truth = (d1.rho_kg_m3[i] - rho) / eps;
        // The density change at fixed H: the true rate less the H term.
        let w = p.masses_kg[i] * p.pressures_pa[i] / (rho * rho);
        e_true += w * truth;
        e_bar += w * bar;
        e_own += w * own;
        e_omega += w * own / omega;
        e_fixh += w * exact;
        let rc = c0.rho_corrected_kg_m3[i];
        let wc = p.masses_kg[i] * p.pressures_pa[i] / (rc * rc);
        ec_true += wc * (c1.rho_corrected_kg_m3[i] - rc) / eps;
        ec_frozen += wc * rc / rho * exact;
        if (truth - own / omega).abs() / rho > worst.0 { worst = ((truth - own / omega).abs() / rho, i); }
    }
    let i = worst.1;
    println!("corrected: true {ec_true:.4e} frozen-v {ec_frozen:.4e}");
    println!("t={t_stop}: Σ m P/ρ² dρ/dt: true {e_true:.4e}, W̄ {e_bar:.4e}, own {e_own:.4e}, own/Ω {e_omega:.4e}, exactH {e_fixh:.4e}; worst rel {:.3e} at x {:?} h {:.3e}", worst.0, p.positions_m[i], d0.h_m[i]);
    }
}

//! The net force and torque the tree's one-sided walk leaves on a snapshot, against direct
//! summation's (zero to round-off): `cargo run --release --example gravity_net_force --
//! SNAPSHOT... [--direct]` prints, for θ alone at 0.5 and 0.7, for the relative-error
//! criterion (`gravity_tolerance`) under θ ≤ 0.7 and for the fast multipole method
//! (`gravity = "fmm"`) at θ = 0.4 and 0.5, the wall time of one walk, the net acceleration
//! Σ m a / M (m/s²) and the net torque about the centre of mass over the system's L_z
//! (1/s). Softening is half the kernel support, the default. With `--direct`, the same of
//! direct summation (O(N²): minutes at 1e5). `examples/sim2/README.md` quotes it on the 8-day runs' snapshots.

use gi::gi_analysis::snapshot::Snapshot;
use gi::gravity::{direct, GravityTree, Opening, RelativeError};
use gi::tree::Tree;
use std::time::Instant;

/// The mass-weighted mean of `v` over the particles of `s`.
fn mass_weighted_mean(s: &Snapshot, v: &[[f64; 3]]) -> [f64; 3] {
    let p = &s.particles;
    let mass: f64 = p.masses_kg.iter().sum();
    let mut mean = [0.0; 3];
    for (x, m) in v.iter().zip(&p.masses_kg) {
        for k in 0..3 {
            mean[k] += m * x[k] / mass;
        }
    }
    mean
}

/// Σ m (x − c) × a about the centre of mass c, its z component, over L_z = Σ m (x × v)_z.
fn torque_over_lz(s: &Snapshot, acc: &[[f64; 3]]) -> f64 {
    let p = &s.particles;
    let c = mass_weighted_mean(s, &p.positions_m);
    let (mut torque, mut lz) = (0.0, 0.0);
    for (((x, v), a), m) in p
        .positions_m
        .iter()
        .zip(&p.velocities_m_s)
        .zip(acc)
        .zip(&p.masses_kg)
    {
        torque += m * ((x[0] - c[0]) * a[1] - (x[1] - c[1]) * a[0]);
        lz += m * (x[0] * v[1] - x[1] * v[0]);
    }
    torque / lz
}

fn row(s: &Snapshot, name: &str, wall_s: f64, acc: &[[f64; 3]]) {
    let net = mass_weighted_mean(s, acc);
    println!(
        "| {name} | {wall_s:.2} s | {:+.2e}, {:+.2e}, {:+.2e} | {:+.2e} |",
        net[0],
        net[1],
        net[2],
        torque_over_lz(s, acc)
    );
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let with_direct = args.iter().any(|a| a == "--direct");
    for path in args.iter().filter(|a| *a != "--direct") {
        let s = Snapshot::read(std::path::Path::new(path))?;
        let p = &s.particles;
        let soft: Vec<f64> = p.smoothing_lengths_m.iter().map(|h| 0.5 * h).collect();
        let tree = Tree::build(&p.positions_m);
        let g = GravityTree::new(&tree, &p.masses_kg, &soft);
        println!(
            "\n{path}, t = {:.1} h, N = {}\n\n| gravity | walk | net a (m/s²) | net torque / L_z (1/s) |\n|---|---|---|---|",
            s.time_s / 3600.0,
            p.len()
        );
        let walk = |opening: Opening| {
            let started = Instant::now();
            let a = g.accelerations(opening, None).0;
            (started.elapsed().as_secs_f64(), a)
        };
        for theta in [0.5, 0.7] {
            let (wall, a) = walk(theta.into());
            row(&s, &format!("θ = {theta}"), wall, &a);
        }
        // The criterion's last field is θ alone's, as at a run's second evaluation.
        let previous: Vec<f64> = walk(0.7.into())
            .1
            .iter()
            .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
            .collect();
        for tolerance in [1e-2, 3e-3, 1e-3] {
            let relative = Some(RelativeError {
                tolerance,
                previous_m_s2: &previous,
            });
            let (wall, a) = walk(Opening {
                theta: 0.7,
                relative,
            });
            row(&s, &format!("ε = {tolerance} under θ ≤ 0.7"), wall, &a);
        }
        for theta in [0.4, 0.5] {
            let started = Instant::now();
            let a = g.mutual_accelerations(theta, None).0;
            row(
                &s,
                &format!("FMM, θ = {theta}"),
                started.elapsed().as_secs_f64(),
                &a,
            );
        }
        if with_direct {
            let started = Instant::now();
            let a = direct(&p.positions_m, &p.masses_kg, &soft).0;
            row(&s, "direct", started.elapsed().as_secs_f64(), &a);
        }
    }
    Ok(())
}

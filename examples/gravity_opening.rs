//! What the tree's opening criteria cost against the force error they leave:
//! `cargo run --release --example gravity_opening -- [N]` (default 1e5) prints, for a 1 M⊕
//! iron/granite BALLIC planet softened at half the kernel support BALLIC gives it, the wall
//! time of one tree walk (moments built once; the best of five), the relative force error
//! (RMS, 99th percentile, worst) and the net force |Σ m a| / Σ m|a| of θ alone, of the fast
//! multipole method (`gravity = "fmm"`) and of the relative-error criterion
//! (`gravity_tolerance`) under two caps on θ. The reference field is the tree's at θ = 0.2;
//! the criterion's last field is its own (one walk earlier, from θ alone before it), as in a
//! run.

use gi::eos::MaterialTable;
use gi::gravity::{GravityTree, Opening, RelativeError};
use gi::ic::{generate, IcOptions, Method};
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi::tree::Tree;
use std::time::Instant;

/// The criterion of tolerance ε under the cap θ with the last field `previous_m_s2`.
fn relative(theta: f64, tolerance: f64, previous_m_s2: &[f64]) -> Opening<'_> {
    Opening {
        theta,
        relative: Some(RelativeError {
            tolerance,
            previous_m_s2,
        }),
    }
}

fn magnitude(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn main() -> anyhow::Result<()> {
    let n: usize = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 100_000,
    };
    let t = MaterialTable::builtin();
    let layers = [
        (t.tillotson("iron", "test")?.clone(), 0.3),
        (t.tillotson("granite", "test")?.clone(), 0.7),
    ];
    let profile = solve(&PlanetSpec::isentropic(&layers, EARTH_MASS_KG))?.profile;
    let p = generate(&profile, &IcOptions::new(Method::Ballic, n))?.0;
    let tree = Tree::build(&p.positions_m);
    let soft: Vec<f64> = p.smoothing_lengths_m.iter().map(|h| 0.5 * h).collect();
    let g = GravityTree::new(&tree, &p.masses_kg, &soft);
    let reference = g.accelerations(0.2, None).0;
    let timed = |walk: &dyn Fn() -> Vec<[f64; 3]>| {
        let mut best = f64::INFINITY;
        let mut a = Vec::new();
        for _ in 0..5 {
            let started = Instant::now();
            a = walk();
            best = best.min(started.elapsed().as_secs_f64());
        }
        let mut e: Vec<f64> = a
            .iter()
            .zip(&reference)
            .map(|(x, r)| magnitude(&[x[0] - r[0], x[1] - r[1], x[2] - r[2]]) / magnitude(r))
            .collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        e.sort_by(f64::total_cmp);
        let mut net = [0.0; 3];
        for (x, m) in a.iter().zip(&p.masses_kg) {
            for k in 0..3 {
                net[k] += m * x[k];
            }
        }
        let scale: f64 = a
            .iter()
            .zip(&p.masses_kg)
            .map(|(x, m)| m * magnitude(x))
            .sum();
        (
            a,
            format!(
                "{:.3} s | {rms:.2e} | {:.2e} | {:.2e} | {:.1e}",
                best,
                e[e.len() * 99 / 100],
                e[e.len() - 1],
                magnitude(&net) / scale
            ),
        )
    };
    println!(
        "N = {}\n\n| criterion | walk | RMS | 99th pct | worst | net force |\n|---|---|---|---|---|---|",
        p.len()
    );
    for theta in [0.5, 0.6, 0.7, 0.8] {
        println!(
            "| θ = {theta} | {} |",
            timed(&|| g.accelerations(theta, None).0).1
        );
    }
    for theta in [0.3, 0.4, 0.5] {
        let row = timed(&|| g.mutual_accelerations(theta, None).0).1;
        println!("| FMM, θ = {theta} | {row} |");
    }
    for theta in [0.7, 0.9] {
        let mut previous: Vec<f64> = g
            .accelerations(theta, None)
            .0
            .iter()
            .map(magnitude)
            .collect();
        for tolerance in [1e-3, 3e-3, 1e-2, 2e-2] {
            previous = g
                .accelerations(relative(theta, tolerance, &previous), None)
                .0
                .iter()
                .map(magnitude)
                .collect();
            let (_, row) = timed(&|| {
                g.accelerations(relative(theta, tolerance, &previous), None)
                    .0
            });
            println!("| ε = {tolerance:e}, θ ≤ {theta} | {row} |");
        }
    }
    Ok(())
}

//! The sweep's report: the Markdown table, the scaling with N and threads, and the PNGs of
//! each error against wall time.

use super::Cost;
use gi_analysis::plot::series::{draw_points, Series};
use std::path::Path;

fn optional(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{x:.2e}"))
}

impl Cost {
    /// Wall time of the steps (s).
    pub fn stepping_wall_s(&self) -> f64 {
        self.wall_s - self.setup_wall_s
    }

    /// Wall time per step (s).
    pub fn wall_per_step_s(&self) -> f64 {
        self.stepping_wall_s() / self.steps.max(1) as f64
    }

    /// Wall time of the steps per simulated hour (s).
    pub fn wall_per_simulated_hour_s(&self) -> f64 {
        self.stepping_wall_s() / self.simulated_s * 3600.0
    }
}

/// What a setting is, besides its knobs: the reference, and/or the scene's own setting.
fn marks(setting: &str, reference: &str, as_scene: &[String]) -> &'static str {
    match (setting == reference, as_scene.iter().any(|s| s == setting)) {
        (true, true) => " (reference; the scene's own)",
        (true, false) => " (reference)",
        (false, true) => " (the scene's own)",
        (false, false) => "",
    }
}

pub fn markdown(costs: &[Cost], reference: &str, as_scene: &[String]) -> String {
    let mut s = format!(
        "# What accuracy costs\n\nReference setting: `{reference}`; \"the scene's own\" marks the setting that changes nothing in the scene (its defaults). Wall time is split into set-up (bodies, tables, initial forces) and steps; per step and per simulated hour count the steps only. Errors: energy drift and angular-momentum drift over the run (L_z change relative to |L_z(0)|, or for a body without spin to Σ m|x||v| at the end); tree-gravity force error (RMS relative, against direct summation over at most 5000 evenly sampled particles) and the interior density error of a single planet against its profile at the end (the SPH estimate the run's EOS read, or with `physics.density=evolved` the run's own densities); for colliding slabs the largest relative error of the shocked ρ, P, u and the front speed against the Rankine–Hugoniot jump; remnant and disc mass relative to the reference's (relative to its remnant mass).\n\n| setting | N | threads | wall (s) | set-up (s) | CPU (s) | peak memory (MB) | steps | wall/step (s) | wall/simulated h (s) | energy drift | L drift | force error | density error | RH error | remnant mass error | disc mass error |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for c in costs {
        s.push_str(&format!(
            "| `{}`{} | {} | {} | {:.2} | {:.2} | {:.2} | {:.0} | {} | {:.3e} | {:.3e} | {:.2e} | {:.2e} | {} | {} | {} | {} | {} |\n",
            c.setting,
            marks(&c.setting, reference, as_scene),
            c.particles,
            c.threads,
            c.wall_s,
            c.setup_wall_s,
            c.cpu_s,
            c.peak_memory_mb,
            c.steps,
            c.wall_per_step_s(),
            c.wall_per_simulated_hour_s(),
            c.energy_drift,
            c.angular_momentum_drift,
            optional(c.gravity_force_error),
            optional(c.density_error),
            optional(c.rankine_hugoniot_error),
            optional(c.remnant_mass_error),
            optional(c.disc_mass_error)
        ));
    }
    s.push_str(&scaling(costs));
    s
}

/// The settings grouped by every knob but `knob`: the groups in which only `knob` varies.
fn groups_varying<'a>(costs: &'a [Cost], knob: &str) -> Vec<(String, Vec<&'a Cost>)> {
    let mut groups: Vec<(String, Vec<&Cost>)> = Vec::new();
    for c in costs {
        let rest: Vec<&str> = c
            .setting
            .split(',')
            .filter(|kv| !kv.starts_with(&format!("{knob}=")))
            .collect();
        let key = if rest.is_empty() {
            "the scene".to_string()
        } else {
            format!("`{}`", rest.join(","))
        };
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(c),
            None => groups.push((key, vec![c])),
        }
    }
    groups.retain(|(_, g)| g.len() > 1);
    groups
}

/// The exponent k of y ∝ x^k: the least-squares slope in log–log.
fn power_law_exponent(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let (xm, ym) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    logs.iter().map(|p| (p.0 - xm) * (p.1 - ym)).sum::<f64>()
        / logs.iter().map(|p| (p.0 - xm).powi(2)).sum::<f64>()
}

/// The report's scaling section: how the cost per step and per simulated hour grow with N
/// where only N varies (N log N has a local exponent of 1 + 1/ln N ≈ 1.1), and the parallel
/// efficiency t(1 thread)/(n t(n threads)) where only the threads vary.
fn scaling(costs: &[Cost]) -> String {
    let mut s = String::new();
    let by_n = groups_varying(costs, "particles");
    if !by_n.is_empty() {
        s.push_str("\n## Scaling with N\n\nExponent k of cost ∝ N^k (least squares in log–log; N log N gives k ≈ 1.1 over 1e4–1e6, N² gives 2). Per simulated hour also counts the steps, which grow as N^(1/3) when Δt follows the smoothing length.\n\n| other knobs | N | k per step | k per simulated hour |\n|---|---|---|---|\n");
        for (key, g) in &by_n {
            let per = |f: fn(&Cost) -> f64| {
                power_law_exponent(
                    &g.iter()
                        .map(|c| (c.particles as f64, f(c)))
                        .collect::<Vec<_>>(),
                )
            };
            let (lo, hi) = g.iter().fold((usize::MAX, 0), |(lo, hi), c| {
                (lo.min(c.particles), hi.max(c.particles))
            });
            s.push_str(&format!(
                "| {key} | {lo}–{hi} | {:.3} | {:.3} |\n",
                per(Cost::wall_per_step_s),
                per(Cost::wall_per_simulated_hour_s)
            ));
        }
    }
    let by_threads = groups_varying(costs, "threads");
    if !by_threads.is_empty() {
        s.push_str("\n## Scaling with threads\n\nSpeed-up of the steps against the fewest threads, and parallel efficiency (speed-up per thread added).\n\n| other knobs | threads | wall/step (s) | speed-up | efficiency |\n|---|---|---|---|---|\n");
        for (key, g) in &by_threads {
            let base = g
                .iter()
                .min_by_key(|c| c.threads)
                .expect("a group has members");
            for c in g {
                let speed_up = base.wall_per_step_s() / c.wall_per_step_s();
                s.push_str(&format!(
                    "| {key} | {} | {:.3e} | {speed_up:.2} | {:.2} |\n",
                    c.threads,
                    c.wall_per_step_s(),
                    speed_up * base.threads as f64 / c.threads as f64
                ));
            }
        }
    }
    s
}

/// One PNG per error the scene has a value for, against wall time.
pub(super) fn plots(costs: &[Cost], reference: &str, as_scene: &[String], dir: &Path) {
    for (metric, get) in [
        (
            "energy_drift",
            (|c: &Cost| c.energy_drift.abs()) as fn(&Cost) -> f64,
        ),
        ("angular_momentum_drift", |c: &Cost| {
            c.angular_momentum_drift.abs()
        }),
        ("gravity_force_error", |c: &Cost| {
            c.gravity_force_error.unwrap_or(0.0)
        }),
        ("density_error", |c: &Cost| c.density_error.unwrap_or(0.0)),
        ("rankine_hugoniot_error", |c: &Cost| {
            c.rankine_hugoniot_error.unwrap_or(0.0)
        }),
    ] {
        // A metric the scene has no value for gets no figure.
        if costs.iter().all(|c| get(c) == 0.0) {
            continue;
        }
        let series: Vec<Series> = costs
            .iter()
            .map(|c| Series {
                label: format!("{}{}", c.setting, marks(&c.setting, reference, as_scene)),
                points: vec![(c.wall_s, get(c))],
            })
            .collect();
        let png = dir.join(format!("{metric}_vs_wall.png"));
        if let Err(e) = draw_points(
            &png,
            &format!("{metric} against wall time"),
            "wall time (s)",
            metric,
            &series,
        ) {
            eprintln!("warning: {e}");
        }
    }
}

//! One setting's run, timed and measured: wall and CPU time, peak memory, steps, and the
//! errors the scene allows (energy and angular-momentum drift, tree-force error, an
//! equilibrium planet's density error, colliding slabs' Rankine–Hugoniot error).

use super::Cost;
use crate::gravity;
use crate::physics::GravitySolver;
use crate::run::{start, RunOptions};
use crate::scene::slabs::{SlabCollision, SlabRun};
use crate::scene::LoadedScene;
use crate::sph::surface::SurfaceEstimator;
use anyhow::Context;
use gi_analysis::bound::{self, BoundOptions};
use gi_analysis::disc::{self, DiscOptions};
use gi_analysis::run_dir::RunDir;
use gi_analysis::snapshot::Snapshot;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most particles whose tree force is compared with direct summation (each costs O(N)).
pub const FORCE_ERROR_SAMPLES: usize = 5_000;

/// Returns the allocator's free pages to the system (glibc's `malloc_trim`; elsewhere nothing).
fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free memory; it has no preconditions.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// Peak resident memory (MB) since the last reset.
fn peak_memory_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// The largest error against the Rankine–Hugoniot jump of a slab collision, over the run's
/// snapshots (fronts' speed through all, shocked state of the last); `None` for other
/// scenes or before a shocked band has formed.
fn rankine_hugoniot_error(
    loaded: &LoadedScene,
    snapshots: &[PathBuf],
) -> anyhow::Result<Option<f64>> {
    if SlabCollision::of(&loaded.scene).is_none() {
        return Ok(None);
    }
    let snaps = snapshots
        .iter()
        .map(|p| Snapshot::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SlabRun::measure(&loaded.scene, snaps)?
        .and_then(|r| r.errors)
        .map(|e| e.largest()))
}

pub(super) fn measure_run(
    loaded: &LoadedScene,
    dir: &Path,
    name: &str,
    threads: Option<usize>,
) -> anyhow::Result<Cost> {
    let result = dir.join("cost.json");
    if let Ok(text) = std::fs::read_to_string(&result) {
        if let Ok(c) = serde_json::from_str::<Cost>(&text) {
            eprintln!("{name}: done before, kept");
            return Ok(c);
        }
    }
    // Reset the high-water mark so each run's peak is its own: first hand the memory freed by
    // earlier settings back to the system, which glibc's allocator otherwise keeps resident
    // (after a 1e7-particle setting, a 1e4 one measured 593 MB without this and 125 MB with
    // it, against 62 MB after a 1e6 one).
    release_freed_memory();
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("building the thread pool")?;
    let (wall, cpu0) = (Instant::now(), crate::run::process_cpu_seconds());
    let summary = pool
        .install(|| {
            start(
                loaded,
                &RunOptions {
                    out_dir: dir.to_path_buf(),
                    ..RunOptions::default()
                },
            )
        })
        .with_context(|| format!("setting {name}"))?;
    let (wall_s, cpu_s, peak) = (
        wall.elapsed().as_secs_f64(),
        crate::run::process_cpu_seconds() - cpu0,
        peak_memory_mb(),
    );
    let log = RunDir::new(dir).read_log()?;
    let last = summary
        .snapshots
        .last()
        .context("the run wrote no snapshot")?;
    let snap = Snapshot::read(last)?;
    // The change of L_z relative to |L_z(0)|, or, for a body without spin (L = 0), to
    // Σ m |x||v| at the end: the angular momentum the motions could carry.
    let l = &log.angular_momentum_z_kg_m2_s;
    let n = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let budget: f64 = (0..snap.particles.len())
        .map(|i| {
            let (x, v) = (
                snap.particles.positions_m[i],
                snap.particles.velocities_m_s[i],
            );
            snap.particles.masses_kg[i] * n(x) * n(v)
        })
        .sum();
    // Without spin and without motion at the end L_z is exactly zero throughout.
    let l_drift = match (l.first(), l.last()) {
        (Some(&a), Some(&b)) if a.abs().max(budget) > 0.0 => (b - a) / a.abs().max(budget),
        _ => 0.0,
    };
    let physics = loaded.scene.physics;
    // Bound and disc masses mean something only under self-gravity (not for slabs).
    let (remnant_mass_kg, disc_mass_kg) = match physics.gravity_solver() {
        Some(_) => {
            let b = bound::analyse(&snap.particles, &BoundOptions::default());
            let opts = DiscOptions {
                bins: 1,
                ..DiscOptions::default()
            };
            let d = disc::analyse(&snap.particles, &b, &snap.materials, &opts);
            (Some(b.largest.mass_kg), Some(d.disc_mass_kg))
        }
        None => (None, None),
    };
    let p = &snap.particles;
    let soft = || -> Vec<f64> {
        p.smoothing_lengths_m
            .iter()
            .map(|&h| physics.softening().length(h))
            .collect()
    };
    let gravity_force_error = match physics.gravity_solver() {
        Some(GravitySolver::Tree { theta, tolerance }) => Some(gravity::tree_force_error(
            &p.positions_m,
            &p.masses_kg,
            &soft(),
            theta,
            tolerance,
            FORCE_ERROR_SAMPLES,
        )),
        Some(GravitySolver::Fmm { theta }) => Some(gravity::fmm_force_error(
            &p.positions_m,
            &p.masses_kg,
            &soft(),
            theta,
            FORCE_ERROR_SAMPLES,
        )),
        _ => None,
    };
    let density_error = snap
        .profile
        .as_ref()
        .and_then(|_| {
            crate::ic::quality::measure(&snap, physics.kernel, physics.neighbours, None).ok()
        })
        .map(|q| {
            // The densities the run's EOS read: an evolved run's own, or the SPH estimate.
            let used = match (physics.evolved_density(), physics.surface_correction()) {
                (true, _) => q.stored,
                (false, None) => q.plain,
                (false, Some(SurfaceEstimator::Paper)) => q.paper_corrected,
                (false, Some(SurfaceEstimator::Linear)) => q.linear_corrected,
            };
            used.interior.rms
        });
    let cost = Cost {
        setting: name.to_string(),
        particles: snap.particles.len(),
        threads: pool.current_num_threads(),
        simulated_s: summary.time_s,
        wall_s,
        setup_wall_s: wall_s - summary.wall_s,
        cpu_s,
        peak_memory_mb: peak,
        steps: summary.steps,
        energy_drift: log.energy_drift().last().copied().unwrap_or(0.0),
        angular_momentum_drift: l_drift,
        remnant_mass_kg,
        disc_mass_kg,
        gravity_force_error,
        density_error,
        rankine_hugoniot_error: rankine_hugoniot_error(loaded, &summary.snapshots)?,
        remnant_mass_error: None,
        disc_mass_error: None,
    };
    std::fs::write(&result, serde_json::to_string_pretty(&cost)?)
        .with_context(|| format!("writing {}", result.display()))?;
    Ok(cost)
}

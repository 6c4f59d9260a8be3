//! The energy drift of a run with the potential energy summed directly instead of by the
//! tree: separates what the integration lost from the tree potential's own error, which the
//! drift `gi sim` reports (tree potentials) carries at the 1e-5 level of |E|.
//!
//! ```sh
//! cargo run --release --example direct_energy -- RUN_DIR [RUN_DIR ...]
//! ```
//! compares each run's first snapshot (`snap_0000.h5`) with its checkpoint, softened as the
//! run's scene (stored in the checkpoint) softens.

use anyhow::Context;
use gi::engine::energies_of;
use gi::gi_analysis::snapshot::{Particles, Snapshot};
use gi::gravity::direct;
use gi::physics::Softening;
use gi::scene::LoadedScene;
use std::path::Path;

/// Kinetic, internal, and potential energy by direct summation and from the stored tree
/// potentials (J).
fn energies(p: &Particles, softening: Softening) -> (f64, f64, f64, f64) {
    let soft: Vec<f64> = p
        .smoothing_lengths_m
        .iter()
        .map(|&h| softening.length(h))
        .collect();
    let (_, phi) = direct(&p.positions_m, &p.masses_kg, &soft);
    let direct_pot = 0.5 * (0..p.len()).map(|i| p.masses_kg[i] * phi[i]).sum::<f64>();
    let (kin, int, tree_pot) = energies_of(p);
    (kin, int, direct_pot, tree_pot)
}

fn main() -> anyhow::Result<()> {
    let dirs: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(
        !dirs.is_empty(),
        "usage: direct_energy RUN_DIR [RUN_DIR ...]"
    );
    for dir in dirs {
        let dir = Path::new(&dir);
        let first = dir.join("snap_0000.h5");
        let start = Snapshot::read(&first).with_context(|| first.display().to_string())?;
        let last = dir.join("checkpoint.h5");
        let end = gi::run::checkpoint::read(&last).with_context(|| last.display().to_string())?;
        let scene =
            LoadedScene::from_str(&end.scene_toml, &last.display().to_string(), dir.into())?;
        let softening = scene.scene.physics.softening();
        let (k0, u0, d0, t0) = energies(&start.particles, softening);
        let (k1, u1, d1, t1) = energies(&end.particles, softening);
        // `gi sim`'s normalisation: the total energy at the start, tree potentials.
        let scale = (k0 + u0 + t0).abs();
        println!(
            "{}: t = {} s: drift {:+.3e} (tree potentials), {:+.3e} (direct); \
             tree − direct potential energy {:+.3e} at the start, {:+.3e} at the end (of |E0|)",
            dir.display(),
            end.state.time_s,
            ((k1 + u1 + t1) - (k0 + u0 + t0)) / scale,
            ((k1 + u1 + d1) - (k0 + u0 + d0)) / scale,
            (t0 - d0) / scale,
            (t1 - d1) / scale,
        );
    }
    Ok(())
}

//! Shared helpers of the gi-analysis integration tests.
//!
//! Each test crate uses a part of them; the rest would be flagged as dead there.
#![allow(dead_code)]

mod skip;
#[allow(unused_imports)]
pub use skip::skip_loudly;

use gi_analysis::material::MaterialTable;
use gi_analysis::snapshot::{Particles, Snapshot};

/// A deterministic pseudo-random sequence in [0, 1) (no test depends on its quality).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A snapshot of `n` particles of iron (every third) and granite with every field filled,
/// the same for the same `n` on every run and machine.
pub fn sample_snapshot(n: usize) -> Snapshot {
    let mut r = Lcg(42);
    let mut v3 = |scale: f64| -> Vec<[f64; 3]> {
        (0..n)
            .map(|_| [0; 3].map(|_| (r.next() - 0.5) * scale))
            .collect()
    };
    let positions_m = v3(1.2e7);
    let velocities_m_s = v3(2e4);
    let mut r = Lcg(7);
    let mut s =
        |lo: f64, hi: f64| -> Vec<f64> { (0..n).map(|_| lo + (hi - lo) * r.next()).collect() };
    let particles = Particles {
        positions_m,
        velocities_m_s,
        masses_kg: s(1e19, 2e19),
        internal_energies_j_kg: s(0.0, 1e7),
        densities_kg_m3: s(100.0, 12000.0),
        pressures_pa: s(0.0, 3e11),
        smoothing_lengths_m: s(1e5, 1e6),
        ids: (0..n as u64).map(|i| i * 3 + 1).collect(),
        material_ids: (0..n).map(|i| if i % 3 == 0 { 150 } else { 151 }).collect(),
        temperatures_k: Some(s(0.0, 1e4)),
        potentials_j_kg: Some(s(-6e7, 0.0)),
        isentrope_labels_j_kg: Some(s(0.0, 5e6)),
    };
    let mut snap = Snapshot::new(1234.5, particles, &MaterialTable::builtin());
    snap.profile = Some(gi_analysis::profile::RadialProfile {
        r_m: vec![0.0, 1e6, 2e6, 2e6, 6e6],
        m_kg: vec![0.0, 1e22, 8e22, 8e22, 6e24],
        rho_kg_m3: vec![12000.0, 11000.0, 10000.0, 4000.0, 2000.0],
        p_pa: vec![3e11, 2e11, 1e11, 1e11, 1e5],
        u_j_kg: vec![3e6, 2e6, 1e6, 2e6, 1.5e6],
        t_k: vec![5000.0, 4000.0, 3000.0, 3000.0, 2000.0],
        material_id: vec![150, 150, 150, 151, 151],
    });
    snap.scene_toml = Some("[scene]\nname = \"test ü\"\n".into());
    snap
}

/// [`sample_snapshot`] with SWIFT's own Tillotson iron and granite (IDs 100/101), the
/// materials a SWIFT initial-conditions file may hold.
pub fn swift_sample_snapshot(n: usize) -> Snapshot {
    let mut snap = sample_snapshot(n);
    for id in &mut snap.particles.material_ids {
        *id -= 50;
    }
    snap.materials = MaterialTable::builtin().subset(&snap.particles.material_ids);
    snap
}

/// Appends one particle (u = 1e6 J/kg, P = 0) and returns its index.
#[allow(clippy::too_many_arguments)]
pub fn push_particle(
    p: &mut Particles,
    x: [f64; 3],
    v: [f64; 3],
    m: f64,
    rho: f64,
    h: f64,
    id: u64,
    material: i32,
) -> usize {
    p.positions_m.push(x);
    p.velocities_m_s.push(v);
    p.masses_kg.push(m);
    p.internal_energies_j_kg.push(1e6);
    p.densities_kg_m3.push(rho);
    p.pressures_pa.push(0.0);
    p.smoothing_lengths_m.push(h);
    p.ids.push(id);
    p.material_ids.push(material);
    p.len() - 1
}

/// A uniform sphere of density `rho` (kg/m³) and radius `radius` (m) on a cubic lattice of
/// `cells` spacings per radius, centred at `centre` and moving with `velocity`, support
/// radius 2.5 spacings, IDs from `first_id`.
pub fn lattice_sphere(
    p: &mut Particles,
    radius: f64,
    rho: f64,
    cells: i32,
    centre: [f64; 3],
    velocity: [f64; 3],
    first_id: u64,
) {
    let d = radius / cells as f64;
    let m = rho * d * d * d;
    let mut id = first_id;
    for i in -cells..=cells {
        for j in -cells..=cells {
            for k in -cells..=cells {
                let x = [
                    (i as f64 + 0.5) * d,
                    (j as f64 + 0.5) * d,
                    (k as f64 + 0.5) * d,
                ];
                if (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() < radius {
                    let pos = [x[0] + centre[0], x[1] + centre[1], x[2] + centre[2]];
                    push_particle(p, pos, velocity, m, rho, 2.5 * d, id, 151);
                    id += 1;
                }
            }
        }
    }
}

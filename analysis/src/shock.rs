//! A planar shock pair running outwards along x from a contact plane at x = 0, as two
//! identical slabs colliding head-on make (the paper's §5 shock test): where the fronts are
//! and the mean state behind them, measured near the x axis so that the rarefactions from
//! the slabs' sides stay out of the measurement.

use crate::snapshot::Particles;

/// Where and how finely a shock is probed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShockProbe {
    /// Particles with |y| and |z| below this (m) are measured.
    pub axis_half_width_m: f64,
    /// Width of the bins in |x| (m) in which the density profile is averaged.
    pub bin_m: f64,
}

/// The mean state of a band of particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandState {
    pub density_kg_m3: f64,
    pub pressure_pa: f64,
    /// Specific internal energy (J/kg).
    pub energy_j_kg: f64,
    /// Particles averaged.
    pub count: usize,
}

impl ShockProbe {
    /// Indices of the particles near the x axis.
    pub fn near_axis(&self, p: &Particles) -> Vec<usize> {
        (0..p.len())
            .filter(|&i| {
                let x = p.positions_m[i];
                x[1].abs() < self.axis_half_width_m && x[2].abs() < self.axis_half_width_m
            })
            .collect()
    }

    /// The mean (ρ, P, u) of the near-axis particles with `lo` < |x| < `hi` (m); `None` when
    /// the band holds no particle.
    pub fn band_state(&self, p: &Particles, lo_m: f64, hi_m: f64) -> Option<BandState> {
        let band: Vec<usize> = self
            .near_axis(p)
            .into_iter()
            .filter(|&i| (lo_m..hi_m).contains(&p.positions_m[i][0].abs()))
            .collect();
        if band.is_empty() {
            return None;
        }
        let mean = |f: &[f64]| band.iter().map(|&i| f[i]).sum::<f64>() / band.len() as f64;
        Some(BandState {
            density_kg_m3: mean(&p.densities_kg_m3),
            pressure_pa: mean(&p.pressures_pa),
            energy_j_kg: mean(&p.internal_energies_j_kg),
            count: band.len(),
        })
    }

    /// The shock fronts' |x| (m): where the near-axis mean density, binned in |x|, falls
    /// through `rho_mid_kg_m3` for the last time going outwards, interpolated linearly
    /// between the two bins, each placed at its particles' mean |x|. Empty bins (lattice
    /// planes are about a bin apart) are skipped, not read as zero density, and placing a
    /// bin at its particles rather than at its centre keeps the lattice's discreteness out
    /// of the front's track (a bin-centred front jittered by a third of a spacing). The
    /// outermost crossing is taken because the wall-heated particles at the contact plane
    /// are under-dense too. `None` without such a crossing.
    pub fn front_m(&self, p: &Particles, rho_mid_kg_m3: f64) -> Option<f64> {
        let axis = self.near_axis(p);
        let extent = axis
            .iter()
            .map(|&i| p.positions_m[i][0].abs())
            .fold(0.0, f64::max);
        let bins = (extent / self.bin_m) as usize + 1;
        // Per bin: Σρ, Σ|x|, count.
        let mut sum = vec![(0.0, 0.0, 0usize); bins];
        for i in axis {
            let x = p.positions_m[i][0].abs();
            let k = ((x / self.bin_m) as usize).min(bins - 1);
            sum[k].0 += p.densities_kg_m3[i];
            sum[k].1 += x;
            sum[k].2 += 1;
        }
        let profile: Vec<(f64, f64)> = sum
            .iter()
            .filter(|b| b.2 > 0)
            .map(|&(rho, x, n)| (x / n as f64, rho / n as f64))
            .collect();
        let k = (1..profile.len())
            .rev()
            .find(|&k| profile[k - 1].1 >= rho_mid_kg_m3 && profile[k].1 < rho_mid_kg_m3)?;
        let ((x0, r0), (x1, r1)) = (profile[k - 1], profile[k]);
        Some(x0 + (r0 - rho_mid_kg_m3) / (r0 - r1) * (x1 - x0))
    }
}

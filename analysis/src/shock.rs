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
    /// within the bin. The outermost crossing is taken because the wall-heated particles at
    /// the contact plane are under-dense too. `None` without such a crossing.
    pub fn front_m(&self, p: &Particles, rho_mid_kg_m3: f64) -> Option<f64> {
        let axis = self.near_axis(p);
        let extent = axis
            .iter()
            .map(|&i| p.positions_m[i][0].abs())
            .fold(0.0, f64::max);
        let bins = (extent / self.bin_m) as usize + 1;
        let mut sum = vec![(0.0, 0usize); bins];
        for i in axis {
            let k = ((p.positions_m[i][0].abs() / self.bin_m) as usize).min(bins - 1);
            sum[k].0 += p.densities_kg_m3[i];
            sum[k].1 += 1;
        }
        let rho: Vec<f64> = sum
            .iter()
            .map(|&(s, n)| if n > 0 { s / n as f64 } else { 0.0 })
            .collect();
        let k = (1..rho.len())
            .rev()
            .find(|&k| rho[k - 1] >= rho_mid_kg_m3 && rho[k] < rho_mid_kg_m3)?;
        let t = (rho[k - 1] - rho_mid_kg_m3) / (rho[k - 1] - rho[k]);
        Some((k as f64 - 0.5 + t) * self.bin_m)
    }
}

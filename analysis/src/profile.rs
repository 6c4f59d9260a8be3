//! A planet's radial structure: the table a hydrostatic solver produces, which initial
//! conditions sample, snapshots store (`/Profile`) and `gi ic-quality` compares against.

use std::io::Write;
use std::path::Path;

/// A radial profile, ordered by increasing radius. At a layer interface the radius appears
/// twice, once with each material's state (the density jumps, P and T do not).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RadialProfile {
    /// Radius (m).
    pub r_m: Vec<f64>,
    /// Enclosed mass (kg).
    pub m_kg: Vec<f64>,
    /// Density (kg/m³).
    pub rho_kg_m3: Vec<f64>,
    /// Pressure (Pa).
    pub p_pa: Vec<f64>,
    /// Specific internal energy (J/kg).
    pub u_j_kg: Vec<f64>,
    /// Temperature (K).
    pub t_k: Vec<f64>,
    /// Material ID of each row.
    pub material_id: Vec<i32>,
}

/// One interpolated row of a profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileState {
    pub m_kg: f64,
    pub rho_kg_m3: f64,
    pub p_pa: f64,
    pub u_j_kg: f64,
    pub t_k: f64,
}

impl RadialProfile {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.r_m.len()
    }

    /// True when the profile has no rows.
    pub fn is_empty(&self) -> bool {
        self.r_m.is_empty()
    }

    /// Outer radius (m).
    pub fn radius_m(&self) -> f64 {
        self.r_m.last().copied().unwrap_or(0.0)
    }

    /// Total mass (kg).
    pub fn mass_kg(&self) -> f64 {
        self.m_kg.last().copied().unwrap_or(0.0)
    }

    /// The rows of material `id` as an index range (layers are contiguous).
    pub fn layer_rows(&self, id: i32) -> std::ops::Range<usize> {
        let first = self.material_id.iter().position(|&m| m == id).unwrap_or(0);
        let last = self
            .material_id
            .iter()
            .rposition(|&m| m == id)
            .map_or(first, |i| i + 1);
        first..last
    }

    /// Linear interpolation at radius `r` within the rows of material `id` (so a state at an
    /// interface is that material's side of the jump); outside the layer's radial range the
    /// nearest row of the layer is used.
    pub fn state_in_layer(&self, r: f64, id: i32) -> ProfileState {
        let rows = self.layer_rows(id);
        let rs = &self.r_m[rows.clone()];
        let k = rs.partition_point(|&x| x < r);
        let (i, j, w) = if k == 0 {
            (0, 0, 0.0)
        } else if k >= rs.len() {
            (rs.len() - 1, rs.len() - 1, 0.0)
        } else {
            let w = (r - rs[k - 1]) / (rs[k] - rs[k - 1]).max(f64::MIN_POSITIVE);
            (k - 1, k, w)
        };
        let (i, j) = (rows.start + i, rows.start + j);
        let lerp = |v: &[f64]| v[i] + w * (v[j] - v[i]);
        ProfileState {
            m_kg: lerp(&self.m_kg),
            rho_kg_m3: lerp(&self.rho_kg_m3),
            p_pa: lerp(&self.p_pa),
            u_j_kg: lerp(&self.u_j_kg),
            t_k: lerp(&self.t_k),
        }
    }

    /// The specific energy (J/kg) the profile gives material `id` at density `rho` (kg/m³):
    /// u against ρ interpolated linearly within the layer (an isentropic layer's isentrope;
    /// ρ falls outwards in a hydrostatic layer), and beyond the layer's densities continued
    /// from its nearest row along the first law, du = P/ρ² dρ.
    pub fn energy_at_density_in_layer(&self, rho: f64, id: i32) -> f64 {
        let rows = self.layer_rows(id);
        let (dense, light) = (rows.start, rows.end - 1);
        let along_first_law = |i: usize| {
            let r0 = self.rho_kg_m3[i];
            self.u_j_kg[i] + self.p_pa[i] / (r0 * r0) * (rho - r0)
        };
        if rho >= self.rho_kg_m3[dense] {
            return along_first_law(dense);
        }
        if rho <= self.rho_kg_m3[light] {
            return along_first_law(light);
        }
        // The first row of the layer at or below rho.
        let k = dense + self.rho_kg_m3[rows].partition_point(|&x| x > rho);
        let (r0, r1) = (self.rho_kg_m3[k - 1], self.rho_kg_m3[k]);
        let w = (r0 - rho) / (r0 - r1).max(f64::MIN_POSITIVE);
        self.u_j_kg[k - 1] + w * (self.u_j_kg[k] - self.u_j_kg[k - 1])
    }

    /// The material at radius `r` (the outer layer at an interface).
    pub fn material_at(&self, r: f64) -> i32 {
        let k = self.r_m.partition_point(|&x| x <= r);
        self.material_id[k.min(self.len() - 1)]
    }

    /// The radius (m) enclosing mass `m` (kg), by linear interpolation of m(r).
    pub fn radius_enclosing(&self, m: f64) -> f64 {
        let k = self.m_kg.partition_point(|&x| x < m);
        if k == 0 {
            return self.r_m[0];
        }
        if k >= self.len() {
            return self.radius_m();
        }
        let (m0, m1) = (self.m_kg[k - 1], self.m_kg[k]);
        let w = if m1 > m0 { (m - m0) / (m1 - m0) } else { 0.0 };
        self.r_m[k - 1] + w * (self.r_m[k] - self.r_m[k - 1])
    }

    /// Writes the table as CSV with unit-bearing column names, material by name.
    pub fn write_csv(
        &self,
        path: &Path,
        material_name: impl Fn(i32) -> String,
    ) -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "r_m,m_kg,rho_kg_m3,P_Pa,u_J_kg,T_K,material")?;
        for i in 0..self.len() {
            writeln!(
                f,
                "{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{}",
                self.r_m[i],
                self.m_kg[i],
                self.rho_kg_m3[i],
                self.p_pa[i],
                self.u_j_kg[i],
                self.t_k[i],
                material_name(self.material_id[i])
            )?;
        }
        f.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::RadialProfile;

    /// Two layers of three rows each, the interface at 2 m.
    fn two_layers() -> RadialProfile {
        RadialProfile {
            r_m: vec![0.0, 1.0, 2.0, 2.0, 3.0, 4.0],
            m_kg: vec![0.0, 1.0, 2.0, 2.0, 3.0, 4.0],
            rho_kg_m3: vec![9.0, 8.0, 7.0, 4.0, 3.0, 2.0],
            p_pa: vec![90.0, 60.0, 40.0, 40.0, 20.0, 8.0],
            u_j_kg: vec![30.0, 25.0, 21.0, 50.0, 44.0, 40.0],
            t_k: vec![0.0; 6],
            material_id: vec![1, 1, 1, 2, 2, 2],
        }
    }

    #[test]
    fn energy_at_density_follows_the_layer_and_the_first_law_beyond_it() {
        let p = two_layers();
        // At a row's density, that row's u; between rows, linear in ρ; each layer its own.
        assert_eq!(p.energy_at_density_in_layer(8.0, 1), 25.0);
        assert!((p.energy_at_density_in_layer(7.5, 1) - 23.0).abs() < 1e-12);
        assert!((p.energy_at_density_in_layer(3.5, 2) - 47.0).abs() < 1e-12);
        // Denser than the layer's densest row: u + P/ρ² Δρ from it (90/81 per kg/m³).
        let beyond = p.energy_at_density_in_layer(9.9, 1);
        assert!(
            (beyond - (30.0 + 90.0 / 81.0 * 0.9)).abs() < 1e-12,
            "{beyond}"
        );
        // Lighter than its lightest row: from that row (8/4 per kg/m³), downwards.
        let below = p.energy_at_density_in_layer(1.5, 2);
        assert!((below - (40.0 - 2.0 * 0.5)).abs() < 1e-12, "{below}");
    }
}

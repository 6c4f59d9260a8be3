//! A run's `log.csv`, written and read by this one module: one row per step with the time,
//! the energies (kinetic, internal, potential, total; J), linear (kg m/s) and angular
//! momentum (kg m²/s, about the origin), cumulative counts of pressure-floor,
//! minimum-sound-speed, surface-estimator fallback and off-table EOS events, of the energy
//! floor's raises and the internal energy they added (J), the particles below the cold curve, and the particles on each block rung (rung 0 the longest step). Read
//! back it gives
//! the time series and the RMS velocity v_RMS = √(2 E_kin / M) (M the run's total mass), the
//! paper's measure of how quiet an equilibrium planet stays (Fig. 2).

use std::path::Path;

/// The header line of a log with block rungs 0 to `rungs`.
pub fn header(rungs: u32) -> String {
    let mut h = String::from(
        "step,time_s,dt_s,e_kin_j,e_int_j,e_pot_j,e_tot_j,p_x_kg_m_s,p_y_kg_m_s,p_z_kg_m_s,l_x_kg_m2_s,l_y_kg_m2_s,l_z_kg_m2_s,pressure_floor_events,min_sound_speed_events,surface_fallback_events,off_table_events,energy_floor_events,energy_floor_added_j,below_cold_curve",
    );
    for k in 0..=rungs {
        h.push_str(&format!(",rung_{k}"));
    }
    h
}

/// The column of the step number and of the total energy in a row.
pub const STEP_COLUMN: usize = 0;
pub const TOTAL_ENERGY_COLUMN: usize = 6;

/// One row of the log: the state after a step.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRow {
    pub step: u64,
    pub time_s: f64,
    /// Length of the step (s).
    pub dt_s: f64,
    pub kinetic_j: f64,
    pub internal_j: f64,
    pub potential_j: f64,
    pub momentum_kg_m_s: [f64; 3],
    pub angular_momentum_kg_m2_s: [f64; 3],
    pub pressure_floor_events: u64,
    pub min_sound_speed_events: u64,
    pub surface_fallback_events: u64,
    /// EOS evaluations off a tabulated material's grid.
    pub off_table_events: u64,
    /// Kicks after which the energy floor raised a particle's u.
    pub energy_floor_events: u64,
    /// The internal energy the floor's raises added (J).
    pub energy_floor_added_j: f64,
    pub below_cold_curve: usize,
    /// Particles on each rung; rungs past its end are written as 0.
    pub rung_counts: Vec<u64>,
}

impl LogRow {
    /// The row as a line of a log with rungs 0 to `rungs`.
    pub fn to_csv(&self, rungs: u32) -> String {
        let (p, l) = (self.momentum_kg_m_s, self.angular_momentum_kg_m2_s);
        let total = self.kinetic_j + self.internal_j + self.potential_j;
        let mut row = format!(
            "{},{:.12e},{:.6e},{:.12e},{:.12e},{:.12e},{total:.12e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{},{},{},{},{:.9e},{}",
            self.step, self.time_s, self.dt_s, self.kinetic_j, self.internal_j, self.potential_j, p[0], p[1], p[2], l[0], l[1], l[2], self.pressure_floor_events, self.min_sound_speed_events, self.surface_fallback_events, self.off_table_events, self.energy_floor_events, self.energy_floor_added_j, self.below_cold_curve
        );
        for k in 0..=rungs as usize {
            row.push_str(&format!(
                ",{}",
                self.rung_counts.get(k).copied().unwrap_or(0)
            ));
        }
        row
    }
}

/// The time series of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunLog {
    pub step: Vec<u64>,
    pub time_s: Vec<f64>,
    pub kinetic_j: Vec<f64>,
    pub internal_j: Vec<f64>,
    pub potential_j: Vec<f64>,
    pub total_j: Vec<f64>,
    /// z component of the angular momentum about the origin (kg m²/s).
    pub angular_momentum_z_kg_m2_s: Vec<f64>,
    /// Total linear momentum (kg m/s).
    pub momentum_kg_m_s: Vec<[f64; 3]>,
}

/// Errors reading a log, naming the file and row.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct LogError {
    pub path: String,
    pub message: String,
}

impl RunLog {
    /// Reads `path` (a gi log.csv).
    pub fn read(path: &Path) -> Result<RunLog, LogError> {
        let err = |message: String| LogError {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| *h == name)
                .ok_or_else(|| err(format!("no column {name}")))
        };
        let cols = [
            col("step")?,
            col("time_s")?,
            col("e_kin_j")?,
            col("e_int_j")?,
            col("e_pot_j")?,
            col("e_tot_j")?,
            col("l_z_kg_m2_s")?,
            col("p_x_kg_m_s")?,
            col("p_y_kg_m_s")?,
            col("p_z_kg_m_s")?,
        ];
        let mut log = RunLog {
            step: Vec::new(),
            time_s: Vec::new(),
            kinetic_j: Vec::new(),
            internal_j: Vec::new(),
            potential_j: Vec::new(),
            total_j: Vec::new(),
            angular_momentum_z_kg_m2_s: Vec::new(),
            momentum_kg_m_s: Vec::new(),
        };
        for (row, line) in lines.enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            let num = |i: usize| {
                f.get(i).and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
                    err(format!(
                        "row {}: column {} is not a number",
                        row + 2,
                        header[i]
                    ))
                })
            };
            let v: Vec<f64> = cols.iter().map(|&c| num(c)).collect::<Result<_, _>>()?;
            log.step.push(v[0] as u64);
            log.time_s.push(v[1]);
            log.kinetic_j.push(v[2]);
            log.internal_j.push(v[3]);
            log.potential_j.push(v[4]);
            log.total_j.push(v[5]);
            log.angular_momentum_z_kg_m2_s.push(v[6]);
            log.momentum_kg_m_s.push([v[7], v[8], v[9]]);
        }
        Ok(log)
    }

    /// v_RMS (m/s) at every row for a run of total mass `mass_kg`.
    pub fn v_rms_m_s(&self, mass_kg: f64) -> Vec<f64> {
        self.kinetic_j
            .iter()
            .map(|k| (2.0 * k / mass_kg).sqrt())
            .collect()
    }

    /// How far the centre of mass's velocity has moved from its start, |p − p_0|/M (m/s), at
    /// every row, for a run of total mass `mass_kg`. Momentum is conserved exactly only by
    /// equal and opposite pair forces applied at one time, so this measures what the tree
    /// walk and block steps do not conserve. Rows within a block step hold velocities of
    /// different times; at the block's end all are synchronised.
    pub fn centre_of_mass_velocity_change_m_s(&self, mass_kg: f64) -> Vec<f64> {
        let p0 = self.momentum_kg_m_s.first().copied().unwrap_or([0.0; 3]);
        self.momentum_kg_m_s
            .iter()
            .map(|p| {
                let d: [f64; 3] = std::array::from_fn(|k| p[k] - p0[k]);
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / mass_kg
            })
            .collect()
    }

    /// (E − E_0)/|E_0| at every row.
    pub fn energy_drift(&self) -> Vec<f64> {
        let e0 = self.total_j.first().copied().unwrap_or(0.0);
        self.total_j.iter().map(|e| (e - e0) / e0.abs()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log of rows (time, p) with every other column zero.
    fn write_log(dir: &Path, rows: &[(f64, [f64; 3])]) -> std::path::PathBuf {
        let head = header(0);
        let columns = head.split(',').count();
        let mut text = head.clone() + "\n";
        for (k, (t, p)) in rows.iter().enumerate() {
            let mut f = vec!["0".to_string(); columns];
            f[0] = k.to_string();
            f[1] = t.to_string();
            for (c, v) in p.iter().enumerate() {
                f[7 + c] = v.to_string();
            }
            text += &(f.join(",") + "\n");
        }
        let path = dir.join("log.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn the_centre_of_mass_velocity_change_is_the_momentum_change_over_the_mass() {
        let dir = tempfile::tempdir().unwrap();
        let path = write_log(
            dir.path(),
            &[
                (0.0, [1e20, 0.0, -2e20]),
                (10.0, [4e20, 4e20, -2e20]),
                (20.0, [1e20, 0.0, -2e20]),
            ],
        );
        let log = RunLog::read(&path).unwrap();
        let dv = log.centre_of_mass_velocity_change_m_s(1e20);
        assert_eq!(dv, [0.0, 5.0, 0.0]);
        // A log without the momentum names the missing column.
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("p_y_kg_m_s", "q");
        std::fs::write(&path, text).unwrap();
        let e = RunLog::read(&path).unwrap_err().to_string();
        assert!(e.contains("no column p_y_kg_m_s"), "{e}");
    }
}

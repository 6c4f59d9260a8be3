//! Writing the per-step log of conserved quantities (its columns are
//! [`gi_analysis::runlog`]'s), and keeping the rows a checkpoint knows on restart.

use crate::engine::Simulation;
use anyhow::Context;
use gi_analysis::recording::Conserved;
use gi_analysis::runlog::{header, LogRow, STEP_COLUMN, TOTAL_ENERGY_COLUMN};
use gi_analysis::snapshot::temporary_name;
use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};

pub struct Log {
    path: PathBuf,
    /// The file, or nowhere on a rank other than the one that writes (`engine::ranks`).
    out: BufWriter<Box<dyn Write>>,
    rungs: u32,
    first_total_j: Option<f64>,
    last_total_j: f64,
}

impl Log {
    /// A new log (an old one at `path` is replaced).
    pub fn create(path: &Path, rungs: u32) -> anyhow::Result<Log> {
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut out = BufWriter::new(Box::new(file) as Box<dyn Write>);
        writeln!(out, "{}", header(rungs))?;
        Ok(Log {
            path: path.into(),
            out,
            rungs,
            first_total_j: None,
            last_total_j: 0.0,
        })
    }

    /// A log that keeps the energies (for the drift) and writes nothing: a rank's other
    /// than the one that writes the run's files.
    pub fn unwritten(path: &Path, rungs: u32) -> Log {
        Log {
            path: path.into(),
            out: BufWriter::new(Box::new(std::io::sink())),
            rungs,
            first_total_j: None,
            last_total_j: 0.0,
        }
    }

    /// The log of a restarted run: the rows up to `steps` (those the checkpoint knows) are
    /// kept, later ones (written after the checkpoint, before the interruption) dropped; a
    /// missing log starts afresh. The kept rows are written to a temporary file that then
    /// replaces the log, so a run killed while restarting still has every row its checkpoint
    /// knows (a log truncated in place holds them only in a buffer until the first flush).
    pub fn reopen(path: &Path, rungs: u32, steps: u64) -> anyhow::Result<Log> {
        if !path.exists() {
            // A run directory without its log (moved away) continues with a new one.
            return Log::create(path, rungs);
        }
        let kept = rows_up_to(path, rungs, steps)?;
        replace_with_rows(path, rungs, &kept)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("opening {} to append", path.display()))?;
        let total = |line: &str| {
            line.split(',')
                .nth(TOTAL_ENERGY_COLUMN)
                .and_then(|s| s.parse::<f64>().ok())
        };
        Ok(Log {
            path: path.into(),
            out: BufWriter::new(Box::new(file)),
            rungs,
            first_total_j: kept.first().and_then(|l| total(l)),
            last_total_j: kept.last().and_then(|l| total(l)).unwrap_or(0.0),
        })
    }

    /// One row after step `step` of length `dt_s`; returns what it logged.
    pub fn row(&mut self, sim: &Simulation, step: u64, dt_s: f64) -> anyhow::Result<Conserved> {
        let (kin, int, pot) = sim.state.energies();
        let total = kin + int + pot;
        self.first_total_j.get_or_insert(total);
        self.last_total_j = total;
        let (p, l) = sim.state.momenta();
        let row = LogRow {
            step,
            time_s: sim.time_s,
            dt_s,
            kinetic_j: kin,
            internal_j: int,
            potential_j: pot,
            momentum_kg_m_s: p,
            angular_momentum_kg_m2_s: l,
            pressure_floor_events: sim.state.floors.pressure_floor,
            min_sound_speed_events: sim.state.floors.min_sound_speed,
            surface_fallback_events: sim.state.floors.surface_fallback,
            off_table_events: sim.state.floors.off_table,
            energy_floor_events: sim.state.floors.energy_floor,
            energy_floor_added_j: sim.state.floors.energy_floor_added_j,
            below_cold_curve: sim.state.below_cold_curve(),
            rung_counts: sim.rung_counts.clone(),
        }
        .to_csv(self.rungs);
        // Flushed every step: a line per step costs nothing next to the step, and the log
        // can be watched while the run goes on.
        writeln!(self.out, "{row}")
            .and_then(|()| self.out.flush())
            .with_context(|| format!("writing {}", self.path.display()))?;
        Ok(Conserved {
            kinetic_j: kin,
            internal_j: int,
            potential_j: pot,
            angular_momentum_z_kg_m2_s: l[2],
        })
    }

    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.out
            .flush()
            .with_context(|| format!("writing {}", self.path.display()))
    }

    /// (E_last − E_first)/|E_first| of the rows logged.
    pub fn energy_drift(&self) -> f64 {
        self.first_total_j
            .map_or(0.0, |e0| self.relative_to_first(self.last_total_j - e0))
    }

    /// `energy_j` (J) over |E_first|, the first row's total energy (0 before any row).
    pub fn relative_to_first(&self, energy_j: f64) -> f64 {
        self.first_total_j.map_or(0.0, |e0| energy_j / e0.abs())
    }
}

/// The rows of the log at `path` with a step ≤ `steps`, checked against this gi's columns.
fn rows_up_to(path: &Path, rungs: u32, steps: u64) -> anyhow::Result<Vec<String>> {
    let text = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut lines = std::io::BufReader::new(text).lines();
    let first = lines.next().transpose()?.unwrap_or_default();
    if first != header(rungs) {
        anyhow::bail!(
            "{}: its columns are not the ones this gi writes (another version or max_rungs); move it away to restart",
            path.display()
        );
    }
    let mut kept = Vec::new();
    for line in lines {
        let line = line?;
        let step: u64 = line
            .split(',')
            .nth(STEP_COLUMN)
            .and_then(|s| s.parse().ok())
            .with_context(|| format!("{}: malformed row '{line}'", path.display()))?;
        if step <= steps {
            kept.push(line);
        }
    }
    Ok(kept)
}

/// Replaces the log at `path` by its header and `rows`, through a synced temporary file
/// renamed into place (the old log survives any failure before the rename).
fn replace_with_rows(path: &Path, rungs: u32, rows: &[String]) -> anyhow::Result<()> {
    let tmp = temporary_name(path);
    let written = (|| -> std::io::Result<()> {
        let mut out = BufWriter::new(std::fs::File::create(&tmp)?);
        writeln!(out, "{}", header(rungs))?;
        for row in rows {
            writeln!(out, "{row}")?;
        }
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.with_context(|| format!("rewriting {} through {}", path.display(), tmp.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reopened_log_holds_the_checkpointed_rows_on_disk_before_any_flush() {
        let dir = std::env::temp_dir().join(format!("gi-log-reopen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("log.csv");
        let row = |step: u64| format!("{step},{}.0,1.0,1,2,3,-{}.5", 10 * step, step);
        let mut text = header(2) + "\n";
        for step in 1..=5 {
            text += &(row(step) + "\n");
        }
        std::fs::write(&path, text).unwrap();

        // Kept alive: a run killed now must still find rows 1 to 3 in the file.
        let log = Log::reopen(&path, 2, 3).unwrap();
        let on_disk = std::fs::read_to_string(&path).unwrap();
        let expected: Vec<String> = std::iter::once(header(2)).chain((1..=3).map(row)).collect();
        assert_eq!(on_disk.lines().collect::<Vec<_>>(), expected);
        assert_eq!(log.last_total_j, -3.5);
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name() != "log.csv")
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
        drop(log);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

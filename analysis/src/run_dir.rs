//! A run directory's layout, known here and nowhere else: snapshots `snap_NNNN.h5`, the
//! per-step log `log.csv` (its columns in [`crate::runlog`]), the checkpoint `checkpoint.h5`
//! and the resolved scene `scene.toml`. The simulator writes through it, and the analysis
//! reads through it.

use crate::runlog::{LogError, RunLog};
use crate::snapshot::SnapshotError;
use std::path::{Path, PathBuf};

/// A run's log or snapshots could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    #[error(transparent)]
    Log(#[from] LogError),
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
}

/// A run's length, quietness and energy conservation, from its log.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Simulated time of the last row (s).
    pub end_time_s: f64,
    pub steps: usize,
    pub v_rms_max_m_s: f64,
    pub v_rms_end_m_s: f64,
    /// (E − E_0)/|E_0| at the last row.
    pub energy_drift_end: f64,
    /// The largest change of the centre of mass's velocity over the rows, |p − p_0|/M (m/s).
    pub com_velocity_change_max_m_s: f64,
    /// The same at the last row (m/s).
    pub com_velocity_change_end_m_s: f64,
    /// (t in hours, v_RMS in m/s) at every row.
    pub v_rms_m_s: Vec<(f64, f64)>,
}

/// A run directory (it need not exist yet).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    const LOG: &'static str = "log.csv";
    const CHECKPOINT: &'static str = "checkpoint.h5";
    const SCENE: &'static str = "scene.toml";

    pub fn new(root: impl Into<PathBuf>) -> Self {
        RunDir { root: root.into() }
    }

    /// The directory itself.
    pub fn path(&self) -> &Path {
        &self.root
    }

    /// Snapshot `k` (`snap_NNNN.h5`).
    pub fn snapshot(&self, k: u32) -> PathBuf {
        self.root.join(format!("snap_{k:04}.h5"))
    }

    /// The per-step log of conserved quantities.
    pub fn log(&self) -> PathBuf {
        self.root.join(Self::LOG)
    }

    /// The checkpoint a run restarts from.
    pub fn checkpoint(&self) -> PathBuf {
        self.root.join(Self::CHECKPOINT)
    }

    /// The resolved scene the run was started with.
    pub fn scene(&self) -> PathBuf {
        self.root.join(Self::SCENE)
    }

    /// Reads the log.
    pub fn read_log(&self) -> Result<RunLog, LogError> {
        RunLog::read(&self.log())
    }

    /// What the log says of the run: its length, v_RMS (with the total mass of the first
    /// snapshot) and energy drift.
    pub fn summary(&self) -> Result<RunSummary, RunDirError> {
        let log = self.read_log()?;
        let first = self.snapshots()?;
        let mass: f64 = crate::snapshot::Snapshot::read(&first[0])?
            .particles
            .masses_kg
            .iter()
            .sum();
        let v = log.v_rms_m_s(mass);
        let com = log.centre_of_mass_velocity_change_m_s(mass);
        Ok(RunSummary {
            end_time_s: log.time_s.last().copied().unwrap_or(0.0),
            steps: log.time_s.len().saturating_sub(1),
            v_rms_max_m_s: v.iter().copied().fold(0.0, f64::max),
            v_rms_end_m_s: v.last().copied().unwrap_or(0.0),
            energy_drift_end: log.energy_drift().last().copied().unwrap_or(0.0),
            com_velocity_change_max_m_s: com.iter().copied().fold(0.0, f64::max),
            com_velocity_change_end_m_s: com.last().copied().unwrap_or(0.0),
            v_rms_m_s: log.time_s.iter().map(|t| t / 3600.0).zip(v).collect(),
        })
    }

    /// Whether a file name is a snapshot's.
    fn is_snapshot(name: &str) -> bool {
        name.strip_prefix("snap_")
            .and_then(|n| n.strip_suffix(".h5"))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    }

    /// The snapshots, in the order of their numbers; an error names the directory when
    /// there is none.
    pub fn snapshots(&self) -> Result<Vec<PathBuf>, SnapshotError> {
        let io = |message: String| SnapshotError::Io {
            path: self.root.clone(),
            message,
        };
        let mut out = Vec::new();
        for entry in std::fs::read_dir(&self.root).map_err(|e| io(e.to_string()))? {
            let path = entry.map_err(|e| io(e.to_string()))?.path();
            if path
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(Self::is_snapshot)
            {
                out.push(path);
            }
        }
        if out.is_empty() {
            return Err(io("no snap_*.h5 files".into()));
        }
        // Zero-padded numbers sort as names (and wider numbers after narrower ones).
        out.sort_by(|a, b| {
            let key = |p: &PathBuf| (p.as_os_str().len(), p.clone());
            key(a).cmp(&key(b))
        });
        Ok(out)
    }

    /// The snapshots with their times (s), in time order.
    pub fn snapshots_by_time(&self) -> Result<Vec<(PathBuf, f64)>, SnapshotError> {
        let mut out = self
            .snapshots()?
            .into_iter()
            .map(|p| {
                let t = crate::snapshot::read_time(&p)?;
                Ok((p, t))
            })
            .collect::<Result<Vec<_>, SnapshotError>>()?;
        out.sort_by(|a, b| a.1.total_cmp(&b.1));
        Ok(out)
    }
}

//! The processes one run spans (MPI ranks, with `--features mpi` under `mpirun`), and how
//! the force passes share their work among them.
//!
//! Every rank holds every particle (replicated data). In each evaluation a rank computes the
//! density, hydro and tree-gravity rows of its own share of the active particles: a
//! contiguous range of the tree's Morton order holding an equal number of them. The rows a
//! rank did not compute are zero, so one sum across ranks gives every rank every row, and
//! each rank then steps the same state. A particle's row does not depend on which particles
//! are computed beside it, so the run is the same bit for bit on any number of ranks
//! (`tests/mpi.rs`), and a checkpoint written by R ranks restarts on R'. What this spreads
//! over machines is the force work; every rank still holds the whole state, so it does not
//! yet spread a run's memory.

use std::sync::OnceLock;

/// The ranks this process joined at start-up ([`join`]); one rank until then. MPI's world is
/// a property of the process, fixed once it is initialised, so it is kept here rather than
/// handed through every caller.
static JOINED: OnceLock<Ranks> = OnceLock::new();

/// What [`join`] leaves to keep alive: MPI is finalised when it is dropped, so it must
/// outlive the run.
pub struct RankSession {
    #[cfg(feature = "mpi")]
    _universe: Option<mpi::environment::Universe>,
    pub ranks: Ranks,
}

impl RankSession {
    /// With several ranks, reports `error` as this rank's and stops every rank (MPI_Abort):
    /// the others would otherwise wait for this one in the next sum. Rank 0 writes the
    /// run's files atomically, so the last good snapshot and checkpoint are kept.
    pub fn abort_others(&self, error: &anyhow::Error) {
        #[cfg(feature = "mpi")]
        if self.ranks.size > 1 {
            use mpi::traits::Communicator;
            eprintln!(
                "error on rank {} of {}: {error:#}",
                self.ranks.rank, self.ranks.size
            );
            mpi::topology::SimpleCommunicator::world().abort(1);
        }
        #[cfg(not(feature = "mpi"))]
        let _ = error;
    }
}

/// How many processes an MPI launcher (Open MPI's mpirun, MPICH's mpiexec) started this one
/// among, if one did.
fn launched_ranks() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
}

/// Joins the run's ranks: MPI's world when an MPI launcher started this process (and gi was
/// built with `--features mpi`), else one rank without initialising MPI, so that a plain
/// `gi sim` starts no MPI runtime. An error where a launcher started several processes of a
/// gi built without MPI: each would run the whole scene and write the same files.
pub fn join() -> Result<RankSession, String> {
    let launched = launched_ranks();
    #[cfg(feature = "mpi")]
    if launched.is_some() {
        let universe = mpi::initialize().ok_or("MPI was already initialised in this process")?;
        let ranks = Ranks::world();
        let _ = JOINED.set(ranks);
        return Ok(RankSession {
            _universe: Some(universe),
            ranks,
        });
    }
    #[cfg(not(feature = "mpi"))]
    if let Some(n @ 2..) = launched {
        return Err(format!(
            "an MPI launcher started {n} processes, but this gi was built without MPI: build it with `cargo build --release --features mpi` (README, \"Runs across machines\")"
        ));
    }
    let _ = launched;
    Ok(RankSession {
        #[cfg(feature = "mpi")]
        _universe: None,
        ranks: Ranks::single(),
    })
}

/// This process's place among the run's ranks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ranks {
    rank: usize,
    size: usize,
}

impl Default for Ranks {
    fn default() -> Self {
        Ranks::single()
    }
}

impl Ranks {
    /// A run in one process.
    pub fn single() -> Ranks {
        Ranks { rank: 0, size: 1 }
    }

    /// The ranks this process joined ([`join`]); one rank where it joined none.
    pub fn joined() -> Ranks {
        JOINED.get().copied().unwrap_or_default()
    }

    /// The ranks of MPI's world communicator (MPI initialised).
    #[cfg(feature = "mpi")]
    fn world() -> Ranks {
        use mpi::traits::Communicator;
        let world = mpi::topology::SimpleCommunicator::world();
        Ranks {
            rank: world.rank() as usize,
            size: world.size() as usize,
        }
    }

    /// This process's rank, 0 ≤ rank < [`Ranks::size`].
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// How many ranks the run spans.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Rank 0: the one that writes snapshots, checkpoints, the log and the progress bar.
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }

    /// This rank's share of the particles `mask` selects (tree order): the active particles
    /// from the (rank·k/size)-th to the ((rank+1)·k/size)-th of the k it selects. `None` with
    /// one rank, whose share is the whole mask.
    pub(crate) fn share(&self, mask: &[bool]) -> Option<Vec<bool>> {
        if self.size == 1 {
            return None;
        }
        let k = mask.iter().filter(|&&a| a).count();
        let (from, to) = (self.rank * k / self.size, (self.rank + 1) * k / self.size);
        let mut seen = 0;
        Some(
            mask.iter()
                .map(|&a| {
                    let own = a && (from..to).contains(&seen);
                    seen += a as usize;
                    own
                })
                .collect(),
        )
    }

    /// Every rank's values summed into `v` on every rank (the rows a rank did not compute
    /// are zero there, so each row arrives exactly as its rank computed it).
    pub(crate) fn sum(&self, v: &mut [f64]) {
        #[cfg(feature = "mpi")]
        if self.size > 1 {
            all_reduce(v, mpi::collective::SystemOperation::sum());
        }
        #[cfg(not(feature = "mpi"))]
        let _ = v;
    }

    /// [`Ranks::sum`] for vectors.
    pub(crate) fn sum_vectors(&self, v: &mut [[f64; 3]]) {
        self.sum(v.as_flattened_mut());
    }

    /// The largest of every rank's values into `v` on every rank.
    pub(crate) fn max(&self, v: &mut [u32]) {
        #[cfg(feature = "mpi")]
        if self.size > 1 {
            all_reduce(v, mpi::collective::SystemOperation::max());
        }
        #[cfg(not(feature = "mpi"))]
        let _ = v;
    }

    /// The sum of every rank's count.
    pub(crate) fn total(&self, count: usize) -> usize {
        let mut c = [count as f64];
        self.sum(&mut c);
        c[0] as usize
    }
}

/// `op` over every rank's `v`, in place on each.
#[cfg(feature = "mpi")]
fn all_reduce<T: mpi::datatype::Equivalence + Copy>(
    v: &mut [T],
    op: mpi::collective::SystemOperation,
) {
    use mpi::collective::CommunicatorCollectives;
    let send = v.to_vec();
    mpi::topology::SimpleCommunicator::world().all_reduce_into(&send[..], v, op);
}

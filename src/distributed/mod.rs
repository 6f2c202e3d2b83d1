//! Workers that train one policy together (DD-PPO, Wijmans et al. 2020) or share one
//! evaluation: who this process is among them, and the few collective operations they need.
//!
//! One process alone is `Solo`, whose collectives are no-ops; with the `mpi` feature and a
//! launch by `mpirun` (or Slurm's `srun`), `launch` joins the MPI job instead. Everything above
//! this module talks to `dyn Workers` and never to MPI itself, so the default build needs no MPI.

#[cfg(feature = "mpi")]
mod mpi;

#[derive(Debug, thiserror::Error)]
pub enum DistributedError {
    #[error("{0}")]
    Launch(String),
    #[error("worker {rank}: {message}")]
    Worker { rank: usize, message: String },
}

/// The processes of one job, seen from one of them. Every collective must be called by all
/// workers in the same order (as MPI's are); each gives every worker the same result, bit for
/// bit, so that workers that apply it stay identical.
pub trait Workers {
    /// This worker's index, 0 for the one that writes checkpoints, logs and reports.
    fn rank(&self) -> usize;
    fn count(&self) -> usize;
    /// Workers on this machine (they share its cores).
    fn local_count(&self) -> usize;
    /// Replaces `values` by their elementwise sum over all workers.
    fn sum_f32(&self, values: &mut [f32]);
    fn sum_f64(&self, values: &mut [f64]);
    /// Every worker's `value`, by rank.
    fn gather_all(&self, value: u64) -> Vec<u64>;
    /// Every worker's `bytes`, by rank, at rank 0 (`None` elsewhere).
    fn gather_bytes(&self, bytes: &[u8]) -> Option<Vec<Vec<u8>>>;
    /// Tells the others that this worker's rollout of the current round has ended (once per
    /// round, finished or preempted).
    fn announce_rollout_done(&self);
    /// How many other workers have announced the current round so far (without waiting).
    fn others_done(&self) -> usize;
    /// Waits for every other worker's announcement of the current round, which then ends.
    fn end_round(&self);
    /// Ends the whole job after an error on this worker.
    fn abort(&self, code: i32) -> !;

    fn is_leader(&self) -> bool {
        self.rank() == 0
    }
}

/// One process on its own.
pub struct Solo;

impl Workers for Solo {
    fn rank(&self) -> usize {
        0
    }
    fn count(&self) -> usize {
        1
    }
    fn local_count(&self) -> usize {
        1
    }
    fn sum_f32(&self, _: &mut [f32]) {}
    fn sum_f64(&self, _: &mut [f64]) {}
    fn gather_all(&self, value: u64) -> Vec<u64> {
        vec![value]
    }
    fn gather_bytes(&self, bytes: &[u8]) -> Option<Vec<Vec<u8>>> {
        Some(vec![bytes.to_vec()])
    }
    fn announce_rollout_done(&self) {}
    fn others_done(&self) -> usize {
        0
    }
    fn end_round(&self) {}
    fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
}

/// The environment variables by which MPI launchers (Open MPI's mpirun, MPICH's Hydra, PMIx
/// under Slurm's srun) tell a process that it is one rank of a job.
const LAUNCHER_VARIABLES: [&str; 4] = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"];

fn launched_by_mpi() -> bool {
    LAUNCHER_VARIABLES.iter().any(|v| std::env::var_os(v).is_some())
}

/// This process's place in its job: an MPI rank when an MPI launcher started it (which needs
/// the `mpi` feature), else `Solo`.
pub fn launch() -> Result<Box<dyn Workers>, DistributedError> {
    if !launched_by_mpi() {
        return Ok(Box::new(Solo));
    }
    #[cfg(feature = "mpi")]
    {
        Ok(Box::new(mpi::MpiWorkers::join()?))
    }
    #[cfg(not(feature = "mpi"))]
    {
        Err(DistributedError::Launch(
            "started by an MPI launcher, but this build has no MPI: build with `cargo build --release --features mpi` (Open MPI: apt-get install libopenmpi-dev openmpi-bin)".into(),
        ))
    }
}

/// The threads this process may use: `requested`, or by default its share of this machine's
/// cores among the workers running on it (at least one).
pub fn threads_per_worker(requested: Option<usize>, workers: &dyn Workers) -> usize {
    requested.unwrap_or_else(|| {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        (cores / workers.local_count()).max(1)
    })
}

/// A checksum of `values`' bits: workers compare theirs to prove they hold the same parameters.
pub fn checksum(values: &[f32]) -> u64 {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_bits().to_le_bytes()).collect();
    u64::from(crc32c::crc32c(&bytes)) | ((bytes.len() as u64) << 32)
}

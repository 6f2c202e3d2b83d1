//! The workers as the ranks of an MPI job (Open MPI through the `mpi` crate).
//!
//! Sums are reduced to rank 0 and broadcast from it, not all-reduced: MPI lets an all-reduce
//! add in a different order on different ranks, and DD-PPO needs every worker to apply the
//! same update bit for bit. Rollout announcements are point-to-point messages on their own
//! tag, one from every worker to every other per round; MPI keeps the messages between two
//! ranks in order, so a round's are never taken for the next one's.

use std::cell::{Cell, RefCell};

use mpi::collective::SystemOperation;
use mpi::environment::Universe;
use mpi::request::{Request, StaticScope};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use super::{DistributedError, Workers};

const ROLLOUT_DONE_TAG: i32 = 7001;
const GATHER_TAG: i32 = 7002;
static ROLLOUT_DONE: u8 = 1;

pub struct MpiWorkers {
    world: SimpleCommunicator,
    local_count: usize,
    /// This round's announcements, sent but perhaps not yet delivered.
    sends: RefCell<Vec<Request<'static, u8>>>,
    received: Cell<usize>,
    /// Finalizes MPI when the workers are dropped; declared last, so it drops last.
    _universe: Universe,
}

impl MpiWorkers {
    pub fn join() -> Result<MpiWorkers, DistributedError> {
        let universe = mpi::initialize().ok_or_else(|| DistributedError::Launch("MPI was initialized twice in one process".into()))?;
        let world = universe.world();
        let local_count = world.split_shared(world.rank()).size() as usize;
        Ok(MpiWorkers { world, local_count, sends: RefCell::new(Vec::new()), received: Cell::new(0), _universe: universe })
    }

    /// Sum at rank 0, then rank 0's result everywhere.
    fn sum<T: Equivalence + Copy + Default>(&self, values: &mut [T]) {
        let root = self.world.process_at_rank(0);
        if self.world.rank() == 0 {
            let mut total = vec![T::default(); values.len()];
            root.reduce_into_root(&*values, &mut total[..], SystemOperation::sum());
            values.copy_from_slice(&total);
        } else {
            root.reduce_into(&*values, SystemOperation::sum());
        }
        root.broadcast_into(values);
    }
}

impl Workers for MpiWorkers {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn count(&self) -> usize {
        self.world.size() as usize
    }

    fn local_count(&self) -> usize {
        self.local_count
    }

    fn sum_f32(&self, values: &mut [f32]) {
        self.sum(values)
    }

    fn sum_f64(&self, values: &mut [f64]) {
        self.sum(values)
    }

    fn gather_all(&self, value: u64) -> Vec<u64> {
        let mut all = vec![0u64; self.count()];
        self.world.all_gather_into(&value, &mut all[..]);
        all
    }

    fn gather_bytes(&self, bytes: &[u8]) -> Option<Vec<Vec<u8>>> {
        if self.world.rank() != 0 {
            self.world.process_at_rank(0).send_with_tag(bytes, GATHER_TAG);
            return None;
        }
        let mut all = vec![bytes.to_vec()];
        for rank in 1..self.world.size() {
            all.push(self.world.process_at_rank(rank).receive_vec_with_tag::<u8>(GATHER_TAG).0);
        }
        Some(all)
    }

    fn announce_rollout_done(&self) {
        let mut sends = self.sends.borrow_mut();
        for rank in (0..self.world.size()).filter(|&r| r != self.world.rank()) {
            sends.push(self.world.process_at_rank(rank).immediate_send_with_tag(StaticScope, &ROLLOUT_DONE, ROLLOUT_DONE_TAG));
        }
    }

    fn others_done(&self) -> usize {
        while let Some((message, _)) = self.world.any_process().immediate_matched_probe_with_tag(ROLLOUT_DONE_TAG) {
            let (_, _): (u8, _) = message.matched_receive();
            self.received.set(self.received.get() + 1);
        }
        self.received.get()
    }

    fn end_round(&self) {
        for _ in self.received.get()..self.count() - 1 {
            let (_, _): (u8, _) = self.world.any_process().receive_with_tag(ROLLOUT_DONE_TAG);
        }
        self.received.set(0);
        for send in self.sends.borrow_mut().drain(..) {
            send.wait();
        }
    }

    fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}

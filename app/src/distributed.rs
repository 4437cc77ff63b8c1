//! One domain per MPI rank (the `mpi` feature): `mpirun -np N spgcrack run`
//! and `spgcrack bench` split the mesh by recursive coordinate bisection and
//! step the domains together ([`solver::domain`]); rank 0 gathers the whole
//! state at every frame and writes the files a one-rank run writes, with the
//! same bits.

use mpi::Count;
use mpi::collective::SystemOperation;
use mpi::datatype::PartitionMut;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use solver::exact::{ExactSum, LIMBS};
use solver::{Simulation, SolverError};
use std::sync::OnceLock;

/// This process's place among the ranks, once MPI is started.
#[derive(Clone, Copy, Debug)]
pub struct World {
    /// This rank, `0 .. size`.
    pub rank: usize,
    /// Ranks in all.
    pub size: usize,
}

static WORLD: OnceLock<World> = OnceLock::new();

/// The ranks, when this process was started by an MPI launcher and MPI is up.
pub fn world() -> Option<World> {
    WORLD.get().copied()
}

/// Starts MPI when a launcher started this process (`launched` ranks): the
/// returned universe finalizes MPI when dropped, so keep it to the end.
/// Serialized threading: the solver calls MPI from one rayon worker at a time.
pub fn start(launched: Option<usize>) -> anyhow::Result<Option<mpi::environment::Universe>> {
    if launched.is_none() {
        return Ok(None);
    }
    let (universe, threading) = mpi::initialize_with_threading(mpi::Threading::Serialized)
        .ok_or_else(|| anyhow::anyhow!("MPI was initialized already"))?;
    if threading < mpi::Threading::Serialized {
        anyhow::bail!("this MPI library gives threading level {threading:?}; spgcrack needs Serialized");
    }
    let w = universe.world();
    let _ = WORLD.set(World { rank: w.rank() as usize, size: w.size() as usize });
    Ok(Some(universe))
}

/// [`solver::domain::Comm`] over MPI's world communicator.
pub struct MpiComm {
    world: World,
}

impl MpiComm {
    /// The world's communicator, once [`start`] has run.
    pub fn new() -> anyhow::Result<Self> {
        Ok(MpiComm { world: world().ok_or_else(|| anyhow::anyhow!("MPI is not started"))? })
    }
}

fn comm() -> SimpleCommunicator {
    SimpleCommunicator::world()
}

impl solver::domain::Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank
    }

    fn size(&self) -> usize {
        self.world.size
    }

    fn exchange(&mut self, peers: &[u32], send: &[Vec<f64>], recv: &mut [f64], recv_lens: &[usize]) {
        let w = comm();
        mpi::request::scope(|scope| {
            let guards: Vec<_> = peers
                .iter()
                .zip(send)
                .map(|(&p, s)| mpi::request::WaitGuard::from(w.process_at_rank(p as i32).immediate_send(scope, &s[..])))
                .collect();
            let mut rest = recv;
            for (&p, &len) in peers.iter().zip(recv_lens) {
                let (piece, tail) = rest.split_at_mut(len);
                w.process_at_rank(p as i32).receive_into(piece);
                rest = tail;
            }
            drop(guards);
        });
    }

    fn sum_exact(&mut self, sums: &mut [&mut ExactSum]) {
        let w = comm();
        let mut limbs = Vec::with_capacity(sums.len() * LIMBS);
        let special: Vec<f64> = sums.iter().map(|s| s.special()).collect();
        for s in sums.iter() {
            limbs.extend_from_slice(&s.limbs());
        }
        let mut total = vec![0i64; limbs.len()];
        let mut total_special = vec![0.0; special.len()];
        w.all_reduce_into(&limbs[..], &mut total[..], SystemOperation::sum());
        w.all_reduce_into(&special[..], &mut total_special[..], SystemOperation::sum());
        for (i, s) in sums.iter_mut().enumerate() {
            let mut l = [0i64; LIMBS];
            l.copy_from_slice(&total[i * LIMBS..(i + 1) * LIMBS]);
            **s = ExactSum::from_limbs(l, total_special[i]);
        }
    }

    fn min(&mut self, values: &mut [f64]) {
        let mine = values.to_vec();
        comm().all_reduce_into(&mine[..], values, SystemOperation::min());
    }

    fn gather(&mut self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        let w = comm();
        let root = w.process_at_rank(0);
        let len = bytes.len() as Count;
        if self.world.rank != 0 {
            root.gather_into(&len);
            root.gather_varcount_into(&bytes[..]);
            return Vec::new();
        }
        let mut lens = vec![0 as Count; self.world.size];
        root.gather_into_root(&len, &mut lens[..]);
        let displs: Vec<Count> = lens.iter().scan(0, |at, &l| Some(std::mem::replace(at, *at + l))).collect();
        let mut all = vec![0u8; lens.iter().map(|&l| l as usize).sum()];
        {
            let mut partition = PartitionMut::new(&mut all[..], &lens[..], &displs[..]);
            root.gather_varcount_into_root(&bytes[..], &mut partition);
        }
        displs.iter().zip(&lens).map(|(&d, &l)| all[d as usize..(d + l) as usize].to_vec()).collect()
    }
}

/// The domains of `whole` for `world`'s ranks (by cost-weighted recursive
/// coordinate bisection) and this rank's simulation of its own.
pub fn domain(whole: &solver::Model, params: solver::RunParams, threads: Option<usize>) -> anyhow::Result<Simulation> {
    let w = world().ok_or_else(|| anyhow::anyhow!("MPI is not started"))?;
    let weights = vec![1.0; whole.mesh.elements.len()];
    let partition = solver::partition::rcb(&solver::partition::centroids(&whole.mesh), &weights, w.size)?;
    Ok(Simulation::distributed(whole, params, threads, &partition, Box::new(MpiComm::new()?))?)
}

/// Rank 0 of a distributed run: its own domain, and the whole model the
/// domains are gathered into at every frame, which the outputs read.
pub struct Root {
    /// This rank's domain.
    pub local: Simulation,
    /// The whole model, as of the last gather.
    pub whole: Simulation,
}

impl Root {
    /// Gathers the initial state (every rank calls [`follow`] or this together).
    pub fn new(mut local: Simulation, mut whole: Simulation) -> Result<Self, SolverError> {
        local.gather(Some(&mut whole))?;
        Ok(Root { local, whole })
    }
}

impl crate::commands::run::Stepper for Root {
    fn whole(&self) -> &Simulation {
        &self.whole
    }

    fn advance_to(&mut self, time: f64, each_step: &mut (dyn FnMut(f64, u64) + Send)) -> Result<(), SolverError> {
        let r = self.local.advance_to(time, |s| each_step(s.state.time, s.state.step));
        self.local.gather(Some(&mut self.whole))?;
        r
    }

    fn interrupted(&mut self) -> bool {
        self.local.any_domain(crate::headless::interrupt::requested())
    }
}

/// Every rank but 0: steps its domain to the same frames as rank 0's
/// `drive` and takes part in its gathers, until the end, an error or Ctrl-C.
pub fn follow(mut local: Simulation, interval: f64) -> anyhow::Result<()> {
    local.gather(None)?;
    let end = local.params.end_time;
    let mut next = solver::next_frame_time(local.state.time, interval);
    while local.state.time < end {
        if local.any_domain(crate::headless::interrupt::requested()) {
            break;
        }
        let r = local.advance_to(next.min(end), |_| {});
        local.gather(None)?;
        if r.is_err() {
            // Rank 0 reports it, with the outputs.
            break;
        }
        next = solver::next_frame_time(local.state.time, interval);
    }
    Ok(())
}

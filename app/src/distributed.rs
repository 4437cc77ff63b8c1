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

/// Prints `message` as this rank's error and stops every rank (MPI_Abort):
/// the others may be waiting for this one in a collective, which a plain
/// exit would leave hanging.
pub fn abort(w: World, message: &str) -> ! {
    if w.rank == 0 {
        eprintln!("error: {message}");
    } else {
        eprintln!("error (rank {}): {message}", w.rank);
    }
    comm().abort(1)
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
        receive_pieces(&lens, |partition| root.gather_varcount_into_root(&bytes[..], partition))
    }

    fn all_gather(&mut self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        let w = comm();
        let len = bytes.len() as Count;
        let mut lens = vec![0 as Count; self.world.size];
        w.all_gather_into(&len, &mut lens[..]);
        receive_pieces(&lens, |partition| w.all_gather_varcount_into(&bytes[..], partition))
    }
}

/// Pieces of `lens` bytes each, one per rank, that `receive` puts end to end
/// into the buffer it is given, cut apart.
fn receive_pieces(
    lens: &[Count],
    receive: impl FnOnce(&mut PartitionMut<'_, [u8], &[Count], &[Count]>),
) -> Vec<Vec<u8>> {
    let displs: Vec<Count> = lens.iter().scan(0, |at, &l| Some(std::mem::replace(at, *at + l))).collect();
    let mut all = vec![0u8; lens.iter().map(|&l| l as usize).sum()];
    receive(&mut PartitionMut::new(&mut all[..], lens, &displs[..]));
    displs.iter().zip(lens).map(|(&d, &l)| all[d as usize..(d + l) as usize].to_vec()).collect()
}

/// The domains of `whole` for `world`'s ranks (by cost-weighted recursive
/// coordinate bisection) and this rank's simulation of its own, re-balanced
/// past `rebalance` (`--rebalance`).
pub fn domain(
    whole: &solver::Model,
    params: solver::RunParams,
    threads: Option<usize>,
    rebalance: f64,
) -> anyhow::Result<Simulation> {
    let w = world().ok_or_else(|| anyhow::anyhow!("MPI is not started"))?;
    let weights = vec![1.0; whole.mesh.elements.len()];
    let partition = solver::partition::rcb(&solver::partition::centroids(&whole.mesh), &weights, w.size)?;
    let mut sim = Simulation::distributed(whole, params, threads, &partition, Box::new(MpiComm::new()?))?;
    sim.set_rebalance(rebalance);
    Ok(sim)
}

/// Rank 0 of a distributed run: its own domain, and the whole model the
/// domains are gathered into at every frame, which the outputs read.
pub struct RootRank {
    /// This rank's domain.
    pub local: Simulation,
    /// The whole model, as of the last gather.
    pub whole: Simulation,
}

impl RootRank {
    /// Gathers the initial state (every rank calls [`follow`] or this together).
    pub fn new(mut local: Simulation, mut whole: Simulation) -> Result<Self, SolverError> {
        local.gather(Some(&mut whole))?;
        Ok(RootRank { local, whole })
    }
}

impl crate::commands::run::Stepper for RootRank {
    fn whole(&self) -> &Simulation {
        &self.whole
    }

    fn time(&self) -> f64 {
        self.local.state.time
    }

    fn advance_to(&mut self, time: f64, each_step: &mut (dyn FnMut(f64, u64) + Send)) -> Result<(), SolverError> {
        self.local.advance_to(time, |s| each_step(s.state.time, s.state.step))
    }

    fn history_row(&mut self) -> Vec<f64> {
        self.local.history_row()
    }

    fn sync(&mut self) -> Result<(), SolverError> {
        self.local.gather(Some(&mut self.whole))
    }

    fn interrupted(&mut self) -> bool {
        self.local.any_domain(crate::headless::interrupt::requested())
    }

    fn finished(&mut self) {
        idle_barrier();
    }

    fn piece(&self) -> Option<&Simulation> {
        Some(&self.local)
    }
}

/// A run over the ranks from `local` (this rank's domain, fresh or restored):
/// rank 0 builds the whole simulation of `whole` and drives the outputs,
/// the others follow.
pub(crate) fn drive_ranks(
    local: Simulation,
    whole: solver::Model,
    params: solver::RunParams,
    loaded: &solver::scenario::LoadedScenario,
    leg: &crate::commands::run::Leg,
    world: World,
) -> anyhow::Result<crate::commands::run::RunReport> {
    // Every rank answers Ctrl-C (mpirun passes it on as SIGTERM) by stopping
    // at the same step as the others.
    crate::headless::interrupt::install();
    if world.rank != 0 {
        drop(whole);
        follow(local, loaded, leg)?;
        return Ok(crate::commands::run::RunReport {
            out: leg.out.clone(),
            steps: 0,
            frames: 0,
            wall_secs: 0.0,
            header: Vec::new(),
            history: Vec::new(),
            first_crack: None,
        });
    }
    let whole = Simulation::from_model(whole, params, leg.threads)?;
    let mut root = RootRank::new(local, whole)?;
    crate::commands::run::drive(&mut root, loaded, leg)
}

/// Every rank but 0: steps its domain to the same frames as rank 0's
/// `drive` and takes part in its collectives (a history row at every frame,
/// a gather where a VTK frame is due or a recording is made, and at the
/// end), until the end, an error or Ctrl-C; writes its VTK pieces and its
/// checkpoints where rank 0 writes theirs.
fn follow(
    mut local: Simulation,
    loaded: &solver::scenario::LoadedScenario,
    leg: &crate::commands::run::Leg,
) -> anyhow::Result<()> {
    use anyhow::Context;
    let out = &leg.out;
    let interval = loaded.scenario.frame_interval();
    let recording = leg.rerun.any();
    let mut checkpoints = crate::commands::run::Checkpoints::new(out, leg.checkpoints, local.state.time);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let mut vtk = crate::outputs::vtk_frames::VtkFrames::new(out, leg.vtk_every);
    local.gather(None)?;
    local.history_row();
    vtk.frame(None, Some(&local))?;
    let end = local.params.end_time;
    let mut next = solver::next_frame_time(local.state.time, interval);
    while local.state.time < end {
        if local.any_domain(crate::headless::interrupt::requested()) {
            if let Some(c) = checkpoints.as_mut() {
                c.write(&local, loaded, true)?;
            }
            break;
        }
        if local.advance_to(next.min(end), |_| {}).is_err() {
            // Every rank stops at the same step; rank 0 reports it, with the outputs.
            break;
        }
        local.history_row();
        if vtk.due() || recording {
            local.gather(None)?;
        }
        vtk.frame(None, Some(&local))?;
        next = solver::next_frame_time(local.state.time, interval);
        let now = local.state.time;
        if let Some(c) = checkpoints.as_mut().filter(|c| now >= c.next && now < end) {
            c.write(&local, loaded, true)?;
        }
    }
    local.gather(None)?;
    vtk.finish(None, Some(&local))?;
    // Rank 0's `drive` waits here too once its outputs are written: an error
    // it then stops every rank for comes after this rank's pieces are whole.
    idle_barrier();
    Ok(())
}

/// A barrier that sleeps while it waits: MPI's own spins, and a spinning rank
/// would take the core a one-rank measurement runs beside (on this 2-core
/// machine it made the one-rank step 1.7 times slower).
fn idle_barrier() {
    let mut request = comm().immediate_barrier();
    loop {
        match request.test() {
            Ok(_) => break,
            Err(r) => {
                request = r;
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        }
    }
}

/// The largest of each rank's `x`.
fn max_over_ranks(x: f64) -> f64 {
    let mut out = x;
    comm().all_reduce_into(&x, &mut out, SystemOperation::max());
    out
}

/// Times `steps` steps `repeat` times (after one to warm up), each repetition
/// started together on every rank and as long as its slowest rank; the
/// fastest counts (s).
fn time_steps(sim: &mut Simulation, steps: u64, repeat: u32, together: bool) -> anyhow::Result<f64> {
    sim.step()?;
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        if together {
            comm().barrier();
        }
        let start = std::time::Instant::now();
        for _ in 0..steps {
            sim.step()?;
        }
        let secs = start.elapsed().as_secs_f64();
        best = best.min(if together { max_over_ranks(secs) } else { secs });
    }
    Ok(best)
}

/// `spgcrack bench` (hexahedra) under mpirun: the block on rank 0 alone (the
/// other ranks wait), then split over all ranks; the element-cycles per
/// second of both, the parallel efficiency, the halo and one exchange's cost.
pub fn bench(elements: u64, steps: u64, repeat: u32, threads: usize, json: bool) -> anyhow::Result<()> {
    use crate::commands::bench::{block_scenario, set_plastic_flow};
    let w = world().ok_or_else(|| anyhow::anyhow!("MPI is not started"))?;
    let (loaded, rate) = block_scenario(elements, None)?;
    let one = if w.rank == 0 {
        let mut sim = Simulation::new(&loaded, Some(threads))?;
        set_plastic_flow(&mut sim, rate);
        time_steps(&mut sim, steps, repeat, false)?
    } else {
        0.0
    };
    idle_barrier();
    let whole = solver::Model::new(&loaded)?;
    let ne = whole.mesh.elements.len();
    // No patches, so nothing to re-balance.
    let mut local = domain(&whole, solver::RunParams::new(&loaded.scenario), Some(threads), 0.0)?;
    drop(whole);
    set_plastic_flow(&mut local, rate);
    let many = time_steps(&mut local, steps, repeat, true)?;
    // One exchange alone, the slowest rank's, averaged over many.
    let rounds = 200;
    comm().barrier();
    let start = std::time::Instant::now();
    for _ in 0..rounds {
        local.exchange_halo();
    }
    let exchange = max_over_ranks(start.elapsed().as_secs_f64() / rounds as f64);
    let plan = local.domain_plan().ok_or_else(|| anyhow::anyhow!("no domain"))?;
    let sent: usize = plan.send_slots.iter().map(Vec::len).sum();
    let (halo, slots, own) = (
        max_over_ranks(plan.halo_nodes.len() as f64),
        max_over_ranks(sent as f64),
        max_over_ranks(plan.elements.len() as f64),
    );
    if w.rank != 0 {
        return Ok(());
    }
    let (rate1, rate_n) = (ne as f64 * steps as f64 / one, ne as f64 * steps as f64 / many);
    let efficiency = rate_n / rate1 / w.size as f64;
    let step_secs = many / steps as f64;
    if json {
        let v = serde_json::json!({
            "kernel": "hex8 B-bar J2, 8 Gauss points, full explicit step",
            "elements": ne,
            "ranks": w.size,
            "threads_per_rank": threads,
            "steps": steps,
            "repeat": repeat,
            "one_rank": { "element_cycles_per_s": rate1 },
            "all_ranks": { "element_cycles_per_s": rate_n, "step_s": step_secs },
            "parallel_efficiency": efficiency,
            "largest_domain_elements": own,
            "largest_halo_nodes": halo,
            "largest_slots_sent_per_step": slots,
            "halo_exchange_s": exchange,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("hex8 B-bar J2 step, {ne} elements over {} MPI ranks x {threads} threads, {steps} steps", w.size);
        println!("  1 rank  : {:8.3} M element-cycles/s", rate1 / 1e6);
        println!(
            "  {} ranks : {:8.3} M element-cycles/s  (speed-up {:.2}x, parallel efficiency {:.1} %)",
            w.size,
            rate_n / 1e6,
            rate_n / rate1,
            100.0 * efficiency
        );
        println!(
            "  halo: at most {halo:.0} nodes and {slots:.0} force slots ({:.1} kB) sent per step by a rank of {own:.0} elements; one exchange {:.1} us, {:.2} % of a step",
            slots * 24.0 / 1e3,
            exchange * 1e6,
            100.0 * exchange / step_secs
        );
    }
    Ok(())
}

//! The distributed step (issue 20): one domain per thread here, per MPI rank
//! in a real run (`tests/tests/mpi.rs`). Gathered, the domains' states are the
//! one-domain run's bit for bit, for any number of domains and any split,
//! including one that makes every node a halo node, with SPG enrichment and
//! cracks crossing the domains.

use solver::domain::threads::ThreadComm;
use solver::partition::{Partition, centroids, rcb};
use solver::scenario::LoadedScenario;
use solver::{Model, RunParams, Simulation, history_values};

/// The jointed bars without enrichment (the distributed step has none yet),
/// to 3 ms (210 steps): the loading wave has crossed the joint and every
/// domain, and the bars yield.
fn bars() -> LoadedScenario {
    let sets = ["enrichment.enabled=false".to_string(), "time.end_time=3e-3".into()];
    solver::scenario::load("jointed_bars", &sets).expect("built-in")
}

/// Bits of the history row and the state digest at each `every`-th step and
/// at the end.
type Trace = Vec<(Vec<u64>, u64)>;

fn record(sim: &Simulation) -> (Vec<u64>, u64) {
    (history_values(sim).iter().map(|v| v.to_bits()).collect(), sim.state_digest())
}

fn one_domain(loaded: &LoadedScenario, every: u64) -> Trace {
    one_domain_run(loaded, every).0
}

/// [`one_domain`]'s trace and the simulation at its end.
fn one_domain_run(loaded: &LoadedScenario, every: u64) -> (Trace, Simulation) {
    let mut sim = Simulation::new(loaded, Some(1)).expect("builds");
    let mut trace = vec![record(&sim)];
    while sim.state.time < sim.params.end_time {
        sim.step().expect("steps");
        if sim.state.step.is_multiple_of(every) || sim.state.time >= sim.params.end_time {
            trace.push(record(&sim));
        }
    }
    (trace, sim)
}

/// Runs `partition`'s domains on threads, gathering into domain 0's whole
/// model where [`one_domain`] records.
fn domains(loaded: &LoadedScenario, partition: &Partition, every: u64) -> Trace {
    domains_rebalanced(loaded, partition, every, 0.0).0
}

/// [`domains`] re-partitioned whenever a domain's cost passes `above` times
/// the mean; with the re-partitions made.
fn domains_rebalanced(loaded: &LoadedScenario, partition: &Partition, every: u64, above: f64) -> (Trace, usize) {
    let whole = Model::new(loaded).expect("model");
    let params = RunParams::new(&loaded.scenario);
    let comms = ThreadComm::group(partition.parts);
    std::thread::scope(|scope| {
        let handles: Vec<_> = comms
            .into_iter()
            .map(|comm| {
                let (whole, params) = (&whole, params.clone());
                scope.spawn(move || {
                    let rank = solver::domain::Comm::rank(&comm);
                    let mut local = Simulation::distributed(whole, params.clone(), Some(1), partition, Box::new(comm))
                        .expect("domain");
                    local.set_rebalance(above);
                    let mut mirror = (rank == 0).then(|| {
                        Simulation::from_model(Model::new(loaded).expect("model"), params, Some(1)).expect("whole")
                    });
                    let mut trace = Vec::new();
                    // The history row from reductions alone is the gathered
                    // whole's, bit for bit.
                    let sample = |local: &mut Simulation, mirror: &mut Option<Simulation>, trace: &mut Trace| {
                        let row = local.history_row();
                        local.gather(mirror.as_mut()).expect("gather");
                        if let Some(m) = mirror.as_ref() {
                            let (gathered, digest) = record(m);
                            let reduced: Vec<u64> = row.iter().map(|v| v.to_bits()).collect();
                            assert_eq!(reduced, gathered, "history_row differs from the gathered row");
                            trace.push((gathered, digest));
                        }
                    };
                    sample(&mut local, &mut mirror, &mut trace);
                    while local.state.time < local.params.end_time {
                        local.step().expect("steps");
                        if local.state.step.is_multiple_of(every) || local.state.time >= local.params.end_time {
                            sample(&mut local, &mut mirror, &mut trace);
                        }
                    }
                    (trace, local.rebalances())
                })
            })
            .collect();
        let mut runs: Vec<(Trace, usize)> = handles.into_iter().map(|h| h.join().expect("domain thread")).collect();
        assert!(runs[1..].iter().all(|r| r.0.is_empty()), "only domain 0 gathers");
        assert!(runs.iter().all(|r| r.1 == runs[0].1), "every domain re-partitioned as often");
        runs.swap_remove(0)
    })
}

fn assert_same(reference: &Trace, trace: &Trace, what: &str) {
    assert_eq!(reference.len(), trace.len(), "{what}: rows");
    for (k, (a, b)) in reference.iter().zip(trace).enumerate() {
        assert_eq!(a.0, b.0, "{what}: history row {k} differs from the one-domain run");
        assert_eq!(a.1, b.1, "{what}: state digest at row {k} differs from the one-domain run");
    }
}

#[test]
fn any_number_of_domains_gives_the_one_domain_bits() {
    let loaded = bars();
    let reference = one_domain(&loaded, 10);
    // The run did something: a wave crossed the bars, the reaction is large.
    let last = &reference.last().expect("rows").0;
    let reaction = f64::from_bits(last[3]).abs() + f64::from_bits(last[4]).abs() + f64::from_bits(last[5]).abs();
    assert!(reaction > 1e3, "reaction {reaction} N");
    let whole = Model::new(&loaded).expect("model");
    let ne = whole.mesh.elements.len();
    let weights = vec![1.0; ne];
    for parts in [2, 3] {
        let p = rcb(&centroids(&whole.mesh), &weights, parts).expect("partition");
        let d = p.domains(&whole.mesh, &weights);
        assert!(d.iter().all(|d| d.shared_nodes > 0), "{parts} domains: each shares nodes");
        assert_same(&reference, &domains(&loaded, &p, 10), &format!("{parts} domains by RCB"));
    }
    // Elements dealt round-robin: every node is a halo node of up to 8 domains.
    let striped = Partition { part: (0..ne).map(|e| (e % 3) as u32).collect(), parts: 3 };
    let d = striped.domains(&whole.mesh, &weights);
    assert!(d[0].shared_nodes * 10 > d[0].nodes * 9, "striped: {} of {} nodes shared", d[0].shared_nodes, d[0].nodes);
    assert_same(&reference, &domains(&loaded, &striped, 10), "3 striped domains");
}

#[test]
fn energy_sums_do_not_depend_on_the_order_of_the_elements() {
    // The energies are exact sums, so the balance of the one-domain run is the
    // distributed one's; check it is a real balance too (KE + IE = W to 1 %).
    let loaded = bars();
    let mut sim = Simulation::new(&loaded, Some(2)).expect("builds");
    sim.advance_to(sim.params.end_time, |_| {}).expect("runs");
    let e = sim.state.energy;
    assert!(e.external > 0.0, "work {}", e.external);
    assert!(e.balance_error().abs() < 1e-2, "balance {:e}", e.balance_error());
}

/// The jointed bars with SPG enrichment (subcycled, as by default) and no
/// cracks, to 3 ms: with the threshold at 4e-4 the first elements at the joint
/// are enriched early, and more in later checks.
fn enriched_bars() -> LoadedScenario {
    let sets = ["crack.enabled=false", "enrichment.adapt_threshold=4e-4", "time.end_time=3e-3"];
    solver::scenario::load("jointed_bars", &sets.map(String::from)).expect("built-in")
}

#[test]
fn enrichment_over_domains_gives_the_one_domain_bits() {
    let loaded = enriched_bars();
    let (reference, sim) = one_domain_run(&loaded, 10);
    let header = solver::history_header(&sim);
    // Subcycled: the patches took several substeps per step.
    assert!(sim.state.substeps > 2 * sim.state.step, "{} substeps in {} steps", sim.state.substeps, sim.state.step);
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let at = |row: &Vec<u64>, name: &str| f64::from_bits(row[col(name)]);
    let last = &reference.last().expect("rows").0;
    // Enrichment went on over several checks, so patches came at different times.
    let enriched: Vec<f64> = reference.iter().map(|r| at(&r.0, "enriched_elements")).collect();
    let counts: std::collections::BTreeSet<u64> = enriched.iter().map(|&c| c as u64).collect();
    assert!(at(last, "enriched_elements") >= 4.0, "enriched {}", at(last, "enriched_elements"));
    assert!(counts.len() >= 3, "patch counts seen {counts:?}");
    let rebalances = every_split_is_the_reference(&loaded, &reference, 10, 2, "enriched");
    assert!(rebalances >= 2, "{rebalances} re-partitions");
}

/// Asserts that `loaded` run over RCB into 2 and 3 domains, a round-robin
/// split into 3, and RCB into `rebalanced` domains re-partitioned as the
/// work moves (the most loaded domain over 1.1 times the mean: elements,
/// nodes, patches and particles move between domains) gives `reference`'s
/// rows every `every` steps; returns the re-partitions of the last.
fn every_split_is_the_reference(
    loaded: &LoadedScenario,
    reference: &Trace,
    every: u64,
    rebalanced: usize,
    what: &str,
) -> usize {
    let whole = Model::new(loaded).expect("model");
    let ne = whole.mesh.elements.len();
    let weights = vec![1.0; ne];
    for parts in [2, 3] {
        let p = rcb(&centroids(&whole.mesh), &weights, parts).expect("partition");
        assert_same(reference, &domains(loaded, &p, every), &format!("{what}, {parts} domains by RCB"));
    }
    let striped = Partition { part: (0..ne).map(|e| (e % 3) as u32).collect(), parts: 3 };
    assert_same(reference, &domains(loaded, &striped, every), &format!("{what}, 3 striped domains"));
    let p = rcb(&centroids(&whole.mesh), &weights, rebalanced).expect("partition");
    let (trace, rebalances) = domains_rebalanced(loaded, &p, every, 1.1);
    assert_same(reference, &trace, &format!("{what}, {rebalanced} domains re-balanced"));
    rebalances
}

#[test]
fn cracks_over_domains_grow_as_in_one() {
    // The notched plate as specified (enriched, subcycled, cracks at both
    // notches from about 42 ms) to 70 ms.
    let loaded = solver::scenario::load("notched_plate", &["time.end_time=0.07".to_string()]).expect("built-in");
    let (reference, sim) = one_domain_run(&loaded, 20);
    let header = solver::history_header(&sim);
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let last = &reference.last().expect("rows").0;
    let at = |name: &str| f64::from_bits(last[col(name)]);
    assert!(at("cracks") >= 2.0, "cracks {}", at("cracks"));
    assert!(at("crack_triangles") >= 20.0, "crack triangles {}", at("crack_triangles"));
    // Dealt round-robin, the elements along a row alternate between domains:
    // a crack crosses a domain boundary at almost every element it cuts, and
    // the elements it cuts lie in all three domains.
    let domains_cut: std::collections::BTreeSet<u32> =
        sim.state.cracks.iter().flat_map(|c| c.elements.iter().map(|&e| e % 3)).collect();
    assert_eq!(domains_cut.len(), 3, "the cracks cut elements of every domain");
    let rebalances = every_split_is_the_reference(&loaded, &reference, 20, 3, "cracks");
    assert!(rebalances >= 1, "{rebalances} re-partitions");
}

#[test]
fn a_partition_of_another_mesh_is_refused_with_a_clear_error() {
    let wrong = Partition { part: vec![0, 1], parts: 2 };
    let loaded = bars();
    let whole = Model::new(&loaded).expect("model");
    let comm = ThreadComm::group(2).swap_remove(0);
    let err = Simulation::distributed(&whole, RunParams::new(&loaded.scenario), Some(1), &wrong, Box::new(comm))
        .err()
        .expect("refused");
    assert!(err.to_string().contains("2 elements in 2 domains"), "{err}");
}

#[test]
fn fewer_elements_than_domains_is_a_clear_error() {
    let loaded = solver::scenario::load("tension_bar", &[]).expect("built-in");
    let whole = Model::new(&loaded).expect("model");
    let ne = whole.mesh.elements.len();
    let err = rcb(&centroids(&whole.mesh), &vec![1.0; ne], ne + 1).expect_err("too many parts");
    assert!(err.to_string().contains(&format!("use at most {ne} ranks")), "{err}");
}

//! Domain decomposition (issue 20, its first piece): recursive coordinate
//! bisection of a real mesh, weighted by what its elements cost per step, and
//! the halo each domain would exchange.

use solver::partition::{PartitionError, centroids, rcb};
use solver::{PARTICLE_COST, Simulation};
use tests::simulation;

/// The notched plate run to `time` (s).
fn plate(time: f64) -> Simulation {
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let mut sim = simulation(&loaded, Some(2));
    sim.advance_to(time, |_| {}).expect("run");
    sim
}

#[test]
fn the_plate_splits_across_its_height_with_one_node_plane_between() {
    let sim = plate(0.0);
    let mesh = &sim.model.mesh;
    let costs = sim.element_costs();
    assert!(costs.iter().all(|&c| c == 1.0), "before enrichment every element is one hexahedron step");
    let two = rcb(&centroids(mesh), &costs, 2).expect("split");
    let domains = two.domains(mesh, &costs);
    // 23 x 34 x 2 hexahedra, 200 m high: 17 rows each, and they share the
    // plane y = 100 m, 24 x 3 nodes (the notches lie on rows 16 and 18).
    assert_eq!(domains.iter().map(|d| d.elements).collect::<Vec<_>>(), vec![782, 782]);
    for (i, d) in domains.iter().enumerate() {
        assert_eq!(d.shared_nodes, 72, "domain {i}: {d:?}");
        assert_eq!(d.neighbours, 1, "domain {i}");
    }
    let centre = centroids(mesh);
    for (e, c) in centre.iter().enumerate() {
        assert_eq!(two.part[e], u32::from(c[1] > 100.0), "element {} at {c:?}", e + 1);
    }
    // Four domains: every node is counted once per domain that touches it.
    let four = rcb(&centre, &costs, 4).expect("split");
    let d4 = four.domains(mesh, &costs);
    let touched: usize = d4.iter().map(|d| d.nodes).sum();
    let shared: usize = d4.iter().map(|d| d.shared_nodes).sum();
    assert!(d4.iter().all(|d| d.elements == 391), "{d4:?}");
    assert!(touched > mesh.nodes.len() && touched - mesh.nodes.len() < shared, "{touched} {shared}");
}

#[test]
fn enriched_elements_weigh_their_particles_and_substeps_and_the_domains_balance() {
    // The plate at 29 ms: patches at both notch tips, subcycled.
    let sim = plate(0.029);
    assert!(sim.enriched_elements() >= 4, "{} patches", sim.enriched_elements());
    let costs = sim.element_costs();
    let substeps = costs.iter().copied().filter(|&c| c > 1.0).fold(f64::INFINITY, f64::min);
    let heavy = costs.iter().copied().fold(0.0, f64::max);
    // A patch of 4^3 particles, each PARTICLE_COST of a hexahedron, at every substep;
    // the hexahedra at the patches at every substep too.
    assert_eq!(heavy, 64.0 * PARTICLE_COST * substeps, "patch weight");
    assert!(substeps.log2().fract() == 0.0 && substeps >= 2.0, "interface weight {substeps}");
    for parts in [2, 3] {
        let split = rcb(&centroids(&sim.model.mesh), &costs, parts).expect("split");
        let d = split.domains(&sim.model.mesh, &costs);
        let total: f64 = costs.iter().sum();
        // Each cut falls within one element's weight of its share, so each
        // domain is within a few of the heaviest elements of the mean.
        for (i, di) in d.iter().enumerate() {
            let off = (di.weight - total / parts as f64).abs();
            assert!(
                off <= 2.0 * heavy,
                "{parts} domains: domain {i} weighs {} against {}",
                di.weight,
                total / parts as f64
            );
        }
        // Unweighted (every element one), the same cut leaves the domains
        // farther apart in what they cost.
        let flat = rcb(&centroids(&sim.model.mesh), &vec![1.0; costs.len()], parts).expect("split");
        let spread =
            |w: &[f64]| w.iter().copied().fold(0.0, f64::max) - w.iter().copied().fold(f64::INFINITY, f64::min);
        let weighted: Vec<f64> = d.iter().map(|x| x.weight).collect();
        let unweighted: Vec<f64> = flat.domains(&sim.model.mesh, &costs).iter().map(|x| x.weight).collect();
        assert!(
            spread(&weighted) <= spread(&unweighted),
            "{parts} domains: weighted {weighted:?}, unweighted {unweighted:?}"
        );
        let counts: Vec<usize> = d.iter().map(|x| x.elements).collect();
        eprintln!(
            "plate at 29 ms, {parts} domains: elements {counts:?}, weights {:?}, shared nodes {:?}",
            d.iter().map(|x| x.weight.round()).collect::<Vec<_>>(),
            d.iter().map(|x| x.shared_nodes).collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_mesh_with_fewer_elements_than_ranks_is_refused() {
    let loaded = tests::block_scenario([1.0; 3], [2, 1, 1], &tests::material_toml(0.3, 0.0), "", 1.0);
    let sim = simulation(&loaded, Some(1));
    let e = rcb(&centroids(&sim.model.mesh), &sim.element_costs(), 3).expect_err("2 elements, 3 ranks");
    assert_eq!(e, PartitionError::TooFewElements { elements: 2, parts: 3 });
    assert_eq!(
        e.to_string(),
        "the mesh has 2 elements, fewer than the 3 domains asked for (one per MPI rank): use at most 2 ranks"
    );
}

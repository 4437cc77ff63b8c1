//! Scenario files: the built-ins load and match BENCHMARKS.md, and each bad value
//! in a table gets an error that names the parameter and its allowed range.

use solver::scenario::{MeshSpec, load};

#[test]
fn built_in_benchmarks_match_the_benchmark_definitions() {
    let plate = load("notched_plate", &[]).expect("plate");
    let s = &plate.scenario;
    assert_eq!(s.material.youngs_modulus, 190e9);
    assert_eq!(s.material.yield_stress, 250e6);
    assert_eq!(s.time.end_time, 0.07);
    assert_eq!((s.enrichment.adapt_threshold, s.crack.threshold, s.enrichment.particles_per_axis), (0.0035, 0.004, 4));
    let sim = tests::simulation(&plate, Some(1));
    assert_eq!(sim.model.mesh.elements.len(), 1564);
    assert_eq!(sim.model.reaction_sets, vec!["bottom".to_string(), "top".to_string()]);

    for (k, n) in [(4, 1920), (5, 3750), (6, 6480)] {
        let bars = load("jointed_bars", &[format!("mesh.k={k}")]).expect("bars");
        assert!(matches!(bars.scenario.mesh.spec, MeshSpec::JointedBars(ref p) if p.k == k));
        assert_eq!(bars.scenario.material.hardening_modulus, 200e6);
        let sim = tests::simulation(&bars, Some(1));
        assert_eq!(sim.model.mesh.elements.len(), n);
    }
    assert!(load("tension_bar", &[]).is_ok());
}

#[test]
fn each_bad_value_gets_an_error_naming_the_parameter_and_range() {
    let cases: &[(&str, &str)] = &[
        ("material.youngs_modulus=0", "material.youngs_modulus = 0 is out of range: must be > 0"),
        ("material.poisson_ratio=0.5", "material.poisson_ratio = 0.5 is out of range: must be in [0, 0.5)"),
        ("material.poisson_ratio=-0.1", "material.poisson_ratio = -0.1"),
        ("material.density=-1", "material.density = -1 is out of range: must be > 0"),
        ("material.yield_stress=0", "material.yield_stress = 0 is out of range"),
        ("material.hardening_modulus=-5", "material.hardening_modulus = -5 is out of range: must be >= 0"),
        ("time.end_time=0", "time.end_time = 0 is out of range: must be > 0"),
        ("time.cfl=1.5", "time.cfl = 1.5 is out of range: must be in [0.001, 1]"),
        ("output.max_frames=0", "output.max_frames = 0 is out of range: must be >= 1"),
        (
            "enrichment.adapt_threshold=0.005",
            "enrichment.adapt_threshold = 0.005 is out of range: must be <= crack.threshold (0.004)",
        ),
        ("crack.threshold=-1", "crack.threshold = -1 is out of range: must be > 0"),
        ("enrichment.particles_per_axis=5", "enrichment.particles_per_axis = 5 is out of range: must be 2, 3 or 4"),
        ("material.yeild_stress=1", "unknown field `yeild_stress`"),
        ("mesh.notch_depth_cells=20", "mesh.notch_depth_cells = 20"),
        ("boundary.0.ramp_time=-1", "boundary.0.ramp_time = -1 is out of range: must be >= 0"),
        ("material.youngs_modulus=\"stiff\"", "invalid type"),
    ];
    for (set, words) in cases {
        let err = load("notched_plate", &[set.to_string()]).expect_err(set);
        let msg = err.to_string();
        assert!(msg.contains(words), "--set {set}: expected '{words}' in: {msg}");
        assert!(msg.starts_with("built-in notched_plate"), "the origin is named: {msg}");
    }
    // A set that the mesh does not have is caught when the model is built.
    let loaded = load("notched_plate", &["boundary.0.set=middle".into()]).expect("parses");
    let err = solver::Simulation::new(&loaded, Some(1)).err().expect("no such set");
    assert!(
        err.to_string().contains("boundary.0.set = \"middle\": no such node set (the mesh has: all, bottom, top)"),
        "{err}"
    );
}

#[test]
fn a_parse_error_in_a_file_names_the_file_and_line() {
    let dir = tests::temp_dir("scenario-parse");
    let path = dir.join("broken.toml");
    std::fs::write(&path, "name = \"x\"\nunits = \"SI\"\n[material\nyoungs_modulus = 1\n").expect("write");
    let err = load(path.to_str().expect("utf8"), &[]).expect_err("broken");
    let msg = err.to_string();
    assert!(msg.contains("broken.toml") && msg.contains("line 3"), "{msg}");
    let err = load("no_such_scenario", &[]).expect_err("missing");
    assert!(err.to_string().contains("built-ins: notched_plate, jointed_bars, tension_bar"), "{err}");
}

//! The `spgcrack` command line, end to end (in-process): a headless run writes a
//! complete, consistent output folder; bad input fails with a clear message and
//! leaves no half-written files.

use clap::Parser;
use spgcrack::cli::Cli;
use tests::{cli, read_csv, temp_dir};

#[test]
fn headless_run_writes_history_summary_and_vtk() {
    let out = temp_dir("cli-run");
    let out_s = out.to_str().expect("utf8");
    cli(&["run", "tension_bar", "--end-time", "2e-3", "--out", out_s, "--vtk-every", "5", "--threads", "2", "--quiet"])
        .expect("run succeeds");
    let (header, rows) = read_csv(&out.join("history.csv"));
    assert_eq!(&header[..3], ["time", "step", "dt"]);
    assert!(header.contains(&"reaction_xmax_x".to_string()) && header.contains(&"crack_triangles".to_string()));
    // One row at t = 0 and one per 1e-4 s frame.
    assert_eq!(rows.len(), 21);
    let last = rows.last().expect("rows");
    assert!((last[0] - 2e-3).abs() < 1e-12, "ends at the requested time: {}", last[0]);
    let col = |name: &str| header.iter().position(|h| h == name).expect("column");
    // The pulled end carries a tensile load; energies balance.
    assert!(last[col("reaction_xmax_x")] > 0.0);
    let (k, i, w) = (last[col("kinetic_energy")], last[col("internal_energy")], last[col("external_work")]);
    assert!(((k + i - w) / w).abs() < 0.01, "energy balance {k} + {i} vs {w}");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["mesh"]["elements"], 80);
    assert_eq!(summary["run"]["steps"].as_f64(), Some(last[col("step")]));
    assert_eq!(summary["scenario"]["parameters"]["material"]["yield_stress"], 250e6);

    let pvd = std::fs::read_to_string(out.join("run.pvd")).expect("pvd");
    let files: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap_or("")).collect();
    assert_eq!(files.len(), 15, "frames 0, 5, 10, 15, 20: mesh, particles and cracks: {files:?}");
    for f in files.iter().filter(|f| f.starts_with("frame_")) {
        let vtu = std::fs::read_to_string(out.join(f)).expect("vtu");
        assert!(vtu.contains("NumberOfPoints=\"189\" NumberOfCells=\"80\""));
        // Every field of the views, under the name `shot --field` takes.
        for field in solver::Field::ALL {
            assert!(vtu.contains(&format!("Name=\"{}\"", field.name())), "{f} has {}", field.name());
        }
    }
    // The particles carry the particle fields (none here, but the arrays are named).
    for f in files.iter().filter(|f| f.starts_with("particles_")) {
        let vtu = std::fs::read_to_string(out.join(f)).expect("vtu");
        for name in ["plastic_strain", "von_mises", "pressure", "max_principal", "damage", "group"] {
            assert!(vtu.contains(&format!("Name=\"{name}\"")), "{f} has {name}");
        }
    }
    for f in ["cracks_reference.obj", "cracks_deformed.obj", "cracks_reference.vtu", "cracks_deformed.vtu"] {
        assert!(out.join(f).is_file(), "{f} is written");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn bad_parameters_fail_with_a_message_and_write_nothing() {
    let out = temp_dir("cli-bad");
    let target = out.join("never");
    let err =
        cli(&["run", "tension_bar", "--set", "material.poisson_ratio=0.6", "--out", target.to_str().expect("utf8")])
            .expect_err("invalid");
    assert!(format!("{err:#}").contains("material.poisson_ratio = 0.6 is out of range"), "{err:#}");
    assert!(!target.exists(), "no output folder for a rejected scenario");
    let err = cli(&["run", "tension_bar", "--threads", "0"]).expect_err("zero threads");
    assert!(err.to_string().contains("--threads"), "{err}");
}

#[test]
fn an_inverted_element_stops_the_run_with_a_readable_error_and_keeps_the_history() {
    let out = temp_dir("cli-inverted");
    // A wildly unstable step (cfl far above 1 is refused, so use a huge velocity).
    let err = cli(&[
        "run",
        "tension_bar",
        "--set",
        "boundary.3.velocity=2e5",
        "--set",
        "boundary.3.ramp_time=0",
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
    ])
    .expect_err("inverts");
    let msg = format!("{err:#}");
    assert!(msg.contains("inverted at t ="), "{msg}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    assert!(summary["status"].as_str().expect("status").starts_with("failed: element"), "{}", summary["status"]);
    let (_, rows) = read_csv(&out.join("history.csv"));
    assert!(!rows.is_empty());
}

#[test]
fn enrichment_past_the_memory_limit_stops_the_run_and_keeps_the_outputs() {
    let out = temp_dir("cli-memory");
    let elements = 1564u64; // the plate's mesh
    let start = solver::memory::estimate(elements, 0);
    // Room for the mesh and one patch of 64 particles, not for two.
    let limit = start + 64 * solver::memory::BYTES_PER_PARTICLE + 1000;
    let err = cli(&[
        "run",
        "notched_plate",
        "--end-time",
        "0.035",
        "--max-memory",
        &limit.to_string(),
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
    ])
    .expect_err("stops at an enrichment");
    let msg = format!("{err:#}");
    assert!(msg.contains("SPG patches") && msg.contains("more than --max-memory"), "{msg}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    assert_eq!(summary["mesh"]["elements"], elements);
    assert!(
        summary["status"].as_str().expect("status").starts_with("failed: enrichment at t ="),
        "{}",
        summary["status"]
    );
    // The plate's first enrichment is at 28.0 ms (docs/VALIDATION.md): the history gets there.
    let (_, rows) = read_csv(&out.join("history.csv"));
    let last = rows.last().expect("rows")[0];
    assert!((0.027..0.035).contains(&last), "stopped at t = {last}");
    assert!(summary["enrichment"]["enriched_elements"].as_u64().expect("count") <= 1);
}

#[test]
fn bench_reports_element_cycles() {
    cli(&["bench", "--elements", "64", "--steps", "3", "--threads", "2", "--json"]).expect("bench");
    let sim = spgcrack::commands::bench::plastic_block(64, 1).expect("block");
    assert_eq!(sim.model.mesh.elements.len(), 64);
}

#[test]
fn bench_reports_a_subcycled_case_against_the_single_step() {
    // Past the first enrichment (1.6 ms) and the first cracks.
    cli(&["bench", "--subcycling", "4", "--end-time", "2e-3", "--threads", "2", "--json"]).expect("bench");
    // Two alternating pairs: the same steps and energies each time (checked
    // inside), and the fastest run of each kind kept.
    let pairs = spgcrack::commands::bench_subcycling::subcycling_pairs(4, Some(2e-3), &[], 2, 2).expect("runs");
    assert_eq!(pairs.len(), 2);
    let [one, sub] = spgcrack::commands::bench_subcycling::fastest(&pairs);
    for (i, r) in [one, sub].iter().enumerate() {
        assert_eq!(r.wall_s, pairs[0][i].wall_s.min(pairs[1][i].wall_s), "{r:?}");
    }
    assert!(!one.subcycling && sub.subcycling);
    assert_eq!(one.steps, one.substeps, "one step: every node every step");
    // The same enrichment, up to an element or two that the steps' timing decides.
    let (a, b) = (one.enriched as f64, sub.enriched as f64);
    assert!(a > 0.0 && (a - b).abs() <= 0.1 * a, "{a} and {b} enriched");
    // The patches take (about) the single run's steps as substeps; the rest far fewer.
    assert!(sub.steps * 2 < one.steps, "{} coarse steps against {}", sub.steps, one.steps);
    assert!(sub.substeps as f64 >= 0.8 * one.steps as f64, "{} substeps against {} steps", sub.substeps, one.steps);
    for r in [one, sub] {
        assert!(r.energy_balance.abs() < 0.005, "{r:?}");
    }
    // The phases are disjoint parts of the stepping: they fit in its wall time.
    for r in [one, sub] {
        let p = r.phases;
        assert!(p.patches > 0.0 && p.hexahedra > 0.0 && p.structure > 0.0, "{r:?}");
        assert!(p.kernels() + p.structure <= r.wall_s, "{r:?}");
    }
    assert_eq!(one.phases.interface, 0.0, "one step: no further substeps");
    assert!(sub.phases.interface > 0.0, "{sub:?}");
    let bound = spgcrack::commands::bench_subcycling::kernel_bound(&[one, sub]).expect("a clock");
    assert!(bound >= one.wall_s / sub.wall_s, "the bound {bound} is above the measured speed-up");
    assert!(cli(&["bench", "--subcycling", "4", "--end-time", "0"]).is_err(), "an end time of 0 is refused");
    assert!(cli(&["bench", "--subcycling", "--particles"]).is_err(), "one case at a time");
    assert!(cli(&["bench", "--subcycling", "4", "--repeat", "0"]).is_err(), "at least one pair");
    // Overrides reach both runs: the cell rule's masses give the patches a
    // 4.3 times longer step (METHOD.md 8.5), so from the first enrichment
    // (1.58 ms) on both runs take fewer steps, to 2 ms about half as many.
    let cells = ["enrichment.mass=cells".to_string()];
    let with = spgcrack::commands::bench_subcycling::subcycling_pairs(4, Some(2e-3), &cells, 2, 1).expect("runs");
    let [one_c, sub_c] = with[0];
    assert!(2 * one_c.steps <= one.steps, "{} single steps with cell masses, {} without", one_c.steps, one.steps);
    assert!(
        2 * sub_c.substeps <= sub.substeps,
        "{} substeps with cell masses, {} without",
        sub_c.substeps,
        sub.substeps
    );
    cli(&["bench", "--subcycling", "4", "--end-time", "2e-3", "--set", "enrichment.mass=cells"]).expect("bench");
    assert!(cli(&["bench", "--subcycling", "4", "--set", "mesh.k=5"]).is_err(), "the bench's own key");
    assert!(cli(&["bench", "--subcycling", "4", "--set", "enrichment.mass=exact"]).is_err(), "a bad value");
    assert!(cli(&["bench", "--set", "enrichment.mass=cells"]).is_err(), "--set needs --subcycling");
    // As a program: a progress line a run on standard error, the report alone
    // on standard output (here JSON, which must parse).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spgcrack-mpi"))
        .args(["bench", "--subcycling", "4", "--end-time", "1e-3", "--threads", "2", "--json"])
        .output()
        .expect("runs");
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{said}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("standard output is the JSON report");
    let lines: Vec<&str> = said.lines().filter(|l| l.starts_with("bench: ")).collect();
    assert_eq!(lines.len(), 2, "a line a run: {said}");
    for (line, (flag, run)) in lines.iter().zip([("false", "single_step"), ("true", "subcycled")]) {
        let steps = report[run]["steps"].as_u64().expect("steps");
        let head = format!("bench: pair 1 of 1, time.subcycling = {flag} ... {steps} steps, ");
        assert!(line.starts_with(&head), "{line}, expected {head}");
    }
}

#[test]
fn shape_functions_command_reproduces_the_reference_values() {
    let dir = temp_dir("cli-shape");
    let nodes = dir.join("square.csv");
    std::fs::write(&nodes, "x,y,z\n0,0,0\n1,0,0\n1,1,0\n0,1,0\n").expect("write");
    let parse = |args: &[&str]| {
        let mut all = vec!["spgcrack", "shape-functions"];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all).expect("parses").command {
            Some(spgcrack::cli::Command::ShapeFunctions(a)) => a,
            other => panic!("{other:?}"),
        }
    };
    let args = parse(&["--nodes", nodes.to_str().expect("utf8"), "--at", "0.3,0.6,0", "--json"]);
    let v: serde_json::Value =
        serde_json::from_str(&spgcrack::commands::shape_functions::render(&args).expect("runs")).expect("json");
    for (i, want) in [0.28, 0.12, 0.18, 0.42].iter().enumerate() {
        let got = v["nodes"][i]["psi"].as_f64().expect("psi");
        assert!((got - want).abs() < 1e-12, "node {i}: {got} vs {want}");
    }
    assert_eq!(v["shepard"], false);
    let bad = parse(&["--nodes", nodes.to_str().expect("utf8"), "--at", "0.3,x", "--prior", "gaussian"]);
    assert!(spgcrack::commands::shape_functions::render(&bad).is_err());
}

#[test]
fn convergence_study_writes_csv_and_plot_and_the_meshes_agree_before_cracking() {
    let out = temp_dir("cli-study");
    cli(&["study", "convergence", "--end-time", "1.5e-3", "--out", out.to_str().expect("utf8"), "--quiet"])
        .expect("study");
    let (header, rows) = read_csv(&out.join("convergence.csv"));
    let names: Vec<String> =
        [4, 5, 6].iter().flat_map(|k| [format!("time_k{k}"), format!("reaction_right_end_x_k{k}")]).collect();
    assert_eq!(header, names);
    assert_eq!(rows.len(), 16, "frames every 0.1 ms from 0 to 1.5 ms");
    for r in &rows {
        // Each frame at the first step at or after its time: within a step (16 us) of it.
        let t0 = r[0];
        assert!(r[2] - t0 < 2e-5 && r[4] - t0 < 2e-5 && r[2] - t0 > -2e-5 && r[4] - t0 > -2e-5, "{r:?}");
    }
    assert_eq!(rows[15][0], 1.5e-3, "the end time is landed on");
    // Mean force after the first wave (0.2 ms on), before any crack: within 5 %.
    let mean = |c: usize| rows[2..].iter().map(|r| r[c]).sum::<f64>() / (rows.len() - 2) as f64;
    let (k4, k5, k6) = (mean(1), mean(3), mean(5));
    eprintln!("mean reaction 0.2-1.5 ms: k4 {k4:.4e}, k5 {k5:.4e}, k6 {k6:.4e} N");
    assert!(k4 > 1e7, "the joint is loaded: {k4}");
    for (name, v) in [("k4", k4), ("k5", k5)] {
        assert!(((v - k6) / k6).abs() < 0.05, "{name} mean {v:e} vs k6 {k6:e}");
    }
    let png = std::fs::read(out.join("convergence.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000, "a real picture: {} bytes", png.len());
}

#[test]
fn particle_study_writes_csv_and_plot_and_every_bar_carries_the_one_dimensional_wave() {
    let out = temp_dir("cli-particles");
    cli(&["study", "particles", "--out", out.to_str().expect("utf8"), "--quiet"]).expect("study");
    let (header, rows) = read_csv(&out.join("particles.csv"));
    let cases = ["hex_80x8x8", "hex_10x1x1", "n2_10x1x1", "n3_10x1x1", "n4_10x1x1"];
    let expected: Vec<String> = std::iter::once("time".to_string())
        .chain(["held", "pulled"].iter().flat_map(|end| cases.iter().map(move |c| format!("{end}_{c}"))))
        .collect();
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 120, "every 5 us to 0.6 ms");
    // One-dimensional waves (bar speed c0 = sqrt(E / rho), section A = 0.01 m^2,
    // end speed v = 1 m/s): the pulled end carries rho c0 A v while the front is
    // on its way (0.05-0.15 ms), the held end twice that once it has reflected
    // there (0.3-0.5 ms), whatever the discretization.
    let rho_c_a_v = 7800.0 * (200e9f64 / 7800.0).sqrt() * 0.01 * 1.0;
    let mean = |c: usize, t0: f64, t1: f64| {
        let v: Vec<f64> = rows.iter().filter(|r| r[0] >= t0 && r[0] <= t1).map(|r| r[c]).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    for (i, case) in cases.iter().enumerate() {
        let held = -mean(1 + i, 0.3e-3, 0.5e-3) / (2.0 * rho_c_a_v);
        let pulled = mean(1 + cases.len() + i, 0.05e-3, 0.15e-3) / rho_c_a_v;
        eprintln!("{case}: held end {held:.4} x 2 rho c A v, pulled end {pulled:.4} x rho c A v");
        assert!((held - 1.0).abs() < 0.04 && (pulled - 1.0).abs() < 0.04, "{case}: {held} / {pulled}");
    }
    let png = std::fs::read(out.join("particles.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000, "a real picture: {} bytes", png.len());
}

#[test]
fn shot_writes_a_png_of_the_asked_size_and_rejects_bad_arguments() {
    let dir = tests::temp_dir("cli_shot");
    let out = dir.join("bar.png");
    let o = out.to_str().expect("utf-8");
    cli(&["shot", "tension_bar", "--at", "1e-4", "--out", o, "--size", "200x120", "--view", "side", "--quiet"])
        .expect("renders");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).expect("written")));
    let info = decoder.read_info().expect("a png").info().clone();
    assert_eq!((info.width, info.height), (200, 120));
    let e = cli(&["shot", "tension_bar", "--at", "5", "--out", o, "--quiet"]).expect_err("past the end");
    assert!(format!("{e:#}").contains("--at 5"), "{e:#}");
    let e = cli(&["shot", "tension_bar", "--at", "0", "--out", o, "--view", "diagonal"]).expect_err("bad view");
    assert!(format!("{e:#}").contains("iso, front, top, side"), "{e:#}");
    assert!(spgcrack::commands::args::parse_size("10x10").expect_err("too small").contains("16..=8192"));
    assert!(spgcrack::commands::args::parse_size("800").is_err());
}

#[test]
fn robustness_study_runs_every_perturbation_and_the_unperturbed_runs_agree() {
    let out = temp_dir("cli-robustness");
    cli(&["study", "robustness", "--out", out.to_str().expect("utf8"), "--quiet"]).expect("study");
    let text = std::fs::read_to_string(out.join("robustness.csv")).expect("csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let labels: Vec<&str> = rows.iter().map(|r| r[col("run")]).collect();
    assert_eq!(labels.len(), 9, "{labels:?}");
    // time.cfl 0.9 and particle_cfl 0.8 are the plate's own values: one run, twice.
    let row = |label: &str| rows.iter().find(|r| r[0] == label).unwrap_or_else(|| panic!("{label} in {labels:?}"));
    assert_eq!(row("time.cfl = 0.9")[1..], row("particle_cfl = 0.8")[1..]);
    for r in &rows {
        assert_eq!(r[col("both_tips")], "true", "{r:?}: a crack at each notch tip");
        let speed: f64 = r[col("max_tip_speed")].parse().expect("number");
        assert!(speed > 0.0 && speed <= 2829.7, "{r:?}");
    }
    // The jitter is applied: the first enrichment moves, by about the jitter.
    let first = |label: &str| row(label)[col("first_enrichment")].parse::<f64>().expect("time");
    for seed in 1..=3 {
        let (t, t0) = (first(&format!("jitter 1e-6 seed {seed}")), first("time.cfl = 0.9"));
        assert!(t != t0 && ((t - t0) / t0).abs() < 1e-5, "seed {seed}: {t} against {t0}");
    }
    // The goals for the crack times (the final area, which goes on
    // growing after the merge, spreads by about 20 %: see the closing note).
    let spread = |name: &str| {
        let v: Vec<f64> = rows.iter().map(|r| r[col(name)].parse::<f64>().expect("number")).collect();
        let (lo, hi) = v.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        (hi - lo) / s[s.len() / 2]
    };
    let (first_crack, merge) = (spread("first_crack"), spread("merge_time"));
    eprintln!("spreads: first crack {:.2} %, merge {:.2} %", 100.0 * first_crack, 100.0 * merge);
    assert!(first_crack <= 0.02 && merge <= 0.03, "first crack {first_crack}, merge {merge}");
    let png = std::fs::read(out.join("robustness.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000, "a real picture: {} bytes", png.len());
}

/// Inputs that once hung the program, aborted it or filled a disk (issue 16): each
/// ends in a refusal that names the culprit, and writes no output folder.
#[test]
fn inputs_that_hung_aborted_or_filled_a_disk_are_refused_up_front() {
    let dir = temp_dir("cli-bad-table");
    let nodes = dir.join("nan.csv");
    std::fs::write(&nodes, "x,y,z\n0,0,0\n1,0,0\nnan,1,0\n").expect("write");
    let good_nodes = dir.join("square.csv");
    std::fs::write(&good_nodes, "x,y,z\n0,0,0\n1,0,0\n1,1,0\n0,1,0\n").expect("write");
    let inp = dir.join("huge_set.inp");
    std::fs::write(
        &inp,
        "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n*ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7,8\n*NSET, NSET=BIG, GENERATE\n1, 10000000000\n",
    )
    .expect("write");
    let mesh_set = format!("mesh.path={}", inp.to_str().expect("utf8"));
    let empty = dir.join("empty_set.inp");
    std::fs::write(
        &empty,
        "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n*ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7,8\n*NSET, NSET=xmin\n*NSET, NSET=ymin\n1\n",
    )
    .expect("write");
    let empty_set = format!("mesh.path={}", empty.to_str().expect("utf8"));
    // A typo in the file, with --end-time (an override): the file's line is named.
    let typo = dir.join("typo.toml");
    let bar = solver::scenario::builtin_text("tension_bar").expect("built-in");
    std::fs::write(&typo, bar.replace("yield_stress =", "yeld_stress =")).expect("write");
    let typo_line = bar.lines().position(|l| l.starts_with("yield_stress =")).expect("yield line") + 1;
    let typo_culprit = format!("typo.toml: TOML parse error at line {typo_line}");
    let (n, good) = (nodes.to_str().expect("utf8"), good_nodes.to_str().expect("utf8"));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", "tension_bar", "--set", "output.interval=1e-15"], "output.max_frames"),
        (vec!["run", "tension_bar", "--set", "time.cfl=1e-308"], "time.cfl"),
        (vec!["run", "tension_bar", "--end-time", "1e9"], "time.end_time / output.max_frames"),
        (vec!["run", "tension_bar", "--end-time", "1e9", "--set", "output.interval=0"], "--max-steps"),
        (vec!["run", "jointed_bars", "--set", "mesh.bottom_length=1e308"], "mesh.bottom_length"),
        (vec!["run", "tension_bar", "--set", "mesh.cells=[2000, 2000, 2000]"], "mesh.cells = [2000, 2000, 2000]"),
        (vec!["run", "tension_bar", "--set", "mesh.generator=\"file\"", "--set", &mesh_set], "GENERATE 1, 10000000000"),
        (vec!["run", "tension_bar", "--end-time", "-1"], "'-1': must be a finite time > 0 (s)"),
        (vec!["run", "tension_bar", "--end-time", "nan"], "'nan': must be a finite time > 0 (s)"),
        (vec!["shape-functions", "--nodes", n, "--at", "0.5,0.5,0"], "finite"),
        (vec!["shape-functions", "--nodes", good, "--at", "nan,0.5,0"], "finite"),
        (
            vec!["run", "tension_bar", "--set", "mesh.cells=[150, 150, 150]", "--max-memory", "1GiB"],
            // 16 MiB + 3 375 000 x 1100 B (`memory::BYTES_PER_ELEMENT`) = 3.47 GiB.
            "the generated mesh of 3375000 elements needs about 3.47 GiB, more than --max-memory 1.00 GiB",
        ),
        (vec!["run", "tension_bar", "--max-memory", "10"], "at least 1 MiB"),
        (
            vec!["run", "tension_bar", "--set", "mesh.generator=\"file\"", "--set", &empty_set],
            "boundary.0.set = \"xmin\": the node set is empty",
        ),
        (vec!["run", typo.to_str().expect("utf8"), "--end-time", "1e-3"], &typo_culprit),
        (
            vec!["run", "tension_bar", "--end-time", "1e-3", "--set", "time.cfl=\"fast\""],
            "--set time.cfl=\"fast\": invalid type",
        ),
    ];
    for (i, (args, culprit)) in cases.iter().enumerate() {
        let out = dir.join(format!("out{i}"));
        let mut all = args.clone();
        if args[0] == "run" {
            all.extend(["--out", out.to_str().expect("utf8"), "--quiet"]);
        }
        let start = std::time::Instant::now();
        let e = format!("{:#}", cli(&all).expect_err("refused"));
        eprintln!("{args:?}: {e}");
        let first = e.lines().next().unwrap_or("");
        assert!(first.contains(culprit), "{args:?}: the message's first line should name {culprit:?}: {e}");
        assert!(!out.exists(), "{args:?}: no output folder for refused inputs");
        assert!(start.elapsed().as_secs() < 30, "{args:?}: refused up front, not after running");
    }
}

#[test]
fn explore_takes_the_snapshot_interval_and_memory_and_refuses_nonsense() {
    let parse = |args: &[&str]| {
        let mut all = vec!["spgcrack", "explore"];
        all.extend_from_slice(args);
        Cli::try_parse_from(all).map(|c| match c.command {
            Some(spgcrack::cli::Command::Explore(a)) => (a.snapshot_every, a.snapshot_memory),
            other => panic!("{other:?}"),
        })
    };
    assert_eq!(parse(&[]).expect("defaults"), (None, 512 << 20));
    assert_eq!(
        parse(&["--snapshot-every", "0.002", "--snapshot-memory", "1GiB"]).expect("parses"),
        (Some(0.002), 1 << 30)
    );
    let err = parse(&["--snapshot-every", "0"]).expect_err("zero").to_string();
    assert!(err.contains("--snapshot-every") && err.contains("above 0"), "{err}");
    let err = parse(&["--snapshot-memory", "lots"]).expect_err("no size").to_string();
    assert!(err.contains("--snapshot-memory"), "{err}");
}

#[test]
fn shot_writes_an_animation_as_numbered_pngs_and_a_gif() {
    let dir = tests::temp_dir("cli_shot_animation");
    let (folder, gif) = (dir.join("frames"), dir.join("bar.gif"));
    let (f, g) = (folder.to_str().expect("utf-8"), gif.to_str().expect("utf-8"));
    // The bar pulled at 5 m/s for 0.4 ms, magnified 500 times: the body moves.
    let args = ["--from", "0", "--to", "4e-4", "--every", "1e-4", "--size", "160x96", "--magnification", "500"];
    let mut all = vec!["shot", "tension_bar", "--out", f, "--gif", g, "--quiet"];
    all.extend(args);
    cli(&all).expect("renders an animation");
    // Five pictures: 0, 0.1, 0.2, 0.3 and 0.4 ms.
    for i in 0..5 {
        let png = folder.join(format!("frame_{i:04}.png"));
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).expect("numbered png")));
        let info = decoder.read_info().expect("a png").info().clone();
        assert_eq!((info.width, info.height), (160, 96));
    }
    assert!(!folder.join("frame_0005.png").exists(), "no sixth picture");
    // The GIF decodes, with the gif crate, to the same five pictures.
    let (size, decoded) = tests::read_gif(&gif);
    assert_eq!(size, (160, 96));
    let mut frames = Vec::new();
    for (w, h, delay, rgba) in decoded {
        assert_eq!((w, h, delay), (160, 96, 10));
        frames.push(rgba);
    }
    assert_eq!(frames.len(), 5);
    assert_ne!(frames[0], frames[4], "the bar has moved between the first and the last picture");
    // Bad animations are refused, named.
    let bad = |extra: &[&str]| {
        let mut a = vec!["shot", "tension_bar", "--out", f, "--quiet"];
        a.extend(extra);
        format!("{:#}", cli(&a).expect_err("refused"))
    };
    assert!(bad(&["--from", "0", "--to", "1e-4", "--every", "0"]).contains("--every 0: must be above 0"));
    assert!(bad(&["--from", "2e-4", "--to", "1e-4", "--every", "1e-5"]).contains("--to 0.0001: must not be before"));
    assert!(bad(&["--from", "0", "--to", "1", "--every", "1e-4"]).contains("--to 1: must be in [0, 0.01]"));
    assert!(bad(&["--from", "0", "--to", "1e-4"]).contains("--every"), "--every is required with --from");
    assert!(bad(&["--at", "0", "--gif", g]).contains("--from"), "--gif needs an animation");
    assert!(bad(&["--from", "0", "--to", "1e-4", "--every", "1e-4", "--gif", f]).contains("must end in .gif"));
    assert!(bad(&["--at", "0", "--range", "0.05:0.01"]).contains("LO < HI"));
    assert!(bad(&["--at", "0", "--clip", "w=1"]).contains("AXIS x, y or z"));
    assert!(bad(&["--at", "0", "--clip", "z=1e9"]).contains("--clip z=1000000000: the body spans z from"));
    let wrong = bad(&["--at", "0", "--field", "stress"]);
    for name in solver::Field::ALL.map(|f| f.name()) {
        assert!(wrong.contains(name), "a wrong --field lists {name}: {wrong}");
    }

    // A fixed strain range: the bar yielded by 10 ms; coloured over 0 to 1
    // instead of 0 to its own largest strain (auto), the picture changes.
    let pixels = |extra: &[&str]| {
        let png = dir.join("range.png");
        let mut a = vec!["shot", "tension_bar", "--at", "0.01", "--out", png.to_str().expect("utf-8"), "--quiet"];
        a.extend(["--size", "160x96"]);
        a.extend(extra);
        cli(&a).expect("renders");
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).expect("written")));
        let mut reader = decoder.read_info().expect("a png");
        let mut buf = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut buf).expect("pixels");
        buf
    };
    assert_ne!(pixels(&[]), pixels(&["--range", "0:1"]), "a fixed range colours the body otherwise");
}

/// Started by mpirun as one of several ranks, this build (no domain
/// decomposition yet) refuses with the rank count and what to do; one rank, or
/// no launcher, runs as usual.
#[test]
fn several_mpi_ranks_are_refused_and_one_runs() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |name: &str| pairs.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
    };
    let e = spgcrack::cli::check_mpi_launch(env(&[("OMPI_COMM_WORLD_SIZE", "3")])).expect_err("3 ranks");
    assert!(e.to_string().starts_with("started as one of 3 MPI ranks"), "{e}");
    assert!(e.to_string().contains("without mpirun"), "{e}");
    let e = spgcrack::cli::check_mpi_launch(env(&[("PMI_SIZE", "2")])).expect_err("MPICH, 2 ranks");
    assert!(e.to_string().contains("one of 2 MPI ranks"), "{e}");
    assert!(spgcrack::cli::check_mpi_launch(env(&[("OMPI_COMM_WORLD_SIZE", "1")])).is_ok());
    assert!(spgcrack::cli::check_mpi_launch(env(&[])).is_ok());
    assert_eq!(spgcrack::cli::launched_ranks(env(&[("OMPI_COMM_WORLD_SIZE", " 4\n")])), Some(4));
}

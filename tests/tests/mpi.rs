//! `mpirun -np N spgcrack run` (the `mpi` feature; issue 20): the files rank 0
//! writes are a one-process run's, byte for byte, for 1, 2 and 3 ranks, on
//! both benchmarks (without enrichment: SPG patches are not distributed yet,
//! and a run that needs them is refused with a clear error).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tests::temp_dir;

/// `mpirun` with `ranks` ranks (oversubscribed: this machine has 2 cores; as
/// root where the tests run as root) starting the MPI build with `args`.
fn mpirun(ranks: usize, args: &[&str]) -> Output {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--oversubscribe", "-np", &ranks.to_string()]);
    if is_root() {
        cmd.arg("--allow-run-as-root");
    }
    cmd.arg(env!("CARGO_BIN_EXE_spgcrack-mpi")).args(args);
    cmd.output().unwrap_or_else(|e| panic!("cannot start mpirun (check.sh installs openmpi-bin): {e}"))
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout.starts_with(b"0"))
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `summary.json` without what may differ between runs of the same steps:
/// wall time, speed, threads and ranks.
fn summary(dir: &Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let run = v["run"].as_object_mut().expect("run");
    for key in ["wall_time_s", "steps_per_second", "threads", "mpi_ranks"] {
        assert!(run.remove(key).is_some(), "summary.json has run.{key}");
    }
    v
}

fn read(path: PathBuf) -> Vec<u8> {
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The scenario `name` without enrichment, on 1, 2 and 3 ranks against one
/// process: the same history, summary and VTK frames.
fn same_files_on_any_rank_count(name: &str, end_time: &str, vtk_every: &str) {
    let dir = temp_dir(&format!("mpi-{name}"));
    let common = ["--set", "enrichment.enabled=false", "--end-time", end_time, "--vtk-every", vtk_every, "--quiet"];
    let reference = dir.join("one-process");
    let mut args = vec!["run", name, "--out", reference.to_str().expect("utf-8")];
    args.extend_from_slice(&common);
    tests::cli(&args).expect("one-process run");
    let history = read(reference.join("history.csv"));
    let rows = history.iter().filter(|&&b| b == b'\n').count();
    assert!(rows > 10, "{name}: {rows} history lines");
    let vtk: Vec<String> = std::fs::read_dir(&reference)
        .expect("out")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|f| f.ends_with(".vtu") || f.ends_with(".pvd"))
        .collect();
    assert!(vtk.len() > 2, "{name}: VTK files {vtk:?}");
    for ranks in [1, 2, 3] {
        let out = dir.join(format!("ranks-{ranks}"));
        let mut args = vec!["run", name, "--out", out.to_str().expect("utf-8"), "--threads", "1"];
        args.extend_from_slice(&common);
        let o = mpirun(ranks, &args);
        assert!(o.status.success(), "{name} on {ranks} ranks: {}", text(&o));
        assert!(read(out.join("history.csv")) == history, "{name}: history.csv differs on {ranks} ranks");
        assert_eq!(summary(&out), summary(&reference), "{name}: summary.json differs on {ranks} ranks");
        let s: serde_json::Value = serde_json::from_slice(&read(out.join("summary.json"))).expect("json");
        assert_eq!(s["run"]["mpi_ranks"], ranks, "{name}: mpi_ranks");
        for f in &vtk {
            assert!(read(out.join(f)) == read(reference.join(f)), "{name}: {f} differs on {ranks} ranks");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn jointed_bars_give_the_same_files_on_one_two_and_three_ranks() {
    same_files_on_any_rank_count("jointed_bars", "0.01", "100");
}

#[test]
fn notched_plate_gives_the_same_files_on_one_two_and_three_ranks() {
    same_files_on_any_rank_count("notched_plate", "0.07", "20");
}

#[test]
fn what_is_not_distributed_is_refused_with_a_clear_error() {
    let dir = temp_dir("mpi-refused");
    let out = dir.join("out");
    let out = out.to_str().expect("utf-8");
    // Enrichment (the benchmarks' default).
    let o = mpirun(2, &["run", "jointed_bars", "--out", out, "--end-time", "1e-3", "--quiet"]);
    assert!(!o.status.success(), "enrichment over 2 ranks ran");
    assert!(text(&o).contains("enrichment.enabled = false"), "{}", text(&o));
    // More ranks than elements: a block of 2 elements on 3 ranks.
    let scenario = dir.join("two.toml");
    let toml = format!(
        "name = \"two\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [2.0, 1.0, 1.0]\ncells = [2, 1, 1]\n{}{}[time]\nend_time = 1e-3\n[enrichment]\nenabled = false\n",
        tests::material_toml(0.3, 1e9),
        tests::bc("xmin", "[\"x\"]", None, 0.0)
    );
    std::fs::write(&scenario, toml).expect("write");
    let o = mpirun(3, &["run", scenario.to_str().expect("utf-8"), "--out", out, "--quiet"]);
    assert!(!o.status.success(), "3 ranks on 2 elements ran");
    assert!(text(&o).contains("use at most 2 ranks"), "{}", text(&o));
    // Commands that do not run over ranks.
    let o = mpirun(2, &["scenarios"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("only `spgcrack run` and `spgcrack bench`"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_over_two_ranks_reports_efficiency_and_halo() {
    let o = mpirun(2, &["bench", "--elements", "1000", "--steps", "20", "--repeat", "2", "--threads", "1", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o)));
    assert_eq!(v["ranks"], 2);
    assert_eq!(v["elements"], 1000);
    // Two domains of a 10^3 cube cut in half: 500 elements each, a 11 x 11
    // plane of shared nodes, 4 elements' corners at each inner node of it.
    assert_eq!(v["largest_domain_elements"], 500.0);
    assert_eq!(v["largest_halo_nodes"], 121.0);
    assert_eq!(v["largest_slots_sent_per_step"], 400.0);
    let e = v["parallel_efficiency"].as_f64().expect("efficiency");
    assert!(e > 0.0 && e.is_finite(), "efficiency {e}");
    assert!(v["halo_exchange_s"].as_f64().expect("exchange") > 0.0);
}

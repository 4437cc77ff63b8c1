//! `mpirun -np N spgcrack run` (the `mpi` feature; issue 20): the files rank 0
//! writes are a one-process run's, byte for byte, for 1, 2 and 3 ranks, on
//! both benchmarks as specified, SPG enrichment and cracks included. The mesh frames
//! are `.pvtu` files of one piece per rank, whose cells are the one-process
//! frame's with the same values; a Rerun recording holds what one process
//! logs; checkpoints are one file per rank and a manifest, and resume on as
//! many ranks bit for bit.

#[path = "support/rrd.rs"]
mod rrd;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tests::temp_dir;

/// `mpirun` with `ranks` ranks (oversubscribed: this machine has 2 cores; as
/// root where the tests run as root) starting the MPI build with `args`.
fn mpirun(ranks: usize, args: &[&str]) -> Output {
    mpirun_command(ranks, args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start mpirun (check.sh installs openmpi-bin): {e}"))
}

/// The command [`mpirun`] runs, to start it without waiting.
fn mpirun_command(ranks: usize, args: &[&str]) -> Command {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--oversubscribe", "-np", &ranks.to_string()]);
    if is_root() {
        cmd.arg("--allow-run-as-root");
    }
    cmd.arg(env!("CARGO_BIN_EXE_spgcrack-mpi")).args(args);
    cmd
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout.starts_with(b"0"))
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `summary.json` of the run in `dir`, whole.
fn raw_summary(dir: &Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

/// `summary.json` without what may differ between runs of the same steps:
/// wall time, speed, threads, ranks and re-partitions.
fn summary(dir: &Path) -> serde_json::Value {
    let mut v = raw_summary(dir);
    let run = v["run"].as_object_mut().expect("run");
    for key in ["wall_time_s", "steps_per_second", "threads", "mpi_ranks", "mpi_rebalances"] {
        assert!(run.remove(key).is_some(), "summary.json has run.{key}");
    }
    v
}

fn read(path: PathBuf) -> Vec<u8> {
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The scenario `name` as specified (enriched, subcycled, cracked), on 1, 2
/// and 3 ranks against one process: the same history, summary and VTK frames.
/// On the rank counts `rebalanced_on` the ranks re-partition the mesh on the
/// way (by the default `--rebalance`), which changes nothing either.
fn same_files_on_any_rank_count(name: &str, end_time: &str, vtk_every: &str, rebalanced_on: &[usize]) {
    let dir = temp_dir(&format!("mpi-{name}"));
    let common = ["--end-time", end_time, "--vtk-every", vtk_every, "--quiet"];
    let reference = dir.join("one-process");
    let mut args = vec!["run", name, "--out", reference.to_str().expect("utf-8")];
    args.extend_from_slice(&common);
    tests::cli(&args).expect("one-process run");
    let history = read(reference.join("history.csv"));
    let rows = history.iter().filter(|&&b| b == b'\n').count();
    assert!(rows > 10, "{name}: {rows} history lines");
    let (header, table) = tests::read_csv(&reference.join("history.csv"));
    let enriched = header.iter().position(|h| h == "enriched_elements").expect("column");
    let cracks = header.iter().position(|h| h == "crack_triangles").expect("column");
    let (patches, triangles) = (table.last().expect("rows")[enriched], table.last().expect("rows")[cracks]);
    assert!(patches >= 2.0, "{name}: {patches} enriched elements at the end");
    assert!(triangles >= 2.0, "{name}: {triangles} crack triangles at the end");
    let vtk: Vec<String> = std::fs::read_dir(&reference)
        .expect("out")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|f| f.ends_with(".vtu") || f.ends_with(".pvd") || f.ends_with(".obj"))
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
        let s = raw_summary(&out);
        assert_eq!(s["run"]["mpi_ranks"], ranks, "{name}: mpi_ranks");
        let rebalances = s["run"]["mpi_rebalances"].as_u64().expect("mpi_rebalances");
        let expected = rebalanced_on.contains(&ranks);
        assert_eq!(rebalances > 0, expected, "{name}: {rebalances} re-partitions on {ranks} ranks");
        for f in &vtk {
            let piecewise = ranks > 1 && f.starts_with("frame_");
            if !piecewise {
                let theirs = if f == "run.pvd" && ranks > 1 { pvd_as_vtu(&out.join(f)) } else { read(out.join(f)) };
                assert!(theirs == read(reference.join(f)), "{name}: {f} differs on {ranks} ranks");
                continue;
            }
            // The mesh as a .pvtu of one piece per rank: together the pieces
            // hold every element once, with the one-process values.
            let pvtu = f.replace(".vtu", ".pvtu");
            let index = String::from_utf8(read(out.join(&pvtu))).expect("utf-8");
            let whole = cells(&read(reference.join(f)));
            let mut seen = 0;
            for r in 0..ranks {
                let piece = f.replace(".vtu", &format!("_r{r}.vtu"));
                assert!(index.contains(&format!("<Piece Source=\"{piece}\"/>")), "{pvtu} lists {piece}");
                for (key, values) in cells(&read(out.join(&piece))) {
                    assert_eq!(
                        whole.get(&key),
                        Some(&values),
                        "{name}: {piece}: a cell's values differ on {ranks} ranks"
                    );
                    seen += 1;
                }
            }
            assert_eq!(seen, whole.len(), "{name}: the pieces of {pvtu} hold every element once");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `.pvd` of a run over ranks with its `.pvtu` names as a one-process
/// run's `.vtu` ones.
fn pvd_as_vtu(path: &Path) -> Vec<u8> {
    String::from_utf8(read(path.to_path_buf())).expect("utf-8").replace(".pvtu\"", ".vtu\"").into_bytes()
}

/// The data array `name` of a `.vtu` text, one line per tuple.
fn array<'a>(text: &'a str, name: &str) -> Vec<&'a str> {
    let start = text.find(&format!("Name=\"{name}\"")).unwrap_or_else(|| panic!("no array {name}"));
    let body = &text[start..];
    let body = &body[body.find('\n').expect("line") + 1..body.find("</DataArray>").expect("end")];
    body.lines().collect()
}

/// Every hexahedron of a `.vtu` file: its eight corners' positions (the key)
/// and its plastic strain, stress and damage lines.
fn cells(bytes: &[u8]) -> std::collections::HashMap<Vec<String>, Vec<String>> {
    let text = std::str::from_utf8(bytes).expect("utf-8");
    let points = array(text, "Points");
    let conn = array(text, "connectivity");
    let values: Vec<Vec<&str>> = ["plastic_strain", "stress", "damage"].iter().map(|n| array(text, n)).collect();
    let displacement = array(text, "displacement");
    conn.iter()
        .enumerate()
        .map(|(c, line)| {
            let corners: Vec<usize> = line.split_whitespace().map(|n| n.parse().expect("index")).collect();
            let key = corners.iter().map(|&n| points[n].to_string()).collect();
            let mut v: Vec<String> = values.iter().map(|a| a[c].to_string()).collect();
            v.extend(corners.iter().map(|&n| displacement[n].to_string()));
            (key, v)
        })
        .collect()
}

#[test]
fn jointed_bars_give_the_same_files_on_one_two_and_three_ranks() {
    same_files_on_any_rank_count("jointed_bars", "0.01", "100", &[2, 3]);
}

#[test]
fn notched_plate_gives_the_same_files_on_one_two_and_three_ranks() {
    // Symmetric about the cut between 2 ranks, so balanced as it is; not on 3.
    same_files_on_any_rank_count("notched_plate", "0.07", "20", &[3]);
}

#[test]
fn what_cannot_run_over_ranks_is_refused_with_a_clear_error() {
    let dir = temp_dir("mpi-refused");
    let out = dir.join("out");
    let out = out.to_str().expect("utf-8");
    // Enrichment past --max-memory, which holds for each rank: room for its
    // half of the plate and the whole model it keeps, not for a patch.
    let limit = solver::memory::estimate(1564 + 782, 0) + 1000;
    let limit = limit.to_string();
    let o = mpirun(2, &["run", "notched_plate", "--out", out, "--end-time", "0.04", "--max-memory", &limit, "--quiet"]);
    assert!(!o.status.success(), "enrichment past the limit ran");
    assert!(text(&o).contains("more than --max-memory"), "{}", text(&o));
    let summary = std::fs::read_to_string(Path::new(out).join("summary.json")).expect("summary.json is written");
    assert!(summary.contains("failed: enrichment at t"), "{summary}");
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
    assert!(text(&o).contains("only `spgcrack run`, `resume` and `bench`"), "{}", text(&o));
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

#[test]
fn a_run_over_ranks_checkpoints_and_resumes_bit_for_bit() {
    let dir = temp_dir("mpi-checkpoint");
    let (full, cut, resumed) = (dir.join("full"), dir.join("cut"), dir.join("resumed"));
    let p = |d: &PathBuf| d.to_str().expect("utf-8").to_string();
    let common = ["--end-time", "0.01", "--vtk-every", "0", "--quiet", "--threads", "1"];
    let mut args = vec!["run", "jointed_bars", "--out"];
    let full_s = p(&full);
    args.push(&full_s);
    args.extend_from_slice(&common);
    let o = mpirun(2, &args);
    assert!(o.status.success(), "{}", text(&o));
    // The same run, checkpointed every 4 ms: the checkpoints change nothing.
    let cut_s = p(&cut);
    let mut args = vec!["run", "jointed_bars", "--out", &cut_s, "--checkpoint-every", "0.004"];
    args.extend_from_slice(&common);
    let o = mpirun(2, &args);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(summary(&cut), summary(&full), "checkpoints changed the run");
    let mut manifests: Vec<PathBuf> = std::fs::read_dir(cut.join("checkpoints"))
        .expect("checkpoints")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|f| f.to_string_lossy().ends_with(".mpi.json"))
        .collect();
    manifests.sort();
    assert_eq!(manifests.len(), 2, "checkpoints at 4 and 8 ms: {manifests:?}");
    let manifest: serde_json::Value = serde_json::from_slice(&read(manifests[0].clone())).expect("json");
    assert_eq!(manifest["ranks"], 2);
    for piece in manifest["pieces"].as_array().expect("pieces") {
        assert!(cut.join("checkpoints").join(piece.as_str().expect("name")).exists(), "{piece}");
    }
    // Resumed on 2 ranks from 4 ms: the uninterrupted run's end, bit for bit.
    let (m, resumed_s) = (p(&manifests[0]), p(&resumed));
    let o = mpirun(2, &["resume", &m, "--out", &resumed_s, "--vtk-every", "0", "--quiet", "--threads", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (summary(&resumed), summary(&full));
    assert_eq!(a["run"]["state_digest"], b["run"]["state_digest"], "resumed digest");
    assert_eq!(a["final"], b["final"], "resumed final state");
    // The checkpoint was taken on a re-partitioned mesh (the bars re-balance
    // from about 2 ms), and the resumed ranks took that split back.
    let (ra, rb) =
        (raw_summary(&resumed)["run"]["mpi_rebalances"].clone(), raw_summary(&full)["run"]["mpi_rebalances"].clone());
    assert_eq!(ra, rb, "re-partitions of the resumed and the full run");
    assert!(rb.as_u64().is_some_and(|n| n > 0), "the full run re-partitioned: {rb}");
    // Its history is the uninterrupted run's from the checkpoint on, row for row.
    let rows = |d: &PathBuf| -> Vec<String> {
        let text = String::from_utf8(read(d.join("history.csv"))).expect("utf-8");
        text.lines().skip(2).map(String::from).collect()
    };
    let (resumed_rows, full_rows) = (rows(&resumed), rows(&full));
    let at = full_rows.iter().position(|r| *r == resumed_rows[0]).expect("the checkpoint's row is the full run's");
    let first: f64 = resumed_rows[0].split(',').next().and_then(|t| t.parse().ok()).expect("a time");
    assert_eq!(Some(first), manifest["time"].as_f64(), "the resumed history starts at the checkpoint");
    assert_eq!(resumed_rows, full_rows[at..], "the resumed rows");
    // On another rank count, or without mpirun: refused, saying how.
    let o = mpirun(3, &["resume", &m, "--out", &resumed_s, "--quiet"]);
    assert!(!o.status.success(), "resumed on 3 ranks");
    assert!(text(&o).contains("mpirun -np 2"), "{}", text(&o));
    let e = tests::cli(&["resume", &m, "--out", &resumed_s, "--quiet"]).expect_err("one process");
    assert!(e.to_string().contains("over 2 MPI ranks, resumed on 1"), "{e}");
    // A piece of another checkpoint under a manifest: refused, not stepped.
    let stray = cut.join("checkpoints").join(manifest["pieces"][1].as_str().expect("name"));
    let later = std::fs::read_dir(cut.join("checkpoints"))
        .expect("checkpoints")
        .filter_map(|e| Some(e.ok()?.path()))
        .find(|f| f.to_string_lossy().ends_with("_r1.ckpt") && *f != stray)
        .expect("the 8 ms piece of rank 1");
    std::fs::copy(&stray, &later).expect("copy");
    let o = mpirun(2, &["resume", &p(&manifests[1]), "--out", &resumed_s, "--quiet", "--threads", "1"]);
    assert!(!o.status.success(), "a mixed checkpoint resumed");
    assert!(text(&o).contains("go with their own"), "{}", text(&o));
    // `--keep 1`: the last checkpoint's manifest and pieces alone are left.
    let kept = dir.join("kept");
    let kept_s = p(&kept);
    let mut args = vec!["run", "jointed_bars", "--out", &kept_s, "--checkpoint-every", "0.002", "--keep", "1"];
    args.extend_from_slice(&common);
    let o = mpirun(2, &args);
    assert!(o.status.success(), "{}", text(&o));
    let mut left: Vec<String> = std::fs::read_dir(kept.join("checkpoints"))
        .expect("checkpoints")
        .filter_map(|e| Some(e.ok()?.file_name().to_string_lossy().into_owned()))
        .collect();
    left.sort();
    assert_eq!(left.len(), 3, "one manifest and 2 pieces: {left:?}");
    assert!(left[0].starts_with("t_0.008") && left[0].ends_with(".mpi.json"), "the last (8 ms) is kept: {left:?}");
    // A one-process checkpoint is not split over ranks on resume.
    let single = dir.join("single");
    let single_s = p(&single);
    let mut args = vec!["run", "jointed_bars", "--out", &single_s, "--checkpoint-every", "0.004"];
    args.extend_from_slice(&common);
    tests::cli(&args).expect("one-process run");
    let ckpt = p(&single.join("checkpoints").join("t_0.004000000.ckpt"));
    let o = mpirun(2, &["resume", &ckpt, "--out", &resumed_s, "--quiet"]);
    assert!(!o.status.success(), "resumed on 2 ranks");
    assert!(text(&o).contains("resume it without mpirun"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_over_ranks_holds_what_one_process_logs() {
    let dir = temp_dir("mpi-recording");
    let p = |d: PathBuf| d.to_str().expect("utf-8").to_string();
    let (one, two) = (p(dir.join("one.rrd")), p(dir.join("two.rrd")));
    let (out_one, out_two) = (p(dir.join("one")), p(dir.join("two")));
    let common = ["jointed_bars", "--end-time", "0.0075", "--vtk-every", "0", "--quiet"];
    let mut args = vec!["run"];
    args.extend_from_slice(&common);
    args.extend_from_slice(&["--out", &out_one, "--rerun-save", &one]);
    tests::cli(&args).expect("one-process run");
    let mut args = vec!["run"];
    args.extend_from_slice(&common);
    args.extend_from_slice(&["--out", &out_two, "--rerun-save", &two, "--threads", "1"]);
    let o = mpirun(2, &args);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (rrd::contents(&rrd::chunks(Path::new(&one))), rrd::contents(&rrd::chunks(Path::new(&two))));
    let frames = tests::read_csv(&dir.join("one").join("history.csv")).1.len();
    let surface = a.iter().filter(|((e, _), _)| e == "/body/surface").map(|(_, rows)| rows.len()).max();
    assert_eq!(surface, Some(frames), "one deformed surface per frame");
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "the same entities and components");
    // Rerun's own properties (the wall-clock start time) aside.
    for (key, rows) in a.iter().filter(|((e, _), _)| !e.starts_with("/__properties")) {
        assert!(b[key] == *rows, "{key:?}: the recording over 2 ranks differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_under_mpirun_stops_every_rank_at_one_step_with_a_checkpoint() {
    let dir = temp_dir("mpi-interrupt");
    let out = dir.join("run");
    let out_s = out.to_str().expect("utf-8").to_string();
    // Long enough (0.3 s of bars, some 10 s here) to be stopped on its way.
    let mut cmd = mpirun_command(
        2,
        &[
            "run",
            "jointed_bars",
            "--set",
            "enrichment.enabled=false",
            "--end-time",
            "0.3",
            "--vtk-every",
            "0",
            "--quiet",
            "--threads",
            "1",
            "--checkpoint-every",
            "0.01",
            "--out",
            &out_s,
        ],
    );
    let child = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("mpirun");
    // Once the ranks are stepping (the 10 ms checkpoint is there), Ctrl-C to mpirun.
    let manifests = || -> Vec<String> {
        let Ok(dir) = std::fs::read_dir(out.join("checkpoints")) else { return Vec::new() };
        let names = dir.filter_map(|e| Some(e.ok()?.file_name().to_string_lossy().into_owned()));
        names.filter(|n| n.ends_with(".mpi.json")).collect()
    };
    let started = std::time::Instant::now();
    while manifests().is_empty() && started.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().expect("kill").success());
    let o = child.wait_with_output().expect("mpirun ends");
    let v = summary(&out);
    let status = v["status"].as_str().expect("status");
    assert!(status.starts_with("interrupted at t = "), "{status}; {}", text(&o));
    let time = v["run"]["simulated_time"].as_f64().expect("time");
    assert!(time < 0.3, "stopped before the end: {time}");
    // Both ranks wrote their piece of one checkpoint at the stop, and rank 0 its manifest.
    let stem = out.join("checkpoints").join(format!("t_{time:.9}"));
    for end in [".mpi.json", "_r0.ckpt", "_r1.ckpt"] {
        let f = format!("{}{end}", stem.display());
        assert!(Path::new(&f).exists(), "{f}; {:?}", manifests());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

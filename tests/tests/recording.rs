//! Rerun recordings, read back with Rerun's own decoder (`re_log_encoding`, what
//! the `rerun` crate's rrd support is built on): the entities are there, one row
//! per frame, and the logged reaction force is `history.csv`'s at the same times.

#[path = "support/rrd.rs"]
mod rrd;

use re_chunk::{Chunk, TimelineName};
use rrd::chunks;
use std::collections::BTreeMap;
use tests::{cli, read_csv, temp_dir};

/// `(sim_time in s, value)` of a scalar series entity, time-ordered.
fn series(chunks: &[Chunk], entity: &str) -> Vec<(f64, f64)> {
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let mut out = Vec::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let Some(times) = c.timelines().get(&TimelineName::from("sim_time")) else { continue };
        let values: Vec<f64> = c.iter_slices::<f64>(scalars).map(|s| s[0]).collect();
        for (t, v) in times.times_raw().iter().zip(values) {
            out.push((*t as f64 * 1e-9, v));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// One recorded plate run shared by the tests: `(recording, output folder)`.
fn plate_run() -> &'static (std::path::PathBuf, std::path::PathBuf) {
    static RUN: std::sync::OnceLock<(std::path::PathBuf, std::path::PathBuf)> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let dir = temp_dir("recording_plate");
        let rrd = dir.join("plate.rrd");
        let out = dir.join("run");
        // Past the first enrichment and crack (28.4 ms) so particles and cracks are logged.
        cli(&[
            "run",
            "notched_plate",
            "--end-time",
            "0.031",
            "--out",
            out.to_str().expect("utf-8"),
            "--vtk-every",
            "0",
            "--quiet",
            "--rerun-save",
            rrd.to_str().expect("utf-8"),
        ])
        .expect("runs");
        assert!(!dir.join("plate.rrd.partial").exists(), "the temporary name is gone");
        (rrd, out)
    })
}

#[test]
fn a_recording_holds_every_frame_and_the_history_s_forces() {
    let (rrd, out) = plate_run();
    let chunks = chunks(rrd);
    let mut rows: BTreeMap<String, usize> = BTreeMap::new();
    for c in &chunks {
        *rows.entry(c.entity_path().to_string()).or_default() += c.num_rows();
    }
    let (header, history) = read_csv(&out.join("history.csv"));
    let frames = history.len();
    for e in [
        "/body/particles",
        "/plots/energy/kinetic",
        "/plots/energy/internal",
        "/plots/energy/external",
        "/plots/counts/enriched",
        "/plots/counts/particles",
        "/plots/counts/crack_triangles",
        "/plots/crack/area",
        "/plots/crack/tip_speed",
        "/plots/reaction_force/bottom",
        "/plots/reaction_force/top",
    ] {
        let n = rows.get(e).copied().unwrap_or(0);
        // One row per frame, plus the static series style where there is one.
        assert!(n == frames || n == frames + 1, "{e}: {n} rows for {frames} frames; entities: {rows:?}");
    }
    assert_eq!(rows.get("/body/surface").copied(), Some(frames), "one row per frame: {rows:?}");
    assert!(rows.contains_key("/scenario") && rows.contains_key("/info"));
    assert!(rows.keys().any(|k| k.starts_with("/cracks/")), "a crack is logged: {rows:?}");

    let t = header.iter().position(|h| h == "time").expect("time column");
    for (set, col) in [("bottom", "reaction_bottom_y"), ("top", "reaction_top_y")] {
        let c = header.iter().position(|h| h == col).expect("column");
        let logged = series(&chunks, &format!("/plots/reaction_force/{set}"));
        assert_eq!(logged.len(), frames, "{set}");
        for (row, (time, value)) in history.iter().zip(&logged) {
            // The sim_time timeline is a duration in whole nanoseconds.
            assert!((row[t] - time).abs() <= 0.51e-9, "{set}: time {time} vs {}", row[t]);
            let scale = row[c].abs().max(1.0);
            assert!((row[c] - value).abs() <= 1e-12 * scale, "{set} at t = {time}: {value} vs {}", row[c]);
        }
    }
    // Every field of the views, per vertex and per particle, under its name.
    for entity in ["/body/surface", "/body/particles"] {
        let names: std::collections::BTreeSet<String> = chunks
            .iter()
            .filter(|c| c.entity_path().to_string() == entity)
            .flat_map(|c| c.components_identifiers().map(|i| i.to_string()).collect::<Vec<_>>())
            .collect();
        for f in solver::Field::ALL {
            assert!(names.contains(f.name()), "{entity} has {}: {names:?}", f.name());
        }
    }
    // The crack series are the history's.
    for (entity, column) in [("/plots/crack/area", "crack_area"), ("/plots/crack/tip_speed", "tip_speed")] {
        let c = header.iter().position(|h| h == column).expect("column");
        let logged = series(&chunks, entity);
        assert_eq!(logged.iter().map(|p| p.1).collect::<Vec<_>>(), history.iter().map(|r| r[c]).collect::<Vec<_>>());
        assert!(logged.last().is_some_and(|p| p.1 > 0.0), "{entity}: the crack has grown by 31 ms");
    }
    let counts = series(&chunks, "/plots/counts/enriched");
    let enriched = header.iter().position(|h| h == "enriched_elements").expect("column");
    assert_eq!(counts.last().map(|p| p.1), history.last().map(|r| r[enriched]));
}

#[test]
fn a_bad_save_path_fails_before_running_and_leaves_nothing() {
    let dir = temp_dir("recording_bad");
    let rrd = dir.join("no/such/folder/x.rrd");
    let e = cli(&[
        "run",
        "tension_bar",
        "--out",
        dir.join("run").to_str().expect("utf-8"),
        "--quiet",
        "--rerun-save",
        rrd.to_str().expect("utf-8"),
    ])
    .expect_err("cannot write there");
    assert!(format!("{e:#}").contains("x.rrd"), "{e:#}");
    assert!(!dir.join("run/history.csv").exists(), "nothing ran");
    let e = cli(&[
        "run",
        "tension_bar",
        "--out",
        dir.join("two").to_str().expect("utf-8"),
        "--rerun-save",
        dir.join("a.rrd").to_str().expect("utf-8"),
        "--rerun-spawn",
    ])
    .expect_err("two sinks");
    assert!(format!("{e:#}").contains("--rerun-save"), "{e:#}");
    assert!(!dir.join("a.rrd").exists() && !dir.join("a.rrd.partial").exists());
    assert!(!dir.join("two/history.csv").exists(), "nothing ran");
}

#[test]
fn rerun_s_own_tools_verify_the_recording() {
    let venv = tests::rerun_sdk();
    let (rrd, out) = plate_run();
    let verify = std::process::Command::new(venv.join("bin/rerun"))
        .args(["rrd", "verify"])
        .arg(rrd)
        .output()
        .expect("rerun runs");
    let said = format!("{}{}", String::from_utf8_lossy(&verify.stdout), String::from_utf8_lossy(&verify.stderr));
    println!("rerun rrd verify:\n{said}");
    // It exits 0 even on garbage: the verdict is the line.
    assert!(verify.status.success() && said.contains("1 file verified"), "{said}");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/rerun/check_recording.py");
    let check = std::process::Command::new(venv.join("bin/python"))
        .arg(script)
        .arg(rrd)
        .arg(out.join("history.csv"))
        .output()
        .expect("python runs");
    let said = format!("{}{}", String::from_utf8_lossy(&check.stdout), String::from_utf8_lossy(&check.stderr));
    println!("check_recording.py:\n{said}");
    assert!(check.status.success(), "{said}");
}

#[test]
fn rerun_verify_rejects_a_file_that_is_not_a_recording() {
    let venv = tests::rerun_sdk();
    let bad = temp_dir("recording_garbage").join("garbage.rrd");
    std::fs::write(&bad, b"not a recording at all").expect("written");
    let verify =
        std::process::Command::new(venv.join("bin/rerun")).args(["rrd", "verify"]).arg(&bad).output().expect("runs");
    let said = format!("{}{}", String::from_utf8_lossy(&verify.stdout), String::from_utf8_lossy(&verify.stderr));
    assert!(!said.contains("1 file verified"), "{said}");
}

#[test]
fn the_python_sdk_is_the_crate_s_version() {
    let lock = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.lock")).expect("Cargo.lock");
    let at = lock.find("name = \"rerun\"\n").expect("rerun in Cargo.lock");
    let version = lock[at..].lines().nth(1).expect("version line");
    assert_eq!(version, format!("version = \"{}\"", tests::RERUN_VERSION));
}

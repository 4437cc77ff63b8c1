//! Checkpoints and restarts (issue 18): a run resumed from a checkpoint takes
//! the same steps, bit for bit, as the run it was taken from; a file that is
//! not a checkpoint of this format, or is cut short or damaged, is refused
//! with the reason; a resume may change thresholds but not the model.

use solver::io::checkpoint::{self, FORMAT_VERSION};
use std::path::{Path, PathBuf};
use tests::{cli, temp_dir};

/// The one checkpoint file in `out/checkpoints`.
fn only_checkpoint(out: &Path) -> PathBuf {
    let files: Vec<PathBuf> = std::fs::read_dir(out.join("checkpoints"))
        .expect("checkpoints folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ckpt"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files[0].clone()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json")
}

fn history_lines(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("history.csv")).expect("history").lines().map(String::from).collect()
}

#[test]
fn the_plate_resumed_at_35_ms_ends_as_the_run_in_one_go() {
    let dir = temp_dir("ckpt-plate");
    let (whole, resumed) = (dir.join("whole"), dir.join("resumed"));
    let w = whole.to_str().expect("utf8");
    cli(&["run", "notched_plate", "--vtk-every", "0", "--quiet", "--out", w, "--checkpoint-every", "0.035"])
        .expect("runs");
    // The 35 ms checkpoint (the one at 70 ms is not written: the run ends there).
    let ckpt = only_checkpoint(&whole);
    let at = checkpoint::read(&ckpt).expect("reads").snapshot.time();
    // At the first step at or past 35 ms (subcycled, the plate's steps are up
    // to 0.72 ms long then).
    assert!((0.035..0.0358).contains(&at), "checkpoint at {at} s");
    let r = resumed.to_str().expect("utf8");
    cli(&["resume", ckpt.to_str().expect("utf8"), "--vtk-every", "0", "--quiet", "--out", r]).expect("resumes");
    let (a, b) = (summary(&whole), summary(&resumed));
    assert_eq!(a["run"]["state_digest"], b["run"]["state_digest"], "the same bits at 70 ms");
    for block in ["final", "cracks", "cracks_merged", "enrichment"] {
        assert_eq!(a[block], b[block], "{block}");
    }
    assert!(a["cracks"].as_array().is_some_and(|c| c.len() >= 2), "the plate cracks: {}", a["cracks"]);
    // history.csv: the units line and header, then the checkpoint's row and
    // every row after it, byte for byte.
    let (ha, hb) = (history_lines(&whole), history_lines(&resumed));
    assert_eq!(ha[..2], hb[..2]);
    let from = ha.iter().position(|l| *l == hb[2]).expect("the resumed run's first row is one of the run's");
    assert_eq!(ha[from..], hb[2..]);
    // A row a frame: after 35 ms every step (the hexahedra's 0.72 ms) is
    // longer than the output interval, 0.5 ms, so about 50 of them.
    assert!(hb.len() - 2 > 40, "{} rows after 35 ms", hb.len() - 2);
    // The resumed run's speed counts its own steps, not the ones before 35 ms.
    let steps_before = checkpoint::read(&ckpt).expect("reads").snapshot.state.step;
    let run = &b["run"];
    let (rate, wall) = (run["steps_per_second"].as_f64().expect("rate"), run["wall_time_s"].as_f64().expect("wall"));
    let steps = run["steps"].as_u64().expect("steps") - steps_before;
    assert!(((rate * wall) - steps as f64).abs() <= 1e-6 * steps as f64, "{rate} steps/s over {wall} s: {steps} steps");

    // A branch that changes nothing (a threshold set to its own value) is its parent.
    let same = dir.join("same");
    let threshold = format!(
        "crack.threshold={}",
        solver::scenario::load("notched_plate", &[]).expect("plate").scenario.crack.threshold
    );
    let s = same.to_str().expect("utf8");
    cli(&["resume", ckpt.to_str().expect("utf8"), "--set", &threshold, "--vtk-every", "0", "--quiet", "--out", s])
        .expect("resumes");
    assert_eq!(summary(&same)["run"]["state_digest"], a["run"]["state_digest"]);
    // One that changes the kink limit takes another path.
    let kink = dir.join("kink");
    let k = kink.to_str().expect("utf8");
    cli(&[
        "resume",
        ckpt.to_str().expect("utf8"),
        "--set",
        "crack.max_kink_deg=90",
        "--vtk-every",
        "0",
        "--quiet",
        "--out",
        k,
    ])
    .expect("resumes");
    assert_ne!(summary(&kink)["run"]["state_digest"], a["run"]["state_digest"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A checkpoint of the tension bar at about 1 ms (quick to make).
fn bar_checkpoint(dir: &Path) -> PathBuf {
    let out = dir.join("bar");
    let o = out.to_str().expect("utf8");
    cli(&[
        "run",
        "tension_bar",
        "--end-time",
        "2e-3",
        "--vtk-every",
        "0",
        "--quiet",
        "--out",
        o,
        "--checkpoint-every",
        "1e-3",
    ])
    .expect("runs");
    only_checkpoint(&out)
}

fn resume_error(ckpt: &Path, extra: &[&str], out: &Path) -> String {
    let mut args = vec!["resume", ckpt.to_str().expect("utf8"), "--quiet", "--out", out.to_str().expect("utf8")];
    args.extend_from_slice(extra);
    format!("{:#}", cli(&args).expect_err("refused"))
}

#[test]
fn damaged_truncated_and_foreign_checkpoints_are_refused_with_the_reason() {
    let dir = temp_dir("ckpt-bad");
    let good = bar_checkpoint(&dir);
    let bytes = std::fs::read(&good).expect("reads");
    let out = dir.join("out");
    let cases: [(&str, Vec<u8>, &str); 5] = [
        (
            "flipped",
            {
                let mut b = bytes.clone();
                let m = b.len() / 2;
                b[m] ^= 0x40;
                b
            },
            "checksum",
        ),
        ("truncated", bytes[..bytes.len() - 1000].to_vec(), "truncated"),
        (
            "version",
            {
                let mut b = bytes.clone();
                b[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
                b
            },
            "format version",
        ),
        ("foreign", b"# a scenario, not a checkpoint\nname = \"x\"\n".to_vec(), "not a spgcrack checkpoint"),
        (
            "trailing",
            {
                let mut b = bytes.clone();
                b.extend_from_slice(b"junk");
                b
            },
            "trailing",
        ),
    ];
    for (name, data, want) in cases {
        let path = dir.join(format!("{name}.ckpt"));
        std::fs::write(&path, data).expect("writes");
        let e = resume_error(&path, &[], &out);
        assert!(e.contains(want) && e.contains(&format!("{name}.ckpt")), "{name}: {e}");
    }
    assert!(!out.exists(), "no output folder for a refused checkpoint");
    // A checkpoint whose mesh is not the model's (a mesh file changed since).
    let mut c = checkpoint::read(&good).expect("reads");
    c.mesh_digest ^= 1;
    let other = dir.join("other-mesh.ckpt");
    checkpoint::write(&other, &c).expect("writes");
    let e = resume_error(&other, &[], &out);
    assert!(e.contains("is not the one the checkpoint was taken on"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resume_may_change_thresholds_but_not_the_model() {
    let dir = temp_dir("ckpt-set");
    let ckpt = bar_checkpoint(&dir);
    let out = dir.join("out");
    for key in ["material.yield_stress=300e6", "time.cfl=0.5", "enrichment.particles_per_axis=2", "mesh.cells=[10,2,2]"]
    {
        let e = resume_error(&ckpt, &["--set", key], &out);
        let name = key.split('=').next().unwrap_or_default();
        assert!(e.contains(name) && e.contains("cannot change on resume"), "{key}: {e}");
    }
    // An end time before the checkpoint is refused; a later one runs on.
    let e = resume_error(&ckpt, &["--end-time", "5e-4"], &out);
    assert!(e.contains("at or past the end time"), "{e}");
    let o = out.to_str().expect("utf8");
    cli(&[
        "resume",
        ckpt.to_str().expect("utf8"),
        "--set",
        "enrichment.adapt_threshold=0.003",
        "--end-time",
        "3e-3",
        "--quiet",
        "--vtk-every",
        "0",
        "--out",
        o,
    ])
    .expect("resumes");
    let s = summary(&out);
    assert_eq!(s["run"]["simulated_time"].as_f64(), Some(3e-3), "the new end time is landed on: {s}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The explorer's Open... takes a `.ckpt`: its session continues the run from
/// the checkpoint, bit for bit.
#[test]
fn a_session_opened_on_a_checkpoint_continues_the_run() {
    use spgcrack::session::{Budget, Command, Session, Source};
    let dir = temp_dir("ckpt-session");
    let whole = dir.join("whole");
    let w = whole.to_str().expect("utf8");
    cli(&["run", "notched_plate", "--vtk-every", "0", "--quiet", "--out", w, "--checkpoint-every", "0.05"])
        .expect("runs");
    let ckpt = only_checkpoint(&whole);
    let source = Source::resolve(ckpt.to_str().expect("utf8")).expect("a checkpoint opens");
    assert!(source.checkpoint.is_some() && source.origin.contains("notched_plate"), "{}", source.origin);
    let mut s = Session::new(&source, &[], Some(2)).expect("session");
    assert!(s.simulation().state.time >= 0.05, "starts at the checkpoint");
    s.apply(Command::Run);
    while s.is_running() {
        s.advance(Budget::Steps(100));
    }
    let digest = format!("{:016x}", s.simulation().state_digest());
    assert_eq!(summary(&whole)["run"]["state_digest"], digest.as_str());
    // The model cannot change under a checkpoint.
    let e = Session::new(&source, &["material.yield_stress=300e6".into()], Some(1)).err().expect("refused");
    assert!(e.contains("cannot change on resume"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

//! Rewind and branch in a session (issue 18): the session keeps snapshots of
//! its run under a memory budget; a branch from one that changes nothing is the
//! parent bit for bit, and a branch with another kink limit equals
//! `spgcrack resume` of the same snapshot with that `--set`.

use spgcrack::session::{Budget, Command, Session, Source, Thresholds};
use tests::{cli, temp_dir};

fn plate() -> Session {
    let source = Source::builtin("notched_plate").expect("built-in");
    Session::new(&source, &[], Some(2)).expect("plate session")
}

/// Runs to the scenario's end (or to `until`, s).
fn run(s: &mut Session, until: f64) {
    s.apply(Command::Run);
    // A few steps at a time: subcycled, the plate's steps are 0.25 to 0.56 ms.
    while s.is_running() && s.simulation().state.time < until {
        s.advance(Budget::Steps(2));
    }
    s.apply(Command::Pause);
}

#[test]
fn a_branch_that_changes_nothing_is_its_parent_and_one_that_does_is_a_resume_of_it() {
    let dir = temp_dir("branch");
    let mut straight = plate();
    run(&mut straight, f64::INFINITY);
    let parent_digest = straight.simulation().state_digest();

    let mut s = plate();
    s.set_timeline(Some(0.01), 512 << 20);
    run(&mut s, 0.040);
    assert!(s.simulation().state.time >= 0.040);
    let times = s.timeline().times();
    assert_eq!(times.len(), 5, "snapshots at 0, 10, 20, 30, 40 ms: {times:?}");

    // Back to 30 ms, nothing changed, on to the end: the parent's bits.
    s.apply(Command::Branch { at: 0.0305, thresholds: None });
    let u = s.update();
    let b = u.branched.expect("the update says where the branch starts");
    let at = b.at;
    // The snapshot is the first step at or past 30 ms.
    assert!((0.030..0.0306).contains(&at), "branch at {at}");
    assert_eq!(b.name, format!("unchanged @ {:.1} ms", at * 1e3));
    assert_eq!(u.rows.len(), 1, "one row: the branch point");
    assert_eq!(u.rows[0][0], at);
    let ckpt = dir.join("branch.ckpt");
    s.apply(Command::SaveCheckpoint(ckpt.clone()));
    run(&mut s, f64::INFINITY);
    assert_eq!(s.simulation().state_digest(), parent_digest, "a branch that changes nothing");

    // Again from 30 ms with the kink limit at 90 degrees: another crack path,
    // the same one `spgcrack resume --set crack.max_kink_deg=90` takes.
    let kink90 = Thresholds { kink_deg: 90.0, ..Thresholds::of(&s.simulation().params) };
    s.apply(Command::Branch { at: 0.0305, thresholds: Some(kink90) });
    assert_eq!(s.update().branched.map(|b| b.name), Some(format!("kink 90 @ {:.1} ms", at * 1e3)));
    run(&mut s, f64::INFINITY);
    let kinked = s.simulation().state_digest();
    assert_ne!(kinked, parent_digest);
    let out = dir.join("resumed");
    let (c, o) = (ckpt.to_str().expect("utf8"), out.to_str().expect("utf8"));
    cli(&["resume", c, "--set", "crack.max_kink_deg=90", "--quiet", "--vtk-every", "0", "--out", o]).expect("resumes");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    let resumed = summary["run"]["state_digest"].as_str().expect("digest");
    assert_eq!(u64::from_str_radix(resumed, 16).expect("hex"), kinked, "the branch is the resume");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_timeline_stays_within_its_budget_and_spread_over_the_run() {
    let mut s = plate();
    // A snapshot every 0.5 ms (140 over the run) within 60 MB: the plate's are
    // 0.4 to 12 MB, so most must go.
    let budget = 60 << 20;
    s.set_timeline(Some(5e-4), budget);
    s.apply(Command::Run);
    let mut most = 0;
    while s.is_running() {
        s.advance(Budget::Steps(20));
        most = most.max(s.timeline().bytes());
    }
    assert!(most <= budget, "{most} B held at most, budget {budget} B");
    let times = s.timeline().times();
    let end = s.simulation().state.time;
    assert_eq!(times.first().copied(), Some(0.0), "the start stays: {times:?}");
    assert!(*times.last().expect("some") > end - 1e-3, "the newest stays: {times:?}");
    assert!(times.len() >= 3, "{times:?}");
    // Spread: no gap wider than half the run.
    let widest = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(widest < 0.5 * end, "gaps up to {widest} s: {times:?}");
    // A restart keeps the interval and budget set (`explore --snapshot-every`).
    let source = Source::builtin("notched_plate").expect("built-in");
    s.apply(Command::Restart { source, overrides: Vec::new(), run: false });
    assert_eq!((s.timeline().interval, s.timeline().budget), (5e-4, budget));
    assert_eq!(s.timeline().times(), [0.0], "a new run, a new timeline");
}

/// The explorer, driven through kittest as a user would: run the plate to
/// 40 ms, scrub the timeline back to 31 ms (the frames shown, at once), set
/// the kink limit to 90 degrees, branch from the 30 ms snapshot, run to the
/// end. The branch's last history row equals `spgcrack resume` of that
/// snapshot with `--set crack.max_kink_deg=90`; the parent's history is still
/// drawn, and the branch list switches the view back to it.
#[test]
fn the_explorer_scrubs_back_branches_and_switches_between_branches() {
    use egui_kittest::kittest::Queryable;
    use spgcrack::explorer::Explorer;

    // A fixed folder: the status line shows the checkpoint's path, and the
    // snapshot below must not change with the process id.
    let dir = std::env::temp_dir().join("spgcrack-test-explorer-branch");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("folder");
    let source = Source::builtin("notched_plate").expect("built-in");
    let mut session = Session::new(&source, &[], Some(2)).expect("plate");
    session.set_timeline(Some(0.01), 512 << 20);
    session.apply(Command::Run);
    let mut harness = tests::explorer_harness(source, session, 3);
    let time = |h: &egui_kittest::Harness<Explorer>| h.state().frame().map_or(0.0, |f| f.time);
    while time(&harness) < 0.040 {
        harness.step();
    }
    harness.get_by_label("Pause").click();
    harness.step();
    let parent_rows = harness.state().history.rows().len();
    let (live_step, paused_at) = harness.state().frame().map(|f| (f.step, f.time)).expect("frame");

    // Scrub back to 31 ms: an earlier frame is shown at once (the newest kept
    // at or before it: one came every 3 steps, about 1.5 ms), the run stays.
    let slider = egui_kittest::kittest::By::new().label("shown (ms)").role(egui::accesskit::Role::Slider);
    harness.get(slider).set_value_accesskit(31.0);
    harness.step();
    harness.step();
    let app = harness.state();
    let shown = app.shown_frame().expect("a frame").time;
    assert!((0.029..=0.031).contains(&shown), "the frame at or before 31 ms: {shown}");
    assert!(app.is_looking_back());
    assert_eq!(app.frame().expect("frame").step, live_step, "scrubbing recomputes nothing");
    harness.get_by_label_contains(&format!("viewing  t = {:.3} / 70.0 ms", shown * 1e3));

    // Kink limit 90, branch from the newest snapshot before 31 ms: 30 ms.
    harness.state_mut().params.max_kink_deg = 90.0;
    harness.step();
    // The snapshot at the first step at or past 30 ms.
    harness.get_by_label_contains("Branch from 30.").click();
    harness.step();
    harness.step();
    let h = &harness.state().history;
    let names: Vec<&str> = h.branches.iter().map(|b| b.name.as_str()).collect();
    let at = h.rows().last().expect("rows")[0];
    assert_eq!(names, ["main".to_string(), format!("kink 90 @ {:.1} ms", at * 1e3)]);
    assert_eq!((h.live, h.viewed), (1, 1));
    assert!((0.030..0.0306).contains(&at), "the branch starts at the 30 ms snapshot: {at}");
    assert!(
        h.parent_rows().len() > 10 && h.rows().len() + h.parent_rows().len() >= parent_rows,
        "the parent's rows are kept"
    );
    assert!(!harness.state().is_looking_back(), "the view follows the new branch");
    let ckpt = dir.join("at30.ckpt");
    harness.state_mut().send(Command::SaveCheckpoint(ckpt.clone()));
    harness.step();
    harness.get_by_label("Run").click();
    while !harness.state().status().is_some_and(|s| s.finished) {
        harness.step();
    }
    harness.step();
    harness.snapshot_options(
        "explorer_branched",
        &egui_kittest::SnapshotOptions::new()
            .output_path(concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"))
            .threshold(0.6)
            .max_failed_pixels(20),
    );
    let last = harness.state().frame().expect("frame").history.clone();

    // The branch list shows main again: its rows, its newest frame (where it paused).
    harness.get_by_label("Branch").click();
    harness.step();
    harness.step();
    harness.get_by_label("main").click();
    harness.step();
    let app = harness.state();
    assert_eq!(app.history.viewed, 0);
    assert!(app.is_looking_back());
    assert_eq!(app.history.rows().len(), parent_rows, "main's rows as they were");
    let main_end = app.shown_frame().expect("frame").time;
    assert_eq!(main_end, paused_at, "main's newest frame");
    assert_eq!(app.frame().expect("frame").history, last, "the run is still the branch's");

    let out = dir.join("resumed");
    let (c, o) = (ckpt.to_str().expect("utf8"), out.to_str().expect("utf8"));
    cli(&["resume", c, "--set", "crack.max_kink_deg=90", "--quiet", "--vtk-every", "0", "--out", o]).expect("resumes");
    let (_, resumed) = tests::read_csv(&out.join("history.csv"));
    let end = resumed.last().expect("rows");
    assert_eq!(end.len(), last.len());
    for (i, (a, b)) in end.iter().zip(&last).enumerate() {
        assert!(a == b || (a.is_nan() && b.is_nan()), "column {i}: resume {a:e}, explorer branch {b:e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

//! Rewind and branch in a session (issue 18): the session keeps snapshots of
//! its run under a memory budget; a branch from one that changes nothing is the
//! parent bit for bit, and a branch with another kink limit equals
//! `spgcrack resume` of the same snapshot with that `--set`.

use spgcrack::session::{Budget, Command, Session, Source};
use tests::{cli, temp_dir};

fn plate() -> Session {
    let source = Source::builtin("notched_plate").expect("built-in");
    Session::new(&source, &[], Some(2)).expect("plate session")
}

/// Runs to the scenario's end (or to `until`, s).
fn run(s: &mut Session, until: f64) {
    s.apply(Command::Run);
    while s.is_running() && s.simulation().state.time < until {
        s.advance(Budget::Steps(40));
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
    s.set_timeline(0.01, 512 << 20);
    run(&mut s, 0.040);
    assert!(s.simulation().state.time >= 0.040);
    let times = s.timeline().times();
    assert_eq!(times.len(), 5, "snapshots at 0, 10, 20, 30, 40 ms: {times:?}");

    // Back to 30 ms, nothing changed, on to the end: the parent's bits.
    s.apply(Command::Branch(0.0305));
    let u = s.update();
    let at = u.branched.expect("the update says where the branch starts");
    assert!((0.030..0.0302).contains(&at), "branch at {at}");
    assert_eq!(u.rows.len(), 1, "one row: the branch point");
    assert_eq!(u.rows[0][0], at);
    let ckpt = dir.join("branch.ckpt");
    s.apply(Command::SaveCheckpoint(ckpt.clone()));
    run(&mut s, f64::INFINITY);
    assert_eq!(s.simulation().state_digest(), parent_digest, "a branch that changes nothing");

    // Again from 30 ms with the kink limit at 90 degrees: another crack path,
    // the same one `spgcrack resume --set crack.max_kink_deg=90` takes.
    s.apply(Command::Branch(0.0305));
    let p = s.simulation().params.clone();
    s.apply(Command::SetThresholds { adapt: p.enrichment.adapt_threshold, crack: p.crack.threshold, kink_deg: 90.0 });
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
    s.set_timeline(5e-4, budget);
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
}

//! The step sequence is a function of the scenario alone (METHOD.md section 6):
//! output intervals, the explorer's session and its budgets, where a caller
//! stops, and a Rerun recording observe a run and never change it, bit for bit.

use solver::Simulation;
use spgcrack::session::{Budget, Command, Session, Source};
use std::time::Duration;
use tests::{cli, read_csv, temp_dir};

fn summary(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("json")
}

/// The plate's run to its end (70 ms), straight through.
fn plate_headless() -> Simulation {
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let mut sim = tests::simulation(&loaded, Some(2));
    sim.advance_to(loaded.scenario.time.end_time, |_| {}).expect("runs");
    sim
}

fn assert_same_state(a: &Simulation, b: &Simulation, what: &str) {
    assert_eq!(a.state.step, b.state.step, "{what}: steps");
    assert_eq!(a.state.time.to_bits(), b.state.time.to_bits(), "{what}: time");
    let bits = |s: &Simulation| s.state.u.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(bits(a) == bits(b), "{what}: displacements differ");
    let vbits = |s: &Simulation| s.state.v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(vbits(a) == vbits(b), "{what}: velocities differ");
    assert_eq!(a.state.cracks, b.state.cracks, "{what}: cracks");
    assert_eq!(a.state_digest(), b.state_digest(), "{what}: digest");
}

#[test]
fn the_output_interval_does_not_change_the_plate_run() {
    let root = temp_dir("step-sequence-interval");
    let mut runs = Vec::new();
    for interval in ["0.25e-3", "0.5e-3", "0.7e-3", "1.0e-3"] {
        let out = root.join(interval);
        let set = format!("output.interval={interval}");
        cli(&["run", "notched_plate", "--set", &set, "--out", out.to_str().expect("utf8"), "--quiet"]).expect("runs");
        let s = summary(&out);
        let (header, rows) = read_csv(&out.join("history.csv"));
        let (time, dt) = (0, header.iter().position(|h| h == "dt").expect("dt column"));
        let step = interval.parse::<f64>().expect("number");
        // Every frame but the first and the last is the first step at or past a
        // multiple of the interval: one lies in (t - dt, t].
        for r in &rows[1..rows.len() - 1] {
            let (t, dt) = (r[time], r[dt]);
            assert!((t / step).floor() * step > t - dt, "{interval}: a frame at {t} s after a {dt} s step");
        }
        assert_eq!(rows.last().expect("rows")[time], 0.07, "{interval}: the end time is landed on");
        eprintln!(
            "interval {interval}: {} frames, {} steps, digest {}, {} cracks",
            rows.len(),
            s["run"]["steps"],
            s["run"]["state_digest"],
            s["cracks"].as_array().map_or(0, Vec::len)
        );
        runs.push(s);
    }
    let first = &runs[0];
    assert!(first["cracks"].as_array().is_some_and(|c| c.len() == 2), "the plate cracks at both notches");
    for s in &runs[1..] {
        assert_eq!(s["run"]["state_digest"], first["run"]["state_digest"], "final states differ");
        assert_eq!(s["run"]["steps"], first["run"]["steps"]);
        assert_eq!(s["cracks"], first["cracks"], "cracks differ");
        assert_eq!(s["final"], first["final"], "energies or reactions differ");
    }
}

#[test]
fn where_and_how_often_a_caller_stops_does_not_change_the_run() {
    let straight = plate_headless();
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let end = loaded.scenario.time.end_time;
    // Odd intermediate targets, some shorter than a step, some far apart.
    let mut stops = tests::simulation(&loaded, Some(1));
    let mut t = 0.0;
    let mut k = 0u32;
    while stops.state.time < end {
        k += 1;
        t += 1e-5 * (1 + (k * 7919) % 97) as f64;
        stops.advance_to(t.min(end), |_| {}).expect("runs");
    }
    assert_same_state(&straight, &stops, "advance_to with odd targets on 1 thread");
    let mut steps = tests::simulation(&loaded, Some(2));
    while steps.state.time < end {
        steps.step().expect("steps");
    }
    assert_same_state(&straight, &steps, "step() to the end");
}

#[test]
fn the_explorer_session_with_any_budget_gives_the_headless_run() {
    let straight = plate_headless();
    let plate = Source::builtin("notched_plate").expect("built-in");
    let budgets = [
        Budget::Steps(3),
        Budget::Steps(41),
        Budget::Wall(Duration::from_millis(16)), // the native solver thread's slice
        Budget::WallOrSteps(Duration::from_millis(8), 20), // the browser's frame
    ];
    for (i, budget) in budgets.into_iter().enumerate() {
        let mut s = Session::new(&plate, &[], Some(2)).expect("builds");
        s.apply(Command::Run);
        let mut calls = 0u32;
        while s.is_running() {
            s.advance(budget);
            calls += 1;
            // What the UI does between calls: take a frame; now and then pause,
            // single-step and run on, as a user would.
            let _ = s.update();
            if i == 0 && calls.is_multiple_of(50) {
                s.apply(Command::Pause);
                s.advance(budget);
                s.apply(Command::Step);
                s.apply(Command::Step);
                s.apply(Command::Run);
            }
        }
        assert!(s.update().status.finished, "{budget:?}: the session finished");
        assert_same_state(&straight, s.simulation(), &format!("session with {budget:?}, {calls} calls"));
    }
}

#[test]
fn a_recorded_run_is_the_unrecorded_run() {
    let root = temp_dir("step-sequence-recording");
    let (plain, recorded) = (root.join("plain"), root.join("recorded"));
    let rrd = root.join("plate.rrd");
    for (out, record) in [(&plain, false), (&recorded, true)] {
        let mut args =
            vec!["run", "notched_plate", "--end-time", "0.04", "--out", out.to_str().expect("utf8"), "--quiet"];
        if record {
            args.extend(["--rerun-save", rrd.to_str().expect("utf8")]);
        }
        cli(&args).expect("runs");
    }
    assert!(std::fs::metadata(&rrd).expect("recording written").len() > 10_000);
    let (a, b) = (summary(&plain), summary(&recorded));
    assert!(!a["cracks"].as_array().expect("cracks").is_empty(), "the plate has cracked by 40 ms");
    assert_eq!(a["run"]["state_digest"], b["run"]["state_digest"]);
    assert_eq!(a["cracks"], b["cracks"]);
    assert_eq!(std::fs::read(plain.join("history.csv")).ok(), std::fs::read(recorded.join("history.csv")).ok());
}

//! The explorer's logic without rendering: frames reflect the solver's state,
//! commands reach the solver (inline and over the solver thread), a restart with
//! new parameters takes effect, errors come back as messages.

use egui_kittest::kittest::{NodeT, Queryable};
use solver::{Frame, FrameBuilder, Simulation, history_values};
use spgcrack::explorer::{Driver, Explorer, Params};
use spgcrack::session::solver_thread::SolverThread;
use spgcrack::session::{Budget, Command, Session, Source, Thresholds, Update};
use std::time::{Duration, Instant};

fn plate() -> Source {
    Source::builtin("notched_plate").expect("built-in")
}

fn bar() -> Source {
    Source::builtin("tension_bar").expect("built-in")
}

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|c| c as f32)
}

#[test]
fn a_frame_is_the_solver_state_in_f32() {
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let mut sim = Simulation::new(&loaded, Some(1)).expect("builds");
    for _ in 0..5 {
        sim.step().expect("steps");
    }
    // An element near each notch tip enriched, and a crack cut across one of them.
    let e = sim.model.mesh.elements.len() / 2;
    sim.enrich_element(e).expect("enriches");
    let c = sim.model.mesh.element_coords(e);
    let centre = [0, 1, 2].map(|k| c.iter().map(|p| p[k]).sum::<f64>() / 8.0);
    sim.cut_with_plane(None, e, centre, [0.0, 1.0, 0.0]).expect("cuts");
    for _ in 0..3 {
        sim.step().expect("steps");
    }
    let mut builder = FrameBuilder::new(&sim);
    let f = builder.capture(&sim);
    assert_eq!(f.time, sim.state.time);
    assert_eq!(f.step, sim.state.step);
    assert_eq!(f.displacement, sim.state.u.iter().map(|&u| f32x3(u)).collect::<Vec<_>>());
    assert_eq!(f.history, history_values(&sim));
    assert_eq!(f.enriched_elements(), sim.enriched_elements());
    assert_eq!(f.particles.reference.len(), sim.particle_count());
    let parts = sim.particles();
    for (i, (x, eps, group)) in parts.iter().enumerate() {
        let p = &f.particles;
        let moved: [f32; 3] = std::array::from_fn(|k| p.reference[i][k] + p.displacement[i][k]);
        for k in 0..3 {
            assert!((moved[k] - x[k] as f32).abs() <= 1e-4 * x[k].abs().max(1.0) as f32, "particle {i}");
        }
        assert_eq!(p.plastic_strain[i], *eps as f32);
        assert_eq!(p.element[i] + 1, *group);
    }
    for el in 0..sim.model.mesh.elements.len() {
        assert_eq!(f.element_strain[el], sim.element_damage(el) as f32);
    }
    // The crack faces: as the solver's deformed faces, cached stencils or not.
    let faces = sim.deformed_crack_faces();
    assert!(!faces.is_empty());
    assert_eq!(f.crack_triangles(), faces.len());
    let crack = &f.cracks[0];
    for (t, (_, plus, minus)) in faces.iter().enumerate() {
        for k in 0..3 {
            for j in 0..3 {
                let r = crack.reference[3 * t + k][j];
                let tol = 1e-4 * r.abs().max(1.0);
                assert!((r + crack.displacement_plus[3 * t + k][j] - plus[k][j] as f32).abs() <= tol);
                assert!((r + crack.displacement_minus[3 * t + k][j] - minus[k][j] as f32).abs() <= tol);
            }
        }
    }
    // A second capture after more steps reuses the stencils and still matches a fresh one.
    sim.step().expect("steps");
    let cached = builder.capture(&sim);
    let fresh = Frame::capture(&sim);
    assert_eq!(cached.cracks, fresh.cracks);
    assert_eq!(cached.displacement, fresh.displacement);
    // A structural change (a second element cut): only its triangles are new, and
    // the incrementally updated frame still equals a fresh one.
    let e2 = e + 1;
    let c2 = sim.model.mesh.element_coords(e2);
    let centre2 = [0, 1, 2].map(|k| c2.iter().map(|p| p[k]).sum::<f64>() / 8.0);
    sim.cut_with_plane(Some(0), e2, centre2, [0.0, 1.0, 0.0]).expect("cuts");
    sim.step().expect("steps");
    let cached = builder.capture(&sim);
    let fresh = Frame::capture(&sim);
    assert!(cached.crack_triangles() > f.crack_triangles(), "the second cut added triangles");
    assert_eq!(cached.cracks, fresh.cracks);
}

#[test]
fn inline_commands_run_pause_step_and_change_thresholds() {
    let mut s = Session::new(&bar(), &[], Some(1)).expect("builds");
    assert!(s.advance(Budget::Steps(10)), "the first call publishes the initial state");
    assert_eq!(s.simulation().state.step, 0, "paused at start");
    s.apply(Command::Run);
    s.advance(Budget::Steps(7));
    assert_eq!(s.simulation().state.step, 7);
    s.apply(Command::Pause);
    assert!(!s.is_running());
    s.advance(Budget::Steps(7));
    assert_eq!(s.simulation().state.step, 7);
    s.apply(Command::Step);
    assert_eq!(s.simulation().state.step, 8);
    // The browser's budget: a step cap however much time is left.
    s.apply(Command::Run);
    s.advance(Budget::WallOrSteps(Duration::from_secs(3600), 4));
    assert_eq!(s.simulation().state.step, 12);
    s.apply(Command::Pause);
    s.apply(Command::SetThresholds(Thresholds { adapt: 0.002, crack: 0.01, kink_deg: 10.0 }));
    assert_eq!(s.simulation().params.enrichment.adapt_threshold, 0.002);
    assert_eq!(s.simulation().params.crack.threshold, 0.01);
    assert_eq!(s.simulation().params.crack.max_kink_deg, 10.0);
    assert_eq!(s.update().status.thresholds, (0.002, 0.01));
    // Not allowed: crack below adaptivity. Refused with a message naming the parameter.
    s.apply(Command::SetThresholds(Thresholds { adapt: 0.02, crack: 0.01, kink_deg: 10.0 }));
    assert_eq!(s.simulation().params.enrichment.adapt_threshold, 0.002);
    let err = s.update().status.error.expect("an error");
    assert!(err.contains("adapt_threshold"), "{err}");
    s.apply(Command::SetThresholds(Thresholds { adapt: 0.002, crack: 0.01, kink_deg: 120.0 }));
    assert_eq!(s.simulation().params.crack.max_kink_deg, 10.0);
    let err = s.update().status.error.expect("an error");
    assert!(err.contains("max_kink_deg") && err.contains("[0, 90]"), "{err}");
}

#[test]
fn rows_are_recorded_at_the_plot_interval_and_none_are_lost_when_updates_merge() {
    let mut s = Session::new(&plate(), &[], Some(1)).expect("builds");
    let mut first = s.update();
    assert!(first.restarted);
    assert_eq!(first.rows.len(), 1, "the initial row");
    s.apply(Command::Run);
    s.advance(Budget::Steps(10));
    let second = s.update();
    s.advance(Budget::Steps(10));
    let third = s.update();
    let n = second.rows.len() + third.rows.len();
    assert!(n >= 10, "the plate's steps are longer than the row interval: a row per step, got {n}");
    first.merge(second);
    first.merge(third.clone());
    assert_eq!(first.rows.len(), 1 + n);
    assert_eq!(first.frame.step, 20);
    assert!(first.rows.windows(2).all(|w| w[1][0] > w[0][0]), "time order");
    assert_eq!(first.rows.last(), third.rows.last());
    assert!(first.restarted, "a merged restart stays a restart");
}

#[test]
fn a_restart_with_new_parameters_takes_effect_and_a_bad_one_keeps_the_run() {
    let mut s = Session::new(&bar(), &[], Some(1)).expect("builds");
    s.apply(Command::Run);
    s.advance(Budget::Steps(3));
    let overrides = vec!["material.yield_stress=3e8".to_string(), "enrichment.particles_per_axis=3".to_string()];
    s.apply(Command::Restart { source: bar(), overrides, run: false });
    assert_eq!(s.simulation().state.step, 0);
    assert_eq!(s.simulation().params.enrichment.particles_per_axis, 3);
    let u: Update = s.update();
    assert!(u.restarted);
    let text = solver::scenario::from_text(&u.status.text, "echo".into(), None, &[]).expect("echo parses");
    assert_eq!(text.scenario.material.yield_stress, 3e8);
    assert!(!u.status.running);

    s.apply(Command::Run);
    s.advance(Budget::Steps(2));
    let bad = Source {
        text: "name = 'x'\nunits = 'SI'\n".into(),
        origin: "bad.toml".into(),
        base_dir: None,
        mesh_text: None,
        checkpoint: None,
    };
    s.apply(Command::Restart { source: bad, overrides: Vec::new(), run: true });
    assert_eq!(s.simulation().state.step, 2, "the old run goes on");
    let err = s.update().status.error.expect("reported");
    assert!(err.starts_with("bad.toml"), "{err}");
}

#[test]
fn an_export_writes_a_vtk_file_or_reports_why_not() {
    let dir = tests::temp_dir("explorer_export");
    let mut s = Session::new(&bar(), &[], Some(1)).expect("builds");
    let path = dir.join("state.vtu");
    s.apply(Command::ExportVtk(path.clone()));
    let text = std::fs::read_to_string(&path).expect("written");
    assert!(text.contains("<VTKFile") && text.contains("plastic_strain"));
    assert!(s.update().status.message.expect("said").contains("state.vtu"));
    s.apply(Command::ExportVtk(dir.join("no/such/folder/state.vtu")));
    assert!(s.update().status.error.is_some());
}

fn wait_for(thread: &SolverThread, what: &str, mut ok: impl FnMut(&Update) -> bool) -> Update {
    let start = Instant::now();
    let mut merged: Option<Update> = None;
    loop {
        if let Some(u) = thread.take() {
            match merged.as_mut() {
                Some(m) => m.merge(u),
                None => merged = Some(u),
            }
            if ok(merged.as_ref().expect("set")) {
                return merged.expect("set");
            }
        }
        assert!(start.elapsed() < Duration::from_secs(60), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn the_solver_thread_publishes_frames_and_obeys_commands() {
    let session = Session::new(&bar(), &[], Some(1)).expect("builds");
    let thread = SolverThread::spawn(session, || {}).expect("spawns");
    let first = wait_for(&thread, "the initial frame", |_| true);
    assert_eq!(first.frame.step, 0);
    thread.send(Command::Run);
    let running = wait_for(&thread, "steps", |u| u.frame.step >= 20);
    assert!(running.rows.len() >= 2, "rows come with the frames");
    thread.send(Command::Pause);
    let paused = wait_for(&thread, "the pause", |u| !u.status.running);
    let at = paused.frame.step;
    std::thread::sleep(Duration::from_millis(100));
    if let Some(u) = thread.take() {
        assert_eq!(u.frame.step, at, "no steps while paused");
    }
    thread.send(Command::Restart { source: bar(), overrides: vec!["material.yield_stress=4e8".into()], run: false });
    let restarted = wait_for(&thread, "the restart", |u| u.restarted && u.frame.step == 0);
    assert!(restarted.status.text.contains("4e8") || restarted.status.text.contains("400000000"));
    drop(thread); // joins
}

/// The explorer on the tension bar in a 1000 x 700 window, `steps` solver
/// steps a UI frame, its session running when `run`, started paused (as
/// `--paused`) when `paused_start`.
fn bar_explorer(run: bool, steps: u32, paused_start: bool) -> egui_kittest::Harness<'static, Explorer> {
    let mut session = Session::new(&bar(), &[], Some(1)).expect("builds");
    if run {
        session.apply(Command::Run);
    }
    let driver = Driver::Inline { session: Box::new(session), budget: Budget::Steps(steps) };
    let explorer = Explorer::new(driver, bar(), None).expect("explorer").started_paused(paused_start);
    harness_builder().with_size([1000.0, 700.0]).build_ui_state(|ui, app: &mut Explorer| app.ui(ui), explorer)
}

#[test]
fn the_explorer_takes_frames_and_restarts_with_the_panel_parameters() {
    let mut harness = bar_explorer(true, 3, false);
    for _ in 0..4 {
        harness.step();
    }
    let step = harness.state().frame().expect("a frame").step;
    assert!(step >= 9, "three steps per UI frame: {step}");
    let rows = harness.state().history.rows();
    assert!(rows.len() >= 2 && rows.windows(2).all(|w| w[1][0] > w[0][0]), "rows in time order");

    // The Pause button reaches the solver.
    harness.get_by_label("Pause").click();
    harness.step();
    harness.step();
    let paused_at = harness.state().frame().expect("frame").step;
    harness.step();
    assert_eq!(harness.state().frame().expect("frame").step, paused_at);
    assert!(!harness.state().status().expect("status").running);

    // New parameters from the panel, then a restart.
    let before = Params::of(&solver::scenario::load("tension_bar", &[]).expect("built-in").scenario);
    harness.state_mut().params.yield_stress = 321e6;
    assert!(harness.state().params.needs_restart(&before));
    let rows_before = harness.state().history.rows().len();
    harness.state_mut().restart();
    harness.step();
    let app = harness.state();
    let echo = solver::scenario::from_text(&app.status().expect("status").text, "echo".into(), None, &[])
        .expect("echo parses");
    assert_eq!(echo.scenario.material.yield_stress, 321e6);
    let now = app.frame().expect("frame").time;
    let rows = app.history.rows();
    assert!(rows.len() < rows_before && rows.iter().all(|r| r[0] <= now), "plots start again: {} rows", rows.len());
}

#[test]
fn opening_a_file_restarts_on_it_and_a_wrong_file_says_why() {
    let dir = tests::temp_dir("explorer_open");
    let text = solver::scenario::builtin_text("tension_bar").expect("built-in").replace("Tension bar", "My bar");
    let path = dir.join("mine.toml");
    std::fs::write(&path, text).expect("written");
    let session = Session::new(&plate(), &[], Some(1)).expect("builds");
    let driver = Driver::Inline { session: Box::new(session), budget: Budget::Steps(1) };
    let mut app = Explorer::new(driver, plate(), None).expect("explorer");
    let mut harness = harness_builder().with_size([900.0, 600.0]).build_ui_state(|ui, a: &mut Explorer| a.ui(ui), {
        app.open_path(&path);
        app
    });
    harness.step();
    assert_eq!(harness.state().status().expect("status").name, "My bar");
    harness.state_mut().open_path(&dir.join("notes.txt"));
    let notice = harness.state().notice().expect("a notice");
    assert!(notice.contains("notes.txt") && notice.contains(".toml"), "{notice}");
    harness.state_mut().open_path(&dir.join("missing.toml"));
    assert!(harness.state().notice().expect("a notice").contains("cannot read"));
}

#[test]
fn a_paused_start_steps_by_the_period_key_runs_by_space_and_holds_over_a_restart() {
    // `explore --paused` (the page's `?paused`): the session starts paused and
    // so does a restart, until the user runs it.
    let mut harness = bar_explorer(false, 1, true);
    let step = |h: &egui_kittest::Harness<Explorer>| h.state().frame().expect("a frame").step;
    let frames = |h: &mut egui_kittest::Harness<Explorer>, n: usize| (0..n).for_each(|_| h.step());
    frames(&mut harness, 3);
    assert_eq!(step(&harness), 0, "paused at the start");
    // `.` takes one step, and the run stays paused.
    for taken in 1..=2 {
        harness.key_press(egui::Key::Period);
        frames(&mut harness, 3);
        assert_eq!(step(&harness), taken, "one step a press");
        assert!(!harness.state().status().expect("status").running);
    }
    harness.get_by_label("Restart").click();
    frames(&mut harness, 3);
    assert_eq!(step(&harness), 0, "the Restart button starts it paused");
    // Space runs (a step a frame here), Space pauses.
    harness.key_press(egui::Key::Space);
    frames(&mut harness, 4);
    assert!(harness.state().status().expect("status").running, "Space runs");
    assert!(step(&harness) >= 2, "{} steps", step(&harness));
    harness.key_press(egui::Key::Space);
    frames(&mut harness, 2);
    let paused_at = step(&harness);
    frames(&mut harness, 3);
    assert_eq!(step(&harness), paused_at, "Space pauses");
    // `.` does nothing while running: a period is only a step of a paused run.
    harness.key_press(egui::Key::Space);
    frames(&mut harness, 2);
    assert!(harness.state().status().expect("status").running);
    let before = step(&harness);
    harness.key_press(egui::Key::Period);
    frames(&mut harness, 3);
    assert!(harness.state().status().expect("status").running, "still running after a period");
    assert!(step(&harness) >= before + 2, "it kept stepping");
    // Restart while running: it runs again.
    harness.get_by_label("Restart").click();
    frames(&mut harness, 4);
    assert!(harness.state().status().expect("status").running, "a running run restarts running");
    // Space pauses, `.` steps, Restart: the pause holds.
    harness.key_press(egui::Key::Space);
    frames(&mut harness, 2);
    harness.key_press(egui::Key::Period);
    frames(&mut harness, 2);
    assert!(!harness.state().status().expect("status").running);
    harness.get_by_label("Restart").click();
    frames(&mut harness, 3);
    assert_eq!(step(&harness), 0, "paused after the restart");
    assert!(!harness.state().status().expect("status").running);
}

#[test]
fn a_step_of_a_run_started_running_holds_over_a_restart() {
    // Without a paused start: run, Space, `.`, then Restart stays paused
    // (before, the button ran any run that had not finished).
    let mut harness = bar_explorer(true, 1, false);
    (0..3).for_each(|_| harness.step());
    assert!(harness.state().status().expect("status").running);
    harness.get_by_label("Pause").click();
    (0..2).for_each(|_| harness.step());
    harness.key_press(egui::Key::Period);
    (0..2).for_each(|_| harness.step());
    harness.get_by_label("Restart").click();
    (0..3).for_each(|_| harness.step());
    assert_eq!(harness.state().frame().expect("a frame").step, 0, "the restart stays paused");
    assert!(!harness.state().status().expect("status").running);
}

/// The explorer on the tension bar, one solver step per UI frame, after a frame.
fn bar_harness() -> egui_kittest::Harness<'static, Explorer> {
    let session = Session::new(&bar(), &[], Some(1)).expect("builds");
    let driver = Driver::Inline { session: Box::new(session), budget: Budget::Steps(1) };
    let explorer = Explorer::new(driver, bar(), None).expect("explorer");
    let mut harness =
        harness_builder().with_size([900.0, 600.0]).build_ui_state(|ui, a: &mut Explorer| a.ui(ui), explorer);
    harness.step();
    harness
}

#[test]
fn a_scenario_the_solver_refuses_leaves_the_panel_on_the_run_that_goes_on() {
    let mut harness = bar_harness();
    let before = harness.state().params.clone();
    // Valid TOML and parameters, but a boundary condition on a node set the mesh lacks.
    let text = solver::scenario::builtin_text("notched_plate").expect("built-in").replace("\"bottom\"", "\"nowhere\"");
    let refused = Source { text, origin: "refused.toml".into(), base_dir: None, mesh_text: None, checkpoint: None };
    harness.state_mut().open(refused);
    harness.step();
    harness.step();
    let app = harness.state();
    let status = app.status().expect("status");
    assert_eq!(status.name, "Tension bar", "the old run goes on");
    assert!(status.error.as_deref().is_some_and(|e| e.contains("nowhere")), "{:?}", status.error);
    assert_eq!(app.params, before, "the panel describes the bar again");
}

#[test]
fn a_too_large_or_broken_file_is_refused_as_a_notice_and_the_run_goes_on() {
    let mut harness = bar_harness();
    let huge_text =
        solver::scenario::builtin_text("tension_bar").expect("built-in").replace("[20, 2, 2]", "[2000, 2000, 2000]");
    let huge =
        Source { text: huge_text, origin: "huge.toml".into(), base_dir: None, mesh_text: None, checkpoint: None };
    let generate = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n\
                    *ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7,8\n*NSET, NSET=BIG, GENERATE\n1, 10000000000\n";
    let bar_text = solver::scenario::builtin_text("tension_bar").expect("built-in").to_string();
    let broken = Source {
        text: bar_text,
        origin: "big.inp".into(),
        base_dir: None,
        mesh_text: Some(("big.inp".into(), generate.into())),
        checkpoint: None,
    };
    for (source, culprit) in
        [(huge, "8000000000 elements, at most 5000000"), (broken, "big.inp:13: GENERATE 1, 10000000000")]
    {
        harness.state_mut().open(source);
        harness.step();
        harness.step();
        let status = harness.state().status().expect("status");
        assert_eq!(status.name, "Tension bar", "the old run goes on");
        // Refused while reading (a notice) or by the solver (the status's error).
        let shown = harness.state().notice().into_iter().chain(status.error.clone()).collect::<Vec<_>>().join(" | ");
        assert!(shown.contains(culprit), "{culprit}: {shown}");
        let nodes = harness.state().frame().map(|f| f.topology.nodes.len());
        assert_eq!(nodes, Some(21 * 3 * 3), "still the bar's 20 x 2 x 2 mesh");
    }
}

#[test]
fn a_tiny_output_interval_is_refused_and_a_short_one_does_not_hang_the_session() {
    let e = Session::new(&bar(), &["output.interval=1e-30".into()], Some(1)).err().expect("refused");
    assert!(e.contains("output.interval = 1e-30") && e.contains("output.max_frames"), "{e}");
    // 1e5 frames over the bar's 10 ms: 1e-7 s, shorter than any step.
    let mut s = Session::new(&bar(), &["output.interval=1e-7".into()], Some(1)).expect("builds");
    s.apply(Command::Run);
    s.advance(Budget::Steps(5));
    assert_eq!(s.simulation().state.step, 5);
    assert_eq!(s.update().rows.len(), 6, "a row per step: the interval is shorter than any step");
}

/// A kittest harness builder. The explorer is built without AccessKit (eframe's
/// `accesskit` feature is off to keep the build small), so kittest's check that
/// every widget has an accessible name does not apply.
fn harness_builder() -> egui_kittest::HarnessBuilder<Explorer> {
    egui_kittest::Harness::<Explorer>::builder().with_accessibility_check(false)
}

#[test]
fn turning_the_kink_limit_while_running_changes_the_crack_path() {
    // An engineer runs the plate past crack initiation (28.4 ms), then opens the
    // kink limit from 20 to 90 degrees in one of two otherwise equal sessions.
    let run_to = |s: &mut Session, t: f64| {
        while s.simulation().state.time < t {
            s.advance(Budget::Steps(5));
        }
    };
    let thresholds =
        |s: &Session| (s.simulation().params.enrichment.adapt_threshold, s.simulation().params.crack.threshold);
    let mut a = Session::new(&plate(), &[], Some(2)).expect("builds");
    let mut b = Session::new(&plate(), &[], Some(2)).expect("builds");
    for s in [&mut a, &mut b] {
        s.apply(Command::Run);
        run_to(s, 0.03);
    }
    assert_eq!(a.simulation().state.cracks, b.simulation().state.cracks, "the same until the change");
    assert!(!a.simulation().state.cracks.is_empty(), "cracks started before 30 ms");
    let (adapt, crack) = thresholds(&b);
    b.apply(Command::SetThresholds(Thresholds { adapt, crack, kink_deg: 90.0 }));
    for s in [&mut a, &mut b] {
        run_to(s, 0.05);
    }
    let cut = |s: &Session| s.simulation().state.cracks.iter().map(|c| c.elements.clone()).collect::<Vec<_>>();
    let merged = |s: &Session| s.simulation().state.cracks.iter().filter_map(|c| c.merge_time).fold(f64::NAN, f64::min);
    eprintln!(
        "kink 20: {:?} elements cut, merged at {:.2} ms; kink 90 from 30 ms: {:?}, merged at {:.2} ms",
        cut(&a).iter().map(Vec::len).collect::<Vec<_>>(),
        1e3 * merged(&a),
        cut(&b).iter().map(Vec::len).collect::<Vec<_>>(),
        1e3 * merged(&b)
    );
    assert_ne!(cut(&a), cut(&b), "the crack paths should differ");
    assert!(merged(&a) < 0.05, "with the default limit the cracks link by 50 ms");
}

#[test]
fn a_mm_t_s_scenario_is_shown_in_its_own_units() {
    // A 10 mm steel cube in mm-t-s: E 190000 MPa, 7.85e-9 t/mm^3, pulled at
    // 5000 mm/s; kinetic energy of order 10 mJ.
    let text = "name = \"mm cube\"\nunits = \"mm-t-s\"\n[mesh]\ngenerator = \"block\"\nsize = [10.0, 10.0, 10.0]\ncells = [4, 4, 4]\n\
                [material]\nyoungs_modulus = 190000.0\npoisson_ratio = 0.3\ndensity = 7.85e-9\nyield_stress = 250.0\nhardening_modulus = 100.0\n\
                [[boundary]]\nset = \"xmin\"\nkind = \"fixed\"\ncomponents = [\"x\"]\n\
                [[boundary]]\nset = \"xmax\"\ncomponents = [\"x\"]\nvelocity = 5000.0\n\
                [time]\nend_time = 2e-6\n[enrichment]\nenabled = false\n";
    let source =
        Source { text: text.into(), origin: "cube.toml".into(), base_dir: None, mesh_text: None, checkpoint: None };
    let session = Session::new(&source, &[], Some(1)).expect("builds");
    let driver = Driver::Inline { session: Box::new(session), budget: Budget::Steps(20) };
    let explorer = Explorer::new(driver, source, None).expect("explorer");
    assert_eq!(explorer.notice(), None, "steel in mm-t-s is plausible: no warning");
    let mut harness =
        harness_builder().with_size([1200.0, 800.0]).build_ui_state(|ui, a: &mut Explorer| a.ui(ui), explorer);
    harness.get_by_label("Run").click();
    for _ in 0..20 {
        harness.step();
    }
    // The panel's sliders hold the scenario's own numbers: 250 MPa and 5000 mm/s.
    let (stress, shown) = spgcrack::explorer::stress_display(harness.state().params.units);
    assert_eq!((stress, shown), ("MPa", 1.0));
    let sliders: Vec<f64> = harness
        .query_all(egui_kittest::kittest::By::new().role(egui::accesskit::Role::Slider))
        .filter_map(|n| n.accesskit_node().numeric_value())
        .collect();
    assert!(sliders.contains(&250.0) && sliders.contains(&5000.0), "sliders: {sliders:?}");
    // The plots convert to SI and pick the prefix: millijoules here.
    harness.get_by_label("Energy (mJ)");
    let e = harness.state().history.rows().last().expect("rows")
        [harness.state().history.column("kinetic_energy").expect("KE")];
    assert!((1.0..1000.0).contains(&e), "kinetic energy {e} mJ");
}

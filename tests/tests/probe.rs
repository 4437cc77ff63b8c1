//! Probes in the explorer (egui_kittest, wgpu renderer): a click on a known
//! element of the plate reports that element's values, equal to the solver's;
//! pinned, its record grows frame by frame and goes to CSV; Esc clears it. And
//! a probed element that gets enriched reads its particles.

use egui_kittest::kittest::Queryable;
use solver::{Field, Frame, Simulation};
use spgcrack::explorer::Explorer;
use spgcrack::explorer::probe::{Target, display};
use spgcrack::session::{Session, Source};

/// The surface element of the plate's front face (z at its largest) whose
/// face centre is nearest the plate's middle, not enriched in `frame`, with
/// that face centre as drawn.
fn front_element(frame: &Frame) -> (u32, [f32; 3]) {
    let topo = &frame.topology;
    let (lo, hi) = frame.bounds();
    let middle = [0.5 * (lo[0] + hi[0]), 0.25 * lo[1] + 0.75 * hi[1]];
    let at = |n: u32| {
        let (x, u) = (topo.nodes[n as usize], frame.displacement[n as usize]);
        [x[0] + u[0], x[1] + u[1], x[2] + u[2]]
    };
    topo.quads
        .iter()
        .zip(&topo.quad_element)
        .filter(|(q, e)| q.iter().all(|&n| topo.nodes[n as usize][2] == hi[2]) && !frame.enriched[**e as usize])
        .map(|(q, &e)| {
            let c = q.iter().map(|&n| at(n)).fold([0.0f32; 3], |s, x| [0, 1, 2].map(|k| s[k] + x[k] / 4.0));
            (e, c)
        })
        .min_by(|a, b| {
            let d = |c: [f32; 3]| (c[0] - middle[0]).powi(2) + (c[1] - middle[1]).powi(2);
            d(a.1).total_cmp(&d(b.1))
        })
        .expect("a front face")
}

fn click(harness: &mut egui_kittest::Harness<'_, Explorer>, pos: egui::Pos2) {
    harness.hover_at(pos);
    harness.step();
    for pressed in [true, false] {
        harness.event(egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        harness.step();
    }
}

#[test]
fn a_clicked_element_reports_the_solvers_values_and_a_pinned_one_records_them() {
    let source = Source::builtin("notched_plate").expect("built-in");
    let session = Session::new(&source, &[], Some(2)).expect("plate");
    let mut harness = tests::explorer_harness(source, session, 2);
    // To about 15 ms (the plate loaded, not yet enriched), then paused, face on.
    // (Run from the button, 2 steps a pass: a session running from the start
    // stepped through the passes the harness takes to build, at 10 steps a
    // pass to 57 ms, enriched and cracked; a step of the harness can be more
    // than one pass.)
    harness.get_by_label("Run").click();
    harness.step();
    while harness.state().frame().map_or(0.0, |f| f.time) < 0.015 {
        harness.step();
    }
    harness.get_by_label("Pause").click();
    harness.step();
    let paused = harness.state().frame().expect("a frame").time;
    assert!(paused < 0.025, "paused at {paused} s, before the first enrichment (28 ms)");
    harness.get_by_label("front").click();
    harness.step();
    harness.step();
    let frame = harness.state().frame().expect("a frame").clone();
    let (e, centre) = front_element(&frame);
    let pos = harness.state().screen_position(centre).expect("in view");
    click(&mut harness, pos);
    harness.step();
    assert_eq!(harness.state().probes.selected, Some(Target::Element(e)), "clicked at {pos:?}");

    // The window shows the element and its values; they are the solver's own,
    // from a run of the same scenario to the same step.
    harness.get_by_label(&format!("element {e} (hexahedron)"));
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let mut sim = Simulation::new(&loaded, Some(1)).expect("builds");
    sim.advance_to(frame.time, |_| {}).expect("runs");
    assert_eq!(sim.state.step, frame.step, "the same step sequence");
    let units = loaded.scenario.units;
    let stress = sim.element_stress(e as usize);
    let expected = [
        (Field::PlasticStrain, sim.element_damage(e as usize)),
        (Field::VonMises, solver::math::von_mises(&stress)),
        (Field::Pressure, -(stress[0] + stress[1] + stress[2]) / 3.0),
        (Field::Damage, sim.element_damage(e as usize)),
    ];
    for (field, value) in expected {
        let shown = display(field, value as f32, units);
        println!("{:>16}: {shown}", field.label());
        // (Plastic strain and damage read the same in a hexahedron: two labels.)
        assert!(harness.query_all_by_label(&shown).count() >= 1, "{} shown as {shown}", field.label());
    }
    assert!(expected[1].1 > 1e6, "the plate is loaded: von Mises {} Pa", expected[1].1);

    // Pinned, it records every new frame; the record is the frames' values.
    harness.get_by_label("Pin").click();
    harness.step();
    harness.get_by_label("Run").click();
    for _ in 0..5 {
        harness.step();
    }
    let app = harness.state();
    let pinned = &app.probes.pinned[0];
    assert_eq!(pinned.name, format!("element {e}"));
    assert!(pinned.samples.len() >= 5, "{} samples", pinned.samples.len());
    let last = app.frame().expect("a frame");
    let newest = pinned.samples.last().expect("a sample");
    assert_eq!(newest[0], last.time);
    assert_eq!(newest[2], last.element_value(Field::VonMises, e as usize) as f64);
    assert!(pinned.samples.windows(2).all(|w| w[0][0] < w[1][0]), "in time order");
    let csv = app.probes.to_csv(units);
    assert_eq!(csv.lines().filter(|l| l.starts_with(&format!("\"element {e}\","))).count(), pinned.samples.len());
    assert!(csv.contains("probe,time,plastic_strain,von_mises,damage\n"));

    // Esc clears the selection, a second Esc the pinned probes.
    harness.key_press(egui::Key::Escape);
    harness.step();
    assert!(harness.state().probes.selected.is_none() && !harness.state().probes.pinned.is_empty());
    harness.key_press(egui::Key::Escape);
    harness.step();
    assert!(harness.state().probes.pinned.is_empty());
}

#[test]
fn a_probed_element_that_is_enriched_reads_its_particles() {
    let loaded = solver::scenario::load("tension_bar", &[]).expect("built-in");
    let mut sim = Simulation::new(&loaded, Some(1)).expect("builds");
    sim.advance_to(2e-3, |_| {}).expect("runs");
    let e = 3;
    let probe = Target::Element(e);
    let before = probe.read(&Frame::capture(&sim)).expect("reads");
    assert!(before.what.ends_with("(hexahedron)"), "{}", before.what);
    sim.enrich_element(e as usize).expect("enriches");
    let frame = Frame::capture(&sim);
    let after = probe.read(&frame).expect("reads");
    let own: Vec<usize> = (0..frame.particles.reference.len()).filter(|&i| frame.particles.element[i] == e).collect();
    assert!(!own.is_empty());
    assert!(after.what.ends_with(&format!("its {} particles)", own.len())), "{}", after.what);
    // Each field is its particles' mean.
    for f in [Field::PlasticStrain, Field::VonMises, Field::Damage, Field::Velocity] {
        let mean = own.iter().map(|&i| frame.particle_value(f, i)).sum::<f32>() / own.len() as f32;
        assert_eq!(after.value(f), mean, "{}", f.name());
    }
    // The particles carry the element's state on: von Mises within 1 % of the element's before.
    let (vb, va) = (before.value(Field::VonMises), after.value(Field::VonMises));
    assert!((va - vb).abs() <= 0.01 * vb, "von Mises {vb} -> {va}");
    // And a particle probe follows its particle.
    let i = own[0];
    let particle = Target::of(spgcrack::render::Part::Particle(i as u32), &frame).expect("a particle");
    let r = particle.read(&frame).expect("reads");
    assert_eq!(r.value(Field::VonMises), frame.particle_value(Field::VonMises, i));
    assert_eq!(r.what, format!("particle {i} of element {e}"));
}

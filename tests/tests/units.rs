//! Unit systems: a scenario and its exact twin in another consistent unit system
//! (every length, time, mass-derived value converted) are the same run. Times,
//! forces, energies and crack areas agree after conversion, step by step,
//! through enrichment and cracking; the counts agree exactly.

use solver::Simulation;
use solver::units::UnitSystem;

/// The twin of an SI scenario text in `to`: every dimensional value converted.
fn twin(si_text: &str, to: UnitSystem) -> String {
    let t = to.table();
    let mut doc: toml::Table = toml::from_str(si_text).expect("SI scenario");
    doc.insert("units".into(), toml::Value::String(to.name().into()));
    let scale = |v: &mut toml::Value, f: f64| match v {
        toml::Value::Float(x) => *x /= f,
        toml::Value::Integer(i) => *v = toml::Value::Float(*i as f64 / f),
        toml::Value::Array(a) => {
            for x in a {
                match x {
                    toml::Value::Float(y) => *y /= f,
                    toml::Value::Integer(i) => *x = toml::Value::Float(*i as f64 / f),
                    other => panic!("not a number: {other}"),
                }
            }
        }
        other => panic!("not a number: {other}"),
    };
    if let Some(mesh) = doc.get_mut("mesh").and_then(toml::Value::as_table_mut) {
        for key in
            ["width", "height", "thickness", "top_length", "bottom_length", "section", "overlap", "size", "origin"]
        {
            if let Some(v) = mesh.get_mut(key) {
                scale(v, t.length.si);
            }
        }
    }
    if let Some(m) = doc.get_mut("material").and_then(toml::Value::as_table_mut) {
        for key in ["youngs_modulus", "yield_stress", "hardening_modulus"] {
            if let Some(v) = m.get_mut(key) {
                scale(v, t.stress.si);
            }
        }
        scale(m.get_mut("density").expect("density"), t.density.si);
    }
    if let Some(bcs) = doc.get_mut("boundary").and_then(toml::Value::as_array_mut) {
        for bc in bcs {
            let bc = bc.as_table_mut().expect("boundary table");
            if let Some(v) = bc.get_mut("velocity") {
                scale(v, t.velocity.si);
            }
            if let Some(v) = bc.get_mut("ramp_time") {
                scale(v, t.time.si);
            }
        }
    }
    for (section, key, f) in
        [("time", "end_time", t.time.si), ("output", "interval", t.time.si), ("crack", "max_speed", t.velocity.si)]
    {
        if let Some(v) = doc.get_mut(section).and_then(toml::Value::as_table_mut).and_then(|s| s.get_mut(key)) {
            scale(v, f);
        }
    }
    toml::to_string(&doc).expect("twin text")
}

/// Every `every` steps and at the end: the history row, in SI.
fn history_in_si(text: &str, every: u64) -> (Vec<String>, Vec<Vec<f64>>) {
    let loaded = solver::scenario::from_text(text, "twin".into(), None, &[]).expect("loads");
    let units = loaded.scenario.units.table();
    let mut sim = Simulation::new(&loaded, Some(2)).expect("builds");
    let header = solver::history_header(&sim);
    let factor: Vec<f64> = header
        .iter()
        .map(|h| match h.as_str() {
            "time" | "dt" => units.time.si,
            "kinetic_energy" | "internal_energy" | "external_work" => units.energy.si,
            "crack_area" => units.area.si,
            "tip_speed" => units.velocity.si,
            h if h.starts_with("reaction_") => units.force.si,
            _ => 1.0, // counts, plastic strain, step
        })
        .collect();
    let si = |row: Vec<f64>| row.iter().zip(&factor).map(|(v, f)| v * f).collect::<Vec<f64>>();
    let mut rows = vec![si(solver::history_values(&sim))];
    while sim.state.time < sim.params.end_time {
        sim.step().expect("steps");
        if sim.state.step.is_multiple_of(every) || sim.state.time >= sim.params.end_time {
            rows.push(si(solver::history_values(&sim)));
        }
    }
    (header, rows)
}

/// The largest magnitude column `c` is compared against: its own peak, or for a
/// reaction component the peak of every reaction (a transverse component is
/// round-off of the loaded one).
fn peak(h: &(Vec<String>, Vec<Vec<f64>>), c: usize) -> f64 {
    let of = |c: usize| h.1.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
    let p = if h.0[c].starts_with("reaction_") {
        (0..h.0.len()).filter(|&k| h.0[k].starts_with("reaction_")).map(of).fold(0.0, f64::max)
    } else {
        of(c)
    };
    p.max(f64::MIN_POSITIVE)
}

/// Compares two SI histories column by column, relative to [`peak`]: reports
/// the first row above 1e-12 (where the runs part) and fails above `tol`.
fn assert_same_run(name: &str, a: &(Vec<String>, Vec<Vec<f64>>), b: &(Vec<String>, Vec<Vec<f64>>), tol: f64) {
    assert_eq!(a.0, b.0, "{name}: same columns");
    let peaks: Vec<f64> = (0..a.0.len()).map(|c| peak(a, c)).collect();
    // Per row: the largest relative difference and its column.
    let rows: Vec<(f64, usize)> =
        a.1.iter()
            .zip(&b.1)
            .map(|(ra, rb)| {
                (0..a.0.len())
                    .map(|c| ((ra[c] - rb[c]).abs() / peaks[c], c))
                    .fold((0.0, 0), |m, x| if x.0 > m.0 { x } else { m })
            })
            .collect();
    if let Some(i) = rows.iter().position(|r| r.0 > 1e-12) {
        eprintln!(
            "{name}: first difference above 1e-12 at row {i} (t = {:.6e} s): {:.2e} in {}",
            a.1[i][0], rows[i].0, a.0[rows[i].1]
        );
    }
    // The row counts are compared after the rows both have: where they part says more.
    assert_eq!(a.1.len(), b.1.len(), "{name}: same number of steps");
    let (i, &(d, c)) = rows.iter().enumerate().fold((0, &(0.0, 0)), |m, x| if x.1.0 > m.1.0 { x } else { m });
    let what = format!("{} at row {i} (t = {:.6e} s): {:e} vs {:e}", a.0[c], a.1[i][0], a.1[i][c], b.1[i][c]);
    eprintln!("{name}: {} rows, largest difference {d:.2e} of the column's peak: {what}", a.1.len());
    assert!(d <= tol, "{name}: {what}");
}

/// A built-in scenario cut at `end` (replacing its `end_time = ...` line
/// `from`), and its twin in `to`, run and compared every `every` steps; the SI
/// run's last `column` must reach `at_least`.
fn assert_twins_agree(name: &str, from: &str, end: &str, to: UnitSystem, every: u64, column: &str, at_least: f64) {
    let text = solver::scenario::builtin_text(name).expect("built-in").replace(from, end);
    assert!(text.contains(end), "{name}: the end time is where the test expects it");
    let mm = twin(&text, to);
    let (a, b) = (history_in_si(&text, every), history_in_si(&mm, every));
    let col = a.0.iter().position(|h| h == column).expect("column");
    assert!(a.1.last().expect("rows")[col] >= at_least, "{name}: {column} reaches {at_least}");
    assert_same_run(&format!("{name} SI vs {}", to.name()), &a, &b, 1e-9);
}

/// The plate over its whole run: first enrichment (28.0 ms), both cracks'
/// initiation (28.5 ms), their merge (47.4 ms) and on to 70 ms, subcycled (the
/// default) and in single steps. Subcycled, before cuts kept their
/// stabilization energy (METHOD.md 8.2), a cut at 41.4 ms left one particle
/// with max-ent functions in m and Shepard functions in mm (ARCHITECTURE.md
/// "Subcycling"); the runs now take other paths, and the race in GMF's Newton
/// that decided it is still there.
#[test]
fn the_plate_in_mm_t_s_is_the_plate_in_si() {
    let mm = twin(solver::scenario::builtin_text("notched_plate").expect("built-in"), UnitSystem::MmTS);
    assert!(mm.contains("youngs_modulus = 190000.0") && mm.contains("width = 135000.0"), "{mm}");
    for (end, every) in [("end_time = 0.07", 2), ("end_time = 0.07\nsubcycling = false", 20)] {
        assert_twins_agree("notched_plate", "end_time = 0.07", end, UnitSystem::MmTS, every, "crack_area", 200.0);
    }
}

/// The bars over their whole run, 10 ms: both cracked through by 4 ms
/// (docs/VALIDATION.md), then 6 ms of the parts flying apart.
#[test]
fn the_jointed_bars_in_mm_ms_kg_are_the_bars_in_si() {
    assert_twins_agree("jointed_bars", "end_time = 0.01", "end_time = 0.01", UnitSystem::MmMsKg, 50, "cracks", 2.0);
}

#[test]
fn a_run_echoes_its_unit_table_and_warns_of_a_material_in_other_units() {
    let out = tests::temp_dir("units-run");
    // The tension bar's SI numbers declared mm-t-s: E = 190e9 MPa is 1.9e20 Pa.
    tests::cli(&[
        "run",
        "tension_bar",
        "--set",
        "units=\"mm-t-s\"",
        "--end-time",
        "1e-4",
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
    ])
    .expect("runs: a warning is no refusal");
    let vtu = std::fs::read_to_string(out.join("frame_00000.vtu")).expect("a VTK frame");
    assert!(
        vtu.lines().nth(1).is_some_and(|l| l.starts_with("<!-- spgcrack, units: mm-t-s (length mm")),
        "{}",
        &vtu[..200]
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    let sc = &summary["scenario"];
    assert_eq!(sc["units"], "mm-t-s");
    assert_eq!(sc["unit_table"]["stress"]["symbol"], "MPa");
    assert_eq!(sc["unit_table"]["stress"]["si"], 1e6);
    assert_eq!(sc["unit_table"]["energy"]["symbol"], "mJ");
    let warnings = sc["warnings"].as_array().expect("warnings");
    assert_eq!(warnings.len(), 1);
    assert!(warnings[0].as_str().expect("text").contains("another unit system"), "{warnings:?}");
    let history = std::fs::read_to_string(out.join("history.csv")).expect("history");
    assert!(
        history.starts_with("# units: mm-t-s (length mm, time s, mass t, force N, stress MPa, energy mJ"),
        "{history}"
    );
    // The SI bar itself has no warning.
    let si = solver::scenario::load("tension_bar", &[]).expect("built-in");
    assert!(si.scenario.warnings().is_empty());
}

#[test]
fn defaults_from_material_constants_come_out_in_the_scenario_units() {
    // The Rayleigh-speed crack limit and the stable step of the plate, in SI and
    // in mm-t-s: the same physical values.
    let si_text = solver::scenario::builtin_text("notched_plate").expect("built-in");
    let si = solver::scenario::from_text(si_text, "si".into(), None, &[]).expect("SI");
    let mm = solver::scenario::from_text(&twin(si_text, UnitSystem::MmTS), "mm".into(), None, &[]).expect("mm");
    let v = UnitSystem::MmTS.table().velocity.si;
    let (a, b) = (si.scenario.crack_speed_limit(), mm.scenario.crack_speed_limit());
    assert!((a - 2829.6).abs() < 0.1, "steel's Rayleigh speed, {a} m/s");
    assert!((b * v / a - 1.0).abs() < 1e-12, "{b} mm/s is {a} m/s");
    let (sa, sb) = (Simulation::new(&si, Some(1)).expect("SI"), Simulation::new(&mm, Some(1)).expect("mm"));
    assert!((sa.state.dt / sb.state.dt - 1.0).abs() < 1e-12, "stable steps {} and {} s", sa.state.dt, sb.state.dt);
}

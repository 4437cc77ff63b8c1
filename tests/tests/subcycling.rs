//! Subcycling (ARCHITECTURE.md "Subcycling"): the patches' nodes and the
//! hexahedra at them take `2^k` substeps within each step of the others. Checked
//! against the single-step run (`time.subcycling = false`) on both benchmarks,
//! and for stability on a bar whose middle band is enriched.

use solver::Simulation;
use tests::{material_toml, simulation};

/// `time.subcycling` set to `on` for a built-in scenario.
fn benchmark(name: &str, on: bool, end_time: f64) -> Simulation {
    let sets = [format!("time.subcycling={on}"), format!("time.end_time={end_time:e}")];
    let loaded = solver::scenario::load(name, &sets).expect("built-in");
    simulation(&loaded, Some(2))
}

/// Steps to `end`, recording `(time, left reaction x)` after every step.
fn reaction_history(sim: &mut Simulation, end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    sim.advance_to(end, |s| out.push((s.state.time, s.reaction("left_end").expect("left_end")[0]))).expect("run");
    out
}

/// The rms difference of two histories to `t_end`, sampled every 10 us,
/// relative to the first one's peak there.
fn rms_apart(a: &[(f64, f64)], b: &[(f64, f64)], t_end: f64) -> f64 {
    let times: Vec<f64> = (1..).map(|k| k as f64 * 1e-5).take_while(|&t| t <= t_end).collect();
    let peak = times.iter().fold(0.0f64, |m, &t| m.max(at(a, t).abs()));
    let sum: f64 = times.iter().map(|&t| (at(a, t) - at(b, t)).powi(2)).sum();
    (sum / times.len() as f64).sqrt() / peak
}

/// `history` linearly interpolated at `t`.
fn at(history: &[(f64, f64)], t: f64) -> f64 {
    let i = history.partition_point(|&(ti, _)| ti < t).clamp(1, history.len() - 1);
    let ((t0, f0), (t1, f1)) = (history[i - 1], history[i]);
    f0 + (f1 - f0) * (t - t0) / (t1 - t0)
}

#[test]
fn subcycled_bars_follow_the_single_step_reaction_through_the_first_cracks() {
    // The issue asks for the first crack (1.68 ms, 0.1 ms after the first
    // enrichment); to 3 ms both cracks have started and run. There the
    // histories part by the hexahedra's time discretization (subcycled, they
    // keep their whole step; single-step, the patches' step 16 times
    // shorter): the single-step run parts from itself by 1.05 % with the
    // hexahedra's CFL number 5 % lower (0.85), so that is the yardstick.
    let end = 3e-3;
    let mut single = benchmark("jointed_bars", false, end);
    let mut sub = benchmark("jointed_bars", true, end);
    let mut slower = {
        let sets = ["time.subcycling=false".to_string(), format!("time.end_time={end:e}"), "time.cfl=0.85".into()];
        simulation(&solver::scenario::load("jointed_bars", &sets).expect("built-in"), Some(2))
    };
    let (a, b) = (reaction_history(&mut single, end), reaction_history(&mut sub, end));
    let c = reaction_history(&mut slower, end);
    let first_crack = |s: &Simulation| s.state.cracks.first().map(|c| c.initiation_time);
    let (ta, tb) = (first_crack(&single).expect("a crack"), first_crack(&sub).expect("a crack"));
    assert!(sub.state.substeps >= 2 * sub.state.step, "{} substeps in {} steps", sub.state.substeps, sub.state.step);
    assert!(single.state.step > 3 * sub.state.step, "{} single steps, {} subcycled", single.state.step, sub.state.step);
    let (to_crack, to_end, yardstick) = (rms_apart(&a, &b, ta), rms_apart(&a, &b, end), rms_apart(&a, &c, end));
    eprintln!(
        "bars: first crack at {:.4} / {:.4} ms; reaction rms {:.3} % of the peak to it, {:.3} % to 3 ms (CFL 0.85 single-step: {:.3} %); {} steps and {} substeps against {} steps",
        ta * 1e3,
        tb * 1e3,
        100.0 * to_crack,
        100.0 * to_end,
        100.0 * yardstick,
        sub.state.step,
        sub.state.substeps,
        single.state.step
    );
    assert!(to_crack <= 0.01, "rms to the first crack {to_crack}");
    assert!(to_end <= 2.0 * yardstick, "rms to 3 ms {to_end}, {yardstick} at CFL 0.85");
    assert!((ta - tb).abs() <= 1e-4, "first crack at {ta} and {tb} s");
}

#[test]
fn cell_masses_quarter_the_bars_substeps_and_keep_their_reaction_and_cracks() {
    // `enrichment.mass = "cells"` gives the patches' corners their share of the
    // mass (METHOD.md 8.5, "What sets the patches' step"), so the patches step
    // about 4 times as far. The bars to 10 ms, subcycled, against Eq. 22's
    // masses. The left end's reaction feels the joint only from about 3.1 ms
    // (the patches appear at 1.58 ms, 7.5 m and 1.5 ms of wave away), so it is
    // compared over the whole run and with the kinetic energy, which the
    // patches are in from the start; the yardstick is Eq. 22's run with the
    // hexahedra's CFL number 5 % lower (0.85).
    let end = 1e-2;
    let run = |mass: &str, threads: usize, cfl: f64| {
        let sets = [format!("time.end_time={end:e}"), format!("enrichment.mass={mass}"), format!("time.cfl={cfl}")];
        simulation(&solver::scenario::load("jointed_bars", &sets).expect("built-in"), Some(threads))
    };
    let history = |sim: &mut Simulation| {
        let mut out = (Vec::new(), Vec::new());
        sim.advance_to(end, |s| {
            out.0.push((s.state.time, s.reaction("left_end").expect("left_end")[0]));
            out.1.push((s.state.time, s.state.energy.kinetic));
        })
        .expect("run");
        out
    };
    let (mut nodal, mut cells, mut slower) = (run("nodal", 2, 0.9), run("cells", 2, 0.9), run("nodal", 2, 0.85));
    let (a, b, c) = (history(&mut nodal), history(&mut cells), history(&mut slower));
    let starts = |s: &Simulation| s.state.cracks.iter().map(|c| c.initiation_time).collect::<Vec<_>>();
    let (sa, sb) = (starts(&nodal), starts(&cells));
    let (force, force_yardstick) = (rms_apart(&a.0, &b.0, end), rms_apart(&a.0, &c.0, end));
    let (kinetic, kinetic_yardstick) = (rms_apart(&a.1, &b.1, end), rms_apart(&a.1, &c.1, end));
    let (ba, bb) = (nodal.state.energy.balance_error(), cells.state.energy.balance_error());
    eprintln!(
        "bars, Eq. 22 / cell masses: cracks start at {sa:?} / {sb:?} s; rms of the peak: reaction {:.3} % (CFL 0.85: {:.3} %), kinetic energy {:.3} % ({:.3} %); {} / {} steps, {} / {} substeps; balance {:.3} / {:.3} %",
        100.0 * force,
        100.0 * force_yardstick,
        100.0 * kinetic,
        100.0 * kinetic_yardstick,
        nodal.state.step,
        cells.state.step,
        nodal.state.substeps,
        cells.state.substeps,
        100.0 * ba,
        100.0 * bb
    );
    assert!(
        cells.state.substeps * 3 <= nodal.state.substeps,
        "{} substeps, {} with Eq. 22",
        cells.state.substeps,
        nodal.state.substeps
    );
    assert_eq!(sa.len(), sb.len(), "cracks");
    for (ta, tb) in sa.iter().zip(&sb) {
        assert!((ta - tb).abs() <= 1e-4, "a crack starts at {ta} and {tb} s");
    }
    assert!(force <= 2.0 * force_yardstick, "reaction rms {force}, {force_yardstick} at CFL 0.85");
    assert!(kinetic <= 2.0 * kinetic_yardstick, "kinetic energy rms {kinetic}, {kinetic_yardstick} at CFL 0.85");
    assert!(bb.abs() <= 0.005, "balance {bb}");
    // The same bits on one thread (to the second crack's start).
    let (mut one, mut two) = (run("cells", 1, 0.9), run("cells", 2, 0.9));
    one.advance_to(2e-3, |_| {}).expect("run");
    two.advance_to(2e-3, |_| {}).expect("run");
    assert_eq!(one.state_digest(), two.state_digest(), "one thread against two");
}

#[test]
fn subcycled_benchmarks_keep_the_energy_balance_and_the_plate_its_events() {
    // Bars to 10 ms and the plate to 70 ms, both ways.
    for (name, end, interval) in [("jointed_bars", 1e-2, 1e-4), ("notched_plate", 7e-2, 5e-4)] {
        let mut runs = Vec::new();
        for on in [false, true] {
            let mut sim = benchmark(name, on, end);
            sim.advance_to(end, |_| {}).expect("run");
            runs.push(sim);
        }
        let (single, sub) = (&runs[0], &runs[1]);
        let (b0, b1) = (single.state.energy.balance_error(), sub.state.energy.balance_error());
        eprintln!(
            "{name}: energy balance {:.3} % single step ({} steps), {:.3} % subcycled ({} steps, {} substeps)",
            100.0 * b0,
            single.state.step,
            100.0 * b1,
            sub.state.step,
            sub.state.substeps
        );
        assert!(
            sub.state.substeps > 4 * sub.state.step,
            "{name}: {} substeps in {} steps",
            sub.state.substeps,
            sub.state.step
        );
        // KE + IE = W_ext to 0.5 % of the external work both ways (bars -0.06
        // and -0.04 %, plate -0.41 and -0.27 %), and subcycling moves it by at
        // most 0.3 % (ARCHITECTURE.md "Subcycling").
        assert!(b0.abs() <= 0.005, "{name}: single-step balance {b0}");
        assert!(b1.abs() <= 0.005, "{name}: subcycled balance {b1}");
        assert!((b1 - b0).abs() <= 0.003, "{name}: subcycled balance {b1}, single step {b0}");
        if name == "notched_plate" {
            let first = |s: &Simulation| {
                let crack = s.state.cracks.iter().map(|c| c.initiation_time).fold(f64::INFINITY, f64::min);
                (s.state.enrichment.first_time.expect("enriched"), crack)
            };
            let ((e0, c0), (e1, c1)) = (first(single), first(sub));
            eprintln!(
                "plate: first enrichment {:.3} / {:.3} ms, first crack {:.3} / {:.3} ms",
                e0 * 1e3,
                e1 * 1e3,
                c0 * 1e3,
                c1 * 1e3
            );
            assert!((e0 - e1).abs() <= interval, "first enrichment at {e0} and {e1} s");
            assert!((c0 - c1).abs() <= interval, "first crack at {c0} and {c1} s");
            // The cracks are looked for between substeps, at the patches' pace
            // as in the single-step run, so both runs grow the same two cracks
            // and merge them together (46.4 / 46.7 ms; checked once a coarse
            // step instead, 47.3 ms, and four cracks at every second step,
            // METHOD.md 8.5).
            let merge = |s: &Simulation| {
                (s.state.cracks.len(), s.state.cracks.iter().filter_map(|c| c.merge_time).fold(f64::INFINITY, f64::min))
            };
            let ((n0, m0), (n1, m1)) = (merge(single), merge(sub));
            eprintln!("plate: {n0} / {n1} cracks, first merge {:.2} / {:.2} ms", m0 * 1e3, m1 * 1e3);
            assert_eq!((n0, n1), (2, 2), "cracks single step and subcycled");
            assert!(m0.is_finite() && (m1 - m0).abs() <= 0.01 * m0, "first merge at {m0} and {m1} s");
        }
    }
}

/// A free steel bar, 1 m of 40 hexahedra, elastic, its middle two enriched
/// when `patches` (undamped stabilization, so nothing dissipates; their masses
/// by `mass`, `enrichment.mass`), with a step of 1 m/s over its left fifth:
/// the simulation, that energy (J) and the bar's transit time (s).
fn band_bar(patches: bool, mass: &str) -> (Simulation, f64, f64) {
    let (length, cells) = (1.0, 40);
    let text = format!(
        "name = \"band\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [{length}, 0.05, 0.05]\ncells = [{cells}, 1, 1]\n{}\n[time]\nend_time = 1.0\nsubcycling = true\n[enrichment]\nenabled = false\nstabilization_damping = 0.0\nmass = \"{mass}\"\n[crack]\nenabled = false\n",
        material_toml(0.3, 0.0).replace("yield_stress = 250e6", "yield_stress = 1e15")
    );
    let loaded = solver::scenario::from_text(&text, "band".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, Some(2));
    if patches {
        for e in [cells / 2 - 1, cells / 2] {
            sim.enrich_element(e).expect("enrich");
        }
    }
    let nodes = sim.model.mesh.nodes.clone();
    for (n, x) in nodes.iter().enumerate() {
        if x[0] <= 0.2 * length + 1e-9 {
            sim.state.v[n] = [1.0, 0.0, 0.0];
        }
    }
    let e0 = sim.state.v.iter().zip(&sim.state.mass).map(|(v, m)| 0.5 * m * v[0] * v[0]).sum::<f64>();
    (sim, e0, length / (200e9f64 / 7800.0).sqrt())
}

/// `KE + IE` averaged over the steps to `end` (sampled after each), J.
fn mean_energy_to(sim: &mut Simulation, end: f64) -> f64 {
    let (mut sum, mut samples) = (0.0, 0.0);
    sim.advance_to(end, |s| {
        sum += s.state.energy.kinetic + s.state.energy.internal;
        samples += 1.0;
    })
    .expect("run");
    sum / samples
}

#[test]
fn a_band_of_patches_carries_a_sharp_wave_for_200_transits() {
    band_carries_the_wave("nodal");
}

#[test]
fn a_band_of_patches_with_cell_masses_carries_it_too() {
    band_carries_the_wave("cells");
}

/// The band test with the patches' masses by `mass` (`enrichment.mass`).
fn band_carries_the_wave(mass: &str) {
    // The step of velocity runs back and forth through the band; its energy
    // must stay and no mode may grow where the levels meet. The energy is
    // averaged over each transit: the measure (kinetic energy of the half-step
    // velocities, internal energy at the half step) is off from the scheme's
    // conserved energy by terms of order (w dt)^2 that beat between modes. At
    // the hexahedra's whole step they swing a sample by +-1.6 % on this bar
    // with no patches at all (measured), while its transit averages stay
    // within 0.06 % of the first for 200 transits; the first is +4.1 % off the
    // start (the sharp front's start-up, +0.6 % at half the step).
    let (mut sim, e0, transit) = band_bar(true, mass);
    let (mut plain, plain_e0, _) = band_bar(false, mass);
    let plain_first = mean_energy_to(&mut plain, transit) / plain_e0 - 1.0;
    let nodes = sim.model.mesh.nodes.clone();
    // The fine nodes: the patches' (their corners and particles).
    let band: Vec<usize> =
        (0..sim.state.u.len()).filter(|&n| n >= nodes.len() || (nodes[n][0] - 0.5).abs() <= 0.026).collect();
    let (mut first, mut worst, mut v_late) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=200 {
        let total = mean_energy_to(&mut sim, k as f64 * transit) / e0 - 1.0;
        if k == 1 {
            first = total;
        }
        worst = worst.max((total - first).abs());
        if k > 190 {
            v_late = band.iter().fold(v_late, |m, &n| m.max(solver::math::norm(sim.state.v[n])));
        }
    }
    eprintln!(
        "band ({mass} masses): {} steps, {} substeps; energy {:+.4} % of its start over the first transit ({:+.4} % without patches, {} steps), then within {:.4} % of that for 200; band speed up to {v_late:.3} m/s in the last 10",
        sim.state.step,
        sim.state.substeps,
        100.0 * first,
        100.0 * plain_first,
        plain.state.step,
        100.0 * worst
    );
    // The patches neither add nor take energy at the start-up.
    assert!(
        (first - plain_first).abs() <= 0.005,
        "energy off by {first} over the first transit, {plain_first} without patches"
    );
    // The hexahedra's step is 14.85 of the patches' (3.60 against 0.242 us),
    // so the coarse step is 8 of the patches' with 8 substeps or the
    // hexahedra's whole step with 16. Per simulated second, with C = 38
    // hexahedra + 0.26 x 128 particles = 71 a coarse step and F <= 4
    // interface hexahedra + 33 = 37 a substep, the first costs
    // (C + 8 F) / (8 x 0.242 us) and the second (C + 16 F) / 3.60 us,
    // about 3 % less: every step is the whole one.
    // With the cell rule's masses the patches' step is 4.3 times as long,
    // and 4 substeps (or fewer) make the hexahedra's whole step.
    let per_step = if mass == "nodal" { 16 } else { 4 };
    assert!(
        sim.state.substeps <= per_step * sim.state.step,
        "{} substeps in {} steps ({mass} masses)",
        sim.state.substeps,
        sim.state.step
    );
    if mass == "nodal" {
        assert_eq!(sim.state.substeps, 16 * sim.state.step, "substeps in {} steps", sim.state.step);
    }
    assert!(worst <= 0.005, "energy off by {worst}");
    // A step of 1 m/s reflects from a free end as at most 2 m/s; a mode growing
    // at the interface would have outrun that long before.
    assert!(v_late < 2.5, "the band moves at {v_late} m/s");
    assert!(v_late > 0.1, "the wave passes the band ({v_late} m/s)");
}

#[test]
fn levels_follow_enrichment_and_cuts_and_every_substep_is_within_the_patches_step() {
    // The plate subcycled to 70 ms: no substeps before the first enrichment, then
    // the patches' nodes take 2^k of at most the stable step the patches had at
    // the step's start, as enrichment and cuts change it.
    let mut sim = benchmark("notched_plate", true, 0.07);
    let (mut fine_before, mut first_fine) = (sim.state.dt_fine, None);
    let (mut worst, mut least) = (0.0f64, f64::INFINITY);
    let mut levels = std::collections::BTreeSet::new();
    let mut substeps_before_enrichment = 0;
    sim.advance_to(0.07, |s| {
        let (k, dt) = (s.state.substep_log2, s.state.dt_prev);
        if fine_before.is_finite() {
            let ratio = dt / (1u64 << k) as f64 / fine_before;
            worst = worst.max(ratio);
            if s.state.time < 0.07 {
                // Not the end-time landing, which may shorten the last step.
                least = least.min(ratio);
            }
            levels.insert(k);
            first_fine.get_or_insert(fine_before);
        } else if k > 0 {
            substeps_before_enrichment += 1;
        }
        fine_before = s.state.dt_fine;
    })
    .expect("run");
    let first = first_fine.expect("enriched");
    eprintln!(
        "plate: levels k {levels:?}; substep {least:.4} to {worst:.4} of the patches' step; their step {:.3e} s at the first enrichment, {:.3e} s at the end",
        first, sim.state.dt_fine
    );
    assert_eq!(substeps_before_enrichment, 0, "substeps without patches");
    assert!(worst <= 1.0 + 1e-12, "a substep of {worst} times the patches' stable step");
    // Nor needlessly short: the levels follow the patches' step as it shortens.
    assert!(least >= 0.5, "a substep of {least} times the patches' stable step");
    assert!(sim.state.dt_fine < 0.9 * first, "cuts shorten the patches' step: {} from {first}", sim.state.dt_fine);
}

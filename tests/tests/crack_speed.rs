//! Crack tips do not outrun the Rayleigh wave (METHOD.md section 5, "Crack
//! speed"): measured from the cracks' geometry, independently of the solver's
//! own speed bookkeeping, and as the summary reports it.

use solver::Simulation;
use solver::math::{self, Vec3};
use tests::{cli, temp_dir};

/// For each crack, `(time, reach)` at every step: the largest distance from the
/// centroid of its first triangle (where it started) to any of its vertices.
fn reach_histories(overrides: &[&str], end: f64) -> (Simulation, Vec<Vec<(f64, f64)>>) {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let loaded = solver::scenario::load("notched_plate", &overrides).expect("built-in");
    let mut sim = tests::simulation(&loaded, Some(2));
    let mut reach: Vec<Vec<(f64, f64)>> = Vec::new();
    sim.advance_to(end, |s| {
        for (i, c) in s.state.cracks.iter().enumerate() {
            if reach.len() <= i {
                reach.push(Vec::new());
            }
            let t0 = &c.triangles[0];
            let origin: Vec3 = math::scale(math::add(math::add(t0[0], t0[1]), t0[2]), 1.0 / 3.0);
            let r = c.triangles.iter().flatten().map(|v| math::norm(math::sub(*v, origin))).fold(0.0, f64::max);
            reach[i].push((s.state.time, r));
        }
    })
    .expect("runs");
    (sim, reach)
}

/// The largest `(reach(t2) - reach(t1) - slack) / (t2 - t1)` over all pairs of
/// times of one crack (m/s): how fast its reach grew beyond the slack.
fn fastest_growth(history: &[(f64, f64)], slack: f64) -> f64 {
    let mut fastest = 0.0f64;
    for (i, &(t1, r1)) in history.iter().enumerate() {
        for &(t2, r2) in &history[i + 1..] {
            if t2 > t1 {
                fastest = fastest.max((r2 - r1 - slack) / (t2 - t1));
            }
        }
    }
    fastest
}

#[test]
fn plate_crack_tips_stay_below_the_rayleigh_speed_and_did_not_before_the_limit() {
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let m = &loaded.scenario.material;
    let (mu, rho, nu) = (m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio)), m.density, m.poisson_ratio);
    let c_r = (mu / rho).sqrt() * (0.862 + 1.14 * nu) / (1.0 + nu);
    // Slack of two element diagonals: between two times, the first cut may
    // follow at once (its segment waited long enough already), and the last
    // cut's polygon spans its element beyond the segment the tip reached.
    let (dx, dy, dz) = (135.0 / 23.0, 200.0 / 34.0, 15.0 / 2.0);
    let slack = 2.0 * f64::sqrt(dx * dx + dy * dy + dz * dz);

    let (sim, reach) = reach_histories(&[], 0.07);
    // The default limit is the Rayleigh speed (the solver's exact root; the
    // approximation above is within 0.14 % of it at nu = 0.3).
    assert!((sim.params.crack_speed_limit / c_r - 1.0).abs() < 2e-3, "{} vs {c_r}", sim.params.crack_speed_limit);
    let c_r = sim.params.crack_speed_limit;
    assert_eq!(reach.len(), 2, "a crack at each notch");
    for (i, h) in reach.iter().enumerate() {
        let c = &sim.state.cracks[i];
        let grown = h.last().expect("history").1 - h[0].1;
        let fastest = fastest_growth(h, slack);
        eprintln!(
            "limited, crack {i}: reach {:.1} -> {:.1} m, fastest growth beyond the slack {fastest:.0} m/s, tip speed max {:.0} mean {:.0} m/s (limit {c_r:.0})",
            h[0].1,
            h.last().expect("history").1,
            c.max_tip_speed,
            c.mean_tip_speed()
        );
        assert!(grown > slack, "crack {i} grew over several elements: {grown} m");
        assert!(fastest <= c_r, "crack {i}'s reach grew at {fastest} m/s, above c_R = {c_r}");
        assert!(c.max_tip_speed > 0.0 && c.max_tip_speed <= c_r, "crack {i}: {}", c.max_tip_speed);
        assert!(c.mean_tip_speed() > 0.0 && c.mean_tip_speed() <= c.max_tip_speed);
    }

    // The paper's unlimited rule: fronts cross an element in the step they reach
    // it, and the reported speed says so. (The reach measure above does not see
    // those jumps: they are shorter than its slack of two element diagonals.)
    let (free, reach) = reach_histories(&["crack.max_speed=inf"], 0.07);
    assert!(free.params.crack_speed_limit.is_infinite());
    let fastest = reach.iter().map(|h| fastest_growth(h, slack)).fold(0.0, f64::max);
    let reported = free.state.cracks.iter().map(|c| c.max_tip_speed).fold(0.0, f64::max);
    eprintln!(
        "unlimited: fastest reach growth beyond the slack {fastest:.0} m/s, reported tip speed {reported:.0} m/s"
    );
    // One element per crack check: with subcycling a check comes every coarse
    // step (about 0.5 ms on the plate, some 15 times the single step), so the jump is
    // "only" several times c_R (12.2 km/s; 229 km/s without subcycling).
    assert!(reported > 3.0 * c_r, "without the limit the fronts jump: {reported} m/s");
}

#[test]
fn the_summaries_of_both_benchmarks_carry_tip_speeds_within_the_limit() {
    for (scenario, end) in [("notched_plate", "0.07"), ("jointed_bars", "0.005")] {
        let out = temp_dir(&format!("crack-speed-{scenario}"));
        cli(&["run", scenario, "--end-time", end, "--out", out.to_str().expect("utf8"), "--quiet"]).expect("runs");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
        let limit = s["crack_speed_limit"].as_f64().expect("a limit in effect");
        assert!((limit - 2829.6).abs() < 0.1, "{scenario}: the Rayleigh speed of the steel: {limit}");
        let cracks = s["cracks"].as_array().expect("cracks");
        assert!(!cracks.is_empty(), "{scenario} cracks");
        for c in cracks {
            let (max, mean) = (c["max_tip_speed"].as_f64().expect("max"), c["mean_tip_speed"].as_f64().expect("mean"));
            eprintln!("{scenario}: crack {} max {max:.0} m/s, mean {mean:.0} m/s", c["id"]);
            assert!(max <= limit && mean <= max && mean >= 0.0, "{scenario}: {c}");
        }
        assert!(cracks.iter().any(|c| c["max_tip_speed"].as_f64() > Some(0.0)), "{scenario}: some crack advanced");
        // Each crack's extent and where it started, so a reader can tell its bar
        // or notch: the bars' cracks lie in one bar each (y above or below 0.5).
        let corner = |c: &serde_json::Value, key: &str| -> Vec<f64> {
            c[key].as_array().expect(key).iter().map(|v| v.as_f64().expect("number")).collect()
        };
        for c in cracks {
            let (lo, hi) = (corner(c, "bbox_min"), corner(c, "bbox_max"));
            assert!((0..3).all(|i| lo[i] <= hi[i]), "{scenario}: {c}");
            let first = c["initiation_element"].as_u64().expect("initiation element");
            assert_eq!(c["surface_elements"][0].as_u64(), Some(first), "{scenario}: it starts on the surface");
        }
        if scenario == "jointed_bars" {
            let top = cracks.iter().filter(|c| corner(c, "bbox_min")[1] >= 0.5 - 1e-9).count();
            let bottom = cracks.iter().filter(|c| corner(c, "bbox_max")[1] <= 0.5 + 1e-9).count();
            assert_eq!((top, bottom), (1, 1), "one crack in each bar");
        }
        let (header, rows) = tests::read_csv(&out.join("history.csv"));
        let col = header.iter().position(|h| h == "tip_speed").expect("tip_speed column");
        let fastest = rows.iter().map(|r| r[col]).fold(0.0, f64::max);
        assert!(fastest > 0.0 && fastest <= limit, "{scenario}: history tip speed {fastest}");
    }
}

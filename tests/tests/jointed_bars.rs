//! The jointed-bars benchmark (BENCHMARKS.md section 2, paper section 5.2): where the
//! cracks start, that they run across the bars, and that they free them; the
//! point-symmetric variant as a test of symmetry.

use solver::crack::Crack;
use solver::math;

/// The area of a crack's triangles projected on the bar's section (m^2).
fn projected_on_section(c: &Crack) -> f64 {
    c.triangles.iter().map(|t| 0.5 * math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]))[0].abs()).sum()
}

/// The bars to `end` (s) with `overrides`.
fn bars(overrides: &[&str], end: f64) -> solver::Simulation {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let loaded = solver::scenario::load("jointed_bars", &o).expect("built-in");
    let mut sim = tests::simulation(&loaded, None);
    sim.advance_to(end, |_| {}).expect("run");
    sim
}

/// Whether a crack lies in the top bar (y >= 0.5) rather than the bottom one.
fn in_top_bar(c: &Crack) -> bool {
    c.triangles.iter().flatten().all(|p| p[1] >= 0.5 - 1e-9)
}

#[test]
fn the_unequal_bars_crack_at_their_joint_corners_the_longer_bar_first_and_the_mirror_image_swaps_them() {
    // BENCHMARKS.md: top bar 8.0 m (x in [0, 8]), bottom bar 7.0 m (x in [7.5, 14.5]).
    let sim = bars(&[], 3e-3);
    for c in &sim.state.cracks {
        eprintln!("bars 8.0 / 7.0 m: {}", tests::describe_crack(c));
    }
    let cracks = &sim.state.cracks;
    assert_eq!(cracks.len(), 2, "a crack in each bar");
    let (first, second) = (&cracks[0], &cracks[1]);
    // The top bar cracks first, on its inner surface (y = 0.5) next to its joint
    // corner (x = 7.5), and is cut through; the bottom bar follows at its corner
    // (x = 8.0). Both bars are pulled alike; each corner sees both bars' waves, and
    // the top corner sees the second one first (the bottom bar's wave runs 6.5 m
    // to the joint and 0.5 m on through the weld, 7.0 m, against the top bar's
    // 7.5 m to the bottom corner plus 0.5 m).
    assert!(in_top_bar(first) && !in_top_bar(second), "top bar first");
    let x = |c: &Crack| c.triangles[0][0][0];
    assert!(
        (x(first) - 7.5).abs() < 0.25 && (x(second) - 8.0).abs() < 0.5,
        "at the corners: {} {}",
        x(first),
        x(second)
    );
    assert!(
        second.initiation_time - first.initiation_time > 1e-4,
        "0.16 ms apart: {} {}",
        first.initiation_time,
        second.initiation_time
    );
    let (p1, p2) = (projected_on_section(first), projected_on_section(second));
    eprintln!("bars 8.0 / 7.0 m: projected on the section at 3 ms: {p1:.4}, {p2:.4} m^2 (section 0.25 m^2)");
    assert!(
        (p1 - 0.25).abs() < 0.02 * 0.25 && first.front.iter().all(|f| !f.active),
        "the top bar is cut through: {p1}"
    );
    // Measured 0.241 (96 %) at 3 ms, two fronts still open.
    assert!(p2 > 0.9 * 0.25, "the bottom bar nearly so: {p2}");
    // The mirror image (top 7.0 m, bottom 8.0 m): the same cracks in the other bars.
    let swapped = bars(&["mesh.top_length=7.0", "mesh.bottom_length=8.0"], 3e-3);
    let s = &swapped.state.cracks;
    assert_eq!(s.len(), 2);
    assert!(!in_top_bar(&s[0]) && in_top_bar(&s[1]), "bottom bar first once it is the longer one");
    for (a, b) in cracks.iter().zip(s) {
        assert_eq!(a.elements.len(), b.elements.len());
        assert!((a.initiation_time - b.initiation_time).abs() < 1e-9, "{} vs {}", a.initiation_time, b.initiation_time);
        assert!((a.area() - b.area()).abs() < 1e-3 * a.area());
    }
}

#[test]
fn equal_bars_crack_alike_and_the_cut_frees_the_bar() {
    // The former, point-symmetric geometry: two 7.5 m bars overlapping on [7, 7.5].
    let loaded = solver::scenario::load(
        "jointed_bars",
        &["mesh.top_length=7.5".to_string(), "mesh.bottom_length=7.5".to_string()],
    )
    .expect("built-in");
    let mut sim = tests::simulation(&loaded, None);
    // The pulled end's reaction (N), averaged before the crack and after it.
    let (mut before, mut after) = ((0.0, 0), (0.0, 0));
    sim.advance_to(6e-3, |s| {
        let f = s.reaction("right_end").expect("set")[0];
        let t = s.state.time;
        let slot = if (1.0e-3..=1.6e-3).contains(&t) {
            &mut before
        } else if t >= 4e-3 {
            &mut after
        } else {
            return;
        };
        slot.0 += f;
        slot.1 += 1;
    })
    .expect("run");
    let cracks = &sim.state.cracks;
    for c in cracks {
        eprintln!("bars: {}", tests::describe_crack(c));
    }
    // The bottom bar is y in [0, 0.5], x in [7, 14.5]; the joint (overlap) ends at
    // x = 7.5. Its inner surface is y = 0.5 beyond the overlap.
    let bottom: Vec<_> = cracks.iter().filter(|c| c.triangles.iter().flatten().all(|p| p[1] <= 0.5 + 1e-9)).collect();
    assert_eq!(bottom.len(), 1, "one crack in the bottom bar");
    let c = bottom[0];
    let first = &c.triangles[0];
    assert!(first.iter().any(|p| (p[1] - 0.5).abs() < 1e-9), "it starts on the inner surface y = 0.5: {first:?}");
    assert!(first.iter().all(|p| p[0] > 7.5 - 1e-9 && p[0] < 7.5 + 0.25), "next to the joint's end: {first:?}");
    // It runs across the whole section: no front left, and its triangles cover the
    // 0.5 x 0.5 m section when projected along the bar.
    let projected = projected_on_section(c);
    eprintln!("bars: bottom crack projected on the section {projected:.4} m^2 (section 0.25 m^2)");
    assert!(c.front.iter().all(|s| !s.active), "the crack should have crossed the bar");
    assert!((projected - 0.25).abs() < 0.01 * 0.25, "projected area {projected} vs the section's 0.25 m^2");
    // The freed bar rings like a free bar pulled at one end: a bar end moved at
    // v carries rho c A v; once the wave reflected from the crack's free faces is
    // back, the end has to hold the bar's particles back and the force is
    // -rho c A v (it stays in tension if the bar still holds).
    let m = &loaded.scenario.material;
    let rho_c_a_v = m.density * (m.youngs_modulus / m.density).sqrt() * 0.25 * 5.0;
    let (before, after) = (before.0 / before.1 as f64, after.0 / after.1 as f64);
    eprintln!(
        "bars: pulled end's force {:.2} MN before the crack (1-1.6 ms), {:.2} MN after it (4-6 ms); rho c A v = {:.2} MN",
        before / 1e6,
        after / 1e6,
        rho_c_a_v / 1e6
    );
    assert!((before - rho_c_a_v).abs() < 0.05 * rho_c_a_v, "before the crack: {before} vs {rho_c_a_v}");
    assert!(after < -0.5 * rho_c_a_v && after > -1.2 * rho_c_a_v, "after the crack: {after} vs -{rho_c_a_v}");
    // The geometry maps onto itself under the half turn (x, y) -> (14.5 - x, 1 - y)
    // that swaps the bars and their loads, so the top bar must do the same.
    assert_eq!(cracks.len(), 2, "one crack per bar");
    let top = cracks.iter().find(|x| x.id != c.id).expect("two cracks");
    // (Round-off differs between the bars, and plasticity amplifies it.)
    assert_eq!(top.elements.len(), c.elements.len());
    assert!((top.area() - c.area()).abs() < 1e-3 * c.area(), "mirror cracks: {} vs {}", top.area(), c.area());
    assert!((top.initiation_time - c.initiation_time).abs() < 1e-12);
}

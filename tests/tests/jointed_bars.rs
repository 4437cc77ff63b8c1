//! The jointed-bars benchmark (BENCHMARKS.md section 2, paper section 5.2): where the
//! crack starts, that it runs across the bar, and that it frees the bar.

use solver::math;

#[test]
fn a_crack_starts_on_the_bottom_bars_inner_surface_at_the_joint_and_frees_the_bar() {
    let loaded = solver::scenario::load("jointed_bars", &[]).expect("built-in");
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
    let projected: f64 =
        c.triangles.iter().map(|t| 0.5 * math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]))[0].abs()).sum();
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
    // that swaps the bars and their loads, so the top bar must do the same: the
    // paper's single crack needs its "non-symmetric geometric configuration", which
    // BENCHMARKS.md does not fix.
    assert_eq!(cracks.len(), 2, "one crack per bar");
    let top = cracks.iter().find(|x| x.id != c.id).expect("two cracks");
    // (Round-off differs between the bars, and plasticity amplifies it.)
    assert_eq!(top.elements.len(), c.elements.len());
    assert!((top.area() - c.area()).abs() < 1e-3 * c.area(), "mirror cracks: {} vs {}", top.area(), c.area());
    assert!((top.initiation_time - c.initiation_time).abs() < 1e-12);
}

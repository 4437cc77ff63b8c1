//! The jointed-bars benchmark (BENCHMARKS.md section 2, paper section 5.2): where the
//! crack starts, that it runs across the bar, and that it frees the bar.

use solver::math;

/// Largest plastic strain of any particle (the joint region is enriched).
fn max_particle_plastic_strain(sim: &solver::Simulation) -> f64 {
    sim.particles().into_iter().map(|(_, eps, _)| eps).fold(0.0, f64::max)
}

#[test]
fn a_crack_starts_on_the_bottom_bars_inner_surface_at_the_joint_and_frees_the_bar() {
    let loaded = solver::scenario::load("jointed_bars", &[]).expect("built-in");
    let mut sim = tests::simulation(&loaded, None);
    let mut at_4ms = None;
    sim.advance_to(6e-3, |s| {
        if at_4ms.is_none() && s.state.time >= 4e-3 {
            at_4ms = Some(max_particle_plastic_strain(s));
        }
    })
    .expect("run");
    let cracks = &sim.state.cracks;
    for c in cracks {
        eprintln!(
            "bars: crack {} initiated {:.3} ms, {} elements, area {:.4} m^2, {} active front segments, first triangle {:?}",
            c.id,
            1e3 * c.initiation_time,
            c.elements.len(),
            c.area(),
            c.front.iter().filter(|s| s.active).count(),
            c.triangles[0][0]
        );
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
    let projected: f64 = c
        .triangles
        .iter()
        .map(|t| 0.5 * math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]))[0].abs())
        .sum();
    eprintln!("bars: bottom crack projected on the section {projected:.4} m^2 (section 0.25 m^2)");
    assert!(c.front.iter().all(|s| !s.active), "the crack should have crossed the bar");
    assert!((projected - 0.25).abs() < 0.01 * 0.25, "projected area {projected} vs the section's 0.25 m^2");
    // The freed bar stops deforming plastically: from 4 to 6 ms the largest plastic
    // strain hardly moves (before the crack it grew from 0 to 2 % in 1 ms).
    let (before, after) = (at_4ms.expect("reached 4 ms"), max_particle_plastic_strain(&sim));
    eprintln!("bars: largest plastic strain {before:.5} at 4 ms, {after:.5} at 6 ms");
    assert!(after < 1.05 * before, "plastic strain still grows after the crack: {before} -> {after}");
    // The geometry maps onto itself under the half turn (x, y) -> (14.5 - x, 1 - y)
    // that swaps the bars and their loads, so the top bar must do the same: the
    // paper's single crack needs its "non-symmetric geometric configuration", which
    // BENCHMARKS.md does not fix.
    assert_eq!(cracks.len(), 2, "one crack per bar");
    let top = cracks.iter().find(|x| x.id != c.id).expect("two cracks");
    assert!((top.area() - c.area()).abs() < 1e-6 * c.area(), "mirror cracks: {} vs {}", top.area(), c.area());
    assert!((top.initiation_time - c.initiation_time).abs() < 1e-12);
}

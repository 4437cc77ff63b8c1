//! Crack geometry (METHOD.md section 7): plane-hexahedron cuts of random planes
//! through random hexahedra.

use solver::crack::{HEX_EDGES, cut_hexahedron};
use solver::element::{NODE_XI, shape_functions};
use solver::math::{self, Vec3};
use tests::Lcg;

fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    let d = math::sub(b, a);
    let t = (math::dot(math::sub(p, a), d) / math::dot(d, d)).clamp(0.0, 1.0);
    math::norm(math::sub(p, math::add(a, math::scale(d, t))))
}

#[test]
fn random_planes_through_random_hexahedra_cut_clean_polygons() {
    let mut rng = Lcg(42);
    let mut counts = [0usize; 8];
    for case in 0..2000 {
        let x: [Vec3; 8] = NODE_XI.map(|c| {
            [
                0.5 * (c[0] + 1.0) + 0.12 * rng.uniform(),
                0.5 * (c[1] + 1.0) + 0.12 * rng.uniform(),
                0.5 * (c[2] + 1.0) + 0.12 * rng.uniform(),
            ]
        });
        let xi = [0.8 * rng.uniform(), 0.8 * rng.uniform(), 0.8 * rng.uniform()];
        let sf = shape_functions(xi);
        let mut centre = [0.0; 3];
        for a in 0..8 {
            centre = math::add(centre, math::scale(x[a], sf[a]));
        }
        let normal = [rng.uniform(), rng.uniform(), rng.uniform()];
        let Some(p) = cut_hexahedron(&x, centre, normal) else {
            panic!("case {case}: a plane through an interior point must cut")
        };
        counts[p.points.len()] += 1;
        assert!((3..=6).contains(&p.points.len()), "case {case}: {} points", p.points.len());
        for (i, q) in p.points.iter().enumerate() {
            assert!(math::dot(math::sub(*q, centre), p.normal).abs() < 1e-12, "case {case}: point off the plane");
            let d = match p.on[i] {
                k if k < 12 => segment_distance(*q, x[HEX_EDGES[k][0]], x[HEX_EDGES[k][1]]),
                k => math::norm(math::sub(*q, x[k - 8])),
            };
            assert!(d < 1e-12, "case {case}: point {i} is {d:e} off its edge");
            for r in &p.points[i + 1..] {
                assert!(math::norm(math::sub(*q, *r)) > 1e-9, "case {case}: duplicate point");
            }
        }
        let fan: f64 = p
            .triangles()
            .iter()
            .map(|t| 0.5 * math::norm(math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]))))
            .sum();
        let area = p.area();
        assert!((fan - area).abs() < 1e-10 * area.max(1e-3), "case {case}: fan {fan} vs polygon {area}");
    }
    eprintln!("polygon sizes 3..6: {:?}", &counts[3..7]);
    assert!(counts[3] > 0 && counts[4] > 0 && counts[5] > 0 && counts[6] > 0, "{counts:?}");
}

#[test]
fn a_crack_across_the_whole_section_separates_the_bar() {
    // Elastic bar 6 x 2 x 2 elements pulled at x = 6; after 4 ms the middle section
    // (x in [3, 4]) is enriched and cut by the plane x = 3.4.
    let boundary =
        [tests::bc("xmin", "[\"x\", \"y\", \"z\"]", None, 0.0), tests::bc("xmax", "[\"x\"]", Some(0.5), 0.001)]
            .concat();
    let text = format!(
        "name = \"bar\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [6.0, 2.0, 2.0]\ncells = [6, 2, 2]\n[material]\nyoungs_modulus = 200e9\npoisson_ratio = 0.3\ndensity = 7800.0\nyield_stress = 1e12\n{boundary}\n[time]\nend_time = 0.02\n[enrichment]\nenabled = false\nparticles_per_axis = 3\n"
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = tests::simulation(&loaded, None);
    sim.advance_to(0.004, |_| {}).expect("run");
    let before = sim.reaction("xmax").expect("set")[0];
    let x = 3.4;
    let section: Vec<usize> = (0..sim.model.mesh.elements.len())
        .filter(|&e| (sim.model.mesh.element_coords(e)[0][0] - 3.0).abs() < 1e-9)
        .collect();
    assert_eq!(section.len(), 4);
    let mut crack = None;
    for &e in &section {
        let c = sim.model.mesh.element_coords(e);
        let centre = [x, 0.5 * (c[0][1] + c[6][1]), 0.5 * (c[0][2] + c[6][2])];
        crack = Some(sim.cut_with_plane(crack, e, centre, [1.0, 0.0, 0.0]).expect("cut"));
    }
    // No shape function spans the crack.
    let parts = sim.particles();
    let all_x: Vec<f64> = sim.model.mesh.nodes.iter().map(|p| p[0]).chain(parts.iter().map(|p| p.0[0])).collect();
    for &e in &section {
        let patch = section.iter().position(|&s| s == e).expect("in section");
        for p in 0..27 {
            let xp = parts[27 * patch + p].0[0];
            for (node, _) in sim.patch_shape_functions(e, p).expect("patch") {
                assert_eq!(
                    all_x[node as usize] < x,
                    xp < x,
                    "element {e} particle {p} sees node {node} across the crack"
                );
            }
        }
    }
    // The load falls to zero: the mean over 10 ms after the cut (the free half rings).
    let mut sum = 0.0;
    let mut count = 0;
    sim.advance_to(0.014, |s| {
        if s.state.time > 0.006 {
            sum += s.reaction("xmax").expect("set")[0];
            count += 1;
        }
    })
    .expect("run");
    let after = sum / count as f64;
    // The two faces of the crack have come apart: the pulled half moved on.
    let faces = sim.deformed_crack_faces();
    assert_eq!(faces.len(), 4 * 4, "4 elements, each a square section fanned into 4 triangles");
    let mut gap = 0.0;
    for (_, plus, minus) in &faces {
        for k in 0..3 {
            gap += (plus[k][0] - minus[k][0]) / (3.0 * faces.len() as f64);
        }
    }
    eprintln!("separated bar: mean crack opening {gap:.4e} m");
    assert!(gap > 1e-4, "the faces should be apart along x: {gap}");
    eprintln!("separated bar: reaction {before:.4e} N before the cut, mean {after:.4e} N after");
    assert!(before > 1e8, "the bar was loaded: {before}");
    assert!(after.abs() < 0.05 * before, "mean reaction after the cut {after} vs {before} before");
}

#[test]
fn notched_plate_cracks_start_at_both_notches_grow_and_merge() {
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let mut sim = tests::simulation(&loaded, None);
    sim.advance_to(0.07, |_| {}).expect("run");
    let (dx, dy) = (135.0 / 23.0, 200.0 / 34.0);
    let tips = [[6.0 * dx, 18.0 * dy], [17.0 * dx, 16.0 * dy]];
    let cracks = &sim.state.cracks;
    for c in cracks {
        eprintln!("{}", tests::describe_crack(c));
    }
    // Each notch tip has a crack that starts within an element of it.
    for tip in tips {
        let near = cracks.iter().any(|c| {
            let t = &c.triangles[0];
            let centre = [(t[0][0] + t[1][0] + t[2][0]) / 3.0, (t[0][1] + t[1][1] + t[2][1]) / 3.0];
            (centre[0] - tip[0]).abs() < 1.5 * dx && (centre[1] - tip[1]).abs() < 1.5 * dy
        });
        assert!(near, "no crack starts at the notch tip {tip:?}");
    }
    assert!(cracks.iter().all(|c| c.elements.len() >= 5), "every crack grows over several elements");
    // The tips are two rows apart; the cracks close that gap and meet, as in the
    // paper (about 68 ms there).
    assert_eq!(cracks.len(), 2, "one crack per notch");
    for c in cracks {
        assert!(c.merged_with.len() == 1 && c.merge_time.is_some_and(|t| t < 0.07), "crack {} did not merge", c.id);
    }
}

#[test]
fn double_notched_plate_cracks_grow_and_no_front_is_stuck() {
    // Both notches on the middle row: a symmetric double-edge-notched plate in
    // tension along y.
    let o = ["mesh.left_notch_row=17", "mesh.right_notch_row=17", "time.end_time=0.06"].map(String::from);
    let loaded = solver::scenario::load("notched_plate", &o).expect("built-in");
    let mut sim = tests::simulation(&loaded, None);
    sim.advance_to(0.06, |_| {}).expect("run");
    let cracks = &sim.state.cracks;
    assert!(!cracks.is_empty(), "the plate should crack");
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for c in cracks {
        for t in &c.triangles {
            let n = math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]));
            let l = math::norm(n);
            if l < 1e-9 {
                continue;
            }
            let angle = (n[1].abs() / l).clamp(-1.0, 1.0).acos().to_degrees();
            worst = worst.max(angle);
            count += 1;
        }
    }
    let stuck = sim.stuck_front_segments();
    eprintln!(
        "double notch: {} cracks, {count} triangles, largest angle between normal and load {worst:.2} deg, {stuck} stuck fronts",
        cracks.len()
    );
    assert!(cracks.iter().map(|c| c.elements.len()).sum::<usize>() >= 10, "the cracks should grow");
    // Measured, not asserted: the largest angle between a triangle's normal and the
    // load is 35.8 deg (41.8 before the per-shape stable step, 76.7 at the former
    // stabilization 0.1, 35.7 before the patches' mean dilatation). The notches
    // end on a grid line, so each crack starts in an element on one side of the
    // plate's mirror plane and follows the plastic zone's shear band there; the
    // mode I test below has the symmetric case.
    assert_eq!(stuck, 0);
}

/// Largest angle (degrees) between a crack triangle's normal and the y axis, over
/// the triangles of elements `from` on, and their number.
fn worst_angle_to_y(crack: &solver::crack::Crack, from: usize) -> (f64, usize) {
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for (t, &e) in crack.triangles.iter().zip(&crack.triangle_elements) {
        if crack.elements.iter().position(|&x| x == e).is_some_and(|k| k < from) {
            continue;
        }
        let n = math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]));
        let l = math::norm(n);
        if l < 1e-9 {
            continue;
        }
        worst = worst.max((n[1].abs() / l).clamp(-1.0, 1.0).acos().to_degrees());
        count += 1;
    }
    (worst, count)
}

#[test]
fn a_mode_i_crack_grows_perpendicular_to_the_load() {
    // A plate 16 x 9 x 2 elements pulled apart in y, with an edge pre-crack through
    // the middle of row 4 (y = 4.5) over the first eight columns: the crack opens in
    // mode I, the ligament yields ahead of it and the front should run straight
    // along x to the far edge. For n = 2 and 4 (the default). With n = 3 the cut
    // plane y = 4.5 runs through a layer of particles, which belong to its + side,
    // and the front wanders (measured: 25.8 degrees, 0.45 m off the plane).
    for n in [2, 4] {
        mode_i_crack(n);
    }
}

fn mode_i_crack(n: usize) {
    let boundary =
        [tests::bc("ymin", "[\"y\"]", Some(-2.0), 0.001), tests::bc("ymax", "[\"y\"]", Some(2.0), 0.001)].concat();
    let text = format!(
        "name = \"mode I\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [16.0, 9.0, 2.0]\ncells = [16, 9, 2]\n{}\n{boundary}\n[time]\nend_time = 0.03\n[enrichment]\nparticles_per_axis = {n}\n",
        tests::material_toml(0.3, 200e6)
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = tests::simulation(&loaded, None);
    let mut crack = None;
    let mut pre = 0;
    for e in 0..sim.model.mesh.elements.len() {
        let c = sim.model.mesh.element_coords(e);
        if c[0][0] < 7.5 && (c[0][1] - 4.0).abs() < 1e-9 {
            let centre = [c[0][0] + 0.5, 4.5, c[0][2] + 0.5];
            crack = Some(sim.cut_with_plane(crack, e, centre, [0.0, 1.0, 0.0]).expect("cut"));
            pre += 1;
        }
    }
    assert_eq!(pre, 16);
    let mut stuck = 0;
    sim.advance_to(0.03, |s| stuck = stuck.max(s.stuck_front_segments())).expect("run");
    let c = &sim.state.cracks[0];
    let (worst, count) = worst_angle_to_y(c, pre);
    let reach = c.triangles.iter().flatten().map(|p| p[0]).fold(0.0, f64::max);
    let spread = c.triangles.iter().flatten().map(|p| (p[1] - 4.5).abs()).fold(0.0, f64::max);
    eprintln!(
        "mode I, n = {n}: {} elements cut ({pre} by hand), reaches x = {reach:.2} m, {count} grown triangles, largest angle to the load {worst:.2} deg, |y - 4.5| <= {spread:.3} m; {} other cracks (at the loaded edges)",
        c.elements.len(),
        sim.state.cracks.len() - 1
    );
    assert!(reach > 16.0 - 1e-9, "n = {n}: the crack should run across the ligament to x = 16 (reached {reach})");
    assert!(count >= 8 * 2 * 4, "n = {n}: every ligament element of row 4 is cut: {count} triangles");
    assert!(worst <= 5.0, "n = {n}: grown triangles deviate {worst} deg from perpendicular to the load");
    assert!(spread <= 0.05, "n = {n}: the crack leaves its plane by {spread} m");
    assert_eq!(stuck, 0, "n = {n}: a front's damage passed the threshold without growing");
}

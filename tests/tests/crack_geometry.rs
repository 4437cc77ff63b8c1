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

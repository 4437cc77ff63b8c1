//! Whether a point lies on the boundary of the convex hull of the nodes it
//! sees: at a vertex of it, or on an edge or a face.
//!
//! There the maximum-entropy functions degenerate (at a vertex to the
//! Kronecker delta, the only non-negative weights that reproduce the point)
//! and Newton's `lambda` runs off to infinity; whether it stopped first on its
//! residual test, on the hull certificate or on its iteration limit was left
//! to round-off, so the notched plate in m and in mm parted at such particles
//! (docs/METHOD.md section 8.4). The tests here are geometric and work on unit
//! directions, so they decide the same way in every unit system; `gmf` gives
//! the points they find Shepard functions.

use crate::math::{self, Vec3};

/// Smallest margin (the sine of the angle between the separating plane and the
/// nearest other node's direction) at which a node counts as a vertex of the
/// hull. Below it the node is treated as any other point (Newton decides), as
/// a node on a face or inside the hull is.
pub const VERTEX_MARGIN: f64 = 1e-6;

/// Whether the node at `y[own] = 0` (coordinates relative to it) is a vertex of
/// the convex hull of all of `y`, by a margin above [`VERTEX_MARGIN`]: some
/// plane through it has every other node strictly on one side.
pub fn is_vertex(y: &[Vec3], own: usize) -> bool {
    let others = y.iter().enumerate().filter(|(i, _)| *i != own).map(|(_, v)| *v);
    separated(others, VERTEX_MARGIN)
}

/// Smallest margin (as [`VERTEX_MARGIN`]) at which a point counts as clearly
/// outside the hull of the nodes ([`is_outside`]).
pub const OUTSIDE_MARGIN: f64 = 1e-3;

/// Whether the point at the origin lies clearly outside the convex hull of
/// `y` (coordinates relative to it): some plane through it has every node
/// strictly on one side, by a margin above [`OUTSIDE_MARGIN`] (a face point
/// of a cell that reaches past a crack, seen from the nodes on the
/// particle's side).
pub fn is_outside(y: &[Vec3]) -> bool {
    separated(y.iter().copied(), OUTSIDE_MARGIN)
}

/// Whether some plane through the origin has every point of `y` strictly on
/// one side, the sine of the angle between the plane and each point's
/// direction above `margin`; false if a point is at the origin.
fn separated(y: impl Iterator<Item = Vec3>, margin: f64) -> bool {
    let dirs: Vec<Vec3> = y.map(|v| math::scale(v, 1.0 / math::norm(v))).collect();
    if dirs.iter().any(|d| !d.iter().all(|c| c.is_finite())) {
        // A point at the origin: no direction to it.
        return false;
    }
    let Some(x) = min_norm_point(&dirs) else { return false };
    let n = math::norm(x);
    // The min-norm point `x` of the directions' hull has `u . x >= |x|^2` for
    // every direction `u`; checked here, so the answer is a certificate and not
    // the algorithm's word.
    n > margin && dirs.iter().all(|u| math::dot(*u, x) / n > margin)
}

/// Whether the point at the origin lies on the boundary of the convex hull of
/// `y` (coordinates relative to it), or outside: some plane through it has
/// every node on one side, to within `tol` of each node's distance (the sine
/// of an angle). Such a plane can be turned about the point until it touches
/// two nodes, so the planes through two nodes' directions are the candidates:
/// O(n^3), for the converged points [`inside_by_weights`] leaves open.
pub fn on_boundary(y: &[Vec3], tol: f64) -> bool {
    let scale = y.iter().map(|v| math::norm(*v)).fold(0.0, f64::max);
    let u: Vec<Vec3> =
        y.iter().filter(|v| math::norm(**v) > 1e-12 * scale).map(|v| math::scale(*v, 1.0 / math::norm(*v))).collect();
    if u.len() < 3 {
        return true;
    }
    let one_side = |n: Vec3| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in &u {
            let d = math::dot(*v, n);
            lo = lo.min(d);
            hi = hi.max(d);
            if lo < -tol && hi > tol {
                return false;
            }
        }
        true
    };
    for a in 0..u.len() {
        for b in a + 1..u.len() {
            let c = math::cross(u[a], u[b]);
            let len = math::norm(c);
            if len > 1e-9 && one_side(math::scale(c, 1.0 / len)) {
                return true;
            }
        }
    }
    false
}

/// Whether non-negative weights `psi` of the nodes `y` (coordinates relative
/// to the point) with `sum psi y = r` prove that [`on_boundary`] with `tol`
/// is false: a cheap certificate for the converged max-ent weights, so the
/// O(n^3) search runs only near the boundary. With `w_i = psi_i |y_i| / W`
/// (`W` their sum) and unit directions `u_i`, `sum w u = r / W`, of length
/// `rho`. If all `a_i = u_i . n >= -tol` for some unit `n`, then
/// `w_i |a_i| <= tol + rho` for every `i`, so `n^T S n <= m (tol + rho)` for
/// `S = sum w u u^T` (`m` nodes); `S` has trace 1, so its smallest
/// eigenvalue is at least `4 det S`. Hence `4 det S` above that bound (with a
/// margin for round-off) rules every such plane out.
pub fn inside_by_weights(y: &[Vec3], psi: &[f64], r: Vec3, tol: f64) -> bool {
    let scale = y.iter().map(|v| math::norm(*v)).fold(0.0, f64::max);
    let (mut s, mut total, mut m) = ([[0.0; 3]; 3], 0.0, 0usize);
    for (v, &p) in y.iter().zip(psi) {
        let len = math::norm(*v);
        if len <= 1e-12 * scale || p <= 0.0 {
            continue;
        }
        let (w, u) = (p * len, math::scale(*v, 1.0 / len));
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] += w * u[a] * u[b];
            }
        }
        total += w;
        m += 1;
    }
    if !(total > 0.0) {
        return false;
    }
    let s = s.map(|row| row.map(|x| x / total));
    let rho = math::norm(r) / total;
    4.0 * math::det(&s) > 2.0 * m as f64 * (tol + rho) + 1e-12
}

/// The point of smallest norm in the convex hull of `p` (Wolfe's algorithm,
/// 1976: a corral of at most four points, whose affine min-norm point moves
/// toward the origin until no point of `p` lies beyond it). `None` for no
/// points or a degenerate corral.
fn min_norm_point(p: &[Vec3]) -> Option<Vec3> {
    let first = (0..p.len()).min_by(|&a, &b| math::norm(p[a]).total_cmp(&math::norm(p[b])))?;
    let mut corral = vec![first];
    let mut w = vec![1.0];
    let mut x = p[first];
    for _ in 0..4 * p.len() + 8 {
        let (j, xp) = (0..p.len()).map(|i| (i, math::dot(x, p[i]))).min_by(|a, b| a.1.total_cmp(&b.1))?;
        if math::dot(x, x) - xp <= 1e-14 || corral.contains(&j) || corral.len() == 4 {
            return Some(x);
        }
        corral.push(j);
        w.push(0.0);
        // Minor cycles: the affine min-norm point of the corral, or as far
        // toward it as the weights stay non-negative, dropping the points whose
        // weight reaches zero.
        loop {
            let v = affine_min_norm(p, &corral)?;
            if v.iter().all(|vi| *vi > 1e-14) {
                w = v;
                break;
            }
            let theta = w
                .iter()
                .zip(&v)
                .filter(|(wi, vi)| **vi <= 1e-14 && **wi - **vi > 0.0)
                .map(|(wi, vi)| wi / (wi - vi))
                .fold(1.0, f64::min);
            for (wi, vi) in w.iter_mut().zip(&v) {
                *wi = (1.0 - theta) * *wi + theta * vi;
            }
            let mut k = 0;
            while k < corral.len() {
                if w[k] <= 1e-14 {
                    corral.remove(k);
                    w.remove(k);
                } else {
                    k += 1;
                }
            }
            if corral.is_empty() {
                return None;
            }
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|wi| *wi /= total);
        }
        x = corral.iter().zip(&w).fold([0.0; 3], |acc, (&i, wi)| math::add(acc, math::scale(p[i], *wi)));
    }
    Some(x)
}

/// The weights `v` (summing to one) of the point of smallest norm in the affine
/// hull of `p[corral]`: `G v + mu 1 = 0`, `1 . v = 1`, `G` the Gram matrix.
/// `None` if the corral is affinely dependent.
fn affine_min_norm(p: &[Vec3], corral: &[usize]) -> Option<Vec<f64>> {
    let m = corral.len();
    let k = m + 1;
    let mut a = [[0.0f64; 6]; 5];
    for (r, &i) in corral.iter().enumerate() {
        for (c, &j) in corral.iter().enumerate() {
            a[r][c] = math::dot(p[i], p[j]);
        }
        a[r][m] = 1.0;
        a[m][r] = 1.0;
    }
    a[m][k] = 1.0;
    // Gaussian elimination with partial pivoting on the k x (k + 1) system.
    for col in 0..k {
        let piv = (col..k).max_by(|&r, &s| a[r][col].abs().total_cmp(&a[s][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        for r in 0..k {
            if r != col {
                let f = a[r][col] / a[col][col];
                for c in col..=k {
                    a[r][c] -= f * a[col][c];
                }
            }
        }
    }
    Some((0..m).map(|r| a[r][k] / a[r][r]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_corner_is_a_vertex_and_a_face_or_inner_node_is_not() {
        let corners: Vec<Vec3> = crate::element::NODE_XI.to_vec();
        let rel = |c: Vec3| corners.iter().map(|p| math::sub(*p, c)).collect::<Vec<_>>();
        assert!((0..8).all(|i| is_vertex(&rel(corners[i]), i)), "a cube's corners");
        // The centre of a face, as a node of the set: on the hull, not a vertex.
        let mut with_face = corners.clone();
        with_face.push([0.0, 0.0, -1.0]);
        let y: Vec<Vec3> = with_face.iter().map(|p| math::sub(*p, [0.0, 0.0, -1.0])).collect();
        assert!(!is_vertex(&y, 8));
        // The centre, as a node: inside.
        assert!(!is_vertex(&rel([0.0; 3]).into_iter().chain([[0.0; 3]]).collect::<Vec<_>>(), 8));
        // The middle of an edge: on the hull, not a vertex.
        let mut with_edge = corners.clone();
        with_edge.push([0.0, -1.0, -1.0]);
        let y: Vec<Vec3> = with_edge.iter().map(|p| math::sub(*p, [0.0, -1.0, -1.0])).collect();
        assert!(!is_vertex(&y, 8));
    }

    #[test]
    fn the_answer_does_not_depend_on_the_unit_of_length() {
        // A thin, nearly flat set (7e-4 thick, as at the plate's parting
        // particle): its own node, three nodes on a line through it, two more.
        let y = |s: f64| -> Vec<Vec3> {
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0], [1.5, 1.0, 7e-4], [2.5, -1.0, 7e-4]]
                .iter()
                .map(|p| p.map(|c| c * s))
                .collect()
        };
        for s in [1.0, 1e-3, 1e3, 2.5e-2] {
            assert!(is_vertex(&y(s), 0), "the end of the line is a vertex at scale {s}");
            assert!(!is_vertex(&y(s), 1), "a node inside the line's segment is not, at scale {s}");
        }
    }

    #[test]
    fn a_point_on_an_edge_or_face_is_on_the_boundary_and_an_inner_one_is_not() {
        let corners: Vec<Vec3> = crate::element::NODE_XI.to_vec();
        let rel = |c: Vec3, scale: f64| -> Vec<Vec3> {
            corners.iter().map(|p| math::scale(math::sub(*p, c), scale)).collect()
        };
        for scale in [1.0, 1e-3, 1e3] {
            assert!(on_boundary(&rel([0.0, -1.0, -1.0], scale), 1e-6), "an edge's middle");
            assert!(on_boundary(&rel([0.2, -0.3, -1.0], scale), 1e-6), "on a face");
            assert!(on_boundary(&rel([0.0, 0.0, -1.0 + 1e-8], scale), 1e-6), "1e-8 inside a face");
            assert!(!on_boundary(&rel([0.0, 0.0, -1.0 + 1e-3], scale), 1e-6), "1e-3 inside a face");
            assert!(!on_boundary(&rel([0.1, 0.2, 0.3], scale), 1e-6), "inside");
            assert!(on_boundary(&rel([0.0, 0.0, -1.5], scale), 1e-6), "outside");
        }
        // The plate's case: a particle on the line from an element's corner
        // through the particles on its diagonal, every other node on one side.
        let y = [
            [-0.0877, -0.0879, -0.1121],
            [0.0, 0.0, 0.0],
            [0.1754, 0.1758, 0.2242],
            [0.35, 0.0, 0.0],
            [0.0, 0.0, 0.45],
            [0.35, 0.18, 0.22],
        ];
        assert!(on_boundary(&y, 1e-6));
    }

    #[test]
    fn a_point_past_a_face_of_a_box_is_outside_and_one_on_it_or_inside_is_not() {
        // The 8 corners and the centre of the box [0, 2] x [0, 1] x [0, 1].
        let mut nodes: Vec<Vec3> =
            (0..8).map(|a| [2.0 * (a & 1) as f64, (a >> 1 & 1) as f64, (a >> 2) as f64]).collect();
        nodes.push([1.0, 0.5, 0.5]);
        let at = |x: Vec3| -> Vec<Vec3> { nodes.iter().map(|p| math::sub(*p, x)).collect() };
        for (x, outside) in [
            ([2.3, 0.5, 0.5], true),
            ([1.0, -0.01, 0.5], true),
            ([-1.0, 2.0, 3.0], true),
            ([2.0, 0.5, 0.5], false),
            ([1.0, 0.5, 1.0], false),
            ([0.4, 0.3, 0.9], false),
            ([0.0, 0.0, 0.0], false),
            // Past a face by 1e-5 of the box: a sine below the margin.
            ([1.0, 0.5, 1.0 + 1e-5], false),
        ] {
            assert_eq!(is_outside(&at(x)), outside, "{x:?}");
            // Scale-free: the same answer in mm.
            let mm: Vec<Vec3> = at(x).iter().map(|v| math::scale(*v, 1e3)).collect();
            assert_eq!(is_outside(&mm), outside, "{x:?} in mm");
        }
    }

    #[test]
    fn random_sets_agree_with_a_brute_force_separation_test() {
        // Brute force: a node is a vertex iff some plane through it and two
        // others (or through it alone, normal to a node's direction) leaves all
        // the rest strictly on one side.
        let mut uniform = math::test_uniform(12345);
        let mut rnd = || uniform() * 2.0 - 1.0;
        let mut vertices = 0;
        for _ in 0..300 {
            let n = 4 + (rnd().abs() * 10.0) as usize;
            let mut y: Vec<Vec3> = (0..n).map(|_| [rnd(), rnd(), rnd()]).collect();
            // Half the sets: every node in one half-space, so node 0 is a vertex.
            if rnd() > 0.0 {
                y.iter_mut().for_each(|v| v[2] = v[2].abs() + 0.05);
            }
            y[0] = [0.0; 3];
            let u: Vec<Vec3> = y[1..].iter().map(|v| math::scale(*v, 1.0 / math::norm(*v))).collect();
            let separated_by = |d: Vec3| {
                let dn = math::norm(d);
                dn > 0.0 && u.iter().all(|v| math::dot(*v, d) / dn > 1e-9)
            };
            let mut brute = u.iter().any(|d| separated_by(*d));
            for a in 0..u.len() {
                for b in 0..u.len() {
                    let c = math::cross(u[a], u[b]);
                    // Tilted a little toward both, so the touching nodes are strictly inside.
                    let tilt = math::scale(math::add(u[a], u[b]), 1e-7);
                    brute |= separated_by(math::add(c, tilt)) || separated_by(math::sub(tilt, c));
                }
            }
            let fast = is_vertex(&y, 0);
            // The fast test may say "not a vertex" for margins below VERTEX_MARGIN only.
            assert!(!fast || brute, "is_vertex says yes, brute force no: {y:?}");
            if brute && !fast {
                let x = min_norm_point(&u).expect("some point");
                assert!(math::norm(x) < 1e-5, "a clear vertex missed: margin {} in {y:?}", math::norm(x));
            }
            vertices += fast as usize;
        }
        assert!(vertices > 100, "{vertices} of 300 sets had node 0 as a vertex");
    }

    #[test]
    fn weights_certify_only_points_the_search_finds_inside() {
        // Random node sets, points inside, near and outside them, random
        // positive weights with their residual `sum psi y`: the certificate
        // may only rule the boundary out where `on_boundary` does too, and
        // must do so for a point well inside.
        let mut uniform = math::test_uniform(11);
        let mut rnd = || uniform() * 2.0 - 1.0;
        let (mut certified, mut searched) = (0, 0);
        for _ in 0..2000 {
            let n = 6 + (rnd().abs() * 30.0) as usize;
            let y: Vec<Vec3> = (0..n).map(|_| [rnd(), rnd() + 0.3 * rnd(), rnd()]).collect();
            let psi: Vec<f64> = (0..n).map(|_| rnd().abs().powi(3)).collect();
            let total: f64 = psi.iter().sum();
            let psi: Vec<f64> = psi.iter().map(|p| p / total).collect();
            let r = y.iter().zip(&psi).fold([0.0; 3], |acc, (v, p)| math::add(acc, math::scale(*v, *p)));
            // The point moved onto the weights' centroid, so the residual is small.
            let y: Vec<Vec3> = y.iter().map(|v| math::sub(*v, math::scale(r, 0.999))).collect();
            let r = math::scale(r, 0.001);
            if inside_by_weights(&y, &psi, r, 1e-6) {
                certified += 1;
                assert!(!on_boundary(&y, 1e-6), "certified, yet on the boundary: {y:?}");
            } else {
                searched += 1;
            }
        }
        assert!(certified > 1000, "{certified} certified, {searched} left to the search");
        // A box's centre with equal weights: certified; the centre of a face,
        // with weights on that face's corners that sum it exactly (no
        // residual): not.
        let corners: Vec<Vec3> = crate::element::NODE_XI.to_vec();
        let even = [0.125; 8];
        assert!(inside_by_weights(&corners, &even, [0.0; 3], 1e-6));
        let face: Vec<Vec3> = corners.iter().map(|p| math::sub(*p, [0.0, 0.0, -1.0])).collect();
        let on_face: Vec<f64> = face.iter().map(|v| if v[2] == 0.0 { 0.25 } else { 0.0 }).collect();
        let r = face.iter().zip(&on_face).fold([0.0; 3], |acc, (v, p)| math::add(acc, math::scale(*v, *p)));
        assert_eq!(r, [0.0; 3]);
        assert!(!inside_by_weights(&face, &on_face, r, 1e-6));
    }
}

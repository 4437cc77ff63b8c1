//! GMF convex approximation in maximum-entropy form (METHOD.md section 2, Eqs. 1-12).
//!
//! For a point `x` and nodes `X_I` with prior weights `w_I`, `y_I = X_I - x`:
//! `Psi_I = w_I exp(lambda . y_I) / Z`, with `lambda` the minimiser of the convex
//! `log Z(lambda)` (Newton: gradient `R = sum Psi y`, Hessian `H = sum Psi y y^T - R R^T`),
//! so that `sum Psi_I y_I = 0` (linear reproduction). Gradients in closed form:
//! `grad Psi_I = Psi_I [(g_I - gbar) + (I - A)^T H^-1 y_I]`, `g_I = grad_x log w_I`,
//! `gbar = sum Psi g`, `A = sum Psi y (x) (g - gbar)`.
//!
//! Node sets of lower dimension are supported when they are axis-aligned (a
//! direction in which every `y_I` vanishes is left out of the solve).
//!
//! The one place the solver still takes `exp` and `ln` from the platform's libm
//! (glibc on the desktop, compiler-builtins' on wasm32), so the browser's shape
//! functions can differ from the desktop's in the last bit. With the `libm`
//! crate here, the plate in m and its twin in mm parted at 40.7 ms: a point on
//! an edge of the hull of the nodes it sees converged in 48 Newton iterations
//! in one and took 104 in the other, and the boundary check after 60 gave it
//! Shepard functions in only one of them. ARCHITECTURE.md, "What is
//! bit-identical where", has the rest.
#![allow(clippy::disallowed_methods)]

use crate::math::{self, Vec3};

/// The prior weight `w(r)` of a node at distance `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Prior {
    /// `w = 1`: Sukumar's maximum entropy.
    Uniform,
    /// `w = exp(-beta r^2)`: Arroyo-Ortiz local max-ent (`beta = gamma / h^2`, 1/m^2).
    Gaussian {
        /// Locality `beta` (1/m^2), > 0.
        beta: f64,
    },
    /// Cubic B-spline of `r / support` (compact support, m).
    Spline {
        /// Support radius (m), > 0.
        support: f64,
    },
}

impl Prior {
    /// `(w, dlogw/dr / r)` at distance `r`; the second factor times `-y` is `grad_x log w`.
    fn weight(&self, r: f64) -> (f64, f64) {
        match *self {
            Prior::Uniform => (1.0, 0.0),
            Prior::Gaussian { beta } => ((-beta * r * r).exp(), -2.0 * beta),
            Prior::Spline { support } => {
                let q = r / support;
                let (w, dw) = if q <= 0.5 {
                    (2.0 / 3.0 - 4.0 * q * q + 4.0 * q * q * q, -8.0 * q + 12.0 * q * q)
                } else if q < 1.0 {
                    let s = 1.0 - q;
                    (4.0 / 3.0 * s * s * s, -4.0 * s * s)
                } else {
                    (0.0, 0.0)
                };
                // d log w / dr = dw / (w support); divided by r for the vector form.
                // At r = 0 the factor multiplies y = 0, so any finite value does.
                if w > 0.0 && r > 0.0 { (w, dw / (w * support * r)) } else { (w, 0.0) }
            }
        }
    }
}

/// The shape functions at a point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gmf {
    /// `Psi_I`, one per node.
    pub psi: Vec<f64>,
    /// `grad Psi_I` (1/m), one per node.
    pub grad: Vec<Vec3>,
    /// The Lagrange multiplier `lambda` (1/m).
    pub lambda: Vec3,
    /// Newton iterations taken (for Shepard functions, before giving up).
    pub iterations: usize,
    /// The point is not strictly inside the convex hull of the nodes (next to a
    /// crack, say): these are Shepard functions (zeroth order, `lambda = 0`).
    pub shepard: bool,
}

/// Why shape functions could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GmfError {
    /// No node has a positive prior weight at the point.
    #[error("no node within the support of the point {point:?}")]
    NoNodes {
        /// The point.
        point: Vec3,
    },
    /// Newton did not converge (the point is outside the nodes' convex hull, or the
    /// nodes are degenerate).
    #[error(
        "max-ent Newton did not converge at {point:?} after {iterations} iterations (residual {residual:.3e}) over {nodes} nodes: the point is not inside their convex hull"
    )]
    NotConverged {
        /// The point.
        point: Vec3,
        /// Iterations taken.
        iterations: usize,
        /// Final residual `|R|`.
        residual: f64,
        /// Number of nodes.
        nodes: usize,
    },
}

const MAX_ITERATIONS: usize = 200;
/// Line searches in a row that find no decrease of `log Z` for any step down to
/// 1e-6 of Newton's (round-off reached without the residual tolerance), after
/// which the point counts as on or outside the hull. Inside the hull Newton
/// converges without one (none of the notched plate's 41,000 converged points had
/// one); points beyond a crack, outside or on the hull of what they see, stall
/// step after step, and running on to `MAX_ITERATIONS` at 20 evaluations per step
/// was 95 % of the plate's shape-function work.
const MAX_STALLS: usize = 3;
/// `|lambda| * node-set size` beyond which the point counts as outside the hull
/// (inside it lambda converges; a point at 1/1000 of the set's size from a hull
/// face needs about 1000).
const HULL_LIMIT: f64 = 2.0e3;

/// Distance from the hull's boundary, relative to the node set's size, within
/// which a point may count as on the boundary (Shepard functions). No point
/// farther inside can pass the certificate (for any direction some node lies
/// that far ahead). For a point on a face, Newton's direction aligns with the
/// face normal to about 1e-6 within a few steps and then no better than 1e-9
/// (round-off); 1e-9 left the outcome to round-off (the plate in mm and in m
/// differed), 1e-6 decides at the same early step in both.
const HULL_TOUCH: f64 = 1e-6;

/// Smallest residual, relative to the node set's size, at which the hull
/// certificate is tested: below it the direction `-R / |R|` is round-off (a
/// point 1.3e-6 inside a face passed the certificate at 2e-12 in mm but not in
/// m, where Newton converged instead). Outside the hull the residual stays above
/// the distance to it, so outside points are still caught.
const CERTIFICATE_RESIDUAL: f64 = 1e-8;

/// Longest Newton step in `|d lambda| * node-set size`; with `MAX_ITERATIONS`
/// steps lambda can reach twice `HULL_LIMIT`.
const TRUST: f64 = 20.0;

/// Fills `psi` at `lambda` and returns `log Z` (exponents shifted by their maximum).
fn evaluate(y: &[Vec3], wg: &[(f64, f64)], lambda: Vec3, psi: &mut [f64]) -> f64 {
    let shift = y.iter().map(|v| math::dot(lambda, *v)).fold(f64::NEG_INFINITY, f64::max);
    let mut z = 0.0;
    for i in 0..y.len() {
        psi[i] = wg[i].0 * (math::dot(lambda, y[i]) - shift).exp();
        z += psi[i];
    }
    for p in psi.iter_mut() {
        *p /= z;
    }
    z.ln() + shift
}

/// Residual `R = sum Psi y` and Hessian `H = sum Psi y y^T - R R^T`, with the
/// directions in which the node set has no extent replaced by identity rows.
fn moments(y: &[Vec3], psi: &[f64], active: [bool; 3]) -> (Vec3, [[f64; 3]; 3]) {
    let mut r = [0.0; 3];
    let mut h = [[0.0; 3]; 3];
    for (yi, p) in y.iter().zip(psi) {
        for a in 0..3 {
            r[a] += p * yi[a];
            for b in 0..3 {
                h[a][b] += p * yi[a] * yi[b];
            }
        }
    }
    for a in 0..3 {
        for b in 0..3 {
            h[a][b] -= r[a] * r[b];
        }
    }
    for a in 0..3 {
        if !active[a] {
            r[a] = 0.0;
            for b in 0..3 {
                h[a][b] = 0.0;
                h[b][a] = 0.0;
            }
            h[a][a] = 1.0;
        }
    }
    (r, h)
}

/// Shepard functions `Psi_I = w_I / sum w` and their gradients `Psi_I (g_I - gbar)`.
/// `iterations` is what Newton took before giving up.
fn shepard(y: &[Vec3], wg: &[(f64, f64)], active: [bool; 3], iterations: usize) -> Gmf {
    let total: f64 = wg.iter().map(|(w, _)| w).sum();
    let psi: Vec<f64> = wg.iter().map(|(w, _)| w / total).collect();
    let g: Vec<Vec3> = y.iter().zip(wg).map(|(v, (_, c))| math::scale(*v, -c)).collect();
    let mut gbar = [0.0; 3];
    for (gi, p) in g.iter().zip(&psi) {
        gbar = math::add(gbar, math::scale(*gi, *p));
    }
    let grad = g
        .iter()
        .zip(&psi)
        .map(|(gi, p)| {
            let mut t = math::scale(math::sub(*gi, gbar), *p);
            for k in 0..3 {
                if !active[k] {
                    t[k] = 0.0;
                }
            }
            t
        })
        .collect();
    Gmf { psi, grad, lambda: [0.0; 3], iterations, shepard: true }
}

/// GMF shape functions and gradients of `nodes` at `x`.
///
/// A point on the boundary of the nodes' convex hull (next to a crack, which
/// hides the far side) gets Shepard functions: at a vertex (decided before
/// Newton), on a face (the certificate), on an edge or a face where Newton
/// converged (checked after it, `hull::on_boundary`), or outside.
pub fn gmf(nodes: &[Vec3], x: Vec3, prior: Prior) -> Result<Gmf, GmfError> {
    solve(nodes, x, prior, true)
}

/// [`gmf`]; with `shortcut`, a point clearly outside the hull gets its
/// Shepard functions without Newton (the tests compare both ways).
fn solve(nodes: &[Vec3], x: Vec3, prior: Prior, shortcut: bool) -> Result<Gmf, GmfError> {
    let n = nodes.len();
    let y: Vec<Vec3> = nodes.iter().map(|p| math::sub(*p, x)).collect();
    let wg: Vec<(f64, f64)> = y.iter().map(|yi| prior.weight(math::norm(*yi))).collect();
    if wg.iter().all(|(w, _)| *w <= 0.0) {
        return Err(GmfError::NoNodes { point: x });
    }
    let scale = y.iter().map(|v| math::norm(*v)).fold(0.0, f64::max);
    // Directions in which the node set has no extent are left out.
    let active: [bool; 3] = [0, 1, 2].map(|k| y.iter().any(|v| v[k].abs() > 1e-14 * scale));
    // lambda may have to cancel the prior's own spread of log-weights on top.
    let logs = wg.iter().filter(|(w, _)| *w > 0.0).map(|(w, _)| w.ln());
    let spread = logs.clone().fold(f64::NEG_INFINITY, f64::max) - logs.fold(f64::INFINITY, f64::min);
    let limit = HULL_LIMIT + spread;
    // A point at a node that is a vertex of the hull of the nodes with weight:
    // on the boundary, decided geometrically before Newton (which would chase
    // lambda to infinity and stop on whichever test round-off favours).
    if let Some(own) = y.iter().position(|v| math::norm(*v) <= 1e-14 * scale) {
        let weighted: Vec<usize> = (0..n).filter(|&i| wg[i].0 > 0.0).collect();
        let at = weighted.iter().position(|&i| i == own);
        let ys: Vec<Vec3> = weighted.iter().map(|&i| y[i]).collect();
        if let Some(at) = at
            && super::hull::is_vertex(&ys, at)
        {
            return Ok(shepard(&y, &wg, active, 0));
        }
    }
    // A point clearly outside the hull of the nodes with weight (a face point
    // of a cell reaching past a crack): Newton cannot converge there (the
    // residual is at least the distance to the hull) and whichever test stops
    // it gives Shepard functions, which do not depend on how it got there. So
    // they are given at once: the same functions without the line searches
    // that fail (a third of a cut patch's solves, two thirds of its
    // evaluations of log Z on the notched plate).
    let weighted: Vec<Vec3> = (0..n).filter(|&i| wg[i].0 > 0.0).map(|i| y[i]).collect();
    if shortcut && super::hull::is_outside(&weighted) {
        return Ok(shepard(&y, &wg, active, 0));
    }
    let mut lambda = [0.0; 3];
    let mut psi = vec![0.0; n];
    let mut iterations = 0;
    let mut log_z = evaluate(&y, &wg, lambda, &mut psi);
    let mut stalls = 0;
    let h = loop {
        let (r, h) = moments(&y, &psi, active);
        let res = math::norm(r);
        if res < 1e-12 * scale {
            // Converged: on the hull's boundary (an edge or a face, to
            // `HULL_TOUCH`) the point gets Shepard functions like the points
            // the certificate catches, at any step count. (The test ran only
            // past 60 steps once; whether a point on an edge converged in 59
            // or 156 was round-off's choice, and the plate in m and in mm
            // parted there.) The weights rule it out cheaply for all but the
            // points near the boundary, which the search decides.
            if !super::hull::inside_by_weights(&y, &psi, r, HULL_TOUCH) {
                // A set without extent in some direction is lifted into it by a
                // node either side, so its boundary is the one in its own
                // plane or line.
                let mut lifted = weighted.clone();
                for k in (0..3).filter(|&k| !active[k]) {
                    for side in [-scale, scale] {
                        let mut e = [0.0; 3];
                        e[k] = side;
                        lifted.push(e);
                    }
                }
                if super::hull::on_boundary(&lifted, HULL_TOUCH) {
                    return Ok(shepard(&y, &wg, active, iterations));
                }
            }
            break h;
        }
        let inv = math::inverse(&h).map(|(m, _)| m);
        // Certificate of a point outside the hull, or on its boundary: every node
        // lies behind the plane through x normal to -R (R points from x into the
        // nodes' hull), to within HULL_TOUCH. A point on a face (a particle in the
        // row a crack hides the far side of) is decided here, well above
        // round-off, and not by a race between this test and the residual's
        // convergence, which round-off decided (a run in mm went one way, in m
        // the other).
        let d = math::scale(r, -1.0 / res);
        if iterations > 0
            && res > CERTIFICATE_RESIDUAL * scale
            && y.iter().zip(&wg).filter(|(_, (w, _))| *w > 0.0).all(|(v, _)| math::dot(*v, d) <= HULL_TOUCH * scale)
        {
            return Ok(shepard(&y, &wg, active, iterations));
        }
        // Outside the hull log Z has no minimum: lambda runs off to infinity while the
        // weights of the nodes on one side vanish.
        if math::norm(lambda) * scale > limit || inv.is_none() {
            return Ok(shepard(&y, &wg, active, iterations));
        }
        if iterations >= MAX_ITERATIONS || stalls >= MAX_STALLS || !res.is_finite() {
            // Not converged: outside the hull (clear distance), or on its boundary
            // where the max-ent functions degenerate to a face's (next to a crack):
            // either way linear reproduction is out of reach, so Shepard functions,
            // counted by the caller. Inside, Newton converges; an error remains for
            // a non-finite residual.
            if res.is_finite() {
                return Ok(shepard(&y, &wg, active, iterations));
            }
            return Err(GmfError::NotConverged { point: x, iterations, residual: res, nodes: n });
        }
        // Newton step on the convex log Z, no longer than TRUST / scale (a far
        // step in a flat direction can lower log Z yet collapse the weights onto a
        // face), then halved until log Z decreases.
        let mut step = math::mul_vec(&inv.unwrap_or(math::IDENTITY), r);
        let len = math::norm(step) * scale;
        if len > TRUST {
            step = math::scale(step, TRUST / len);
        }
        let mut t = 1.0;
        let mut descent = false;
        loop {
            let trial = math::sub(lambda, math::scale(step, t));
            let f = evaluate(&y, &wg, trial, &mut psi);
            let lower = f <= log_z + 1e-14 * log_z.abs().max(1.0);
            if !lower && t < 1e-6 && !descent {
                // The Newton step need not descend where the Hessian is nearly
                // singular (a point near a face of the hull): the gradient's does.
                descent = true;
                step = math::scale(r, TRUST / (res * scale));
                t = 1.0;
                continue;
            }
            if lower || t < 1e-6 {
                stalls = if t < 1e-6 { stalls + 1 } else { 0 };
                lambda = trial;
                log_z = f;
                break;
            }
            t *= 0.5;
        }
        iterations += 1;
    };
    let hinv = math::inverse(&h).map(|(m, _)| m).unwrap_or(math::IDENTITY);
    let g: Vec<Vec3> = y.iter().zip(&wg).map(|(v, (_, c))| math::scale(*v, -c)).collect();
    let mut gbar = [0.0; 3];
    for i in 0..n {
        gbar = math::add(gbar, math::scale(g[i], psi[i]));
    }
    let mut ia = math::IDENTITY;
    for i in 0..n {
        let d = math::sub(g[i], gbar);
        for a in 0..3 {
            for b in 0..3 {
                ia[a][b] -= psi[i] * y[i][a] * d[b];
            }
        }
    }
    // (I - A)^T H^-1.
    let m = math::mul(&math::transpose(&ia), &hinv);
    let grad = (0..n)
        .map(|i| {
            let t = math::add(math::sub(g[i], gbar), math::mul_vec(&m, y[i]));
            let mut t = math::scale(t, psi[i]);
            for k in 0..3 {
                if !active[k] {
                    t[k] = 0.0;
                }
            }
            t
        })
        .collect();
    Ok(Gmf { psi, grad, lambda, iterations, shepard: false })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_clearly_outside_gets_at_once_the_shepard_functions_newton_ends_in() {
        // Random node sets and points around them; where the hull test finds
        // the point outside, Newton (without the shortcut) must end in the
        // same functions, bit for bit.
        let mut uniform = math::test_uniform(2024);
        let mut rnd = || uniform() * 2.0 - 1.0;
        let (mut outside, mut inside) = (0, 0);
        for _ in 0..400 {
            let n = 8 + (rnd().abs() * 30.0) as usize;
            let nodes: Vec<Vec3> = (0..n).map(|_| [rnd(), 0.5 * rnd(), rnd()]).collect();
            let x = [0.8 * rnd(), 0.4 * rnd(), 0.8 * rnd()];
            let prior = if rnd() > 0.0 { Prior::Gaussian { beta: 3.0 } } else { Prior::Uniform };
            let fast = solve(&nodes, x, prior, true).expect("some functions");
            let slow = solve(&nodes, x, prior, false).expect("some functions");
            let y: Vec<Vec3> = nodes.iter().map(|p| math::sub(*p, x)).collect();
            if super::super::hull::is_outside(&y) {
                outside += 1;
                assert!(fast.shepard && fast.iterations == 0, "taken at once at {x:?}");
                assert!(slow.shepard, "Newton converged outside the hull at {x:?}");
                assert_eq!((&fast.psi, &fast.grad), (&slow.psi, &slow.grad), "at {x:?}");
            } else {
                inside += 1;
                assert_eq!(fast, slow, "not outside: the same solve at {x:?}");
            }
        }
        assert!(outside > 100 && inside > 100, "{outside} points outside, {inside} not");
    }

    #[test]
    fn one_dimensional_uniform_prior_matches_the_reference_values() {
        let nodes = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let s = gmf(&nodes, [0.3, 0.0, 0.0], Prior::Uniform).expect("inside");
        let psi = [0.5539722827, 0.2920554346, 0.1539722827];
        let dpsi = [-1.2132007164, 0.4264014327, 0.7867992836];
        for i in 0..3 {
            assert!((s.psi[i] - psi[i]).abs() < 1e-9, "{:?}", s.psi);
            assert!((s.grad[i][0] - dpsi[i]).abs() < 1e-8, "{:?}", s.grad);
        }
    }

    #[test]
    fn square_corners_give_bilinear_functions() {
        let nodes = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let s = gmf(&nodes, [0.3, 0.6, 0.0], Prior::Uniform).expect("inside");
        for (got, want) in s.psi.iter().zip([0.28, 0.12, 0.18, 0.42]) {
            assert!((got - want).abs() < 1e-12, "{:?}", s.psi);
        }
    }

    #[test]
    fn gradients_match_central_differences_for_every_prior() {
        let mut nodes = Vec::new();
        let mut rnd = math::test_uniform(3);
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    nodes.push([
                        i as f64 * 0.5 + 0.1 * rnd(),
                        j as f64 * 0.5 + 0.1 * rnd(),
                        k as f64 * 0.5 + 0.1 * rnd(),
                    ]);
                }
            }
        }
        let x = [0.47, 0.52, 0.61];
        for prior in [Prior::Uniform, Prior::Gaussian { beta: 4.0 / 0.25 }, Prior::Spline { support: 1.0 }] {
            let s = gmf(&nodes, x, prior).expect("inside");
            assert!((s.psi.iter().sum::<f64>() - 1.0).abs() < 1e-13);
            let mut rec = [0.0; 3];
            for (p, xn) in s.psi.iter().zip(&nodes) {
                assert!(*p >= 0.0);
                rec = math::add(rec, math::scale(*xn, *p));
            }
            assert!(math::norm(math::sub(rec, x)) < 1e-12, "{prior:?}: linear reproduction {rec:?}");
            let hstep = 1e-6;
            for k in 0..3 {
                let mut xp = x;
                let mut xm = x;
                xp[k] += hstep;
                xm[k] -= hstep;
                let (p, m) = (gmf(&nodes, xp, prior).expect("in"), gmf(&nodes, xm, prior).expect("in"));
                for i in 0..nodes.len() {
                    let fd = (p.psi[i] - m.psi[i]) / (2.0 * hstep);
                    assert!((fd - s.grad[i][k]).abs() < 1e-6, "{prior:?} node {i} dir {k}: {fd} vs {}", s.grad[i][k]);
                }
            }
        }
    }

    #[test]
    fn a_point_outside_the_hull_falls_back_to_shepard_without_nans() {
        let nodes = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let s = gmf(&nodes, [0.8, 0.8, 0.0], Prior::Gaussian { beta: 2.0 }).expect("fallback");
        assert!(s.shepard);
        assert!((s.psi.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert!(s.psi.iter().chain(s.grad.iter().flatten()).all(|v| v.is_finite()));
        let inside = gmf(&nodes, [0.2, 0.2, 0.0], Prior::Gaussian { beta: 2.0 }).expect("inside");
        assert!(!inside.shepard);
    }

    #[test]
    fn a_point_beyond_a_cut_gives_up_after_a_few_stalled_steps() {
        // Recorded in the notched plate: a cell-face point of a cut patch and the 20
        // nodes its particle sees. The point is outside their hull, the certificate
        // does not fire and lambda stays below the hull limit, but from some step on
        // the line search finds no decrease. Newton gives up after MAX_STALLS such
        // steps instead of running to MAX_ITERATIONS (140 of its 200 steps stalled,
        // with 20 evaluations each).
        let nodes: [Vec3; 20] = [
            [99.78260869565219, 94.11764705882354, 7.5],
            [105.65217391304348, 94.11764705882354, 7.5],
            [99.78260869565219, 94.11764705882354, 15.0],
            [100.51630434782611, 94.85294117647058, 8.4375],
            [101.9836956521739, 94.8529411764706, 8.4375],
            [103.45108695652175, 94.8529411764706, 8.4375],
            [100.51630434782608, 96.32352941176471, 8.4375],
            [101.98369565217392, 96.3235294117647, 8.4375],
            [100.51630434782608, 94.8529411764706, 10.3125],
            [101.98369565217394, 94.8529411764706, 10.3125],
            [103.45108695652176, 94.85294117647061, 10.3125],
            [100.51630434782611, 96.3235294117647, 10.3125],
            [100.51630434782608, 94.8529411764706, 12.1875],
            [101.98369565217394, 94.85294117647061, 12.1875],
            [103.45108695652175, 94.85294117647061, 12.1875],
            [100.51630434782611, 96.32352941176471, 12.1875],
            [100.51630434782611, 94.85294117647058, 14.0625],
            [101.98369565217392, 94.8529411764706, 14.0625],
            [103.45108695652175, 94.8529411764706, 14.0625],
            [100.5163043478261, 96.32352941176471, 14.0625],
        ];
        let x = [100.09270496554021, 95.58823529411767, 11.646234122634723];
        // The plate's particle spacing: the cube root of a particle's volume (m).
        let spacing = (135.0 / 23.0 * 200.0 / 34.0 * 7.5 / 64.0f64).cbrt();
        let s = gmf(&nodes, x, Prior::Gaussian { beta: 3.0 / (spacing * spacing) }).expect("fallback");
        assert!(s.shepard);
        // Measured: 41 iterations (200 without the stall limit).
        assert!(s.iterations < 100, "{} iterations", s.iterations);
        assert!((s.psi.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert!(s.psi.iter().chain(s.grad.iter().flatten()).all(|v| v.is_finite()));
    }

    #[test]
    fn box_corners_give_exactly_trilinear_functions() {
        let (a, b, c) = (2.0, 1.0, 0.5);
        let nodes: Vec<Vec3> = crate::element::NODE_XI
            .iter()
            .map(|p| [0.5 * a * (p[0] + 1.0), 0.5 * b * (p[1] + 1.0), 0.5 * c * (p[2] + 1.0)])
            .collect();
        let x = [0.3 * a, 0.7 * b, 0.45 * c];
        let xi = [2.0 * x[0] / a - 1.0, 2.0 * x[1] / b - 1.0, 2.0 * x[2] / c - 1.0];
        let n = crate::element::shape_functions(xi);
        for prior in [Prior::Uniform, Prior::Gaussian { beta: 3.0 }] {
            let s = gmf(&nodes, x, prior).expect("inside");
            for i in 0..8 {
                assert!((s.psi[i] - n[i]).abs() < 1e-12, "{prior:?}: {:?} vs {n:?}", s.psi);
            }
        }
    }

    #[test]
    fn on_a_hull_face_only_the_face_nodes_are_nonzero() {
        // Unit cube corners plus interior points; x on the face z = 0.
        let mut nodes: Vec<Vec3> = crate::element::NODE_XI
            .iter()
            .map(|p| [0.5 * (p[0] + 1.0), 0.5 * (p[1] + 1.0), 0.5 * (p[2] + 1.0)])
            .collect();
        nodes.extend([[0.3, 0.4, 0.5], [0.6, 0.5, 0.3], [0.5, 0.7, 0.6]]);
        let s = gmf(&nodes, [0.35, 0.6, 1e-6], Prior::Gaussian { beta: 4.0 }).expect("inside");
        assert!(!s.shepard);
        for (i, p) in nodes.iter().enumerate() {
            if p[2] > 0.0 {
                assert!(s.psi[i] < 1e-4, "node {i} off the face has Psi = {}", s.psi[i]);
            }
        }
    }

    #[test]
    fn every_converged_point_on_the_hull_of_what_it_sees_gets_shepard_functions_in_any_unit() {
        // An n = 4 patch's nodes (corners and particles of the unit cube) cut
        // by random planes, as a crack hides one side: each particle on the
        // seen side evaluated over the seen nodes. Whether it lies on the
        // boundary of their hull is geometry (`on_boundary`), and that alone
        // decides Shepard or max-ent, whatever Newton's step count (which
        // round-off moves: the plate in m and in mm once parted at a point
        // that converged in 59 steps in one and 156 in the other), and the
        // same way in m, mm and km.
        let mut nodes: Vec<Vec3> = crate::element::NODE_XI.iter().map(|p| p.map(|c| 0.5 * (c + 1.0))).collect();
        nodes.extend(crate::spg::patch::lattice_order(4).iter().map(|k| k.map(|i| (2 * i + 1) as f64 / 8.0)));
        let mut uniform = math::test_uniform(7);
        let mut rnd = || uniform() * 2.0 - 1.0;
        let (mut on, mut fast, mut inside) = (0, 0, 0);
        for _ in 0..60 {
            let normal = [rnd(), rnd(), rnd()];
            let c = [0.5 + 0.3 * rnd(), 0.5 + 0.3 * rnd(), 0.5 + 0.3 * rnd()];
            let seen: Vec<Vec3> =
                nodes.iter().copied().filter(|p| math::dot(math::sub(*p, c), normal) >= 0.0).collect();
            for &x in seen.iter().skip(8) {
                let y: Vec<Vec3> = seen.iter().map(|p| math::sub(*p, x)).collect();
                let boundary = super::super::hull::on_boundary(&y, HULL_TOUCH);
                for scale in [1.0, 1e-3, 1e3] {
                    let scaled: Vec<Vec3> = seen.iter().map(|p| math::scale(*p, scale)).collect();
                    let prior = Prior::Gaussian { beta: 16.0 / (scale * scale) };
                    let s = gmf(&scaled, math::scale(x, scale), prior).expect("some functions");
                    assert_eq!(s.shepard, boundary, "particle {x:?} at scale {scale}, {} iterations", s.iterations);
                    on += usize::from(boundary);
                    fast += usize::from(boundary && s.iterations < 60);
                    inside += usize::from(!boundary);
                }
            }
        }
        // Most boundary points converge in under 60 steps: where the test
        // once ran only past 60, they took max-ent functions.
        assert!(on > 300 && fast > on / 2 && inside > 1000, "{on} on the boundary ({fast} fast), {inside} inside");
    }
}

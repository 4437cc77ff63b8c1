//! Crack initiation and growth (METHOD.md section 5), run after the adaptivity
//! check: free-surface patches whose non-local damage reaches the threshold are cut
//! by a plane normal to the maximum principal stress; fronts advance into the next
//! element when the damage in a cone ahead of them reaches the threshold, cutting it
//! through the front segment and the element's damage centre; fronts that reach
//! another crack's element merge with it and stop.

use super::cut::cut_hexahedron;
use super::front::{Crack, FrontSegment};
use crate::element::{GAUSS_POINTS, HEX_FACES, shape_functions};
use crate::math::{self, Vec3};
use crate::simulation::{NO_PATCH, Simulation, SolverError};

/// `crack_of` value of an element no crack cuts.
pub(crate) const NO_CRACK: u32 = u32::MAX;

/// Cubic B-spline weight of `q = r / radius` (0 beyond 1).
fn spline(q: f64) -> f64 {
    if q <= 0.5 {
        2.0 / 3.0 - 4.0 * q * q + 4.0 * q * q * q
    } else if q < 1.0 {
        4.0 / 3.0 * (1.0 - q).powi(3)
    } else {
        0.0
    }
}

/// The faces (indices into `HEX_FACES`) a polygon point lies on: the two faces of
/// its edge, or the three faces of its corner.
fn faces_of(tag: usize) -> Vec<usize> {
    let nodes: Vec<usize> = if tag < 12 { super::cut::HEX_EDGES[tag].to_vec() } else { vec![tag - 8] };
    (0..6).filter(|&f| nodes.iter().all(|n| HEX_FACES[f].contains(n))).collect()
}

/// Face-neighbour steps from an existing crack within which no new crack starts.
const INITIATION_SPACING: usize = 3;

impl Simulation {
    /// Whether an element within `steps` face-neighbour steps of `e` is cut.
    fn near_a_crack(&self, e: usize, steps: usize) -> bool {
        let mut ring = vec![e];
        let mut seen = vec![e];
        for _ in 0..=steps {
            if ring.iter().any(|&x| self.state.crack_of[x] != NO_CRACK) {
                return true;
            }
            let mut next = Vec::new();
            for &x in &ring {
                for &o in &self.model.face_neighbors[x] {
                    if o != u32::MAX && !seen.contains(&(o as usize)) {
                        seen.push(o as usize);
                        next.push(o as usize);
                    }
                }
            }
            ring = next;
        }
        false
    }

    /// Initiates and advances cracks; returns how many elements were cut or
    /// enriched (structure changes that need new forces and a new stable step).
    pub(crate) fn grow_cracks(&mut self) -> Result<usize, SolverError> {
        let p = &self.model.crack;
        if !p.enabled || !self.model.enrichment.enabled {
            return Ok(0);
        }
        if !self.state.step.is_multiple_of(self.model.enrichment.check_interval as u64) {
            return Ok(0);
        }
        let mut cut = 0;
        // Initiation: candidates by decreasing non-local damage; a candidate within
        // `INITIATION_SPACING` face-neighbour steps of a cut element is left to that
        // crack's front (otherwise every surface element of a yielding zone would
        // start its own crack at once; the plate is two elements thick, so all its
        // elements are on the free surface).
        let mut candidates = Vec::new();
        for i in 0..self.state.patches.len() {
            let e = self.state.patches[i].element as usize;
            if self.state.crack_of[e] != NO_CRACK || !self.model.face_neighbors[e].contains(&u32::MAX) {
                continue;
            }
            let xd = self.damage_centre(e);
            let (dbar, sigma, f) = self.nonlocal(e, xd);
            if dbar >= self.model.crack.threshold {
                candidates.push((dbar, e, xd, sigma, f));
            }
        }
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        order_near_ties_by_element(&mut candidates, |c| (c.0, c.1));
        for (_, e, xd, sigma, f) in candidates {
            if self.near_a_crack(e, INITIATION_SPACING) {
                continue;
            }
            let (_, vecs) = math::symmetric_eigen(&math::sym_to_mat(&sigma));
            let n_ref = math::mul_vec(&math::transpose(&f), vecs[0]);
            let id = self.new_crack();
            if self.cut_element(id, e, xd, n_ref, None)? {
                cut += 1;
                self.time_new_front(id as usize, 0, xd, None);
            } else {
                self.state.cracks.pop();
            }
        }
        // Growth: every active front segment once per call.
        for c in 0..self.state.cracks.len() {
            let mut k = 0;
            while k < self.state.cracks[c].front.len() {
                let s = self.state.cracks[c].front[k].clone();
                k += 1;
                if !s.active {
                    continue;
                }
                let next = s.next as usize;
                let owner = self.state.crack_of[next];
                if owner != NO_CRACK {
                    self.state.cracks[c].front[k - 1].active = false;
                    if owner != c as u32 {
                        let (a, b) = (c, owner as usize);
                        if !self.state.cracks[a].merged_with.contains(&(b as u32)) {
                            let t = self.state.time;
                            for (x, y) in [(a, b), (b, a)] {
                                self.state.cracks[x].merged_with.push(y as u32);
                                self.state.cracks[x].merge_time.get_or_insert(t);
                            }
                        }
                    }
                    continue;
                }
                if self.cone_damage(&s) < self.model.crack.threshold {
                    continue;
                }
                if self.state.patch_of[next] == NO_PATCH {
                    self.enrich(next)?;
                    self.rebuild_assembly();
                    cut += 1; // a structure change even if the speed rule holds the cut back
                }
                let xd = self.damage_centre(next);
                let Some(d) = self.speed_allows(&s, xd) else { continue };
                let xc = math::scale(math::add(s.a, s.b), 0.5);
                let mut normal = math::cross(math::sub(xd, xc), math::sub(s.b, s.a));
                if math::norm(normal) < 1e-9 * math::norm(math::sub(s.b, s.a)).powi(2) {
                    // The damage centre is on the segment's line: keep the crack flat.
                    normal = math::cross(s.outward, math::sub(s.b, s.a));
                }
                let normal = self.limit_kink(next, xd, normal, math::sub(s.b, s.a));
                let from = self.model.face_neighbors[next].iter().position(|&o| o == s.element);
                self.state.cracks[c].front[k - 1].active = false;
                let segments = self.state.cracks[c].front.len();
                if self.cut_element(c as u32, next, xd, normal, from)? {
                    cut += 1;
                    self.time_new_front(c, segments, xd, Some((s.born, d)));
                }
            }
        }
        Ok(cut)
    }

    /// The cut normal `normal` (perpendicular to the front segment `along`) turned
    /// about the segment so that it is at most `max_kink_deg` from the maximum
    /// principal stress direction at `xd` in element `e` (mapped to the reference
    /// configuration and projected perpendicular to the segment). Unchanged where
    /// no principal stress is tensile.
    fn limit_kink(&self, e: usize, xd: Vec3, normal: Vec3, along: Vec3) -> Vec3 {
        let limit = self.model.crack.max_kink_deg.to_radians();
        let (_, sigma, f) = self.nonlocal(e, xd);
        let (values, vecs) = math::symmetric_eigen(&math::sym_to_mat(&sigma));
        if !(values[0] > 0.0) {
            return normal; // no tension to open a crack against: no direction to keep to
        }
        let s = math::scale(along, 1.0 / math::norm(along));
        let project = |v: Vec3| {
            let p = math::sub(v, math::scale(s, math::dot(v, s)));
            let l = math::norm(p);
            (l > 1e-9 * math::norm(v)).then(|| math::scale(p, 1.0 / l))
        };
        let (Some(mut m), Some(n)) = (project(math::mul_vec(&math::transpose(&f), vecs[0])), project(normal)) else {
            return normal; // the stress direction lies along the segment: no limit
        };
        if math::dot(m, n) < 0.0 {
            m = math::scale(m, -1.0);
        }
        let angle = math::dot(m, n).clamp(-1.0, 1.0).acos();
        if angle <= limit {
            return normal;
        }
        let w = math::sub(n, math::scale(m, math::dot(n, m)));
        let w = math::scale(w, 1.0 / math::norm(w));
        math::add(math::scale(m, limit.cos()), math::scale(w, limit.sin()))
    }

    /// Dates crack `c`'s front segments from index `first` on, just made by a cut
    /// through damage centre `xd` (METHOD.md section 5, "Crack speed"): the tip,
    /// running from `xd` at the speed limit, reaches a segment at distance `d_out`
    /// at `t + d_out / v_max`, its birth time. `parent`: the birth time of the
    /// segment the cut grew from and its distance `d_in` to `xd` (`None` for an
    /// initiation). The advance's speed, `(d_in + d_out)` over the time between
    /// the two births, is recorded with each new segment and in the crack's
    /// statistics; with a limit it cannot exceed it, and since the path through
    /// `xd` is no shorter than the straight one, neither can the front's.
    fn time_new_front(&mut self, c: usize, first: usize, xd: Vec3, parent: Option<(f64, f64)>) {
        let (t, dt, limit) = (self.state.time, self.state.dt_prev, self.model.crack_speed_limit);
        let crack = &mut self.state.cracks[c];
        for seg in &mut crack.front[first..] {
            let d_out = super::front::point_segment_distance(xd, seg.a, seg.b);
            seg.born = if limit.is_finite() { t + d_out / limit } else { t };
            let Some((parent_born, d_in)) = parent else { continue };
            // Without a limit a segment can be cut in the step it was born: that
            // advance took at least the step.
            let took = (seg.born - parent_born).max(dt);
            seg.speed = if took > 0.0 { (d_in + d_out) / took } else { 0.0 };
            crack.max_tip_speed = crack.max_tip_speed.max(seg.speed);
            crack.advance_length += d_in + d_out;
            crack.advance_time += took;
        }
    }

    /// Starts an empty crack initiated now; returns its id.
    fn new_crack(&mut self) -> u32 {
        let id = self.state.cracks.len() as u32;
        self.state.cracks.push(Crack {
            id,
            initiation_time: self.state.time,
            triangles: Vec::new(),
            triangle_elements: Vec::new(),
            elements: Vec::new(),
            front: Vec::new(),
            merged_with: Vec::new(),
            merge_time: None,
            max_tip_speed: 0.0,
            advance_length: 0.0,
            advance_time: 0.0,
        });
        id
    }

    /// Cuts enriched element `e` by the plane through `centre` normal to `normal`,
    /// as part of crack `crack` or of a new one (`None`); returns the crack's id.
    /// For tools and tests that place cracks by hand.
    pub fn cut_with_plane(
        &mut self,
        crack: Option<u32>,
        e: usize,
        centre: Vec3,
        normal: Vec3,
    ) -> Result<u32, SolverError> {
        let (id, fresh) = match crack {
            Some(id) if (id as usize) < self.state.cracks.len() => (id, false),
            _ => (self.new_crack(), true),
        };
        if self.state.patch_of[e] == NO_PATCH {
            self.enrich(e)?;
            self.rebuild_assembly();
        }
        if !self.cut_element(id, e, centre, normal, None)? {
            if fresh {
                self.state.cracks.pop();
            }
            return Err(SolverError::Approximation {
                reason: format!("the plane through {centre:?} misses element {}", e + 1),
                time: self.state.time,
            });
        }
        Ok(id)
    }

    /// Every crack triangle with its two faces in the deformed configuration: each
    /// vertex is moved by the displacement the approximation gives on that face's
    /// side (nodes visible from a point just off the crack on that side), so the
    /// gap between the faces is the crack's opening. `(crack id, + side, - side)`,
    /// `+` being the side the triangle's normal points to.
    pub fn deformed_crack_faces(&self) -> Vec<(u32, [Vec3; 3], [Vec3; 3])> {
        let u = &self.state.u;
        self.crack_face_stencils()
            .into_iter()
            .map(|s| {
                let side = |k0: usize| -> [Vec3; 3] {
                    [0, 1, 2].map(|k| math::add(s.triangle[k], stencil_displacement(&s.weights[k0 + k], u)))
                };
                (s.crack, side(0), side(3))
            })
            .collect()
    }

    /// For every crack triangle (degenerate ones skipped), the nodal weights that
    /// give the displacement of its vertices on each side (see
    /// [`Self::deformed_crack_faces`]). They depend on the reference geometry only,
    /// so they stay valid while `state.structure_version` does.
    pub fn crack_face_stencils(&self) -> Vec<CrackFaceStencil> {
        let mut out = Vec::new();
        for c in 0..self.state.cracks.len() {
            for t in 0..self.state.cracks[c].triangles.len() {
                out.extend(self.crack_face_stencil(c, t));
            }
        }
        out
    }

    /// The revision of triangle `t` of crack `c`'s approximation: its element's
    /// patch revision. [`Self::crack_face_stencil`] of it is unchanged while this is.
    pub fn crack_triangle_revision(&self, c: usize, t: usize) -> Option<(u32, u64)> {
        let e = *self.state.cracks.get(c)?.triangle_elements.get(t)?;
        let p = self.state.patches.get(*self.state.patch_of.get(e as usize)? as usize)?;
        Some((e, p.revision))
    }

    /// The stencil of triangle `t` of the `c`-th crack (`None` for a degenerate triangle).
    pub fn crack_face_stencil(&self, c: usize, t: usize) -> Option<CrackFaceStencil> {
        let crack = &self.state.cracks[c];
        let (tri, e) = (&crack.triangles[t], crack.triangle_elements[t]);
        let patch = &self.state.patches[self.state.patch_of[e as usize] as usize];
        let n = math::cross(math::sub(tri[1], tri[0]), math::sub(tri[2], tri[0]));
        let ln = math::norm(n);
        if !(ln > 0.0) {
            return None;
        }
        let n = math::scale(n, 1.0 / ln);
        let delta = 1e-6 * self.model.element_volume(e as usize).cbrt();
        // Points a hair inside the triangle, so edges shared with other
        // triangles do not decide the side.
        let centroid = math::scale(math::add(math::add(tri[0], tri[1]), tri[2]), 1.0 / 3.0);
        let weights: [Vec<(u32, f64)>; 6] = std::array::from_fn(|i| {
            let (s, v) = (if i < 3 { 1.0 } else { -1.0 }, tri[i % 3]);
            let inner = math::add(v, math::scale(math::sub(centroid, v), 1e-6));
            let probe = math::add(inner, math::scale(n, s * delta));
            patch.weights_at(probe, &self.model.enrichment)
        });
        Some(CrackFaceStencil { crack: crack.id, triangle: *tri, weights })
    }

    /// Active front segments whose cone damage has reached the threshold and
    /// whose wait for the speed limit is over: right after a growth pass there
    /// are none unless a front is stuck.
    pub fn stuck_front_segments(&self) -> usize {
        let t = self.model.crack.threshold;
        let due = |s: &FrontSegment| {
            let next = s.next as usize;
            self.state.patch_of[next] == NO_PATCH || self.speed_allows(s, self.damage_centre(next)).is_some()
        };
        self.state
            .cracks
            .iter()
            .flat_map(|c| &c.front)
            .filter(|s| s.active && self.cone_damage(s) >= t && due(s))
            .count()
    }

    /// The crack-speed rule (METHOD.md section 5): `Some(d_in)`, the segment's
    /// distance to the next element's damage centre `xd`, once the tip, leaving
    /// the segment at its birth and running at the limit, has reached `xd`.
    fn speed_allows(&self, s: &FrontSegment, xd: Vec3) -> Option<f64> {
        let d = super::front::point_segment_distance(xd, s.a, s.b);
        let limit = self.model.crack_speed_limit;
        (!limit.is_finite() || (self.state.time - s.born) * limit >= d).then_some(d)
    }

    /// Cuts element `e` for crack `id` by the plane through `centre` normal to
    /// `normal`, records the triangles and the new front (not through face `from`).
    fn cut_element(
        &mut self,
        id: u32,
        e: usize,
        centre: Vec3,
        normal: Vec3,
        from: Option<usize>,
    ) -> Result<bool, SolverError> {
        self.state.structure_version += 1;
        let corners = self.model.mesh.element_coords(e);
        let Some(poly) = cut_hexahedron(&corners, centre, normal) else { return Ok(false) };
        let tris = poly.triangles();
        let n = poly.points.len();
        let mut front = Vec::new();
        for i in 0..n {
            let j = (i + 1) % n;
            let (fa, fb) = (faces_of(poly.on[i]), faces_of(poly.on[j]));
            let common: Vec<usize> = fa.into_iter().filter(|f| fb.contains(f)).collect();
            if common.len() != 1 || Some(common[0]) == from {
                continue;
            }
            let next = self.model.face_neighbors[e][common[0]];
            if next == u32::MAX {
                continue;
            }
            let (a, b) = (poly.points[i], poly.points[j]);
            let mut t = math::cross(poly.normal, math::sub(b, a));
            let m = math::scale(math::add(a, b), 0.5);
            if math::dot(t, math::sub(m, centre)) < 0.0 {
                t = math::scale(t, -1.0);
            }
            let t = math::scale(t, 1.0 / math::norm(t));
            front.push(FrontSegment {
                a,
                b,
                element: e as u32,
                next,
                outward: t,
                active: true,
                born: self.state.time,
                speed: 0.0,
            });
        }
        let crack = &mut self.state.cracks[id as usize];
        crack.triangles.extend_from_slice(&tris);
        crack.triangle_elements.extend(std::iter::repeat_n(e as u32, tris.len()));
        crack.elements.push(e as u32);
        crack.front.extend(front);
        self.state.crack_of[e] = id;
        self.set_patch_cracks(e, tris)?;
        Ok(true)
    }

    /// Damage centre of an enriched element (Eq. 31): particle positions weighted by
    /// `exp(D / tau)` (shifted by the largest D for range).
    fn damage_centre(&self, e: usize) -> Vec3 {
        let patch = &self.state.patches[self.state.patch_of[e] as usize];
        let tau = self.model.crack.tau;
        let eps = |p: usize| patch.gauss[p / 8].eps_p[p % 8];
        let top = (0..patch.particles()).map(eps).fold(0.0, f64::max);
        let (mut sum, mut w) = ([0.0; 3], 0.0);
        for p in 0..patch.particles() {
            let k = ((eps(p) - top) / tau).exp();
            sum = math::add(sum, math::scale(patch.x0[8 + p], k));
            w += k;
        }
        math::scale(sum, 1.0 / w)
    }

    /// Non-local damage (Eq. 32), Cauchy stress and deformation gradient at `x` in
    /// enriched element `e`: spline-weighted particle averages of radius
    /// `nonlocal_radius` x element size.
    fn nonlocal(&self, e: usize, x: Vec3) -> (f64, [f64; 6], math::Mat3) {
        let patch = &self.state.patches[self.state.patch_of[e] as usize];
        let rc = self.model.crack.nonlocal_radius * self.model.element_volume(e).cbrt();
        let (mut d, mut s, mut f, mut w) = (0.0, [0.0; 6], [[0.0; 3]; 3], 0.0);
        for p in 0..patch.particles() {
            let (g, q) = (p / 8, p % 8);
            let k = spline(math::norm(math::sub(patch.x0[8 + p], x)) / rc) * patch.cell_volume[p];
            if k == 0.0 {
                continue;
            }
            w += k;
            d += k * patch.gauss[g].eps_p[q];
            for c in 0..6 {
                s[c] += k * patch.gauss[g].stress[c][q];
            }
            if !patch.h.is_empty() {
                for i in 0..3 {
                    for j in 0..3 {
                        f[i][j] += k * patch.h[g][i][j][q];
                    }
                }
            }
        }
        if w == 0.0 {
            return (0.0, [0.0; 6], math::IDENTITY);
        }
        let mut fm = math::IDENTITY;
        for i in 0..3 {
            for j in 0..3 {
                fm[i][j] += f[i][j] / w;
            }
        }
        (d / w, s.map(|v| v / w), fm)
    }

    /// Volume-weighted mean damage of the particles (or, in an element not yet
    /// enriched, the Gauss points) of the segment's two elements inside its search
    /// cone (Eq. 35): apex at the segment's midpoint, axis `outward`, opening
    /// `cone_angle_deg`, radius `cone_radius` x element size.
    fn cone_damage(&self, s: &FrontSegment) -> f64 {
        let apex = math::scale(math::add(s.a, s.b), 0.5);
        let radius = self.model.crack.cone_radius * self.model.element_volume(s.next as usize).cbrt();
        let cos_half = (0.5 * self.model.crack.cone_angle_deg).to_radians().cos();
        let (mut sum, mut vol) = (0.0, 0.0);
        let mut take = |x: Vec3, d: f64, v: f64| {
            let r = math::sub(x, apex);
            let l = math::norm(r);
            if l <= radius && (l == 0.0 || math::dot(r, s.outward) >= cos_half * l) {
                sum += d * v;
                vol += v;
            }
        };
        for e in [s.element as usize, s.next as usize] {
            match self.state.patch_of[e] {
                NO_PATCH => {
                    let x = self.model.mesh.element_coords(e);
                    for (q, xi) in GAUSS_POINTS.iter().enumerate() {
                        let sf = shape_functions(*xi);
                        let mut p = [0.0; 3];
                        for a in 0..8 {
                            p = math::add(p, math::scale(x[a], sf[a]));
                        }
                        take(p, self.gauss_plastic_strain(e, q), self.model.element_volume(e) / 8.0);
                    }
                }
                i => {
                    let patch = &self.state.patches[i as usize];
                    for p in 0..patch.particles() {
                        take(patch.x0[8 + p], patch.gauss[p / 8].eps_p[p % 8], patch.cell_volume[p]);
                    }
                }
            }
        }
        if vol > 0.0 { sum / vol } else { 0.0 }
    }
}

/// The weights that move one crack triangle's vertices with the body, per side.
#[derive(Clone, Debug, PartialEq)]
pub struct CrackFaceStencil {
    /// The crack's id.
    pub crack: u32,
    /// The triangle in the reference configuration (m).
    pub triangle: [Vec3; 3],
    /// `(node, weight)` lists: vertices 0, 1, 2 on the `+` side, then on the `-` side.
    /// Empty where the approximation failed (the displacement is then NaN).
    pub weights: [Vec<(u32, f64)>; 6],
}

/// `sum w_i u_i` over a stencil (NaN for an empty one).
pub fn stencil_displacement(weights: &[(u32, f64)], u: &[Vec3]) -> Vec3 {
    if weights.is_empty() {
        return [f64::NAN; 3];
    }
    let mut d = [0.0; 3];
    for &(node, w) in weights {
        d = math::add(d, math::scale(u[node as usize], w));
    }
    d
}

/// Relative difference below which two damages count as equal: the mirror
/// elements of a symmetric body (the plate's two layers) differ by round-off
/// only, and round-off must not pick the crack (a run in mm would pick the
/// other one than in m).
pub(crate) const DAMAGE_TIE: f64 = 1e-9;

/// Reorders `items`, sorted by decreasing damage, so that runs of damages
/// within [`DAMAGE_TIE`] (relative) of the run's first are in element order.
/// `key` gives an item's damage and element.
pub(crate) fn order_near_ties_by_element<T>(items: &mut [T], key: impl Fn(&T) -> (f64, usize)) {
    let mut start = 0;
    while start < items.len() {
        let lead = key(&items[start]).0;
        let mut end = start + 1;
        while end < items.len() && (lead - key(&items[end]).0) <= DAMAGE_TIE * lead.abs() {
            end += 1;
        }
        items[start..end].sort_by_key(|x| key(x).1);
        start = end;
    }
}

#[cfg(test)]
mod tie_tests {
    #[test]
    fn near_ties_go_by_element_and_real_differences_by_damage() {
        let mut v = vec![(0.005 * (1.0 + 1e-12), 7usize), (0.005, 3), (0.0049, 1), (0.0049 * (1.0 - 1e-12), 0)];
        super::order_near_ties_by_element(&mut v, |x| *x);
        assert_eq!(v.iter().map(|x| x.1).collect::<Vec<_>>(), [3, 7, 0, 1]);
    }
}

//! Crack initiation and growth on a running simulation (METHOD.md section 5), run
//! after the adaptivity check: free-surface patches whose non-local damage reaches
//! the threshold are cut by a plane normal to the maximum principal stress; fronts
//! advance into the next element when the damage in a cone ahead of them reaches
//! the threshold, cutting it through the front segment and the element's damage
//! centre; fronts that reach another crack's element merge with it and stop. The
//! maths is in [`crate::crack`]; this is the glue that reads the state for it and
//! writes its results back.

use super::{NO_PATCH, Simulation, SolverError};
use crate::crack::damage::{Cone, NonLocal, damage_centre, nonlocal, order_near_ties_by_element};
use crate::crack::{Crack, CrackFaceStencil, FrontSegment, NO_CRACK, point_segment_distance, stencil_displacement};
use crate::math::{self, Vec3};
use crate::spg::kernel::patch_defects;

/// Face-neighbour steps from an existing crack within which no new crack starts.
const INITIATION_SPACING: usize = 3;

/// When a crack pass runs: at a step's end or between two substeps
/// (ARCHITECTURE.md "Subcycling").
#[derive(Clone, Copy, Debug)]
pub(crate) struct CrackPass {
    /// The time the pass's cuts, merges and new fronts are dated by (s).
    pub time: f64,
    /// The step (or substep) that ended at `time` (s): the shortest time an
    /// advance can take, for the tip speeds recorded.
    pub dt: f64,
    /// Whether a front that reaches an element not yet enriched enriches it;
    /// otherwise it waits (between substeps: enrichment changes the levels).
    pub may_enrich: bool,
}

impl Simulation {
    /// Whether an element within `steps` face-neighbour steps of (global)
    /// element `e` is cut.
    fn near_a_crack(&self, e: usize, steps: usize) -> bool {
        let mut ring = vec![e];
        let mut seen = vec![e];
        for _ in 0..=steps {
            if ring.iter().any(|&x| self.crack_at(x) != NO_CRACK) {
                return true;
            }
            let mut next = Vec::new();
            for &x in &ring {
                for &o in &self.faces_at(x) {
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

    /// Initiates and advances cracks at `pass`'s time; returns how many
    /// elements were cut or enriched (structure changes that need new forces
    /// and a new stable step, which the caller computes once for them all).
    pub(crate) fn grow_cracks(&mut self, pass: CrackPass) -> Result<usize, SolverError> {
        if !self.params.crack.enabled || !self.params.enrichment.enabled {
            return Ok(0);
        }
        if !self.state.step.is_multiple_of(self.params.enrichment.check_interval as u64) {
            return Ok(0);
        }
        let threshold = self.params.crack.threshold;
        let mut cut = 0;
        if let Some(link) = &mut self.link {
            link.cone_cache.clear();
        }
        // Initiation: candidates by decreasing non-local damage; a candidate within
        // `INITIATION_SPACING` face-neighbour steps of a cut element is left to that
        // crack's front (otherwise every surface element of a yielding zone would
        // start its own crack at once; the plate is two elements thick, so all its
        // elements are on the free surface).
        let mut candidates = self.initiation_candidates(threshold)?;
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        order_near_ties_by_element(&mut candidates, |c| (c.0, c.1));
        for (_, e, xd, at) in candidates {
            if self.near_a_crack(e, INITIATION_SPACING) {
                continue;
            }
            let (_, vecs) = math::symmetric_eigen(&math::sym_to_mat(&at.stress));
            let n_ref = math::mul_vec(&math::transpose(&at.f), vecs[0]);
            let id = self.new_crack(pass.time);
            if self.cut_element(id, e, xd, n_ref, None, pass.time)? {
                cut += 1;
                self.time_new_front(id as usize, 0, xd, None, pass);
            } else {
                self.state.cracks.pop();
            }
        }
        // Growth: every active front segment once per call. Over domains, the
        // cone points of all active fronts come in one trade.
        if self.link.is_some() {
            let fronts = self.state.cracks.iter().flat_map(|c| &c.front).filter(|s| s.active);
            let elements: Vec<u32> = fronts.flat_map(|s| [s.element, s.next]).collect();
            self.cone_points(&elements)?;
        }
        for c in 0..self.state.cracks.len() {
            let mut k = 0;
            while k < self.state.cracks[c].front.len() {
                let s = self.state.cracks[c].front[k].clone();
                k += 1;
                if !s.active {
                    continue;
                }
                let next = s.next as usize;
                let owner = self.crack_at(next);
                if owner != NO_CRACK {
                    self.state.cracks[c].front[k - 1].active = false;
                    if owner != c as u32 {
                        self.merge(c, owner as usize, pass.time);
                    }
                    continue;
                }
                if self.cone_damage(&s)? < threshold {
                    continue;
                }
                if !self.enriched_at(next) {
                    if !pass.may_enrich {
                        continue;
                    }
                    self.enrich_at(next)?;
                    cut += 1; // a structure change even if the speed rule holds the cut back
                }
                let (xd, at) = self.centre_at(next)?;
                let Some(d) = self.speed_allows(&s, xd, pass.time) else { continue };
                let xc = math::scale(math::add(s.a, s.b), 0.5);
                let mut normal = math::cross(math::sub(xd, xc), math::sub(s.b, s.a));
                if math::norm(normal) < 1e-9 * math::norm(math::sub(s.b, s.a)).powi(2) {
                    // The damage centre is on the segment's line: keep the crack flat.
                    normal = math::cross(s.outward, math::sub(s.b, s.a));
                }
                let max_kink = self.params.crack.max_kink_deg;
                let normal = crate::crack::kink::limit_kink(normal, math::sub(s.b, s.a), &at.stress, &at.f, max_kink);
                let from = self.faces_at(next).iter().position(|&o| o == s.element);
                self.state.cracks[c].front[k - 1].active = false;
                let segments = self.state.cracks[c].front.len();
                if self.cut_element(c as u32, next, xd, normal, from, pass.time)? {
                    cut += 1;
                    self.time_new_front(c, segments, xd, Some((s.born, d)), pass);
                }
            }
        }
        Ok(cut)
    }

    /// Records that cracks `a` and `b` have met at time `t` (s; once per pair).
    fn merge(&mut self, a: usize, b: usize, t: f64) {
        if self.state.cracks[a].merged_with.contains(&(b as u32)) {
            return;
        }
        for (x, y) in [(a, b), (b, a)] {
            self.state.cracks[x].merged_with.push(y as u32);
            self.state.cracks[x].merge_time.get_or_insert(t);
        }
    }

    /// Dates crack `c`'s front segments from index `first` on, just made by a cut
    /// through damage centre `xd` in `pass` at time `t` (METHOD.md section 5,
    /// "Crack speed"): the tip, running from `xd` at the speed limit, reaches a
    /// segment at distance `d_out` at `t + d_out / v_max`, its birth time. `parent`: the birth time of the
    /// segment the cut grew from and its distance `d_in` to `xd` (`None` for an
    /// initiation). The advance's speed, `(d_in + d_out)` over the time between
    /// the two births, is recorded with each new segment and in the crack's
    /// statistics; with a limit it cannot exceed it, and since the path through
    /// `xd` is no shorter than the straight one, neither can the front's.
    fn time_new_front(&mut self, c: usize, first: usize, xd: Vec3, parent: Option<(f64, f64)>, pass: CrackPass) {
        let (t, dt, limit) = (pass.time, pass.dt, self.params.crack_speed_limit);
        let crack = &mut self.state.cracks[c];
        for seg in &mut crack.front[first..] {
            let d_out = point_segment_distance(xd, seg.a, seg.b);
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

    /// Starts an empty crack initiated at time `t` (s); returns its id.
    fn new_crack(&mut self, t: f64) -> u32 {
        let id = self.state.cracks.len() as u32;
        self.state.cracks.push(Crack {
            id,
            initiation_time: t,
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
            _ => (self.new_crack(self.state.time), true),
        };
        if self.state.patch_of[e] == NO_PATCH {
            self.enrich(e)?;
        }
        if !self.cut_element(id, e, centre, normal, None, self.state.time)? {
            if fresh {
                self.state.cracks.pop();
            }
            return Err(SolverError::Approximation {
                reason: format!("the plane through {centre:?} misses element {}", e + 1),
                time: self.state.time,
            });
        }
        self.in_pool(|s| s.compute_forces(0.0))?;
        Ok(id)
    }

    /// Cuts element `e` for crack `id` by the plane through `centre` normal to
    /// `normal` at time `t` (s), records the triangles and the new front (not
    /// through face `from`). The forces are the caller's to compute again.
    fn cut_element(
        &mut self,
        id: u32,
        e: usize,
        centre: Vec3,
        normal: Vec3,
        from: Option<usize>,
        t: f64,
    ) -> Result<bool, SolverError> {
        self.state.structure_version += 1;
        let corners = self.corners_at(e);
        let neighbours = self.faces_at(e);
        let Some(cut) = crate::crack::cut::cut_element(e as u32, &corners, &neighbours, centre, normal, from, t) else {
            return Ok(false);
        };
        let crack = &mut self.state.cracks[id as usize];
        crack.triangles.extend_from_slice(&cut.triangles);
        crack.triangle_elements.extend(std::iter::repeat_n(e as u32, cut.triangles.len()));
        crack.elements.push(e as u32);
        crack.front.extend(cut.front);
        self.mark_cut(e, id);
        self.cut_patch(e, cut.triangles)?;
        Ok(true)
    }

    /// Replaces the crack triangles (reference coordinates) cutting enriched element
    /// `e` and rebuilds its shape functions and Eq. 22 masses over what each point
    /// can now see (the visibility hook the crack growth uses, there without
    /// the forces), then computes the forces again.
    /// A whole model's: one domain of many cuts through its crack pass.
    pub fn set_patch_cracks(&mut self, e: usize, cracks: Vec<[Vec3; 3]>) -> Result<(), SolverError> {
        if self.link.is_some() {
            return Err(SolverError::Distributed {
                reason: "setting a patch's cracks by hand is for a whole model, not one domain of many".into(),
            });
        }
        self.state.structure_version += 1;
        self.recut(e, cracks)?;
        self.in_pool(|s| s.compute_forces(0.0))
    }

    /// [`Self::set_patch_cracks`] of this domain's element `e`, without the
    /// forces: returns the patch's masses at its corners before and after
    /// (kg) and its new Shepard points.
    pub(super) fn recut(
        &mut self,
        e: usize,
        cracks: Vec<[Vec3; 3]>,
    ) -> Result<([f64; 8], [f64; 8], usize), SolverError> {
        let i = self.state.patch_of[e];
        if i == NO_PATCH {
            return Err(SolverError::Approximation {
                reason: format!("element {} is not enriched, so it holds no crack triangles", e + 1),
                time: self.state.time,
            });
        }
        let st = &mut self.state;
        let patch = &mut st.patches[i as usize];
        patch.revision = st.structure_version;
        let before: [f64; 8] = std::array::from_fn(|k| patch.basis.mass[k]);
        for (k, &node) in patch.nodes.iter().enumerate() {
            st.mass[node as usize] -= patch.basis.mass[k];
        }
        // The defects the stabilization acts on stay what they were (METHOD.md
        // 8.2): the kernel advances them by their rate, which the new shape
        // functions give from now on. Set from the displacements first if no
        // step has yet.
        if !patch.defect_valid {
            patch.defect = patch_defects(patch, &st.u);
            patch.defect_valid = true;
        }
        patch.cracks = cracks;
        // Particles by the nodes they see, so the stencils skip the hidden
        // ones (`spg::stencils`); their displacements and velocities move with
        // them, so a patch's particle `p` stays node `nodes[8 + p]`. Nothing
        // else of theirs needs to: their masses were just taken off (zeros)
        // and are given again below, their forces are computed again after
        // every cut, and a patch's particles share their level (`fine`).
        if let Some(order) = patch.order_by_visibility() {
            let nodes: Vec<usize> = patch.nodes[8..].iter().map(|&n| n as usize).collect();
            permute(&mut st.u, &nodes, &order);
            permute(&mut st.v, &nodes, &order);
        }
        patch
            .build_shape_functions(&self.params.enrichment, self.model.material.density)
            .map_err(|reason| SolverError::Approximation { reason, time: st.time })?;
        for (k, &node) in patch.nodes.iter().enumerate() {
            st.mass[node as usize] += patch.basis.mass[k];
        }
        let mat = &self.model.material;
        patch.basis.dt_critical = patch.stable_step(mat.lambda, mat.mu);
        for &node in &patch.nodes {
            let m = st.mass[node as usize];
            st.inv_mass[node as usize] = crate::math::inverse_mass(m);
        }
        st.enrichment.shepard_points += patch.basis.shepard_points;
        let after: [f64; 8] = std::array::from_fn(|k| patch.basis.mass[k]);
        Ok((before, after, patch.basis.shepard_points))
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
        let delta = 1e-6 * math::cbrt(self.model.element_volume(e as usize));
        // Points a hair inside the triangle, so edges shared with other
        // triangles do not decide the side.
        let centroid = math::scale(math::add(math::add(tri[0], tri[1]), tri[2]), 1.0 / 3.0);
        let weights: [Vec<(u32, f64)>; 6] = std::array::from_fn(|i| {
            let (s, v) = (if i < 3 { 1.0 } else { -1.0 }, tri[i % 3]);
            let inner = math::add(v, math::scale(math::sub(centroid, v), 1e-6));
            let probe = math::add(inner, math::scale(n, s * delta));
            patch.weights_at(probe, &self.params.enrichment)
        });
        Some(CrackFaceStencil { crack: crack.id, triangle: *tri, weights })
    }

    /// Active front segments whose cone damage has reached the threshold and
    /// whose wait for the speed limit is over: right after a growth pass there
    /// are none unless a front is stuck.
    pub fn stuck_front_segments(&self) -> usize {
        let t = self.params.crack.threshold;
        let due = |s: &FrontSegment| {
            let next = s.next as usize;
            self.state.patch_of[next] == NO_PATCH
                || self.speed_allows(s, self.damage_centre(next), self.state.time).is_some()
        };
        self.state
            .cracks
            .iter()
            .flat_map(|c| &c.front)
            .filter(|s| s.active && self.cone_damage_here(s) >= t && due(s))
            .count()
    }

    /// The crack-speed rule (METHOD.md section 5): `Some(d_in)`, the segment's
    /// distance to the next element's damage centre `xd`, once the tip, leaving
    /// the segment at its birth and running at the limit, has reached `xd` by
    /// time `t` (s).
    fn speed_allows(&self, s: &FrontSegment, xd: Vec3, t: f64) -> Option<f64> {
        let d = point_segment_distance(xd, s.a, s.b);
        let limit = self.params.crack_speed_limit;
        (!limit.is_finite() || (t - s.born) * limit >= d).then_some(d)
    }

    /// Damage centre of this domain's enriched element `e` (Eq. 31).
    pub(super) fn damage_centre(&self, e: usize) -> Vec3 {
        damage_centre(&self.state.patches[self.state.patch_of[e] as usize], self.params.crack.tau)
    }

    /// Non-local damage (-) about every particle, the crack criterion's measure
    /// ([`Self::nonlocal`] at the particle), in the order of [`Self::particles`].
    pub fn particle_damages(&self) -> Vec<f64> {
        let patches = &self.state.patches;
        let mut out = Vec::with_capacity(self.particle_count());
        for p in patches {
            out.extend((0..p.particle_count()).map(|i| self.nonlocal(p.element as usize, p.particle_x0(i)).damage));
        }
        out
    }

    /// Non-local damage, stress and deformation gradient at `x` in this
    /// domain's enriched element `e` (Eq. 32), over `nonlocal_radius` x element size.
    pub(super) fn nonlocal(&self, e: usize, x: Vec3) -> NonLocal {
        let radius = self.params.crack.nonlocal_radius * math::cbrt(self.model.element_volume(e));
        nonlocal(&self.state.patches[self.state.patch_of[e] as usize], radius, x)
    }

    /// Mean damage in a front segment's search cone (Eq. 35) over the particles
    /// (or, in an element not yet enriched, the Gauss points) of its two
    /// elements, wherever they are (every domain calls it together).
    fn cone_damage(&mut self, s: &FrontSegment) -> Result<f64, SolverError> {
        let points = self.cone_points(&[s.element, s.next])?;
        Ok(self.cone_of(s).mean_damage(points))
    }

    /// [`Self::cone_damage`] of a whole model, from its own data.
    fn cone_damage_here(&self, s: &FrontSegment) -> f64 {
        let points = [s.element, s.next].into_iter().flat_map(|e| self.own_cone_points(e as usize));
        self.cone_of(s).mean_damage(points)
    }

    /// The search cone of front segment `s`.
    fn cone_of(&self, s: &FrontSegment) -> Cone {
        let p = &self.params.crack;
        Cone::of_segment(s, p.cone_angle_deg, p.cone_radius * math::cbrt(self.volume_at(s.next as usize)))
    }
}

/// Moves the nodal values `x` of `nodes` by `order` (`order[i]`: the node now
/// `nodes[i]` takes the value of `nodes[order[i]]`).
fn permute<T: Copy>(x: &mut [T], nodes: &[usize], order: &[usize]) {
    let old: Vec<T> = nodes.iter().map(|&n| x[n]).collect();
    for (&n, &o) in nodes.iter().zip(order) {
        x[n] = old[o];
    }
}

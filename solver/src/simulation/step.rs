//! One step (METHOD.md section 6), central difference with a variable step:
//! 1. velocities `v^{n+1/2} = v^{n-1/2} - dt_n M^-1 f_int^n` on free components,
//!    the prescribed velocity at `t_{n+1/2}` on the others (their reaction does the
//!    external work);
//! 2. displacements `u^{n+1} = u^n + dt_{n+1/2} v^{n+1/2}`;
//! 3. the element kernel at every element in parallel (stress update, internal
//!    force, stress work, characteristic length), into per-element buffers;
//! 4. assembly of nodal forces in a fixed order (per node, over its element
//!    corners), so the result is bitwise the same on any number of threads;
//! 5. the next stable step `dt = cfl * min_e factor_e L_e / c` (`Model::step_factor`);
//! 6. h-adaptivity and crack growth ([`super::adapt`], [`super::cracks`]), and
//!    forces again where they changed the structure; subcycled, crack growth
//!    also between the substeps.

use super::cracks::CrackPass;
use super::phases::Stopwatch;
use super::{ELEM_CHUNK, ElemPartial, INTERFACE_CHUNK, NO_PATCH, NODE_CHUNK, Simulation, SolverError};
use crate::element::kernel::{GaussState, KernelOut, KernelScratch, hex8_step};
use crate::exact::ExactSum;
use crate::math::Vec3;
use crate::par::*;
use crate::spg::kernel::{PatchScratch, patch_defects, patch_step};

/// The most levels a step is split into: at most `2^20` substeps.
const MAX_SUBSTEP_LOG2: u32 = 20;

impl Simulation {
    /// The step the next call to [`Self::step`] takes (s): the stable step
    /// `state.dt`, except just before the scenario's end time, which is landed on
    /// exactly. When the end is less than two stable steps away, what is left is
    /// split into two equal steps, so no sliver of a step follows a full one.
    /// Nothing else sets dt: not an output frame, a viewer, a recording or a pause
    /// (METHOD.md section 6).
    pub fn next_dt(&self) -> f64 {
        let (dt, left) = (self.state.dt, self.params.end_time - self.state.time);
        if left <= 0.0 || left > 2.0 * dt {
            dt
        } else if left <= dt {
            left
        } else {
            0.5 * left
        }
    }

    /// `k` of a coming step of `dt`: its fine nodes take `2^k` substeps of at
    /// most the patches' stable step (0 without subcycling or patches).
    fn substep_log2(&self, dt: f64) -> u32 {
        let fine = self.state.dt_fine;
        if !self.params.subcycling || !(fine < dt) || !(fine > 0.0) {
            return 0;
        }
        // The smallest k with dt / 2^k <= fine.
        (0..=MAX_SUBSTEP_LOG2).find(|&k| dt / (1u64 << k) as f64 <= fine).unwrap_or(MAX_SUBSTEP_LOG2)
    }

    fn step_inner(&mut self) -> Result<(), SolverError> {
        let dt = self.next_dt();
        let lands = dt == self.params.end_time - self.state.time;
        let k = self.substep_log2(dt);
        let substeps = 1u64 << k;
        // The fine nodes' substep, now and in the last step (dt / 2^k is exact).
        let h = dt / substeps as f64;
        let h_prev = self.state.dt_prev / (1u64 << self.state.substep_log2) as f64;
        let t0 = self.state.time;

        // 1-2. Every node: a kick over the central-difference interval of its
        // own steps (its last and its next), the prescribed components, a drift
        // over its next step. The coarse nodes are then where they are at the
        // step's end; the fine nodes after their first substep.
        let mut w_ext = self.kick_drift(t0, [dt, h], [self.state.dt_prev, h_prev], false);
        // The fine nodes' further substeps (Belytschko, Yen and Mullen 1979): the
        // patches and the hexahedra at them afresh each substep, the coarse nodes
        // of those hexahedra interpolated linearly along their step.
        for j in 1..substeps {
            let tau = j as f64 * h;
            self.fine_forces(dt - tau, h)?;
            self.grow_cracks_between_substeps(t0 + tau, h, dt - tau)?;
            let w = self.kick_drift(t0 + tau, [h, h], [h, h], true);
            w_ext.merge(&w);
        }
        let mut kinetic = if substeps == 1 {
            sum_chunks(&self.partial)
        } else {
            let owned = self.link.as_ref().map(|l| &l.plan.owned[..]);
            kinetic_energy(&self.state.v, &self.state.mass, owned, &mut self.partial)
        };
        if let Some(link) = &mut self.link {
            link.comm().sum_exact(&mut [&mut kinetic, &mut w_ext]);
        }
        let st = &mut self.state;
        st.energy.kinetic = kinetic.value();
        st.energy.external += w_ext.value();
        // Landing on the end time: exactly it, whatever the rounding of the sum.
        st.time = if lands { self.params.end_time } else { st.time + dt };
        st.step += 1;
        st.substeps += substeps;
        st.dt_prev = dt;
        st.substep_log2 = k;
        st.fine.copy_from_slice(&self.fine_now);

        // 3-5, then h-adaptivity: new patches need forces and a stable step at once.
        self.compute_forces_over(dt, h)?;
        let pass = CrackPass { time: self.state.time, dt, may_enrich: true };
        let clock = Stopwatch::start();
        let changed = self.adapt()? + self.grow_cracks(pass)?;
        self.phases.structure += clock.seconds();
        if changed > 0 {
            self.compute_forces(0.0)?;
            self.rebalance_if_due()?;
        }
        Ok(())
    }

    /// Kicks and drifts the nodes from time `t`; with `fine_only` the fine ones
    /// alone. `steps` are the `[coarse, fine]` nodes' next steps, `prev` their
    /// last ones (a node's last is fine if it was fine in the last step,
    /// `State::fine`; within a step every fine node's is `steps[1]`). Prescribed
    /// components take their velocity at the middle of their step. Returns the
    /// external work of the prescribed components. Without `fine_only` the
    /// kinetic energy of the new velocities goes to `partial`, by chunks.
    /// Both count the nodes this domain owns ([`Self::owned`]) alone.
    fn kick_drift(&mut self, t: f64, steps: [f64; 2], prev: [f64; 2], fine_only: bool) -> ExactSum {
        let owned = self.link.as_ref().map(|l| &l.plan.owned[..]);
        let owns = |n: usize| owned.is_none_or(|o| o[n]);
        let (model, st) = (&self.model, &mut self.state);
        let (fine, fine_before) = (&self.fine_now, &st.fine);
        let step_of = |n: usize| steps[usize::from(fine[n])];
        // The central-difference interval before node n's next step. Without
        // subcycling (k = 0 now and in the last step) it is 0.5 (dt_prev + dt).
        let dt_c_of = |n: usize| {
            let before = if fine_only { steps[1] } else { prev[usize::from(fine_before[n])] };
            0.5 * (before + step_of(n))
        };
        let due = |n: usize| !fine_only || fine[n];
        // A substep visits the fine nodes alone, by chunks of the node arrays;
        // in one pass when none of them is prescribed.
        let fine_nodes = &self.fine_nodes;
        let (inv_mass, force) = (&st.inv_mass, &st.force);
        // Node n's kick (its velocity `vi`) and drift (its displacement `ui`
        // by the velocity `vi`), the same arithmetic on either path below.
        let kick = |n: usize, vi: &mut Vec3| {
            let dt_c = dt_c_of(n);
            for k in 0..3 {
                vi[k] -= dt_c * inv_mass[n] * force[n][k];
            }
        };
        let drift = |n: usize, ui: &mut Vec3, vi: &Vec3| {
            let step = step_of(n);
            for k in 0..3 {
                ui[k] += step * vi[k];
            }
        };
        if fine_only && !self.prescribed_fine {
            st.v.par_chunks_mut(NODE_CHUNK).zip(st.u.par_chunks_mut(NODE_CHUNK)).enumerate().for_each(
                |(c, (vc, uc))| {
                    let base = c * NODE_CHUNK;
                    for &n in fine_nodes.in_chunk(c) {
                        let (n, i) = (n as usize, n as usize - base);
                        kick(n, &mut vc[i]);
                        drift(n, &mut uc[i], &vc[i]);
                    }
                },
            );
            return ExactSum::new();
        }
        st.v.par_chunks_mut(NODE_CHUNK).enumerate().for_each(|(c, vc)| {
            let base = c * NODE_CHUNK;
            if fine_only {
                fine_nodes.in_chunk(c).iter().for_each(|&n| kick(n as usize, &mut vc[n as usize - base]));
            } else {
                vc.iter_mut().enumerate().for_each(|(i, vi)| kick(base + i, vi));
            }
        });
        let mut w_ext = ExactSum::new();
        for p in &model.prescribed {
            let (n, k) = (p.node as usize, p.axis as usize);
            if !due(n) {
                continue;
            }
            let (m, dt_c) = (st.mass[n], dt_c_of(n));
            // Undo the free update to recover the last velocity, then prescribe.
            let v_old = st.v[n][k] + dt_c * st.inv_mass[n] * st.force[n][k];
            let v_new = model.boundaries[p.boundary as usize].velocity_at(t + 0.5 * step_of(n));
            st.v[n][k] = v_new;
            // Reaction R = m (v_new - v_old) / dt_c + f; work R * mean velocity * dt_c.
            if owns(n) {
                w_ext.add(0.5 * m * (v_new * v_new - v_old * v_old) + st.force[n][k] * 0.5 * (v_new + v_old) * dt_c);
            }
        }
        let (v, mass) = (&st.v, &st.mass);
        st.u.par_chunks_mut(NODE_CHUNK).zip(self.partial.par_iter_mut()).enumerate().for_each(|(c, (uc, ke))| {
            let base = c * NODE_CHUNK;
            if fine_only {
                fine_nodes
                    .in_chunk(c)
                    .iter()
                    .for_each(|&n| drift(n as usize, &mut uc[n as usize - base], &v[n as usize]));
                return;
            }
            let mut sum = ExactSum::new();
            for (i, ui) in uc.iter_mut().enumerate() {
                let n = base + i;
                drift(n, ui, &v[n]);
                if owns(n) {
                    sum.add(node_kinetic_energy(mass[n], &v[n]));
                }
            }
            *ke = sum;
        });
        w_ext
    }

    /// Steps still to take to the scenario's end time at the current stable step
    /// (a lower bound once elements are enriched: their steps are shorter).
    /// Infinite when the step has underflowed to zero.
    pub fn estimated_steps(&self) -> f64 {
        let left = (self.params.end_time - self.state.time).max(0.0);
        if left == 0.0 { 0.0 } else { left / self.state.dt }
    }

    /// Refuses a run estimated ([`Self::estimated_steps`]) to need more than
    /// `max` steps; the message has the estimate and says how to go on.
    pub fn check_steps(&self, max: u64) -> Result<(), String> {
        let steps = self.estimated_steps();
        if steps > max as f64 {
            return Err(format!(
                "time.end_time = {:e} s at the stable step {:.3e} s needs at least {steps:.3e} steps, more than --max-steps {max} (raise it, or shorten the run)",
                self.params.end_time, self.state.dt
            ));
        }
        Ok(())
    }

    /// Takes one step of [`Self::next_dt`].
    pub fn step(&mut self) -> Result<(), SolverError> {
        self.in_pool(|s| s.step_inner())
    }

    /// Steps until the time reaches or passes `time`, calling `each_step` after
    /// every step. `time` does not shorten a step (only the scenario's end time
    /// does), so where a caller stops, and how often, never changes the run.
    pub fn advance_to(&mut self, time: f64, mut each_step: impl FnMut(&Simulation) + Send) -> Result<(), SolverError> {
        self.in_pool(|s| {
            while s.state.time < time {
                s.step_inner()?;
                each_step(s);
            }
            Ok(())
        })
    }

    /// Runs the element kernels with the current displacements and velocities over a
    /// step of `dt`, assembles forces, and sets the next stable step.
    pub(crate) fn compute_forces(&mut self, dt: f64) -> Result<(), SolverError> {
        self.compute_forces_over(dt, dt)
    }

    /// [`Self::compute_forces`] at the end of a step of `dt` whose fine part
    /// (the patches and the hexahedra at their nodes) took substeps of `h`.
    pub(crate) fn compute_forces_over(&mut self, dt: f64, h: f64) -> Result<(), SolverError> {
        self.hex_kernels(dt, h, None);
        self.patch_kernels(h);
        self.assemble(false);
        let lag = if h < dt { 0.5 * (dt - h) * self.interface_power() } else { 0.0 };
        let Sums { work, stab, len, dt_fine } = self.element_sums(false)?;
        let params = &self.params;
        let dt_hex = params.cfl * len / self.model.material.wave_speed();
        let subcycled = params.subcycling && dt_hex.is_finite() && dt_fine < dt_hex;
        let [coarse, fine] = if subcycled { self.level_costs() } else { [0.0; 2] };
        let st = &mut self.state;
        st.dt_fine = dt_fine;
        st.dt = if subcycled {
            // Subcycling: the largest `2^k dt_fine` within the hexahedra's step
            // (the patches, the costly part, at their whole stable step), or
            // the hexahedra's whole step with `2^(k+1)` shorter substeps,
            // whichever costs less a simulated second.
            let k = (1..=MAX_SUBSTEP_LOG2).take_while(|&k| dt_fine * (1u64 << k) as f64 <= dt_hex).last().unwrap_or(0);
            let m = (1u64 << k) as f64;
            let per_second = |dt: f64, substeps: f64| (coarse + substeps * fine) / dt;
            if k < MAX_SUBSTEP_LOG2 && per_second(dt_hex, 2.0 * m) < per_second(m * dt_fine, m) {
                dt_hex
            } else {
                dt_fine * m
            }
        } else {
            dt_hex.min(dt_fine)
        };
        if dt > 0.0 {
            st.last_work = work;
            st.interface_lag = lag;
        }
        self.book_work(work, stab)
    }

    /// The elements' stress work in `elem_out` (all, or with `interface_only`
    /// the interface hexahedra's) plus the patches' in `patch_out`, and the
    /// patches' stored stabilization energy, summed exactly; the elements'
    /// smallest `factor_e L_e` (m) and the patches' stable step: per chunk in
    /// parallel, so the same on any number of threads, and across the domains
    /// of a distributed run. An inverted element or patch is an error (on every
    /// domain at once: the one with the lowest global index).
    fn element_sums(&mut self, interface_only: bool) -> Result<Sums, SolverError> {
        let (step_factor, interface) = (&self.model.step_factor, &self.interface_elements);
        self.elem_partial.par_iter_mut().zip(self.elem_out.par_chunks(ELEM_CHUNK)).enumerate().for_each(
            |(c, (p, chunk))| {
                let mut r = ElemPartial { work: ExactSum::new(), len: f64::INFINITY, bad: None };
                let base = c * ELEM_CHUNK;
                let mut add = |e: usize| {
                    let o = &chunk[e - base];
                    r.work.add(o.energy);
                    r.len = r.len.min(o.char_length * step_factor[e]);
                    if !(o.min_jacobian > 0.0) && r.bad.is_none() {
                        r.bad = Some((e, o.min_jacobian));
                    }
                };
                if interface_only {
                    let span = (base / INTERFACE_CHUNK, (base + chunk.len()).div_ceil(INTERFACE_CHUNK));
                    interface.in_chunks(span.0, span.1).iter().for_each(|&e| add(e as usize));
                } else {
                    (base..base + chunk.len()).for_each(add);
                }
                *p = r;
            },
        );
        let (mut work, mut len, mut bad) = (ExactSum::new(), f64::INFINITY, None);
        for p in &self.elem_partial {
            work.merge(&p.work);
            len = len.min(p.len);
            bad = bad.or(p.bad);
        }
        let (mut stab, mut dt_fine) = (ExactSum::new(), f64::INFINITY);
        let cfl = self.params.enrichment.particle_cfl;
        for (o, p) in self.patch_out.iter().zip(&self.state.patches) {
            work.add(o.work);
            stab.add(o.stab_energy);
            dt_fine = dt_fine.min(cfl * o.dt_critical);
            let e = p.element as usize;
            if !(o.min_jacobian > 0.0) && bad.is_none_or(|(b, _)| e < b) {
                bad = Some((e, o.min_jacobian));
            }
        }
        if let Some(link) = &mut self.link {
            // The first bad element by global index, then its Jacobian.
            let global = bad.map_or(f64::INFINITY, |(e, _)| link.plan.elements[e] as f64);
            let mut mins = [len, global, dt_fine];
            link.comm().min(&mut mins);
            link.comm().sum_exact(&mut [&mut work, &mut stab]);
            (len, dt_fine) = (mins[0], mins[2]);
            if mins[1].is_finite() {
                let mut jacobian = [bad.filter(|_| global == mins[1]).map_or(f64::INFINITY, |(_, j)| j)];
                link.comm().min(&mut jacobian);
                let element = mins[1] as usize + 1;
                return Err(SolverError::InvertedElement { element, time: self.state.time, jacobian: jacobian[0] });
            }
        } else if let Some((e, jacobian)) = bad {
            return Err(SolverError::InvertedElement { element: e + 1, time: self.state.time, jacobian });
        }
        Ok(Sums { work: work.value(), stab: stab.value(), len, dt_fine })
    }

    /// Adds `work` (J) to the stress work, takes `stab` (J) as the stored
    /// stabilization energy, and sets the internal energy; a non-finite energy is
    /// an error.
    fn book_work(&mut self, work: f64, stab: f64) -> Result<(), SolverError> {
        let st = &mut self.state;
        st.stress_work += work;
        st.stab_energy = stab;
        st.energy.internal = st.internal_energy();
        for (what, value) in [("internal energy", st.energy.internal), ("kinetic energy", st.energy.kinetic)] {
            if !value.is_finite() {
                return Err(SolverError::NonFinite { what, value, time: st.time, step: st.step });
            }
        }
        Ok(())
    }

    /// The power (W) the interface hexahedra take from their coarse nodes now,
    /// `sum f . v` over those corners, summed exactly.
    fn interface_power(&mut self) -> f64 {
        let fe_slots = 8 * self.model.mesh.elements.len();
        let st = &self.state;
        let (offsets, entries, v) = (&st.node_offsets, &st.node_entries, &st.v);
        let (elem_out, fine, interface) = (&self.elem_out, &self.fine_now, &self.interface);
        self.partial.par_iter_mut().enumerate().for_each(|(c, p)| {
            let end = ((c + 1) * NODE_CHUNK).min(v.len());
            let mut sum = ExactSum::new();
            for n in (c * NODE_CHUNK..end).filter(|&n| !fine[n]) {
                for &entry in &entries[offsets[n] as usize..offsets[n + 1] as usize] {
                    let entry = entry as usize;
                    if entry < fe_slots && interface[entry / 8] {
                        let f = &elem_out[entry / 8].force[entry % 8];
                        sum.add(f[0] * v[n][0] + f[1] * v[n][1] + f[2] * v[n][2]);
                    }
                }
            }
            *p = sum;
        });
        let mut sum = sum_chunks(&self.partial);
        if let Some(link) = &mut self.link {
            link.comm().sum_exact(&mut [&mut sum]);
        }
        sum.value()
    }

    /// One substep of `h` of the fine part, `back` (s) before the step's end:
    /// the patches' and the interface hexahedra's kernels (the coarse nodes of
    /// those at `u - back v`, on their straight path), their work, and the fine
    /// nodes' forces.
    fn fine_forces(&mut self, back: f64, h: f64) -> Result<(), SolverError> {
        self.hex_kernels(h, h, Some(back));
        self.patch_kernels(h);
        self.assemble(true);
        let Sums { work, stab, .. } = self.element_sums(true)?;
        self.book_work(work, stab)
    }

    /// What a coarse step and a substep cost, in hexahedron evaluations
    /// ([`super::PARTICLE_COST`] a particle), over every domain: the
    /// hexahedra and the patches once a step, the interface hexahedra and
    /// the patches once a substep. Counts alone, so the step rule they feed
    /// depends on the scenario, not on the machine.
    fn level_costs(&mut self) -> [f64; 2] {
        let particles = self.particle_count() as f64 * super::PARTICLE_COST;
        let hexahedra = (self.model.mesh.elements.len() - self.state.patches.len()) as f64;
        let interface = self.interface_elements.len() as f64;
        let (mut coarse, mut fine) = (ExactSum::new(), ExactSum::new());
        coarse.add(hexahedra + particles);
        fine.add(interface + particles);
        if let Some(link) = &mut self.link {
            link.comm().sum_exact(&mut [&mut coarse, &mut fine]);
        }
        [coarse.value(), fine.value()]
    }

    /// Crack growth between two substeps (METHOD.md 8.5), at time `t`, after
    /// the fine forces of the substep of `h` that ends there (coarse nodes
    /// `back` before the step's end): the patches, where cracks start and
    /// run, have just been evaluated, and a cut changes only its patch's
    /// nodes, all fine. So cracks are looked for at the patches' pace, not
    /// once a coarse step, and where they run does not depend on how long
    /// the coarse step is. Enrichment waits for the step's end.
    fn grow_cracks_between_substeps(&mut self, t: f64, h: f64, back: f64) -> Result<(), SolverError> {
        // A cut changes its patch's nodes alone, all fine: their forces again,
        // with the coarse nodes of the interface hexahedra on their path.
        let clock = Stopwatch::start();
        let cut = self.grow_cracks(CrackPass { time: t, dt: h, may_enrich: false })?;
        self.phases.structure += clock.seconds();
        if cut > 0 {
            self.fine_forces(back, 0.0)?;
        }
        Ok(())
    }

    /// The hexahedra's kernels into `elem_out`: over `dt`, the interface ones
    /// over `h`. With `Some(back)` the interface ones alone (visited by
    /// chunks of `INTERFACE_CHUNK`, so a coarse hexahedron costs nothing), their
    /// coarse nodes at `u - back v` (where they were `back` before the step's end).
    fn hex_kernels(&mut self, dt: f64, h: f64, back: Option<f64>) {
        let clock = Stopwatch::start();
        let model = &self.model;
        let st = &mut self.state;
        let (u, v) = (&st.u, &st.v);
        let (patch_of, interface, fine) = (&st.patch_of, &self.interface, &self.fine_now);
        let at = HexInputs { model, u, v, fine };
        if let Some(back) = back {
            let elements = &self.interface_elements;
            st.gauss
                .par_chunks_mut(INTERFACE_CHUNK)
                .zip(self.elem_out.par_chunks_mut(INTERFACE_CHUNK))
                .enumerate()
                .for_each_init(KernelScratch::default, |scratch, (c, (gc, oc))| {
                    let base = c * INTERFACE_CHUNK;
                    for &e in elements.in_chunk(c) {
                        let (e, i) = (e as usize, e as usize - base);
                        oc[i] = at.kernel(e, &mut gc[i], h, Some(back), scratch);
                    }
                });
            self.phases.interface += clock.seconds();
            return;
        }
        st.gauss.par_iter_mut().zip(self.elem_out.par_iter_mut()).enumerate().with_min_len(64).for_each_init(
            KernelScratch::default,
            |scratch, (e, (gs, o))| {
                *o = if patch_of[e] != NO_PATCH {
                    KernelOut { char_length: f64::INFINITY, min_jacobian: 1.0, ..Default::default() }
                } else {
                    at.kernel(e, gs, if interface[e] { h } else { dt }, None, scratch)
                };
            },
        );
        self.phases.hexahedra += clock.seconds();
    }

    /// The patches' kernels over a step of `dt`: their work, energies, steps
    /// and Jacobians in `patch_out` ([`Self::element_sums`] sums them), their
    /// forces in `patch_force`.
    fn patch_kernels(&mut self, dt: f64) {
        let clock = Stopwatch::start();
        let (model, st) = (&self.model, &mut self.state);
        let (u, v) = (&st.u, &st.v);
        let slots = model.patch_slots();
        let mat = &model.material;
        let mean_dilatation = model.volumetric == crate::element::Volumetric::MeanDilatation;
        st.patches
            .par_iter_mut()
            .zip(self.patch_force.par_chunks_mut(slots))
            .zip(self.patch_out.par_iter_mut())
            .for_each(|((p, f), o)| {
                PATCH_SCRATCH.with_borrow_mut(|scratch| *o = patch_step(p, u, v, mat, dt, mean_dilatation, scratch, f))
            });
        self.phases.patches += clock.seconds();
    }

    /// Sums each node's force over its slots in a fixed order (bitwise the same
    /// on any thread count); with `fine_only`, the fine nodes' alone (all their
    /// slots are fine: patches and interface hexahedra).
    fn assemble(&mut self, fine_only: bool) {
        let fe_slots = 8 * self.model.mesh.elements.len();
        let st = &mut self.state;
        let (offsets, entries) = (&st.node_offsets, &st.node_entries);
        let (elem_out, patch_force) = (&self.elem_out, &self.patch_force);
        let sum_slots = |n: usize, f: &mut Vec3| {
            let mut s = [0.0; 3];
            let (a, b) = (offsets[n] as usize, offsets[n + 1] as usize);
            for &entry in &entries[a..b] {
                let entry = entry as usize;
                let fe = if entry < fe_slots {
                    &elem_out[entry / 8].force[entry % 8]
                } else {
                    &patch_force[entry - fe_slots]
                };
                s[0] += fe[0];
                s[1] += fe[1];
                s[2] += fe[2];
            }
            *f = s;
        };
        if fine_only {
            // The fine nodes alone, by chunks of the node array.
            let fine_nodes = &self.fine_nodes;
            st.force.par_chunks_mut(NODE_CHUNK).enumerate().for_each(|(c, fc)| {
                let base = c * NODE_CHUNK;
                for &n in fine_nodes.in_chunk(c) {
                    sum_slots(n as usize, &mut fc[n as usize - base]);
                }
            });
        } else {
            st.force.par_iter_mut().enumerate().with_min_len(256).for_each(|(n, f)| sum_slots(n, f));
        }
        if let Some(link) = &mut self.link {
            let only = fine_only.then_some(&self.fine_now[..]);
            link.halo_forces(&self.elem_out, &self.patch_force, &mut self.state.force, only);
        }
    }

    /// Sets displacements and velocities directly and runs the element kernels over
    /// a step of `dt`, as if the body had moved that way: for tests that drive the
    /// kinematics (patch tests, objectivity). Time advances by `dt`.
    /// The patches' incremental state follows the jump: `H` is summed afresh and
    /// each stabilization defect moves by the change the jump makes to it (not
    /// by `dt` times its rate, as in a step).
    pub fn drive(&mut self, u: &[Vec3], v: &[Vec3], dt: f64) -> Result<(), SolverError> {
        for patch in &mut self.state.patches {
            patch.h_valid = false;
            if patch.defect_valid {
                // The kernel adds `dt d_dot` of `v` on top: taken off here.
                let (old, new, rate) =
                    (patch_defects(patch, &self.state.u), patch_defects(patch, u), patch_defects(patch, v));
                for (((e, o), n), r) in patch.defect.iter_mut().zip(&old).zip(&new).zip(&rate) {
                    for i in 0..3 {
                        for q in 0..8 {
                            e[i][q] += n[i][q] - o[i][q] - dt * r[i][q];
                        }
                    }
                }
            }
        }
        self.state.u.copy_from_slice(u);
        self.state.v.copy_from_slice(v);
        self.state.time += dt;
        self.state.step += 1;
        self.in_pool(|s| s.compute_forces(dt))
    }
}

thread_local! {
    /// Each thread's patch-kernel scratch, made once per thread (the kernel
    /// overwrites what it reads, so which thread's it is never shows in the
    /// results). Made per rayon job instead, its zeroing and move (memset
    /// and memmove) took 5.4 % of the subcycled bars' samples (k = 6)
    /// against 3.5 % now. Borrowed for one `patch_step` at a time: the
    /// kernel starts no parallel work, so no stolen job can borrow it again
    /// on the same thread.
    static PATCH_SCRATCH: std::cell::RefCell<PatchScratch> = std::cell::RefCell::new(PatchScratch::default());
}

/// What a hexahedron's kernel reads besides its own Gauss points.
struct HexInputs<'a> {
    model: &'a crate::model::Model,
    u: &'a [Vec3],
    v: &'a [Vec3],
    fine: &'a [bool],
}

impl HexInputs<'_> {
    /// Hexahedron `e`'s kernel over a step of `dt`; with `Some(back)` its
    /// coarse nodes at `u - back v`.
    #[inline]
    fn kernel(
        &self,
        e: usize,
        gs: &mut GaussState,
        dt: f64,
        back: Option<f64>,
        scratch: &mut KernelScratch,
    ) -> KernelOut {
        let (model, u, v) = (self.model, self.u, self.v);
        let conn = &model.mesh.elements[e];
        let mut xe = [[0.0; 3]; 8];
        let mut ue = [[0.0; 3]; 8];
        let mut ve = [[0.0; 3]; 8];
        for a in 0..8 {
            let n = conn[a] as usize;
            ue[a] = match back {
                Some(b) if !self.fine[n] => [0, 1, 2].map(|k| u[n][k] - b * v[n][k]),
                _ => u[n],
            };
            ve[a] = v[n];
            let x0 = model.mesh.nodes[n];
            xe[a] = [x0[0] + ue[a][0], x0[1] + ue[a][1], x0[2] + ue[a][2]];
        }
        hex8_step(model.ref_element(e), &xe, &ue, &ve, gs, &model.material, dt, model.volumetric, scratch)
    }
}

/// What [`Simulation::element_sums`] gives.
struct Sums {
    /// Stress work of the elements and patches over the step (J).
    work: f64,
    /// Stored stabilization energy of the patches (J).
    stab: f64,
    /// The hexahedra's smallest `factor_e L_e` (m).
    len: f64,
    /// The patches' stable step, `particle_cfl` included (s; infinite without patches).
    dt_fine: f64,
}

/// The kinetic energy `sum m |v|^2 / 2` (J) of the nodes `owned` (all without
/// a domain), summed exactly by chunks of nodes (into `partial`).
fn kinetic_energy(v: &[Vec3], mass: &[f64], owned: Option<&[bool]>, partial: &mut [ExactSum]) -> ExactSum {
    partial.par_iter_mut().enumerate().for_each(|(c, ke)| {
        let end = ((c + 1) * NODE_CHUNK).min(v.len());
        let mut sum = ExactSum::new();
        for n in (c * NODE_CHUNK..end).filter(|&n| owned.is_none_or(|o| o[n])) {
            sum.add(node_kinetic_energy(mass[n], &v[n]));
        }
        *ke = sum;
    });
    sum_chunks(partial)
}

/// `m |v|^2 / 2` of one node (J).
#[inline]
fn node_kinetic_energy(m: f64, v: &Vec3) -> f64 {
    0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
}

/// The chunks' partial sums together.
fn sum_chunks(partial: &[ExactSum]) -> ExactSum {
    let mut s = ExactSum::new();
    partial.iter().for_each(|p| s.merge(p));
    s
}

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
//!    forces again where they changed the structure.

use super::{ELEM_CHUNK, ElemPartial, NO_PATCH, NODE_CHUNK, Simulation, SolverError};
use crate::element::kernel::{GaussState, KernelOut, KernelScratch, hex8_step};
use crate::math::Vec3;
use crate::par::*;
use crate::spg::kernel::patch_step;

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

    fn step_inner(&mut self) -> Result<(), SolverError> {
        let dt = self.next_dt();
        let lands = dt == self.params.end_time - self.state.time;
        let dt_c = 0.5 * (self.state.dt_prev + dt);
        let t_half = self.state.time + 0.5 * dt;
        let (model, params) = (&self.model, &self.params);
        let st = &mut self.state;

        // 1-2. Free components: central difference. Then the prescribed ones.
        let update_v = |v: &mut [Vec3], f: &[Vec3], inv_mass: &[f64]| {
            v.par_chunks_mut(NODE_CHUNK).zip(f.par_chunks(NODE_CHUNK)).enumerate().for_each(|(c, (vc, fc))| {
                let inv_mass = &inv_mass[c * NODE_CHUNK..];
                for i in 0..vc.len() {
                    for k in 0..3 {
                        vc[i][k] -= dt_c * inv_mass[i] * fc[i][k];
                    }
                }
            });
        };
        update_v(&mut st.v, &st.force, &st.inv_mass);
        let mut w_ext = 0.0;
        for p in &model.prescribed {
            let (n, k) = (p.node as usize, p.axis as usize);
            let m = st.mass[n];
            // Undo the free update to recover v^{n-1/2}, then prescribe.
            let v_old = st.v[n][k] + dt_c * st.inv_mass[n] * st.force[n][k];
            let v_new = model.boundaries[p.boundary as usize].velocity_at(t_half);
            st.v[n][k] = v_new;
            // Reaction R = m (v_new - v_old) / dt_c + f; work R * mean velocity * dt_c.
            w_ext += 0.5 * m * (v_new * v_new - v_old * v_old) + st.force[n][k] * 0.5 * (v_new + v_old) * dt_c;
        }
        st.energy.external += w_ext;
        let update_u = |u: &mut [Vec3], v: &[Vec3], mass: &[f64], partial: &mut [f64]| {
            u.par_chunks_mut(NODE_CHUNK)
                .zip(v.par_chunks(NODE_CHUNK))
                .zip(partial.par_iter_mut())
                .enumerate()
                .for_each(|(c, ((uc, vc), ke))| {
                    let base = c * NODE_CHUNK;
                    let mut sum = 0.0;
                    for i in 0..uc.len() {
                        let m = mass[base + i];
                        for k in 0..3 {
                            uc[i][k] += dt * vc[i][k];
                            sum += 0.5 * m * vc[i][k] * vc[i][k];
                        }
                    }
                    *ke = sum;
                });
        };
        update_u(&mut st.u, &st.v, &st.mass, &mut self.partial);
        st.energy.kinetic = self.partial.iter().sum();
        // Landing on the end time: exactly it, whatever the rounding of the sum.
        st.time = if lands { params.end_time } else { st.time + dt };
        st.step += 1;
        st.dt_prev = dt;

        // 3-5, then h-adaptivity: new patches need forces and a stable step at once.
        self.compute_forces(dt)?;
        let changed = self.adapt()? + self.grow_cracks()?;
        if changed > 0 {
            self.compute_forces(0.0)?;
        }
        Ok(())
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
        let (model, params) = (&self.model, &self.params);
        let st = &mut self.state;
        let (u, v) = (&st.u, &st.v);
        let patch_of = &st.patch_of;
        let kernel = |gauss: &mut [GaussState], out: &mut [KernelOut]| {
            gauss.par_iter_mut().zip(out.par_iter_mut()).enumerate().with_min_len(64).for_each_init(
                KernelScratch::default,
                |scratch, (e, (gs, o))| {
                    if patch_of[e] != NO_PATCH {
                        *o = KernelOut { char_length: f64::INFINITY, min_jacobian: 1.0, ..Default::default() };
                        return;
                    }
                    let conn = &model.mesh.elements[e];
                    let mut xe = [[0.0; 3]; 8];
                    let mut ue = [[0.0; 3]; 8];
                    let mut ve = [[0.0; 3]; 8];
                    for a in 0..8 {
                        let n = conn[a] as usize;
                        ue[a] = u[n];
                        ve[a] = v[n];
                        let x0 = model.mesh.nodes[n];
                        xe[a] = [x0[0] + ue[a][0], x0[1] + ue[a][1], x0[2] + ue[a][2]];
                    }
                    *o = hex8_step(
                        &model.ref_elements[e],
                        &xe,
                        &ue,
                        &ve,
                        gs,
                        &model.material,
                        dt,
                        model.volumetric,
                        scratch,
                    );
                },
            );
        };
        let elem_out = &mut self.elem_out;
        let fe_slots = 8 * model.mesh.elements.len();
        let (offsets, entries) = (&st.node_offsets, &st.node_entries);
        let assemble = |force: &mut [Vec3], elem_out: &[KernelOut], patch_force: &[Vec3]| {
            force.par_iter_mut().enumerate().with_min_len(256).for_each(|(n, f)| {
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
            });
        };
        kernel(&mut st.gauss, elem_out);
        let slots = model.patch_slots();
        let mat = &model.material;
        let mean_dilatation = model.volumetric == crate::element::Volumetric::MeanDilatation;
        st.patches
            .par_iter_mut()
            .zip(self.patch_force.par_chunks_mut(slots))
            .zip(self.patch_out.par_iter_mut())
            .for_each_init(KernelScratch::default, |scratch, ((p, f), o)| {
                *o = patch_step(p, u, v, mat, dt, mean_dilatation, scratch, f)
            });
        assemble(&mut st.force, elem_out, &self.patch_force);
        // Per-chunk reductions in parallel, combined in chunk order: the same sums
        // on any number of threads.
        self.elem_partial.par_iter_mut().zip(self.elem_out.par_chunks(ELEM_CHUNK)).enumerate().for_each(
            |(c, (p, chunk))| {
                let mut r = ElemPartial { work: 0.0, len: f64::INFINITY, bad: None };
                for (i, o) in chunk.iter().enumerate() {
                    r.work += o.energy;
                    r.len = r.len.min(o.char_length * model.step_factor[c * ELEM_CHUNK + i]);
                    if !(o.min_jacobian > 0.0) && r.bad.is_none() {
                        r.bad = Some((c * ELEM_CHUNK + i, o.min_jacobian));
                    }
                }
                *p = r;
            },
        );
        let mut work = 0.0;
        let mut len = f64::INFINITY;
        for p in &self.elem_partial {
            work += p.work;
            len = len.min(p.len);
            if let Some((e, jacobian)) = p.bad {
                return Err(SolverError::InvertedElement { element: e + 1, time: st.time, jacobian });
            }
        }
        let wave = model.material.wave_speed();
        let mut dt_next = params.cfl * len / wave;
        let mut stab = 0.0;
        for (i, o) in self.patch_out.iter().enumerate() {
            work += o.work;
            stab += o.stab_energy;
            dt_next = dt_next.min(params.enrichment.particle_cfl * o.dt_critical);
            if !(o.min_jacobian > 0.0) {
                let element = st.patches[i].element as usize + 1;
                return Err(SolverError::InvertedElement { element, time: st.time, jacobian: o.min_jacobian });
            }
        }
        st.stress_work += work;
        st.stab_energy = stab;
        st.energy.internal = st.stress_work + st.stab_energy;
        for (what, value) in [("internal energy", st.energy.internal), ("kinetic energy", st.energy.kinetic)] {
            if !value.is_finite() {
                return Err(SolverError::NonFinite { what, value, time: st.time, step: st.step });
            }
        }
        st.dt = dt_next;
        Ok(())
    }

    /// Sets displacements and velocities directly and runs the element kernels over
    /// a step of `dt`, as if the body had moved that way: for tests that drive the
    /// kinematics (patch tests, objectivity). Time advances by `dt`.
    pub fn drive(&mut self, u: &[Vec3], v: &[Vec3], dt: f64) -> Result<(), SolverError> {
        self.state.u.copy_from_slice(u);
        self.state.v.copy_from_slice(v);
        self.state.time += dt;
        self.state.step += 1;
        self.in_pool(|s| s.compute_forces(dt))
    }
}

//! Gathering the domains' states into the whole model on domain 0, for the
//! outputs a one-domain run writes (history rows, summary, VTK, recordings).

use crate::element::kernel::GaussState;
use crate::math::Vec3;
use crate::simulation::{Simulation, SolverError};
use crate::spg::patch::Patch;

/// What one domain sends: its owned nodes' kinematics, forces and masses,
/// its elements' Gauss-point states and its patches (particles included),
/// by global index.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Piece {
    nodes: Vec<u32>,
    u: Vec<Vec3>,
    v: Vec<Vec3>,
    force: Vec<Vec3>,
    mass: Vec<f64>,
    elements: Vec<u32>,
    gauss: Vec<GaussState>,
    /// Per patch: its global index and the patch, its element and nodes
    /// global, without the shape-function tables (the outputs do not read
    /// them); then its particles' `u`, `v`, `force` and mass in its order.
    patches: Vec<(u32, Patch)>,
    particles: Vec<(Vec3, Vec3, Vec3, f64)>,
}

impl Simulation {
    /// Gathers every domain's part into `whole` on domain 0 (`None` on the
    /// others): nodes from their owners, elements from theirs, and the
    /// scalars (time, steps, step sizes, energies) from domain 0, which has
    /// the same as every domain. After it, `whole` is the state a one-domain
    /// run has at this step, bit for bit. Every domain must call it together.
    /// Without a domain link it copies nothing and is an error.
    pub fn gather(&mut self, whole: Option<&mut Simulation>) -> Result<(), SolverError> {
        let Some(link) = &mut self.link else {
            return Err(SolverError::Distributed {
                reason: "gather: this simulation is not one domain of many".into(),
            });
        };
        let plan = &link.plan;
        let st = &self.state;
        let mut piece = Piece::default();
        for (i, &n) in plan.nodes.iter().enumerate().filter(|&(i, _)| plan.owned[i]) {
            piece.nodes.push(n);
            piece.u.push(st.u[i]);
            piece.v.push(st.v[i]);
            piece.force.push(st.force[i]);
            piece.mass.push(st.mass[i]);
        }
        piece.elements.clone_from(&plan.elements);
        piece.gauss.clone_from(&st.gauss);
        let (nn_all, np) = (link.global_nodes, self.model.particles_per_axis.pow(3));
        for p in &st.patches {
            let element = plan.elements[p.element as usize];
            let index = link.global_patch[element as usize];
            for &n in &p.nodes[8..] {
                let n = n as usize;
                piece.particles.push((st.u[n], st.v[n], st.force[n], st.mass[n]));
            }
            let mut p = p.clone();
            p.element = element;
            let first = nn_all + index as usize * np;
            for (k, n) in p.nodes.iter_mut().enumerate() {
                *n = if k < 8 { plan.nodes[*n as usize] } else { (first + k - 8) as u32 };
            }
            p.basis.psi = Default::default();
            p.basis.grad = Default::default();
            piece.patches.push((index, p));
        }
        let bytes = postcard::to_allocvec(&piece).map_err(|e| bad(e.to_string()))?;
        let pieces = link.comm().gather(bytes);
        let Some(whole) = whole else { return Ok(()) };
        let total = link.patch_elements.len();
        let np = whole.model.particles_per_axis.pow(3);
        let nn = whole.model.mesh.nodes.len();
        let w = &mut whole.state;
        let structure_changed = w.patches.len() != total;
        let nodes = nn + total * np;
        w.u.resize(nodes, [0.0; 3]);
        w.v.resize(nodes, [0.0; 3]);
        w.force.resize(nodes, [0.0; 3]);
        w.mass.resize(nodes, 0.0);
        let mut patches: Vec<Option<Patch>> = vec![None; total];
        for bytes in pieces {
            let p: Piece = postcard::from_bytes(&bytes).map_err(|e| bad(e.to_string()))?;
            for (k, &n) in p.nodes.iter().enumerate() {
                let n = n as usize;
                if n >= nn {
                    return Err(bad(format!("node {n} of {nn}")));
                }
                (w.u[n], w.v[n], w.force[n], w.mass[n]) = (p.u[k], p.v[k], p.force[k], p.mass[k]);
            }
            for (g, &e) in p.gauss.into_iter().zip(&p.elements) {
                *w.gauss.get_mut(e as usize).ok_or_else(|| bad(format!("element {e}")))? = g;
            }
            let mut particles = p.particles.into_iter();
            for (index, patch) in p.patches {
                let slot = patches.get_mut(index as usize).ok_or_else(|| bad(format!("patch {index} of {total}")))?;
                for &n in &patch.nodes[8..] {
                    let (u, v, f, m) = particles.next().ok_or_else(|| bad("a particle short".into()))?;
                    let n = n as usize;
                    if n >= nodes {
                        return Err(bad(format!("particle node {n} of {nodes}")));
                    }
                    (w.u[n], w.v[n], w.force[n], w.mass[n]) = (u, v, f, m);
                }
                *slot = Some(patch);
            }
        }
        w.patches = patches
            .into_iter()
            .enumerate()
            .map(|(i, p)| p.ok_or_else(|| bad(format!("no domain sent patch {i}"))))
            .collect::<Result<_, _>>()?;
        w.patch_of.fill(crate::simulation::NO_PATCH);
        for (i, p) in w.patches.iter().enumerate() {
            w.patch_of[p.element as usize] = i as u32;
        }
        w.inv_mass = w.mass.iter().map(|&m| if m > 0.0 { 1.0 / m } else { 0.0 }).collect();
        if structure_changed {
            whole.rebuild_assembly();
        }
        let (w, st) = (&mut whole.state, &self.state);
        w.time = st.time;
        w.step = st.step;
        w.dt = st.dt;
        w.dt_prev = st.dt_prev;
        w.dt_fine = st.dt_fine;
        w.substep_log2 = st.substep_log2;
        w.substeps = st.substeps;
        w.energy = st.energy;
        w.stress_work = st.stress_work;
        w.stab_energy = st.stab_energy;
        w.last_work = st.last_work;
        w.interface_lag = st.interface_lag;
        w.enrichment = st.enrichment.clone();
        w.cracks.clone_from(&st.cracks);
        w.crack_of.clone_from(&link.crack_of);
        w.structure_version = st.structure_version;
        Ok(())
    }
}

fn bad(what: String) -> SolverError {
    SolverError::Distributed { reason: format!("gathering the domains: a piece does not fit the model ({what})") }
}

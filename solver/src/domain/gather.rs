//! Gathering the domains' states into the whole model on domain 0, for the
//! outputs a one-domain run writes (history rows, summary, VTK, recordings),
//! and into every domain for a re-balance ([`super::rebalance`]).

use crate::element::kernel::GaussState;
use crate::math::Vec3;
use crate::simulation::{NO_PATCH, Simulation, SolverError};
use crate::spg::patch::Patch;

/// What one domain sends: its owned nodes' kinematics, forces, masses and
/// levels, its elements' Gauss-point states and its patches (particles
/// included), by global index.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Piece {
    nodes: Vec<u32>,
    u: Vec<Vec3>,
    v: Vec<Vec3>,
    force: Vec<Vec3>,
    mass: Vec<f64>,
    /// Whether each took the last step's substeps (`State::fine`).
    fine: Vec<bool>,
    elements: Vec<u32>,
    gauss: Vec<GaussState>,
    /// Per patch: its global index and the patch, its element and nodes
    /// global (shape-function tables only where asked for and the patch is
    /// cut: an uncut one's are its shape's basis); then its particles' `u`,
    /// `v`, `force`, mass and level, in its order.
    patches: Vec<(u32, Patch)>,
    particles: Vec<(Vec3, Vec3, Vec3, f64, bool)>,
}

/// The parts of the whole state that the domains hold between them, merged
/// in global numbering (mesh nodes, then each patch's particles in patch order).
pub(crate) struct Merged {
    pub u: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub force: Vec<Vec3>,
    pub mass: Vec<f64>,
    pub fine: Vec<bool>,
    pub gauss: Vec<GaussState>,
    /// Every patch, in patch order.
    pub patches: Vec<Patch>,
}

impl Simulation {
    /// This domain's piece of the whole state; with `tables`, the cut
    /// patches keep their shape-function tables.
    pub(crate) fn piece(&self, tables: bool) -> Piece {
        let link = self.link.as_ref().expect("a domain");
        let plan = &link.plan;
        let st = &self.state;
        let mut piece = Piece::default();
        for (i, &n) in plan.nodes.iter().enumerate().filter(|&(i, _)| plan.owned[i]) {
            piece.nodes.push(n);
            piece.u.push(st.u[i]);
            piece.v.push(st.v[i]);
            piece.force.push(st.force[i]);
            piece.mass.push(st.mass[i]);
            piece.fine.push(st.fine[i]);
        }
        piece.elements.clone_from(&plan.elements);
        piece.gauss.clone_from(&st.gauss);
        let (nn_all, np) = (link.global_nodes, self.model.particles_per_axis.pow(3));
        for p in &st.patches {
            let element = plan.elements[p.element as usize];
            let index = link.global_patch[element as usize];
            for &n in &p.nodes[8..] {
                let n = n as usize;
                piece.particles.push((st.u[n], st.v[n], st.force[n], st.mass[n], st.fine[n]));
            }
            let mut p = p.clone();
            p.element = element;
            let first = nn_all + index as usize * np;
            for (k, n) in p.nodes.iter_mut().enumerate() {
                *n = if k < 8 { plan.nodes[*n as usize] } else { (first + k - 8) as u32 };
            }
            if !tables || p.cracks.is_empty() {
                p.basis.stencils = Default::default();
            }
            piece.patches.push((index, p));
        }
        piece
    }

    /// Gathers every domain's part into `whole` on domain 0 (`None` on the
    /// others): nodes from their owners, elements and patches from theirs,
    /// and the scalars (time, steps, step sizes, energies, cracks) from domain
    /// 0, which has the same as every domain. After it, `whole` is the state
    /// a one-domain run has at this step, bit for bit (its patches without
    /// their shape-function tables, which the outputs do not read). Every
    /// domain must call it together. Without a domain link it copies nothing
    /// and is an error.
    pub fn gather(&mut self, whole: Option<&mut Simulation>) -> Result<(), SolverError> {
        if self.link.is_none() {
            return Err(SolverError::Distributed {
                reason: "gather: this simulation is not one domain of many".into(),
            });
        }
        let bytes = postcard::to_allocvec(&self.piece(false)).map_err(|e| bad(e.to_string()))?;
        let link = self.link.as_mut().expect("a domain");
        let pieces = link.comm().gather(bytes);
        let Some(whole) = whole else { return Ok(()) };
        let total = link.patch_elements.len();
        let np = whole.model.particles_per_axis.pow(3);
        let (nn, ne) = (whole.model.mesh.nodes.len(), whole.model.mesh.elements.len());
        let merged = merge(&pieces, nn, ne, total, np)?;
        let w = &mut whole.state;
        let structure_changed = w.patches.len() != total;
        (w.u, w.v, w.force, w.mass, w.fine, w.gauss, w.patches) =
            (merged.u, merged.v, merged.force, merged.mass, merged.fine, merged.gauss, merged.patches);
        w.patch_of.fill(NO_PATCH);
        for (i, p) in w.patches.iter().enumerate() {
            w.patch_of[p.element as usize] = i as u32;
        }
        w.inv_mass = w.mass.iter().map(|&m| crate::math::inverse_mass(m)).collect();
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
        w.crack_of.clone_from(&self.link.as_ref().expect("a domain").crack_of);
        w.structure_version = st.structure_version;
        Ok(())
    }
}

/// Merges every domain's piece (encoded) into the arrays of `nn` mesh nodes,
/// `ne` elements and `total` patches of `np` particles each.
pub(crate) fn merge(pieces: &[Vec<u8>], nn: usize, ne: usize, total: usize, np: usize) -> Result<Merged, SolverError> {
    let nodes = nn + total * np;
    let mut m = Merged {
        u: vec![[0.0; 3]; nodes],
        v: vec![[0.0; 3]; nodes],
        force: vec![[0.0; 3]; nodes],
        mass: vec![0.0; nodes],
        fine: vec![false; nodes],
        gauss: vec![GaussState::default(); ne],
        patches: Vec::with_capacity(total),
    };
    let mut patches: Vec<Option<Patch>> = vec![None; total];
    for bytes in pieces {
        let p: Piece = postcard::from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
        for (k, &n) in p.nodes.iter().enumerate() {
            let n = n as usize;
            if n >= nn {
                return Err(bad(format!("node {n} of {nn}")));
            }
            (m.u[n], m.v[n], m.force[n], m.mass[n], m.fine[n]) = (p.u[k], p.v[k], p.force[k], p.mass[k], p.fine[k]);
        }
        for (g, &e) in p.gauss.into_iter().zip(&p.elements) {
            *m.gauss.get_mut(e as usize).ok_or_else(|| bad(format!("element {e}")))? = g;
        }
        let mut particles = p.particles.into_iter();
        for (index, patch) in p.patches {
            let slot = patches.get_mut(index as usize).ok_or_else(|| bad(format!("patch {index} of {total}")))?;
            for &n in &patch.nodes[8..] {
                let (u, v, f, mass, fine) = particles.next().ok_or_else(|| bad("a particle short".into()))?;
                let n = n as usize;
                if n >= nodes {
                    return Err(bad(format!("particle node {n} of {nodes}")));
                }
                (m.u[n], m.v[n], m.force[n], m.mass[n], m.fine[n]) = (u, v, f, mass, fine);
            }
            *slot = Some(patch);
        }
    }
    for (i, p) in patches.into_iter().enumerate() {
        m.patches.push(p.ok_or_else(|| bad(format!("no domain sent patch {i}")))?);
    }
    Ok(m)
}

fn bad(what: String) -> SolverError {
    SolverError::Distributed { reason: format!("gathering the domains: a piece does not fit the model ({what})") }
}

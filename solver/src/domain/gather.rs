//! Gathering the domains' states into the whole model on domain 0, for the
//! outputs a one-domain run writes (history rows, summary, VTK, recordings).

use crate::element::kernel::GaussState;
use crate::math::Vec3;
use crate::simulation::{Simulation, SolverError};

/// What one domain sends: its owned nodes' kinematics and forces and its
/// elements' Gauss-point states, by global index.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Piece {
    nodes: Vec<u32>,
    u: Vec<Vec3>,
    v: Vec<Vec3>,
    force: Vec<Vec3>,
    elements: Vec<u32>,
    gauss: Vec<GaussState>,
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
        }
        piece.elements.clone_from(&plan.elements);
        piece.gauss.clone_from(&st.gauss);
        let bytes = postcard::to_allocvec(&piece).map_err(|e| bad(e.to_string()))?;
        let pieces = link.comm().gather(bytes);
        let Some(whole) = whole else { return Ok(()) };
        for bytes in pieces {
            let p: Piece = postcard::from_bytes(&bytes).map_err(|e| bad(e.to_string()))?;
            let w = &mut whole.state;
            for (k, &n) in p.nodes.iter().enumerate() {
                let n = n as usize;
                if n >= w.u.len() {
                    return Err(bad(format!("node {n} of {}", w.u.len())));
                }
                (w.u[n], w.v[n], w.force[n]) = (p.u[k], p.v[k], p.force[k]);
            }
            for (g, &e) in p.gauss.into_iter().zip(&p.elements) {
                *w.gauss.get_mut(e as usize).ok_or_else(|| bad(format!("element {e}")))? = g;
            }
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
        Ok(())
    }
}

fn bad(what: String) -> SolverError {
    SolverError::Distributed { reason: format!("gathering the domains: a piece does not fit the model ({what})") }
}

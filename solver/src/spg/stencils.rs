//! A patch's shape-function tables, group by group over the nodes the group's
//! particles see (METHOD.md 8.2, "Cut patches").
//!
//! A particle's stencil holds the nodes it sees past the patch's cracks: in an
//! uncut patch every node, in a cut one the nodes on its side (the shape
//! functions and smoothed gradients of a hidden node are exact zeros). The
//! tables keep, for each group of 8 particles (lanes), only the columns of the
//! nodes some lane of the group sees, so the kernel's stencil sums skip the
//! zeros: a cut patch whose particles are ordered by the nodes they see
//! (`Patch::build_shape_functions`) sums about half the terms and streams half
//! the table. The sums are the dense ones without their zero terms, so they
//! agree with a dense table's up to the sign of a zero.

use crate::element::kernel::Lanes;
#[cfg(test)]
use crate::math::Vec3;

/// The shape functions `Psi_k(X_N)` and smoothed gradients `grad Psi_k(X_N)` at
/// a patch's particles, by group of 8 particles (lanes; padding lanes 0), each
/// group over its own columns (local nodes).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Stencils {
    /// Group `g`'s columns are `start[g]..start[g + 1]` (one entry per group and
    /// one more).
    pub start: Vec<u32>,
    /// The local node of each column, ascending within a group.
    pub node: Vec<u8>,
    /// `psi[c][q]`: column `c`'s shape function at lane `q` of its group.
    pub psi: Vec<Lanes>,
    /// `grad[3 c + j][q]`: its smoothed gradient, direction `j` (1/m).
    pub grad: Vec<Lanes>,
}

/// One group's columns: their local nodes, shape functions and gradients (3
/// rows a column).
pub(crate) struct Group<'a> {
    /// Local node of each column.
    pub node: &'a [u8],
    /// Shape function of each column (lanes).
    pub psi: &'a [Lanes],
    /// Gradient rows, 3 a column (lanes, 1/m).
    pub grad: &'a [Lanes],
}

impl Stencils {
    /// The tables of `groups` groups over `nodes` local nodes from dense ones
    /// (`psi[g * nodes + k]`, `grad[(g * nodes + k) * 3 + j]`), keeping of each
    /// group the nodes some lane has a non-zero value or gradient for.
    pub fn from_dense(psi: &[Lanes], grad: &[Lanes], nodes: usize, groups: usize) -> Self {
        assert!(nodes <= 256, "{nodes} nodes: a column's node is a byte");
        let mut s = Stencils { start: vec![0], ..Stencils::default() };
        for g in 0..groups {
            for k in 0..nodes {
                let c = g * nodes + k;
                let rows = &grad[3 * c..3 * c + 3];
                let nonzero = |lanes: &Lanes| lanes.iter().any(|&v| v != 0.0);
                if nonzero(&psi[c]) || rows.iter().any(nonzero) {
                    s.node.push(k as u8);
                    s.psi.push(psi[c]);
                    s.grad.extend_from_slice(rows);
                }
            }
            s.start.push(s.node.len() as u32);
        }
        s
    }

    /// Group `g`'s columns.
    #[inline(always)]
    pub fn group(&self, g: usize) -> Group<'_> {
        let (a, b) = (self.start[g] as usize, self.start[g + 1] as usize);
        Group { node: &self.node[a..b], psi: &self.psi[a..b], grad: &self.grad[3 * a..3 * b] }
    }

    /// The column of local node `k` in particle `p`'s group, if the group has one.
    fn column(&self, p: usize, k: usize) -> Option<usize> {
        let g = p / 8;
        let (a, b) = (self.start[g] as usize, self.start[g + 1] as usize);
        self.node[a..b].binary_search(&u8::try_from(k).ok()?).ok().map(|i| a + i)
    }

    /// `Psi_k(X_p)`: local node `k`'s shape function at particle `p` (0 where
    /// the particle's group has no column for it).
    pub fn value(&self, p: usize, k: usize) -> f64 {
        self.column(p, k).map_or(0.0, |c| self.psi[c][p % 8])
    }
}

#[cfg(test)]
impl Stencils {
    /// `grad Psi_k(X_p)` (1/m), 0 where the group has no column for `k`.
    pub fn gradient(&self, p: usize, k: usize) -> Vec3 {
        self.column(p, k).map_or([0.0; 3], |c| std::array::from_fn(|j| self.grad[3 * c + j][p % 8]))
    }

    /// The columns over all groups (a dense table has groups times nodes).
    pub fn columns(&self) -> usize {
        self.node.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::NODE_XI;
    use crate::material::J2;
    use crate::scenario::EnrichmentParams;
    use crate::spg::kernel::{PatchScratch, patch_step};
    use crate::spg::patch::Patch;

    /// A box patch of 4^3 particles, 0.5 x 0.5 x 0.4 m, cut by the plane
    /// `x = 0.25` m (between the second and third layers of particles), its
    /// shape functions built with the particles in the order they were made.
    fn cut_box() -> Patch {
        let size = [0.5, 0.5, 0.4];
        let x: [Vec3; 8] = NODE_XI.map(|c| std::array::from_fn(|j| 0.5 * (c[j] + 1.0) * size[j]));
        let mut p = Patch::new(0, &[0, 1, 2, 3, 4, 5, 6, 7], &x, 0.1, 4, 8);
        let c = 0.25;
        p.cracks =
            vec![[[c, -0.1, -0.1], [c, 0.6, -0.1], [c, 0.6, 0.5]], [[c, -0.1, -0.1], [c, 0.6, 0.5], [c, -0.1, 0.5]]];
        p.build_shape_functions(&EnrichmentParams::default(), 7850.0).expect("builds");
        p
    }

    /// A smooth, not linear field of the reference positions.
    fn field(x: Vec3, scale: f64) -> Vec3 {
        [scale * (x[1] * x[2] + x[0]), scale * (x[0] - 0.3 * x[2] * x[2]), scale * x[0] * x[1]]
    }

    #[test]
    fn a_cut_patch_ordered_by_side_holds_half_the_columns_and_steps_the_same() {
        let mat = J2::yielding_steel();
        let mut mixed = cut_box();
        // A state of the particles' own, by position: a prestress, plastic
        // strain and a stabilization defect, which the ordering must carry.
        for p in 0..mixed.particle_count() {
            let (g, q, x) = (p / 8, p % 8, mixed.particle_x0(p));
            for c in 0..6 {
                mixed.state[g].stress[c][q] = 1e8 * (x[0] - 2.0 * x[1] + c as f64 * x[2]);
            }
            mixed.state[g].eps_p[q] = 1e-3 * (1.0 + x[0] + x[1] * x[2]);
            mixed.defect[g] = [[0.0; 8]; 3];
            for i in 0..3 {
                mixed.defect[g][i][q] = 1e-6 * (x[i] + x[(i + 1) % 3]);
            }
        }
        mixed.defect_valid = true;
        let mut sorted = mixed.clone();
        let order = sorted.order_by_visibility().expect("the mirror-orbit order mixes the sides");
        sorted.build_shape_functions(&EnrichmentParams::default(), 7850.0).expect("builds");
        assert!(sorted.order_by_visibility().is_none(), "a second call keeps the order");
        // The particles moved with their lattice coordinates.
        for (p, &o) in order.iter().enumerate() {
            assert_eq!(sorted.particle_x0(p), mixed.particle_x0(o));
            assert_eq!(sorted.xi[p], mixed.xi[o]);
            assert_eq!(sorted.particle_stress(p), mixed.particle_stress(o));
            assert_eq!(sorted.particle_plastic_strain(p), mixed.particle_plastic_strain(o));
            let defect = |x: &Patch, p: usize| [0, 1, 2].map(|i| x.defect[p / 8][i][p % 8]);
            assert_eq!(defect(&sorted, p), defect(&mixed, o));
        }
        // 32 particles a side: each group of 8 on one side, over its 32
        // particles and 4 corners; the mixed groups see both sides.
        let side = |x: Vec3| x[0] < 0.25;
        for g in 0..8 {
            let s = side(sorted.particle_x0(8 * g));
            assert!((0..8).all(|q| side(sorted.particle_x0(8 * g + q)) == s), "group {g} straddles the crack");
            let cols = sorted.basis.stencils.group(g).node;
            assert_eq!(cols.len(), 36, "group {g}");
            assert!(cols.iter().all(|&k| side(sorted.x0[k as usize]) == s), "group {g} sees across the crack");
        }
        assert_eq!(sorted.basis.stencils.columns(), 8 * 36);
        assert_eq!(mixed.basis.stencils.columns(), 8 * 72);
        // The same field by position gives each node the same force, the
        // same work and stored energy, and each particle the same state.
        let nn = mixed.nodes.len();
        let at = |p: &Patch, k: usize| p.x0[k];
        let twin: Vec<usize> =
            (0..nn).map(|k| (0..nn).find(|&j| at(&mixed, j) == at(&sorted, k)).expect("a twin")).collect();
        let mut scratch = PatchScratch::default();
        for step in 1..=3 {
            let (mut fm, mut fs) = (vec![[0.0; 3]; nn], vec![[0.0; 3]; nn]);
            let um: Vec<Vec3> = mixed.x0.iter().map(|&x| field(x, 2e-3 * step as f64)).collect();
            let vm: Vec<Vec3> = mixed.x0.iter().map(|&x| field(x, 2000.0)).collect();
            let us: Vec<Vec3> = sorted.x0.iter().map(|&x| field(x, 2e-3 * step as f64)).collect();
            let vs: Vec<Vec3> = sorted.x0.iter().map(|&x| field(x, 2000.0)).collect();
            let a = patch_step(&mut mixed, &um, &vm, &mat, 1e-6, true, &mut scratch, &mut fm);
            let b = patch_step(&mut sorted, &us, &vs, &mat, 1e-6, true, &mut scratch, &mut fs);
            let fmax = fm.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(fmax > 0.0);
            for k in 0..nn {
                for i in 0..3 {
                    let (x, y) = (fs[k][i], fm[twin[k]][i]);
                    assert!((x - y).abs() <= 1e-11 * fmax, "step {step} node {k}: {:?} vs {:?}", fs[k], fm[twin[k]]);
                }
            }
            assert!((a.work - b.work).abs() <= 1e-11 * a.work.abs(), "work {} vs {}", a.work, b.work);
            assert!((a.stab_energy - b.stab_energy).abs() <= 1e-11 * a.stab_energy.abs());
            for (p, &o) in order.iter().enumerate() {
                let (x, y) = (sorted.particle_plastic_strain(p), mixed.particle_plastic_strain(o));
                assert!((x - y).abs() <= 1e-11 * x.abs().max(1e-3), "step {step} particle {p}: {x} vs {y}");
            }
        }
        assert!(sorted.mean_plastic_strain() > 0.0, "the test should reach plastic flow");
    }

    #[test]
    fn a_group_keeps_the_nodes_one_of_its_lanes_sees_and_reads_back_the_dense_values() {
        // 2 groups over 5 nodes; group 0 sees nodes 0, 2 (by its value only)
        // and 4 (by one lane's gradient only), group 1 every node but 3.
        let (nodes, groups) = (5, 2);
        let mut psi = vec![[0.0; 8]; groups * nodes];
        let mut grad = vec![[0.0; 8]; groups * nodes * 3];
        psi[0] = [0.5; 8];
        psi[2][7] = -0.25;
        grad[4 * 3 + 2][3] = 7.0;
        for k in [0, 1, 2, 4] {
            psi[nodes + k] = std::array::from_fn(|q| (k * 8 + q) as f64 + 1.0);
            grad[(nodes + k) * 3 + 1] = std::array::from_fn(|q| -((k + q) as f64) - 1.0);
        }
        let s = Stencils::from_dense(&psi, &grad, nodes, groups);
        assert_eq!(s.start.len(), 3);
        assert_eq!(s.group(0).node, &[0, 2, 4]);
        assert_eq!(s.group(1).node, &[0, 1, 2, 4]);
        assert_eq!(s.columns(), 7);
        for p in 0..16 {
            let (g, q) = (p / 8, p % 8);
            for k in 0..nodes {
                assert_eq!(s.value(p, k), psi[g * nodes + k][q], "particle {p} node {k}");
                let want: Vec3 = std::array::from_fn(|j| grad[(g * nodes + k) * 3 + j][q]);
                assert_eq!(s.gradient(p, k), want, "particle {p} node {k}");
            }
        }
        let g1 = s.group(1);
        assert_eq!(g1.psi.len(), 4);
        assert_eq!(g1.grad.len(), 12);
        assert_eq!(g1.grad[3 * 3 + 1], grad[(nodes + 4) * 3 + 1]);
    }
}

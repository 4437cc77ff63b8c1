//! The mirror symmetry of an uncut box patch, which turns its dense stencil
//! sums into products (METHOD.md section 8.2, "The kernel's symmetric path").
//!
//! An axis-aligned box element with an even number `n` of particles per axis
//! is its own mirror image in its three mid-planes. The 8 mirrorings `t`
//! (bit `b` of `t` flips axis `b`) split the particles into `(n/2)^3` orbits
//! of 8 and the patch's nodes into those plus the orbit of the 8 corners.
//! The shape functions are symmetric: with `g^{o,m}_u` the gradient of node
//! `u` of node orbit `m` at the first particle of orbit `o`,
//! `grad Psi_{(m,s)}(X_{(o,t)}) = S_t g^{o,m}_{s xor t}` (`S_t` the mirroring's
//! diagonal sign matrix), and `Psi_{(m,s)}(X_{(o,t)}) = p^{o,m}_{s xor t}`. So
//! every stencil sum of the kernel, `sum_s a_s g_{s xor t}` over an orbit, is
//! an XOR convolution, which the 8-point Walsh-Hadamard transform turns into
//! 8 products: with the 8 members of an orbit as the 8 lanes, a pair of
//! orbits costs 8 lane products where the dense table costs 64 multiply-adds.
//! For n = 4 the three stencil passes (gradients, defect, forces) take about
//! 7x fewer operations. The sums are the same up to round-off, not bit for bit;
//! a patch takes one path or the other for as long as its shape functions
//! stand, and a cut patch (no longer symmetric) takes the dense one.

use crate::element::NODE_XI;
use crate::element::kernel::Lanes;
use crate::math::Vec3;

/// Largest deviation from symmetry the tables may show, relative to their
/// largest entry (gradients) or to 1 (shape functions): the GMF solves are
/// symmetric to round-off (measured on the benchmarks' elements: at most
/// 2.7e-13 in the gradients, 4.6e-14 in the values, the bars with k = 6); a
/// table further off is not treated as symmetric.
const TOLERANCE: f64 = 1e-9;

/// The symmetric form of an uncut box patch's tables.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct Symmetry {
    /// Particle orbits: orbit `o` is the patch's group `o` of 8 particles,
    /// member `t` its lane `t`.
    orbits: usize,
    /// Local node index of member `s` of node orbit `m` (`m = 0` the corners,
    /// `m = 1 + o` the particles of orbit `o`): `node[m][s]`.
    node: Vec<[u8; 8]>,
    /// `S_t` on global direction `j` (+1 or -1), lanes `t`.
    sign: [Lanes; 3],
    /// Transformed gradients `ghat[(o * M + m) * 3 + j][c]` (1/m), with the
    /// inverse transform's 1/8 folded in (`M` node orbits).
    ghat: Vec<Lanes>,
    /// Transformed shape functions `phat[o * M + m][c]`, with the 1/8 folded in.
    phat: Vec<Lanes>,
}

/// `a^_c = sum_s (-1)^popcount(c & s) a_s`, the 8-point Walsh-Hadamard transform
/// (its own inverse up to a factor 8).
#[inline(always)]
fn wht(a: &Lanes) -> Lanes {
    let b = [a[0] + a[1], a[0] - a[1], a[2] + a[3], a[2] - a[3], a[4] + a[5], a[4] - a[5], a[6] + a[7], a[6] - a[7]];
    let c = [b[0] + b[2], b[1] + b[3], b[0] - b[2], b[1] - b[3], b[4] + b[6], b[5] + b[7], b[4] - b[6], b[5] - b[7]];
    [c[0] + c[4], c[1] + c[5], c[2] + c[6], c[3] + c[7], c[0] - c[4], c[1] - c[5], c[2] - c[6], c[3] - c[7]]
}

impl Symmetry {
    /// The symmetric form of a patch with `n` particles per axis, reference
    /// node positions `x0` (8 corners, then the particles) and dense tables
    /// `psi`, `grad` (the [`super::patch::Basis`] layout), or `None` when the
    /// patch is not a mirror-symmetric box (odd `n`, a skewed or rotated
    /// element, tables off symmetry by more than [`TOLERANCE`]).
    pub fn find(n: usize, x0: &[Vec3], psi: &[Lanes], grad: &[Lanes]) -> Option<Symmetry> {
        if !n.is_multiple_of(2) || n == 0 {
            return None;
        }
        let nn = x0.len();
        let h = n / 2;
        // The particles are in mirror-orbit order (`super::patch::lattice_order`):
        // member t of orbit o is particle 8 o + t.
        let orbits = h * h * h;
        let corner = |t: usize| {
            let xi: [f64; 3] = std::array::from_fn(|b| if t >> b & 1 == 1 { 1.0 } else { -1.0 });
            NODE_XI.iter().position(|c| *c == xi).expect("a corner") as u8
        };
        let mut node = vec![std::array::from_fn(corner)];
        node.extend((0..orbits).map(|o| std::array::from_fn(|t| (8 + 8 * o + t) as u8)));
        // The mirror in the element's axis b must be the mirror in one global
        // axis: the element's edges along b parallel to it.
        let size = (0..3).map(|j| (x0[node[0][7] as usize][j] - x0[node[0][0] as usize][j]).abs()).fold(0.0, f64::max);
        let mut axis_of = [0; 3];
        for (b, axis) in axis_of.iter_mut().enumerate() {
            let e = std::array::from_fn::<f64, 3, _>(|j| x0[node[0][1 << b] as usize][j] - x0[node[0][0] as usize][j]);
            let big: Vec<usize> = (0..3).filter(|&j| e[j].abs() > 1e-12 * size).collect();
            if big.len() != 1 {
                return None;
            }
            *axis = big[0];
        }
        if (0..3).any(|j| !axis_of.contains(&j)) {
            return None;
        }
        let sign: [Lanes; 3] = std::array::from_fn(|j| {
            let b = axis_of.iter().position(|&a| a == j).expect("a permutation");
            std::array::from_fn(|t| if t >> b & 1 == 1 { -1.0 } else { 1.0 })
        });
        let centre = std::array::from_fn::<f64, 3, _>(|j| x0[..8].iter().map(|x| x[j]).sum::<f64>() / 8.0);
        for orbit in &node {
            for t in 0..8 {
                let (a, b) = (x0[orbit[0] as usize], x0[orbit[t] as usize]);
                if (0..3).any(|j| (centre[j] + sign[j][t] * (a[j] - centre[j]) - b[j]).abs() > 1e-12 * size) {
                    return None;
                }
            }
        }
        // Entry `row` of the table with `rows` rows per node at lane t of group o.
        let at = |table: &[Lanes], rows: usize, row: usize, o: usize, t: usize| table[o * nn * rows + row][t];
        let g_max = grad.iter().flatten().fold(0.0f64, |m, g| m.max(g.abs()));
        let m_count = node.len();
        let mut ghat = Vec::with_capacity(orbits * m_count * 3);
        let mut phat = Vec::with_capacity(orbits * m_count);
        for o in 0..orbits {
            for no in &node {
                // The symmetrised g_u and p_u: the mean of the 8 entries the
                // symmetry says are equal.
                let mut g = [[0.0; 8]; 3];
                let mut p = [0.0; 8];
                for u in 0..8 {
                    for t in 0..8 {
                        let k = no[u ^ t] as usize;
                        for j in 0..3 {
                            g[j][u] += sign[j][t] * at(grad, 3, k * 3 + j, o, t) / 8.0;
                        }
                        p[u] += at(psi, 1, k, o, t) / 8.0;
                    }
                }
                for s in 0..8 {
                    for t in 0..8 {
                        let k = no[s] as usize;
                        let off_g = (0..3).any(|j| {
                            (at(grad, 3, k * 3 + j, o, t) - sign[j][t] * g[j][s ^ t]).abs() > TOLERANCE * g_max
                        });
                        if off_g || (at(psi, 1, k, o, t) - p[s ^ t]).abs() > TOLERANCE {
                            return None;
                        }
                    }
                }
                for gj in &g {
                    ghat.push(wht(gj).map(|v| v / 8.0));
                }
                phat.push(wht(&p).map(|v| v / 8.0));
            }
        }
        Some(Symmetry { orbits, node, sign, ghat, phat })
    }

    /// For a nodal field `x` (the patch's nodes), `sum_J x_J (x) grad Psi_J`
    /// (`grads[g][i][j]`, component `i` of `x`, direction `j`) and
    /// `sum_J Psi_J x_J` (`sums[g][i]`) at every particle, in groups of 8 lanes
    /// (particle `p` is lane `p % 8` of group `p / 8`).
    #[inline(always)]
    pub fn stencil_sums(&self, x: &[Vec3], grads: &mut [[[Lanes; 3]; 3]], sums: &mut [[Lanes; 3]]) {
        let m_count = self.node.len();
        let mut xh = [[[0.0; 8]; 3]; MAX_NODE_ORBITS];
        for (xm, orbit) in xh.iter_mut().zip(&self.node) {
            let xs: [Vec3; 8] = orbit.map(|k| x[k as usize]);
            for (i, xi) in xm.iter_mut().enumerate() {
                *xi = wht(&std::array::from_fn(|s| xs[s][i]));
            }
        }
        for (o, (grads, sums)) in grads.iter_mut().zip(sums.iter_mut()).enumerate().take(self.orbits) {
            let rows = &self.ghat[o * m_count * 3..(o + 1) * m_count * 3];
            let phat = &self.phat[o * m_count..(o + 1) * m_count];
            // One component of `x` at a time: its 4 transformed sums (8 AVX2
            // registers' worth) can stay in registers over the node orbits.
            for i in 0..3 {
                let mut sg = [[0.0; 8]; 3];
                let mut sp = [0.0; 8];
                for ((xm, gh), ph) in xh[..m_count].iter().zip(rows.chunks_exact(3)).zip(phat) {
                    let xi = &xm[i];
                    for j in 0..3 {
                        for c in 0..8 {
                            sg[j][c] = crate::math::madd(xi[c], gh[j][c], sg[j][c]);
                        }
                    }
                    for c in 0..8 {
                        sp[c] = crate::math::madd(xi[c], ph[c], sp[c]);
                    }
                }
                for j in 0..3 {
                    let v = wht(&sg[j]);
                    grads[i][j] = std::array::from_fn(|t| self.sign[j][t] * v[t]);
                }
                sums[i] = wht(&sp);
            }
        }
    }

    /// Adds to `f` (the patch's nodes) the forces `sum_N (P_N grad Psi_J(X_N) -
    /// Psi_J(X_N) t_N)` of the weighted nominal stresses `pw[g]` and the
    /// stabilization tractions `t[g]` (groups of 8 lanes, as in
    /// [`Self::stencil_sums`]).
    #[inline(always)]
    pub fn add_forces(&self, pw: &[[[Lanes; 3]; 3]], t: &[[Lanes; 3]], f: &mut [Vec3]) {
        let m_count = self.node.len();
        let mut fh = [[[0.0; 8]; 3]; MAX_NODE_ORBITS];
        for (o, (pw, t)) in pw.iter().zip(t).enumerate().take(self.orbits) {
            let mut qh = [[[0.0; 8]; 3]; 3];
            let mut th = [[0.0; 8]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    qh[i][j] = wht(&std::array::from_fn(|s| self.sign[j][s] * pw[i][j][s]));
                }
                th[i] = wht(&t[i]);
            }
            for (m, fm) in fh[..m_count].iter_mut().enumerate() {
                let gh = &self.ghat[(o * m_count + m) * 3..(o * m_count + m) * 3 + 3];
                let ph = &self.phat[o * m_count + m];
                for i in 0..3 {
                    for c in 0..8 {
                        let mut a = fm[i][c];
                        for j in 0..3 {
                            a = crate::math::madd(qh[i][j][c], gh[j][c], a);
                        }
                        fm[i][c] = crate::math::madd(-th[i][c], ph[c], a);
                    }
                }
            }
        }
        for (fm, orbit) in fh[..m_count].iter().zip(&self.node) {
            for i in 0..3 {
                let v = wht(&fm[i]);
                for (s, &k) in orbit.iter().enumerate() {
                    f[k as usize][i] += v[s];
                }
            }
        }
    }
}

/// Most node orbits: the corners and `(MAX_PER_AXIS / 2)^3` particle orbits.
const MAX_NODE_ORBITS: usize = 1 + (super::patch::MAX_PER_AXIS / 2).pow(3);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::J2;
    use crate::scenario::EnrichmentParams;
    use crate::spg::kernel::{PatchScratch, patch_step};
    use crate::spg::patch::Patch;

    /// A patch of `n^3` particles over the element with corners `x` (NODE_XI
    /// order), shape functions built; nodes 0-7 the corners, 8.. the particles.
    fn built(x: &[Vec3; 8], volume: f64, n: usize) -> Patch {
        let mut p = Patch::new(0, &[0, 1, 2, 3, 4, 5, 6, 7], x, volume, n, 8);
        p.build_shape_functions(&EnrichmentParams::default(), 7850.0).expect("builds");
        p
    }

    /// A box `size` with its first corner at `origin`.
    fn boxed(origin: Vec3, size: Vec3) -> [Vec3; 8] {
        NODE_XI.map(|c| std::array::from_fn(|j| origin[j] + 0.5 * (c[j] + 1.0) * size[j]))
    }

    /// A smooth but not linear nodal field, so every part of the stencil counts.
    fn field(x0: &[Vec3], scale: f64) -> Vec<Vec3> {
        x0.iter()
            .enumerate()
            .map(|(k, x)| {
                let w = (k % 5) as f64 * 0.1;
                [scale * (x[1] * x[2] + w), scale * (x[0] - 0.3 * x[2] * x[2]), scale * (x[0] * x[1] - w)]
            })
            .collect()
    }

    fn close(a: f64, b: f64, scale: f64) -> bool {
        (a - b).abs() <= 1e-12 * scale
    }

    #[test]
    fn the_symmetric_sums_are_the_dense_tables_sums() {
        for n in [2, 4] {
            let p = built(&boxed([0.3, -1.0, 2.0], [1.0, 0.8, 1.3]), 1.04, n);
            let sym = p.basis.symmetry.as_deref().expect("a box is symmetric");
            let (nn, groups) = (p.nodes.len(), p.state.len());
            let x = field(&p.x0, 1.0);
            let mut grads = vec![[[[0.0; 8]; 3]; 3]; groups];
            let mut sums = vec![[[0.0; 8]; 3]; groups];
            sym.stencil_sums(&x, &mut grads, &mut sums);
            let (stencils, np) = (&p.basis.stencils, p.particle_count());
            assert_eq!(stencils.columns(), groups * nn, "an uncut patch's groups see every node");
            let (psi, grad) = (&stencils.psi, &stencils.grad);
            assert_eq!(np.div_ceil(8), groups);
            let gmax = grad.iter().flatten().fold(0.0f64, |m, g| m.max(g.abs()));
            for particle in 0..p.particle_count() {
                let (g, q) = (particle / 8, particle % 8);
                for i in 0..3 {
                    let s: f64 = (0..nn).map(|k| psi[g * nn + k][q] * x[k][i]).sum();
                    assert!(close(sums[g][i][q], s, 1.0), "n {n} particle {particle}: {} vs {s}", sums[g][i][q]);
                    for j in 0..3 {
                        let d: f64 = (0..nn).map(|k| grad[(g * nn + k) * 3 + j][q] * x[k][i]).sum();
                        assert!(close(grads[g][i][j][q], d, gmax), "n {n} particle {particle} {i}{j}");
                    }
                }
            }
            // Forces: f_k = sum_N (P_N grad_k - psi_k t_N) for made-up P and t.
            let pw: Vec<[[Lanes; 3]; 3]> = (0..groups)
                .map(|g| {
                    std::array::from_fn(|i| {
                        std::array::from_fn(|j| {
                            std::array::from_fn(|q| crate::math::sin((g * 8 + q) as f64 * 0.37 + (3 * i + j) as f64))
                        })
                    })
                })
                .collect();
            let t: Vec<[Lanes; 3]> = (0..groups)
                .map(|g| {
                    std::array::from_fn(|i| std::array::from_fn(|q| crate::math::cos((g * 8 + q + i) as f64 * 0.71)))
                })
                .collect();
            let mut f = vec![[0.0; 3]; nn];
            sym.add_forces(&pw, &t, &mut f);
            for k in 0..nn {
                for i in 0..3 {
                    let e: f64 = (0..p.particle_count())
                        .map(|particle| {
                            let (g, q) = (particle / 8, particle % 8);
                            (0..3).map(|j| pw[g][i][j][q] * grad[(g * nn + k) * 3 + j][q]).sum::<f64>()
                                - psi[g * nn + k][q] * t[g][i][q]
                        })
                        .sum();
                    assert!(close(f[k][i], e, 64.0 * gmax), "n {n} node {k} component {i}: {} vs {e}", f[k][i]);
                }
            }
        }
    }

    #[test]
    fn a_patch_steps_the_same_through_either_path() {
        let mat = J2::yielding_steel();
        let mut sym = built(&boxed([0.0, 0.0, 0.0], [0.5, 0.5, 0.4]), 0.1, 4);
        assert!(sym.basis.symmetry.is_some());
        let mut dense = sym.clone();
        dense.basis.symmetry = None;
        let mut scratch = PatchScratch::default();
        let nn = sym.nodes.len();
        // Three steps of a field large enough to yield: H and the defect summed
        // afresh in the first, advanced in the others.
        for step in 1..=3 {
            let u = field(&sym.x0, 2e-3 * step as f64);
            let v = field(&sym.x0, 2000.0);
            let (mut fs, mut fd) = (vec![[0.0; 3]; nn], vec![[0.0; 3]; nn]);
            let a = patch_step(&mut sym, &u, &v, &mat, 1e-6, true, &mut scratch, &mut fs);
            let b = patch_step(&mut dense, &u, &v, &mat, 1e-6, true, &mut scratch, &mut fd);
            let fmax = fd.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(fmax > 0.0);
            for k in 0..nn {
                for i in 0..3 {
                    assert!(close(fs[k][i], fd[k][i], 10.0 * fmax), "step {step} node {k}: {:?} vs {:?}", fs[k], fd[k]);
                }
            }
            assert!(
                close(a.work, b.work, 10.0 * b.work.abs())
                    && close(a.stab_energy, b.stab_energy, 10.0 * b.stab_energy.abs())
            );
            assert!(close(a.min_jacobian, b.min_jacobian, 1.0));
            let plastic = sym.mean_plastic_strain();
            assert!(plastic > 0.0, "the test should reach plastic flow");
            assert!(close(plastic, dense.mean_plastic_strain(), 10.0 * plastic));
        }
    }

    #[test]
    fn only_mirror_symmetric_boxes_take_the_symmetric_path() {
        let cube = boxed([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        // Odd particle counts have no orbits of 8.
        assert!(built(&cube, 1.0, 3).basis.symmetry.is_none());
        assert!(built(&cube, 1.0, 4).basis.symmetry.is_some());
        // A sheared element is not its own mirror image.
        let mut sheared = cube;
        for c in &mut sheared {
            c[0] += 0.2 * c[1];
        }
        assert!(built(&sheared, 1.0, 4).basis.symmetry.is_none());
        // A box turned about z mirrors in planes that are not the global ones.
        let (s, c) = (0.6f64, 0.8f64);
        let turned = cube.map(|x| [c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]]);
        assert!(built(&turned, 1.0, 4).basis.symmetry.is_none());
    }
}

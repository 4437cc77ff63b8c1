//! Domain decomposition of the elements by recursive coordinate bisection,
//! weighted by cost: the first piece of running one domain per MPI rank
//! (issue 20). The partition is a function of the element centroids, their
//! weights and the part count alone (ties go by element index), so every rank
//! computes the same one without talking to the others.
//!
//! What a domain costs per step is its elements' kernels; what it talks is its
//! halo, the nodes it shares with other domains (their forces are summed across
//! domains every step). [`Partition::domains`] counts both.

use crate::math::Vec3;
use crate::mesh::Mesh;

/// Why the elements cannot be split.
#[derive(Clone, Debug, PartialEq)]
pub enum PartitionError {
    /// Fewer elements than parts: some domain would be empty.
    TooFewElements {
        /// Elements in the mesh.
        elements: usize,
        /// Parts asked for.
        parts: usize,
    },
    /// No parts asked for.
    NoParts,
    /// A weight that is negative or not finite.
    BadWeight {
        /// The element (0-based).
        element: usize,
        /// Its weight.
        weight: f64,
    },
}

impl std::fmt::Display for PartitionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PartitionError::TooFewElements { elements, parts } => write!(
                f,
                "the mesh has {elements} elements, fewer than the {parts} domains asked for (one per MPI rank): use at most {elements} ranks"
            ),
            PartitionError::NoParts => write!(f, "at least one domain is needed"),
            PartitionError::BadWeight { element, weight } => {
                write!(f, "element {}: cost weight {weight} (must be finite and at least 0)", element + 1)
            }
        }
    }
}

impl std::error::Error for PartitionError {}

/// Which domain each element belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct Partition {
    /// The domain of each element, `0 .. parts`.
    pub part: Vec<u32>,
    /// The number of domains.
    pub parts: usize,
}

/// What one domain holds and shares.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Domain {
    /// Its elements.
    pub elements: usize,
    /// The sum of its elements' cost weights (hexahedron steps).
    pub weight: f64,
    /// Nodes its elements touch.
    pub nodes: usize,
    /// Of those, the nodes other domains' elements touch too (its halo): their
    /// forces are summed across domains every step.
    pub shared_nodes: usize,
    /// The domains it shares nodes with.
    pub neighbours: usize,
}

/// Splits elements with centroids `points` (m) and cost weights `weights` into
/// `parts` domains of nearly equal weight by recursive coordinate bisection:
/// each set is cut across its longest extent, at the element where the
/// running weight reaches the share of the parts on the low side (elements in
/// the order of their coordinate, then their index). Each domain gets at
/// least one element.
pub fn rcb(points: &[Vec3], weights: &[f64], parts: usize) -> Result<Partition, PartitionError> {
    assert_eq!(points.len(), weights.len(), "one weight per element");
    if parts == 0 {
        return Err(PartitionError::NoParts);
    }
    if points.len() < parts {
        return Err(PartitionError::TooFewElements { elements: points.len(), parts });
    }
    if let Some((element, &weight)) = weights.iter().enumerate().find(|(_, w)| !(w.is_finite() && **w >= 0.0)) {
        return Err(PartitionError::BadWeight { element, weight });
    }
    let mut part = vec![0u32; points.len()];
    let mut all: Vec<u32> = (0..points.len() as u32).collect();
    bisect(points, weights, &mut all, 0, parts, &mut part);
    Ok(Partition { part, parts })
}

/// Assigns `set` to the domains `first .. first + parts`.
fn bisect(points: &[Vec3], weights: &[f64], set: &mut [u32], first: usize, parts: usize, part: &mut [u32]) {
    if parts == 1 {
        for &e in set.iter() {
            part[e as usize] = first as u32;
        }
        return;
    }
    // The longest extent of the set (the lowest axis on a tie).
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &e in set.iter() {
        for k in 0..3 {
            lo[k] = lo[k].min(points[e as usize][k]);
            hi[k] = hi[k].max(points[e as usize][k]);
        }
    }
    let axis = (0..3).fold(0, |a, k| if hi[k] - lo[k] > hi[a] - lo[a] { k } else { a });
    set.sort_by(|&a, &b| points[a as usize][axis].total_cmp(&points[b as usize][axis]).then(a.cmp(&b)));
    let low_parts = parts / 2;
    let total: f64 = set.iter().map(|&e| weights[e as usize]).sum();
    let target = total * low_parts as f64 / parts as f64;
    // The cut: the first count whose running weight reaches the target, or the
    // one before it if that comes closer; each side keeps an element per part.
    let mut running = 0.0;
    let mut cut = set.len();
    for (i, &e) in set.iter().enumerate() {
        let next = running + weights[e as usize];
        if next >= target {
            cut = if target - running < next - target { i } else { i + 1 };
            break;
        }
        running = next;
    }
    let cut = cut.clamp(low_parts, set.len() - (parts - low_parts));
    let (low, high) = set.split_at_mut(cut);
    bisect(points, weights, low, first, low_parts, part);
    bisect(points, weights, high, first + low_parts, parts - low_parts, part);
}

/// The centroid of every element of `mesh` (m), the mean of its corners.
pub fn centroids(mesh: &Mesh) -> Vec<Vec3> {
    (0..mesh.elements.len())
        .map(|e| {
            let x = mesh.element_coords(e);
            std::array::from_fn(|k| x.iter().map(|c| c[k]).sum::<f64>() / 8.0)
        })
        .collect()
}

impl Partition {
    /// Each domain's elements, weight, nodes and halo on `mesh`, with cost
    /// weights `weights`.
    pub fn domains(&self, mesh: &Mesh, weights: &[f64]) -> Vec<Domain> {
        let mut out = vec![Domain::default(); self.parts];
        // Per node: the domains whose elements touch it, kept sorted.
        let mut touching: Vec<Vec<u32>> = vec![Vec::new(); mesh.nodes.len()];
        for (e, conn) in mesh.elements.iter().enumerate() {
            let d = self.part[e];
            out[d as usize].elements += 1;
            out[d as usize].weight += weights[e];
            for &n in conn {
                let t = &mut touching[n as usize];
                if let Err(at) = t.binary_search(&d) {
                    t.insert(at, d);
                }
            }
        }
        let mut neighbours = vec![vec![false; self.parts]; self.parts];
        for t in &touching {
            for &d in t {
                out[d as usize].nodes += 1;
                if t.len() > 1 {
                    out[d as usize].shared_nodes += 1;
                    for &o in t {
                        neighbours[d as usize][o as usize] |= o != d;
                    }
                }
            }
        }
        for (d, row) in neighbours.iter().enumerate() {
            out[d].neighbours = row.iter().filter(|&&b| b).count();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Centroids of an `n x n x n` lattice of unit cells.
    fn lattice(n: usize) -> Vec<Vec3> {
        let mut p = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    p.push([i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5]);
                }
            }
        }
        p
    }

    #[test]
    fn equal_weights_split_a_cube_into_equal_slabs_and_blocks() {
        let p = lattice(8);
        let w = vec![1.0; p.len()];
        for parts in [1, 2, 3, 4, 8] {
            let split = rcb(&p, &w, parts).expect("split");
            let mut count = vec![0usize; parts];
            for &d in &split.part {
                count[d as usize] += 1;
            }
            let (min, max) = (count.iter().min().copied().unwrap_or(0), count.iter().max().copied().unwrap_or(0));
            // 512 elements: a cut falls between two elements, so at most one
            // element per level of bisection off the mean.
            assert!(max - min <= 3, "{parts} parts: {count:?}");
        }
        // Two parts of the cube: the plane x = 4 (the lowest longest axis).
        let two = rcb(&p, &w, 2).expect("split");
        for (e, x) in p.iter().enumerate() {
            assert_eq!(two.part[e], u32::from(x[0] > 4.0), "element {e} at {x:?}");
        }
    }

    #[test]
    fn a_heavy_element_weighs_as_much_as_its_cost() {
        // A row of 10 cells, the first costing as much as the other nine
        // together (an SPG patch among hexahedra): two domains split it there.
        let p: Vec<Vec3> = (0..10).map(|i| [i as f64, 0.0, 0.0]).collect();
        let mut w = vec![1.0; 10];
        w[0] = 9.0;
        let split = rcb(&p, &w, 2).expect("split");
        assert_eq!(split.part, vec![0, 1, 1, 1, 1, 1, 1, 1, 1, 1]);
        let p3: Vec<Vec3> = (0..4).map(|i| [i as f64, 0.0, 0.0]).collect();
        // Every domain keeps an element even when one element outweighs the rest.
        let split = rcb(&p3, &[100.0, 1.0, 1.0, 1.0], 4).expect("split");
        assert_eq!(split.part, vec![0, 1, 2, 3]);
    }

    #[test]
    fn the_partition_does_not_depend_on_the_element_order() {
        // Reversing the element numbering gives the mirror assignment (the
        // centroids jittered, so no two share a coordinate and no tie is left
        // to the index).
        let mut seed = 12345u64;
        let p: Vec<Vec3> = lattice(5)
            .into_iter()
            .map(|x| {
                x.map(|c| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    c + 1e-3 * ((seed >> 11) as f64 / (1u64 << 53) as f64)
                })
            })
            .collect();
        let w: Vec<f64> = (0..p.len()).map(|e| 1.0 + (e % 7) as f64).collect();
        let a = rcb(&p, &w, 3).expect("split");
        let rp: Vec<Vec3> = p.iter().rev().copied().collect();
        let rw: Vec<f64> = w.iter().rev().copied().collect();
        let b = rcb(&rp, &rw, 3).expect("split");
        let n = p.len();
        for e in 0..n {
            assert_eq!(a.part[e], b.part[n - 1 - e], "element {e}");
        }
        assert_eq!(a, rcb(&p, &w, 3).expect("again"), "the same input gives the same partition");
    }

    #[test]
    fn fewer_elements_than_ranks_or_a_bad_weight_is_refused_by_name() {
        let p = lattice(1);
        let e = rcb(&p, &[1.0], 2).expect_err("too few");
        assert_eq!(e, PartitionError::TooFewElements { elements: 1, parts: 2 });
        assert!(e.to_string().contains("use at most 1 ranks"), "{e}");
        assert_eq!(rcb(&p, &[1.0], 0), Err(PartitionError::NoParts));
        let e = rcb(&p, &[f64::NAN], 1).expect_err("nan");
        assert!(e.to_string().starts_with("element 1: cost weight NaN"), "{e}");
    }
}

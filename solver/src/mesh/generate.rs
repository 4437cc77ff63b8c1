//! Structured hexahedral meshes: a block, the offset double-notched plate and the
//! lap-jointed bars of `shared/BENCHMARKS.md`, with every dimension a parameter.

use super::Mesh;
use serde::{Deserialize, Serialize};

/// A box of `cells[0] x cells[1] x cells[2]` equal hexahedra.
///
/// Node sets: `xmin`, `xmax`, `ymin`, `ymax`, `zmin`, `zmax` (the six faces) and `all`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockParams {
    /// Edge lengths (m).
    pub size: [f64; 3],
    /// Elements along each axis (>= 1).
    pub cells: [usize; 3],
    /// Corner with the smallest coordinates (m).
    #[serde(default)]
    pub origin: [f64; 3],
}

/// The offset double-notched plate (paper section 5.1). Defaults are BENCHMARKS.md's.
///
/// Node sets: `bottom` (y = 0), `top` (y = height), `all`. Each notch is a line of
/// duplicated nodes on a grid row from the side of the plate to its tip node, which
/// stays shared, so both notch faces are free surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlateParams {
    /// Plate width along x (m). Default 135.
    pub width: f64,
    /// Plate height along y (m). Default 200.
    pub height: f64,
    /// Plate thickness along z (m). Default 15.
    pub thickness: f64,
    /// Elements along x, y, z. Default 23 x 34 x 2 (1564 elements).
    pub cells: [usize; 3],
    /// Depth of each notch in elements. Default 6.
    pub notch_depth_cells: usize,
    /// Grid row (counted from y = 0) of the notch entering from x = 0. Default 18.
    pub left_notch_row: usize,
    /// Grid row of the notch entering from x = width. Default 16.
    pub right_notch_row: usize,
}

impl Default for PlateParams {
    fn default() -> Self {
        PlateParams {
            width: 135.0,
            height: 200.0,
            thickness: 15.0,
            cells: [23, 34, 2],
            notch_depth_cells: 6,
            left_notch_row: 18,
            right_notch_row: 16,
        }
    }
}

/// Two lap-jointed bars (paper section 5.2) with `k` cubic elements across each
/// bar's square section. Defaults are BENCHMARKS.md's (k = 4: 1920 elements): the
/// top bar spans x in [0, top_length], y in [section, 2 section]; the bottom bar
/// x in [top_length - overlap, top_length - overlap + bottom_length], y in
/// [0, section]; z in [0, section] for both. Equal lengths give the point-symmetric
/// body of the former spec (the half turn about the joint's centre maps it onto
/// itself, loads included).
///
/// Node sets: `left_end` (x = 0, top bar), `right_end` (x = total length, bottom bar),
/// `all`; element sets `top_bar`, `bottom_bar`. The bars share their nodes on the
/// overlap (the weld).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BarsParams {
    /// Elements across each bar's section (1 to 100). 4, 5, 6 are the paper's meshes.
    pub k: usize,
    /// Length of the top bar (m), a multiple of the element size. Default 8.0.
    pub top_length: f64,
    /// Length of the bottom bar (m), a multiple of the element size. Default 7.0.
    pub bottom_length: f64,
    /// Side of each bar's square section (m). Default 0.5.
    pub section: f64,
    /// Length of the overlap (m), a multiple of the element size, shorter than
    /// either bar. Default 0.5.
    pub overlap: f64,
}

impl Default for BarsParams {
    fn default() -> Self {
        BarsParams { k: 4, top_length: 8.0, bottom_length: 7.0, section: 0.5, overlap: 0.5 }
    }
}

/// Most elements a generator makes, and most members of a file's generated set.
/// A run takes about 1.1 KB per hexahedron (measured: 20 000 elements 32 MB peak,
/// 200 000 elements 231 MB), so 5e6 is about 6 GB, within a 24 GB machine.
pub const MAX_GENERATED_ELEMENTS: usize = 5_000_000;

/// A structured grid of nodes `(i, j, k)`, from which generators pick cells.
struct Grid {
    n: [usize; 3],
    origin: [f64; 3],
    step: [f64; 3],
}

impl Grid {
    fn node(&self, i: usize, j: usize, k: usize) -> usize {
        i + (self.n[0] + 1) * (j + (self.n[1] + 1) * k)
    }

    fn coords(&self) -> Vec<[f64; 3]> {
        let mut v = Vec::with_capacity((self.n[0] + 1) * (self.n[1] + 1) * (self.n[2] + 1));
        for k in 0..=self.n[2] {
            for j in 0..=self.n[1] {
                for i in 0..=self.n[0] {
                    v.push([
                        self.origin[0] + i as f64 * self.step[0],
                        self.origin[1] + j as f64 * self.step[1],
                        self.origin[2] + k as f64 * self.step[2],
                    ]);
                }
            }
        }
        v
    }

    fn cell(&self, i: usize, j: usize, k: usize) -> [u32; 8] {
        [
            self.node(i, j, k),
            self.node(i + 1, j, k),
            self.node(i + 1, j + 1, k),
            self.node(i, j + 1, k),
            self.node(i, j, k + 1),
            self.node(i + 1, j, k + 1),
            self.node(i + 1, j + 1, k + 1),
            self.node(i, j + 1, k + 1),
        ]
        .map(|n| n as u32)
    }
}

/// Drops nodes no element uses and renumbers the rest in order.
fn compact(nodes: Vec<[f64; 3]>, mut elements: Vec<[u32; 8]>) -> (Vec<[f64; 3]>, Vec<[u32; 8]>) {
    let mut used = vec![u32::MAX; nodes.len()];
    for conn in &elements {
        for &n in conn {
            used[n as usize] = 0;
        }
    }
    let mut kept = Vec::new();
    for (n, u) in used.iter_mut().enumerate() {
        if *u == 0 {
            *u = kept.len() as u32;
            kept.push(nodes[n]);
        }
    }
    for conn in &mut elements {
        for n in conn.iter_mut() {
            *n = used[*n as usize];
        }
    }
    (kept, elements)
}

/// Node indices whose coordinate `axis` equals `value` (to a relative 1e-9 of `scale`).
fn nodes_at(nodes: &[[f64; 3]], axis: usize, value: f64, scale: f64) -> Vec<u32> {
    let tol = 1e-9 * scale;
    (0..nodes.len() as u32).filter(|&n| (nodes[n as usize][axis] - value).abs() <= tol).collect()
}

/// Refuses a grid of more than [`MAX_GENERATED_ELEMENTS`] cells (counted without
/// overflow).
fn check_cell_count(cells: [usize; 3]) -> Result<(), String> {
    match cells.iter().try_fold(1usize, |n, &c| n.checked_mul(c)) {
        Some(n) if n <= MAX_GENERATED_ELEMENTS => Ok(()),
        n => Err(format!(
            "mesh.cells = {cells:?}: {} elements, at most {MAX_GENERATED_ELEMENTS}",
            n.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string())
        )),
    }
}

impl BlockParams {
    /// Hexahedra the generator makes (valid parameters).
    pub fn element_count(&self) -> u64 {
        self.cells.iter().map(|&c| c as u64).product()
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        if self.size.iter().any(|s| !(*s > 0.0) || !s.is_finite()) {
            return Err(format!("mesh.size = {:?}: every edge length must be > 0", self.size));
        }
        if self.cells.contains(&0) {
            return Err(format!("mesh.cells = {:?}: every count must be >= 1", self.cells));
        }
        check_cell_count(self.cells)
    }

    /// Builds the mesh.
    pub fn build(&self) -> Mesh {
        let step = [0, 1, 2].map(|i| self.size[i] / self.cells[i] as f64);
        let g = Grid { n: self.cells, origin: self.origin, step };
        let mut elements = Vec::new();
        for k in 0..self.cells[2] {
            for j in 0..self.cells[1] {
                for i in 0..self.cells[0] {
                    elements.push(g.cell(i, j, k));
                }
            }
        }
        let mut mesh = Mesh { nodes: g.coords(), elements, ..Default::default() };
        let scale = self.size.iter().cloned().fold(0.0, f64::max);
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let lo = nodes_at(&mesh.nodes, axis, self.origin[axis], scale);
            let hi = nodes_at(&mesh.nodes, axis, self.origin[axis] + self.size[axis], scale);
            mesh.insert_node_set(&format!("{name}min"), lo);
            mesh.insert_node_set(&format!("{name}max"), hi);
        }
        mesh.insert_node_set("all", (0..mesh.nodes.len() as u32).collect());
        mesh.insert_element_set("all", (0..mesh.elements.len() as u32).collect());
        mesh
    }
}

impl PlateParams {
    /// Hexahedra the generator makes (valid parameters).
    pub fn element_count(&self) -> u64 {
        self.cells.iter().map(|&c| c as u64).product()
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        let [nx, ny, nz] = self.cells;
        if [self.width, self.height, self.thickness].iter().any(|s| !(*s > 0.0) || !s.is_finite()) {
            return Err("mesh.width, mesh.height and mesh.thickness must be > 0".into());
        }
        if nx < 2 || ny < 2 || nz < 1 {
            return Err(format!("mesh.cells = {:?}: need at least 2 x 2 x 1", self.cells));
        }
        if self.notch_depth_cells == 0 || 2 * self.notch_depth_cells >= nx {
            return Err(format!(
                "mesh.notch_depth_cells = {}: must be in [1, {}] so the notches do not meet",
                self.notch_depth_cells,
                (nx - 1) / 2
            ));
        }
        for (name, row) in [("left_notch_row", self.left_notch_row), ("right_notch_row", self.right_notch_row)] {
            if row == 0 || row >= ny {
                return Err(format!("mesh.{name} = {row}: must be in [1, {}]", ny - 1));
            }
        }
        check_cell_count(self.cells)
    }

    /// Builds the mesh.
    pub fn build(&self) -> Mesh {
        let [nx, ny, nz] = self.cells;
        let step = [self.width / nx as f64, self.height / ny as f64, self.thickness / nz as f64];
        let g = Grid { n: self.cells, origin: [0.0; 3], step };
        let mut nodes = g.coords();
        // Duplicate the notch nodes: cells above a notch row use the copies.
        let mut copy = std::collections::HashMap::new();
        let d = self.notch_depth_cells;
        let notched =
            |i: usize, j: usize| (j == self.left_notch_row && i < d) || (j == self.right_notch_row && i > nx - d);
        for k in 0..=nz {
            for j in [self.left_notch_row, self.right_notch_row] {
                for i in 0..=nx {
                    if notched(i, j) {
                        copy.insert(g.node(i, j, k) as u32, nodes.len() as u32);
                        nodes.push(nodes[g.node(i, j, k)]);
                    }
                }
            }
        }
        let mut elements = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let mut c = g.cell(i, j, k);
                    // The cell's bottom face (local nodes 0, 1, 4, 5) lies on row j.
                    for a in [0, 1, 4, 5] {
                        let ii = if a == 1 || a == 5 { i + 1 } else { i };
                        if notched(ii, j) {
                            c[a] = copy[&c[a]];
                        }
                    }
                    elements.push(c);
                }
            }
        }
        let mut mesh = Mesh { nodes, elements, ..Default::default() };
        let bottom = nodes_at(&mesh.nodes, 1, 0.0, self.height);
        let top = nodes_at(&mesh.nodes, 1, self.height, self.height);
        mesh.insert_node_set("bottom", bottom);
        mesh.insert_node_set("top", top);
        mesh.insert_node_set("all", (0..mesh.nodes.len() as u32).collect());
        mesh.insert_element_set("all", (0..mesh.elements.len() as u32).collect());
        mesh
    }
}

impl BarsParams {
    /// Hexahedra the generator makes (valid parameters): both bars' cells.
    pub fn element_count(&self) -> u64 {
        let h = self.section / self.k as f64;
        let cells = (self.top_length / h).round() + (self.bottom_length / h).round();
        cells as u64 * (self.k * self.k) as u64
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=100).contains(&self.k) {
            return Err(format!("mesh.k = {}: must be in 1..=100", self.k));
        }
        for (name, len) in [
            ("top_length", self.top_length),
            ("bottom_length", self.bottom_length),
            ("section", self.section),
            ("overlap", self.overlap),
        ] {
            if !(len > 0.0 && len.is_finite()) {
                return Err(format!("mesh.{name} = {}: must be > 0 (m)", crate::Num(len)));
            }
        }
        let h = self.section / self.k as f64;
        for (name, len) in
            [("top_length", self.top_length), ("bottom_length", self.bottom_length), ("overlap", self.overlap)]
        {
            let cells = len / h;
            if cells > MAX_GENERATED_ELEMENTS as f64 || (cells - cells.round()).abs() > 1e-9 * cells.max(1.0) {
                return Err(format!(
                    "mesh.{name} = {} is not a multiple of the element size section / k = {h} (at most {MAX_GENERATED_ELEMENTS} of them)",
                    crate::Num(len)
                ));
            }
        }
        if self.overlap >= self.top_length.min(self.bottom_length) {
            return Err(format!("mesh.overlap = {} must be shorter than both bars", self.overlap));
        }
        let cells = (self.top_length + self.bottom_length) / h * (self.k * self.k) as f64;
        if cells > MAX_GENERATED_ELEMENTS as f64 {
            return Err(format!("mesh: {cells:.3e} elements, at most {MAX_GENERATED_ELEMENTS}"));
        }
        Ok(())
    }

    /// Builds the mesh.
    pub fn build(&self) -> Mesh {
        let k = self.k;
        let h = self.section / k as f64;
        let top_cells = (self.top_length / h).round() as usize;
        let bottom_cells = (self.bottom_length / h).round() as usize;
        let overlap_cells = (self.overlap / h).round() as usize;
        let nx = top_cells + bottom_cells - overlap_cells;
        let g = Grid { n: [nx, 2 * k, k], origin: [0.0; 3], step: [h; 3] };
        let (mut top, mut bottom) = (Vec::new(), Vec::new());
        let mut elements = Vec::new();
        for kk in 0..k {
            for j in 0..2 * k {
                for i in 0..nx {
                    let in_top = j >= k && i < top_cells;
                    let in_bottom = j < k && i >= top_cells - overlap_cells;
                    if in_top {
                        top.push(elements.len() as u32);
                    }
                    if in_bottom {
                        bottom.push(elements.len() as u32);
                    }
                    if in_top || in_bottom {
                        elements.push(g.cell(i, j, kk));
                    }
                }
            }
        }
        let (nodes, elements) = compact(g.coords(), elements);
        let mut mesh = Mesh { nodes, elements, ..Default::default() };
        let length = nx as f64 * h;
        let left = nodes_at(&mesh.nodes, 0, 0.0, length);
        let right = nodes_at(&mesh.nodes, 0, length, length);
        mesh.insert_node_set("left_end", left);
        mesh.insert_node_set("right_end", right);
        mesh.insert_node_set("all", (0..mesh.nodes.len() as u32).collect());
        mesh.insert_element_set("top_bar", top);
        mesh.insert_element_set("bottom_bar", bottom);
        mesh.insert_element_set("all", (0..mesh.elements.len() as u32).collect());
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plate_has_the_papers_element_count_and_two_open_notches() {
        let p = PlateParams::default();
        let m = p.build();
        assert_eq!(m.elements.len(), 1564);
        assert_eq!(m.check_elements(), Ok(()));
        // Grid nodes 24 x 35 x 3, plus (6 + 6) duplicated nodes per z layer.
        assert_eq!(m.nodes.len(), 24 * 35 * 3 + 12 * 3);
        // Free faces: the outer box plus both faces of each 6-cell notch (x 2 layers).
        let outer = 2 * (23 * 34) + 2 * (23 * 2) + 2 * (34 * 2);
        assert_eq!(m.boundary_faces().len(), outer + 2 * 2 * 6 * 2);
        assert_eq!(m.node_sets["bottom"].len(), 24 * 3);
        assert_eq!(m.node_sets["top"].len(), 24 * 3);
    }

    #[test]
    fn jointed_bars_have_the_papers_counts_and_a_welded_overlap() {
        for (k, n) in [(4, 1920), (5, 3750), (6, 6480)] {
            let b = BarsParams { k, ..Default::default() };
            let m = b.build();
            assert_eq!(m.elements.len(), n, "k = {k}");
            // 8.0 m and 7.0 m of 0.5 / k elements.
            assert_eq!(m.element_sets["top_bar"].len(), 16 * k * k * k, "k = {k}");
            assert_eq!(m.element_sets["bottom_bar"].len(), 14 * k * k * k, "k = {k}");
            assert_eq!(m.check_elements(), Ok(()));
            // The weld: each bar alone has 4 n k + 2 k^2 faces (n cells long); the
            // overlap face (overlap cells x k) is interior, on both bars.
            let bar_faces = |n: usize| 4 * n * k + 2 * k * k;
            assert_eq!(m.boundary_faces().len(), bar_faces(16 * k) + bar_faces(14 * k) - 2 * (k * k), "k = {k}");
            assert_eq!(m.node_sets["left_end"].len(), (k + 1) * (k + 1));
            let (lo, hi) = m.bounding_box();
            let want = [14.5, 1.0, 0.5];
            assert!(lo == [0.0; 3] && (0..3).all(|i| (hi[i] - want[i]).abs() < 1e-12), "k = {k}: {lo:?} {hi:?}");
        }
    }

    #[test]
    fn equal_bars_map_onto_themselves_under_the_half_turn_and_unequal_ones_do_not() {
        // The half turn about the joint's centre line: (x, y) -> (L - x, 2 s - y).
        let image_is_a_node = |b: &BarsParams| {
            let m = b.build();
            let length = b.top_length + b.bottom_length - b.overlap;
            let key = |p: [f64; 3]| p.map(|c| (c * 1e6).round() as i64);
            let all: std::collections::HashSet<_> = m.nodes.iter().map(|&p| key(p)).collect();
            m.nodes.iter().all(|p| all.contains(&key([length - p[0], 2.0 * b.section - p[1], p[2]])))
        };
        let symmetric = BarsParams { top_length: 7.5, bottom_length: 7.5, ..Default::default() };
        assert_eq!(symmetric.build().elements.len(), 1920);
        assert!(image_is_a_node(&symmetric));
        assert!(!image_is_a_node(&BarsParams::default()));
    }

    #[test]
    fn bars_refuse_lengths_off_the_grid_and_huge_meshes() {
        let bad = |b: BarsParams| b.validate().expect_err("refused");
        assert!(bad(BarsParams { top_length: 8.01, ..Default::default() }).contains("mesh.top_length = 8.01"));
        assert!(bad(BarsParams { bottom_length: 1e308, ..Default::default() }).contains("mesh.bottom_length"));
        assert!(bad(BarsParams { overlap: 7.0, ..Default::default() }).contains("shorter than both bars"));
        assert!(bad(BarsParams { k: 0, ..Default::default() }).contains("1..=100"));
        assert!(BarsParams::default().validate().is_ok());
    }
}

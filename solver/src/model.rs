//! The model: what does not change while a run runs (mesh, material, reference
//! elements, step factors, face neighbours, boundary conditions, the lumped
//! masses of the unenriched mesh). What a run is asked to do is
//! [`crate::RunParams`]; what enrichment rebuilds (masses, the assembly table) is
//! in [`crate::State`].

use crate::element::kernel::RefElement;
use crate::element::{GAUSS_POINTS, Volumetric, shape_functions};
use crate::material::J2;
use crate::mesh::Mesh;
use crate::scenario::{Axis, BoundarySpec, LoadedScenario, MeshSpec, ScenarioError};

/// One prescribed degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Prescribed {
    pub node: u32,
    pub axis: u8,
    /// Index into [`Model::boundaries`].
    pub boundary: u16,
}

/// The run's fixed data.
#[derive(Clone, Debug)]
pub struct Model {
    /// The mesh in the reference configuration.
    pub mesh: Mesh,
    /// The material.
    pub material: J2,
    /// Volumetric treatment of the hexahedra.
    pub volumetric: Volumetric,
    /// SPG particles per element axis: fixed for a run, since every patch has
    /// `8 + n^3` force slots.
    pub particles_per_axis: usize,
    /// Boundary conditions as the scenario states them.
    pub boundaries: Vec<BoundarySpec>,
    /// Node sets whose reaction force is reported: every set with a boundary
    /// condition, once, in scenario order.
    pub reaction_sets: Vec<String>,
    /// Lumped (row-sum) nodal masses of the mesh before enrichment (kg); the
    /// current ones are `State::mass`.
    pub base_mass: Vec<f64>,
    /// The hexahedra's reference data (gradients and Gauss-point volumes), one
    /// per element shape ([`crate::spg::patch::basis_key`], corners to 2^-40 of
    /// the size): a generated mesh has one or a few, so the hexahedron pass
    /// reads one table of 1.6 KB a shape, not one an element (METHOD.md 8.1).
    pub(crate) ref_shapes: Vec<RefElement>,
    /// Each element's index into `ref_shapes`.
    pub(crate) ref_of: Vec<u32>,
    /// Each element's own Gauss-point volumes (m^3), from its own coordinates:
    /// its masses and volume, exactly those the nodal masses were summed from.
    pub(crate) dv0: Vec<crate::element::kernel::Lanes>,
    /// Per element, its critical step alone (`element::critical`) in units of
    /// `L_e / c` at the reference shape (`L_e = V / A_max`, `c` the P-wave speed):
    /// the step is `cfl * min_e factor_e L_e / c` with `L_e` from the current shape.
    pub(crate) step_factor: Vec<f64>,
    pub(crate) prescribed: Vec<Prescribed>,
    /// For each element and local face (`HEX_FACES` order), the element across it,
    /// or `u32::MAX` on the free surface (notch faces included).
    pub face_neighbors: Vec<[u32; 6]>,
    /// The unit system the scenario's numbers are in (for labels only: the
    /// solver is unit-free).
    pub units: crate::units::UnitSystem,
}

/// [`Model::step_factor`] of an element shape: of the element with corners `x`
/// and reference data `re`, the first of its shape (computed once per shape; a
/// generated mesh has few).
fn step_factor(x: &[crate::math::Vec3; 8], re: &RefElement, material: &J2, volumetric: Volumetric) -> f64 {
    let w2 =
        crate::element::critical::max_frequency_squared(re, material.lambda, material.mu, material.density, volumetric);
    let length = re.dv0.iter().sum::<f64>() / crate::element::kernel::max_face_area(x);
    2.0 / w2.sqrt() * material.wave_speed() / length
}

/// The element across each face of each element (`u32::MAX` where none).
fn face_neighbors(mesh: &Mesh) -> Vec<[u32; 6]> {
    use crate::element::HEX_FACES;
    let mut owners: std::collections::HashMap<[u32; 4], (u32, u8)> = std::collections::HashMap::new();
    let mut out = vec![[u32::MAX; 6]; mesh.elements.len()];
    for (e, conn) in mesh.elements.iter().enumerate() {
        for (f, face) in HEX_FACES.iter().enumerate() {
            let mut key = face.map(|a| conn[a]);
            key.sort_unstable();
            match owners.remove(&key) {
                Some((other, of)) => {
                    out[e][f] = other;
                    out[other as usize][of as usize] = e as u32;
                }
                None => {
                    owners.insert(key, (e as u32, f as u8));
                }
            }
        }
    }
    out
}

/// Moves every node that is not on the body's surface by `jitter * h` times a
/// uniform random vector in `[-1, 1]^3` (SplitMix64 from `seed`, nodes in order),
/// `h` the cube root of the smallest element volume.
fn jitter_interior(mesh: &mut Mesh, jitter: f64, seed: u64) {
    let mut on_surface = vec![false; mesh.nodes.len()];
    for (e, f) in mesh.boundary_faces() {
        for a in crate::element::HEX_FACES[f as usize] {
            on_surface[mesh.elements[e as usize][a] as usize] = true;
        }
    }
    let h = crate::math::cbrt(
        (0..mesh.elements.len())
            .filter_map(|e| crate::element::hex8::reference_gradients(&mesh.element_coords(e)))
            .map(|(_, dv)| dv.iter().sum::<f64>())
            .fold(f64::INFINITY, f64::min),
    );
    let mut state = seed;
    let mut uniform = || {
        // SplitMix64, then 53 bits to [-1, 1).
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    for (x, surface) in mesh.nodes.iter_mut().zip(on_surface) {
        let d = [uniform(), uniform(), uniform()];
        if !surface {
            for k in 0..3 {
                x[k] += jitter * h * d[k];
            }
        }
    }
}

impl Model {
    /// Builds the model of a loaded scenario: generates or reads the mesh, checks
    /// elements and boundary sets. Refuses a mesh whose estimated memory
    /// ([`crate::memory::estimate`]) is more than is available now.
    pub fn new(loaded: &LoadedScenario) -> Result<Self, ScenarioError> {
        Self::new_within(loaded, crate::memory::default_limit())
    }

    /// [`Self::new`] with a memory limit (B): the estimate is checked before a
    /// generated mesh is built, and before a read mesh gets its tables.
    pub fn new_within(loaded: &LoadedScenario, max_memory: u64) -> Result<Self, ScenarioError> {
        let fail = |message: String| ScenarioError { origin: loaded.origin.clone(), message };
        let s = &loaded.scenario;
        if let Some(n) = s.mesh.spec.element_count() {
            crate::memory::check_mesh("the generated mesh", n, max_memory).map_err(&fail)?;
        }
        let mesh = match &s.mesh.spec {
            MeshSpec::Block(p) => p.build(),
            MeshSpec::NotchedPlate(p) => p.build(),
            MeshSpec::JointedBars(p) => p.build(),
            MeshSpec::File { path } => {
                let p = match &loaded.base_dir {
                    Some(dir) => dir.join(path),
                    None => std::path::PathBuf::from(path),
                };
                let mesh = crate::io::read_mesh_file(&p).map_err(|e| fail(format!("mesh.path: {e}")))?;
                let what = format!("the mesh {}", p.display());
                crate::memory::check_mesh(&what, mesh.elements.len() as u64, max_memory).map_err(&fail)?;
                mesh
            }
        };
        Self::build(mesh, s, &fail)
    }

    /// Builds the model of a scenario on a given mesh (the scenario's own mesh
    /// specification is ignored): for meshes made in code.
    /// Refuses a mesh that would need more memory than is available now.
    pub fn from_mesh(mesh: Mesh, scenario: &crate::scenario::Scenario) -> Result<Self, ScenarioError> {
        let fail = |message: String| ScenarioError { origin: scenario.name.clone(), message };
        crate::memory::check_mesh("the mesh", mesh.elements.len() as u64, crate::memory::default_limit())
            .map_err(fail)?;
        Self::build(mesh, scenario, &fail)
    }

    fn build(
        mut mesh: Mesh,
        s: &crate::scenario::Scenario,
        fail: &dyn Fn(String) -> ScenarioError,
    ) -> Result<Self, ScenarioError> {
        if let Err((e, why)) = mesh.check_elements() {
            return Err(fail(format!("element {}: {why}", e + 1)));
        }
        if s.mesh.jitter > 0.0 {
            jitter_interior(&mut mesh, s.mesh.jitter, s.mesh.jitter_seed);
            if let Err((e, why)) = mesh.check_elements() {
                return Err(fail(format!("mesh.jitter = {}: element {}: {why}", s.mesh.jitter, e + 1)));
            }
        }
        let material = J2::new(&s.material);
        let mut ref_shapes: Vec<RefElement> = Vec::new();
        let mut shape_factor: Vec<f64> = Vec::new();
        let mut shape_of: std::collections::HashMap<crate::spg::patch::BasisKey, u32> =
            std::collections::HashMap::new();
        let mut ref_of = Vec::with_capacity(mesh.elements.len());
        let mut dv0 = Vec::with_capacity(mesh.elements.len());
        let mut mass = vec![0.0; mesh.nodes.len()];
        let shape: Vec<[f64; 8]> = GAUSS_POINTS.iter().map(|xi| shape_functions(*xi)).collect();
        for (e, conn) in mesh.elements.iter().enumerate() {
            let x = mesh.element_coords(e);
            let re = RefElement::new(&x).ok_or_else(|| fail(format!("element {}: singular Jacobian", e + 1)))?;
            let element_mass = material.density * re.dv0.iter().sum::<f64>();
            if !element_mass.is_finite() {
                return Err(fail(format!(
                    "element {}: its mass (density {} kg/m^3 x volume {:e} m^3) overflows floating point: check the coordinates' and the density's units",
                    e + 1,
                    crate::Num(material.density),
                    re.dv0.iter().sum::<f64>()
                )));
            }
            for (q, n) in shape.iter().enumerate() {
                for a in 0..8 {
                    mass[conn[a] as usize] += material.density * re.dv0[q] * n[a];
                }
            }
            let key = crate::spg::patch::basis_key(&x, re.dv0.iter().sum(), 0);
            dv0.push(re.dv0);
            let shape = *shape_of.entry(key).or_insert_with(|| {
                shape_factor.push(step_factor(&x, &re, &material, s.element.volumetric));
                ref_shapes.push(re);
                (ref_shapes.len() - 1) as u32
            });
            ref_of.push(shape);
        }
        let step_factor: Vec<f64> = ref_of.iter().map(|&i| shape_factor[i as usize]).collect();

        let mut owner: Vec<[u16; 3]> = vec![[u16::MAX; 3]; mesh.nodes.len()];
        let mut prescribed = Vec::new();
        let mut reaction_sets: Vec<String> = Vec::new();
        if s.boundary.len() >= u16::MAX as usize {
            return Err(fail(format!("{} boundary conditions: at most {}", s.boundary.len(), u16::MAX - 1)));
        }
        for (b, bc) in s.boundary.iter().enumerate() {
            let nodes = mesh.node_sets.get(&bc.set).ok_or_else(|| {
                let known: Vec<&str> = mesh.node_sets.keys().map(String::as_str).collect();
                fail(format!(
                    "boundary.{b}.set = \"{}\": no such node set (the mesh has: {})",
                    bc.set,
                    known.join(", ")
                ))
            })?;
            if nodes.is_empty() {
                return Err(fail(format!(
                    "boundary.{b}.set = \"{}\": the node set is empty (the mesh defines it without nodes)",
                    bc.set
                )));
            }
            for &n in nodes {
                for ax in &bc.components {
                    let axis = match ax {
                        Axis::X => 0,
                        Axis::Y => 1,
                        Axis::Z => 2,
                    };
                    let o = &mut owner[n as usize][axis];
                    if *o != u16::MAX && *o != b as u16 {
                        return Err(fail(format!(
                            "boundary.{b} and boundary.{} both prescribe component {ax:?} of node {} (sets '{}' and '{}')",
                            *o,
                            n + 1,
                            bc.set,
                            s.boundary[*o as usize].set
                        )));
                    }
                    if *o == u16::MAX {
                        *o = b as u16;
                        prescribed.push(Prescribed { node: n, axis: axis as u8, boundary: b as u16 });
                    }
                }
            }
            if !reaction_sets.contains(&bc.set) {
                reaction_sets.push(bc.set.clone());
            }
        }
        prescribed.sort_by_key(|p| (p.node, p.axis));

        let face_neighbors = face_neighbors(&mesh);
        Ok(Model {
            face_neighbors,
            mesh,
            material,
            volumetric: s.element.volumetric,
            particles_per_axis: s.enrichment.particles_per_axis,
            units: s.units,
            boundaries: s.boundary.clone(),
            reaction_sets,
            base_mass: mass,
            ref_shapes,
            ref_of,
            dv0,
            step_factor,
            prescribed,
        })
    }

    /// Force slots of one patch: 8 corners and `n^3` particles.
    pub(crate) fn patch_slots(&self) -> usize {
        8 + self.particles_per_axis.pow(3)
    }

    /// Row-sum mass that element `e`'s Gauss points give each of its corners (kg).
    pub(crate) fn element_corner_masses(&self, e: usize) -> [f64; 8] {
        crate::element::kernel::corner_masses(&self.dv0[e], self.material.density)
    }

    /// The reference data element `e`'s kernel uses: its shape's.
    pub(crate) fn ref_element(&self, e: usize) -> &RefElement {
        &self.ref_shapes[self.ref_of[e] as usize]
    }

    /// Reference volume of element `e` (m^3).
    pub(crate) fn element_volume(&self, e: usize) -> f64 {
        self.dv0[e].iter().sum()
    }

    /// A 64-bit FNV-1a digest of the mesh as built (node coordinates' bits,
    /// connectivity): a checkpoint records it, so a resume on a changed mesh file
    /// is refused.
    pub fn mesh_digest(&self) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        for x in self.mesh.nodes.iter().flatten() {
            eat(&x.to_bits().to_le_bytes());
        }
        for n in self.mesh.elements.iter().flatten() {
            eat(&n.to_le_bytes());
        }
        h
    }

    /// Total mass (kg): enrichment conserves it exactly (`sum Psi = 1`).
    pub fn total_mass(&self) -> f64 {
        self.base_mass.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_of_one_shape_share_their_reference_data_and_it_is_theirs_to_round_off() {
        // The bars' generated mesh: one shape; with the interior nodes jittered
        // by 1e-6 of the size every jittered element is its own shape.
        for (jitter, shapes) in [("0", 1..=1), ("1e-6", 100..=usize::MAX)] {
            let loaded = crate::scenario::load("jointed_bars", &[format!("mesh.jitter={jitter}")]).expect("built-in");
            let model = Model::new(&loaded).expect("builds");
            let ne = model.mesh.elements.len();
            assert!(shapes.contains(&model.ref_shapes.len()), "jitter {jitter}: {} shapes", model.ref_shapes.len());
            for e in 0..ne {
                let own = RefElement::new(&model.mesh.element_coords(e)).expect("regular");
                let shared = model.ref_element(e);
                let size = crate::math::cbrt(model.element_volume(e));
                for a in 0..8 {
                    for i in 0..3 {
                        for q in 0..8 {
                            let d = (own.grad[a][i][q] - shared.grad[a][i][q]).abs() * size;
                            assert!(d < 1e-10, "element {e}: gradient off by {d:e} of 1/size");
                        }
                    }
                }
                assert_eq!(model.dv0[e], own.dv0, "element {e}: its own volumes");
            }
        }
    }
}

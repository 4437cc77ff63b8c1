//! [`Frame`]: a self-contained snapshot of a simulation for viewers (the explorer's
//! 3D view, the offscreen renderer, the Rerun recording). Plain data in `f32`, cheap
//! to send to another thread; the parts that never change during a run (reference
//! positions, the surface quads) are shared behind an [`Arc`].
//!
//! Every drawable part carries its reference position and its displacement, so a
//! viewer can draw `X + s * u` for any displacement magnification `s`.

use crate::field::Field;
use crate::math::Vec3;
use crate::simulation::Simulation;
use std::sync::Arc;

/// The parts of a frame that are fixed for a model: built once per run.
#[derive(Clone, Debug)]
pub struct FrameTopology {
    /// Reference positions of the mesh nodes (m).
    pub nodes: Vec<[f32; 3]>,
    /// Boundary quads: four node indices, counter-clockwise seen from outside.
    pub quads: Vec<[u32; 4]>,
    /// The element each boundary quad belongs to (0-based).
    pub quad_element: Vec<u32>,
    /// Every element's eight node indices (hexahedron order, `element::NODE_XI`).
    pub elements: Vec<[u32; 8]>,
    /// Per element and local face (`element::HEX_FACES` order, counter-clockwise
    /// seen from outside), the element across it, `u32::MAX` on the surface.
    pub face_neighbors: Vec<[u32; 6]>,
    /// The largest speed a crack tip may reach (velocity unit): `crack.max_speed`
    /// or the material's Rayleigh wave speed. Plots draw it as the tip speed's bound.
    pub crack_speed_limit: f64,
    /// Names of the history columns, as in `history.csv`.
    pub history_header: Vec<String>,
    /// The unit system of every number in the frame and its history row.
    pub units: crate::units::UnitSystem,
    /// Per reaction set, the history column of its loaded direction (the first
    /// component its boundary conditions prescribe): `(set, column)`. What plots
    /// and recordings show as "the reaction force of the set".
    pub reaction_columns: Vec<(String, String)>,
}

impl FrameTopology {
    /// The fixed parts of `sim`'s frames.
    pub fn new(sim: &Simulation) -> Self {
        use crate::element::HEX_FACES;
        let mesh = &sim.model.mesh;
        let faces = mesh.boundary_faces();
        let quads = faces.iter().map(|&(e, f)| HEX_FACES[f as usize].map(|a| mesh.elements[e as usize][a])).collect();
        FrameTopology {
            nodes: mesh.nodes.iter().map(|x| x.map(|c| c as f32)).collect(),
            quads,
            quad_element: faces.iter().map(|&(e, _)| e).collect(),
            elements: mesh.elements.clone(),
            face_neighbors: sim.model.face_neighbors.clone(),
            crack_speed_limit: sim.params.crack_speed_limit,
            history_header: crate::history_header(sim),
            units: sim.model.units,
            reaction_columns: sim
                .model
                .reaction_sets
                .iter()
                .filter_map(|set| {
                    let b = sim.model.boundaries.iter().find(|b| &b.set == set)?;
                    let axis = ["x", "y", "z"][*b.components.first()? as usize];
                    Some((set.clone(), format!("reaction_{set}_{axis}")))
                })
                .collect(),
        }
    }
}

/// The SPG particles of a frame, as parallel arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameParticles {
    /// Reference positions (m).
    pub reference: Vec<[f32; 3]>,
    /// Displacements (m).
    pub displacement: Vec<[f32; 3]>,
    /// Effective plastic strain (-).
    pub plastic_strain: Vec<f32>,
    /// The 0-based element each particle enriches (its group).
    pub element: Vec<u32>,
    /// A drawing radius (m): 0.35 of the particle spacing of its element.
    pub radius: Vec<f32>,
    /// Velocities (m/s).
    pub velocity: Vec<[f32; 3]>,
    /// Cauchy stress (Pa, Voigt `[xx, yy, zz, xy, yz, zx]`).
    pub stress: Vec<[f32; 6]>,
    /// Non-local damage about the particle (-), the crack criterion's measure
    /// (METHOD.md Eq. 32, over the crack's non-local radius).
    pub damage: Vec<f32>,
}

/// One crack's surface: every triangle twice, one face per side, each moved by
/// the displacement on its own side, so the gap between them is the opening.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameCrack {
    /// The crack's id.
    pub id: u32,
    /// Reference vertices, three per triangle (m).
    pub reference: Vec<[f32; 3]>,
    /// Displacement of each vertex on the `+` side (the side the normal points to) (m).
    pub displacement_plus: Vec<[f32; 3]>,
    /// Displacement of each vertex on the `-` side (m).
    pub displacement_minus: Vec<[f32; 3]>,
}

/// A snapshot of a simulation.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The fixed parts.
    pub topology: Arc<FrameTopology>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last step's size (s).
    pub dt: f64,
    /// Substeps the patches' nodes took in the last step (1 without subcycling).
    pub substeps: u32,
    /// Nodal displacements (m).
    pub displacement: Vec<[f32; 3]>,
    /// Effective plastic strain of each element (-): its Gauss points' mean, or
    /// its particles' mean once enriched.
    pub element_strain: Vec<f32>,
    /// Whether each element is enriched with particles.
    pub enriched: Vec<bool>,
    /// Whether a crack cuts each element.
    pub cracked: Vec<bool>,
    /// Mean Cauchy stress of each element (Pa, Voigt): its Gauss points', or
    /// its particles' once enriched.
    pub element_stress: Vec<[f32; 6]>,
    /// Nodal velocities (m/s), in the order of `displacement`.
    pub velocity: Vec<[f32; 3]>,
    /// The particles.
    pub particles: FrameParticles,
    /// The cracks, in id order.
    pub cracks: Vec<FrameCrack>,
    /// The history row of this state, in `topology.history_header`'s order.
    pub history: Vec<f64>,
    /// Total crack area (m^2, reference configuration).
    pub crack_area: f64,
}

fn f32x3(v: Vec3) -> [f32; 3] {
    v.map(|c| c as f32)
}

/// A crack triangle's stencil with the (element, patch revision) it was made for
/// (`None`: a degenerate triangle).
type CachedStencil = ((u32, u64), Option<crate::crack::CrackFaceStencil>);

/// Captures frames of one run, caching what only changes with the structure
/// (the crack faces' stencils: GMF solves), so a frame costs a copy of the state.
pub struct FrameBuilder {
    topology: Arc<FrameTopology>,
    /// Per crack, per triangle: the (element, patch revision) a stencil was made for, and the stencil.
    stencils: Vec<Vec<Option<CachedStencil>>>,
    stencil_version: Option<u64>,
}

impl FrameBuilder {
    /// A builder for `sim`'s run.
    pub fn new(sim: &Simulation) -> Self {
        FrameBuilder { topology: Arc::new(FrameTopology::new(sim)), stencils: Vec::new(), stencil_version: None }
    }

    /// The fixed parts.
    pub fn topology(&self) -> &Arc<FrameTopology> {
        &self.topology
    }

    /// Captures `sim` now (the same run the builder was made for).
    pub fn capture(&mut self, sim: &Simulation) -> Frame {
        let st = &sim.state;
        if self.stencil_version != Some(st.structure_version) {
            // Only the triangles whose patch changed get new stencils (GMF solves).
            self.stencils.resize_with(st.cracks.len(), Vec::new);
            for (c, crack) in st.cracks.iter().enumerate() {
                let cache = &mut self.stencils[c];
                cache.resize_with(crack.triangles.len(), || None);
                for (t, slot) in cache.iter_mut().enumerate() {
                    let key = sim.crack_triangle_revision(c, t);
                    if slot.as_ref().map(|s| Some(s.0)) != Some(key) {
                        *slot = key.map(|k| (k, sim.crack_face_stencil(c, t)));
                    }
                }
            }
            self.stencil_version = Some(st.structure_version);
        }
        let ne = sim.model.mesh.elements.len();
        let mut particles = FrameParticles {
            damage: sim.particle_damages().into_iter().map(|d| d as f32).collect(),
            ..FrameParticles::default()
        };
        let mut element_stress: Vec<[f32; 6]> = (0..ne).map(|e| sim.element_stress(e).map(|c| c as f32)).collect();
        for p in &st.patches {
            let size = crate::math::cbrt(sim.model.element_volume(p.element as usize));
            let n = sim.model.particles_per_axis.max(1) as f64;
            let radius = (0.35 * size / n) as f32;
            let mut mean = [0.0f64; 6];
            for i in 0..p.particle_count() {
                let node = p.particle_node(i) as usize;
                let stress = p.particle_stress(i);
                particles.reference.push(f32x3(p.particle_x0(i)));
                particles.displacement.push(f32x3(st.u[node]));
                particles.velocity.push(f32x3(st.v[node]));
                particles.plastic_strain.push(p.particle_plastic_strain(i) as f32);
                particles.stress.push(stress.map(|c| c as f32));
                particles.element.push(p.element);
                particles.radius.push(radius);
                for c in 0..6 {
                    mean[c] += stress[c] / p.particle_count() as f64;
                }
            }
            element_stress[p.element as usize] = mean.map(|c| c as f32);
        }
        let mut cracks: Vec<FrameCrack> =
            st.cracks.iter().map(|c| FrameCrack { id: c.id, ..FrameCrack::default() }).collect();
        for (crack, cache) in cracks.iter_mut().zip(&self.stencils) {
            for s in cache.iter().flatten().filter_map(|(_, s)| s.as_ref()) {
                for k in 0..3 {
                    crack.reference.push(f32x3(s.triangle[k]));
                    crack.displacement_plus.push(f32x3(crate::crack::stencil_displacement(&s.weights[k], &st.u)));
                    crack.displacement_minus.push(f32x3(crate::crack::stencil_displacement(&s.weights[3 + k], &st.u)));
                }
            }
        }
        Frame {
            topology: Arc::clone(&self.topology),
            time: st.time,
            step: st.step,
            dt: st.dt_prev,
            substeps: 1 << st.substep_log2,
            displacement: st.u.iter().map(|&u| f32x3(u)).collect(),
            element_strain: (0..ne).map(|e| sim.element_damage(e) as f32).collect(),
            enriched: (0..ne).map(|e| sim.is_enriched(e)).collect(),
            cracked: (0..ne).map(|e| sim.is_cracked(e)).collect(),
            element_stress,
            velocity: st.v.iter().map(|&v| f32x3(v)).collect(),
            particles,
            cracks,
            history: crate::history_values(sim),
            crack_area: st.cracks.iter().map(|c| c.area()).sum::<f64>() + 0.0,
        }
    }
}

impl Frame {
    /// Captures `sim` now, without a cache (one-off pictures; runs use [`FrameBuilder`]).
    pub fn capture(sim: &Simulation) -> Self {
        FrameBuilder::new(sim).capture(sim)
    }

    /// The value of history column `name`, if the model has it.
    pub fn history_value(&self, name: &str) -> Option<f64> {
        let i = self.topology.history_header.iter().position(|h| h == name)?;
        self.history.get(i).copied()
    }

    /// Number of crack triangles (each counted once, not per face).
    pub fn crack_triangles(&self) -> usize {
        self.cracks.iter().map(|c| c.reference.len() / 3).sum()
    }

    /// Number of enriched elements.
    pub fn enriched_elements(&self) -> usize {
        self.enriched.iter().filter(|&&e| e).count()
    }

    /// Bounding box of the reference nodes (m): `(min, max)`.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for x in &self.topology.nodes {
            for c in 0..3 {
                lo[c] = lo[c].min(x[c]);
                hi[c] = hi[c].max(x[c]);
            }
        }
        (lo, hi)
    }
}

/// A stress field's value of a frame's (single-precision) stress.
fn stress_value(field: Field, s: &[f32; 6]) -> f32 {
    field.of_stress(&s.map(f64::from)).unwrap_or(0.0) as f32
}

/// `|v|`.
fn magnitude(v: [f32; 3]) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

impl Frame {
    /// The value of `field` for element `e` (nodal fields: the mean of its
    /// corners' magnitudes is not kept, so 0; surfaces use [`Self::quad_value`]).
    pub fn element_value(&self, field: Field, e: usize) -> f32 {
        match field {
            Field::PlasticStrain | Field::Damage => self.element_strain[e],
            Field::Kind => crate::field::kind::of(self.enriched[e], self.cracked[e]),
            Field::Displacement | Field::Velocity => 0.0,
            stress => stress_value(stress, &self.element_stress[e]),
        }
    }

    /// The value of a nodal field (displacement or velocity magnitude) at mesh
    /// node `n`; `None` for the other fields.
    pub fn node_value(&self, field: Field, n: usize) -> Option<f32> {
        match field {
            Field::Displacement => Some(magnitude(self.displacement[n])),
            Field::Velocity => Some(magnitude(self.velocity[n])),
            _ => None,
        }
    }

    /// The value of `field` on the boundary quad `quad` of element `e`: a nodal
    /// field's mean over the quad's corners, else the element's value.
    pub fn quad_value(&self, field: Field, quad: &[u32; 4], e: usize) -> f32 {
        let nodal: Option<f32> = quad.iter().map(|&n| self.node_value(field, n as usize)).sum();
        nodal.map_or_else(|| self.element_value(field, e), |s| s / 4.0)
    }

    /// The value of `field` at particle `i`.
    pub fn particle_value(&self, field: Field, i: usize) -> f32 {
        let p = &self.particles;
        match field {
            Field::PlasticStrain => p.plastic_strain[i],
            Field::Damage => p.damage[i],
            Field::Displacement => magnitude(p.displacement[i]),
            Field::Velocity => magnitude(p.velocity[i]),
            Field::Kind => self.element_value(Field::Kind, p.element[i] as usize),
            stress => stress_value(stress, &p.stress[i]),
        }
    }

    /// The range `(lo, hi)` of `field` over what a view shows: the surface
    /// quads of plain elements and the particles. Diverging fields get a range
    /// symmetric about 0; the others run from 0 (or their minimum, if negative).
    /// Never empty: `hi > lo`.
    pub fn field_range(&self, field: Field) -> (f32, f32) {
        if field == Field::Kind {
            return (crate::field::kind::HEXAHEDRON, crate::field::kind::CRACKED);
        }
        let topo = &self.topology;
        let surface = topo
            .quads
            .iter()
            .zip(&topo.quad_element)
            .filter(|(_, e)| !self.enriched[**e as usize])
            .map(|(q, &e)| self.quad_value(field, q, e as usize));
        let particles = (0..self.particles.reference.len()).map(|i| self.particle_value(field, i));
        let (lo, hi) = surface
            .chain(particles)
            .filter(|v| v.is_finite())
            .fold((0.0f32, 0.0f32), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (lo, hi) = if field.diverging() {
            let m = lo.abs().max(hi.abs());
            (-m, m)
        } else {
            (lo, hi)
        };
        if hi > lo { (lo, hi) } else { (lo, lo + 1e-3) }
    }
}

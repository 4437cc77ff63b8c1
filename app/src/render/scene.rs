//! The drawable geometry of a [`Frame`]: lit triangles (the boundary surface and
//! the crack faces), round particle sprites and edge lines, built on the CPU for
//! given [`ViewOptions`]. The GPU side ([`super::gpu`]) only uploads and draws it.

use super::colormap::Colormap;
use bytemuck::{Pod, Zeroable};
use solver::{Field, Frame, FrameCrack};

/// What a particle's colour shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ParticleColour {
    /// The view's field, on the surface's colour scale.
    #[default]
    Field,
    /// The enriched element (group) it belongs to.
    Group,
}

/// The range of the field the colours span.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ColourRange {
    /// The frame's own ([`Frame::field_range`]): from 0 to the largest value,
    /// symmetric about 0 for a diverging field.
    #[default]
    Auto,
    /// A fixed range, in the field's unit.
    Fixed(f32, f32),
}

/// A section plane: the body is cut at `value` across `axis` and the part
/// beyond (coordinate above `value`) is taken away, so the cut face shows the
/// field inside. Elements, particles and crack triangles go by their reference
/// centres, so a part does not flicker in and out as it moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clip {
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Where the plane cuts (the scenario's length unit).
    pub value: f32,
}

impl Clip {
    /// `AXIS=VALUE` (`z=0.25`): the axis x, y or z and a finite number.
    pub fn parse(s: &str) -> Result<Clip, String> {
        let bad = || format!("{s:?}: expected AXIS=VALUE with AXIS x, y or z, e.g. z=0.25");
        let (a, v) = s.split_once('=').ok_or_else(bad)?;
        let axis = ["x", "y", "z"].iter().position(|n| n.eq_ignore_ascii_case(a.trim())).ok_or_else(bad)?;
        let value: f32 = v.trim().parse().map_err(|_| bad())?;
        if !value.is_finite() {
            return Err(bad());
        }
        Ok(Clip { axis, value })
    }

    /// The axis's name.
    pub fn axis_name(&self) -> &'static str {
        ["x", "y", "z"][self.axis.min(2)]
    }

    /// Whether a reference position `x` is kept (not beyond the plane).
    pub fn keeps(&self, x: [f32; 3]) -> bool {
        x[self.axis] <= self.value
    }
}

/// How to draw a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewOptions {
    /// Displacement magnification (-): vertices drawn at `X + s u`.
    pub magnification: f32,
    /// Draw the SPG particles (the faces of enriched elements are always left open).
    pub particles: bool,
    /// What the particles' colour shows.
    pub particle_colour: ParticleColour,
    /// Draw the crack faces.
    pub cracks: bool,
    /// Draw element edges on the surface.
    pub edges: bool,
    /// The field the surface (and the particles) show.
    pub field: Field,
    /// The colormap of the field.
    pub colormap: Colormap,
    /// The range of the colormap.
    pub range: ColourRange,
    /// A section plane, if any.
    pub clip: Option<Clip>,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            magnification: 1.0,
            particles: true,
            particle_colour: ParticleColour::Field,
            cracks: true,
            edges: false,
            field: Field::PlasticStrain,
            colormap: Colormap::Viridis,
            range: ColourRange::Auto,
            clip: None,
        }
    }
}

impl ViewOptions {
    /// These options showing `field` with its own colormap ([`Colormap::for_field`]).
    pub fn with_field(self, field: Field) -> Self {
        ViewOptions { field, colormap: Colormap::for_field(field), ..self }
    }

    /// The range `(lo, hi)` of the field used for `frame` (hi > lo).
    pub fn colour_range(&self, frame: &Frame) -> (f32, f32) {
        let (lo, hi) = match self.range {
            ColourRange::Auto => frame.field_range(self.field),
            ColourRange::Fixed(lo, hi) => (lo, hi),
        };
        (lo, if hi > lo { hi } else { lo + 1e-3 })
    }

    /// The colour of value `v` of the field over `range` (from
    /// [`Self::colour_range`], which reads the whole frame: find it once).
    pub fn colour(&self, range: (f32, f32), v: f32) -> [u8; 3] {
        if self.field == Field::Kind {
            return KIND_COLOURS[(v.round() as usize).min(2)];
        }
        let (lo, hi) = range;
        self.colormap.sample((v - lo) / (hi - lo))
    }
}

/// The colours of [`Field::Kind`] (sRGB): hexahedron, SPG patch, cracked patch.
pub const KIND_COLOURS: [[u8; 3]; 3] = [[150, 160, 175], [240, 175, 40], [120, 60, 200]];

/// The colour of crack faces (sRGB): a red that none of the strain maps use.
pub const CRACK_COLOUR: [u8; 3] = [235, 30, 80];
/// The colour of element edges (sRGB).
pub const EDGE_COLOUR: [u8; 3] = [20, 20, 20];

/// A lit triangle vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct MeshVertex {
    /// Position (m).
    pub position: [f32; 3],
    /// Unit normal (either orientation: lighting is two-sided).
    pub normal: [f32; 3],
    /// sRGB colour, alpha 255.
    pub colour: [u8; 4],
}

/// A particle sprite.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PointInstance {
    /// Centre (m).
    pub centre: [f32; 3],
    /// Radius (m).
    pub radius: f32,
    /// sRGB colour, alpha 255.
    pub colour: [u8; 4],
}

/// A line vertex (pairs make segments).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    /// Position (m).
    pub position: [f32; 3],
    /// sRGB colour.
    pub colour: [u8; 4],
}

/// What a scene triangle or sprite shows, for picking.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// A face of this element (0-based).
    Element(u32),
    /// This particle (0-based, the frame's order).
    Particle(u32),
    /// A crack face.
    Crack,
}

/// Everything to draw for one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Triangles, three vertices each.
    pub triangles: Vec<MeshVertex>,
    /// Particle sprites.
    pub points: Vec<PointInstance>,
    /// Line segments, two vertices each.
    pub lines: Vec<LineVertex>,
    /// What each triangle shows (one per triangle).
    pub triangle_part: Vec<Part>,
    /// The particle each sprite shows.
    pub point_particle: Vec<u32>,
    /// The field's range the colours span (`ViewOptions::colour_range` of the frame).
    pub range: (f32, f32),
}

fn rgba(c: [u8; 3]) -> [u8; 4] {
    [c[0], c[1], c[2], 255]
}

fn moved(x: [f32; 3], u: [f32; 3], s: f32) -> [f32; 3] {
    [x[0] + s * u[0], x[1] + s * u[1], x[2] + s * u[2]]
}

fn normal(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> [f32; 3] {
    let (u, v) = (glam::Vec3::from(b) - glam::Vec3::from(a), glam::Vec3::from(c) - glam::Vec3::from(a));
    u.cross(v).try_normalize().unwrap_or(glam::Vec3::Z).into()
}

/// A stable, well-spread colour for group `g` (golden-angle hues).
pub fn group_colour(g: u32) -> [u8; 3] {
    let h = (g as f32 * 0.618_034).fract() * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, gr, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [r, gr, b].map(|c: f32| (60.0 + 180.0 * c) as u8)
}

/// The boundary quads drawn for `frame` with the element each belongs to: all
/// but those of enriched elements, which are left open so their particles and
/// crack faces show (shared by the 3D view and the Rerun recording).
pub fn visible_quads(frame: &Frame) -> impl Iterator<Item = (&[u32; 4], u32)> + '_ {
    let topo = &frame.topology;
    topo.quads.iter().zip(topo.quad_element.iter().copied()).filter(|(_, e)| !frame.enriched[*e as usize])
}

/// The two triangles of a boundary quad, as corner indices.
pub const QUAD_TRIANGLES: [[usize; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

/// Both faces of every triangle of `crack` at magnification `s`: the `+` faces,
/// then the `-` faces, three vertices each.
pub fn crack_face_positions(crack: &FrameCrack, s: f32) -> impl Iterator<Item = [f32; 3]> + '_ {
    [&crack.displacement_plus, &crack.displacement_minus]
        .into_iter()
        .flat_map(move |side| crack.reference.iter().zip(side.iter()).map(move |(&x, &u)| moved(x, u, s)))
}

/// Particle centres at magnification `s`.
pub fn particle_positions(frame: &Frame, s: f32) -> impl Iterator<Item = [f32; 3]> + '_ {
    let p = &frame.particles;
    p.reference.iter().zip(&p.displacement).map(move |(&x, &u)| moved(x, u, s))
}

impl Scene {
    /// Builds the scene of `frame` as `opt` says.
    pub fn build(frame: &Frame, opt: &ViewOptions) -> Scene {
        let mut scene = Scene::default();
        scene.rebuild(frame, opt);
        scene
    }

    /// Rebuilds into the existing buffers (no allocation once they are large enough).
    pub fn rebuild(&mut self, frame: &Frame, opt: &ViewOptions) {
        self.triangles.clear();
        self.points.clear();
        self.lines.clear();
        self.triangle_part.clear();
        self.point_particle.clear();
        let topo = &frame.topology;
        let range = opt.colour_range(frame);
        self.range = range;
        match opt.clip {
            None => {
                for (q, e) in visible_quads(frame) {
                    self.quad(frame, opt, range, q, e);
                }
            }
            Some(clip) => {
                // The kept plain elements' faces on the surface or on the cut.
                let kept = |e: u32| clip.keeps(element_centre(frame, e as usize));
                for (e, conn) in topo.elements.iter().enumerate() {
                    if frame.enriched[e] || !kept(e as u32) {
                        continue;
                    }
                    for (f, face) in solver::element::HEX_FACES.iter().enumerate() {
                        let n = topo.face_neighbors[e][f];
                        if n == u32::MAX || !kept(n) {
                            self.quad(frame, opt, range, &face.map(|a| conn[a]), e as u32);
                        }
                    }
                }
            }
        }
        let s = opt.magnification;
        let keeps = |x: [f32; 3]| opt.clip.is_none_or(|c| c.keeps(x));
        if opt.particles {
            let pt = &frame.particles;
            for (i, centre) in particle_positions(frame, s).enumerate() {
                if !keeps(pt.reference[i]) {
                    continue;
                }
                let c = match opt.particle_colour {
                    ParticleColour::Field => rgba(opt.colour(range, frame.particle_value(opt.field, i))),
                    ParticleColour::Group => rgba(group_colour(pt.element[i])),
                };
                self.points.push(PointInstance { centre, radius: pt.radius[i], colour: c });
                self.point_particle.push(i as u32);
            }
        }
        if opt.cracks {
            for crack in &frame.cracks {
                let mut p = [[0.0; 3]; 3];
                let n_tri = crack.reference.len() / 3;
                for (k, v) in crack_face_positions(crack, s).enumerate() {
                    p[k % 3] = v;
                    if k % 3 == 2 {
                        let r = &crack.reference[3 * ((k / 3) % n_tri)..][..3];
                        let centre = [0, 1, 2].map(|c| (r[0][c] + r[1][c] + r[2][c]) / 3.0);
                        if !keeps(centre) {
                            continue;
                        }
                        let n = normal(p[0], p[1], p[2]);
                        for position in p {
                            self.triangles.push(MeshVertex { position, normal: n, colour: rgba(CRACK_COLOUR) });
                        }
                        self.triangle_part.push(Part::Crack);
                    }
                }
            }
        }
    }

    /// Adds the quad `q` (node indices) of element `e`, coloured by the field over `range`.
    fn quad(&mut self, frame: &Frame, opt: &ViewOptions, range: (f32, f32), q: &[u32; 4], e: u32) {
        let topo = &frame.topology;
        let s = opt.magnification;
        let p = q.map(|n| moved(topo.nodes[n as usize], frame.displacement[n as usize], s));
        let c = rgba(opt.colour(range, frame.quad_value(opt.field, q, e as usize)));
        for tri in QUAD_TRIANGLES {
            let n = normal(p[tri[0]], p[tri[1]], p[tri[2]]);
            for k in tri {
                self.triangles.push(MeshVertex { position: p[k], normal: n, colour: c });
            }
            self.triangle_part.push(Part::Element(e));
        }
        if opt.edges {
            for k in 0..4 {
                for v in [p[k], p[(k + 1) % 4]] {
                    self.lines.push(LineVertex { position: v, colour: rgba(EDGE_COLOUR) });
                }
            }
        }
    }
}

/// The reference centre of element `e` (the mean of its nodes).
pub fn element_centre(frame: &Frame, e: usize) -> [f32; 3] {
    let topo = &frame.topology;
    let mut c = [0.0f32; 3];
    for &n in &topo.elements[e] {
        for k in 0..3 {
            c[k] += topo.nodes[n as usize][k] / 8.0;
        }
    }
    c
}

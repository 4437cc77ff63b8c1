//! Crack data: each crack's triangles (reference configuration), the elements it
//! cuts and its front.

use crate::math::Vec3;

/// One front segment: an edge of a crack polygon on an element face interior to
/// the body that the crack has not crossed yet.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontSegment {
    /// End points (reference coordinates, m).
    pub a: Vec3,
    /// End points (reference coordinates, m).
    pub b: Vec3,
    /// The cut element the segment belongs to.
    pub element: u32,
    /// The element across the face (where the crack would grow).
    pub next: u32,
    /// Unit in-plane direction out of `element` through the face.
    pub outward: Vec3,
    /// Still able to grow.
    pub active: bool,
}

/// A crack: one connected surface of triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Crack {
    /// Its number, from 0 in order of initiation.
    pub id: u32,
    /// Simulated time of initiation (s).
    pub initiation_time: f64,
    /// The triangles (reference coordinates, m).
    pub triangles: Vec<[Vec3; 3]>,
    /// The element each triangle lies in.
    pub triangle_elements: Vec<u32>,
    /// The elements it cuts, in the order it reached them.
    pub elements: Vec<u32>,
    /// The front.
    pub front: Vec<FrontSegment>,
    /// Ids of the cracks it has merged with.
    pub merged_with: Vec<u32>,
    /// Simulated time of its first merge (s).
    pub merge_time: Option<f64>,
}

impl Crack {
    /// Total area of its triangles (reference, m^2).
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(triangle_area).sum()
    }
}

/// Area of a triangle (m^2).
pub fn triangle_area(t: &[Vec3; 3]) -> f64 {
    use crate::math;
    0.5 * math::norm(math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0])))
}

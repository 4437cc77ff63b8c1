//! Crack data: each crack's triangles (reference configuration), the elements it
//! cuts and its front.

use crate::math::Vec3;

/// One front segment: an edge of a crack polygon on an element face interior to
/// the body that the crack has not crossed yet.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// When the tip reaches it (s): the time of the cut that made it plus its
    /// distance from that cut's damage centre over the speed limit. The next cut
    /// through it waits for its distance to the next damage centre over the limit
    /// from here (METHOD.md section 5, "Crack speed").
    pub born: f64,
    /// Speed of the advance that made it (m/s): the path from its parent segment
    /// through the damage centre to it, over the time between the two births; 0
    /// for the segments of an initiation cut.
    pub speed: f64,
}

/// A crack: one connected surface of triangles.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Fastest advance of its front so far (m/s).
    pub max_tip_speed: f64,
    /// Sum of the distances its front advanced (m), over all advances.
    pub advance_length: f64,
    /// Sum of the times those advances took (s).
    pub advance_time: f64,
}

impl Crack {
    /// Mean speed of its front's advances (m/s): total distance over total time, 0
    /// before the first advance.
    pub fn mean_tip_speed(&self) -> f64 {
        if self.advance_time > 0.0 { self.advance_length / self.advance_time } else { 0.0 }
    }

    /// Speed of its tip now (m/s): the fastest advance among its active front
    /// segments (how fast the front reached where it is); 0 once it has stopped.
    pub fn tip_speed(&self) -> f64 {
        self.front.iter().filter(|s| s.active).map(|s| s.speed).fold(0.0, f64::max)
    }

    /// Total area of its triangles (reference, m^2).
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(triangle_area).sum()
    }
}

/// Distance (m) from point `p` to the segment `[a, b]`.
pub fn point_segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    use crate::math;
    let ab = math::sub(b, a);
    let l2 = math::dot(ab, ab);
    let t = if l2 > 0.0 { (math::dot(math::sub(p, a), ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    math::norm(math::sub(p, math::add(a, math::scale(ab, t))))
}

/// Area of a triangle (m^2).
pub fn triangle_area(t: &[Vec3; 3]) -> f64 {
    use crate::math;
    0.5 * math::norm(math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0])))
}

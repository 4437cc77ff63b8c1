//! The kink limit (METHOD.md section 5): a cut may turn away from the maximum
//! principal stress direction by at most `crack.max_kink_deg`.

use crate::math::{self, Vec3};

/// The cut normal `normal` (perpendicular to the front segment `along`) turned
/// about the segment so that it is at most `max_kink_deg` (degrees) from the
/// maximum principal direction of the Cauchy stress `sigma` (Voigt), mapped to
/// the reference configuration by the deformation gradient `f` and projected
/// perpendicular to the segment. Unchanged where no principal stress is
/// tensile, or where the stress direction lies along the segment.
pub(crate) fn limit_kink(normal: Vec3, along: Vec3, sigma: &[f64; 6], f: &math::Mat3, max_kink_deg: f64) -> Vec3 {
    let limit = max_kink_deg.to_radians();
    let (values, vecs) = math::symmetric_eigen(&math::sym_to_mat(sigma));
    if !(values[0] > 0.0) {
        return normal; // no tension to open a crack against: no direction to keep to
    }
    let s = math::scale(along, 1.0 / math::norm(along));
    let project = |v: Vec3| {
        let p = math::sub(v, math::scale(s, math::dot(v, s)));
        let l = math::norm(p);
        (l > 1e-9 * math::norm(v)).then(|| math::scale(p, 1.0 / l))
    };
    let (Some(mut m), Some(n)) = (project(math::mul_vec(&math::transpose(f), vecs[0])), project(normal)) else {
        return normal;
    };
    if math::dot(m, n) < 0.0 {
        m = math::scale(m, -1.0);
    }
    let angle = math::acos(math::dot(m, n).clamp(-1.0, 1.0));
    if angle <= limit {
        return normal;
    }
    let w = math::sub(n, math::scale(m, math::dot(n, m)));
    let w = math::scale(w, 1.0 / math::norm(w));
    math::add(math::scale(m, math::cos(limit)), math::scale(w, math::sin(limit)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniaxial tension along y: the principal direction is y.
    const SIGMA_Y: [f64; 6] = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];

    #[test]
    fn a_normal_within_the_limit_is_kept_and_one_beyond_is_turned_to_it() {
        let along = [0.0, 0.0, 1.0];
        let deg = |a: f64| [math::sin(a.to_radians()), math::cos(a.to_radians()), 0.0];
        assert_eq!(limit_kink(deg(20.0), along, &SIGMA_Y, &math::IDENTITY, 30.0), deg(20.0));
        let turned = limit_kink(deg(70.0), along, &SIGMA_Y, &math::IDENTITY, 30.0);
        let angle = math::acos(math::dot(turned, [0.0, 1.0, 0.0])).to_degrees();
        assert!((angle - 30.0).abs() < 1e-9, "{angle}");
        assert!(turned[0] > 0.0, "turned towards the side it came from: {turned:?}");
    }

    #[test]
    fn without_tension_the_normal_is_free() {
        let n = [1.0, 0.0, 0.0];
        assert_eq!(limit_kink(n, [0.0, 0.0, 1.0], &SIGMA_Y.map(|s| -s), &math::IDENTITY, 10.0), n);
    }
}

//! Small dense linear algebra on 3-vectors and 3x3 matrices, row-major `[[f64; 3]; 3]`.

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A 3x3 matrix, row-major: `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// The identity matrix.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `a * b + c` with two roundings, never fused into an FMA: the same bits on
/// every target, the desktop's x86-64-v3 (which has FMA) and the browser's
/// wasm32 (which has none) alike. The hot loops write their sums through it so
/// that the rule is visible where it matters.
#[inline(always)]
pub fn madd(a: f64, b: f64, c: f64) -> f64 {
    a * b + c
}

/// `1 / m` for a mass `m` (kg), 0 for a massless node (one no element or
/// particle gives mass, so no force moves it).
#[inline]
pub fn inverse_mass(m: f64) -> f64 {
    if m > 0.0 { 1.0 / m } else { 0.0 }
}

// Transcendental functions from the `libm` crate, a pure-Rust port of musl's:
// the same bits on every target. `f64::exp` and friends call the platform's
// libm instead (glibc on Linux, compiler-builtins' on wasm32), and those differ
// in the last bit now and then, which plasticity and crack decisions can
// amplify. `solver/clippy.toml` forbids the `f64` methods in the solver.

/// `e^x`, the same bits on every target.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// Natural logarithm, the same bits on every target.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Cube root, the same bits on every target.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// Sine of an angle in radians, the same bits on every target.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Cosine of an angle in radians, the same bits on every target.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// Arc cosine in radians, `[0, pi]`, the same bits on every target.
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// The angle of `(x, y)` in radians, `(-pi, pi]`, the same bits on every target.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `a - b`.
#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + b`.
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `s * a`.
#[inline]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product.
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Euclidean norm.
#[inline]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// Determinant.
#[inline]
pub fn det(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Inverse and determinant; `None` when the determinant is zero or not finite.
pub fn inverse(m: &Mat3) -> Option<(Mat3, f64)> {
    let d = det(m);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let inv_d = 1.0 / d;
    let c = [
        [
            m[1][1] * m[2][2] - m[1][2] * m[2][1],
            m[0][2] * m[2][1] - m[0][1] * m[2][2],
            m[0][1] * m[1][2] - m[0][2] * m[1][1],
        ],
        [
            m[1][2] * m[2][0] - m[1][0] * m[2][2],
            m[0][0] * m[2][2] - m[0][2] * m[2][0],
            m[0][2] * m[1][0] - m[0][0] * m[1][2],
        ],
        [
            m[1][0] * m[2][1] - m[1][1] * m[2][0],
            m[0][1] * m[2][0] - m[0][0] * m[2][1],
            m[0][0] * m[1][1] - m[0][1] * m[1][0],
        ],
    ];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = c[i][j] * inv_d;
        }
    }
    Some((r, d))
}

/// Matrix product `a b`.
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

/// Transpose.
pub fn transpose(a: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
    }
    r
}

/// Matrix-vector product `a v`.
pub fn mul_vec(a: &Mat3, v: Vec3) -> Vec3 {
    [dot(a[0], v), dot(a[1], v), dot(a[2], v)]
}

/// Symmetric tensor in Voigt order `[xx, yy, zz, xy, yz, zx]` to a full matrix.
pub fn sym_to_mat(s: &[f64; 6]) -> Mat3 {
    [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]]
}

/// Full matrix to Voigt order `[xx, yy, zz, xy, yz, zx]` (symmetric part).
pub fn mat_to_sym(m: &Mat3) -> [f64; 6] {
    [m[0][0], m[1][1], m[2][2], 0.5 * (m[0][1] + m[1][0]), 0.5 * (m[1][2] + m[2][1]), 0.5 * (m[2][0] + m[0][2])]
}

/// Von Mises equivalent of a symmetric stress in Voigt order.
pub fn von_mises(s: &[f64; 6]) -> f64 {
    let p = (s[0] + s[1] + s[2]) / 3.0;
    let (a, b, c) = (s[0] - p, s[1] - p, s[2] - p);
    (1.5 * (a * a + b * b + c * c + 2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]))).sqrt()
}

/// Rotation matrix about a unit axis by an angle (radians), Rodrigues' formula.
pub fn rotation(axis: Vec3, angle: f64) -> Mat3 {
    let n = scale(axis, 1.0 / norm(axis));
    let (s, c) = (sin(angle), cos(angle));
    let k = [[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]];
    let k2 = mul(&k, &k);
    let mut r = IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += s * k[i][j] + (1.0 - c) * k2[i][j];
        }
    }
    r
}

/// Eigen-decomposition of a symmetric 3x3 matrix (cyclic Jacobi): eigenvalues in
/// descending order and the matching unit eigenvectors (`vectors[k]` goes with
/// `values[k]`).
pub fn symmetric_eigen(m: &Mat3) -> ([f64; 3], [Vec3; 3]) {
    let mut a = *m;
    let mut v = IDENTITY;
    for _ in 0..50 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for k in 0..3 {
                let (vkp, vkq) = (v[k][p], v[k][q]);
                v[k][p] = c * vkp - s * vkq;
                v[k][q] = s * vkp + c * vkq;
            }
        }
    }
    let mut idx = [0, 1, 2];
    idx.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    (idx.map(|i| a[i][i]), idx.map(|i| [v[0][i], v[1][i], v[2][i]]))
}

/// A reproducible stream of numbers uniform in `[0, 1)` for tests (a 64-bit
/// linear congruential generator from `seed`).
#[cfg(test)]
pub(crate) fn test_uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity() {
        let m = [[2.0, 0.3, -0.1], [0.4, 1.5, 0.2], [-0.3, 0.1, 3.0]];
        let (inv, d) = inverse(&m).expect("invertible");
        assert!((d - det(&m)).abs() < 1e-15);
        let p = mul(&m, &inv);
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p[i][j] - e).abs() < 1e-14, "{p:?}");
            }
        }
    }

    #[test]
    fn rotation_is_orthogonal_with_unit_determinant() {
        let r = rotation([1.0, 2.0, 0.5], 0.7);
        let p = mul(&r, &transpose(&r));
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p[i][j] - e).abs() < 1e-14);
            }
        }
        assert!((det(&r) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn symmetric_eigen_recovers_a_rotated_diagonal_matrix() {
        let r = rotation([0.3, -1.0, 0.7], 0.9);
        let d = [[5.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 1.0]];
        let m = mul(&mul(&r, &d), &transpose(&r));
        let (values, vectors) = symmetric_eigen(&m);
        assert!((values[0] - 5.0).abs() < 1e-12 && (values[1] - 1.0).abs() < 1e-12 && (values[2] + 2.0).abs() < 1e-12);
        // The largest one's vector is the first column of r (up to sign).
        let e = [r[0][0], r[1][0], r[2][0]];
        assert!((dot(vectors[0], e).abs() - 1.0).abs() < 1e-12);
        for k in 0..3 {
            let mv = mul_vec(&m, vectors[k]);
            assert!(norm(sub(mv, scale(vectors[k], values[k]))) < 1e-11);
        }
    }

    #[test]
    fn von_mises_of_uniaxial_stress_is_the_stress() {
        assert!((von_mises(&[3.0, 0.0, 0.0, 0.0, 0.0, 0.0]) - 3.0).abs() < 1e-14);
        // Pure shear tau: sqrt(3) tau.
        assert!((von_mises(&[0.0, 0.0, 0.0, 2.0, 0.0, 0.0]) - 2.0 * 3f64.sqrt()).abs() < 1e-14);
    }
}

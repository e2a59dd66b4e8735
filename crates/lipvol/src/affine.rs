//! 3x3 matrix pieces for oblique grids (see [`crate::Grid`]): products, the inverse, and the
//! smallest singular value, all on `[[f64; 3]; 3]` stored row-major (`m[row][col]`).

pub type Mat3 = [[f64; 3]; 3];

pub fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `m v`.
#[inline]
pub fn mul(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// `m^T v`.
#[inline]
pub fn mul_transposed(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|c| m[0][c] * v[0] + m[1][c] * v[1] + m[2][c] * v[2])
}

pub fn determinant(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// `m^-1` by the adjugate, `None` when `m` is singular. The transpose when `m` is exactly a
/// signed permutation (so that `I^-1 = I` bit for bit).
pub fn inverse(m: &Mat3) -> Option<Mat3> {
    let det = determinant(m);
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let signed_permutation = m
        .iter()
        .flatten()
        .all(|&v| v == 0.0 || v == 1.0 || v == -1.0);
    if signed_permutation {
        let mut t = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                t[c][r] = m[r][c];
            }
        }
        return Some(t);
    }
    let cof =
        |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    // inv[r][c] = cofactor(c, r) / det.
    let inv = [
        [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
        [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
        [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
    ];
    Some(inv.map(|row| row.map(|v| v / det)))
}

/// The smallest singular value of `m`: the square root of the smallest eigenvalue of the
/// symmetric `m^T m`, by the trigonometric solution of its characteristic cubic. Exactly 1
/// when `m^T m = I` to rounding (orthonormal axes, the usual case), so that such grids keep
/// the axis-aligned bounds bit for bit.
pub fn smallest_singular_value(m: &Mat3) -> f64 {
    let mut g = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            g[r][c] = (0..3).map(|k| m[k][r] * m[k][c]).sum();
        }
    }
    let off = g[0][1] * g[0][1] + g[0][2] * g[0][2] + g[1][2] * g[1][2];
    let diag_dev = (0..3).map(|i| (g[i][i] - 1.0).abs()).fold(0.0, f64::max);
    if off < 1e-28 && diag_dev < 1e-14 {
        return 1.0;
    }
    // Eigenvalues of a symmetric 3x3 (Smith 1961): g = q I + p B, det(B) / 2 = cos(3 phi).
    let q = (g[0][0] + g[1][1] + g[2][2]) / 3.0;
    let p2 = (g[0][0] - q).powi(2) + (g[1][1] - q).powi(2) + (g[2][2] - q).powi(2) + 2.0 * off;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return q.max(0.0).sqrt();
    }
    let mut b = g;
    for i in 0..3 {
        b[i][i] -= q;
    }
    let b = b.map(|row| row.map(|v| v / p));
    let r = (determinant(&b) / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    smallest.max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_and_singular_values() {
        let m = [[2.0, 1.0, 0.0], [0.0, 1.0, 0.5], [0.3, 0.0, 1.0]];
        let inv = inverse(&m).unwrap();
        for r in 0..3 {
            for c in 0..3 {
                let v: f64 = (0..3).map(|k| m[r][k] * inv[k][c]).sum();
                assert!((v - if r == c { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // diag(3, 2, 0.5) rotated: singular values 3, 2, 0.5.
        let (c, s) = (0.6f64, 0.8f64);
        let rot = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let d = [[3.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 2.0]];
        let mut rd = [[0.0; 3]; 3];
        for r in 0..3 {
            for cc in 0..3 {
                rd[r][cc] = (0..3).map(|k| rot[r][k] * d[k][cc]).sum();
            }
        }
        assert!((smallest_singular_value(&rd) - 0.5).abs() < 1e-12);
        assert_eq!(smallest_singular_value(&rot), 1.0);
        assert!(inverse(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]).is_none());
    }
}

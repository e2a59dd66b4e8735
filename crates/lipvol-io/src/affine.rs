//! Splitting a file's 3x4 index-to-world affine into what a [`lipvol::Grid`] keeps, and the
//! frame changes between the RAS world of NIfTI and the LPS world of DICOM and ITK.

use std::path::Path;

use crate::error::IoError;

/// Relative size of an off-diagonal term still taken as zero (decimal rounding in headers).
const ALIGNED_TOLERANCE: f64 = 1e-9;

/// `(spacing, origin, direction)` of the affine `m` (`m[r][c]`, column 3 the origin): the
/// spacing is the length of each column, the direction the columns made unit, `None` when they
/// are the world axes. Zero or non-finite columns are refused, naming `what`.
pub(crate) type Parts = ([f64; 3], [f64; 3], Option<[[f64; 3]; 3]>);

pub(crate) fn split(path: &Path, m: &[[f64; 4]; 3], what: &str) -> Result<Parts, IoError> {
    let mut spacing = [0.0; 3];
    let mut dir = [[0.0; 3]; 3];
    for c in 0..3 {
        let col = [m[0][c], m[1][c], m[2][c]];
        let len = (col[0] * col[0] + col[1] * col[1] + col[2] * col[2]).sqrt();
        if !(len.is_finite() && len > 0.0) {
            return Err(IoError::format(
                path,
                format!("{what}: axis {c} has the step {col:?}, which is zero or not finite"),
            ));
        }
        spacing[c] = len;
        for r in 0..3 {
            dir[r][c] = col[r] / len;
        }
    }
    let origin = [m[0][3], m[1][3], m[2][3]];
    if origin.iter().any(|v| !v.is_finite()) {
        return Err(IoError::format(
            path,
            format!("{what}: the origin {origin:?} is not finite"),
        ));
    }
    let aligned = (0..3).all(|c| {
        (0..3).all(|r| {
            if r == c {
                dir[r][c] > 0.0
            } else {
                dir[r][c].abs() <= ALIGNED_TOLERANCE
            }
        })
    });
    Ok((spacing, origin, (!aligned).then_some(dir)))
}

/// `m` with its x and y rows negated: the same affine in the other of RAS and LPS.
pub(crate) fn flip_xy(mut m: [[f64; 4]; 3]) -> [[f64; 4]; 3] {
    for row in m.iter_mut().take(2) {
        for v in row.iter_mut() {
            *v = -*v;
        }
    }
    m
}

/// The 3x4 affine of a grid.
pub(crate) fn of_grid(g: &lipvol::Grid) -> [[f64; 4]; 3] {
    let a = g.affine();
    [a[0], a[1], a[2]]
}

/// The grid's affine in `want` (`"RAS"` or `"LPS"`) when it is in `have` (`None`: taken as
/// `want`, the file states nothing).
pub(crate) fn in_frame(g: &lipvol::Grid, have: Option<&str>, want: &str) -> [[f64; 4]; 3] {
    let m = of_grid(g);
    match have {
        Some(h) if h != want => flip_xy(m),
        _ => m,
    }
}

//! Lipschitz bounds and value range of one cell (NOTES.md section 2, paper eqs. 6-7).
//!
//! `df/du` is bilinear in `(v, w)`, so its extremes over the cell lie on the four x-edges:
//!
//! ```text
//! Lx = max_{b,c} |V[1,b,c] - V[0,b,c]|      (and likewise Ly, Lz)
//! ```
//!
//! These are *index-space* bounds: along an index-space direction `d'`,
//! `|d/dt f| <= |d'x| Lx + |d'y| Ly + |d'z| Lz` (the directional bound). In world units
//! `Gx = Lx / sx`, and the paper's isotropic bound is `L = sqrt(Gx^2 + Gy^2 + Gz^2)`,
//! which bounds `|grad f|` in the cell. A trilinear interpolant is a convex combination of
//! its corners, so `min(V) <= f <= max(V)` over the cell.

/// Bounds of one cell (or, after taking maxima, of a union of cells).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellBounds {
    pub min: f64,
    pub max: f64,
    /// Index-space per-axis bounds `(Lx, Ly, Lz)`: maxima of the edge differences.
    pub axis: [f64; 3],
}

impl CellBounds {
    /// Bounds from the 8 corners (indexed `a + 2b + 4c`).
    #[inline(always)]
    pub fn from_corners(v: &[f64; 8]) -> CellBounds {
        let mut min = v[0];
        let mut max = v[0];
        for &x in &v[1..] {
            min = min.min(x);
            max = max.max(x);
        }
        let m4 = |a: f64, b: f64, c: f64, d: f64| a.abs().max(b.abs()).max(c.abs()).max(d.abs());
        let lx = m4(v[1] - v[0], v[3] - v[2], v[5] - v[4], v[7] - v[6]);
        let ly = m4(v[2] - v[0], v[3] - v[1], v[6] - v[4], v[7] - v[5]);
        let lz = m4(v[4] - v[0], v[5] - v[1], v[6] - v[2], v[7] - v[3]);
        CellBounds {
            min,
            max,
            axis: [lx, ly, lz],
        }
    }

    /// Whether the surface `f = iso` may pass through the region (inclusive range test).
    #[inline(always)]
    pub fn may_contain(&self, iso: f64) -> bool {
        self.min <= iso && iso <= self.max
    }

    /// The paper's isotropic bound in world units, `sqrt(sum (L_a / s_a)^2)`.
    #[inline(always)]
    pub fn isotropic(&self, inv_spacing: [f64; 3]) -> f64 {
        isotropic_bound(self.axis, inv_spacing)
    }
}

/// `sqrt(sum (L_a * inv_s_a)^2)`: index-space per-axis bounds to a world gradient bound.
#[inline(always)]
pub fn isotropic_bound(axis: [f64; 3], inv_spacing: [f64; 3]) -> f64 {
    let gx = axis[0] * inv_spacing[0];
    let gy = axis[1] * inv_spacing[1];
    let gz = axis[2] * inv_spacing[2];
    (gx * gx + gy * gy + gz * gz).sqrt()
}

/// The directional bound `sum |d'_a| L_a` for an index-space direction's absolute values.
#[inline(always)]
pub fn directional_bound(axis: [f64; 3], abs_dir: [f64; 3]) -> f64 {
    abs_dir[0] * axis[0] + abs_dir[1] * axis[1] + abs_dir[2] * axis[2]
}

/// The smallest f32 that is `>= x` (bounds are rounded outward, never inward).
#[inline]
pub fn f32_up(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) < x { y.next_up() } else { y }
}

/// The largest f32 that is `<= x`.
#[inline]
pub fn f32_down(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) > x { y.next_down() } else { y }
}

/// Safe step length `|f - iso| / bound`: infinite where the bound is 0 (a constant region
/// never reaches `iso` unless it equals it), 0 where `f == iso`.
#[inline(always)]
pub fn safe_step(gap: f64, bound: f64) -> f64 {
    if gap == 0.0 {
        0.0
    } else if bound <= 0.0 {
        f64::INFINITY
    } else {
        gap / bound
    }
}

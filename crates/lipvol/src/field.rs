//! The continuous field: trilinear interpolation of the lattice (paper eq. 5).
//!
//! Positions here are in *index space*: the point `p = (x, y, z)` is the world point
//! `origin + (x*sx, y*sy, z*sz)`, so samples sit at integer coordinates and cell
//! `(i, j, k)` is the unit cube `[i, i+1] x [j, j+1] x [k, k+1]`. Inside that cell, with
//! `(u, v, w) = p - (i, j, k)`,
//!
//! ```text
//! f(u,v,w) = sum_{a,b,c in {0,1}} (1-u)^(1-a) u^a (1-v)^(1-b) v^b (1-w)^(1-c) w^c V[i+a, j+b, k+c]
//! ```
//!
//! Corners of a cell are returned as `[f64; 8]` indexed `a + 2b + 4c`.

use crate::volume::{Grid, Volume, Voxel};

/// A borrowed, typed view of a volume for the hot loops: the samples and the strides.
#[derive(Clone, Copy, Debug)]
pub struct Field<'a, T: Voxel> {
    samples: &'a [T],
    dims: [usize; 3],
    cells: [usize; 3],
    stride_y: usize,
    stride_z: usize,
    /// The spacing bounds divide by ([`Field::spacing`]).
    spacing: [f64; 3],
    /// The grid's own spacing, for gradients.
    axis_spacing: [f64; 3],
}

impl<'a, T: Voxel> Field<'a, T> {
    pub fn new(volume: &'a Volume<T>) -> Self {
        Self::from_parts(volume.grid(), volume.samples())
    }

    pub fn from_parts(grid: &Grid, samples: &'a [T]) -> Self {
        assert_eq!(samples.len(), grid.sample_count());
        let d = grid.dims;
        Field {
            samples,
            dims: d,
            cells: [d[0] - 1, d[1] - 1, d[2] - 1],
            stride_y: d[0],
            stride_z: d[0] * d[1],
            spacing: grid.bound_spacing(),
            axis_spacing: grid.spacing,
        }
    }

    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    pub fn cell_dims(&self) -> [usize; 3] {
        self.cells
    }

    /// The spacing that gradient bounds divide by ([`Grid::bound_spacing`]): the grid's
    /// spacing for orthonormal axes, shrunk for skewed ones so that the isotropic bounds
    /// built from it still bound the derivative along any unit world direction.
    pub fn spacing(&self) -> [f64; 3] {
        self.spacing
    }

    /// Sample `(i, j, k)`; indices must be inside the lattice.
    #[inline(always)]
    pub fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.samples[i + self.stride_y * j + self.stride_z * k].to_f64()
    }

    /// The samples of row `(j, k)`: `V[0..nx, j, k]`.
    #[inline]
    pub fn row(&self, j: usize, k: usize) -> &'a [T] {
        let start = self.stride_y * j + self.stride_z * k;
        &self.samples[start..start + self.dims[0]]
    }

    /// The 8 corner samples of cell `c` (each index `< dims - 1`), indexed `a + 2b + 4c`.
    #[inline(always)]
    pub fn corners(&self, c: [usize; 3]) -> [f64; 8] {
        debug_assert!(c[0] < self.cells[0] && c[1] < self.cells[1] && c[2] < self.cells[2]);
        let base = c[0] + self.stride_y * c[1] + self.stride_z * c[2];
        let (sy, sz) = (self.stride_y, self.stride_z);
        // One bounds check covers all eight reads: `base + sy + sz + 1` is the largest.
        let s = &self.samples[base..=base + sy + sz + 1];
        [
            s[0].to_f64(),
            s[1].to_f64(),
            s[sy].to_f64(),
            s[sy + 1].to_f64(),
            s[sz].to_f64(),
            s[sz + 1].to_f64(),
            s[sy + sz].to_f64(),
            s[sy + sz + 1].to_f64(),
        ]
    }

    /// The cell holding index-space point `p`, clamped to the lattice (a point on the far
    /// face of the volume belongs to the last cell).
    #[inline]
    pub fn cell_of(&self, p: [f64; 3]) -> [usize; 3] {
        cell_holding(p, self.cells)
    }

    /// Field value at index-space point `p` (clamped into the volume).
    pub fn value(&self, p: [f64; 3]) -> f64 {
        let c = self.cell_of(p);
        let local = local_coords(p, c);
        trilinear(&self.corners(c), local)
    }

    /// Exact gradient of the trilinear interpolant in index units (`df/dx` per cell),
    /// evaluated in the cell holding `p`. Not continuous across cell faces.
    pub fn analytic_gradient(&self, p: [f64; 3]) -> [f64; 3] {
        let c = self.cell_of(p);
        trilinear_gradient(&self.corners(c), local_coords(p, c))
    }

    /// Central-difference gradient at sample `(i, j, k)` in world units per unit of distance
    /// along each index axis (one-sided at the volume's faces); the world gradient for
    /// axis-aligned grids, else through [`Grid::gradient_to_world`].
    #[inline]
    pub fn sample_gradient(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        sample_gradient_of(
            |i, j, k| self.at(i, j, k),
            self.dims,
            self.axis_spacing,
            [i, j, k],
        )
    }

    /// The shading gradient: central-difference gradients at the 8 corners of the cell
    /// holding `p`, trilinearly interpolated, per index axis as in [`Field::sample_gradient`]. Smooth across faces, unlike
    /// [`Field::analytic_gradient`].
    pub fn smooth_gradient(&self, p: [f64; 3]) -> [f64; 3] {
        let c = cell_holding(p, self.cells);
        let d = self.dims;
        if (0..3).all(|a| c[a] >= 1 && c[a] + 3 <= d[a]) {
            self.smooth_gradient_inside(p, c)
        } else {
            smooth_gradient_of(|i, j, k| self.at(i, j, k), self.dims, self.axis_spacing, p)
        }
    }

    /// [`smooth_gradient_of`] for a cell `c` whose corners all have both neighbours along
    /// every axis (`1 <= c` and `c + 2 <= n - 1`; every primary hit of a surface inside
    /// the volume, not on its outer cells): the same numbers, bit for bit, from the cell's
    /// 4 x 4 x 4 block of samples read as 16 rows of 4, instead of 48 clamped look-ups
    /// through a closure.
    ///
    /// Why bit for bit: there the one-sided clamps of [`sample_gradient_of`] never bite, so
    /// each corner's difference is `V[i + e_k] - V[i - e_k]` over `(2 as f64) * s_k` — the
    /// same operands and operations — and the corner weights and the sum over the eight
    /// corners are formed in the same order (Rust contracts nothing into fused
    /// multiply-adds). Tested against the general path on every cell, outer ones included.
    #[inline]
    fn smooth_gradient_inside(&self, p: [f64; 3], c: [usize; 3]) -> [f64; 3] {
        let [u, v, w] = local_coords(p, c);
        let (sy, sz) = (self.stride_y, self.stride_z);
        // The 4 x 4 x 4 block of samples around the cell, from sample `c - 1`, as 16 rows
        // of 4 (one bounds check a row), `b[x + 4 y + 16 z]`.
        let mut b = [0.0f64; 64];
        for z in 0..4 {
            for y in 0..4 {
                let start = (c[0] - 1) + sy * (c[1] + y - 1) + sz * (c[2] + z - 1);
                let row = &self.samples[start..start + 4];
                for x in 0..4 {
                    b[x + 4 * y + 16 * z] = row[x].to_f64();
                }
            }
        }
        let strides = [1, 4, 16];
        let den = [
            2.0 * self.axis_spacing[0],
            2.0 * self.axis_spacing[1],
            2.0 * self.axis_spacing[2],
        ];
        let mut g = [0.0; 3];
        for corner in 0..8 {
            let (a, bb, cc) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            let wt = (if a == 1 { u } else { 1.0 - u })
                * (if bb == 1 { v } else { 1.0 - v })
                * (if cc == 1 { w } else { 1.0 - w });
            let i = (1 + a) + 4 * (1 + bb) + 16 * (1 + cc);
            for k in 0..3 {
                let gs = (b[i + strides[k]] - b[i - strides[k]]) / den[k];
                g[k] += wt * gs;
            }
        }
        g
    }
}

/// The cell holding index-space point `p` on a lattice of `cells` cells per axis, clamped
/// into it ([`Field::cell_of`]).
#[inline]
pub fn cell_holding(p: [f64; 3], cells: [usize; 3]) -> [usize; 3] {
    let mut c = [0usize; 3];
    for a in 0..3 {
        let f = p[a].floor();
        c[a] = if f <= 0.0 {
            0
        } else {
            (f as usize).min(cells[a] - 1)
        };
    }
    c
}

/// [`Field::sample_gradient`] over any reader `at` of a lattice of `dims` samples (a block
/// of a larger volume reads its own part of the whole lattice, [`crate::window`]).
#[inline]
pub fn sample_gradient_of(
    at: impl Fn(usize, usize, usize) -> f64,
    dims: [usize; 3],
    axis_spacing: [f64; 3],
    idx: [usize; 3],
) -> [f64; 3] {
    let mut g = [0.0; 3];
    for a in 0..3 {
        let n = dims[a];
        let (lo, hi) = (idx[a].saturating_sub(1), (idx[a] + 1).min(n - 1));
        let mut plo = idx;
        let mut phi = idx;
        plo[a] = lo;
        phi[a] = hi;
        let diff = at(phi[0], phi[1], phi[2]) - at(plo[0], plo[1], plo[2]);
        g[a] = diff / ((hi - lo) as f64 * axis_spacing[a]);
    }
    g
}

/// [`Field::smooth_gradient`] over any reader `at` of a lattice of `dims` samples.
pub fn smooth_gradient_of(
    at: impl Fn(usize, usize, usize) -> f64,
    dims: [usize; 3],
    axis_spacing: [f64; 3],
    p: [f64; 3],
) -> [f64; 3] {
    let c = cell_holding(p, [dims[0] - 1, dims[1] - 1, dims[2] - 1]);
    let [u, v, w] = local_coords(p, c);
    let mut g = [0.0; 3];
    for corner in 0..8 {
        let (a, b, cc) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        let wt = (if a == 1 { u } else { 1.0 - u })
            * (if b == 1 { v } else { 1.0 - v })
            * (if cc == 1 { w } else { 1.0 - w });
        let gs = sample_gradient_of(&at, dims, axis_spacing, [c[0] + a, c[1] + b, c[2] + cc]);
        for k in 0..3 {
            g[k] += wt * gs[k];
        }
    }
    g
}

/// `p - c`: coordinates of `p` local to cell `c` (in `[0,1]` when `p` is inside it).
#[inline(always)]
pub fn local_coords(p: [f64; 3], c: [usize; 3]) -> [f64; 3] {
    [p[0] - c[0] as f64, p[1] - c[1] as f64, p[2] - c[2] as f64]
}

/// Trilinear interpolation of corners `v` (indexed `a + 2b + 4c`) at local `(u, v, w)`.
#[inline(always)]
pub fn trilinear(v: &[f64; 8], [u, vv, w]: [f64; 3]) -> f64 {
    let x00 = v[0] + u * (v[1] - v[0]);
    let x10 = v[2] + u * (v[3] - v[2]);
    let x01 = v[4] + u * (v[5] - v[4]);
    let x11 = v[6] + u * (v[7] - v[6]);
    let y0 = x00 + vv * (x10 - x00);
    let y1 = x01 + vv * (x11 - x01);
    y0 + w * (y1 - y0)
}

/// Gradient of [`trilinear`] with respect to `(u, v, w)`.
pub fn trilinear_gradient(v: &[f64; 8], [u, vv, w]: [f64; 3]) -> [f64; 3] {
    let lerp = |a: f64, b: f64, t: f64| a + t * (b - a);
    // d/du: differences along x, interpolated in v and w.
    let dx = [v[1] - v[0], v[3] - v[2], v[5] - v[4], v[7] - v[6]];
    let du = lerp(lerp(dx[0], dx[1], vv), lerp(dx[2], dx[3], vv), w);
    let dy = [v[2] - v[0], v[3] - v[1], v[6] - v[4], v[7] - v[5]];
    let dv = lerp(lerp(dy[0], dy[1], u), lerp(dy[2], dy[3], u), w);
    let dz = [v[4] - v[0], v[5] - v[1], v[6] - v[2], v[7] - v[3]];
    let dw = lerp(lerp(dz[0], dz[1], u), lerp(dz[2], dz[3], u), vv);
    [du, dv, dw]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Volume;
    use proptest::prelude::*;

    proptest! {
        /// The interior shortcut of `smooth_gradient` equals the general clamped path bit
        /// for bit, on points all over the volume (outer cells, faces and corners
        /// included), for anisotropic spacing.
        #[test]
        fn smooth_gradient_inside_equals_the_general_path(
            dims in (4usize..9, 4usize..9, 4usize..9),
            seed in any::<u64>(),
            spacing in (0.3f64..3.0, 0.3f64..3.0, 0.3f64..3.0),
            points in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 40),
        ) {
            let dims = [dims.0, dims.1, dims.2];
            let n = dims[0] * dims[1] * dims[2];
            let mut x = seed | 1;
            let samples: Vec<u16> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x % 1000) as u16
                })
                .collect();
            let grid = Grid::new(dims, [spacing.0, spacing.1, spacing.2], [0.0; 3]).unwrap();
            let vol = Volume::new(grid, samples).unwrap();
            let f = Field::new(&vol);
            let mut pts: Vec<[f64; 3]> = points
                .iter()
                .map(|&(a, b, c)| {
                    let s = |t: f64, k: usize| t * (dims[k] - 1) as f64;
                    [s(a, 0), s(b, 1), s(c, 2)]
                })
                .collect();
            // Integer points: samples, faces between the inner and the outer cells.
            pts.push([1.0, 1.0, 1.0]);
            pts.push([(dims[0] - 2) as f64, (dims[1] - 2) as f64, (dims[2] - 2) as f64]);
            pts.push([(dims[0] - 3) as f64, 2.0, 1.5]);
            for p in pts {
                let fast = f.smooth_gradient(p);
                let general = smooth_gradient_of(|i, j, k| f.at(i, j, k), f.dims, f.axis_spacing, p);
                for k in 0..3 {
                    prop_assert_eq!(fast[k].to_bits(), general[k].to_bits(), "p = {:?}", p);
                }
            }
        }
    }
}

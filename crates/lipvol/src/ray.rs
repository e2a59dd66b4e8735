//! Rays in world space, and their form in the volume's index space, clipped to its box.
//!
//! A world ray `x(t) = o + t d` has a unit direction `d`, so `t` is world distance. In index
//! space (see [`crate::field`]) the same ray is `p(t) = o' + t d'` with
//! `o' = S^-1 D^-1 (o - origin)` and `d' = S^-1 D^-1 d` (the inverse of the grid's affine,
//! [`Grid`]; per axis `(o - origin) / s` and `d / s` when `D = I`): the map is affine, so
//! `p(t)` is the index point of `x(t)` for every `t`, the parameter is unchanged, and every
//! method reports world distances while walking integer cell boundaries.

use crate::affine::mul;
use crate::volume::Grid;

/// A world-space ray with a unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: [f64; 3],
    pub dir: [f64; 3],
}

impl Ray {
    /// A ray through `origin` along `dir` (normalised here). `None` if `dir` has zero or
    /// non-finite length or `origin` is not finite.
    pub fn new(origin: [f64; 3], dir: [f64; 3]) -> Option<Ray> {
        let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        if !(len.is_finite() && len > 0.0) || origin.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some(Ray {
            origin,
            dir: [dir[0] / len, dir[1] / len, dir[2] / len],
        })
    }

    pub fn at(&self, t: f64) -> [f64; 3] {
        [
            self.origin[0] + t * self.dir[0],
            self.origin[1] + t * self.dir[1],
            self.origin[2] + t * self.dir[2],
        ]
    }
}

/// A ray in index space, clipped to the volume box `[0, n-1]^3`, ready for traversal.
#[derive(Clone, Copy, Debug)]
pub struct IndexRay {
    /// Index-space origin `o'`.
    pub o: [f64; 3],
    /// Index-space direction `d'` (cells per unit of world distance, per axis).
    pub d: [f64; 3],
    /// `1 / d'` per axis (infinite on axes the ray does not move along).
    pub inv_d: [f64; 3],
    /// `|d'|` per axis, for directional bounds.
    pub abs_d: [f64; 3],
    /// Parameter where the ray enters the box (`>= 0`: rays start at their origin).
    pub t_min: f64,
    /// Parameter where the ray leaves the box.
    pub t_max: f64,
    /// Length of `d'`: cells of index-space distance per unit of `t`.
    pub cells_per_t: f64,
}

impl IndexRay {
    /// Transforms and clips `ray` to the grid's box. `None` when the ray misses the box.
    #[inline]
    pub fn new(grid: &Grid, ray: &Ray) -> Option<IndexRay> {
        let aligned = grid.is_axis_aligned();
        let o = IndexRay::origin_in(grid, aligned, ray.origin);
        IndexRay::from_origin_in(grid, aligned, o, ray.dir)
    }

    /// The index point `o' = S^-1 D^-1 (origin - grid origin)` of a world origin, as
    /// [`IndexRay::new`] computes it: rays that share an origin (a perspective camera's)
    /// can share it ([`IndexRay::from_index_origin`]).
    #[inline(always)]
    pub fn index_origin(grid: &Grid, origin: [f64; 3]) -> [f64; 3] {
        IndexRay::origin_in(grid, grid.is_axis_aligned(), origin)
    }

    /// [`IndexRay::index_origin`] with `grid.is_axis_aligned()` given.
    #[inline(always)]
    fn origin_in(grid: &Grid, aligned: bool, origin: [f64; 3]) -> [f64; 3] {
        // D^-1 first, then S^-1: for D = I the product is exact, so axis-aligned grids see
        // the same bits as a plain per-axis division.
        let rel = [0, 1, 2].map(|a| origin[a] - grid.origin[a]);
        let rel = if aligned {
            rel
        } else {
            mul(grid.inverse_direction(), rel)
        };
        [0, 1, 2].map(|a| rel[a] / grid.spacing[a])
    }

    /// [`IndexRay::new`] of the ray from the world origin whose index point is `o` (its
    /// [`IndexRay::index_origin`]) along the unit world direction `dir`: the same bits,
    /// since `new` is exactly this after computing `o`.
    #[inline(always)]
    pub fn from_index_origin(grid: &Grid, o: [f64; 3], dir: [f64; 3]) -> Option<IndexRay> {
        IndexRay::from_origin_in(grid, grid.is_axis_aligned(), o, dir)
    }

    /// The index-space direction `d' = S^-1 D^-1 dir` of a world direction: what the rays
    /// of [`IndexRay::new`] carry, except that they flush a subnormal component to 0.
    #[inline(always)]
    pub fn index_direction(grid: &Grid, dir: [f64; 3]) -> [f64; 3] {
        IndexRay::direction_in(grid, grid.is_axis_aligned(), dir)
    }

    /// [`IndexRay::index_direction`] with `grid.is_axis_aligned()` given.
    #[inline(always)]
    fn direction_in(grid: &Grid, aligned: bool, dir: [f64; 3]) -> [f64; 3] {
        let dir = if aligned {
            dir
        } else {
            mul(grid.inverse_direction(), dir)
        };
        [0, 1, 2].map(|a| dir[a] / grid.spacing[a])
    }

    /// [`IndexRay::from_index_origin`] with `grid.is_axis_aligned()` given.
    #[inline(always)]
    fn from_origin_in(grid: &Grid, aligned: bool, o: [f64; 3], dir: [f64; 3]) -> Option<IndexRay> {
        let mut d = [0.0; 3];
        let mut inv_d = [0.0; 3];
        let mut abs_d = [0.0; 3];
        let mut t_min: f64 = 0.0;
        let mut t_max = f64::INFINITY;
        let dir = IndexRay::direction_in(grid, aligned, dir);
        for a in 0..3 {
            d[a] = dir[a];
            if !(1.0 / d[a]).is_finite() {
                // A subnormal component moves the ray by far less than one ulp of any cell
                // coordinate over the whole volume; treat it as 0 so that `0 * inf` never
                // turns a slab bound into NaN.
                d[a] = 0.0;
            }
            inv_d[a] = 1.0 / d[a];
            abs_d[a] = d[a].abs();
            let hi = (grid.dims[a] - 1) as f64;
            if d[a] == 0.0 {
                if o[a] < 0.0 || o[a] > hi {
                    return None;
                }
            } else {
                let t0 = (0.0 - o[a]) * inv_d[a];
                let t1 = (hi - o[a]) * inv_d[a];
                let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
                t_min = t_min.max(near);
                t_max = t_max.min(far);
            }
        }
        if t_min > t_max || !t_max.is_finite() {
            return None;
        }
        let cells_per_t = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        Some(IndexRay {
            o,
            d,
            inv_d,
            abs_d,
            t_min,
            t_max,
            cells_per_t,
        })
    }

    /// The same ray with its interval cut to `[t0, t1]` (a culling interval, see
    /// [`crate::cull`]); `None` when nothing is left.
    #[inline]
    pub fn narrowed(mut self, t0: f64, t1: f64) -> Option<IndexRay> {
        self.t_min = self.t_min.max(t0);
        self.t_max = self.t_max.min(t1);
        (self.t_min <= self.t_max).then_some(self)
    }

    /// Index-space point at parameter `t`.
    #[inline(always)]
    pub fn at(&self, t: f64) -> [f64; 3] {
        [
            self.o[0] + t * self.d[0],
            self.o[1] + t * self.d[1],
            self.o[2] + t * self.d[2],
        ]
    }

    /// The cell holding `p(t)` for a ray moving along `d'`: on a boundary, the cell the
    /// ray is entering (so that a ray never sticks on a face), clamped into the grid.
    #[inline]
    pub fn cell_at(&self, t: f64, cell_dims: [usize; 3]) -> [i64; 3] {
        let p = self.at(t);
        let mut c = [0i64; 3];
        for a in 0..3 {
            let v = if self.d[a] < 0.0 {
                p[a].ceil() - 1.0
            } else {
                p[a].floor()
            };
            c[a] = (v.max(0.0) as i64).min(cell_dims[a] as i64 - 1);
        }
        c
    }

    /// The ray parameter where it crosses the far face of the cell slab `[lo, hi)` along
    /// `axis` (the face it is moving towards); +inf on an axis it does not move along.
    /// The same arithmetic as the far end in [`IndexRay::box_interval`].
    #[inline(always)]
    pub fn far_face(&self, axis: usize, lo: i64, hi: i64) -> f64 {
        let a = axis;
        if self.d[a] > 0.0 {
            (hi as f64 - self.o[a]) * self.inv_d[a]
        } else if self.d[a] < 0.0 {
            (lo as f64 - self.o[a]) * self.inv_d[a]
        } else {
            f64::INFINITY
        }
    }

    /// The end of [`IndexRay::box_interval`] alone: where the ray leaves the box of cells
    /// `lo..hi`, or the volume if sooner.
    #[inline(always)]
    pub fn box_exit(&self, lo: [i64; 3], hi: [i64; 3]) -> f64 {
        self.far_face(0, lo[0], hi[0])
            .min(self.far_face(1, lo[1], hi[1]))
            .min(self.far_face(2, lo[2], hi[2]))
            .min(self.t_max)
    }

    /// The cell coordinate along `axis` of `p(t)` for a ray moving along `d'` (on a
    /// boundary, the cell being entered), clamped to `[lo, hi)`.
    #[inline(always)]
    pub fn cell_coord_at(&self, axis: usize, t: f64, lo: i64, hi: i64) -> i64 {
        let p = self.o[axis] + t * self.d[axis];
        let v = if self.d[axis] < 0.0 {
            p.ceil() - 1.0
        } else {
            p.floor()
        };
        (v as i64).clamp(lo, hi - 1)
    }

    /// Parameter interval `[t_in, t_out]` of the ray inside the box of cells
    /// `lo..hi` (exclusive `hi`) per axis, clipped to `[t_min, t_max]`.
    /// This single formula is used for every cell test and node exit, so that every
    /// method sees the same segment for the same cell.
    #[inline(always)]
    pub fn box_interval(&self, lo: [i64; 3], hi: [i64; 3]) -> (f64, f64) {
        let mut t_in = self.t_min;
        let mut t_out = self.t_max;
        for a in 0..3 {
            if self.d[a] != 0.0 {
                let t0 = (lo[a] as f64 - self.o[a]) * self.inv_d[a];
                let t1 = (hi[a] as f64 - self.o[a]) * self.inv_d[a];
                let (near, far) = if self.d[a] > 0.0 { (t0, t1) } else { (t1, t0) };
                t_in = t_in.max(near);
                t_out = t_out.min(far);
            }
        }
        (t_in, t_out)
    }
}

//! The walker: a ray's position as a parameter `t` plus the integer cell that holds it.
//!
//! This is the one piece every traversal moves with (in the manner of OpenVDB's DDA and
//! hierarchical DDA). Its state is private: a method reads [`Walker::t`] and
//! [`Walker::cell`] and moves it only through the four moves below, so the invariants hold
//! for every method alike:
//!
//! - the cell holds `p(t)`; on a face it is the cell the ray enters next (NOTES.md section
//!   5), so a ray never sticks on a boundary and never visits a cell twice;
//! - `t` never decreases and the cell never moves backwards along the ray.
//!
//! The cell is kept as integers, never re-derived by rounding a point alone, because a
//! point that lands exactly on a face must belong to the cell being entered: leaving a box
//! moves the exit axes past it by integer arithmetic.
//!
//! **One boundary rule.** [`Walker::leave_box`] leaves any box of cells `lo..hi` that holds
//! the current cell: the axes whose face is hit first step past the box, the other axes
//! follow the exit point, kept inside the box and never behind the old cell. Leaving an
//! octree node ([`Walker::leave_node`]) and `distance`'s leaps over unaligned empty boxes
//! are both this rule.
//!
//! A *node of shift `s`* is the box of cells `(c >> s) << s .. ((c >> s) + 1) << s`, clipped
//! to the grid: shift 0 is the cell itself, shift `m` a level-`m` octree node.

use crate::ray::IndexRay;

#[derive(Clone, Copy, Debug)]
pub struct Walker {
    t: f64,
    cell: [i64; 3],
    cell_dims: [i64; 3],
}

impl Walker {
    /// A walker at the ray's entry into the volume.
    #[inline]
    pub fn start(ray: &IndexRay, cell_dims: [usize; 3]) -> Walker {
        Walker::start_at(ray, ray.t_min, cell_dims)
    }

    /// A walker at parameter `t` (clamped into `[t_min, t_max]`): the cell holding `p(t)`,
    /// on a face the one being entered.
    #[inline]
    pub fn start_at(ray: &IndexRay, t: f64, cell_dims: [usize; 3]) -> Walker {
        let t = t.clamp(ray.t_min, ray.t_max);
        Walker {
            t,
            cell: ray.cell_at(t, cell_dims),
            cell_dims: [
                cell_dims[0] as i64,
                cell_dims[1] as i64,
                cell_dims[2] as i64,
            ],
        }
    }

    /// A walker at parameter `t` (clamped into `[t_min, t_max]`) whose cell is kept inside
    /// the box of cells `lo..hi` (the part of a larger grid one block owns, see
    /// [`crate::window`]): the cell holding `p(t)` by [`IndexRay::cell_at`]'s rule on the
    /// whole grid of `cell_dims` cells, clamped into the box, so that a point rounded just
    /// outside the face the ray enters through still starts in the cell it enters.
    #[inline]
    pub fn start_in(
        ray: &IndexRay,
        t: f64,
        lo: [i64; 3],
        hi: [i64; 3],
        cell_dims: [usize; 3],
    ) -> Walker {
        let mut w = Walker::start_at(ray, t, cell_dims);
        for a in 0..3 {
            w.cell[a] = w.cell[a].clamp(lo[a], hi[a] - 1);
        }
        w
    }

    /// Current ray parameter.
    #[inline(always)]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The cell holding `p(t)` (on a face: the one being entered).
    #[inline(always)]
    pub fn cell(&self) -> [i64; 3] {
        self.cell
    }

    #[inline(always)]
    pub fn cell_usize(&self) -> [usize; 3] {
        [
            self.cell[0] as usize,
            self.cell[1] as usize,
            self.cell[2] as usize,
        ]
    }

    /// Cells per axis of the grid the walker moves in.
    #[inline(always)]
    pub fn cell_dims(&self) -> [usize; 3] {
        let d = self.cell_dims;
        [d[0] as usize, d[1] as usize, d[2] as usize]
    }

    /// Cell box `[lo, hi)` of the node of shift `s` holding the current cell.
    #[inline(always)]
    pub fn node_box(&self, s: u32) -> ([i64; 3], [i64; 3]) {
        let mut lo = [0; 3];
        let mut hi = [0; 3];
        for a in 0..3 {
            lo[a] = (self.cell[a] >> s) << s;
            hi[a] = (lo[a] + (1 << s)).min(self.cell_dims[a]);
        }
        (lo, hi)
    }

    /// Ray parameter where the ray leaves the node of shift `s` (or the volume, if sooner).
    #[inline(always)]
    pub fn node_exit(&self, ray: &IndexRay, s: u32) -> f64 {
        let (lo, hi) = self.node_box(s);
        ray.box_exit(lo, hi)
    }

    /// Moves to `t_new`, which lies inside the node of shift `s` holding the current cell
    /// (or on its boundary). The new cell comes from the point, kept inside that node and
    /// never behind the old cell along the ray.
    #[inline]
    pub fn advance_within(&mut self, ray: &IndexRay, t_new: f64, s: u32) {
        let (lo, hi) = self.node_box(s);
        let c = ray.cell_at(t_new, self.cell_dims());
        for a in 0..3 {
            self.cell[a] = monotone(ray.d[a], self.cell[a], c[a]).clamp(lo[a], hi[a] - 1);
        }
        self.t = self.t.max(t_new);
    }

    /// Moves anywhere ahead along the ray (for global-bound steps). Returns `false`, and
    /// does not move, when `t_new` is at or past the volume's exit.
    #[inline]
    pub fn advance_to(&mut self, ray: &IndexRay, t_new: f64) -> bool {
        if t_new >= ray.t_max {
            return false;
        }
        let c = ray.cell_at(t_new, self.cell_dims());
        for a in 0..3 {
            self.cell[a] = monotone(ray.d[a], self.cell[a], c[a]);
        }
        self.t = self.t.max(t_new);
        true
    }

    /// Moves to the ray's exit from the volume, `t_max`, in the cell holding it.
    #[inline]
    pub fn advance_to_exit(&mut self, ray: &IndexRay) {
        self.t = ray.t_max;
        self.cell = ray.cell_at(ray.t_max, self.cell_dims());
    }

    /// Moves to where the ray leaves the node of shift `s`: [`Walker::leave_box`] of
    /// [`Walker::node_box`]. Returns `false` when that exit is the ray's exit from the volume.
    #[inline]
    pub fn leave_node(&mut self, ray: &IndexRay, s: u32) -> bool {
        let (lo, hi) = self.node_box(s);
        self.leave_box(ray, lo, hi)
    }

    /// Moves to where the ray leaves the box of cells `lo..hi`, which holds the current
    /// cell: the axes whose face is hit step past the box, the others follow the point
    /// (inside the box's extent, never backwards; an axis one cell wide stays). Returns
    /// `false`, and does not move, when that exit is the ray's exit from the volume.
    #[inline]
    pub fn leave_box(&mut self, ray: &IndexRay, lo: [i64; 3], hi: [i64; 3]) -> bool {
        let axis_t = [
            ray.far_face(0, lo[0], hi[0]),
            ray.far_face(1, lo[1], hi[1]),
            ray.far_face(2, lo[2], hi[2]),
        ];
        let t_exit = axis_t[0].min(axis_t[1]).min(axis_t[2]);
        if t_exit >= ray.t_max {
            return false;
        }
        let mut cell = self.cell;
        for a in 0..3 {
            if axis_t[a] == t_exit {
                cell[a] = if ray.d[a] > 0.0 { hi[a] } else { lo[a] - 1 };
                if cell[a] < 0 || cell[a] >= self.cell_dims[a] {
                    return false;
                }
            } else if hi[a] - lo[a] > 1 && ray.d[a] != 0.0 {
                let c = ray.cell_coord_at(a, t_exit, lo[a], hi[a]);
                cell[a] = monotone(ray.d[a], cell[a], c);
            }
        }
        self.cell = cell;
        self.t = self.t.max(t_exit);
        true
    }
}

/// `new` along an axis the ray moves along, but never behind `old`.
#[inline(always)]
fn monotone(d: f64, old: i64, new: i64) -> i64 {
    if d > 0.0 {
        old.max(new)
    } else if d < 0.0 {
        old.min(new)
    } else {
        old
    }
}

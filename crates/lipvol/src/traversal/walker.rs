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

    /// Moves to where the ray leaves the current cell: exactly [`Walker::leave_node`] with
    /// shift 0 (`leave_box` of the box `c..c + 1`), written for the one-cell box so that the
    /// hot cell steps of `lipschitz+` are inlined and branch-light.
    ///
    /// Why it is the same move, bit for bit: for the box `c..c + 1` (inside the grid, so
    /// `node_box(0)`'s clip to the grid does not bite), `leave_box` computes each axis's
    /// far face with [`IndexRay::far_face`] (`(c + 1 - o) / d` or `(c - o) / d` through
    /// `inv_d`, the same expression here), takes the same minimum in the same order, and
    /// moves only the exit axes (every box axis is one cell wide, so its "follow the
    /// point" branch never runs); an exit axis leaving the grid refuses the move in both.
    /// Tested against `leave_node(ray, 0)` on random rays and cells, faces included.
    #[inline(always)]
    pub fn leave_cell(&mut self, ray: &IndexRay) -> bool {
        let c = self.cell;
        let axis_t = [
            ray.far_face(0, c[0], c[0] + 1),
            ray.far_face(1, c[1], c[1] + 1),
            ray.far_face(2, c[2], c[2] + 1),
        ];
        let t_exit = axis_t[0].min(axis_t[1]).min(axis_t[2]);
        if t_exit >= ray.t_max {
            return false;
        }
        let mut cell = c;
        let mut inside = true;
        for a in 0..3 {
            // Branch-free over the axes: which axes exit is data-dependent (unpredictable),
            // the ray's direction signs are not.
            let step = (axis_t[a] == t_exit) as i64;
            let next = if ray.d[a] > 0.0 {
                c[a] + step
            } else {
                c[a] - step
            };
            inside &= next >= 0 && next < self.cell_dims[a];
            cell[a] = next;
        }
        if !inside {
            return false;
        }
        self.cell = cell;
        self.t = self.t.max(t_exit);
        true
    }

    /// Moves to where the ray leaves the cube of nodes of shift `s` within `r` nodes of
    /// the current cell's node (Chebyshev), clipped to the grid: exactly [`Walker::leave_box`]
    /// of the box `lo = ((n - r) << s).max(0)`, `hi = ((n + r + 1) << s).min(dims)` per axis
    /// (`n = c >> s`; `LeapMap::empty_box` of `D = r + 1`), written for that box.
    ///
    /// Why it is the same move, bit for bit: per axis only the far face along the ray is
    /// formed (`hi` moving up, `lo` moving down; `leave_box`'s `far_face` reads no other),
    /// with the same expression, and the minimum is taken in the same order. An exit axis
    /// steps to `hi` or `lo - 1` and refuses a cell outside the grid as there. A non-exit
    /// axis that moves follows the point: `leave_box` takes `clamp(v, lo, hi - 1)` and then
    /// the monotone `max(old, .)` (moving up); since `lo <= old <= hi - 1`,
    /// `max(old, clamp(v, lo, hi - 1)) = max(old, min(v, hi - 1))`, so the near clamp is
    /// dropped (mirrored moving down: `min(old, max(v, lo))`). A one-cell-wide axis
    /// (`hi - lo = 1`, where `leave_box` keeps the cell) gives `old` the same way, since then
    /// `old = lo = hi - 1`. Tested against `leave_box` on random rays, cells and radii.
    #[inline(always)]
    pub fn leave_node_cube(&mut self, ray: &IndexRay, s: u32, r: i64) -> bool {
        let mut far = [0i64; 3];
        let mut axis_t = [f64::INFINITY; 3];
        for a in 0..3 {
            let n = self.cell[a] >> s;
            if ray.d[a] > 0.0 {
                far[a] = ((n + r + 1) << s).min(self.cell_dims[a]);
                axis_t[a] = (far[a] as f64 - ray.o[a]) * ray.inv_d[a];
            } else if ray.d[a] < 0.0 {
                far[a] = ((n - r) << s).max(0);
                axis_t[a] = (far[a] as f64 - ray.o[a]) * ray.inv_d[a];
            }
        }
        let t_exit = axis_t[0].min(axis_t[1]).min(axis_t[2]);
        if t_exit >= ray.t_max {
            return false;
        }
        let mut cell = self.cell;
        for a in 0..3 {
            if axis_t[a] == t_exit {
                cell[a] = if ray.d[a] > 0.0 { far[a] } else { far[a] - 1 };
                if cell[a] < 0 || cell[a] >= self.cell_dims[a] {
                    return false;
                }
            } else if ray.d[a] > 0.0 {
                let p = ray.o[a] + t_exit * ray.d[a];
                cell[a] = cell[a].max((p.floor() as i64).min(far[a] - 1));
            } else if ray.d[a] < 0.0 {
                let p = ray.o[a] + t_exit * ray.d[a];
                cell[a] = cell[a].min(((p.ceil() - 1.0) as i64).max(far[a]));
            }
        }
        self.cell = cell;
        self.t = self.t.max(t_exit);
        true
    }

    /// Moves to where the ray leaves the *forward* box of `r >= 1` nodes of shift `s` per
    /// side from the current cell's node `n` (`LeapMap`'s `F_s` leap): per axis the nodes
    /// `n .. n + r - 1` where the ray's coordinate rises, `n - r + 1 .. n` where it falls
    /// (and either where it stays), clipped to the grid — exactly [`Walker::leave_box`] of
    /// the cells `lo = (n << s)`, `hi = ((n + r) << s).min(dims)` (rising; mirrored
    /// falling).
    ///
    /// Why it is [`Walker::leave_node_cube`]`(ray, s, r - 1)`, bit for bit: that move forms
    /// only the far face along the ray of each axis the ray moves along — `(n + r) << s`
    /// rising, `(n - r + 1) << s` falling, the forward box's own far faces — and never its
    /// near faces: a non-exit axis follows the point with `max(old, min(v, hi - 1))`
    /// (mirrored falling), which equals `leave_box`'s `max(old, clamp(v, lo, hi - 1))` for
    /// any `lo <= old`, the forward box's `lo = (n << s) <= old` included; an axis the ray
    /// does not move along keeps its cell in both. So the centred cube of radius `r - 1`
    /// and the forward box of side `r` give the same move. Tested against `leave_box` of
    /// the forward box on random rays, cells and sides.
    #[inline(always)]
    pub fn leave_forward_box(&mut self, ray: &IndexRay, s: u32, r: i64) -> bool {
        debug_assert!(r >= 1);
        self.leave_node_cube(ray, s, r - 1)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::Ray;
    use crate::volume::Grid;
    use proptest::prelude::*;

    /// A direction component: often exactly 0 or +-1 (axis-parallel and diagonal rays,
    /// whose exits tie on several axes), otherwise any value.
    fn component() -> impl Strategy<Value = f64> {
        prop_oneof![Just(0.0), Just(1.0), Just(-1.0), Just(0.5), -1.0f64..1.0,]
    }

    /// An origin coordinate: often on a cell face (an integer); often a tenth written two
    /// ways (`0.1 * k` and `k / 10`, an ulp apart for some `k`), so that diagonal rays from
    /// such origins reach two faces at parameters an ulp apart (near-ties, where a step
    /// that took "about equal" for equal would move two axes); else anywhere around the
    /// volume.
    fn coordinate() -> impl Strategy<Value = f64> {
        prop_oneof![
            (-3i32..12).prop_map(f64::from),
            (-3i32..12, 1u32..10).prop_map(|(i, k)| f64::from(i) + 0.1 * f64::from(k)),
            (-3i32..12, 1u32..10).prop_map(|(i, k)| f64::from(i) + f64::from(k) / 10.0),
            -3.0f64..12.0,
        ]
    }

    /// Walks the ray from `o` along `d` on a grid of `dims` samples from the fraction
    /// `start` of its way through the box, one move per entry of `steps`: at each, `fast`
    /// and `reference` (the move it stands for) from the same walker give the same
    /// refusal, cell and `t` bits; the walk goes on from `fast`'s result until a move
    /// refuses (the volume's exit). `reference` also gets the cells per axis.
    fn same_moves<P: Copy>(
        (dims, spacing): ([usize; 3], [f64; 3]),
        (o, d, start): ([f64; 3], [f64; 3], f64),
        steps: &[P],
        fast: impl Fn(&mut Walker, &IndexRay, P) -> bool,
        reference: impl Fn(&mut Walker, &IndexRay, P, [usize; 3]) -> bool,
    ) -> Result<(), TestCaseError> {
        let grid = Grid::new(dims, spacing, [0.0; 3]).unwrap();
        let Some(ray) = Ray::new(o, d) else {
            return Ok(());
        };
        let Some(iray) = IndexRay::new(&grid, &ray) else {
            return Ok(());
        };
        let cells = dims.map(|n| n - 1);
        let t = iray.t_min + start * (iray.t_max - iray.t_min);
        let mut w = Walker::start_at(&iray, t, cells);
        for &p in steps {
            let mut a = w;
            let mut b = w;
            let ma = fast(&mut a, &iray, p);
            let mb = reference(&mut b, &iray, p, cells);
            prop_assert_eq!(ma, mb);
            prop_assert_eq!(a.cell(), b.cell());
            prop_assert_eq!(a.t().to_bits(), b.t().to_bits());
            if !ma {
                break;
            }
            w = a;
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// `leave_cell` is `leave_node(ray, 0)`: the same cell, the same `t` bits, the same
        /// refusal at the volume's exit, at every step of whole walks.
        #[test]
        fn leave_cell_is_leave_node_zero(
            dims in (2usize..10, 2usize..10, 2usize..10),
            o in (coordinate(), coordinate(), coordinate()),
            d in (component(), component(), component()),
            spacing in prop_oneof![Just([1.0, 1.0, 1.0]), Just([0.7, 1.3, 2.0])],
            start in 0.0f64..1.0,
        ) {
            same_moves(
                ([dims.0, dims.1, dims.2], spacing),
                ([o.0, o.1, o.2], [d.0, d.1, d.2], start),
                &[(); 64],
                |w, ray, ()| w.leave_cell(ray),
                |w, ray, (), _| w.leave_node(ray, 0),
            )?;
        }

        /// `leave_node_cube(ray, s, r)` is `leave_box` of the cube of nodes within `r` of
        /// the current node, clipped to the grid (`LeapMap::empty_box`'s box): the same
        /// cell, the same `t` bits, the same refusal, at every step of whole walks, on
        /// grids whose sides are not multiples of the node side (clipped, one-cell-wide
        /// boxes) and rays from faces and near-ties.
        #[test]
        fn leave_node_cube_is_leave_box(
            dims in (2usize..19, 2usize..19, 2usize..19),
            o in (coordinate(), coordinate(), coordinate()),
            d in (component(), component(), component()),
            spacing in prop_oneof![Just([1.0, 1.0, 1.0]), Just([0.7, 1.3, 2.0])],
            start in 0.0f64..1.0,
            s in 0u32..3,
            radii in proptest::collection::vec(0i64..3, 32),
        ) {
            same_moves(
                ([dims.0, dims.1, dims.2], spacing),
                ([o.0, o.1, o.2], [d.0, d.1, d.2], start),
                &radii,
                |w, ray, r| w.leave_node_cube(ray, s, r),
                |w, ray, r, cells| {
                    let c = w.cell();
                    let mut lo = [0i64; 3];
                    let mut hi = [0i64; 3];
                    for k in 0..3 {
                        let n = c[k] >> s;
                        lo[k] = ((n - r) << s).max(0);
                        hi[k] = ((n + r + 1) << s).min(cells[k] as i64);
                    }
                    w.leave_box(ray, lo, hi)
                },
            )?;
        }

        /// `leave_forward_box(ray, s, r)` is `leave_box` of the forward box of `r` nodes
        /// per side (rising axes `n .. n + r - 1`, falling `n - r + 1 .. n`, an axis the
        /// ray does not move along either way), clipped to the grid: the same cell, the
        /// same `t` bits, the same refusal, at every step of whole walks.
        #[test]
        fn leave_forward_box_is_leave_box(
            dims in (2usize..19, 2usize..19, 2usize..19),
            o in (coordinate(), coordinate(), coordinate()),
            d in (component(), component(), component()),
            spacing in prop_oneof![Just([1.0, 1.0, 1.0]), Just([0.7, 1.3, 2.0])],
            start in 0.0f64..1.0,
            s in 0u32..3,
            sides in proptest::collection::vec(1i64..5, 32),
            zero_down in any::<bool>(),
        ) {
            same_moves(
                ([dims.0, dims.1, dims.2], spacing),
                ([o.0, o.1, o.2], [d.0, d.1, d.2], start),
                &sides,
                |w, ray, r| w.leave_forward_box(ray, s, r),
                |w, ray, r, cells| {
                    let c = w.cell();
                    let mut lo = [0i64; 3];
                    let mut hi = [0i64; 3];
                    for k in 0..3 {
                        let n = c[k] >> s;
                        let falling = ray.d[k] < 0.0 || (ray.d[k] == 0.0 && zero_down);
                        let (first, last) = if falling { (n - r + 1, n) } else { (n, n + r - 1) };
                        lo[k] = (first << s).max(0);
                        hi[k] = ((last + 1) << s).min(cells[k] as i64);
                    }
                    w.leave_box(ray, lo, hi)
                },
            )?;
        }
    }
}

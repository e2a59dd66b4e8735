//! `lipschitz+`: lipvol's default — leaps over empty space from a per-threshold map of the
//! hierarchy's finest nodes, Lipschitz steps over the nodes that may hold the surface, and
//! the exact cell solve where neither proves a cell empty.
//!
//! Every node of the threshold-independent hierarchy stores its value range and per-axis
//! Lipschitz bounds (issue 5). For a threshold set the [`LeapMap`] (built from those ranges
//! alone) marks the 4^3-cell nodes whose range holds a value of the set (*active*), and per
//! octant of ray direction gives each node its forward Chebyshev distance `k` in nodes to
//! the nearest active node ahead of it (built on the first ray of that octant). The ray:
//!
//! 0. is cut to the padded box of active nodes ([`LeapMap::clip`]): a ray that misses it
//!    ends before its first sample;
//! 1. in a node with forward distance `k > 0` for the ray's octant of direction, leaves the
//!    forward box of `k` nodes a side from it (the nodes ahead of the ray along every
//!    axis), which no surface enters (proof in [`super::leap`]), unsampled, in one move;
//! 2. in an *active* node (`k = 0`), skips a cell whose bit in the node's cell mask is
//!    clear ([`LeapMap::cell_mask`]: its corner range holds no `T_i`), unsampled;
//! 3. at a cell that may hold a crossing, takes one directional Lipschitz step from its
//!    position: with `B = min(|d'x| Lx + |d'y| Ly + |d'z| Lz, L_iso)` over the node (NOTES.md
//!    section 2; the per-axis maxima of a node may come from different cells, so the
//!    isotropic bound can be the smaller), no crossing lies within `min_i |f - T_i| / B`; if
//!    that reaches past the node's exit the node is left. The step is formed only where it
//!    can reach that far: the cell's corner range `[lo, hi]` holds some `T_i` (else its mask
//!    bit would be clear) and the field inside the cell stays in that range, so
//!    `min_i |f - T_i| <= hi - lo` at the position (plus the interpolation's rounding,
//!    [`max_gap`]), and where that over `B` falls short of the exit the field value is not
//!    interpolated at all (the walk is the same, cell for cell, as with the value always
//!    formed: `safe_step` and `t + .` are monotone in the gap, also in floating point;
//!    checked by a `debug_assert` on every such cell in the test builds);
//! 4. otherwise solves the cell exactly ([`super::tracker`]), reusing the corners read for
//!    step 3, and moves to the next cell, where steps 1-3 are asked again.
//!
//! On the CT volumes of `--suite all` the step of 3 leaves the node from 4-7% of the cells
//! it is asked at (13% on the sphere), and the gate of 3 lets 14-50% of them form it
//! (docs/PERFORMANCE.md, "the gap to `distance`"): the method stays the Lipschitz hybrid,
//! with the step taken wherever it could pay.
//!
//! Before issue 10 the method walked the octree top-down (the [`super::skeleton`], still
//! `minmax`): a miss ray descended and climbed the levels node by node, and those visits
//! cost more than its samples on CT data (docs/PERFORMANCE.md). The map replaces the
//! coarse levels by one look-up per empty box; the levels above the finest are not read.

use std::sync::Arc;

use super::leap::LeapMap;
use super::tracker::Tracker;
use super::{Probe, Walk, Walker};
use crate::bounds::{directional_bound, safe_step};
use crate::cell::corner_range;
use crate::crossing::{Flow, Segment, Sink};
use crate::field::Field;
use crate::hierarchy::{Hierarchy, Level};
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct LipschitzPlus<'a, T: Voxel> {
    field: Field<'a, T>,
    /// The finest stored level: its bounds give the Lipschitz steps.
    level: &'a Level,
    map: Arc<LeapMap>,
}

impl<'a, T: Voxel> LipschitzPlus<'a, T> {
    /// The method over `hierarchy` with the leap map of its iso-set (built from the same
    /// hierarchy).
    pub fn new(field: Field<'a, T>, hierarchy: &'a Hierarchy, map: Arc<LeapMap>) -> Self {
        debug_assert_eq!(hierarchy.levels[0].shift, map.shift());
        LipschitzPlus {
            field,
            level: &hierarchy.levels[0],
            map,
        }
    }
}

/// The largest `min_i |f - T_i|` a probe can find in a cell of corner range `[lo, hi]`
/// that holds some `T_i`: `hi - lo` (the trilinear field stays in the range), plus the
/// rounding of the interpolated `f` (seven lerps `a + u (b - a)`, `u` in `[0, 1]`, each
/// within a few ulps of `max(|a|, |b|)`; `16 eps max(|lo|, |hi|)` covers them with room).
/// Where a cell's range holds no `T_i` (the "cell 0" of a node whose mask found none) this
/// is not a bound, and the gate may skip a step that would have left: the cell is then
/// solved, which is exact in any case.
#[inline(always)]
fn max_gap((lo, hi): (f64, f64)) -> f64 {
    (hi - lo) + 16.0 * f64::EPSILON * lo.abs().max(hi.abs())
}

/// Bit of cell `c` in its 4^3-cell node's mask ([`LeapMap::cell_mask`]).
#[inline(always)]
fn cell_bit(c: [i64; 3]) -> usize {
    ((c[0] & 3) | (c[1] & 3) << 2 | (c[2] & 3) << 4) as usize
}

/// The active node a walk is in, and what it has read of it.
///
/// Caching is exact: the mask of a node is fixed once computed (every thread computes the
/// same bits), and the bound and the node's exit parameter depend on the node and the ray
/// alone — the same numbers the walk computed afresh at every cell before.
struct ActiveNode {
    /// A cell of the node (the first the walk met in it); `[-1; 3]` for none.
    cell: [i64; 3],
    mask: u64,
    /// `min(directional, isotropic)` bound of the node along the ray, and the ray's
    /// parameter where it leaves the node (or the volume): from the node's first probe.
    step: Option<(f64, f64)>,
}

impl ActiveNode {
    const NONE: ActiveNode = ActiveNode {
        cell: [-1; 3],
        mask: 0,
        step: None,
    };
}

impl<T: Voxel> Walk for LipschitzPlus<'_, T> {
    fn walk<S: Sink + ?Sized>(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut S,
        log: &mut RayLog,
    ) {
        let map = &*self.map;
        let shift = map.shift();
        // The forward distances of this ray's octant (built by the first ray that needs
        // them): the boxes below reach only ahead of the ray.
        let fwd = map.forward(ray);
        // Only the part of the ray that meets the box of active nodes can hold a crossing.
        let seg = &map.clip(ray, seg);
        let mut w = Walker::start_at(ray, seg.t0, self.field.cell_dims());
        let Some((mut q, first)) = Tracker::begin(&self.field, ray, &w, &map.isos, seg, sink, log)
        else {
            return;
        };
        // The start sample read the start cell's corners: reused until the walker moves.
        let mut probe = Some(first);
        // What the walk knows about the active node it is in, kept while the walker stays
        // in it (a ray crosses several cells of a node; each would otherwise repeat the
        // map look-up and the mask's rank look-up): the node (cell >> shift), its mask,
        // and, from the node's first probe, its directional bound and the ray's exit.
        let mut here = ActiveNode::NONE;
        loop {
            let mut cell = w.cell();
            // Same node as `here.cell` exactly when no coordinate differs above the low
            // `shift` bits (cells are >= 0; `here.cell` is -1, all bits set, for none).
            let h = here.cell;
            if ((cell[0] ^ h[0]) | (cell[1] ^ h[1]) | (cell[2] ^ h[2])) >> shift != 0 {
                let mut c = w.cell_usize();
                let mut k = LeapMap::step(fwd, map.node_index(c));
                // Leaps follow one another without the same-node test: a leap leaves a
                // box of whole nodes, so the walker is in another node after each.
                while k > 0 {
                    // `leave_box` of the forward box of `k` nodes a side, proven empty
                    // (leap.rs), written for that box (bit for bit the same move).
                    if !w.leave_forward_box(ray, shift, k as i64) || q.past_end(w.t()) {
                        log.exit(q.end());
                        return;
                    }
                    probe = None;
                    c = w.cell_usize();
                    k = LeapMap::step(fwd, map.node_index(c));
                }
                cell = w.cell();
                here = ActiveNode {
                    cell,
                    mask: map.cell_mask(&self.field, c),
                    step: None,
                };
            }
            let moved = if here.mask >> cell_bit(cell) & 1 == 0 {
                // A cell of an active node whose corner range holds no value of the set.
                w.leave_cell(ray)
            } else {
                // The corners (one field sample at this position), and the value there
                // where the start sample already formed it.
                let (corners, value) = match probe {
                    Some(p) => (p.corners, Some(p.value)),
                    None => {
                        log.sample(w.t());
                        (self.field.corners(w.cell_usize()), None)
                    }
                };
                let range = corner_range(&corners);
                let (bound, exit) = *here.step.get_or_insert_with(|| {
                    let i = self.level.index_of_cell(w.cell_usize());
                    let bound =
                        directional_bound(self.level.axis(i), ray.abs_d).min(self.level.iso(i));
                    (bound, w.node_exit(ray, shift))
                });
                // Step 3's gate (module docs): where even the largest gap the cell allows
                // cannot step past the exit, the value's step cannot either.
                let can_leave = w.t() + safe_step(max_gap(range), bound) > exit;
                let leave = can_leave && {
                    let value =
                        value.unwrap_or_else(|| Probe::from_corners(corners, ray, &w).value);
                    w.t() + safe_step(q.gap(value), bound) > exit
                };
                #[cfg(debug_assertions)]
                if !can_leave && map.isos.any_in(range.0, range.1) {
                    // The step the gate did not form would not have left the node: the
                    // walk is the ungated one, cell for cell.
                    let v = value.unwrap_or_else(|| Probe::from_corners(corners, ray, &w).value);
                    debug_assert!(w.t() + safe_step(q.gap(v), bound) <= exit);
                }
                if leave {
                    w.leave_node(ray, shift)
                } else {
                    if q.solve_cell_in(ray, cell, &corners, range) == Flow::Stop {
                        return;
                    }
                    w.leave_cell(ray)
                }
            };
            if !moved || q.past_end(w.t()) {
                log.exit(q.end());
                return;
            }
            probe = None;
        }
    }

    fn prepare_octants(&self, octants: u8) {
        self.map.prepare_octants(octants);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crossing::IsoSet;
    use crate::field::trilinear;
    use proptest::prelude::*;

    /// A corner value: integer codes (CT data, where ranges are often 0 or 1 wide), large
    /// floats, small floats.
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            (-1000i32..1000).prop_map(f64::from),
            (0i32..3).prop_map(f64::from),
            -1e4f64..1e4,
            -1.0f64..1.0,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        /// The gate of step 3 stands for the step it skips: at any point of a cell whose
        /// corner range holds the threshold (at either end of the range or inside), the
        /// interpolated value's gap is at most `max_gap`, so a step the gate refuses to
        /// form would not have reached past the node's exit.
        #[test]
        fn max_gap_bounds_the_gap_of_every_probe(
            corners in prop::array::uniform8(value()),
            s in prop_oneof![Just(0.0), Just(1.0), 0.0f64..=1.0],
            u in prop::array::uniform3(prop_oneof![Just(0.0), Just(1.0), 0.0f64..=1.0]),
            bound in prop_oneof![Just(0.0), 1e-3f64..1e3],
            t in 0.0f64..100.0,
            exit in 0.0f64..120.0,
        ) {
            let (lo, hi) = corner_range(&corners);
            let iso = (lo + s * (hi - lo)).clamp(lo, hi);
            let isos = IsoSet::one(iso);
            let f = trilinear(&corners, u);
            prop_assert!(isos.gap(f) <= max_gap((lo, hi)), "gap {} > {}", isos.gap(f), max_gap((lo, hi)));
            if t + safe_step(max_gap((lo, hi)), bound) <= exit {
                prop_assert!(t + safe_step(isos.gap(f), bound) <= exit);
            }
        }
    }
}

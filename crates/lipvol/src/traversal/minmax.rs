//! `minmax`: the min-max octree (Wilhelms & Van Gelder 1992; Danskin & Hanrahan 1992),
//! paper section 2.1.2, one of the comparisons the paper only argues (NOTES.md section 8).
//!
//! Each node of the shared [`Hierarchy`] stores the value range of its cells (min of mins,
//! max of maxes, rounded outward to f32; NOTES.md section 3). A trilinear cell is a convex
//! combination of its corners, so a node whose range excludes `T` holds no surface
//! (NOTES.md section 2) and the ray skips to the node's exit. The traversal is a top-down
//! hierarchical DDA:
//!
//! ```text
//! m = top level
//! loop:
//!     k = m
//!     while the level-k node holding the ray's cell may hold T (min <= T <= max):
//!         if k == 0: solve the cell exactly (NOTES.md section 6); a hit ends the ray
//!         else: k = k - 1                  # descend
//!     leave the level-k node (or the cell, k = 0); exit of the volume ends the ray
//!     m = min(k + 1, top)                  # ascend one level, as in Fig. 5 (NOTES.md 5)
//! ```
//!
//! No Lipschitz steps: the only decision is the range test. It does not depend on `T`, so
//! nothing is built per threshold. Going up one level after leaving a node (rather than
//! restarting at the root) keeps the walk local, and the ray climbs back one level per
//! node it leaves. It is the paper's rule for Levoy's octree (section 2.1.1: the next node
//! of the same level if it shares the parent, else the parent of the next node), at the
//! cost of one extra range look-up when the parent is shared.
//!
//! Field samples: one per cell solved (its 8 corners are read at the cell's entry); node
//! range look-ups read no field values and are not counted. The entry sample that fixes
//! the starting side is counted as for every method.
//!
//! The skeleton (`pyramid_first_hit`) serves any pyramid of "may hold the surface"
//! answers (`SkipPyramid`): `levoy` runs it on its per-threshold occupancy pyramid.

use super::{Entry, Probe, Traversal, Walker, enter};
use crate::bounds::{directional_bound, safe_step};
use crate::cell::{CellTest, test_cell_with_corners};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// A pyramid over the cell grid answering "may the node of level `k` holding cell `c` hold
/// the surface?". Level 0 is the cell level; level `k` has nodes of `2^shift(k)` cells per
/// side, aligned as the [`Walker`]'s nodes are (`c >> shift`), and `top()` is the index of
/// the coarsest level.
pub(crate) trait SkipPyramid: Sync {
    fn top(&self) -> usize;
    fn shift(&self, k: usize) -> u32;
    /// Must be `true` for every node that holds a cell whose corner range contains `T`
    /// (conservative answers are allowed; the exact cell test decides).
    fn may_contain(&self, k: usize, c: [usize; 3]) -> bool;

    /// A Lipschitz bound on `|d f / d t|` along `ray` inside the node of level `k > 0`
    /// holding `c`, with which to try leaving a node that may hold the surface without
    /// descending into it; `None` (a pure range pyramid) never tries.
    #[inline(always)]
    fn step_bound(&self, _k: usize, _c: [usize; 3], _ray: &IndexRay) -> Option<f64> {
        None
    }
}

/// The top-down hierarchical DDA over `pyramid`, ending in the exact cell test.
#[inline]
pub(crate) fn pyramid_first_hit<T: Voxel, P: SkipPyramid>(
    field: &Field<'_, T>,
    pyramid: &P,
    iso: f64,
    ray: &IndexRay,
    log: &mut RayLog,
) -> Option<f64> {
    let top = pyramid.top();
    let mut w = Walker::start(ray, field.cell_dims());
    let (side, first) = match enter(field, ray, &w, iso, log) {
        Entry::Hit(t) => return Some(t),
        Entry::Side(s, p) => (s, p),
    };
    // The entry sample read the entry cell's corners: reused if that cell is solved
    // before the walker moves.
    let mut probe = Some(first);
    let mut m = top;
    loop {
        let mut k = m;
        let left = loop {
            if !pyramid.may_contain(k, w.cell_usize()) {
                break k;
            }
            if k > 0
                && let Some(bound) = pyramid.step_bound(k, w.cell_usize(), ray)
            {
                // No crossing within |f - T| / L of the walker: if that reaches past the
                // node's exit, leave the node. The sample is reused if a cell is solved here.
                let p = *probe.get_or_insert_with(|| Probe::take(field, ray, &w, log));
                let step = safe_step((p.value - iso).abs(), bound);
                if w.t + step > w.node_exit(ray, pyramid.shift(k)) {
                    break k;
                }
            }
            if k == 0 {
                let p = match probe.take() {
                    Some(p) => p,
                    None => Probe::take(field, ray, &w, log),
                };
                if let CellTest::Hit(t) = test_cell_with_corners(ray, w.cell, &p.corners, iso, side)
                {
                    return Some(t);
                }
                break 0;
            }
            k -= 1;
        };
        if !w.leave_node(ray, pyramid.shift(left)) {
            log.exit(ray.t_max);
            return None;
        }
        probe = None;
        m = (left + 1).min(top);
    }
}

/// The shared hierarchy's value ranges as a [`SkipPyramid`]: level 0 is the cell, whose
/// range comes from its corners inside the cell test, so it always answers `true` there.
/// With `step_level`, the nodes of that level also offer their Lipschitz bound
/// (`lipschitz+`, see [`super::lipschitz_plus`]).
pub(crate) struct RangePyramid<'a> {
    pub hierarchy: &'a Hierarchy,
    pub iso: f64,
    pub step_level: Option<usize>,
}

impl SkipPyramid for RangePyramid<'_> {
    #[inline(always)]
    fn top(&self) -> usize {
        self.hierarchy.levels.len()
    }

    #[inline(always)]
    fn shift(&self, k: usize) -> u32 {
        self.hierarchy.shift(k)
    }

    #[inline(always)]
    fn may_contain(&self, k: usize, c: [usize; 3]) -> bool {
        k == 0 || self.hierarchy.levels[k - 1].may_contain_cell(c, self.iso)
    }

    /// `min(directional, isotropic)` for the ray (NOTES.md section 2: a node's per-axis
    /// maxima may come from different cells, so either can be the smaller).
    #[inline(always)]
    fn step_bound(&self, k: usize, c: [usize; 3], ray: &IndexRay) -> Option<f64> {
        if self.step_level != Some(k) {
            return None;
        }
        let level = &self.hierarchy.levels[k - 1];
        let i = level.index_of_cell(c);
        Some(directional_bound(level.axis(i), ray.abs_d).min(level.iso(i)))
    }
}

pub struct MinMax<'a, T: Voxel> {
    field: Field<'a, T>,
    pyramid: RangePyramid<'a>,
}

impl<'a, T: Voxel> MinMax<'a, T> {
    pub fn new(field: Field<'a, T>, hierarchy: &'a Hierarchy, iso: f64) -> Self {
        MinMax {
            field,
            pyramid: RangePyramid {
                hierarchy,
                iso,
                step_level: None,
            },
        }
    }
}

impl<T: Voxel> Traversal for MinMax<'_, T> {
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        pyramid_first_hit(&self.field, &self.pyramid, self.pyramid.iso, ray, log)
    }
}

//! The top-down hierarchical DDA shared by `minmax`, `lipschitz+` and `levoy`, and the
//! pyramids it walks.
//!
//! ```text
//! m = top level
//! loop:
//!     k = m
//!     while the level-k node holding the ray's cell may hold a crossing:
//!         if a Lipschitz step from the walker leaves that node: break   # lipschitz+ only
//!         if k == 0: solve the cell exactly (the tracker); a stopping sink ends the ray
//!         else: k = k - 1                  # descend
//!     leave the level-k node (or the cell, k = 0); exit of the segment ends the ray
//!     m = min(k + 1, top)                  # ascend one level, as in Fig. 5 (NOTES.md 5)
//! ```
//!
//! Going up one level after leaving a node (rather than restarting at the root) keeps the
//! walk local, and the ray climbs back one level per node it leaves. It is the paper's
//! rule for Levoy's octree (section 2.1.1: the next node of the same level if it shares
//! the parent, else the parent of the next node), at the cost of one extra look-up when
//! the parent is shared.
//!
//! A pyramid ([`SkipPyramid`]) answers "may the node hold a crossing of the set?":
//! [`RangePyramid`] from the shared hierarchy's value ranges (one range test against the
//! sorted set per node), `levoy` from its per-set occupancy bits. [`RangeOctree`] is the
//! one method over the range pyramid; `minmax` and `lipschitz+` are its two settings
//! (without and with Lipschitz steps at the finest stored level).

use super::tracker::Tracker;
use super::{Probe, Walk, Walker};
use crate::bounds::{directional_bound, safe_step};
use crate::crossing::{Flow, IsoSet, Segment, Sink};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// A pyramid over the cell grid answering "may the node of level `k` holding cell `c` hold
/// a crossing?". Level 0 is the cell level; level `k` has nodes of `2^shift(k)` cells per
/// side, aligned as the [`Walker`]'s nodes are (`c >> shift`), and `top()` is the index of
/// the coarsest level.
pub(crate) trait SkipPyramid: Sync {
    fn top(&self) -> usize;
    fn shift(&self, k: usize) -> u32;
    /// Must be `true` for every node that holds a cell whose corner range contains a value
    /// of the set (conservative answers are allowed; the exact cell solve decides).
    fn may_contain(&self, k: usize, c: [usize; 3]) -> bool;

    /// A Lipschitz bound on `|d f / d t|` along `ray` inside the node of level `k > 0`
    /// holding `c`, with which to try leaving a node that may hold the surface without
    /// descending into it; `None` (a pure range pyramid) never tries.
    #[inline(always)]
    fn step_bound(&self, _k: usize, _c: [usize; 3], _ray: &IndexRay) -> Option<f64> {
        None
    }
}

/// The top-down hierarchical DDA over `pyramid`, ending in the exact cell solve.
#[inline]
pub(crate) fn pyramid_crossings<T: Voxel, P: SkipPyramid, S: Sink + ?Sized>(
    field: &Field<'_, T>,
    pyramid: &P,
    isos: &IsoSet,
    ray: &IndexRay,
    seg: &Segment,
    sink: &mut S,
    log: &mut RayLog,
) {
    let top = pyramid.top();
    let mut w = Walker::start_at(ray, seg.t0, field.cell_dims());
    let Some((mut q, first)) = Tracker::begin(field, ray, &w, isos, seg, sink, log) else {
        return;
    };
    // The start sample read the start cell's corners: reused if that cell is solved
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
                // No crossing within min_i |f - T_i| / L of the walker: if that reaches
                // past the node's exit, leave the node. The sample is reused if a cell is
                // solved here.
                let p = *probe.get_or_insert_with(|| Probe::take(field, ray, &w, log));
                let step = safe_step(q.gap(p.value), bound);
                if w.t() + step > w.node_exit(ray, pyramid.shift(k)) {
                    break k;
                }
            }
            if k == 0 {
                let p = match probe.take() {
                    Some(p) => p,
                    None => Probe::take(field, ray, &w, log),
                };
                if q.solve_cell(ray, w.cell(), &p.corners) == Flow::Stop {
                    return;
                }
                break 0;
            }
            k -= 1;
        };
        if !w.leave_node(ray, pyramid.shift(left)) || q.past_end(w.t()) {
            log.exit(q.end());
            return;
        }
        probe = None;
        m = (left + 1).min(top);
    }
}

/// The shared hierarchy's value ranges as a [`SkipPyramid`]: level 0 is the cell, whose
/// range comes from its corners inside the cell solve, so it always answers `true` there.
/// With `step_level`, the nodes of that level also offer their Lipschitz bound
/// (`lipschitz+`, see [`super::lipschitz_plus`]).
pub(crate) struct RangePyramid<'a> {
    pub hierarchy: &'a Hierarchy,
    pub isos: IsoSet,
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
        if k == 0 {
            return true;
        }
        let level = &self.hierarchy.levels[k - 1];
        let (lo, hi) = level.range(level.index_of_cell(c));
        self.isos.any_in(lo, hi)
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

/// The top-down walk over the hierarchy's value ranges: `minmax` without Lipschitz steps,
/// `lipschitz+` with them at one level ([`RangeOctree::new`]'s `step_level`).
pub struct RangeOctree<'a, T: Voxel> {
    field: Field<'a, T>,
    pyramid: RangePyramid<'a>,
}

impl<'a, T: Voxel> RangeOctree<'a, T> {
    /// `step_level`: the level index (1 = the finest stored level) whose nodes also try a
    /// Lipschitz step before being descended; `None` for none.
    pub fn new(
        field: Field<'a, T>,
        hierarchy: &'a Hierarchy,
        isos: IsoSet,
        step_level: Option<usize>,
    ) -> Self {
        RangeOctree {
            field,
            pyramid: RangePyramid {
                hierarchy,
                isos,
                step_level,
            },
        }
    }
}

impl<T: Voxel> Walk for RangeOctree<'_, T> {
    fn walk<S: Sink + ?Sized>(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut S,
        log: &mut RayLog,
    ) {
        let p = &self.pyramid;
        pyramid_crossings(&self.field, p, &p.isos, ray, seg, sink, log);
    }
}

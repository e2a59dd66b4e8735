//! `lipschitz+`: lipvol's default — leaps over empty space from a per-threshold map of the
//! hierarchy's finest nodes, Lipschitz steps over the nodes that may hold the surface, and
//! the exact cell solve where neither proves a cell empty.
//!
//! Every node of the threshold-independent hierarchy stores its value range and per-axis
//! Lipschitz bounds (issue 5). For a threshold set the [`LeapMap`] (built from those ranges
//! alone: 0.8 ms for the lobster, 301 x 324 x 56; 53 ms for 512^3) gives each 4^3-cell node its Chebyshev
//! distance `k` in nodes to the nearest node whose range holds a value of the set. The ray:
//!
//! 0. is cut to the padded box of active nodes ([`LeapMap::clip`]): a ray that misses it
//!    ends before its first sample;
//! 1. in a node with `k > 0`, leaves the box of nodes within `k - 1` of it, which no
//!    surface enters (proof in [`super::leap`]), unsampled, in one move;
//! 2. in an *active* node (`k = 0`), skips a cell whose bit in the node's cell mask is
//!    clear ([`LeapMap::cell_mask`]: its corner range holds no `T_i`), unsampled;
//! 3. at a cell that may hold a crossing, takes one directional Lipschitz step from its
//!    position: with `B = min(|d'x| Lx + |d'y| Ly + |d'z| Lz, L_iso)` over the node (NOTES.md
//!    section 2; the per-axis maxima of a node may come from different cells, so the
//!    isotropic bound can be the smaller), no crossing lies within `min_i |f - T_i| / B`; if
//!    that reaches past the node's exit the node is left;
//! 4. otherwise solves the cell exactly ([`super::tracker`]), reusing step 3's sample, and
//!    moves to the next cell, where steps 1-3 are asked again.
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

// S7 EXPERIMENT (not for merge): runtime switches and counters.
pub mod s7 {
    use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
    pub static FLAGS: AtomicU8 = AtomicU8::new(255);
    pub const STATS: u8 = 1;
    pub const FWD: u8 = 2;
    pub const NOPROBE: u8 = 4;
    pub const FUSE: u8 = 8;
    pub const GATE: u8 = 16;
    pub static C: [AtomicU64; 12] = [const { AtomicU64::new(0) }; 12];
    pub const NAMES: [&str; 12] = [
        "rays", "leaps", "node_entries", "clear_moves", "fwd_leaves", "probes",
        "probe_leaves", "solves", "fwd_skippable_clear", "fwd_skippable_set", "walk_exits", "node_leave_cells",
    ];
    pub fn flags() -> u8 {
        let f = FLAGS.load(Ordering::Relaxed);
        if f != 255 {
            return f;
        }
        let g = |n: &str| std::env::var_os(n).is_some();
        let f = (g("LIPVOL_S7_STATS") as u8) | (g("LIPVOL_S7_FWD") as u8) << 1 | (g("LIPVOL_S7_NOPROBE") as u8) << 2 | (g("LIPVOL_S7_FUSE") as u8) << 3 | (g("LIPVOL_S7_GATE") as u8) << 4;
        FLAGS.store(f, Ordering::Relaxed);
        f
    }
    #[inline(always)]
    pub fn inc(on: bool, i: usize) {
        if on {
            C[i].fetch_add(1, Ordering::Relaxed);
        }
    }
    pub fn dump() {
        if flags() & STATS != 0 {
            let v: Vec<String> = (0..12).map(|i| format!("{}={}", NAMES[i], C[i].swap(0, Ordering::Relaxed))).collect();
            eprintln!("S7STATS {}", v.join(" "));
        }
    }
}

impl<T: Voxel> Drop for LipschitzPlus<'_, T> {
    fn drop(&mut self) {
        s7::dump();
    }
}

/// The cells of a 4^3-cell node (bits `x + 4 y + 16 z`) from which some set cell of `m`
/// lies in the forward box: for each axis, the cells at or ahead of the cell along the
/// ray's direction on that axis (the cell's own coordinate where the ray does not move
/// along it).
#[inline(always)]
fn forward_any(m: u64, d: [f64; 3]) -> u64 {
    let mut r = m;
    if d[0] > 0.0 {
        r |= (r >> 1) & 0x7777_7777_7777_7777;
        r |= (r >> 2) & 0x3333_3333_3333_3333;
    } else if d[0] < 0.0 {
        r |= (r << 1) & 0xEEEE_EEEE_EEEE_EEEE;
        r |= (r << 2) & 0xCCCC_CCCC_CCCC_CCCC;
    }
    if d[1] > 0.0 {
        r |= (r >> 4) & 0x0FFF_0FFF_0FFF_0FFF;
        r |= (r >> 8) & 0x00FF_00FF_00FF_00FF;
    } else if d[1] < 0.0 {
        r |= (r << 4) & 0xFFF0_FFF0_FFF0_FFF0;
        r |= (r << 8) & 0xFF00_FF00_FF00_FF00;
    }
    if d[2] > 0.0 {
        r |= r >> 16;
        r |= r >> 32;
    } else if d[2] < 0.0 {
        r |= r << 16;
        r |= r << 32;
    }
    r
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
    fwd: u64,
    /// `min(directional, isotropic)` bound of the node along the ray, and the ray's
    /// parameter where it leaves the node (or the volume): from the node's first probe.
    step: Option<(f64, f64)>,
}

impl ActiveNode {
    const NONE: ActiveNode = ActiveNode {
        cell: [-1; 3],
        mask: 0,
        fwd: 0,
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
        let fl = s7::flags();
        let st = fl & s7::STATS != 0;
        let use_fwd = fl & s7::FWD != 0;
        let noprobe = fl & s7::NOPROBE != 0;
        let fuse = fl & s7::FUSE != 0;
        let gate = fl & s7::GATE != 0;
        s7::inc(st, 0);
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
            let cell = w.cell();
            // Same node as `here.cell` exactly when no coordinate differs above the low
            // `shift` bits (cells are >= 0; `here.cell` is -1, all bits set, for none).
            let h = here.cell;
            if ((cell[0] ^ h[0]) | (cell[1] ^ h[1]) | (cell[2] ^ h[2])) >> shift != 0 {
                let c = w.cell_usize();
                let k = map.get(c);
                if k > 0 {
                    s7::inc(st, 1);
                    let moved = if fuse {
                        w.leave_node_cube(ray, shift, k as i64 - 1)
                    } else {
                        let (lo, hi) = map.empty_box(cell, k);
                        w.leave_box(ray, lo, hi)
                    };
                    if !moved || q.past_end(w.t()) {
                        log.exit(q.end());
                        return;
                    }
                    probe = None;
                    continue;
                }
                s7::inc(st, 2);
                let mask = map.cell_mask(&self.field, c);
                here = ActiveNode {
                    cell,
                    mask,
                    fwd: if use_fwd || st { forward_any(mask, ray.d) } else { 0 },
                    step: None,
                };
            }
            let bit = cell_bit(cell);
            if st && here.fwd >> bit & 1 == 0 {
                s7::inc(st, 8);
            }
            let moved = if use_fwd && here.fwd >> bit & 1 == 0 {
                s7::inc(st, 4);
                w.leave_node(ray, shift)
            } else if here.mask >> bit & 1 == 0 {
                // A cell of an active node whose corner range holds no value of the set.
                s7::inc(st, 3);
                w.leave_cell(ray)
            } else if gate {
                // The probe's step can reach past the node's exit only if the largest
                // possible gap in this cell, `hi - lo` (the cell's range holds a `T_i`, and
                // the field stays inside the range), over the bound does.
                let (corners, value) = match probe {
                    Some(p) => (p.corners, Some(p.value)),
                    None => {
                        log.sample(w.t());
                        (self.field.corners(w.cell_usize()), None)
                    }
                };
                let range = crate::cell::corner_range(&corners);
                let (bound, exit) = *here.step.get_or_insert_with(|| {
                    let i = self.level.index_of_cell(w.cell_usize());
                    let bound =
                        directional_bound(self.level.axis(i), ray.abs_d).min(self.level.iso(i));
                    (bound, w.node_exit(ray, shift))
                });
                let leave = if w.t() + safe_step(range.1 - range.0, bound) > exit {
                    s7::inc(st, 5);
                    let value = value.unwrap_or_else(|| Probe::read(&self.field, ray, &w).value);
                    w.t() + safe_step(q.gap(value), bound) > exit
                } else {
                    false
                };
                if leave {
                    s7::inc(st, 6);
                    w.leave_node(ray, shift)
                } else {
                    s7::inc(st, 7);
                    if q.solve_cell_in(ray, cell, &corners, range) == Flow::Stop {
                        return;
                    }
                    w.leave_cell(ray)
                }
            } else if noprobe {
                let corners = match probe {
                    Some(p) => p.corners,
                    None => {
                        log.sample(w.t());
                        self.field.corners(w.cell_usize())
                    }
                };
                s7::inc(st, 7);
                if q.solve_cell(ray, cell, &corners) == Flow::Stop {
                    return;
                }
                w.leave_cell(ray)
            } else {
                s7::inc(st, 5);
                let p = match probe {
                    Some(p) => p,
                    None => Probe::take(&self.field, ray, &w, log),
                };
                let (bound, exit) = *here.step.get_or_insert_with(|| {
                    let i = self.level.index_of_cell(w.cell_usize());
                    let bound =
                        directional_bound(self.level.axis(i), ray.abs_d).min(self.level.iso(i));
                    (bound, w.node_exit(ray, shift))
                });
                let step = safe_step(q.gap(p.value), bound);
                if w.t() + step > exit {
                    s7::inc(st, 6);
                    w.leave_node(ray, shift)
                } else {
                    s7::inc(st, 7);
                    if q.solve_cell(ray, cell, &p.corners) == Flow::Stop {
                        return;
                    }
                    w.leave_cell(ray)
                }
            };
            if !moved || q.past_end(w.t()) {
                s7::inc(st, 10);
                log.exit(q.end());
                return;
            }
            probe = None;
        }
    }
}

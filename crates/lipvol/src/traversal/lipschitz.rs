//! `lipschitz`: the hierarchical traversal of the paper's Fig. 5, as corrected in
//! NOTES.md section 5.
//!
//! ```text
//! x = entry point; m = M (top level)
//! loop until hit or exit:
//!     d = 0
//!     while m >= 0:
//!         l = distance from x to the exit of the level-m node holding x
//!         if d > l: break                  # B: the coarser step d leaves this node
//!         dm = |f(x) - T| / L_m(x)
//!         d = min(dm, l)
//!         if dm > l: break                 # A: safe to this node's boundary
//!         m = m - 1                        # C: try the finer node
//!     # D: at the cell level with d <= l_0: solve the cell exactly, or step to its exit
//!     x = x + d dir;  m = min(m + 1, M)
//! ```
//!
//! Levels here are the cell level (index 0, bounds derived from the corners) followed by the
//! hierarchy's stored levels. The same loop serves two bound rules:
//! - `lipschitz` (the paper): the isotropic bound `L`, no range test;
//! - `lipschitz+` (issue 5): nodes whose value range excludes `T` are skipped to their exit
//!   unsampled; nodes that hold `T` are descended by range alone down to the finest stored
//!   level ([`PLUS_LIPSCHITZ_LEVELS`]), where the step uses the smaller of the directional
//!   bound `|d'x| Lx + |d'y| Ly + |d'z| Lz` and the isotropic one; a cell whose range holds
//!   `T` goes straight to the exact test.

use super::{Entry, Probe, Traversal, Walker, enter};
use crate::bounds::{CellBounds, directional_bound, safe_step};
use crate::cell::{CellTest, test_cell_with_corners};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// The paper's rule: isotropic bounds only.
pub type Lipschitz<'a, T> = HierarchicalLipschitz<'a, T, false>;
/// Range skips plus the smaller of the directional and isotropic bounds.
pub type LipschitzPlus<'a, T> = HierarchicalLipschitz<'a, T, true>;

pub struct HierarchicalLipschitz<'a, T: Voxel, const PLUS: bool> {
    pub field: Field<'a, T>,
    pub hierarchy: &'a Hierarchy,
    pub iso: f64,
    inv_spacing: [f64; 3],
    /// `lipschitz+` only: how many stored levels (finest first) take Lipschitz steps;
    /// coarser ones are descended by their value range alone.
    lipschitz_levels: usize,
    /// Whether a cell whose range holds `T` first tries a Lipschitz step before the exact
    /// test (the paper's rule); `lipschitz+` solves it at once.
    cell_steps: bool,
}

/// Stored levels on which `lipschitz+` takes Lipschitz steps: the finest only. Measured in
/// docs/PERFORMANCE.md: a sample at a coarse node that holds `T` rarely buys a step that
/// leaves it, while a range test costs no sample; at the cells the exact test is as cheap
/// as the Lipschitz test it would replace.
pub const PLUS_LIPSCHITZ_LEVELS: usize = 1;

impl<'a, T: Voxel, const PLUS: bool> HierarchicalLipschitz<'a, T, PLUS> {
    pub fn new(field: Field<'a, T>, hierarchy: &'a Hierarchy, iso: f64) -> Self {
        let s = field.spacing();
        HierarchicalLipschitz {
            field,
            hierarchy,
            iso,
            inv_spacing: [1.0 / s[0], 1.0 / s[1], 1.0 / s[2]],
            lipschitz_levels: if PLUS {
                PLUS_LIPSCHITZ_LEVELS
            } else {
                usize::MAX
            },
            cell_steps: !PLUS,
        }
    }

    /// Node side (log2, in cells) of level index `k` (0 = cell).
    #[inline(always)]
    fn shift(&self, k: usize) -> u32 {
        if k == 0 {
            0
        } else {
            self.hierarchy.levels[k - 1].shift
        }
    }

    /// The bound of the cell from its corners, under this rule.
    #[inline(always)]
    fn cell_bound(&self, b: &CellBounds, ray: &IndexRay) -> f64 {
        let iso = b.isotropic(self.inv_spacing);
        if PLUS {
            directional_bound(b.axis, ray.abs_d).min(iso)
        } else {
            iso
        }
    }
}

enum Action {
    /// Case B: step `d` staying inside the node of level index `k`.
    StepWithin(usize, f64),
    /// Case A (or a range skip): go to the exit of the node of level index `k`.
    Exit(usize),
    /// Case D: solve the current cell.
    Solve,
}

impl<T: Voxel, const PLUS: bool> Traversal for HierarchicalLipschitz<'_, T, PLUS> {
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let iso = self.iso;
        let top = self.hierarchy.levels.len();
        let mut w = Walker::start(ray, self.field.cell_dims());
        let (side, first) = match enter(&self.field, ray, &w, iso, log) {
            Entry::Hit(t) => return Some(t),
            Entry::Side(s, p) => (s, p),
        };
        // The probe at the walker's current position, if already read.
        let mut probe = Some(first);
        let mut m = top;
        loop {
            let mut d = 0.0;
            let mut k = m;
            let action = loop {
                // Distance to the node's exit, clamped at 0 (rounding may leave `t` a hair
                // past it); computed only when a step needs it.
                let exit = |k: usize| (w.node_exit(ray, self.shift(k)) - w.t).max(0.0);
                if d > 0.0 && d > exit(k) {
                    break Action::StepWithin(k + 1, d);
                }
                let bound = if k == 0 {
                    let p = *probe.get_or_insert_with(|| Probe::take(&self.field, ray, &w, log));
                    let b = p.bounds();
                    if PLUS && !b.may_contain(iso) {
                        break Action::Exit(0);
                    }
                    if PLUS && !self.cell_steps {
                        break Action::Solve;
                    }
                    self.cell_bound(&b, ray)
                } else {
                    let level = &self.hierarchy.levels[k - 1];
                    let i = level.index_of_cell(w.cell_usize());
                    if PLUS {
                        let (lo, hi) = level.range(i);
                        if iso < lo || iso > hi {
                            break Action::Exit(k);
                        }
                        if k > self.lipschitz_levels {
                            // Above the Lipschitz levels: descend by range alone, unsampled
                            // (here `d` is still 0: no finer level has stepped yet).
                            k -= 1;
                            continue;
                        }
                        directional_bound(level.axis(i), ray.abs_d).min(level.iso(i))
                    } else {
                        level.iso(i)
                    }
                };
                let l = exit(k);
                let value = probe
                    .get_or_insert_with(|| Probe::take(&self.field, ray, &w, log))
                    .value;
                let dm = safe_step((value - iso).abs(), bound);
                if dm > l {
                    break Action::Exit(k);
                }
                d = dm;
                if k == 0 {
                    break Action::Solve;
                }
                k -= 1;
            };
            let moved = match action {
                Action::StepWithin(k, d) => {
                    w.advance_within(ray, w.t + d, self.shift(k));
                    m = k;
                    true
                }
                Action::Exit(k) => {
                    m = (k + 1).min(top);
                    w.leave_node(ray, self.shift(k))
                }
                Action::Solve => {
                    let p = probe.expect("sampled at the cell level");
                    if let CellTest::Hit(t) =
                        test_cell_with_corners(ray, w.cell, &p.corners, &p.bounds(), iso, side)
                    {
                        return Some(t);
                    }
                    m = 0;
                    w.leave_node(ray, 0)
                }
            };
            if !moved {
                log.exit(ray.t_max);
                return None;
            }
            probe = None;
        }
    }
}

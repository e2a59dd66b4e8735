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
//! For a set of iso-values `|f(x) - T|` is `min_i |f(x) - T_i|`: no surface of any of them
//! lies closer.
//!
//! Levels here are the cell level (index 0, bounds derived from the corners) followed by the
//! hierarchy's stored levels, and every bound is the paper's isotropic one, `L`. (lipvol's
//! default, `lipschitz+`, uses the same octree differently: see [`super::lipschitz_plus`].)

use super::tracker::Tracker;
use super::{Probe, Walk, Walker};
use crate::bounds::{CellBounds, safe_step};
use crate::crossing::{Flow, IsoSet, Segment, Sink};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct Lipschitz<'a, T: Voxel> {
    pub field: Field<'a, T>,
    pub hierarchy: &'a Hierarchy,
    pub isos: IsoSet,
    inv_spacing: [f64; 3],
}

impl<'a, T: Voxel> Lipschitz<'a, T> {
    pub fn new(field: Field<'a, T>, hierarchy: &'a Hierarchy, isos: IsoSet) -> Self {
        let s = field.spacing();
        Lipschitz {
            field,
            hierarchy,
            isos,
            inv_spacing: [1.0 / s[0], 1.0 / s[1], 1.0 / s[2]],
        }
    }

    /// The cell's isotropic bound, from its corners.
    #[inline(always)]
    fn cell_bound(&self, b: &CellBounds) -> f64 {
        b.isotropic(self.inv_spacing)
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

impl<T: Voxel> Walk for Lipschitz<'_, T> {
    fn walk<S: Sink + ?Sized>(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut S,
        log: &mut RayLog,
    ) {
        let top = self.hierarchy.levels.len();
        let mut w = Walker::start_at(ray, seg.t0, self.field.cell_dims());
        let Some((mut q, first)) = Tracker::begin(&self.field, ray, &w, &self.isos, seg, sink, log)
        else {
            return;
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
                let exit = |k: usize| (w.node_exit(ray, self.hierarchy.shift(k)) - w.t()).max(0.0);
                if d > 0.0 && d > exit(k) {
                    break Action::StepWithin(k + 1, d);
                }
                let bound = if k == 0 {
                    let p = *probe.get_or_insert_with(|| Probe::take(&self.field, ray, &w, log));
                    self.cell_bound(&p.bounds())
                } else {
                    let level = &self.hierarchy.levels[k - 1];
                    level.iso(level.index_of_cell(w.cell_usize()))
                };
                let l = exit(k);
                let value = probe
                    .get_or_insert_with(|| Probe::take(&self.field, ray, &w, log))
                    .value;
                let dm = safe_step(q.gap(value), bound);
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
                    w.advance_within(ray, w.t() + d, self.hierarchy.shift(k));
                    m = k;
                    true
                }
                Action::Exit(k) => {
                    m = (k + 1).min(top);
                    w.leave_node(ray, self.hierarchy.shift(k))
                }
                Action::Solve => {
                    let p = probe.expect("sampled at the cell level");
                    if q.solve_cell(ray, w.cell(), &p.corners) == Flow::Stop {
                        return;
                    }
                    // The paper restarts at the cell level: m = min(-1 + 1, M).
                    m = 0;
                    w.leave_node(ray, 0)
                }
            };
            if !moved || q.past_end(w.t()) {
                log.exit(q.end());
                return;
            }
            probe = None;
        }
    }
}

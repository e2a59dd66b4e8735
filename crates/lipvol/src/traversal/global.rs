//! `global`: paper section 4.1. One Lipschitz bound `L` for the whole volume; from a point
//! with value `f`, no surface of any value `T_i` of the set lies within
//! `min_i |f - T_i| / L`. When that step would stay inside the current cell, the cell is
//! solved exactly instead (and left if it holds no more crossings).

use super::tracker::Tracker;
use super::{Probe, Walk, Walker};
use crate::bounds::safe_step;
use crate::crossing::{Flow, IsoSet, Segment, Sink};
use crate::field::Field;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct Global<'a, T: Voxel> {
    pub field: Field<'a, T>,
    pub isos: IsoSet,
    /// World-space isotropic bound over the whole volume.
    pub bound: f64,
}

impl<T: Voxel> Walk for Global<'_, T> {
    fn walk<S: Sink + ?Sized>(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut S,
        log: &mut RayLog,
    ) {
        let mut w = Walker::start_at(ray, seg.t0, self.field.cell_dims());
        let Some((mut q, mut probe)) =
            Tracker::begin(&self.field, ray, &w, &self.isos, seg, sink, log)
        else {
            return;
        };
        loop {
            let step = safe_step(q.gap(probe.value), self.bound);
            let cell_exit = w.node_exit(ray, 0);
            let moved = if w.t() + step > cell_exit {
                w.advance_to(ray, w.t() + step)
            } else {
                if q.solve_cell(ray, w.cell(), &probe.corners) == Flow::Stop {
                    return;
                }
                w.leave_node(ray, 0)
            };
            if !moved || q.past_end(w.t()) {
                log.exit(q.end());
                return;
            }
            probe = Probe::take(&self.field, ray, &w, log);
        }
    }
}

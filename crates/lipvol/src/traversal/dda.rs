//! `dda`: the exact reference. Every cell the ray passes through, in order (a 3-D DDA),
//! each solved by the shared tracker (which skips a cell whose value range holds no
//! iso-value of the set).

use super::tracker::Tracker;
use super::{Probe, Walk, Walker};
use crate::crossing::{Flow, IsoSet, Segment, Sink};
use crate::field::Field;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct Dda<'a, T: Voxel> {
    pub field: Field<'a, T>,
    pub isos: IsoSet,
}

impl<T: Voxel> Walk for Dda<'_, T> {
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
            if q.solve_cell(ray, w.cell(), &probe.corners) == Flow::Stop {
                return;
            }
            if !w.leave_node(ray, 0) || q.past_end(w.t()) {
                log.exit(q.end());
                return;
            }
            probe = Probe::take(&self.field, ray, &w, log);
        }
    }
}

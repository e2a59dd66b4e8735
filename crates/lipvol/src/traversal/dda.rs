//! `dda`: the exact reference. Every cell the ray passes through, in order (a 3-D DDA),
//! skipping a cell whose value range excludes the iso-value and solving the others exactly.

use super::{Entry, Probe, Traversal, Walker, enter};
use crate::cell::{CellTest, test_cell_with_corners};
use crate::field::Field;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct Dda<'a, T: Voxel> {
    pub field: Field<'a, T>,
    pub iso: f64,
}

impl<T: Voxel> Traversal for Dda<'_, T> {
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let mut w = Walker::start(ray, self.field.cell_dims());
        let (side, mut probe) = match enter(&self.field, ray, &w, self.iso, log) {
            Entry::Hit(t) => return Some(t),
            Entry::Side(s, p) => (s, p),
        };
        loop {
            if let CellTest::Hit(t) =
                test_cell_with_corners(ray, w.cell, &probe.corners, self.iso, side)
            {
                return Some(t);
            }
            if !w.leave_node(ray, 0) {
                log.exit(ray.t_max);
                return None;
            }
            probe = Probe::take(&self.field, ray, &w, log);
        }
    }
}

//! `global`: paper section 4.1. One Lipschitz bound `L` for the whole volume; from a point
//! with value `f`, no surface lies within `|f - T| / L`. When that step would stay inside
//! the current cell, the cell is solved exactly instead (and left if it holds no hit).

use super::{Entry, Probe, Traversal, Walker, enter};
use crate::bounds::safe_step;
use crate::cell::{CellTest, test_cell_with_corners};
use crate::field::Field;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct Global<'a, T: Voxel> {
    pub field: Field<'a, T>,
    pub iso: f64,
    /// World-space isotropic bound over the whole volume.
    pub bound: f64,
}

impl<T: Voxel> Traversal for Global<'_, T> {
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let mut w = Walker::start(ray, self.field.cell_dims());
        let (side, mut probe) = match enter(&self.field, ray, &w, self.iso, log) {
            Entry::Hit(t) => return Some(t),
            Entry::Side(s, p) => (s, p),
        };
        loop {
            let step = safe_step((probe.value - self.iso).abs(), self.bound);
            let cell_exit = w.node_exit(ray, 0);
            let moved = if w.t + step > cell_exit {
                w.advance_to(ray, w.t + step)
            } else {
                if let CellTest::Hit(t) =
                    test_cell_with_corners(ray, w.cell, &probe.corners, self.iso, side)
                {
                    return Some(t);
                }
                w.leave_node(ray, 0)
            };
            if !moved {
                log.exit(ray.t_max);
                return None;
            }
            probe = Probe::take(&self.field, ray, &w, log);
        }
    }
}

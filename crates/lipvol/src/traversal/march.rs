//! `march`: uniform ray marching, the baseline every acceleration in the paper is measured
//! against (paper sections 2.1.1-2.1.3 quote Levoy's octree, the min-max octree and
//! distance coding as fractions of ray-marching time; section 5.3 compares the Lipschitz
//! steps with its unit steps; NOTES.md section 8).
//!
//! The field is sampled at `t_k = t_min + k h / |d'|` (`h` = [`MethodOptions::step`] cells
//! of index-space distance along the ray, `|d'|` = cells per unit of `t`; the last sample is
//! at the exit `t_max`), each from the trilinear field of the cell holding the point
//! (NOTES.md section 1). The positions are computed from `k`, not by repeated addition, so
//! they do not drift. When a sample has left the side of `T` that the ray started on (equal
//! counts as left, as in the exact cell test), the crossing lies between it and the previous
//! sample, and it is solved exactly: the cells from the one holding the previous sample to
//! the one holding the new sample are given, in ray order, to the same exact cell test as
//! every other method (NOTES.md section 6). That test always solves a cell's full segment,
//! so whenever march reaches the cell of `dda`'s first hit without having stepped over an
//! earlier crossing, its hit is `dda`'s, bit for bit.
//!
//! Inexact: a feature thinner than the step (the surface entering and leaving between two
//! samples, a grazing ray, a thin wall) leaves both samples on the same side and is missed.
//! That is the accuracy/speed trade the paper's exact methods avoid. If the cells between
//! a changed pair hold no crossing (possible only through rounding, with the sample exactly
//! at `T`), marching goes on, still comparing later samples with the starting side.
//!
//! Field samples: one per march point. A solve reads the corners of each further cell it
//! tests, one sample each at the cell's entry; the last of those cells is the new sample's,
//! whose reading is not counted twice.

use super::{Entry, Probe, Traversal, Unsupported, Walker, enter};
use crate::cell::{CellTest, StartSide, test_cell_with_corners};
use crate::crossing::{Segment, Sink};
use crate::field::Field;
use crate::method::MethodOptions;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

pub struct March<'a, T: Voxel> {
    field: Field<'a, T>,
    iso: f64,
    /// Step in cells of index-space distance (validated: finite, at least
    /// [`MethodOptions::MIN_STEP`]).
    step: f64,
}

impl<'a, T: Voxel> March<'a, T> {
    pub fn new(field: Field<'a, T>, iso: f64, options: &MethodOptions) -> Self {
        March {
            field,
            iso,
            step: options.step.max(MethodOptions::MIN_STEP),
        }
    }

    /// The exact cell test over the cells from `from`'s (whose corners are `corners`) to the
    /// one holding `t_end`, in ray order; the first hit, if any.
    fn solve_between(
        &self,
        ray: &IndexRay,
        mut c: Walker,
        mut corners: [f64; 8],
        t_end: f64,
        side: StartSide,
        log: &mut RayLog,
    ) -> Option<f64> {
        loop {
            if let CellTest::Hit(t) =
                test_cell_with_corners(ray, c.cell(), &corners, self.iso, side)
            {
                return Some(t);
            }
            // A cell that starts exactly at `t_end` is the one holding the sample (the
            // walker's convention on faces), so it is tested too.
            if c.node_exit(ray, 0) > t_end || !c.leave_node(ray, 0) {
                return None;
            }
            log.sample(c.t());
            corners = self.field.corners(c.cell_usize());
        }
    }
}

impl<T: Voxel> Traversal for March<'_, T> {
    /// A sampling method answers first hits only.
    fn crossings(
        &self,
        _: &IndexRay,
        _: &Segment,
        _: &mut dyn Sink,
        _: &mut RayLog,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }

    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let dims = self.field.cell_dims();
        let mut w = Walker::start(ray, dims);
        let (side, mut probe) = match enter(&self.field, ray, &w, self.iso, log) {
            Entry::Hit(t) => return Some(t),
            Entry::Side(s, p) => (s, p),
        };
        // `cells_per_t > 0`: an index ray has a non-zero direction.
        let dt = self.step / ray.cells_per_t;
        let mut k = 0u64;
        loop {
            k += 1;
            // At a huge `t` the step may vanish in rounding: move on by at least one ulp,
            // so the loop always ends (after at most as many samples as the step implies).
            let t = (ray.t_min + k as f64 * dt).max(w.t().next_up());
            let prev = w;
            let last = t >= ray.t_max;
            if last {
                w.advance_to_exit(ray);
            } else {
                w.advance_to(ray, t);
            }
            let next = Probe::read(&self.field, ray, &w);
            // A changed side: solve the cells between the two samples exactly.
            let hit = if side.crossed(next.value - self.iso) {
                self.solve_between(ray, prev, probe.corners, w.t(), side, log)
            } else {
                None
            };
            if hit.is_some() {
                return hit;
            }
            log.sample(w.t());
            probe = next;
            if last {
                // The last sample is at the exit: the miss's last step ends there.
                return None;
            }
        }
    }
}

//! `lipschitz+`: lipvol's default — one threshold-independent octree used two ways.
//!
//! Every node stores its value range and its per-axis Lipschitz bounds (issue 5). The ray
//! walks the octree top-down (the [`super::minmax`] skeleton):
//!
//! 1. a node whose range excludes `T` is left to its exit, unsampled;
//! 2. a node of the finest stored level (4^3 cells) whose range holds `T` takes one
//!    directional Lipschitz step from the walker's position: with
//!    `B = min(|d'x| Lx + |d'y| Ly + |d'z| Lz, L_iso)` (NOTES.md section 2; the per-axis
//!    maxima of a node may come from different cells, so the isotropic bound can be the
//!    smaller), no crossing lies within `|f - T| / B`; if that reaches past the node's exit
//!    the node is left without testing any of its cells;
//! 3. otherwise its cells are visited in order and each one whose range holds `T` is solved
//!    exactly ([`crate::cell`]); the sample of step 2 is reused for the first of them.
//!
//! Why the Lipschitz step only at the finest level, and not at every level as the paper's
//! Fig. 5 does: a sample at a coarse node that holds `T` rarely buys a step that leaves it
//! (its bound is the largest gradient anywhere inside), while a range test costs no sample;
//! at single cells the exact test is as cheap as the Lipschitz test it would replace. The
//! measurements behind this are in docs/PERFORMANCE.md.

use super::Traversal;
use super::minmax::{RangePyramid, pyramid_first_hit};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// Level index (1 = the finest stored level) at which Lipschitz steps are tried.
pub const STEP_LEVEL: usize = 1;

pub struct LipschitzPlus<'a, T: Voxel> {
    field: Field<'a, T>,
    pyramid: RangePyramid<'a>,
}

impl<'a, T: Voxel> LipschitzPlus<'a, T> {
    pub fn new(field: Field<'a, T>, hierarchy: &'a Hierarchy, iso: f64) -> Self {
        LipschitzPlus {
            field,
            pyramid: RangePyramid {
                hierarchy,
                iso,
                step_level: Some(STEP_LEVEL),
            },
        }
    }
}

impl<T: Voxel> Traversal for LipschitzPlus<'_, T> {
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        pyramid_first_hit(&self.field, &self.pyramid, self.pyramid.iso, ray, log)
    }
}

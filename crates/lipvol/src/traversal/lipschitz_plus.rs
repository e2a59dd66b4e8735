//! `lipschitz+`: lipvol's default — one threshold-independent octree used two ways.
//!
//! Every node stores its value range and its per-axis Lipschitz bounds (issue 5). The ray
//! walks the octree top-down (the [`super::skeleton`]):
//!
//! 1. a node whose range excludes every value of the set is left to its exit, unsampled;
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

use super::skeleton::RangeOctree;
use crate::crossing::IsoSet;
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::volume::Voxel;

/// Level index (1 = the finest stored level) at which Lipschitz steps are tried.
pub const STEP_LEVEL: usize = 1;

/// `lipschitz+` is the range octree with Lipschitz steps at [`STEP_LEVEL`].
pub type LipschitzPlus<'a, T> = RangeOctree<'a, T>;

/// The `lipschitz+` method for `isos`.
pub fn lipschitz_plus<'a, T: Voxel>(
    field: Field<'a, T>,
    hierarchy: &'a Hierarchy,
    isos: IsoSet,
) -> LipschitzPlus<'a, T> {
    RangeOctree::new(field, hierarchy, isos, Some(STEP_LEVEL))
}

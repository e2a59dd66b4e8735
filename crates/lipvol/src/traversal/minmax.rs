//! `minmax`: the min-max octree (Wilhelms & Van Gelder 1992; Danskin & Hanrahan 1992),
//! paper section 2.1.2, one of the comparisons the paper only argues (NOTES.md section 8).
//!
//! Each node of the shared [`Hierarchy`] stores the value range of its cells (min of mins,
//! max of maxes, rounded outward to f32; NOTES.md section 3). A trilinear cell is a convex
//! combination of its corners, so a node whose range excludes `T` holds no surface
//! (NOTES.md section 2) and the ray skips to the node's exit. The traversal is the
//! top-down hierarchical DDA of [`super::skeleton`].
//!
//! No Lipschitz steps: the only decision is the range test. It does not depend on `T`, so
//! nothing is built per threshold.
//!
//! Field samples: one per cell solved (its 8 corners are read at the cell's entry); node
//! range look-ups read no field values and are not counted. The entry sample that fixes
//! the starting side is counted as for every method.
//!
//! For a set of iso-values a node may hold a crossing when its range contains any value
//! of the set (one binary search in the sorted set).

use super::skeleton::RangeOctree;
use crate::crossing::IsoSet;
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::volume::Voxel;

/// `minmax` is the range octree without Lipschitz steps.
pub type MinMax<'a, T> = RangeOctree<'a, T>;

/// The `minmax` method for `isos`.
pub fn minmax<'a, T: Voxel>(
    field: Field<'a, T>,
    hierarchy: &'a Hierarchy,
    isos: IsoSet,
) -> MinMax<'a, T> {
    RangeOctree::new(field, hierarchy, isos, None)
}

//! `levoy`: Levoy 1990, "Efficient ray tracing of volume data" (paper section 2.1.1,
//! NOTES.md section 8): a binary pyramid of occupied cells, rebuilt for every threshold.
//!
//! For threshold `T` a cell is *occupied* when its corner range contains `T`,
//! `min(V) <= T <= max(V)` (for a set of thresholds: any of them): the trilinear field is a convex combination of the corners
//! (NOTES.md section 2), so only occupied cells can hold the surface, and the test is the
//! same inclusive comparison, on the same f64 corners, that the exact cell test makes
//! before solving. Level 0 holds one bit per cell; level `m` is the OR of level `m - 1`
//! over `2 x 2 x 2` children, with `ceil(n / 2)` nodes per axis (no padding, as the
//! hierarchy is built; NOTES.md section 3), up to one root bit. Node `x` of level `m`
//! covers cells `x 2^m .. (x + 1) 2^m`, the [`crate::traversal::Walker`]'s node boxes.
//!
//! The traversal is `minmax`'s top-down hierarchical DDA
//! (`skeleton::pyramid_crossings`) on these bits: an empty node is left to its
//! exit, an occupied one descended, an occupied cell solved exactly (NOTES.md section 6).
//! Unlike `minmax`, the cell level is answered from the bits too, so an empty cell is
//! skipped without reading its corners.
//!
//! Cost model, as the paper describes Levoy's: the pyramid depends on `T`, so
//! [`crate::Scene::prepare`] builds it for each threshold (one pass over every cell's
//! corners, then the OR levels) and reports that time in
//! [`crate::Prepared::build_seconds`]. It takes one bit per cell (plus 1/7 for the upper
//! levels), against the 24 bytes per 8 cells of the threshold-independent hierarchy.
//!
//! Field samples: one per cell solved (its corners are read at the cell's entry); bit
//! look-ups are not field samples.

use rayon::prelude::*;

use super::Walk;
use super::skeleton::{SkipPyramid, pyramid_crossings};
use crate::crossing::{IsoSet, Segment, Sink};
use crate::field::Field;
use crate::hierarchy::halve;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// Finds the occupied cells of one row of cells, `(0.., y, z)`: a cell is occupied when
/// `min <= iso <= max` over its 8 corners, exactly the cell test's inclusive test on the
/// same f64 values. Each sample column `x` of the 4 sample rows around the cell row is
/// reduced to a min and a max first, so a cell costs 4 reads and a few vectorisable
/// `min`/`max`s instead of 8 corner reads.
pub(crate) struct RowOccupancy {
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// `occupied[x]` for the last row computed.
    pub occupied: Vec<bool>,
}

impl RowOccupancy {
    pub fn new(sample_dims: [usize; 3]) -> RowOccupancy {
        let n = sample_dims[0];
        RowOccupancy {
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            occupied: vec![false; n - 1],
        }
    }

    pub fn row<T: Voxel>(&mut self, field: &Field<'_, T>, isos: &IsoSet, y: usize, z: usize) {
        for (x, (lo, hi)) in self.lo.iter_mut().zip(self.hi.iter_mut()).enumerate() {
            let (a, b) = (field.at(x, y, z), field.at(x, y + 1, z));
            let (c, d) = (field.at(x, y, z + 1), field.at(x, y + 1, z + 1));
            *lo = a.min(b).min(c.min(d));
            *hi = a.max(b).max(c.max(d));
        }
        for (x, o) in self.occupied.iter_mut().enumerate() {
            let lo = self.lo[x].min(self.lo[x + 1]);
            let hi = self.hi[x].max(self.hi[x + 1]);
            *o = isos.any_in(lo, hi);
        }
    }
}

/// One level of bits: node `(x, y, z)` is bit `x % 64` of word
/// `x / 64 + words_per_row * (y + dims[1] * z)`; rows are padded to whole words so that
/// planes can be filled in parallel.
#[derive(Clone, Debug)]
pub struct BitLevel {
    pub shift: u32,
    pub dims: [usize; 3],
    words_per_row: usize,
    words: Vec<u64>,
}

impl BitLevel {
    fn empty(shift: u32, dims: [usize; 3]) -> BitLevel {
        let words_per_row = dims[0].div_ceil(64);
        BitLevel {
            shift,
            dims,
            words_per_row,
            words: vec![0; words_per_row * dims[1] * dims[2]],
        }
    }

    /// Words of one plane of constant z.
    fn plane_words(&self) -> usize {
        self.words_per_row * self.dims[1]
    }

    #[inline(always)]
    pub fn get(&self, x: usize, y: usize, z: usize) -> bool {
        let w = self.words[x / 64 + self.words_per_row * (y + self.dims[1] * z)];
        (w >> (x % 64)) & 1 != 0
    }

    /// Number of set bits.
    pub fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }
}

/// Levoy's occupancy pyramid for one threshold, finest level (cells) first.
#[derive(Clone, Debug)]
pub struct Occupancy {
    pub isos: IsoSet,
    pub levels: Vec<BitLevel>,
}

impl Occupancy {
    /// Builds the pyramid of cells whose corner range contains a value of `isos`.
    pub fn build<T: Voxel>(field: &Field<'_, T>, isos: IsoSet) -> Occupancy {
        let cells = field.cell_dims();
        let mut base = BitLevel::empty(0, cells);
        let (wpr, plane) = (base.words_per_row, base.plane_words());
        base.words.par_chunks_mut(plane).enumerate().for_each_init(
            || RowOccupancy::new(field.dims()),
            |occ, (z, words)| {
                for y in 0..cells[1] {
                    occ.row(field, &isos, y, z);
                    let row = &mut words[y * wpr..(y + 1) * wpr];
                    for (x, _) in occ.occupied.iter().enumerate().filter(|(_, o)| **o) {
                        row[x / 64] |= 1 << (x % 64);
                    }
                }
            },
        );
        let mut levels = vec![base];
        while let Some(child) = levels.last().filter(|l| l.dims != [1, 1, 1]) {
            let mut parent = BitLevel::empty(child.shift + 1, halve(child.dims, 1));
            let (dims, wpr, plane) = (parent.dims, parent.words_per_row, parent.plane_words());
            parent
                .words
                .par_chunks_mut(plane)
                .enumerate()
                .for_each(|(z, words)| {
                    for y in 0..dims[1] {
                        for x in 0..dims[0] {
                            if any_child(child, x, y, z) {
                                words[y * wpr + x / 64] |= 1 << (x % 64);
                            }
                        }
                    }
                });
            levels.push(parent);
        }
        Occupancy { isos, levels }
    }

    /// Bytes of stored bits.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|l| l.words.len() * 8).sum()
    }
}

/// OR of the (up to 8) children of parent node `(x, y, z)`.
fn any_child(child: &BitLevel, x: usize, y: usize, z: usize) -> bool {
    let d = child.dims;
    for cz in (2 * z)..(2 * z + 2).min(d[2]) {
        for cy in (2 * y)..(2 * y + 2).min(d[1]) {
            for cx in (2 * x)..(2 * x + 2).min(d[0]) {
                if child.get(cx, cy, cz) {
                    return true;
                }
            }
        }
    }
    false
}

impl SkipPyramid for Occupancy {
    #[inline(always)]
    fn top(&self) -> usize {
        self.levels.len() - 1
    }

    #[inline(always)]
    fn shift(&self, k: usize) -> u32 {
        self.levels[k].shift
    }

    #[inline(always)]
    fn may_contain(&self, k: usize, c: [usize; 3]) -> bool {
        let l = &self.levels[k];
        let s = l.shift;
        l.get(c[0] >> s, c[1] >> s, c[2] >> s)
    }
}

/// The traversal owns its pyramid: it lives exactly as long as the prepared threshold.
pub struct Levoy<'a, T: Voxel> {
    field: Field<'a, T>,
    occupancy: Occupancy,
}

impl<'a, T: Voxel> Levoy<'a, T> {
    /// Builds the occupancy pyramid for `iso` (the per-threshold cost).
    pub fn new(field: Field<'a, T>, iso: f64) -> Self {
        Levoy::with_isos(field, IsoSet::one(iso))
    }

    /// Builds the occupancy pyramid for a set of iso-values.
    pub fn with_isos(field: Field<'a, T>, isos: IsoSet) -> Self {
        Levoy {
            occupancy: Occupancy::build(&field, isos),
            field,
        }
    }

    pub fn occupancy(&self) -> &Occupancy {
        &self.occupancy
    }
}

impl<T: Voxel> Walk for Levoy<'_, T> {
    fn walk<S: Sink + ?Sized>(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut S,
        log: &mut RayLog,
    ) {
        let o = &self.occupancy;
        pyramid_crossings(&self.field, o, &o.isos, ray, seg, sink, log);
    }

    fn held_bytes(&self) -> usize {
        self.occupancy.memory_bytes()
    }
}

//! Traversal methods: how a ray finds its crossings.
//!
//! The layers, bottom up (each with its own contract):
//!
//! 1. [`Walker`] (`walker.rs`): a ray parameter plus the integer cell holding it; private
//!    state, started at any `t`, moved only by its own moves, one boundary rule
//!    (`leave_box`).
//! 2. The methods (one file each) decide which cells to skip and how they prove it; the
//!    top-down skeleton shared by `minmax`, `lipschitz+` and `levoy`, with its pyramids, is
//!    [`skeleton`].
//! 3. The crossings query ([`crate::crossing`]): every exact method answers
//!    [`Traversal::crossings`] for a set of iso-values along a segment, solving the cells
//!    it cannot skip with the one per-ray state machine of [`tracker`], so all of them
//!    deliver `dda`'s crossings. The first hit is that query with a sink that stops at the
//!    first crossing.
//!
//! The two sampling methods (`march`, `macrocell`) are the inexact baselines: they decide
//! where to look from point samples, so they can miss features thinner than their step.
//! They answer only the first hit of one iso-value from the ray's entry (what they are
//! measured for); [`Traversal::crossings`] refuses them ([`Unsupported`]).
//!
//! | method | skips by | per-threshold build | exact |
//! | --- | --- | --- | --- |
//! | [`dda`] | nothing (every cell in order; the exact reference) | none | yes |
//! | [`global`] | one global Lipschitz bound (paper section 4.1) | none | yes |
//! | [`lipschitz`] | the Lipschitz octree, isotropic bounds (paper Fig. 5, NOTES.md section 5) | none | yes |
//! | `lipschitz+` ([`lipschitz_plus`]) | the same octree's finest nodes: leaps over forward boxes of a per-threshold, per-octant Chebyshev distance between 4^3-cell nodes ([`leap`]), directional Lipschitz steps in the nodes that may hold the surface, exact cells | the leap map, from the node ranges (1/64 of the cells), cached per threshold | yes |
//! | [`march`] | nothing: uniform samples every `step` cells, cells solved exactly only between samples on opposite sides (the paper's ray-marching baseline) | none | no |
//! | [`minmax`] | the same octree's value ranges only: min-max octree, top-down hierarchical DDA (Wilhelms & Van Gelder 1992; paper section 2.1.2) | none | yes |
//! | [`levoy`] | a binary pyramid of occupied cells (Levoy 1990; paper section 2.1.1) | the occupancy pyramid | yes |
//! | [`distance`] | leaps of a per-cell Chebyshev distance to the nearest occupied cell (Zuiderveld et al. 1992; paper section 2.1.3) | the distance map | yes |
//! | [`macrocell`] | value ranges of 8^3-cell blocks, one level; samples every `step` cells plus bisection inside active blocks (Open VKL, OpenVDB) | none (the block grid is built once per scene) | no |

pub(crate) mod chessboard;
pub mod dda;
pub mod distance;
pub mod global;
pub mod leap;
pub mod levoy;
pub mod lipschitz;
pub mod lipschitz_plus;
pub mod macrocell;
pub mod march;
pub mod minmax;
pub mod skeleton;
pub(crate) mod tracker;
pub mod walker;

use crate::bounds::CellBounds;
use crate::cell::StartSide;
use crate::crossing::{FirstHit, Segment, Sink};
use crate::field::{Field, trilinear};
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;
pub use walker::Walker;

/// A method that answers only first hits (the sampling baselines) was asked for crossings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unsupported;

/// A way of finding a ray's crossings of a set of iso-values, prepared for that set.
pub trait Traversal: Sync {
    /// Delivers the crossings along `seg` of the clipped ray to `sink`, in order, until it
    /// stops (see [`crate::crossing`]). Field samples and steps are recorded in `log`.
    fn crossings(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut dyn Sink,
        log: &mut RayLog,
    ) -> Result<(), Unsupported>;

    /// The ray parameter of the first crossing of any value of the set on the clipped ray,
    /// or `None`.
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let mut first = FirstHit::default();
        self.crossings(ray, &Segment::WHOLE, &mut first, log).ok()?;
        first.hit.map(|c| c.t)
    }

    /// Bytes of per-threshold structures this traversal holds (`levoy`'s occupancy bits,
    /// `distance`'s map); 0 for the threshold-independent methods. `lipschitz+`'s leap
    /// maps live in the scene's cache and are counted there
    /// ([`crate::Scene::leap_cache_usage`]).
    fn held_bytes(&self) -> usize {
        0
    }

    /// Builds now, in parallel, what this traversal would otherwise build lazily for the
    /// first ray whose direction lies in one of `octants` (bit `o` for octant `o`, as
    /// [`leap::LeapMap::octant_of`] numbers them): `lipschitz+`'s forward distances. Only
    /// where the work happens changes, not any result; a no-op for the other methods.
    fn prepare_octants(&self, _octants: u8) {}
}

/// An exact method's walk along one ray, generic over the sink: every exact method is a
/// [`Traversal`] through it, and its first hit is the same walk compiled with the
/// [`FirstHit`] sink, whose stop the compiler sees (the primary rays' path, with no call
/// through `dyn Sink` per crossing).
pub(crate) trait Walk: Sync {
    fn walk<S: Sink + ?Sized>(&self, ray: &IndexRay, seg: &Segment, sink: &mut S, log: &mut RayLog);

    /// [`Traversal::held_bytes`].
    fn held_bytes(&self) -> usize {
        0
    }

    /// [`Traversal::prepare_octants`].
    fn prepare_octants(&self, _octants: u8) {}
}

impl<W: Walk> Traversal for W {
    #[inline]
    fn crossings(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut dyn Sink,
        log: &mut RayLog,
    ) -> Result<(), Unsupported> {
        self.walk(ray, seg, sink, log);
        Ok(())
    }

    #[inline]
    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let mut first = FirstHit::default();
        self.walk(ray, &Segment::WHOLE, &mut first, log);
        first.hit.map(|c| c.t)
    }

    fn held_bytes(&self) -> usize {
        Walk::held_bytes(self)
    }

    fn prepare_octants(&self, octants: u8) {
        Walk::prepare_octants(self, octants)
    }
}

/// The corners of the walker's current cell and the field value at its position, read
/// once per position (one field sample).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Probe {
    pub corners: [f64; 8],
    pub value: f64,
}

impl Probe {
    /// Reads the field at the walker's position and records the sample.
    #[inline(always)]
    pub fn take<T: Voxel>(
        field: &Field<'_, T>,
        ray: &IndexRay,
        w: &Walker,
        log: &mut RayLog,
    ) -> Probe {
        log.sample(w.t());
        Probe::read(field, ray, w)
    }

    /// Reads the field at the walker's position without recording a sample.
    #[inline(always)]
    pub fn read<T: Voxel>(field: &Field<'_, T>, ray: &IndexRay, w: &Walker) -> Probe {
        Probe::from_corners(field.corners(w.cell_usize()), ray, w)
    }

    /// The probe at the walker's position from its cell's corners, already read.
    #[inline(always)]
    pub fn from_corners(corners: [f64; 8], ray: &IndexRay, w: &Walker) -> Probe {
        let p = ray.at(w.t());
        let c = w.cell();
        let local = [p[0] - c[0] as f64, p[1] - c[1] as f64, p[2] - c[2] as f64];
        Probe {
            corners,
            value: trilinear(&corners, local),
        }
    }

    #[inline(always)]
    pub fn bounds(&self) -> CellBounds {
        CellBounds::from_corners(&self.corners)
    }
}

/// The first sample of a sampling method: the side of `iso` at the ray's entry, or a hit
/// right there when the entry point lies on the surface.
pub(crate) enum Entry {
    Hit(f64),
    Side(StartSide, Probe),
}

#[inline(always)]
pub(crate) fn enter<T: Voxel>(
    field: &Field<'_, T>,
    ray: &IndexRay,
    w: &Walker,
    iso: f64,
    log: &mut RayLog,
) -> Entry {
    let probe = Probe::take(field, ray, w, log);
    match StartSide::of(probe.value, iso) {
        None => Entry::Hit(w.t()),
        Some(side) => Entry::Side(side, probe),
    }
}

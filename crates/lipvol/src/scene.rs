//! A scene: a volume plus its threshold-independent hierarchy, ready to cast rays for any
//! iso-value with any method.
//!
//! [`Scene::new`] checks the samples and builds the hierarchy once. [`Scene::prepare`]
//! picks a method for one threshold (building whatever that method needs per threshold,
//! timed apart); the result, a [`Prepared`], casts rays and gives shading gradients.
//! [`Scene::prepare_with`] does the same with [`MethodOptions`] (the sampling step of the
//! inexact methods), and [`Scene::prepare_set`] for a set of iso-values at once (for the
//! crossings query, [`Prepared::crossings`]).
//!
//! Per-threshold structures (`levoy`'s occupancy pyramid, `distance`'s map) are owned by
//! the boxed traversal inside [`Prepared`], so they live exactly as long as the threshold
//! they were built for. The `macrocell` block grid does not depend on the threshold: it is
//! built on first use, kept in the scene, and timed apart
//! ([`Scene::macrocell_build_seconds`]) so that `build_seconds` stays a per-threshold cost.

use std::sync::OnceLock;
use std::time::Instant;

use crate::crossing::{IsoSet, Segment, Sink};
use crate::cull::ActiveBoxes;
use crate::error::{Error, Result};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::method::{Method, MethodOptions};
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::traversal::Traversal;
use crate::traversal::dda::Dda;
use crate::traversal::distance::Distance;
use crate::traversal::global::Global;
use crate::traversal::leap::LeapCache;
use crate::traversal::levoy::Levoy;
use crate::traversal::lipschitz::Lipschitz;
use crate::traversal::lipschitz_plus::LipschitzPlus;
use crate::traversal::macrocell::{Macrocell, MacrocellGrid};
use crate::traversal::march::March;
use crate::traversal::minmax::minmax;
use crate::volume::{AnyVolume, Grid, Voxel};
use crate::with_volume;

pub struct Scene {
    volume: AnyVolume,
    hierarchy: Hierarchy,
    /// The `macrocell` method's block ranges, built on first use (most scenes never need
    /// them, and a `OnceLock` lets a shared `&Scene` build them once across threads).
    macrocells: OnceLock<MacrocellGrid>,
    /// `lipschitz+`'s leap maps of the iso-sets used last (bounded; see [`LEAP_CACHE_SHARE`]).
    leap_maps: LeapCache,
}

/// The share of the volume's bytes the cached leap maps may hold (one map is always kept):
/// a map takes 1/128 byte per cell for each octant of ray directions built (1-2 for most
/// views) plus its cell masks (8 bytes per active node), so 5% holds two or three maps of a
/// `u8` volume viewed from one side.
pub const LEAP_CACHE_SHARE: f64 = 0.05;

impl Scene {
    /// Checks that every sample is finite and builds the hierarchy.
    pub fn new(volume: AnyVolume) -> Result<Scene> {
        if let Some((count, first)) = volume.non_finite() {
            return Err(Error::NonFinite { count, first });
        }
        let hierarchy = with_volume!(&volume, v => Hierarchy::build(&Field::new(v)));
        Ok(Scene::assemble(volume, hierarchy))
    }

    /// The scene of checked parts, its per-threshold caches empty.
    fn assemble(volume: AnyVolume, hierarchy: Hierarchy) -> Scene {
        let budget = (LEAP_CACHE_SHARE * volume.byte_size() as f64) as usize;
        Scene {
            volume,
            hierarchy,
            macrocells: OnceLock::new(),
            leap_maps: LeapCache::new(budget),
        }
    }

    /// A scene over a hierarchy built before (a loaded index, see
    /// [`Hierarchy::from_index_bytes`], which checks that it belongs to `volume`).
    pub fn with_hierarchy(volume: AnyVolume, hierarchy: Hierarchy) -> Result<Scene> {
        if let Some((count, first)) = volume.non_finite() {
            return Err(Error::NonFinite { count, first });
        }
        if hierarchy.cell_dims != volume.grid().cell_dims() {
            return Err(Error::Invalid(format!(
                "the hierarchy covers {:?} cells, the volume has {:?}",
                hierarchy.cell_dims,
                volume.grid().cell_dims()
            )));
        }
        Ok(Scene::assemble(volume, hierarchy))
    }

    /// Caps the cache of leap maps at `bytes` (a memory budget's share), below its usual
    /// [`LEAP_CACHE_SHARE`] of the volume's bytes; the map in use is always kept.
    pub fn cap_leap_cache(&mut self, bytes: usize) {
        let share = (LEAP_CACHE_SHARE * self.volume.byte_size() as f64) as usize;
        self.leap_maps = LeapCache::new(share.min(bytes));
    }

    pub fn volume(&self) -> &AnyVolume {
        &self.volume
    }

    pub fn grid(&self) -> &Grid {
        self.volume.grid()
    }

    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// The `macrocell` method's block grid, built on the first call.
    pub fn macrocells(&self) -> &MacrocellGrid {
        self.macrocells
            .get_or_init(|| with_volume!(&self.volume, v => MacrocellGrid::build(&Field::new(v))))
    }

    /// `lipschitz+`'s cached leap maps now: how many, and their bytes (bounded by
    /// [`LEAP_CACHE_SHARE`] of the volume's bytes, or one map).
    pub fn leap_cache_usage(&self) -> (usize, usize) {
        self.leap_maps.usage()
    }

    /// The bytes the cache of leap maps counts against its budget: its usage, with the
    /// newest map's reserved octants ([`crate::traversal::leap::RESERVED_OCTANTS`]) that
    /// its frames build (a memory budget checks these before any ray is cast).
    pub fn leap_cache_counted_bytes(&self) -> usize {
        self.leap_maps.counted_bytes()
    }

    /// Build time of the macrocell grid, or `None` while it has not been built. It is
    /// threshold-independent, like [`Hierarchy::build_seconds`], so it is not part of any
    /// [`Prepared::build_seconds`].
    pub fn macrocell_build_seconds(&self) -> Option<f64> {
        self.macrocells.get().map(|g| g.build_seconds)
    }

    /// Prepares `method` for threshold `iso`, with default [`MethodOptions`].
    pub fn prepare(&self, method: Method, iso: f64) -> Result<Prepared<'_>> {
        self.prepare_with(method, iso, &MethodOptions::default())
    }

    /// Prepares `method` for threshold `iso` with `options`; refuses a non-finite `iso` and
    /// invalid options.
    pub fn prepare_with(
        &self,
        method: Method,
        iso: f64,
        options: &MethodOptions,
    ) -> Result<Prepared<'_>> {
        if !iso.is_finite() {
            return Err(Error::BadIso(iso));
        }
        self.prepare_set(method, &[iso], options)
    }

    /// Prepares `method` for a set of iso-values (sorted here; see [`IsoSet::new`] for
    /// what is refused). The sampling methods answer one iso-value only.
    pub fn prepare_set(
        &self,
        method: Method,
        isos: &[f64],
        options: &MethodOptions,
    ) -> Result<Prepared<'_>> {
        let isos = IsoSet::new(isos)?;
        options.validate()?;
        if !method.is_exact() && isos.len() > 1 {
            return Err(Error::Invalid(format!(
                "method {method} samples the field for one iso-value at a time; {} were given (use an exact method)",
                isos.len()
            )));
        }
        // Threshold-independent and cached: built (once) before the per-threshold clock.
        if method == Method::Macrocell {
            self.macrocells();
        }
        let start = Instant::now();
        let (traversal, gradient) = with_volume!(&self.volume, v => {
            let field = Field::new(v);
            let parts = Parts { hierarchy: &self.hierarchy, macrocells: &self.macrocells, leap_maps: &self.leap_maps };
            (make_traversal(field, parts, method, &isos, options), Box::new(field) as Box<dyn GradientSource + '_>)
        });
        // Frame culling narrows a ray's interval: the exact methods only (see `cull.rs`).
        let cull_boxes = method
            .is_exact()
            .then(|| ActiveBoxes::build(&self.hierarchy, &isos));
        Ok(Prepared {
            traversal,
            gradient,
            grid: *self.grid(),
            iso: isos.values()[0],
            isos,
            method,
            options: *options,
            cull_boxes,
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }
}

/// The scene's threshold-independent structures a traversal may borrow.
#[derive(Clone, Copy)]
struct Parts<'a> {
    hierarchy: &'a Hierarchy,
    macrocells: &'a OnceLock<MacrocellGrid>,
    leap_maps: &'a LeapCache,
}

/// Builds the traversal; per-threshold structures are built here (inside the timed part).
fn make_traversal<'a, T: Voxel>(
    field: Field<'a, T>,
    parts: Parts<'a>,
    method: Method,
    isos: &IsoSet,
    options: &MethodOptions,
) -> Box<dyn Traversal + 'a> {
    let hierarchy = parts.hierarchy;
    let isos = isos.clone();
    // The sampling methods take one value (checked by `prepare_set`).
    let iso = isos.values()[0];
    match method {
        Method::Dda => Box::new(Dda { field, isos }),
        Method::Global => Box::new(Global {
            field,
            isos,
            bound: hierarchy.global_isotropic(),
        }),
        Method::Lipschitz => Box::new(Lipschitz::new(field, hierarchy, isos)),
        Method::LipschitzPlus => {
            let map = parts.leap_maps.get_or_build(hierarchy, &isos);
            Box::new(LipschitzPlus::new(field, hierarchy, map))
        }
        Method::March => Box::new(March::new(field, iso, options)),
        Method::MinMax => Box::new(minmax(field, hierarchy, isos)),
        Method::Levoy => Box::new(Levoy::with_isos(field, isos)),
        Method::Distance => Box::new(Distance::with_isos(field, isos)),
        Method::Macrocell => {
            // Already built by `prepare_set`, outside the per-threshold clock.
            let grid = parts
                .macrocells
                .get_or_init(|| MacrocellGrid::build(&field));
            Box::new(Macrocell::new(field, grid, iso, options))
        }
    }
}

/// The shading gradient at an index-space point, whatever the sample type.
pub trait GradientSource: Sync {
    fn gradient(&self, p: [f64; 3]) -> [f64; 3];
    /// The trilinear value (for caps and colour by value).
    fn value(&self, p: [f64; 3]) -> f64;
}

impl<T: Voxel> GradientSource for Field<'_, T> {
    fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        self.smooth_gradient(p)
    }
    fn value(&self, p: [f64; 3]) -> f64 {
        Field::value(self, p)
    }
}

/// A method ready for one threshold.
pub struct Prepared<'a> {
    traversal: Box<dyn Traversal + 'a>,
    gradient: Box<dyn GradientSource + 'a>,
    pub grid: Grid,
    /// The smallest iso-value of the set (the only one, when prepared for one).
    pub iso: f64,
    /// Every iso-value, ascending: a crossing's iso index points into it.
    pub isos: IsoSet,
    pub method: Method,
    /// The options it was prepared with.
    pub options: MethodOptions,
    /// The active nodes' boxes that frame culling projects ([`crate::cull`]); `None` for
    /// the sampling methods, which are not culled.
    pub cull_boxes: Option<ActiveBoxes>,
    /// Time spent preparing the threshold: the per-threshold structures (`levoy`,
    /// `distance`, `lipschitz+`'s leap map, and every exact method's culling boxes); close to 0 for threshold-independent methods. The scene's own
    /// structures are timed apart ([`Hierarchy::build_seconds`],
    /// [`Scene::macrocell_build_seconds`]).
    pub build_seconds: f64,
}

impl Prepared<'_> {
    /// Bytes of the per-threshold structures this preparation holds itself (`levoy`'s
    /// occupancy bits, `distance`'s map); `lipschitz+`'s leap maps are the scene's
    /// ([`Scene::leap_cache_usage`]).
    pub fn held_bytes(&self) -> usize {
        self.traversal.held_bytes()
    }

    /// Builds what the traversal would otherwise build lazily for the first ray of each
    /// octant in `octants` (`lipschitz+`'s forward distances,
    /// [`crate::traversal::Traversal::prepare_octants`]); the same results either way.
    pub fn prepare_octants(&self, octants: u8) {
        self.traversal.prepare_octants(octants);
    }

    /// First hit of a clipped index-space ray.
    #[inline]
    pub fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        self.traversal.first_hit(ray, log)
    }

    /// The crossings of the prepared iso-values along `seg` of a clipped index-space ray,
    /// delivered in order to `sink` until it stops (see [`crate::crossing`]). Refused for
    /// the sampling methods, which answer first hits only.
    #[inline]
    pub fn crossings(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut dyn Sink,
        log: &mut RayLog,
    ) -> Result<()> {
        self.traversal
            .crossings(ray, seg, sink, log)
            .map_err(|_| self.unsupported())
    }

    /// Whether [`Prepared::crossings`] is answered (the exact methods).
    pub fn answers_crossings(&self) -> bool {
        self.method.is_exact()
    }

    fn unsupported(&self) -> Error {
        Error::Invalid(format!(
            "method {} samples the field and answers only the first hit from the ray's entry; use an exact method (dda, global, lipschitz, lipschitz+, minmax, levoy, distance)",
            self.method
        ))
    }

    /// The field's trilinear value at an index-space point (clamped into the volume).
    #[inline]
    pub fn value(&self, p: [f64; 3]) -> f64 {
        self.gradient.value(p)
    }

    /// World-space shading gradient at an index-space point.
    #[inline]
    pub fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        self.grid.gradient_to_world(self.gradient.gradient(p))
    }
}

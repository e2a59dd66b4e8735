//! A scene: a volume plus its threshold-independent hierarchy, ready to cast rays for any
//! iso-value with any method.
//!
//! [`Scene::new`] checks the samples and builds the hierarchy once. [`Scene::prepare`]
//! picks a method for one threshold (building whatever that method needs per threshold,
//! timed apart); the result, a [`Prepared`], casts rays and gives shading gradients.
//! [`Scene::prepare_with`] does the same with [`MethodOptions`] (the sampling step of the
//! inexact methods).
//!
//! Per-threshold structures (`levoy`'s occupancy pyramid, `distance`'s map) are owned by
//! the boxed traversal inside [`Prepared`], so they live exactly as long as the threshold
//! they were built for. The `macrocell` block grid does not depend on the threshold: it is
//! built on first use, kept in the scene, and timed apart
//! ([`Scene::macrocell_build_seconds`]) so that `build_seconds` stays a per-threshold cost.

use std::sync::OnceLock;
use std::time::Instant;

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
use crate::traversal::levoy::Levoy;
use crate::traversal::lipschitz::Lipschitz;
use crate::traversal::lipschitz_plus::LipschitzPlus;
use crate::traversal::macrocell::{Macrocell, MacrocellGrid};
use crate::traversal::march::March;
use crate::traversal::minmax::MinMax;
use crate::volume::{AnyVolume, Grid, Voxel};
use crate::with_volume;

pub struct Scene {
    volume: AnyVolume,
    hierarchy: Hierarchy,
    /// The `macrocell` method's block ranges, built on first use (most scenes never need
    /// them, and a `OnceLock` lets a shared `&Scene` build them once across threads).
    macrocells: OnceLock<MacrocellGrid>,
}

impl Scene {
    /// Checks that every sample is finite and builds the hierarchy.
    pub fn new(volume: AnyVolume) -> Result<Scene> {
        if let Some((count, first)) = volume.non_finite() {
            return Err(Error::NonFinite { count, first });
        }
        let hierarchy = with_volume!(&volume, v => Hierarchy::build(&Field::new(v)));
        Ok(Scene {
            volume,
            hierarchy,
            macrocells: OnceLock::new(),
        })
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
        options.validate()?;
        // Threshold-independent and cached: built (once) before the per-threshold clock.
        if method == Method::Macrocell {
            self.macrocells();
        }
        let start = Instant::now();
        let (traversal, gradient) = with_volume!(&self.volume, v => {
            let field = Field::new(v);
            let parts = Parts { hierarchy: &self.hierarchy, macrocells: &self.macrocells };
            (make_traversal(field, parts, method, iso, options), Box::new(field) as Box<dyn GradientSource + '_>)
        });
        Ok(Prepared {
            traversal,
            gradient,
            grid: *self.grid(),
            iso,
            method,
            options: *options,
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }
}

/// The scene's threshold-independent structures a traversal may borrow.
#[derive(Clone, Copy)]
struct Parts<'a> {
    hierarchy: &'a Hierarchy,
    macrocells: &'a OnceLock<MacrocellGrid>,
}

/// Builds the traversal; per-threshold structures are built here (inside the timed part).
fn make_traversal<'a, T: Voxel>(
    field: Field<'a, T>,
    parts: Parts<'a>,
    method: Method,
    iso: f64,
    options: &MethodOptions,
) -> Box<dyn Traversal + 'a> {
    let hierarchy = parts.hierarchy;
    match method {
        Method::Dda => Box::new(Dda { field, iso }),
        Method::Global => Box::new(Global {
            field,
            iso,
            bound: hierarchy.global_isotropic(),
        }),
        Method::Lipschitz => Box::new(Lipschitz::new(field, hierarchy, iso)),
        Method::LipschitzPlus => Box::new(LipschitzPlus::new(field, hierarchy, iso)),
        Method::March => Box::new(March::new(field, iso, options)),
        Method::MinMax => Box::new(MinMax::new(field, hierarchy, iso)),
        Method::Levoy => Box::new(Levoy::new(field, iso)),
        Method::Distance => Box::new(Distance::new(field, iso)),
        Method::Macrocell => {
            // Already built by `prepare_with`, outside the per-threshold clock.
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
}

impl<T: Voxel> GradientSource for Field<'_, T> {
    fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        self.smooth_gradient(p)
    }
}

/// A method ready for one threshold.
pub struct Prepared<'a> {
    traversal: Box<dyn Traversal + 'a>,
    gradient: Box<dyn GradientSource + 'a>,
    pub grid: Grid,
    pub iso: f64,
    pub method: Method,
    /// The options it was prepared with.
    pub options: MethodOptions,
    /// Time spent preparing the threshold: the per-threshold structures (`levoy`,
    /// `distance`); close to 0 for threshold-independent methods. The scene's own
    /// structures are timed apart ([`Hierarchy::build_seconds`],
    /// [`Scene::macrocell_build_seconds`]).
    pub build_seconds: f64,
}

impl Prepared<'_> {
    /// First hit of a clipped index-space ray.
    #[inline]
    pub fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        self.traversal.first_hit(ray, log)
    }

    /// World-space shading gradient at an index-space point.
    #[inline]
    pub fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        self.grid.gradient_to_world(self.gradient.gradient(p))
    }
}

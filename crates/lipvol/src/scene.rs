//! A scene: a volume plus its threshold-independent hierarchy, ready to cast rays for any
//! iso-value with any method.
//!
//! [`Scene::new`] checks the samples and builds the hierarchy once. [`Scene::prepare`]
//! picks a method for one threshold (building whatever that method needs per threshold,
//! timed apart); the result, a [`Prepared`], casts rays and gives shading gradients.

use std::time::Instant;

use crate::error::{Error, Result};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::method::Method;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::traversal::Traversal;
use crate::traversal::dda::Dda;
use crate::traversal::global::Global;
use crate::traversal::lipschitz::{Lipschitz, LipschitzPlus};
use crate::volume::{AnyVolume, Grid, Voxel};
use crate::with_volume;

pub struct Scene {
    volume: AnyVolume,
    hierarchy: Hierarchy,
}

impl Scene {
    /// Checks that every sample is finite and builds the hierarchy.
    pub fn new(volume: AnyVolume) -> Result<Scene> {
        if let Some((count, first)) = volume.non_finite() {
            return Err(Error::NonFinite { count, first });
        }
        let hierarchy = with_volume!(&volume, v => Hierarchy::build(&Field::new(v)));
        Ok(Scene { volume, hierarchy })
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

    /// Prepares `method` for threshold `iso`.
    pub fn prepare(&self, method: Method, iso: f64) -> Result<Prepared<'_>> {
        if !iso.is_finite() {
            return Err(Error::BadIso(iso));
        }
        let start = Instant::now();
        let (traversal, gradient) = with_volume!(&self.volume, v => {
            let field = Field::new(v);
            (make_traversal(field, &self.hierarchy, method, iso), Box::new(field) as Box<dyn GradientSource + '_>)
        });
        Ok(Prepared {
            traversal,
            gradient,
            grid: *self.grid(),
            iso,
            method,
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }
}

fn make_traversal<'a, T: Voxel>(
    field: Field<'a, T>,
    hierarchy: &'a Hierarchy,
    method: Method,
    iso: f64,
) -> Box<dyn Traversal + 'a> {
    match method {
        Method::Dda => Box::new(Dda { field, iso }),
        Method::Global => Box::new(Global {
            field,
            iso,
            bound: hierarchy.global_isotropic(),
        }),
        Method::Lipschitz => Box::new(Lipschitz::new(field, hierarchy, iso)),
        Method::LipschitzPlus => Box::new(LipschitzPlus::new(field, hierarchy, iso)),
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
    /// Time spent on per-threshold structures (0 for threshold-independent methods).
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
        self.gradient.gradient(p)
    }
}

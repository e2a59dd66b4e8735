//! Colour by a field at the hit: a colormap ([`crate::colormap`]) over the rendered
//! field's own value, its gradient magnitude, or a second volume on the same grid
//! (temperature on a density surface, a label), instead of one colour per surface.
//!
//! The second volume shares the grid's index space, so the hit's index point `p(t)` is its
//! point too: its value there is the trilinear interpolant of its own samples (paper eq. 5),
//! the same reconstruction the rendered field uses. The gradient magnitude is the norm of
//! the world shading gradient (the normal's length before normalising).
//!
//! The range the colormap spans is the source's sample range unless given: the second
//! volume's `(min, max)`, the field's `(min, max)`, or for the gradient `(0, max |g|)` over
//! the samples' central-difference gradients.

use std::sync::{Arc, OnceLock};

use rayon::prelude::*;

use crate::colormap::Colormap;
use crate::error::{Error, Result};
use crate::field::Field;
use crate::volume::{AnyVolume, Grid};
use crate::with_volume;

/// What the colormap reads at a hit.
#[derive(Clone, Debug)]
pub enum ColorSource {
    /// The rendered field's value (on a surface: its iso-value; on a cap: the cut's value).
    Value,
    /// The rendered field's gradient magnitude (world units).
    Gradient,
    /// A second volume on the same grid.
    Volume(Arc<AnyVolume>),
}

impl PartialEq for ColorSource {
    fn eq(&self, other: &ColorSource) -> bool {
        match (self, other) {
            (ColorSource::Value, ColorSource::Value) => true,
            (ColorSource::Gradient, ColorSource::Gradient) => true,
            (ColorSource::Volume(a), ColorSource::Volume(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

/// A colormap over a source and a value range.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceColor {
    pub source: ColorSource,
    pub map: Colormap,
    pub range: (f64, f64),
}

/// The rendered field's own ranges, which a colormap spans when no range is given: its
/// value range and its gradient's `(0, max |g|)`, each computed on first use and kept. A
/// scan of every sample (a gradient at each: ~200 ms on the lobster) is paid once by a
/// renderer or viewer that colours many frames, not once per frame. Keep one per volume:
/// the ranges are those of the volume first passed in.
#[derive(Debug, Default)]
pub struct FieldRanges {
    value: OnceLock<(f64, f64)>,
    gradient: OnceLock<(f64, f64)>,
}

impl FieldRanges {
    /// Ranges whose value range is already known (e.g. from a histogram of the samples).
    pub fn with_value_range(range: (f64, f64)) -> FieldRanges {
        let r = FieldRanges::default();
        let _ = r.value.set(range);
        r
    }

    /// `(min, max)` of `rendered`'s samples.
    pub fn value(&self, rendered: &AnyVolume) -> (f64, f64) {
        *self.value.get_or_init(|| rendered.value_range())
    }

    /// `(0, max |g|)` over `rendered`'s samples' central-difference gradients.
    pub fn gradient(&self, rendered: &AnyVolume) -> (f64, f64) {
        *self.gradient.get_or_init(|| (0.0, max_gradient(rendered)))
    }

    /// `source`'s own range (a second volume's is its sample range, not kept here).
    pub fn of(&self, source: &ColorSource, rendered: &AnyVolume) -> (f64, f64) {
        match source {
            ColorSource::Value => self.value(rendered),
            ColorSource::Gradient => self.gradient(rendered),
            ColorSource::Volume(v) => v.value_range(),
        }
    }
}

impl SurfaceColor {
    /// Colour by `source` over its own range (see the module notes); a second volume must
    /// have the rendered volume's dims (`grid`).
    pub fn new(
        source: ColorSource,
        map: Colormap,
        rendered: &AnyVolume,
        range: Option<(f64, f64)>,
    ) -> Result<SurfaceColor> {
        SurfaceColor::with_ranges(source, map, rendered, range, &FieldRanges::default())
    }

    /// [`SurfaceColor::new`], taking the field's own ranges from (and keeping them in)
    /// `ranges` when `range` is not given.
    pub fn with_ranges(
        source: ColorSource,
        map: Colormap,
        rendered: &AnyVolume,
        range: Option<(f64, f64)>,
        ranges: &FieldRanges,
    ) -> Result<SurfaceColor> {
        if let ColorSource::Volume(v) = &source {
            check_same_grid(rendered.grid(), v.grid())?;
        }
        let range = match range {
            Some(r) => check_range(r)?,
            None => ranges.of(&source, rendered),
        };
        Ok(SurfaceColor { source, map, range })
    }

    /// The colour at index point `p`, given the rendered field's value and world gradient
    /// there.
    pub fn at(&self, p: [f64; 3], value: f64, gradient: [f64; 3]) -> [f64; 3] {
        let v = match &self.source {
            ColorSource::Value => value,
            ColorSource::Gradient => {
                (gradient[0] * gradient[0] + gradient[1] * gradient[1] + gradient[2] * gradient[2])
                    .sqrt()
            }
            ColorSource::Volume(vol) => with_volume!(&**vol, v => Field::new(v).value(p)),
        };
        self.map.of(v, self.range)
    }
}

/// A colormap range: finite, low below high.
pub fn check_range((lo, hi): (f64, f64)) -> Result<(f64, f64)> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Error::Invalid(format!(
            "colour range {lo} to {hi}: give two finite values, the first below the second"
        )));
    }
    Ok((lo, hi))
}

/// Refuses a colour volume whose lattice is not the rendered one's.
pub fn check_same_grid(rendered: &Grid, other: &Grid) -> Result<()> {
    if rendered.dims != other.dims {
        return Err(Error::Invalid(format!(
            "the colour volume has {} x {} x {} samples but the rendered volume {} x {} x {}: \
             they must be on the same grid",
            other.dims[0],
            other.dims[1],
            other.dims[2],
            rendered.dims[0],
            rendered.dims[1],
            rendered.dims[2]
        )));
    }
    Ok(())
}

/// The largest world gradient magnitude over the samples (central differences).
fn max_gradient(volume: &AnyVolume) -> f64 {
    with_volume!(volume, v => {
        let f = Field::new(v);
        let grid = *v.grid();
        let [nx, ny, nz] = grid.dims;
        (0..nz)
            .into_par_iter()
            .map(|k| {
                let mut m: f64 = 0.0;
                for j in 0..ny {
                    for i in 0..nx {
                        let g = grid.gradient_to_world(f.sample_gradient(i, j, k));
                        let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                        if n.is_finite() {
                            m = m.max(n);
                        }
                    }
                }
                m
            })
            .reduce(|| 0.0, f64::max)
    })
}

//! The clip and colour options as every front-end spells them (the CLI's `--clip-plane`,
//! `--clip-box`, `--caps`, `--color-by`, `--colormap`, `--color-range`; Python's keyword
//! arguments of the same names), turned into a [`Look`]'s clip, caps and colour in one
//! place, so that the CLI and Python draw the same image from the same options.
//!
//! The colormap spans `range` when given, else the coloured quantity's own range (see
//! [`crate::surface_color`]); caps are coloured by the field's value over `range` or the
//! field's sample range.

use crate::clip::Clip;
use crate::colormap::Colormap;
use crate::error::Error;
use crate::integrator::{Caps, Look, Solid};
use crate::surface_color::{ColorSource, FieldRanges, SurfaceColor, check_range};
use crate::volume::AnyVolume;

/// Which option a refusal is about, for the front-end to name in its own spelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    ClipPlane(usize),
    ClipBox,
    Caps,
    ColorBy,
    ColorRange,
}

/// Clip, caps and colour, before they are checked.
#[derive(Clone, Debug, Default)]
pub struct ClipColorOptions {
    /// `(n, d)`: keep `n . x <= d`.
    pub planes: Vec<([f64; 3], f64)>,
    /// `(lo, hi)` world corners.
    pub clip_box: Option<([f64; 3], [f64; 3])>,
    /// Caps, with the solid side.
    pub caps: Option<Solid>,
    pub color_by: Option<ColorSource>,
    pub colormap: Option<Colormap>,
    pub range: Option<(f64, f64)>,
}

/// What a colour bar shows: the map and the range it spans.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarScale {
    pub map: Colormap,
    pub range: (f64, f64),
}

impl ClipColorOptions {
    /// Sets `look`'s clip, caps and colour for rendering `volume`; returns the scale a
    /// colour bar would show (the colour's, else the caps'; `None` when neither is drawn).
    /// A refusal says which option it is about.
    pub fn apply(
        &self,
        look: &mut Look,
        volume: &AnyVolume,
    ) -> std::result::Result<Option<BarScale>, (Which, Error)> {
        self.apply_with(look, volume, &FieldRanges::default())
    }

    /// [`ClipColorOptions::apply`], with the field's own ranges (the default span of the
    /// caps' and the surface colour's colormaps) taken from and kept in `ranges`, so that a
    /// renderer or viewer applying options frame after frame scans the volume once.
    pub fn apply_with(
        &self,
        look: &mut Look,
        volume: &AnyVolume,
        ranges: &FieldRanges,
    ) -> std::result::Result<Option<BarScale>, (Which, Error)> {
        let mut clip = Clip::none();
        for (i, &(n, d)) in self.planes.iter().enumerate() {
            clip.add_plane(n, d).map_err(|e| (Which::ClipPlane(i), e))?;
        }
        if let Some((lo, hi)) = self.clip_box {
            clip.add_box(lo, hi).map_err(|e| (Which::ClipBox, e))?;
        }
        if self.caps.is_some() && clip.is_empty() {
            return Err((
                Which::Caps,
                Error::Invalid("caps are drawn on clip planes: give a clip plane or box".into()),
            ));
        }
        if let Some(r) = self.range {
            check_range(r).map_err(|e| (Which::ColorRange, e))?;
        }
        let map = self.colormap.unwrap_or(Colormap::DEFAULT);
        look.clip = clip;
        look.caps = self.caps.map(|solid| Caps {
            solid,
            map,
            range: self.range.unwrap_or_else(|| ranges.value(volume)),
        });
        look.color = match &self.color_by {
            None => None,
            Some(source) => Some(
                SurfaceColor::with_ranges(source.clone(), map, volume, self.range, ranges)
                    .map_err(|e| (Which::ColorBy, e))?,
            ),
        };
        Ok(match (&look.color, &look.caps) {
            (Some(c), _) => Some(BarScale {
                map,
                range: c.range,
            }),
            (None, Some(c)) => Some(BarScale {
                map,
                range: c.range,
            }),
            (None, None) => None,
        })
    }
}

//! The page's surfaces, clip and colour options, and the core [`Look`] they give.
//!
//! They mean what `lipvol render`'s flags mean, and go through the same core code
//! ([`Look::styled`], [`ClipColorOptions::apply_with`]):
//!
//! | page option | `lipvol render` |
//! | --- | --- |
//! | the slider's iso, `color`, `opacity` and each of `surfaces` | `--surface ISO:COLOR:OPACITY` per surface (one opaque surface alone: `--iso ISO --color COLOR`) |
//! | `clip_planes: [[nx, ny, nz, d], ...]` | `--clip-plane NX,NY,NZ,D` each (keeps `n.x <= d`) |
//! | `clip_box: [x0, y0, z0, x1, y1, z1]` | `--clip-box X0,Y0,Z0,X1,Y1,Z1` |
//! | `caps: "above" \| "below"` | `--caps SIDE` |
//! | `color_by: "value" \| "gradient"` | `--color-by value\|gradient` |
//! | `colormap`, `color_range: [lo, hi]`, `colorbar` | `--colormap`, `--color-range LO,HI`, `--colorbar` |
//!
//! A colour volume (`--color-by FILE`) is not offered: the server opens no file a client
//! names, and the viewer holds only the volume it started with.
//!
//! Counts are bounded before anything is built: at most [`MAX_SURFACES`] surfaces in all
//! and [`MAX_CLIP_PLANES`] planes.

use lipvol::colormap::Colormap;
use lipvol::integrator::{Look, Solid};
use lipvol::look_options::{BarScale, ClipColorOptions, Which};
use lipvol::surface_color::ColorSource;
/// The field's own ranges, kept per server (the core's, shared with Python's `Renderer`).
pub use lipvol::surface_color::FieldRanges;
use lipvol::volume::AnyVolume;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Most surfaces a frame composites (the slider's and the added ones).
pub const MAX_SURFACES: usize = 8;
/// Most clip planes (a box adds its six on top).
pub const MAX_CLIP_PLANES: usize = 6;

/// One added surface: iso-value in data units, 0-255 colour, opacity in (0, 1].
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurfaceOption {
    pub iso: f64,
    pub color: [u8; 3],
    #[serde(default = "one")]
    pub opacity: f64,
}

fn one() -> f64 {
    1.0
}

/// Which colour source the page may pick (the field's own; no second volume).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ColorBy {
    Value,
    Gradient,
}

/// The solid side of caps, as `"above"` or `"below"`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CapsSide {
    Above,
    Below,
}

impl CapsSide {
    fn solid(self) -> Solid {
        match self {
            CapsSide::Above => Solid::Above,
            CapsSide::Below => Solid::Below,
        }
    }
}

pub fn colormap_by_name<'de, D: Deserializer<'de>>(d: D) -> Result<Colormap, D::Error> {
    let name = String::deserialize(d)?;
    Colormap::parse(&name).map_err(serde::de::Error::custom)
}

pub fn colormap_name<S: Serializer>(m: &Colormap, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(m.name())
}

/// One surface as `--surface` gives it to [`Look::styled`]: iso-value, colour 0..1, opacity.
pub type Style = (f64, Option<[f64; 3]>, f64);

/// The surfaces of a frame: `(iso, colour 0..1, opacity)` in the form of `--surface`,
/// empty when the slider's surface alone is drawn opaque (the headlight image, as
/// `--iso`); and the iso-values to prepare, the slider's first.
pub fn surfaces(
    iso: f64,
    color: [u8; 3],
    opacity: f64,
    added: &[SurfaceOption],
) -> (Vec<Style>, Vec<f64>) {
    let unit = |c: [u8; 3]| lipvol::color::unit_rgb([c[0], c[1], c[2], 255]);
    let isos: Vec<f64> = std::iter::once(iso)
        .chain(added.iter().map(|s| s.iso))
        .collect();
    if added.is_empty() && opacity == 1.0 {
        return (Vec::new(), isos);
    }
    let styles = std::iter::once((iso, Some(unit(color)), opacity))
        .chain(
            added
                .iter()
                .map(|s| (s.iso, Some(unit(s.color)), s.opacity)),
        )
        .collect();
    (styles, isos)
}

/// Checks the counts and the values serde cannot: opacities, finite numbers, distinct
/// iso-values.
pub fn check(
    iso: f64,
    opacity: f64,
    added: &[SurfaceOption],
    planes: &[[f64; 4]],
    clip_box: Option<&[f64; 6]>,
) -> Result<(), String> {
    if added.len() + 1 > MAX_SURFACES {
        return Err(format!(
            "{} surfaces asked for: at most {MAX_SURFACES}",
            added.len() + 1
        ));
    }
    if planes.len() > MAX_CLIP_PLANES {
        return Err(format!(
            "{} clip planes asked for: at most {MAX_CLIP_PLANES}",
            planes.len()
        ));
    }
    let opacity_ok = |a: f64| a > 0.0 && a <= 1.0;
    if !opacity_ok(opacity) {
        return Err(format!("opacity {opacity} must be in (0, 1]"));
    }
    let mut isos = vec![iso];
    for (i, s) in added.iter().enumerate() {
        if !s.iso.is_finite() {
            return Err(format!("surface #{}: iso must be a finite number", i + 2));
        }
        if !opacity_ok(s.opacity) {
            return Err(format!(
                "surface #{}: opacity {} must be in (0, 1]",
                i + 2,
                s.opacity
            ));
        }
        if isos.contains(&s.iso) {
            return Err(format!(
                "surface #{}: iso-value {} is given twice",
                i + 2,
                s.iso
            ));
        }
        isos.push(s.iso);
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if let Some(i) = planes.iter().position(|p| !finite(p)) {
        return Err(format!("clip plane #{}: numbers must be finite", i + 1));
    }
    if clip_box.is_some_and(|b| !finite(b)) {
        return Err("clip box: numbers must be finite".into());
    }
    Ok(())
}

/// The page's clip and colour options, applied to `look` through the core's conversion
/// (what the CLI's flags go through: [`ClipColorOptions::apply_with`]); the scale a colour
/// bar shows (the colour's, else the caps'; `None` when neither is drawn). `colorbar`
/// without a colour or caps is refused, as `--colorbar` is.
///
/// Without a given range the colormaps span the field's own ranges, which the core would
/// scan the volume for on every frame; `ranges` keeps them for the server's lifetime, so
/// the look is the one `lipvol render` builds at the cost of one scan.
#[allow(clippy::too_many_arguments)]
pub fn apply_clip_color(
    look: &mut Look,
    volume: &AnyVolume,
    ranges: &FieldRanges,
    planes: &[[f64; 4]],
    clip_box: Option<[f64; 6]>,
    caps: Option<CapsSide>,
    color_by: Option<ColorBy>,
    colormap: Colormap,
    color_range: Option<[f64; 2]>,
    colorbar: bool,
) -> Result<Option<BarScale>, String> {
    let options = ClipColorOptions {
        planes: planes.iter().map(|p| ([p[0], p[1], p[2]], p[3])).collect(),
        clip_box: clip_box.map(|b| ([b[0], b[1], b[2]], [b[3], b[4], b[5]])),
        caps: caps.map(CapsSide::solid),
        color_by: color_by.map(|c| match c {
            ColorBy::Value => ColorSource::Value,
            ColorBy::Gradient => ColorSource::Gradient,
        }),
        colormap: Some(colormap),
        range: color_range.map(|[lo, hi]| (lo, hi)),
    };
    let scale = options
        .apply_with(look, volume, ranges)
        .map_err(|(which, e)| {
            let what = match which {
                Which::ClipPlane(i) => format!("clip plane #{}", i + 1),
                Which::ClipBox => "clip box".into(),
                Which::Caps => "caps".into(),
                Which::ColorBy => "colour by".into(),
                Which::ColorRange => "colour range".into(),
            };
            format!("{what}: {e}")
        })?;
    if colorbar && scale.is_none() {
        return Err("a colour bar shows the colormap of colour by or caps: turn one on".into());
    }
    Ok(scale)
}

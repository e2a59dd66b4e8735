//! What the page asks for: one frame's threshold, camera, size and render options, as
//! JSON, checked before anything is allocated.
//!
//! The camera is an orbit, as the CLI's default: `azimuth` degrees around +z from +x
//! towards +y and `elevation` degrees above the xy plane, looking at `target` (default:
//! the volume's centre). `zoom` scales the CLI's framing distance (perspective) or view
//! height (orthographic): with `zoom = 1` and no `target` the camera is exactly
//! [`Camera::orbit`] with the default distance, so a frame matches `lipvol render` with the
//! same `--azimuth/--elevation/--fov`.
//!
//! New render options go into [`RenderOptions`] (with a serde default, so older links keep
//! working) and into the page's `OPTIONS` table in `assets/app.js`.

use lipvol::camera::{DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV};
use lipvol::colormap::Colormap;
use lipvol::integrator::{Light, Look, Occlusion};
use lipvol::look_options::BarScale;
use lipvol::method::MethodOptions;
use lipvol::volume::AnyVolume;
use lipvol::{Camera, Grid, Method, Projection, Shading};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::look::{self, CapsSide, ColorBy, FieldRanges, SurfaceOption};

/// Largest frame side the server renders for the page (previews and full frames).
pub const MAX_FRAME_SIDE: usize = 4096;
/// Largest screenshot side.
pub const MAX_SCREENSHOT_SIDE: usize = 8192;
/// Largest screenshot pixel count (64 Mpixel: about 1.5 GiB while it renders).
pub const MAX_SCREENSHOT_PIXELS: usize = 1 << 26;
/// Largest request message in bytes: a frame request is a few hundred bytes.
pub const MAX_MESSAGE_BYTES: usize = 16 * 1024;
/// Zoom factors outside this range put the eye inside the volume or make it a dot.
pub const ZOOM_RANGE: (f64, f64) = (0.02, 50.0);

/// One frame request from the page.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameRequest {
    /// The page's sequence number, echoed in the reply.
    pub seq: u64,
    /// Iso-value, in the volume's data units.
    pub iso: f64,
    /// Image width and height in pixels.
    pub size: [usize; 2],
    #[serde(default)]
    pub camera: CameraSpec,
    #[serde(default)]
    pub options: RenderOptions,
    /// JPEG quality, 1-100.
    #[serde(default = "default_quality")]
    pub quality: u8,
}

fn default_quality() -> u8 {
    82
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    pub azimuth: f64,
    pub elevation: f64,
    pub zoom: f64,
    /// World point looked at; `None`: the volume's centre.
    pub target: Option<[f64; 3]>,
    /// Vertical field of view, degrees (perspective).
    pub fov: f64,
    pub ortho: bool,
}

impl Default for CameraSpec {
    fn default() -> Self {
        CameraSpec {
            azimuth: DEFAULT_AZIMUTH,
            elevation: DEFAULT_ELEVATION,
            zoom: 1.0,
            target: None,
            fov: DEFAULT_FOV,
            ortho: false,
        }
    }
}

/// How to render: the method and its parameter, what to show, and the colours; the
/// surfaces, clip and colour options mean what `lipvol render`'s flags mean (see
/// [`crate::look`]).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RenderOptions {
    #[serde(deserialize_with = "method_by_name", serialize_with = "method_name")]
    pub method: Method,
    /// Sampling step of `march` and `macrocell`, in cells.
    pub step: f64,
    /// Show field samples per pixel (the paper's Fig. 8) instead of the shaded surface.
    pub work_image: bool,
    pub background: [u8; 3],
    pub color: [u8; 3],
    /// Shadow rays towards [`SHADOW_LIGHT`] (exact: through the crossings query).
    pub shadows: bool,
    /// Ambient-occlusion rays per pixel (0: off), each up to [`AO_RADIUS`] cells.
    pub ao: u32,
    /// Opacity of the slider's surface, (0, 1]; below 1 the frame is a composite.
    pub opacity: f64,
    /// More surfaces, composited with the slider's (at most [`look::MAX_SURFACES`] in all).
    pub surfaces: Vec<SurfaceOption>,
    /// Clip planes `[nx, ny, nz, d]`, each keeping `n.x <= d` (world units).
    pub clip_planes: Vec<[f64; 4]>,
    /// Clip box `[x0, y0, z0, x1, y1, z1]` in world units: keeps the inside.
    pub clip_box: Option<[f64; 6]>,
    /// Caps on the clip planes, with the solid side.
    pub caps: Option<CapsSide>,
    /// Colour the surfaces by the field's value or gradient magnitude.
    pub color_by: Option<ColorBy>,
    #[serde(
        deserialize_with = "look::colormap_by_name",
        serialize_with = "look::colormap_name"
    )]
    pub colormap: Colormap,
    /// The range the colormap spans (default: the coloured quantity's own range).
    pub color_range: Option<[f64; 2]>,
    /// A colour bar at the image's right edge (as `--colorbar`).
    pub colorbar: bool,
}

/// The viewer's light when shadows are on: far away, above the volume (+z, the orbit's
/// up) and to one side, fixed in the world so the shadows stay put while the view orbits.
pub const SHADOW_LIGHT: [f64; 3] = [0.4, -0.5, 1.0];
/// Reach of the viewer's ambient-occlusion rays, in cells.
pub const AO_RADIUS: f64 = 8.0;
/// Most ambient-occlusion rays per pixel the viewer asks for (each is a full exact ray).
pub const MAX_AO_RAYS: u32 = 64;

impl Default for RenderOptions {
    fn default() -> Self {
        let base = Shading::default().base;
        RenderOptions {
            method: Method::DEFAULT,
            step: MethodOptions::DEFAULT_STEP,
            work_image: false,
            background: [0, 0, 0],
            // The page's colours are 0-255, the convention of lipvol::color.
            color: lipvol::color::rgb8(base),
            shadows: false,
            ao: 0,
            opacity: 1.0,
            surfaces: Vec::new(),
            clip_planes: Vec::new(),
            clip_box: None,
            caps: None,
            color_by: None,
            colormap: Colormap::DEFAULT,
            color_range: None,
            colorbar: false,
        }
    }
}

fn method_by_name<'de, D: Deserializer<'de>>(d: D) -> Result<Method, D::Error> {
    let name = String::deserialize(d)?;
    name.parse().map_err(serde::de::Error::custom)
}

fn method_name<S: Serializer>(m: &Method, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(m.name())
}

impl RenderOptions {
    pub fn method_options(&self) -> MethodOptions {
        MethodOptions { step: self.step }
    }

    pub fn shading(&self) -> Shading {
        let [r, g, b] = self.background;
        Shading {
            base: lipvol::color::unit_rgb([self.color[0], self.color[1], self.color[2], 255]),
            background: [r, g, b, 255],
            ..Shading::default()
        }
    }

    /// The integrator for these options with the slider at `iso`, the iso-values to
    /// prepare (the slider's first) and the colormap's scale when one is drawn: the
    /// surfaces as `--surface` (or the headlight surface), a key light with shadows
    /// and/or ambient occlusion (`--light`/`--shadows`/`--ao`), clip and colour as
    /// `--clip-plane`, `--clip-box`, `--caps`, `--color-by`, `--colormap`,
    /// `--color-range`, `--colorbar`.
    /// `ranges` are the volume's own value and gradient ranges (computed once).
    pub fn look(
        &self,
        iso: f64,
        volume: &AnyVolume,
        ranges: &FieldRanges,
    ) -> Result<(Look, Vec<f64>, Option<BarScale>), String> {
        let (styles, isos) = look::surfaces(iso, self.color, self.opacity, &self.surfaces);
        let (light, occlusion) = (
            if self.shadows {
                Light::Directional(SHADOW_LIGHT)
            } else {
                Light::Headlight
            },
            (self.ao > 0).then_some(Occlusion {
                rays: self.ao,
                radius: AO_RADIUS,
            }),
        );
        let mut look = Look::styled(self.shading(), &styles, light, self.shadows, occlusion, 1);
        let bar = look::apply_clip_color(
            &mut look,
            volume,
            ranges,
            &self.clip_planes,
            self.clip_box,
            self.caps,
            self.color_by,
            self.colormap,
            self.color_range,
            self.colorbar,
        )?;
        Ok((look, isos, bar))
    }

    /// The checks of [`look::check`] for the slider at `iso`.
    fn check_look(&self, iso: f64) -> Result<(), String> {
        look::check(
            iso,
            self.opacity,
            &self.surfaces,
            &self.clip_planes,
            self.clip_box.as_ref(),
        )
    }
}

impl FrameRequest {
    /// Parses and checks a request; the message says what is wrong.
    pub fn parse(text: &str) -> Result<FrameRequest, String> {
        if text.len() > MAX_MESSAGE_BYTES {
            return Err(format!(
                "message of {} bytes is larger than the {MAX_MESSAGE_BYTES} allowed",
                text.len()
            ));
        }
        let r: FrameRequest =
            serde_json::from_str(text).map_err(|e| format!("bad frame request: {e}"))?;
        r.check(MAX_FRAME_SIDE, usize::MAX)?;
        Ok(r)
    }

    /// Checks the values against the limits (sides up to `max_side`, at most `max_pixels`).
    pub fn check(&self, max_side: usize, max_pixels: usize) -> Result<(), String> {
        let [w, h] = self.size;
        if w == 0 || h == 0 || w > max_side || h > max_side || w * h > max_pixels {
            return Err(format!(
                "image size {w} x {h} is outside 1..{max_side} per side \
                 (at most {max_pixels} pixels)"
            ));
        }
        if !self.iso.is_finite() {
            return Err("iso must be a finite number".into());
        }
        if !(1..=100).contains(&self.quality) {
            return Err(format!("quality {} is outside 1..100", self.quality));
        }
        let c = &self.camera;
        if !(c.zoom >= ZOOM_RANGE.0 && c.zoom <= ZOOM_RANGE.1) {
            return Err(format!(
                "zoom {} is outside {}..{}",
                c.zoom, ZOOM_RANGE.0, ZOOM_RANGE.1
            ));
        }
        if self.options.ao > MAX_AO_RAYS {
            return Err(format!(
                "ao {} is more than the {MAX_AO_RAYS} occlusion rays per pixel allowed",
                self.options.ao
            ));
        }
        self.options.check_look(self.iso)?;
        self.options
            .method_options()
            .validate()
            .map_err(|e| e.to_string())
    }
}

/// The viewer's orbit radius at zoom 1: the distance at which the default orbit
/// (`lipvol render --frame volume`'s, at the default azimuth, elevation and field of view)
/// frames the whole volume box.
pub fn default_distance(grid: &Grid) -> lipvol::Result<f64> {
    let eye = Camera::orbit(
        grid,
        DEFAULT_AZIMUTH,
        DEFAULT_ELEVATION,
        None,
        Projection::Perspective {
            fov_deg: DEFAULT_FOV,
        },
    )?
    .eye;
    let centre = grid.centre();
    Ok((0..3)
        .map(|a| (eye[a] - centre[a]).powi(2))
        .sum::<f64>()
        .sqrt())
}

impl CameraSpec {
    /// The camera for `grid`.
    pub fn camera(&self, grid: &Grid) -> lipvol::Result<Camera> {
        let projection = if self.ortho {
            Projection::Orthographic {
                height: self.zoom * Camera::framing_height(grid),
            }
        } else {
            Projection::Perspective { fov_deg: self.fov }
        };
        // A fixed orbit radius (orbiting does not change the zoom), and an explicit camera
        // that the CLI and Python reproduce exactly with `--distance` / `distance=`.
        let base = Camera::orbit(
            grid,
            self.azimuth,
            self.elevation,
            Some(default_distance(grid)?),
            projection,
        )?;
        if self.target.is_none() && (self.zoom == 1.0 || self.ortho) {
            return Ok(base);
        }
        // The orbit's eye, moved along the same viewing direction to the zoomed distance
        // from the target; the up vector keeps the orbit's roll.
        let centre = grid.centre();
        let target = self.target.unwrap_or(centre);
        let offset: [f64; 3] = std::array::from_fn(|a| base.eye[a] - centre[a]);
        let scale = if self.ortho { 1.0 } else { self.zoom };
        let eye = std::array::from_fn(|a| target[a] + scale * offset[a]);
        Camera::look_at(eye, target, base.up, projection)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid::new([10, 20, 30], [1.0, 1.0, 2.0], [0.0, 0.0, 0.0]).unwrap()
    }

    #[test]
    fn defaults_are_the_cli_orbit() {
        let r = FrameRequest::parse(r#"{"seq":1,"iso":3,"size":[64,48]}"#).unwrap();
        let g = grid();
        let want = Camera::orbit(
            &g,
            DEFAULT_AZIMUTH,
            DEFAULT_ELEVATION,
            Some(default_distance(&g).unwrap()),
            Projection::Perspective {
                fov_deg: DEFAULT_FOV,
            },
        )
        .unwrap();
        assert_eq!(r.camera.camera(&g).unwrap(), want);
        // ... which is the CLI's volume-framing orbit up to rounding of the distance.
        let fitted = Camera::orbit(
            &g,
            DEFAULT_AZIMUTH,
            DEFAULT_ELEVATION,
            None,
            Projection::Perspective {
                fov_deg: DEFAULT_FOV,
            },
        )
        .unwrap();
        for a in 0..3 {
            assert!((fitted.eye[a] - want.eye[a]).abs() <= 1e-9 * (1.0 + want.eye[a].abs()));
        }
        assert_eq!(r.options.method, Method::DEFAULT);
        assert_eq!(
            r.options.shading().base,
            Shading::default()
                .base
                .map(|c| { (c * 255.0).round() / 255.0 })
        );
    }

    #[test]
    fn zoom_moves_the_eye_towards_the_target() {
        let g = grid();
        let spec = CameraSpec {
            zoom: 0.5,
            target: Some([1.0, 2.0, 3.0]),
            ..CameraSpec::default()
        };
        let base = CameraSpec::default().camera(&g).unwrap();
        let cam = spec.camera(&g).unwrap();
        let d = |a: [f64; 3], b: [f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let full = d(base.eye, g.centre());
        assert!((d(cam.eye, [1.0, 2.0, 3.0]) - 0.5 * full).abs() < 1e-9);
        for a in 0..3 {
            assert!((cam.forward[a] - base.forward[a]).abs() < 1e-12);
        }
    }

    #[test]
    fn refuses_bad_requests() {
        let bad = [
            r#"{"seq":1,"iso":3,"size":[0,48]}"#,
            r#"{"seq":1,"iso":3,"size":[5000,48]}"#,
            r#"{"seq":1,"iso":3,"size":[64,48],"camera":{"zoom":0}}"#,
            r#"{"seq":1,"iso":3,"size":[64,48],"options":{"method":"magic"}}"#,
            r#"{"seq":1,"iso":3,"size":[64,48],"options":{"step":0}}"#,
            r#"{"seq":1,"iso":3,"size":[64,48],"options":{"color":[256,0,0]}}"#,
            r#"{"seq":1,"iso":3,"size":[64,48],"quality":0}"#,
            r#"{"seq":1,"iso":3,"size":[64,48],"what":1}"#,
            r#"{"seq":1,"size":[64,48]}"#,
            "not json",
        ];
        for b in bad {
            assert!(FrameRequest::parse(b).is_err(), "{b}");
        }
        let long = format!(
            r#"{{"seq":1,"iso":3,"size":[64,48],"x":"{}"}}"#,
            "a".repeat(20000)
        );
        assert!(FrameRequest::parse(&long).unwrap_err().contains("larger"));
    }
}

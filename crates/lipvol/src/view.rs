//! The camera a front-end asks for ([`ViewSpec`]), checked and resolved into a [`Camera`]
//! the same way for the CLI, Python and the viewer: the orbit controls and their ranges,
//! the named views, the conflicts refused, and the default framing.
//!
//! Framing. With no `--eye` and no `--distance`, the camera looks at the centre `c` of a box
//! (the part of the volume that can hold the surface, [`surface_box`], or the whole volume)
//! from the orbit direction `d` (unit, from `c` towards the eye), and stands at the smallest
//! distance `D` at which every corner `p` of the box projects inside the image less a
//! margin `m` on each side. With `r = p - c`, the corner lies `D - r.d` in front of the eye
//! and `r.right`, `r.up` to the side, so for a perspective camera of half-angles
//! `tan_h = tan(fov/2)`, `tan_w = aspect * tan_h` and `b = 1 - 2m`:
//!
//! ```text
//! D = max over corners of  r.d + max(|r.right| / (b tan_w), |r.up| / (b tan_h))
//! ```
//!
//! An orthographic camera needs the height `H = max(2|r.up| / b, 2|r.right| / (b aspect))`.
//! `zoom F` then narrows the view by `F` (the field of view to `2 atan(tan_h / F)`, or the
//! height to `H / F`), so the framed box appears exactly `F` times larger.
//!
//! Explicit cameras are unchanged by any of this: `--eye` looks at `--look-at` (default
//! the volume's centre), and an orbit with `--distance` circles the volume's centre (or
//! `--look-at`) with the orthographic height of [`Camera::framing_height`].

use std::fmt;
use std::str::FromStr;

use crate::camera::{Camera, DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV, Projection};
use crate::camera::{dot, sub};
use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::volume::Grid;

/// Default margin: the fraction of the image's width and height left free on each side.
pub const DEFAULT_MARGIN: f64 = 0.05;

/// What the default camera frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Framing {
    /// The part of the volume whose nodes can hold the surface at this iso-value.
    #[default]
    Surface,
    /// The whole volume box.
    Volume,
}

impl Framing {
    pub const NAMES: [&'static str; 2] = ["surface", "volume"];
}

impl FromStr for Framing {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Framing, String> {
        match s {
            "surface" => Ok(Framing::Surface),
            "volume" => Ok(Framing::Volume),
            _ => Err(format!("unknown framing '{s}' (choose surface or volume)")),
        }
    }
}

/// A named view in the patient's frame, taken as DICOM's LPS (+x towards the patient's
/// left, +y posterior, +z superior) since the volume's header does not say otherwise.
/// Every view but top and bottom has the head (+z) up; top and bottom have the face
/// (anterior, -y) up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NamedView {
    Front,
    Back,
    Left,
    Right,
    Top,
    Bottom,
}

impl NamedView {
    pub const NAMES: [&'static str; 6] = ["front", "back", "left", "right", "top", "bottom"];

    /// Direction from the centre towards the eye, and the up vector.
    pub fn direction_and_up(self) -> ([f64; 3], [f64; 3]) {
        let up = [0.0, 0.0, 1.0];
        let face = [0.0, -1.0, 0.0];
        match self {
            NamedView::Front => ([0.0, -1.0, 0.0], up),
            NamedView::Back => ([0.0, 1.0, 0.0], up),
            NamedView::Left => ([1.0, 0.0, 0.0], up),
            NamedView::Right => ([-1.0, 0.0, 0.0], up),
            NamedView::Top => ([0.0, 0.0, 1.0], face),
            NamedView::Bottom => ([0.0, 0.0, -1.0], face),
        }
    }
}

impl FromStr for NamedView {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<NamedView, String> {
        let all = [
            NamedView::Front,
            NamedView::Back,
            NamedView::Left,
            NamedView::Right,
            NamedView::Top,
            NamedView::Bottom,
        ];
        NamedView::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| all[i])
            .ok_or_else(|| {
                format!(
                    "unknown view '{s}' (choose from: {})",
                    NamedView::NAMES.join(", ")
                )
            })
    }
}

/// Every camera control a front-end offers, unresolved: `None` means "not given".
#[derive(Clone, Debug, PartialEq)]
pub struct ViewSpec {
    pub eye: Option<[f64; 3]>,
    pub look_at: Option<[f64; 3]>,
    pub up: Option<[f64; 3]>,
    pub azimuth: Option<f64>,
    pub elevation: Option<f64>,
    pub roll: Option<f64>,
    pub distance: Option<f64>,
    pub view: Option<NamedView>,
    pub fov: f64,
    pub ortho: bool,
    pub ortho_height: Option<f64>,
    pub framing: Framing,
    pub zoom: Option<f64>,
    pub margin: f64,
}

impl Default for ViewSpec {
    fn default() -> Self {
        ViewSpec {
            eye: None,
            look_at: None,
            up: None,
            azimuth: None,
            elevation: None,
            roll: None,
            distance: None,
            view: None,
            fov: DEFAULT_FOV,
            ortho: false,
            ortho_height: None,
            framing: Framing::Surface,
            zoom: None,
            margin: DEFAULT_MARGIN,
        }
    }
}

/// A camera resolved from a [`ViewSpec`], with the remarks worth showing (angles
/// normalised, a framing that fell back).
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    pub camera: Camera,
    /// The point looked at.
    pub target: [f64; 3],
    pub notes: Vec<String>,
}

impl Resolved {
    /// The options that give this camera again (`--eye .. --look-at .. --up ..` and the
    /// projection), in the CLI's spelling.
    pub fn repeat_options(&self) -> String {
        let c = &self.camera;
        let t = |v: [f64; 3]| format!("{},{},{}", short(v[0]), short(v[1]), short(v[2]));
        let target = self.target;
        let proj = match c.projection {
            Projection::Perspective { fov_deg } => format!("--fov {}", short(fov_deg)),
            Projection::Orthographic { height } => {
                format!("--ortho --ortho-height {}", short(height))
            }
        };
        format!(
            "--eye {} --look-at {} --up {} {proj}",
            t(c.eye),
            t(target),
            t(c.up)
        )
    }
}

/// A number to 9 decimal places, without trailing zeros (enough to repeat a view to well
/// under a pixel).
fn short(x: f64) -> String {
    let v = (x * 1e9).round() / 1e9;
    format!("{}", if v == 0.0 { 0.0 } else { v })
}

fn bad(msg: impl Into<String>) -> Error {
    Error::BadCamera(msg.into())
}

/// `x` in `(-180, 180]`.
fn wrap_degrees(x: f64) -> f64 {
    let r = x.rem_euclid(360.0);
    if r > 180.0 { r - 360.0 } else { r }
}

impl ViewSpec {
    /// Refuses the combinations that cannot mean one camera, and angles out of range.
    fn check(&self) -> Result<()> {
        if self.eye.is_some() {
            let orbit: Vec<&str> = [
                ("--azimuth", self.azimuth.is_some()),
                ("--elevation", self.elevation.is_some()),
                ("--distance", self.distance.is_some()),
                ("--view", self.view.is_some()),
                ("--zoom", self.zoom.is_some()),
            ]
            .iter()
            .filter(|(_, given)| *given)
            .map(|(n, _)| *n)
            .collect();
            if !orbit.is_empty() {
                return Err(bad(format!(
                    "{} place(s) an orbiting camera, --eye an explicit one: give one or the other",
                    orbit.join(", ")
                )));
            }
        }
        if self.view.is_some() && (self.azimuth.is_some() || self.elevation.is_some()) {
            return Err(bad(
                "--view names a direction, --azimuth/--elevation give one: give one or the other",
            ));
        }
        if self.distance.is_some() && self.zoom.is_some() {
            return Err(bad(
                "--zoom scales the automatic framing; with --distance, change the distance (or --fov)",
            ));
        }
        if let Some(e) = self.elevation
            && !(e.is_finite() && (-90.0..=90.0).contains(&e))
        {
            return Err(bad(format!(
                "elevation {e} degrees is outside -90 .. 90 (use --azimuth to go round, --up or --roll to turn the view)"
            )));
        }
        for (name, v) in [("azimuth", self.azimuth), ("roll", self.roll)] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(bad(format!("{name} {v} is not a finite number of degrees")));
            }
        }
        if let Some(z) = self.zoom
            && !(z.is_finite() && z > 0.0)
        {
            return Err(bad(format!("zoom {z} must be finite and > 0")));
        }
        if !(self.margin.is_finite() && (0.0..0.5).contains(&self.margin)) {
            return Err(bad(format!(
                "margin {} must be in 0 .. 0.5 (a fraction of the image on each side)",
                self.margin
            )));
        }
        Ok(())
    }

    /// The camera for a `width x height` image of `scene`'s surface at `iso`.
    pub fn resolve(
        &self,
        scene: &Scene,
        iso: f64,
        width: usize,
        height: usize,
    ) -> Result<Resolved> {
        let framed = match self.framing {
            Framing::Volume => Ok(scene.grid().world_bounds()),
            Framing::Surface => surface_box(scene, iso).ok_or_else(|| {
                format!(
                    "no part of the volume can hold the surface at iso {iso}: framing the whole volume"
                )
            }),
        };
        self.resolve_in(scene.grid(), framed, width, height)
    }

    /// The camera for a `width x height` image of a volume on `grid`, the automatic framing
    /// fitting the box `framed` (`Err(note)`: the whole volume, with that note).
    pub fn resolve_in(
        &self,
        grid: &Grid,
        framed: std::result::Result<([f64; 3], [f64; 3]), String>,
        width: usize,
        height: usize,
    ) -> Result<Resolved> {
        self.check()?;
        let mut notes = Vec::new();
        let projection = |height_default: f64| {
            if self.ortho {
                Projection::Orthographic {
                    height: self.ortho_height.unwrap_or(height_default),
                }
            } else {
                Projection::Perspective { fov_deg: self.fov }
            }
        };
        let with_roll = |cam: Camera| self.roll.map_or(Ok(cam), |r| roll(&cam, r));
        if let Some(eye) = self.eye {
            let target = self.look_at.unwrap_or_else(|| grid.centre());
            let cam = Camera::look_at(
                eye,
                target,
                self.up.unwrap_or([0.0, 0.0, 1.0]),
                projection(Camera::framing_height(grid)),
            )?;
            return Ok(Resolved {
                camera: with_roll(cam)?,
                target,
                notes,
            });
        }
        let (dir, default_up) = match self.view {
            Some(v) => v.direction_and_up(),
            None => {
                let az = self.azimuth.unwrap_or(DEFAULT_AZIMUTH);
                let wrapped = wrap_degrees(az);
                if wrapped != az {
                    notes.push(format!("azimuth {az} degrees taken as {wrapped}"));
                }
                let el = self.elevation.unwrap_or(DEFAULT_ELEVATION);
                let (a, e) = (wrapped.to_radians(), el.to_radians());
                let dir = [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()];
                // Looking straight down or up the z axis, +z cannot be the up vector.
                let up = if e.cos().abs() < 1e-9 {
                    [0.0, 1.0, 0.0]
                } else {
                    [0.0, 0.0, 1.0]
                };
                (dir, up)
            }
        };
        let up = self.up.unwrap_or(default_up);
        if let Some(d) = self.distance {
            if !(d.is_finite() && d > 0.0) {
                return Err(bad(format!("distance {d} must be finite and > 0")));
            }
            let centre = self.look_at.unwrap_or_else(|| grid.centre());
            let eye = [
                centre[0] + d * dir[0],
                centre[1] + d * dir[1],
                centre[2] + d * dir[2],
            ];
            let cam = Camera::look_at(eye, centre, up, projection(Camera::framing_height(grid)))?;
            return Ok(Resolved {
                camera: with_roll(cam)?,
                target: centre,
                notes,
            });
        }
        let (lo, hi) = framed.unwrap_or_else(|note| {
            notes.push(note);
            grid.world_bounds()
        });
        let centre = self.look_at.unwrap_or([
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ]);
        // The view axes, from a provisional camera one unit away.
        let probe = Camera::look_at(
            [centre[0] + dir[0], centre[1] + dir[1], centre[2] + dir[2]],
            centre,
            up,
            Projection::Perspective {
                fov_deg: DEFAULT_FOV,
            },
        )?;
        let probe = with_roll(probe)?;
        let aspect = width as f64 / height as f64;
        let b = 1.0 - 2.0 * self.margin;
        let zoom = self.zoom.unwrap_or(1.0);
        let corners = box_corners(lo, hi);
        let camera = if self.ortho {
            let mut need: f64 = 0.0;
            let mut depth: f64 = 0.0;
            for p in corners {
                let r = sub(p, centre);
                need = need
                    .max(2.0 * dot(r, probe.up).abs() / b)
                    .max(2.0 * dot(r, probe.right).abs() / (b * aspect));
                depth = depth.max(dot(r, r).sqrt());
            }
            // A flat box (one cell thick seen edge-on) still needs a view of some height.
            let fitted = if need > 0.0 {
                need
            } else {
                Camera::framing_height(grid)
            };
            let height = self.ortho_height.unwrap_or(fitted / zoom);
            let d = 2.0 * depth.max(1e-9) + 1.0;
            let eye = [
                centre[0] + d * dir[0],
                centre[1] + d * dir[1],
                centre[2] + d * dir[2],
            ];
            Camera::look_at(eye, centre, probe.up, Projection::Orthographic { height })?
        } else {
            if !(self.fov > 0.0 && self.fov < 180.0) {
                return Err(bad(format!(
                    "field of view {} degrees is outside (0, 180)",
                    self.fov
                )));
            }
            let tan_h = (0.5 * self.fov.to_radians()).tan();
            let tan_w = aspect * tan_h;
            let mut d: f64 = 0.0;
            let mut radius: f64 = 0.0;
            for p in corners {
                let r = sub(p, centre);
                let lateral = (dot(r, probe.right).abs() / (b * tan_w))
                    .max(dot(r, probe.up).abs() / (b * tan_h));
                d = d.max(dot(r, dir) + lateral);
                radius = radius.max(dot(r, r).sqrt());
            }
            // A box of no extent (a single node seen edge-on) still needs some distance.
            if d <= 0.0 || d.is_nan() {
                d = radius.max(1.0);
            }
            let fov = 2.0 * (tan_h / zoom).atan().to_degrees();
            let eye = [
                centre[0] + d * dir[0],
                centre[1] + d * dir[1],
                centre[2] + d * dir[2],
            ];
            Camera::look_at(
                eye,
                centre,
                probe.up,
                Projection::Perspective { fov_deg: fov },
            )?
        };
        Ok(Resolved {
            camera,
            target: centre,
            notes,
        })
    }
}

/// The camera turned by `deg` degrees about its viewing axis: its up vector turns
/// towards its right, so the camera turns clockwise and the scene counter-clockwise in
/// the image.
fn roll(cam: &Camera, deg: f64) -> Result<Camera> {
    let a = wrap_degrees(deg).to_radians();
    let (s, c) = a.sin_cos();
    let up = [
        c * cam.up[0] + s * cam.right[0],
        c * cam.up[1] + s * cam.right[1],
        c * cam.up[2] + s * cam.right[2],
    ];
    let target = [
        cam.eye[0] + cam.forward[0],
        cam.eye[1] + cam.forward[1],
        cam.eye[2] + cam.forward[2],
    ];
    Camera::look_at(cam.eye, target, up, cam.projection)
}

impl fmt::Display for Framing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Framing::Surface => "surface",
            Framing::Volume => "volume",
        })
    }
}

/// The eight corners of the box `[lo, hi]`.
pub fn box_corners(lo: [f64; 3], hi: [f64; 3]) -> [[f64; 3]; 8] {
    std::array::from_fn(|i| {
        [
            if i & 1 == 1 { hi[0] } else { lo[0] },
            if i & 2 == 2 { hi[1] } else { lo[1] },
            if i & 4 == 4 { hi[2] } else { lo[2] },
        ]
    })
}

/// The world box of the finest stored hierarchy nodes whose value range holds `iso`:
/// every point of the surface `f = iso` lies inside it (a node whose range excludes `iso`
/// holds none), and it is at most one node (4 cells) larger than the surface on each
/// side. `None` when no node can hold the surface.
pub fn surface_box(scene: &Scene, iso: f64) -> Option<([f64; 3], [f64; 3])> {
    let h = scene.hierarchy();
    let level = h.levels.first()?;
    let s = level.shift;
    let [nx, ny, nz] = level.dims;
    let mut lo = [usize::MAX; 3];
    let mut hi = [0usize; 3];
    let mut any = false;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let (a, b) = level.range(x + nx * (y + ny * z));
                if a <= iso && iso <= b {
                    any = true;
                    for (k, c) in [x, y, z].into_iter().enumerate() {
                        lo[k] = lo[k].min(c << s);
                        hi[k] = hi[k].max(((c + 1) << s).min(h.cell_dims[k]));
                    }
                }
            }
        }
    }
    if !any {
        return None;
    }
    Some(cell_box_to_world(scene.grid(), lo, hi))
}

/// The world box around the index box of cells `lo..hi` (its eight corners, oblique
/// grids included): [`surface_box`]'s last step, for callers that find the active nodes
/// another way (`lipvol::window`'s blocks, each holding part of a volume).
pub fn cell_box_to_world(g: &Grid, lo: [usize; 3], hi: [usize; 3]) -> ([f64; 3], [f64; 3]) {
    let (lo, hi) = (lo.map(|c| c as f64), hi.map(|c| c as f64));
    let mut wlo = [f64::INFINITY; 3];
    let mut whi = [f64::NEG_INFINITY; 3];
    for corner in box_corners(lo, hi) {
        let w = g.index_to_world(corner);
        for k in 0..3 {
            wlo[k] = wlo[k].min(w[k]);
            whi[k] = whi[k].max(w[k]);
        }
    }
    (wlo, whi)
}

/// Where world point `p` lands in a `width x height` image of `camera`, in normalised
/// device coordinates (`-1..1` across the image, y up); `None` behind a perspective eye.
pub fn project(camera: &Camera, p: [f64; 3], width: usize, height: usize) -> Option<[f64; 2]> {
    let aspect = width as f64 / height as f64;
    let r = sub(p, camera.eye);
    let (x, y, z) = (
        dot(r, camera.right),
        dot(r, camera.up),
        dot(r, camera.forward),
    );
    match camera.projection {
        Projection::Perspective { fov_deg } => {
            if z <= 0.0 {
                return None;
            }
            let t = (0.5 * fov_deg.to_radians()).tan();
            Some([x / (z * t * aspect), y / (z * t)])
        }
        Projection::Orthographic { height: h } => Some([2.0 * x / (h * aspect), 2.0 * y / h]),
    }
}

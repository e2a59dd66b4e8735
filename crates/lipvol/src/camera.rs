//! Cameras: which world ray passes through each pixel.
//!
//! Pixel `(px, py)` (row 0 at the top) is sampled at its centre. For a perspective camera
//! with vertical field of view `fov`, the ray leaves the eye towards
//! `forward + x_ndc * tan(fov/2) * aspect * right + y_ndc * tan(fov/2) * up`; an
//! orthographic camera shoots parallel rays along `forward` from a plane through the eye
//! that is `height` world units tall.

use crate::error::{Error, Result};
use crate::ray::{IndexRay, Ray};
use crate::volume::Grid;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in degrees, in `(0, 180)`.
    Perspective { fov_deg: f64 },
    /// Height of the view in world units, `> 0`.
    Orthographic { height: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: [f64; 3],
    pub forward: [f64; 3],
    pub right: [f64; 3],
    pub up: [f64; 3],
    pub projection: Projection,
    /// `tan(fov / 2)` for a perspective camera (cached: one per camera, not per ray).
    tan_half: f64,
}

/// Default vertical field of view (degrees).
pub const DEFAULT_FOV: f64 = 30.0;
/// Default orbit azimuth (degrees, around +z from +x towards +y).
pub const DEFAULT_AZIMUTH: f64 = -90.0;
/// Default orbit elevation (degrees above the xy plane).
pub const DEFAULT_ELEVATION: f64 = 55.0;
/// Default image side in pixels.
pub const DEFAULT_IMAGE_SIZE: usize = 512;

/// Frames of the interactive suite's slider drag (`lipvol bench --suite interactive`), and
/// the orbit step between them.
pub const DRAG_FRAMES: usize = 36;
pub const DRAG_DEGREES_PER_FRAME: f64 = 10.0;

/// One frame of that drag: its threshold, its azimuth (degrees) and its camera.
#[derive(Clone, Copy, Debug)]
pub struct DragFrame {
    pub iso: f64,
    pub azimuth: f64,
    pub camera: Camera,
}

/// Frame `frame` (of [`DRAG_FRAMES`]) of that drag: a slider moved linearly from `from`
/// to `to` while the camera orbits from [`DEFAULT_AZIMUTH`], [`DRAG_DEGREES_PER_FRAME`]
/// a frame, at `elevation`, with the default perspective. The bench and the profiling
/// examples share it, so they time the same frames.
pub fn drag_frame(
    grid: &Grid,
    from: f64,
    to: f64,
    frame: usize,
    elevation: f64,
) -> Result<DragFrame> {
    let iso = from + (to - from) * frame as f64 / (DRAG_FRAMES - 1) as f64;
    let azimuth = DEFAULT_AZIMUTH + DRAG_DEGREES_PER_FRAME * frame as f64;
    let projection = Projection::Perspective {
        fov_deg: DEFAULT_FOV,
    };
    let camera = Camera::orbit(grid, azimuth, elevation, None, projection)?;
    Ok(DragFrame {
        iso,
        azimuth,
        camera,
    })
}

impl Camera {
    /// A camera at `eye` looking at `target`, with `up` giving the roll.
    pub fn look_at(
        eye: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        projection: Projection,
    ) -> Result<Camera> {
        if eye.iter().chain(&target).chain(&up).any(|v| !v.is_finite()) {
            return Err(Error::BadCamera("eye, target and up must be finite".into()));
        }
        match projection {
            Projection::Perspective { fov_deg } if !(fov_deg > 0.0 && fov_deg < 180.0) => {
                return Err(Error::BadCamera(format!(
                    "field of view {fov_deg} degrees is outside (0, 180)"
                )));
            }
            Projection::Orthographic { height } if !(height.is_finite() && height > 0.0) => {
                return Err(Error::BadCamera(format!(
                    "orthographic view height {height} must be finite and > 0"
                )));
            }
            _ => {}
        }
        let forward = normalize(sub(target, eye))
            .ok_or_else(|| Error::BadCamera("eye and look-at point coincide".into()))?;
        let parallel =
            || Error::BadCamera("up vector is zero or parallel to the viewing direction".into());
        let up_unit = normalize(up).ok_or_else(parallel)?;
        let side = cross(forward, up_unit);
        if norm(side) < 1e-9 {
            return Err(parallel());
        }
        let right = normalize(side).ok_or_else(parallel)?;
        let up = cross(right, forward);
        let tan_half = match projection {
            Projection::Perspective { fov_deg } => (0.5 * fov_deg.to_radians()).tan(),
            Projection::Orthographic { .. } => 1.0,
        };
        Ok(Camera {
            eye,
            forward,
            right,
            up,
            projection,
            tan_half,
        })
    }

    /// A camera orbiting the volume's centre: `azimuth` degrees around the z axis from +x
    /// towards +y, `elevation` degrees above the xy plane, at `distance` (default: the
    /// closest distance at which all eight corners of the volume's box are in a square
    /// view, plus 3%), `up` = +z.
    pub fn orbit(
        grid: &Grid,
        azimuth_deg: f64,
        elevation_deg: f64,
        distance: Option<f64>,
        projection: Projection,
    ) -> Result<Camera> {
        if !(azimuth_deg.is_finite() && elevation_deg.is_finite()) {
            return Err(Error::BadCamera(
                "azimuth and elevation must be finite".into(),
            ));
        }
        let centre = grid.centre();
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let dir = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        // Looking straight down or up the z axis, +z cannot be the up vector: use +y then.
        let up = if el.cos().abs() < 1e-9 {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        let distance = match distance {
            Some(d) if !(d.is_finite() && d > 0.0) => {
                return Err(Error::BadCamera(format!(
                    "distance {d} must be finite and > 0"
                )));
            }
            Some(d) => d,
            None => {
                // Orient a provisional camera to get the view axes, then find the distance
                // at which every box corner projects inside the view.
                let probe = Camera::look_at(add(centre, dir), centre, up, projection)?;
                let tan_half = match projection {
                    Projection::Perspective { fov_deg } => (0.5 * fov_deg.to_radians()).tan(),
                    Projection::Orthographic { .. } => 1.0,
                };
                let mut need: f64 = 0.0;
                for c in grid.world_corners() {
                    let r = sub(c, centre);
                    let lateral = dot(r, probe.right).abs().max(dot(r, probe.up).abs());
                    need = need.max(dot(r, dir) + lateral / tan_half);
                }
                match projection {
                    Projection::Perspective { .. } => 1.03 * need,
                    Projection::Orthographic { .. } => 2.0 * need,
                }
            }
        };
        let eye = [
            centre[0] + distance * dir[0],
            centre[1] + distance * dir[1],
            centre[2] + distance * dir[2],
        ];
        Camera::look_at(eye, centre, up, projection)
    }

    /// The orthographic view height that frames the volume (its bounding-sphere diameter).
    pub fn framing_height(grid: &Grid) -> f64 {
        // The longest of the box's four diagonals (all equal unless the axes are skewed).
        let c = grid.world_corners();
        let diameter = (0..4)
            .map(|b| norm(sub(c[7 - b], c[b])))
            .fold(0.0, f64::max);
        1.02 * diameter
    }

    /// The camera with these axes, as [`Camera::look_at`] made them (for a camera sent
    /// to another process as numbers: its rays are the original's bit for bit, since
    /// `tan(fov/2)` is recomputed by the same formula). The axes must be finite; they are
    /// not re-orthonormalised.
    pub fn from_parts(
        eye: [f64; 3],
        forward: [f64; 3],
        right: [f64; 3],
        up: [f64; 3],
        projection: Projection,
    ) -> Result<Camera> {
        if [eye, forward, right, up]
            .iter()
            .flatten()
            .any(|v| !v.is_finite())
        {
            return Err(Error::BadCamera("eye and view axes must be finite".into()));
        }
        let tan_half = match projection {
            Projection::Perspective { fov_deg } if fov_deg > 0.0 && fov_deg < 180.0 => {
                (0.5 * fov_deg.to_radians()).tan()
            }
            Projection::Orthographic { height } if height.is_finite() && height > 0.0 => 1.0,
            _ => return Err(Error::BadCamera(format!("bad projection {projection:?}"))),
        };
        Ok(Camera {
            eye,
            forward,
            right,
            up,
            projection,
            tan_half,
        })
    }

    /// The world ray through the centre of pixel `(px, py)` of a `width x height` image.
    #[inline]
    pub fn ray(&self, px: usize, py: usize, width: usize, height: usize) -> Ray {
        self.ray_at(px as f64 + 0.5, py as f64 + 0.5, width, height)
    }

    /// The ray through image position `(fx, fy)` in pixels from the top-left corner
    /// (`(px + 0.5, py + 0.5)` is pixel `(px, py)`'s centre), for sub-pixel samples.
    pub fn ray_at(&self, fx: f64, fy: f64, width: usize, height: usize) -> Ray {
        let (sx, sy) = self.screen(fx, fy, width, height);
        match self.projection {
            Projection::Perspective { .. } => {
                let d = [
                    self.forward[0] + sx * self.right[0] + sy * self.up[0],
                    self.forward[1] + sx * self.right[1] + sy * self.up[1],
                    self.forward[2] + sx * self.right[2] + sy * self.up[2],
                ];
                let n = norm(d);
                Ray {
                    origin: self.eye,
                    dir: [d[0] / n, d[1] / n, d[2] / n],
                }
            }
            Projection::Orthographic { .. } => Ray {
                origin: [
                    self.eye[0] + sx * self.right[0] + sy * self.up[0],
                    self.eye[1] + sx * self.right[1] + sy * self.up[1],
                    self.eye[2] + sx * self.right[2] + sy * self.up[2],
                ],
                dir: self.forward,
            },
        }
    }
}

impl Camera {
    /// The octants of the index-space directions of a `width x height` image's primary
    /// rays on `grid`: bit `o` for octant `o`, bit `a` of `o` set where component `a` is
    /// negative (as [`crate::traversal::leap::LeapMap::octant_of`] numbers them, a
    /// subnormal component counting as 0 like [`IndexRay::new`]'s).
    ///
    /// A ray's direction before normalising is affine in its screen offsets `(sx, sy)`
    /// (perspective `f + sx r + sy u`; orthographic `f` for every ray), its index direction
    /// is linear in that (`S^-1 D^-1`), and dividing by a positive length keeps every sign.
    /// So over the image each component lies between its values at the four corner
    /// pixels, and the rays' octants are among the products of each axis's signs there.
    /// Rounding can give a ray whose component is within an ulp of 0 the other sign: a
    /// structure built per octant is then built lazily for it, as for any ray — the set
    /// decides only what is built ahead ([`crate::render::render_look`]).
    pub fn octants(&self, grid: &Grid, width: usize, height: usize) -> u8 {
        let (w, h) = (width.max(1), height.max(1));
        let corners = [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)];
        let (mut neg, mut other) = ([false; 3], [false; 3]);
        for (px, py) in corners {
            let d = IndexRay::index_direction(grid, self.ray(px, py, w, h).dir);
            for a in 0..3 {
                if d[a] < 0.0 && (1.0 / d[a]).is_finite() {
                    neg[a] = true;
                } else {
                    other[a] = true;
                }
            }
        }
        (0..8u8)
            .filter(|o| (0..3).all(|a| if o >> a & 1 == 1 { neg[a] } else { other[a] }))
            .fold(0, |set, o| set | 1 << o)
    }

    /// `tan(fov / 2)` of a perspective camera (the cached value [`Camera::project`] and
    /// the rays use; for frame culling's projection of many points, `crate::cull`).
    #[inline]
    pub fn tan_half(&self) -> f64 {
        self.tan_half
    }

    /// The offsets `(sx, sy)` of image position `(fx, fy)` along `right` and `up` in
    /// [`Camera::ray_at`]: perspective, per unit of `forward`; orthographic, in world units
    /// from the eye. `sx` depends on `fx` alone and `sy` on `fy` alone ([`PixelRays`]
    /// relies on it).
    #[inline(always)]
    fn screen(&self, fx: f64, fy: f64, width: usize, height: usize) -> (f64, f64) {
        let aspect = width as f64 / height as f64;
        let x = 2.0 * fx / width as f64 - 1.0;
        let y = 1.0 - 2.0 * fy / height as f64;
        match self.projection {
            Projection::Perspective { .. } => {
                let h = self.tan_half;
                (x * h * aspect, y * h)
            }
            Projection::Orthographic { height } => (0.5 * x * height * aspect, 0.5 * y * height),
        }
    }

    /// The rays through every pixel centre of a `width x height` image, for a render loop
    /// ([`PixelRays`]).
    pub fn pixel_rays(&self, width: usize, height: usize) -> PixelRays {
        let centre = |p: usize| p as f64 + 0.5;
        let (e, f, r, u) = (self.eye, self.forward, self.right, self.up);
        let perspective = matches!(self.projection, Projection::Perspective { .. });
        // The part of `ray_at`'s `base[k] + sx * right[k] + sy * up[k]` (evaluated left to
        // right) that one image column fixes, and the part one row fixes.
        let base = if perspective { f } else { e };
        let cols = (0..width)
            .map(|px| {
                let (sx, _) = self.screen(centre(px), 0.5, width, height);
                [0, 1, 2].map(|k| base[k] + sx * r[k])
            })
            .collect();
        let rows = (0..height)
            .map(|py| {
                let (_, sy) = self.screen(0.5, centre(py), width, height);
                [0, 1, 2].map(|k| sy * u[k])
            })
            .collect();
        PixelRays {
            cols,
            rows,
            perspective,
            eye: e,
            forward: f,
        }
    }

    /// Where world point `p` appears in a `width x height` image: `(fx, fy)` in pixels
    /// from the top-left corner, the inverse of [`Camera::ray_at`] (the ray through
    /// `(fx, fy)` passes through `p`), and the point's depth `(p - eye) . forward`.
    /// `None` for a perspective camera when `p` is not in front of the eye (depth <= 0),
    /// where no ray of the camera reaches it.
    ///
    /// Perspective: `p - eye = z (forward + sx right + sy up)` with `z` the depth, so
    /// `sx = (p - eye) . right / z`, `sy = (p - eye) . up / z`; `ray_at` has
    /// `sx = x tan(fov/2) aspect`, `sy = y tan(fov/2)`, `x = 2 fx / width - 1`,
    /// `y = 1 - 2 fy / height`. Orthographic: the same with `sx = (p - eye) . right` over
    /// half the view's width and height instead of the division by `z`.
    pub fn project(&self, p: [f64; 3], width: usize, height: usize) -> Option<(f64, f64, f64)> {
        let r = sub(p, self.eye);
        let z = dot(r, self.forward);
        let aspect = width as f64 / height as f64;
        let (x, y) = match self.projection {
            Projection::Perspective { .. } => {
                if z.is_nan() || z <= 0.0 {
                    return None;
                }
                let h = self.tan_half;
                (
                    dot(r, self.right) / (z * h * aspect),
                    dot(r, self.up) / (z * h),
                )
            }
            Projection::Orthographic { height: view } => (
                dot(r, self.right) / (0.5 * view * aspect),
                dot(r, self.up) / (0.5 * view),
            ),
        };
        Some((
            0.5 * (x + 1.0) * width as f64,
            0.5 * (1.0 - y) * height as f64,
            z,
        ))
    }
}

/// The primary rays of one image ([`Camera::pixel_rays`]): [`PixelRays::ray`]`(px, py)` is
/// [`Camera::ray`]`(px, py, width, height)` bit for bit, at a fraction of its arithmetic.
///
/// `ray_at` computes each component as `(base + sx right) + sy up` (Rust evaluates `a + b
/// + c` as `(a + b) + c` and never fuses a multiply into an add), with `base` the forward
/// axis (perspective) or the eye (orthographic), `sx` a function of the column alone and
/// `sy` of the row alone. The column's `base + sx right` and the row's `sy up` are each
/// computed once here, by the same operations on the same operands, so their sum per pixel
/// is the same double; the perspective direction is then normalised as `ray_at` does it.
/// Per pixel that saves the two divisions and the multiplications that map the pixel to
/// `(sx, sy)`, and six of the nine multiply-adds.
#[derive(Clone, Debug)]
pub struct PixelRays {
    cols: Vec<[f64; 3]>,
    rows: Vec<[f64; 3]>,
    perspective: bool,
    eye: [f64; 3],
    forward: [f64; 3],
}

impl PixelRays {
    /// Whether every ray leaves the eye (a perspective camera).
    pub fn shared_origin(&self) -> Option<[f64; 3]> {
        self.perspective.then_some(self.eye)
    }

    /// The ray through the centre of pixel `(px, py)`.
    #[inline(always)]
    pub fn ray(&self, px: usize, py: usize) -> Ray {
        let (c, r) = (self.cols[px], self.rows[py]);
        let v = [c[0] + r[0], c[1] + r[1], c[2] + r[2]];
        if self.perspective {
            let n = norm(v);
            Ray {
                origin: self.eye,
                dir: [v[0] / n, v[1] / n, v[2] / n],
            }
        } else {
            Ray {
                origin: v,
                dir: self.forward,
            }
        }
    }
}

pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    if n.is_finite() && n > 1e-300 {
        Some([a[0] / n, a[1] / n, a[2] / n])
    } else {
        None
    }
}

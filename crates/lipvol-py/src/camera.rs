//! `lipvol.Camera` and `lipvol.Shading`.
//!
//! A `Camera` is a recipe, resolved against a volume's grid when it renders, because the
//! default framing (orbit distance, orthographic height, look-at target) depends on the
//! volume. It follows the CLI exactly: `Camera.orbit(...)` is `--azimuth/--elevation/
//! --distance/--fov`, `Camera.look_at(eye, target, up)` is `--eye/--look-at/--up`, and the
//! `_ortho` variants are `--ortho [--ortho-height]`.

use lipvol::camera::{DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV};
use lipvol::view::{DEFAULT_MARGIN, Framing, NamedView, ViewSpec};
use lipvol::{Camera, Grid, Projection, Scene, Shading};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyDeprecationWarning, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::args::{self, finite, finite_triple};
use crate::errors::core_err_in;
use crate::volume::PyVolume;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Proj {
    Perspective {
        fov: f64,
    },
    /// Height `None`: frame the volume ([`Camera::framing_height`]).
    Orthographic {
        height: Option<f64>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Spec {
    /// Angles `None`: the CLI's defaults (or the direction of a named `view`).
    Orbit {
        azimuth: Option<f64>,
        elevation: Option<f64>,
        distance: Option<f64>,
    },
    LookAt {
        eye: [f64; 3],
        /// `None`: the volume's centre.
        target: Option<[f64; 3]>,
        up: [f64; 3],
    },
}

impl Spec {
    /// The orbit arguments shared by `orbit` and `orbit_ortho`, checked.
    fn orbit(
        azimuth: Option<&Bound<'_, PyAny>>,
        elevation: Option<&Bound<'_, PyAny>>,
        distance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Spec> {
        Ok(Spec::Orbit {
            azimuth: opt_number(azimuth, "azimuth")?,
            elevation: opt_number(elevation, "elevation")?,
            distance: opt_positive(distance, "distance")?,
        })
    }

    /// The eye/target/up arguments shared by `look_at` and `look_at_ortho`, checked.
    fn look_at(
        eye: &Bound<'_, PyAny>,
        target: Option<&Bound<'_, PyAny>>,
        up: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Spec> {
        Ok(Spec::LookAt {
            eye: finite_triple(eye, "eye", "(x, y, z)")?,
            target: opt_triple(target, "target", "(x, y, z)")?,
            up: opt_triple(up, "up", "(x, y, z)")?.unwrap_or([0.0, 0.0, 1.0]),
        })
    }
}

/// The controls beyond position and projection, as the CLI's `ViewSpec` has them: a
/// named view, the up vector of an orbit, the roll, and the automatic framing (zoom,
/// margin, what is framed).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Aim {
    view: Option<NamedView>,
    /// An orbit's up vector (`look_at` keeps its own in `Spec::LookAt`).
    up: Option<[f64; 3]>,
    roll: Option<f64>,
    zoom: Option<f64>,
    margin: f64,
    frame: Framing,
}

impl Default for Aim {
    fn default() -> Self {
        Aim {
            view: None,
            up: None,
            roll: None,
            zoom: None,
            margin: DEFAULT_MARGIN,
            frame: Framing::Surface,
        }
    }
}

impl Aim {
    #[allow(clippy::too_many_arguments)]
    fn parse(
        view: Option<&str>,
        up: Option<&Bound<'_, PyAny>>,
        roll: Option<&Bound<'_, PyAny>>,
        zoom: Option<&Bound<'_, PyAny>>,
        margin: Option<&Bound<'_, PyAny>>,
        frame: Option<&str>,
    ) -> PyResult<Aim> {
        let d = Aim::default();
        Ok(Aim {
            view: view
                .map(|v| v.parse::<NamedView>())
                .transpose()
                .map_err(|e| PyValueError::new_err(format!("view: {e}")))?,
            up: opt_triple(up, "up", "(x, y, z)")?,
            roll: opt_number(roll, "roll")?,
            zoom: opt_number(zoom, "zoom")?,
            margin: opt_number(margin, "margin")?.unwrap_or(d.margin),
            frame: frame
                .map(|f| f.parse::<Framing>())
                .transpose()
                .map_err(|e| PyValueError::new_err(format!("frame: {e}")))?
                .unwrap_or(d.frame),
        })
    }

    /// The non-default controls as keyword arguments, for `repr`.
    fn repr_args(&self) -> String {
        let d = Aim::default();
        let mut out = String::new();
        if let Some(v) = self.view {
            out += &format!(", view='{}'", NamedView::NAMES[v as usize]);
        }
        if let Some(u) = self.up {
            out += &format!(", up={}", fmt3(u));
        }
        if let Some(r) = self.roll {
            out += &format!(", roll={r:?}");
        }
        if let Some(z) = self.zoom {
            out += &format!(", zoom={z:?}");
        }
        if self.margin != d.margin {
            out += &format!(", margin={:?}", self.margin);
        }
        if self.frame != d.frame {
            out += ", frame='volume'";
        }
        out
    }
}

/// A camera: where the eye is, where it looks, and the projection. Build one with
/// `Camera.orbit`, `Camera.orbit_ortho`, `Camera.look_at` or `Camera.look_at_ortho`.
#[pyclass(name = "Camera", module = "lipvol", frozen, eq)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PyCamera {
    spec: Spec,
    proj: Proj,
    aim: Aim,
}

impl Default for PyCamera {
    fn default() -> Self {
        PyCamera {
            spec: Spec::Orbit {
                azimuth: Some(DEFAULT_AZIMUTH),
                elevation: Some(DEFAULT_ELEVATION),
                distance: None,
            },
            proj: Proj::Perspective { fov: DEFAULT_FOV },
            aim: Aim::default(),
        }
    }
}

impl PyCamera {
    /// The camera as the core's front-end policy spells it (what the CLI builds from its
    /// options).
    fn spec(&self) -> ViewSpec {
        let mut v = ViewSpec::default();
        match self.proj {
            Proj::Perspective { fov } => v.fov = fov,
            Proj::Orthographic { height } => {
                v.ortho = true;
                v.ortho_height = height;
            }
        }
        match self.spec {
            Spec::Orbit {
                azimuth,
                elevation,
                distance,
            } => {
                v.azimuth = azimuth;
                v.elevation = elevation;
                v.distance = distance;
                v.up = self.aim.up;
            }
            Spec::LookAt { eye, target, up } => {
                v.eye = Some(eye);
                v.look_at = target;
                v.up = Some(up);
            }
        }
        v.view = self.aim.view;
        v.roll = self.aim.roll;
        v.zoom = self.aim.zoom;
        v.margin = self.aim.margin;
        v.framing = self.aim.frame;
        v
    }

    /// The core camera for a `width x height` image of `scene`'s surface at `iso`, exactly
    /// as the CLI builds it (an orbit without a distance frames the surface).
    pub fn resolve_scene(
        &self,
        scene: &Scene,
        iso: f64,
        width: usize,
        height: usize,
    ) -> lipvol::Result<Camera> {
        Ok(self.spec().resolve(scene, iso, width, height)?.camera)
    }

    /// Whether resolving this camera needs the box of the surface (an orbit without a
    /// distance that frames the surface, the default): `lipvol.dask` then asks its blocks.
    pub fn frames_surface(&self) -> bool {
        matches!(self.spec, Spec::Orbit { distance: None, .. })
            && self.aim.frame == Framing::Surface
    }

    /// The core camera for a `width x height` image of a volume on `grid`, an automatic
    /// framing fitting `framed` (`Err(note)`: the whole volume), as
    /// [`PyCamera::resolve_scene`] resolves it once it has found the surface's box.
    pub fn resolve_framed(
        &self,
        grid: &Grid,
        framed: Result<([f64; 3], [f64; 3]), String>,
        width: usize,
        height: usize,
    ) -> lipvol::Result<Camera> {
        Ok(self.spec().resolve_in(grid, framed, width, height)?.camera)
    }

    /// The core camera for a `width x height` image of a volume on `grid` without an
    /// iso-value: the framing fits the whole volume (`--frame volume`).
    pub fn resolve(&self, grid: &Grid, width: usize, height: usize) -> lipvol::Result<Camera> {
        let spec = ViewSpec {
            framing: Framing::Volume,
            ..self.spec()
        };
        Ok(spec
            .resolve_in(grid, Ok(grid.world_bounds()), width, height)?
            .camera)
    }

    /// The camera for `volume`, framing its surface at `iso` when given.
    fn resolve_for_volume(
        &self,
        py: Python<'_>,
        volume: &PyVolume,
        iso: Option<f64>,
        width: usize,
        height: usize,
    ) -> PyResult<Camera> {
        let cam = match iso {
            None => self.resolve(volume.grid(), width, height),
            Some(iso) => {
                let any = volume.any().clone();
                let this = *self;
                py.detach(move || {
                    let scene = Scene::new(any)?;
                    this.resolve_scene(&scene, iso, width, height)
                })
            }
        };
        cam.map_err(|e| core_err_in("Camera", e))
    }

    /// Builds and checks a camera: every check that does not depend on the volume is done
    /// now, so that a bad argument fails where it is written.
    fn checked(spec: Spec, proj: Proj, aim: Aim) -> PyResult<PyCamera> {
        // Without a named view the angles take their defaults now, so that `orbit()`
        // equals `orbit(DEFAULT_AZIMUTH, DEFAULT_ELEVATION)` and shows them.
        let spec = match spec {
            Spec::Orbit {
                azimuth,
                elevation,
                distance,
            } if aim.view.is_none() => Spec::Orbit {
                azimuth: azimuth.or(Some(DEFAULT_AZIMUTH)),
                elevation: elevation.or(Some(DEFAULT_ELEVATION)),
                distance,
            },
            other => other,
        };
        let cam = PyCamera { spec, proj, aim };
        let probe_grid = Grid::new([2, 2, 2], [1.0; 3], [0.0; 3]).expect("a valid grid");
        let probe = match spec {
            // Without a target the centre is unknown yet: check with a point off the eye.
            Spec::LookAt {
                eye,
                target: None,
                up,
            } => PyCamera {
                spec: Spec::LookAt {
                    eye,
                    target: Some(off_axis_target(eye, up)),
                    up,
                },
                proj,
                aim,
            },
            _ => cam,
        };
        probe
            .resolve(&probe_grid, 8, 8)
            .map_err(|e| core_err_in("Camera", e))?;
        Ok(cam)
    }
}

/// `width` and `height` (default the CLI's size), checked.
fn sides(
    width: Option<&Bound<'_, PyAny>>,
    height: Option<&Bound<'_, PyAny>>,
) -> PyResult<(usize, usize)> {
    let size = lipvol::camera::DEFAULT_IMAGE_SIZE;
    let side = |v: Option<&Bound<'_, PyAny>>, name| match v.filter(|v| !v.is_none()) {
        Some(v) => args::image_side(v, name),
        None => Ok(size),
    };
    Ok((side(width, "width")?, side(height, "height")?))
}

/// A point away from `eye` in a direction not parallel to `up`, for checking a camera
/// whose target is still unknown.
fn off_axis_target(eye: [f64; 3], up: [f64; 3]) -> [f64; 3] {
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let n = (up[0] * up[0] + up[1] * up[1] + up[2] * up[2]).sqrt();
    let best = axes
        .iter()
        .min_by(|a, b| {
            let da = ((a[0] * up[0] + a[1] * up[1] + a[2] * up[2]) / n).abs();
            let db = ((b[0] * up[0] + b[1] * up[1] + b[2] * up[2]) / n).abs();
            da.partial_cmp(&db).unwrap_or(std::cmp::Ordering::Equal)
        })
        .copied()
        .unwrap_or([1.0, 0.0, 0.0]);
    [eye[0] + best[0], eye[1] + best[1], eye[2] + best[2]]
}

fn opt_positive(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<f64>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => Ok(Some(args::number(o, name)?)),
    }
}

fn opt_triple(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    what: &str,
) -> PyResult<Option<[f64; 3]>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => Ok(Some(finite_triple(o, name, what)?)),
    }
}

fn num_or(obj: Option<&Bound<'_, PyAny>>, name: &str, default: f64) -> PyResult<f64> {
    match obj {
        None => Ok(default),
        Some(o) => args::number(o, name),
    }
}

fn opt_number(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<f64>> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(None),
        Some(o) => Ok(Some(args::number(o, name)?)),
    }
}

#[pymethods]
impl PyCamera {
    /// Orbit the volume's centre: `azimuth` degrees around +z from +x towards +y,
    /// `elevation` degrees above the xy plane (-90..90), at `distance` world units
    /// (default: the surface, or with `frame="volume"` the whole volume, just fits the
    /// image less `margin` on each side, magnified `zoom` times), perspective with vertical
    /// field of view `fov` degrees. `view` names a direction instead of the angles
    /// (`"front"`, `"back"`, `"left"`, `"right"`, `"top"`, `"bottom"`, head up); `up` the
    /// up vector; `roll` turns the image about the viewing axis (degrees,
    /// counter-clockwise). The CLI's `--azimuth --elevation --distance --fov --view --up
    /// --roll --zoom --margin --frame`, with the same conflicts refused.
    #[staticmethod]
    #[pyo3(signature = (azimuth=None, elevation=None, distance=None, fov=None, *, view=None, up=None, roll=None, zoom=None, margin=None, frame=None))]
    #[allow(clippy::too_many_arguments)]
    fn orbit(
        azimuth: Option<&Bound<'_, PyAny>>,
        elevation: Option<&Bound<'_, PyAny>>,
        distance: Option<&Bound<'_, PyAny>>,
        fov: Option<&Bound<'_, PyAny>>,
        view: Option<&str>,
        up: Option<&Bound<'_, PyAny>>,
        roll: Option<&Bound<'_, PyAny>>,
        zoom: Option<&Bound<'_, PyAny>>,
        margin: Option<&Bound<'_, PyAny>>,
        frame: Option<&str>,
    ) -> PyResult<PyCamera> {
        Self::checked(
            Spec::orbit(azimuth, elevation, distance)?,
            Proj::Perspective {
                fov: num_or(fov, "fov", DEFAULT_FOV)?,
            },
            Aim::parse(view, up, roll, zoom, margin, frame)?,
        )
    }

    /// `orbit` with an orthographic projection `height` world units tall (default: fits
    /// the framed box, as `orbit` does).
    #[staticmethod]
    #[pyo3(signature = (azimuth=None, elevation=None, distance=None, height=None, *, view=None, up=None, roll=None, zoom=None, margin=None, frame=None))]
    #[allow(clippy::too_many_arguments)]
    fn orbit_ortho(
        azimuth: Option<&Bound<'_, PyAny>>,
        elevation: Option<&Bound<'_, PyAny>>,
        distance: Option<&Bound<'_, PyAny>>,
        height: Option<&Bound<'_, PyAny>>,
        view: Option<&str>,
        up: Option<&Bound<'_, PyAny>>,
        roll: Option<&Bound<'_, PyAny>>,
        zoom: Option<&Bound<'_, PyAny>>,
        margin: Option<&Bound<'_, PyAny>>,
        frame: Option<&str>,
    ) -> PyResult<PyCamera> {
        Self::checked(
            Spec::orbit(azimuth, elevation, distance)?,
            Proj::Orthographic {
                height: opt_positive(height, "height")?,
            },
            Aim::parse(view, up, roll, zoom, margin, frame)?,
        )
    }

    /// A camera at `eye` looking at `target` (default: the volume's centre), with `up`
    /// giving the roll (or `roll` degrees about the viewing axis on top), perspective with
    /// vertical field of view `fov` degrees.
    #[staticmethod]
    #[pyo3(signature = (eye, target=None, up=None, fov=None, *, roll=None))]
    fn look_at(
        eye: &Bound<'_, PyAny>,
        target: Option<&Bound<'_, PyAny>>,
        up: Option<&Bound<'_, PyAny>>,
        fov: Option<&Bound<'_, PyAny>>,
        roll: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyCamera> {
        Self::checked(
            Spec::look_at(eye, target, up)?,
            Proj::Perspective {
                fov: num_or(fov, "fov", DEFAULT_FOV)?,
            },
            Aim {
                roll: opt_number(roll, "roll")?,
                ..Aim::default()
            },
        )
    }

    /// `look_at` with an orthographic projection `height` world units tall (default:
    /// the volume's bounding-sphere diameter).
    #[staticmethod]
    #[pyo3(signature = (eye, target=None, up=None, height=None, *, roll=None))]
    fn look_at_ortho(
        eye: &Bound<'_, PyAny>,
        target: Option<&Bound<'_, PyAny>>,
        up: Option<&Bound<'_, PyAny>>,
        height: Option<&Bound<'_, PyAny>>,
        roll: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyCamera> {
        Self::checked(
            Spec::look_at(eye, target, up)?,
            Proj::Orthographic {
                height: opt_positive(height, "height")?,
            },
            Aim {
                roll: opt_number(roll, "roll")?,
                ..Aim::default()
            },
        )
    }

    /// `"orbit"` or `"look_at"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.spec {
            Spec::Orbit { .. } => "orbit",
            Spec::LookAt { .. } => "look_at",
        }
    }

    /// `"perspective"` or `"orthographic"`.
    #[getter]
    fn projection(&self) -> &'static str {
        match self.proj {
            Proj::Perspective { .. } => "perspective",
            Proj::Orthographic { .. } => "orthographic",
        }
    }

    /// The eye, view axes and projection this camera has for a `width x height` image
    /// of `volume`, as a dict (`eye`, `forward`, `right`, `up`, and `fov` or `height`).
    /// An orbit without a distance frames the surface at `iso` when given (as a render
    /// does), else the whole volume.
    #[pyo3(signature = (volume, width=None, height=None, *, iso=None))]
    fn resolve_for<'py>(
        &self,
        py: Python<'py>,
        volume: PyRef<'py, PyVolume>,
        width: Option<&Bound<'py, PyAny>>,
        height: Option<&Bound<'py, PyAny>>,
        iso: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (w, h) = sides(width, height)?;
        let iso = iso.map(|i| finite(i, "iso")).transpose()?;
        let cam = self.resolve_for_volume(py, &volume, iso, w, h)?;
        let d = PyDict::new(py);
        d.set_item("eye", PyTuple::new(py, cam.eye)?)?;
        d.set_item("forward", PyTuple::new(py, cam.forward)?)?;
        d.set_item("right", PyTuple::new(py, cam.right)?)?;
        d.set_item("up", PyTuple::new(py, cam.up)?)?;
        match cam.projection {
            Projection::Perspective { fov_deg } => d.set_item("fov", fov_deg)?,
            Projection::Orthographic { height } => d.set_item("height", height)?,
        }
        Ok(d)
    }

    /// The primary rays of a `width x height` image of `volume`, one per pixel in row-major
    /// order (row 0 at the top): `(origins, directions)`, each `(height * width, 3)`
    /// float64, directions of unit length. `Renderer.trace` on these rays gives the
    /// render's depth when the render's ``iso`` is given (an orbit without a distance
    /// frames the surface at ``iso``; without it, the whole volume).
    #[pyo3(signature = (volume, width=None, height=None, *, iso=None))]
    fn rays<'py>(
        &self,
        py: Python<'py>,
        volume: PyRef<'py, PyVolume>,
        width: Option<&Bound<'py, PyAny>>,
        height: Option<&Bound<'py, PyAny>>,
        iso: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (w, h) = sides(width, height)?;
        crate::renderer::check_image_memory(w, h, 48)?;
        let iso = iso.map(|i| finite(i, "iso")).transpose()?;
        let cam = self.resolve_for_volume(py, &volume, iso, w, h)?;
        let (o, d) = py.detach(|| {
            let mut o = Vec::with_capacity(3 * w * h);
            let mut d = Vec::with_capacity(3 * w * h);
            for y in 0..h {
                for x in 0..w {
                    let r = cam.ray(x, y, w, h);
                    o.extend_from_slice(&r.origin);
                    d.extend_from_slice(&r.dir);
                }
            }
            (o, d)
        });
        let o = PyArray1::from_vec(py, o).reshape([w * h, 3])?;
        let d = PyArray1::from_vec(py, d).reshape([w * h, 3])?;
        Ok((o.into_any(), d.into_any()))
    }

    fn __repr__(&self) -> String {
        let proj = match self.proj {
            Proj::Perspective { fov } => format!("fov={fov:?}"),
            Proj::Orthographic { height: None } => "height=None".to_string(),
            Proj::Orthographic { height: Some(h) } => format!("height={h:?}"),
        };
        let ortho = if matches!(self.proj, Proj::Orthographic { .. }) {
            "_ortho"
        } else {
            ""
        };
        match self.spec {
            Spec::Orbit {
                azimuth,
                elevation,
                distance,
            } => {
                let opt = |v: Option<f64>| v.map_or_else(|| "None".into(), |x| format!("{x:?}"));
                format!(
                    "Camera.orbit{ortho}(azimuth={}, elevation={}, distance={}, {proj}{})",
                    opt(azimuth),
                    opt(elevation),
                    opt(distance),
                    self.aim.repr_args()
                )
            }
            Spec::LookAt { eye, target, up } => format!(
                "Camera.look_at{ortho}(eye={}, target={}, up={}, {proj}{})",
                fmt3(eye),
                target.map(fmt3).unwrap_or_else(|| "None".into()),
                fmt3(up),
                self.aim.repr_args()
            ),
        }
    }
}

fn fmt3(v: [f64; 3]) -> String {
    format!("({:?}, {:?}, {:?})", v[0], v[1], v[2])
}

/// Blinn-Phong shading with a headlight (the core's `Shading`). `color` is the surface
/// colour in the one colour convention of the CLI and `render(color=...)` (0-255
/// components, `"#rrggbb"`, a CSS name); `base`, the old spelling in linear 0..1 floats,
/// is still read with a `DeprecationWarning`.
#[pyclass(name = "Shading", module = "lipvol", frozen, eq)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PyShading {
    pub inner: Shading,
}

#[pymethods]
impl PyShading {
    #[new]
    #[pyo3(signature = (base=None, ambient=None, diffuse=None, specular=None, shininess=None, *, color=None))]
    fn new(
        py: Python<'_>,
        base: Option<&Bound<'_, PyAny>>,
        ambient: Option<&Bound<'_, PyAny>>,
        diffuse: Option<&Bound<'_, PyAny>>,
        specular: Option<&Bound<'_, PyAny>>,
        shininess: Option<&Bound<'_, PyAny>>,
        color: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyShading> {
        let d = Shading::default();
        let weight = |o: Option<&Bound<'_, PyAny>>, name: &str, default: f64| -> PyResult<f64> {
            match o {
                None => Ok(default),
                Some(o) => finite(o, name),
            }
        };
        let color = color.filter(|c| !c.is_none());
        let base = match (base.filter(|b| !b.is_none()), color) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give the surface colour once: color=(r, g, b) 0-255 (base= is its deprecated 0..1 spelling)",
                ));
            }
            (None, Some(c)) => lipvol::color::unit_rgb(args::color(c, "color")?),
            (Some(b), None) => {
                let v = finite_triple(b, "base", "(r, g, b) from 0 to 1")?;
                if v.iter().any(|c| !(0.0..=1.0).contains(c)) {
                    return Err(PyValueError::new_err(format!(
                        "base must be three numbers (r, g, b) from 0 to 1, got {v:?} \
                         (for 0-255 components use color=)"
                    )));
                }
                let msg = c"Shading(base=...) in 0..1 is deprecated: use color=(r, g, b) with 0-255 components, '#rrggbb' or a colour name, as render(color=...) and the CLI's --color";
                PyErr::warn(py, &py.get_type::<PyDeprecationWarning>(), msg, 1)?;
                v
            }
            (None, None) => d.base,
        };
        let inner = Shading {
            base,
            ambient: weight(ambient, "ambient", d.ambient)?,
            diffuse: weight(diffuse, "diffuse", d.diffuse)?,
            specular: weight(specular, "specular", d.specular)?,
            shininess: weight(shininess, "shininess", d.shininess)?,
            background: d.background,
        };
        inner
            .check()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyShading { inner })
    }

    /// The surface colour as ``(r, g, b)`` 0-255 (rounded from the linear value).
    #[getter]
    fn color(&self) -> (u8, u8, u8) {
        let c = lipvol::color::rgb8(self.inner.base);
        (c[0], c[1], c[2])
    }

    /// The surface colour in linear 0..1 channels, as the shading formula uses it.
    #[getter]
    fn base(&self) -> (f64, f64, f64) {
        let b = self.inner.base;
        (b[0], b[1], b[2])
    }
    #[getter]
    fn ambient(&self) -> f64 {
        self.inner.ambient
    }
    #[getter]
    fn diffuse(&self) -> f64 {
        self.inner.diffuse
    }
    #[getter]
    fn specular(&self) -> f64 {
        self.inner.specular
    }
    #[getter]
    fn shininess(&self) -> f64 {
        self.inner.shininess
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        let c = lipvol::color::rgb8(s.base);
        format!(
            "Shading(color=({}, {}, {}), ambient={:?}, diffuse={:?}, specular={:?}, shininess={:?})",
            c[0], c[1], c[2], s.ambient, s.diffuse, s.specular, s.shininess
        )
    }
}

/// `shading=` of `render`: `None` (the default), a `Shading`, or a dict of its arguments.
pub fn shading_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Shading> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Shading::default());
    };
    if let Ok(s) = obj.cast::<PyShading>() {
        return Ok(s.get().inner);
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let cls = obj.py().get_type::<PyShading>();
        let s = cls.call((), Some(d))?;
        return Ok(s.cast::<PyShading>()?.get().inner);
    }
    Err(PyTypeError::new_err(format!(
        "shading must be a lipvol.Shading, a dict of its arguments, or None; got {}",
        args::type_name(obj)
    )))
}

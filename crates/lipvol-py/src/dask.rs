//! The native half of `lipvol.dask` (python/lipvol/dask.py): one block of a larger volume
//! (`lipvol::window::Block`, built on a Dask worker and kept there), the view a client
//! resolves once and sends to every block as plain numbers, and the `RenderResult` the
//! merged blocks become.
//!
//! Everything that crosses a process boundary is made of Python floats, ints and tuples
//! (pickled exactly: a float is an f64), so a worker rebuilds the client's camera and
//! shading bit for bit ([`lipvol::Camera::from_parts`]).

use std::sync::Arc;
use std::time::Instant;

use lipvol::window::Block;
use lipvol::{Grid, Projection, Shading};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::args;
use crate::camera::shading_arg;
use crate::errors::{core_err, core_err_in};
use crate::renderer::PyRenderResult;
use crate::run::run_detached;
use crate::volume::PyVolume;

pub(crate) fn whole_grid(dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3]) -> PyResult<Grid> {
    Grid::new(dims, spacing, origin).map_err(|e| core_err_in("lipvol.dask volume", e))
}

/// One block of a larger volume: its samples (the cells it owns, the one-sample overlap
/// and a two-sample halo), the hierarchy built over them once, and its place in the
/// whole grid (`(x, y, z)` order throughout). Made by `lipvol.dask` on a worker.
#[pyclass(name = "_Block", module = "lipvol", frozen)]
pub struct PyBlock {
    block: Arc<Block>,
    build_seconds: f64,
}

#[pymethods]
impl PyBlock {
    /// `volume` holds the samples from whole-grid sample `stored_lo` on; the block owns
    /// cells `lo..hi` of the grid of `dims` samples with `spacing` and `origin`.
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        volume: &Bound<'_, PyAny>,
        dims: [usize; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        stored_lo: [usize; 3],
        lo: [usize; 3],
        hi: [usize; 3],
    ) -> PyResult<PyBlock> {
        let vol = volume.cast::<PyVolume>().map_err(|_| {
            PyTypeError::new_err(format!(
                "_Block needs a lipvol.Volume, got {}",
                args::type_name(volume)
            ))
        })?;
        let whole = whole_grid(dims, spacing, origin)?;
        let stored = vol.get().any().clone();
        let (block, build_seconds) = run_detached(
            py,
            move || {
                let start = Instant::now();
                let b = Block::new(whole, stored_lo, stored, lo, hi)?;
                Ok((b, start.elapsed().as_secs_f64()))
            },
            core_err,
        )?;
        Ok(PyBlock {
            block: Arc::new(block),
            build_seconds,
        })
    }

    /// Seconds the hierarchy (and the partial node ranges) took to build.
    #[getter]
    fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes held: samples and hierarchy.
    #[getter]
    fn memory_bytes(&self) -> usize {
        self.block.memory_bytes()
    }

    /// `((x0, y0, z0), (x1, y1, z1))`: the whole-grid cell box of the finest nodes meeting
    /// this block whose range holds `iso` (the union over blocks frames the surface), or
    /// `None`.
    fn surface_cells(&self, iso: f64) -> Option<([usize; 3], [usize; 3])> {
        self.block.surface_cells(iso)
    }

    /// The block's partial node ranges, shared (`lipvol.ChunkedRenderer` keeps them after
    /// dropping the block, to frame the surface without reading it again).
    fn surface_ranges(&self) -> crate::chunked::PySurfaceRanges {
        crate::chunked::PySurfaceRanges {
            ranges: self.block.surface_ranges(),
        }
    }

    /// Renders the block's screen footprint of a `width x height` image for threshold
    /// `iso` with `view` (from `_dask_view`). Returns a dict: `x0, y0, w, h`; `entry`
    /// (h, w) uint8 (0: the ray's first cell is elsewhere; 1/2: here, starting below/above
    /// `iso`); `hit` (2, h, w) float64 per side (inf: none); `rgba` (2, h, w, 4) uint8
    /// per side; `work` (h, w) uint32; `seconds`.
    /// With `shade=False`, `rgba` is None: colour only the hits kept after the merge,
    /// with `shade`.
    /// With `skip` (bool, the footprint's `(h, w)`, needs `shade=False`), the pixels
    /// where it is true are not traced and report nothing (`Block::render_depths_skipping`).
    #[pyo3(signature = (view, width, height, iso, shade=true, skip=None))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        view: &Bound<'py, PyDict>,
        width: usize,
        height: usize,
        iso: f64,
        shade: bool,
        skip: Option<numpy::PyReadonlyArray2<'py, bool>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (camera, shading) = parse_view(view)?;
        if shade && skip.is_some() {
            return Err(PyValueError::new_err(
                "_Block.render: skip= needs shade=False (skipped pixels have no colour)",
            ));
        }
        let skip: Option<Vec<bool>> = skip.map(|s| s.as_array().iter().copied().collect());
        let block = self.block.clone();
        let f = run_detached(
            py,
            move || {
                if let Some(skip) = &skip {
                    block.render_depths_skipping(&camera, width, height, iso, skip)
                } else if shade {
                    block.render(&camera, width, height, iso, &shading)
                } else {
                    block.render_depths(&camera, width, height, iso)
                }
            },
            core_err,
        )?;
        let (w, h) = (f.w, f.h);
        let d = PyDict::new(py);
        d.set_item("x0", f.x0)?;
        d.set_item("y0", f.y0)?;
        d.set_item("w", w)?;
        d.set_item("h", h)?;
        d.set_item("entry", PyArray1::from_vec(py, f.entry).reshape([h, w])?)?;
        let [h0, h1] = f.hit;
        let hit: Vec<f64> = h0.into_iter().chain(h1).collect();
        d.set_item("hit", PyArray1::from_vec(py, hit).reshape([2, h, w])?)?;
        if shade {
            let [c0, c1] = f.rgba;
            let rgba: Vec<u8> = c0.into_iter().chain(c1).collect();
            d.set_item("rgba", PyArray1::from_vec(py, rgba).reshape([2, h, w, 4])?)?;
        } else {
            d.set_item("rgba", py.None())?;
        }
        d.set_item("work", PyArray1::from_vec(py, f.work).reshape([h, w])?)?;
        d.set_item("seconds", f.render_seconds)?;
        Ok(d)
    }

    /// RGBA (n, 4) uint8 of the hits at `ts` (float64) of the rays through `pixels`
    /// (int64 row-major indices into the `width x height` image): the colours `render`
    /// gives those hits.
    fn shade<'py>(
        &self,
        py: Python<'py>,
        view: &Bound<'py, PyDict>,
        width: usize,
        height: usize,
        pixels: numpy::PyReadonlyArray1<'py, i64>,
        ts: numpy::PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (camera, shading) = parse_view(view)?;
        let pixels: Vec<u64> = pixels
            .as_array()
            .iter()
            .map(|&p| {
                u64::try_from(p).map_err(|_| PyValueError::new_err(format!("shade: pixel {p} < 0")))
            })
            .collect::<PyResult<_>>()?;
        let ts: Vec<f64> = ts.as_array().to_vec();
        let n = pixels.len();
        let block = self.block.clone();
        let rgba = run_detached(
            py,
            move || block.shade_pixels(&camera, (width, height), &pixels, &ts, &shading),
            core_err,
        )?;
        Ok(PyArray1::from_vec(py, rgba).reshape([n, 4])?.into_any())
    }

    /// `(x0, y0, w, h)`: the pixels of a `width x height` image whose rays may meet the
    /// block's box (`render`'s footprint), `(0, 0, 0, 0)` when it is off the image.
    fn footprint(
        &self,
        view: &Bound<'_, PyDict>,
        width: usize,
        height: usize,
    ) -> PyResult<(usize, usize, usize, usize)> {
        let (camera, _) = parse_view(view)?;
        lipvol::render::check_image_size(width, height).map_err(core_err)?;
        Ok(self
            .block
            .footprint(&camera, width, height)
            .unwrap_or((0, 0, 0, 0)))
    }

    /// A composite's part in this block for the rays through `pixels` (int64 row-major
    /// indices into the `width x height` image): the crossings of `isos` (ascending, each
    /// with its `styles` entry `(opacity, (r, g, b))` linear 0..1), shaded with the view's
    /// headlight, and the crossings query's state at the block's ends
    /// (`lipvol::window::Block::trace_crossings`). `given`: `(known, above, t_last)`,
    /// arrays `(n, K)` (bool, bool, float64), the entry state of each ray (default: the
    /// start sample where the ray starts here, else a guess from the field at the
    /// block's entry, which the merge checks).
    ///
    /// Returns a dict of `(n,)` arrays `on`, `holds_entry`, `stopped` (uint8), `t_in`,
    /// `t_out` (float64), `counts` (uint32: crossings per ray), `work` (uint32); `(n, K)`
    /// arrays `entry_known`, `entry_above`, `exit_known`, `exit_above` (uint8) and
    /// `entry_t_last`, `exit_t_last` (float64); the crossings, ray by ray in order: `t`
    /// (float64), `iso` (uint8), `rgb` (m, 3) float64; and `seconds`.
    #[pyo3(signature = (view, width, height, pixels, isos, styles, given=None))]
    #[allow(clippy::too_many_arguments)]
    fn crossings<'py>(
        &self,
        py: Python<'py>,
        view: &Bound<'py, PyDict>,
        width: usize,
        height: usize,
        pixels: numpy::PyReadonlyArray1<'py, i64>,
        isos: Vec<f64>,
        styles: Vec<(f64, [f64; 3])>,
        given: Option<(
            numpy::PyReadonlyArray2<'py, bool>,
            numpy::PyReadonlyArray2<'py, bool>,
            numpy::PyReadonlyArray2<'py, f64>,
        )>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (camera, shading) = parse_view(view)?;
        let isos = lipvol::IsoSet::new(&isos).map_err(|e| core_err_in("isos", e))?;
        if isos.values().len() != styles.len() {
            return Err(PyValueError::new_err(format!(
                "crossings: {} styles for {} iso-values",
                styles.len(),
                isos.len()
            )));
        }
        let pixels: Vec<u64> = pixels
            .as_array()
            .iter()
            .map(|&p| {
                u64::try_from(p)
                    .map_err(|_| PyValueError::new_err(format!("crossings: pixel {p} < 0")))
            })
            .collect::<PyResult<_>>()?;
        let n = pixels.len();
        let k = isos.len();
        let given: Option<Vec<Vec<lipvol::window::IsoSide>>> = match given {
            None => None,
            Some((known, above, t_last)) => {
                let (known, above, t_last) =
                    (known.as_array(), above.as_array(), t_last.as_array());
                for (a, name) in [
                    (known.shape(), "known"),
                    (above.shape(), "above"),
                    (t_last.shape(), "t_last"),
                ] {
                    if a != [n, k] {
                        return Err(PyValueError::new_err(format!(
                            "crossings: given {name} must have shape ({n}, {k}), got {a:?}"
                        )));
                    }
                }
                Some(
                    (0..n)
                        .map(|i| {
                            (0..k)
                                .map(|j| (known[[i, j]].then_some(above[[i, j]]), t_last[[i, j]]))
                                .collect()
                        })
                        .collect(),
                )
            }
        };
        let block = self.block.clone();
        let start = Instant::now();
        let found = run_detached(
            py,
            move || {
                block.render_crossings(
                    &camera,
                    (width, height),
                    &pixels,
                    &isos,
                    &styles,
                    &shading,
                    given.as_deref(),
                )
            },
            core_err,
        )?;
        let seconds = start.elapsed().as_secs_f64();
        let mut on = Vec::with_capacity(n);
        let mut holds = Vec::with_capacity(n);
        let mut stopped = Vec::with_capacity(n);
        let mut t_in = Vec::with_capacity(n);
        let mut t_out = Vec::with_capacity(n);
        let mut counts = Vec::with_capacity(n);
        let mut work = Vec::with_capacity(n);
        // Per end (entry, exit): known and above flags, and t_last, (n, k) each.
        let mut flags = [(); 4].map(|_| Vec::<u8>::with_capacity(n * k));
        let mut lasts = [(); 2].map(|_| Vec::<f64>::with_capacity(n * k));
        let (mut t, mut iso, mut rgb) = (Vec::new(), Vec::new(), Vec::new());
        for (r, samples) in &found {
            on.push(r.on as u8);
            holds.push(r.holds_entry as u8);
            stopped.push(r.stopped as u8);
            t_in.push(r.t_in);
            t_out.push(r.t_out);
            counts.push(r.crossings.len() as u32);
            work.push(*samples);
            for j in 0..k {
                for (end, side) in [&r.entry, &r.exit].into_iter().enumerate() {
                    // A block off the ray reports no state: unknown, no last crossing.
                    let (above, last) = side.get(j).copied().unwrap_or((None, f64::NEG_INFINITY));
                    flags[2 * end].push(above.is_some() as u8);
                    flags[2 * end + 1].push(above.unwrap_or(false) as u8);
                    lasts[end].push(last);
                }
            }
            for c in &r.crossings {
                t.push(c.t);
                iso.push(c.iso as u8);
                rgb.extend_from_slice(&c.rgb);
            }
        }
        let m = t.len();
        let d = PyDict::new(py);
        d.set_item("on", PyArray1::from_vec(py, on))?;
        d.set_item("holds_entry", PyArray1::from_vec(py, holds))?;
        d.set_item("stopped", PyArray1::from_vec(py, stopped))?;
        d.set_item("t_in", PyArray1::from_vec(py, t_in))?;
        d.set_item("t_out", PyArray1::from_vec(py, t_out))?;
        d.set_item("counts", PyArray1::from_vec(py, counts))?;
        d.set_item("work", PyArray1::from_vec(py, work))?;
        let [ek, ea, xk, xa] = flags;
        let [el, xl] = lasts;
        d.set_item("entry_known", PyArray1::from_vec(py, ek).reshape([n, k])?)?;
        d.set_item("entry_above", PyArray1::from_vec(py, ea).reshape([n, k])?)?;
        d.set_item("entry_t_last", PyArray1::from_vec(py, el).reshape([n, k])?)?;
        d.set_item("exit_known", PyArray1::from_vec(py, xk).reshape([n, k])?)?;
        d.set_item("exit_above", PyArray1::from_vec(py, xa).reshape([n, k])?)?;
        d.set_item("exit_t_last", PyArray1::from_vec(py, xl).reshape([n, k])?)?;
        d.set_item("t", PyArray1::from_vec(py, t))?;
        d.set_item("iso", PyArray1::from_vec(py, iso))?;
        d.set_item("rgb", PyArray1::from_vec(py, rgb).reshape([m, 3])?)?;
        d.set_item("seconds", seconds)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "lipvol._Block(build_seconds={:.3}, memory_bytes={})",
            self.build_seconds,
            self.block.memory_bytes()
        )
    }
}

fn triple_of(d: &Bound<'_, PyDict>, key: &str) -> PyResult<[f64; 3]> {
    d.get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("view: no {key:?}")))?
        .extract()
}

/// The camera and shading of a `_dask_view` dict.
pub(crate) fn parse_view(view: &Bound<'_, PyDict>) -> PyResult<(lipvol::Camera, Shading)> {
    let projection = match view.get_item("fov")? {
        Some(fov) => Projection::Perspective {
            fov_deg: fov.extract()?,
        },
        None => Projection::Orthographic {
            height: view
                .get_item("height")?
                .ok_or_else(|| PyValueError::new_err("view: neither fov nor height"))?
                .extract()?,
        },
    };
    let camera = lipvol::Camera::from_parts(
        triple_of(view, "eye")?,
        triple_of(view, "forward")?,
        triple_of(view, "right")?,
        triple_of(view, "up")?,
        projection,
    )
    .map_err(|e| core_err_in("view", e))?;
    let s: ([f64; 3], f64, f64, f64, f64, [u8; 4]) = view
        .get_item("shading")?
        .ok_or_else(|| PyValueError::new_err("view: no \"shading\""))?
        .extract()?;
    let shading = Shading {
        base: s.0,
        ambient: s.1,
        diffuse: s.2,
        specular: s.3,
        shininess: s.4,
        background: s.5,
    };
    shading.check().map_err(|e| core_err_in("view", e))?;
    Ok((camera, shading))
}

/// Whether `camera` (None: the default) frames the surface, so that the client must ask
/// the blocks for its box before resolving it.
#[pyfunction]
#[pyo3(signature = (camera=None))]
pub fn _camera_frames_surface(camera: Option<&Bound<'_, PyAny>>) -> PyResult<bool> {
    Ok(crate::renderer::camera_arg(camera)?.frames_surface())
}

/// The view of a `width x height` render of a volume of `dims` samples (x, y, z) with
/// `spacing` and `origin`: the camera as `Renderer.render` resolves it (`surface`, the
/// union of the blocks' `surface_cells`, stands in for the hierarchy's surface box) and
/// the shading with `color` and `background` applied, as plain numbers.
#[pyfunction]
#[pyo3(signature = (camera, dims, spacing, origin, width, height, shading=None, color=None, background=None, surface=None, iso=0.0))]
#[allow(clippy::too_many_arguments)]
pub fn _dask_view<'py>(
    py: Python<'py>,
    camera: Option<&Bound<'py, PyAny>>,
    dims: [usize; 3],
    spacing: [f64; 3],
    origin: [f64; 3],
    width: usize,
    height: usize,
    shading: Option<&Bound<'py, PyAny>>,
    color: Option<&Bound<'py, PyAny>>,
    background: Option<&Bound<'py, PyAny>>,
    surface: Option<([usize; 3], [usize; 3])>,
    iso: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let grid = whole_grid(dims, spacing, origin)?;
    lipvol::render::check_image_size(width, height).map_err(core_err)?;
    let cam = crate::renderer::camera_arg(camera)?;
    let framed = if cam.frames_surface() {
        match surface {
            Some((lo, hi)) => Ok(lipvol::view::cell_box_to_world(&grid, lo, hi)),
            None => Err(format!(
                "no part of the volume can hold the surface at iso {iso}: framing the whole volume"
            )),
        }
    } else {
        Ok(grid.world_bounds())
    };
    let camera = cam
        .resolve_framed(&grid, framed, width, height)
        .map_err(|e| core_err_in("camera", e))?;
    let mut shading = shading_arg(shading)?;
    if let Some(bg) = background.filter(|b| !b.is_none()) {
        shading.background = args::color(bg, "background")?;
    }
    if let Some(c) = color.filter(|c| !c.is_none()) {
        shading.base = lipvol::color::unit_rgb(args::color(c, "color")?);
    }
    shading.check().map_err(|e| core_err_in("shading", e))?;
    let d = PyDict::new(py);
    d.set_item("eye", PyTuple::new(py, camera.eye)?)?;
    d.set_item("forward", PyTuple::new(py, camera.forward)?)?;
    d.set_item("right", PyTuple::new(py, camera.right)?)?;
    d.set_item("up", PyTuple::new(py, camera.up)?)?;
    match camera.projection {
        Projection::Perspective { fov_deg } => d.set_item("fov", fov_deg)?,
        Projection::Orthographic { height } => d.set_item("height", height)?,
    }
    let s = shading;
    d.set_item(
        "shading",
        (
            PyTuple::new(py, s.base)?,
            s.ambient,
            s.diffuse,
            s.specular,
            s.shininess,
            PyTuple::new(py, s.background)?,
        ),
    )?;
    Ok(d)
}

/// One surface of `_dask_styles`: iso-value, opacity, linear colour.
type SurfaceStyle = (f64, f64, [f64; 3]);

/// `surfaces=` of `lipvol.dask.render`, as `Renderer.render` reads it (each item an
/// iso-value, `(iso, color, opacity)` or a dict; numbers only: percentiles need the whole
/// histogram): `(composite, styles, isos)` with `styles` one `(iso, opacity, (r, g, b))` per
/// surface, ascending by iso-value, the colour linear 0..1 (default: the shading's base
/// after `color`), `composite` whether they are composited (several surfaces, or one
/// not opaque: `lipvol::integrator::Look`'s rule), and `isos` the iso-values in the order
/// given (the first frames the default view, as in `Renderer.render`).
#[pyfunction]
#[pyo3(signature = (surfaces, shading=None, color=None))]
pub fn _dask_styles(
    surfaces: &Bound<'_, PyAny>,
    shading: Option<&Bound<'_, PyAny>>,
    color: Option<&Bound<'_, PyAny>>,
) -> PyResult<(bool, Vec<SurfaceStyle>, Vec<f64>)> {
    let mut base = shading_arg(shading)?.base;
    if let Some(c) = color.filter(|c| !c.is_none()) {
        base = lipvol::color::unit_rgb(args::color(c, "color")?);
    }
    let items = crate::look::surface_items(surfaces)?;
    let mut styles = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let iso: f64 = item.iso.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "lipvol.dask.render: surfaces[{i}] iso must be a number, got {} (percentiles and 'auto' need the whole volume's histogram: compute it with dask and pass the value)",
                args::repr(&item.iso)
            ))
        })?;
        if !(item.opacity > 0.0 && item.opacity <= 1.0) {
            return Err(PyValueError::new_err(format!(
                "surfaces[{i}]: opacity {} must be in (0, 1]",
                item.opacity
            )));
        }
        styles.push((iso, item.opacity, item.color.unwrap_or(base)));
    }
    let values: Vec<f64> = styles.iter().map(|s| s.0).collect();
    lipvol::IsoSet::new(&values).map_err(|e| core_err_in("surfaces", e))?;
    let composite = styles.len() > 1 || styles.iter().any(|s| s.1 < 1.0);
    styles.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((composite, styles, values))
}

/// The composite of each ray's crossings, given in the whole walk's order: `counts`
/// (n,) uint32 crossings per ray, then per crossing `iso` (m,) uint8 (index into
/// `opacities`) and `rgb` (m, 3) float64 linear colour, `t` (m,) float64. Returns
/// `(rgba (n, 4) uint8, depth (n,) float32)`: each ray's colour composited front to back
/// over `background` (RGBA 0-255) with exactly `Renderer.render`'s arithmetic
/// (`lipvol::integrator::composite_over`, stopping at its opacity limit) and the first
/// crossing's `t` (inf and the background where a ray has none).
#[pyfunction]
pub fn _composite<'py>(
    py: Python<'py>,
    counts: numpy::PyReadonlyArray1<'py, u32>,
    iso: numpy::PyReadonlyArray1<'py, u8>,
    rgb: numpy::PyReadonlyArray2<'py, f64>,
    t: numpy::PyReadonlyArray1<'py, f64>,
    opacities: Vec<f64>,
    background: [u8; 4],
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    use lipvol::crossing::Flow;
    use lipvol::integrator::{composite_finish, composite_over};
    let (counts, iso, rgb, t) = (
        counts.as_array(),
        iso.as_array(),
        rgb.as_array(),
        t.as_array(),
    );
    let m = iso.len();
    let total: u64 = counts.iter().map(|&c| c as u64).sum();
    if total != m as u64 || t.len() != m || rgb.shape() != [m, 3] {
        return Err(PyValueError::new_err(format!(
            "_composite: counts sum to {total}; iso, t and rgb must have that many rows ({m}, {}, {:?})",
            t.len(),
            rgb.shape()
        )));
    }
    if let Some(&i) = iso.iter().find(|&&i| i as usize >= opacities.len()) {
        return Err(PyValueError::new_err(format!(
            "_composite: iso index {i} with {} opacities",
            opacities.len()
        )));
    }
    let bg = background.map(|c| c as f64 / 255.0);
    let n = counts.len();
    let mut out = Vec::with_capacity(4 * n);
    let mut depth = Vec::with_capacity(n);
    let mut at = 0usize;
    for &c in counts.iter() {
        let (mut color, mut alpha) = ([0.0; 3], 0.0);
        let end = at + c as usize;
        for j in at..end {
            let px = [rgb[[j, 0]], rgb[[j, 1]], rgb[[j, 2]]];
            if composite_over(&mut color, &mut alpha, opacities[iso[j] as usize], px) == Flow::Stop
            {
                break;
            }
        }
        if c == 0 {
            out.extend(bg.map(lipvol::shading::quantize));
            depth.push(f32::INFINITY);
        } else {
            let rgba = composite_finish(color, alpha, bg);
            out.extend(rgba.map(lipvol::shading::quantize));
            depth.push(t[at] as f32);
        }
        at = end;
    }
    Ok((
        PyArray1::from_vec(py, out).reshape([n, 4])?.into_any(),
        PyArray1::from_vec(py, depth).into_any(),
    ))
}

/// A `RenderResult` from merged arrays: `image` (h, w, 4) uint8, `depth` (h, w) float32,
/// `work` (h, w) uint32, `stats` a dict; `isos` every surface's iso-value in the order
/// given (default `[iso]`).
#[pyfunction]
#[pyo3(signature = (image, depth, work, stats, iso, method, width, height, interval, isos=None))]
#[allow(clippy::too_many_arguments)]
pub fn _render_result(
    py: Python<'_>,
    image: Py<PyAny>,
    depth: Py<PyAny>,
    work: Py<PyAny>,
    stats: Bound<'_, PyDict>,
    iso: f64,
    method: &str,
    width: usize,
    height: usize,
    interval: (f64, f64),
    isos: Option<Vec<f64>>,
) -> PyResult<PyRenderResult> {
    let method = args::method(Some(method))?;
    let check = |a: &Py<PyAny>, shape: &[usize], dtype: &str, name: &str| -> PyResult<()> {
        let a = a.bind(py);
        let got: Vec<usize> = a.getattr("shape")?.extract()?;
        let dt: String = a.getattr("dtype")?.str()?.extract()?;
        if got != shape || dt != dtype {
            return Err(PyValueError::new_err(format!(
                "_render_result: {name} must be {dtype} of shape {shape:?}, got {dt} {got:?}"
            )));
        }
        Ok(())
    };
    check(&image, &[height, width, 4], "uint8", "image")?;
    check(&depth, &[height, width], "float32", "depth")?;
    check(&work, &[height, width], "uint32", "work")?;
    let mut result = PyRenderResult::from_parts(
        image,
        depth,
        work,
        stats.unbind(),
        iso,
        method.name(),
        (width, height),
        interval,
    );
    if let Some(isos) = isos {
        result.isos = isos;
    }
    Ok(result)
}

//! `lipvol.Renderer`: the threshold-independent hierarchy of one volume, built once, and
//! its `render` / `trace`; `lipvol.RenderResult`.

use std::sync::Arc;
use std::time::Instant;

use lipvol::budget::{MemoryBudget, OverBudget, RENDER_BYTES_PER_PIXEL, image_part};
use lipvol::integrator::Look;
use lipvol::iso::IsoSpec;
use lipvol::method::MethodOptions;
use lipvol::render::{self, Control};
use lipvol::stats::StepHistogram;
use lipvol::{Method, Prepared, Scene};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyImportError, PyMemoryError, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use crate::args;
use crate::camera::{PyCamera, shading_arg};
use crate::errors::{core_err, core_err_in, io_err};
use crate::look::{
    ao_arg, caps_arg, clip_box_arg, clip_color_err, clip_planes_arg, color_by_arg, color_range_arg,
    colormap_arg, light_arg, look, spp_arg, surface_items,
};
use crate::run::{in_pool, perf_counter, run_cancellable, run_detached};
use crate::volume::PyVolume;
use lipvol::look_options::ClipColorOptions;
use lipvol::surface_color::FieldRanges;

/// Refuses an image whose buffers would not fit in the available memory (the core accepts
/// any side up to `MAX_IMAGE_SIDE`, but 32768 x 32768 needs tens of GiB), before any
/// allocation: an allocation failure would abort the interpreter.
pub fn check_image_memory(width: usize, height: usize, bytes_per_pixel: u64) -> PyResult<()> {
    let need = (width as u64) * (height as u64) * bytes_per_pixel;
    let available = lipvol_io::default_max_bytes();
    if need > available {
        const GIB: f64 = (1u64 << 30) as f64;
        return Err(PyValueError::new_err(format!(
            "image size {width} x {height} is invalid: it needs about {:.1} GiB of memory, more than the {:.1} GiB available",
            need as f64 / GIB,
            available as f64 / GIB
        )));
    }
    Ok(())
}

/// What does not fit `max_memory=`, as Python's MemoryError.
fn over_budget(o: OverBudget) -> PyErr {
    PyMemoryError::new_err(o.describe("max_memory"))
}

/// Prepares a threshold and, with `max_memory=`, checks its structures (built, no ray cast
/// yet) beside the scene and `extra`: the outer error is the core's, the inner a refusal.
fn prepare_within<'s>(
    scene: &'s Scene,
    budget: Option<MemoryBudget>,
    extra: &[(&'static str, u64)],
    (method, isos, options): (Method, &[f64], &MethodOptions),
) -> lipvol::Result<Result<Prepared<'s>, OverBudget>> {
    let prepared = scene.prepare_set(method, isos, options)?;
    Ok(match budget {
        Some(b) => b.check_prepared(scene, extra, &prepared).map(|()| prepared),
        None => Ok(prepared),
    })
}

/// Casts rays through one volume. Building it computes the threshold-independent
/// hierarchy once (GIL released); `render` and `trace` then work for any iso-value and
/// method, from any number of threads at once.
#[pyclass(name = "Renderer", module = "lipvol", frozen)]
pub struct PyRenderer {
    scene: Arc<Scene>,
    volume: Py<PyVolume>,
    build_seconds: f64,
    /// The volume's value and gradient ranges, the default span of `color_by`'s and the
    /// caps' colormaps: scanned for on the first render that needs them, then kept.
    ranges: Arc<FieldRanges>,
    /// `max_memory=`: every render is checked against it.
    budget: Option<MemoryBudget>,
}

/// Everything a render needs that is parsed from Python arguments.
struct RenderJob {
    isos: Vec<f64>,
    look: Look,
    method: lipvol::Method,
    options: MethodOptions,
    step_histogram: bool,
    /// `culling=False`: [`Control::no_culling`].
    no_culling: bool,
    camera: lipvol::Camera,
    width: usize,
    height: usize,
}

impl PyRenderer {
    /// The scene, shared with whoever else serves it (the viewer).
    pub fn scene(&self) -> Arc<Scene> {
        self.scene.clone()
    }

    /// `max_memory=`, when given: the viewer checks its frames against it too.
    pub fn budget(&self) -> Option<MemoryBudget> {
        self.budget
    }
}

#[pymethods]
impl PyRenderer {
    #[new]
    #[pyo3(signature = (volume, index=None, *, max_memory=None))]
    fn new(
        py: Python<'_>,
        volume: &Bound<'_, PyAny>,
        index: Option<std::path::PathBuf>,
        max_memory: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyRenderer> {
        let vol = volume.cast::<PyVolume>().map_err(|_| {
            PyTypeError::new_err(format!(
                "Renderer needs a lipvol.Volume (from lipvol.Volume.from_numpy or lipvol.open), got {}",
                args::type_name(volume)
            ))
        })?;
        let any = vol.get().any().clone();
        let budget = match max_memory.filter(|m| !m.is_none()) {
            None => None,
            Some(m) => Some(MemoryBudget {
                limit_bytes: args::memory_size(m, "max_memory")?,
                samples_mapped: vol.get().samples_mapped(),
            }),
        };
        if let Some(b) = &budget {
            b.check_scene(&any, index.is_some()).map_err(over_budget)?;
        }
        // Built here, or loaded from a saved index (checked against these samples).
        enum Failed {
            Core(lipvol::Error),
            Io(lipvol_io::IoError),
        }
        let (scene, build_seconds) = run_detached(
            py,
            move || {
                let start = Instant::now();
                let scene = match index {
                    None => Scene::new(any).map_err(Failed::Core)?,
                    Some(path) => {
                        let h = lipvol_io::read_index(&path, &any).map_err(Failed::Io)?;
                        Scene::with_hierarchy(any, h).map_err(Failed::Core)?
                    }
                };
                Ok((scene, start.elapsed().as_secs_f64()))
            },
            |e| match e {
                Failed::Core(e) => core_err(e),
                Failed::Io(e) => crate::errors::io_err(py, e),
            },
        )?;
        let mut scene = scene;
        if let Some(b) = &budget {
            // The leap maps get what a default-sized render leaves.
            let side = lipvol::camera::DEFAULT_IMAGE_SIZE;
            b.fit_render(&mut scene, (side, side))
                .map_err(over_budget)?;
        }
        Ok(PyRenderer {
            scene: Arc::new(scene),
            volume: vol.clone().unbind(),
            build_seconds,
            ranges: Arc::default(),
            budget,
        })
    }

    /// Writes the hierarchy to ``path`` (atomically) for ``Renderer(volume, index=path)``
    /// and the CLI's ``--index``.
    fn save_index(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let scene = self.scene.clone();
        run_detached(
            py,
            move || lipvol_io::write_index(&path, &scene),
            |e| crate::errors::io_err(py, e),
        )
    }

    /// The volume this renderer draws.
    #[getter]
    fn volume(&self, py: Python<'_>) -> Py<PyVolume> {
        self.volume.clone_ref(py)
    }

    /// Seconds taken to build the hierarchy (once, in the constructor).
    #[getter]
    fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Renders the iso-surface ``f(x) = iso``, or several ``surfaces``.
    ///
    /// ``camera``: a ``lipvol.Camera`` (default ``Camera.orbit()``, the CLI's default view);
    /// ``width`` x ``height`` pixels; ``method``: one of ``lipvol.METHODS``;
    /// ``background``: RGBA (or RGB) 0-255, or ``"#rrggbb[aa]"``; ``color``: the surface
    /// colour in the same forms (the CLI's ``--color``); ``shading``: a ``lipvol.Shading``
    /// or a dict of its arguments (``color`` overrides its ``base``).
    ///
    /// The integrator (the CLI's ``--surface``, ``--light``, ``--shadows``, ``--ao``,
    /// ``--spp``): ``surfaces``, instead of ``iso``, a list of surfaces, each an iso-value,
    /// ``(iso, color, opacity)`` or ``{"iso": ..., "color": ..., "opacity": ...}``
    /// (several, or one with opacity below 1, are composited front to back); ``light``: a
    /// direction ``(x, y, z)`` towards a light infinitely far away or ``{"point": (x, y,
    /// z)}`` (default: a headlight); ``shadows``: shadow rays towards ``light``; ``ao``:
    /// ``N`` or ``(N, radius)`` ambient-occlusion rays up to ``radius`` cells (default 8);
    /// ``spp``: ``K`` for ``K x K`` samples per pixel.
    ///
    /// Clip and colour (the CLI's ``--clip-plane`` ... ``--colorbar``): ``clip_planes``, a
    /// list of ``(nx, ny, nz, d)`` each keeping the world points with ``n . x <= d``;
    /// ``clip_box``: ``(x0, y0, z0, x1, y1, z1)``, keeping its inside (every ray, shadow
    /// and occlusion rays too, is cut to the kept part); ``caps``: ``True``/``"above"``
    /// or ``"below"`` (the solid side of the iso-value), the cut faces drawn where the
    /// planes pass inside the surface, coloured by the field through ``colormap``;
    /// ``color_by``: ``"value"``, ``"gradient"`` or a ``lipvol.Volume`` on the same grid,
    /// sampled at the hit; ``colormap``: one of ``lipvol.COLORMAPS``; ``color_range``:
    /// ``(lo, hi)`` the colormap spans (default: the coloured quantity's range);
    /// ``colorbar``: a labelled colour bar at the image's right edge.
    ///
    /// Runs on all cores (``threads=N``: on a pool of N workers built for the call) with
    /// the GIL released; Ctrl-C stops it within a tile and raises ``KeyboardInterrupt``.
    /// ``culling=False`` traces every primary ray over its whole interval (no frame
    /// culling, the CLI's ``--culling off``): the same image, only the work differs.
    #[pyo3(signature = (iso=None, camera=None, width=None, height=None, method=None, background=None, shading=None, color=None, *, surfaces=None, light=None, shadows=false, ao=None, spp=None, clip_planes=None, clip_box=None, caps=None, color_by=None, colormap=None, color_range=None, colorbar=false, step=None, step_histogram=false, culling=true, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn render(
        &self,
        py: Python<'_>,
        iso: Option<&Bound<'_, PyAny>>,
        camera: Option<&Bound<'_, PyAny>>,
        width: Option<&Bound<'_, PyAny>>,
        height: Option<&Bound<'_, PyAny>>,
        method: Option<&str>,
        background: Option<&Bound<'_, PyAny>>,
        shading: Option<&Bound<'_, PyAny>>,
        color: Option<&Bound<'_, PyAny>>,
        surfaces: Option<&Bound<'_, PyAny>>,
        light: Option<&Bound<'_, PyAny>>,
        shadows: bool,
        ao: Option<&Bound<'_, PyAny>>,
        spp: Option<&Bound<'_, PyAny>>,
        clip_planes: Option<&Bound<'_, PyAny>>,
        clip_box: Option<&Bound<'_, PyAny>>,
        caps: Option<&Bound<'_, PyAny>>,
        color_by: Option<&Bound<'_, PyAny>>,
        colormap: Option<&str>,
        color_range: Option<&Bound<'_, PyAny>>,
        colorbar: bool,
        step: Option<&Bound<'_, PyAny>>,
        step_histogram: bool,
        culling: bool,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyRenderResult> {
        let threads = args::threads(threads)?;
        let iso = iso.filter(|i| !i.is_none());
        let surfaces = surfaces.filter(|s| !s.is_none());
        let styles: Vec<(f64, Option<[f64; 3]>, f64)> = match (iso, surfaces) {
            (Some(iso), None) => vec![(iso_arg(py, iso, &self.scene)?, None, 1.0)],
            (None, Some(list)) => surface_items(list)?
                .into_iter()
                .map(|s| Ok((iso_arg(py, &s.iso, &self.scene)?, s.color, s.opacity)))
                .collect::<PyResult<_>>()?,
            (None, None) => {
                return Err(PyTypeError::new_err(
                    "iso must be a number, \"pN\" or \"auto\" for one surface, got None; or give surfaces=[...] for several",
                ));
            }
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give iso for one surface or surfaces for each, not both",
                ));
            }
        };
        let isos: Vec<f64> = styles.iter().map(|s| s.0).collect();
        // The first surface frames the default view and names the result, as in the CLI.
        let iso = isos[0];
        let light = light_arg(light)?;
        let occlusion = ao_arg(ao)?;
        let spp = spp_arg(spp)?;
        let method = args::method(method)?;
        let options = options_arg(step)?;
        let camera = camera_arg(camera)?;
        let size = lipvol::camera::DEFAULT_IMAGE_SIZE;
        let width = width
            .filter(|w| !w.is_none())
            .map_or(Ok(size), |w| args::image_side(w, "width"))?;
        let height = height
            .filter(|h| !h.is_none())
            .map_or(Ok(size), |h| args::image_side(h, "height"))?;
        render::check_image_size(width, height).map_err(core_err)?;
        check_image_memory(width, height, RENDER_BYTES_PER_PIXEL)?;
        if let Some(b) = &self.budget {
            b.check_render(&self.scene, (width, height))
                .map_err(over_budget)?;
        }
        let mut shading = shading_arg(shading)?;
        if let Some(bg) = background.filter(|b| !b.is_none()) {
            shading.background = args::color(bg, "background")?;
        }
        if let Some(c) = color.filter(|c| !c.is_none()) {
            shading.base = lipvol::color::unit_rgb(args::color(c, "color")?);
        }
        // `iso=` is the plain surface (no styles), as `--iso` is in the CLI.
        let styles = if surfaces.is_some() { &styles[..] } else { &[] };
        let mut look = look(shading, styles, light, shadows, occlusion, spp);
        let (color_source, bar_what) = color_by_arg(color_by)?;
        let clip_color = ClipColorOptions {
            planes: clip_planes_arg(clip_planes)?,
            clip_box: clip_box_arg(clip_box)?,
            caps: caps_arg(caps)?,
            color_by: color_source,
            colormap: colormap_arg(colormap)?,
            range: color_range_arg(color_range)?,
        };
        let scale = {
            let rendered = self.scene.volume().clone();
            let options = clip_color.clone();
            let mut l = look.clone();
            let ranges = self.ranges.clone();
            let s = py.detach(move || {
                options
                    .apply_with(&mut l, &rendered, &ranges)
                    .map(|s| (s, l))
            });
            let (s, l) = s.map_err(clip_color_err)?;
            look = l;
            s
        };
        let bar = match (colorbar, scale) {
            (false, _) => None,
            (true, Some(scale)) => Some(scale),
            (true, None) => {
                return Err(PyValueError::new_err(
                    "colorbar shows the colormap of color_by or caps: give one",
                ));
            }
        };
        let camera = camera
            .resolve_scene(&self.scene, iso, width, height)
            .map_err(|e| core_err_in("camera", e))?;
        let job = RenderJob {
            isos,
            look,
            method,
            options,
            step_histogram,
            no_culling: !culling,
            camera,
            width,
            height,
        };
        let scene = &*self.scene;
        let budget = self.budget;
        let (frame, build_per_iso, start, end) = run_cancellable(
            py,
            |cancel| {
                in_pool(threads, || {
                    let start = Instant::now();
                    let prepared = match prepare_within(
                        scene,
                        budget,
                        &[image_part((job.width, job.height))],
                        (job.method, &job.isos, &job.options),
                    )? {
                        Ok(p) => p,
                        Err(o) => return Ok(Err(o)),
                    };
                    let frame = render::render_look(
                        &prepared,
                        &job.camera,
                        job.width,
                        job.height,
                        &job.look,
                        &Control {
                            cancel: Some(cancel),
                            step_histogram: job.step_histogram,
                            no_culling: job.no_culling,
                            ..Control::default()
                        },
                    )?;
                    let per_iso = prepared.build_seconds + frame.view_build_seconds;
                    Ok(Ok((frame, per_iso, start, Instant::now())))
                })
            },
            core_err,
        )?
        .map_err(over_budget)?;

        warn_if_missed(py, &frame.stats, &job.isos, &self.scene, &self.ranges)?;
        let stats = stats_dict(py, &frame.stats)?;
        stats.set_item("build_once_ms", 1e3 * self.build_seconds)?;
        stats.set_item("build_per_iso_ms", 1e3 * build_per_iso)?;
        stats.set_item("render_ms", 1e3 * frame.render_seconds)?;
        stats.set_item(
            "threads",
            threads.unwrap_or_else(rayon::current_num_threads),
        )?;
        let steps = match &frame.steps {
            Some(hist) => Some(histogram(py, hist)?),
            None => None,
        };
        let (w, h) = (frame.width, frame.height);
        let mut frame = frame;
        if let Some(scale) = bar {
            lipvol_plot::draw_colorbar(
                std::path::Path::new("colorbar"),
                &mut frame.rgba,
                (w, h),
                scale.map,
                scale.range,
                &bar_what,
            )
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        }
        let image = PyArray1::from_vec(py, frame.rgba).reshape([h, w, 4])?;
        let depth = PyArray1::from_vec(py, frame.depth).reshape([h, w])?;
        let work = PyArray1::from_vec(py, frame.work).reshape([h, w])?;
        Ok(PyRenderResult {
            image: image.into_any().unbind(),
            depth: depth.into_any().unbind(),
            work: work.into_any().unbind(),
            stats: stats.unbind(),
            iso,
            isos: job.isos,
            method: job.method.name(),
            width: w,
            height: h,
            steps,
            started: perf_counter(start),
            finished: perf_counter(end),
        })
    }

    /// First-hit distances of explicit rays: ``origins`` and ``directions`` are ``(N, 3)``
    /// arrays of world coordinates (or one ``(3,)`` row for all rays; directions need not
    /// be unit length). Returns ``(N,)`` float64: the world distance along the normalised
    /// direction to the first point where the field equals ``iso``, ``inf`` for a miss.
    /// With ``return_stats=True``, returns ``(distances, stats)``. Integer arrays are read
    /// exactly (as float64); bool arrays are refused. ``threads=N`` runs it on a pool of N
    /// workers built for the call. A C-contiguous float64 array is read in place (not
    /// copied); other layouts and dtypes are converted once. The statistics include
    /// ``rays_ms`` (checking the rays) and ``trace_ms`` (the traversal). ``clip_planes``
    /// and ``clip_box`` (as for ``render``) cut each ray to the kept region first, as a
    /// render cuts its rays: the first hits of a camera's pixel rays are the depth of a
    /// render with the same clip.
    /// ``culling=False`` traces every ray over its whole interval (the CLI's ``--culling
    /// off``; culled or not, the distances are the same).
    #[pyo3(signature = (origins, directions, iso, method=None, *, step=None, return_stats=false, all_crossings=false, clip_planes=None, clip_box=None, culling=true, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn trace<'py>(
        &self,
        py: Python<'py>,
        origins: &Bound<'py, PyAny>,
        directions: &Bound<'py, PyAny>,
        iso: &Bound<'py, PyAny>,
        method: Option<&str>,
        step: Option<&Bound<'py, PyAny>>,
        return_stats: bool,
        all_crossings: bool,
        clip_planes: Option<&Bound<'py, PyAny>>,
        clip_box: Option<&Bound<'py, PyAny>>,
        culling: bool,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let threads = args::threads(threads)?;
        // The clip through the conversion `render` uses (its refusals named the same way).
        let mut look = Look::headlight(lipvol::Shading::default());
        ClipColorOptions {
            planes: clip_planes_arg(clip_planes)?,
            clip_box: clip_box_arg(clip_box)?,
            ..ClipColorOptions::default()
        }
        .apply(&mut look, self.scene.volume())
        .map_err(clip_color_err)?;
        let clip = look.clip;
        let isos = iso_args(py, iso, &self.scene)?;
        let method = args::method(method)?;
        let options = options_arg(step)?;
        // Read in place (no copy of a C-contiguous float64 array; others converted once by
        // NumPy), checked and normalised in parallel with the GIL released.
        let o = ray_array(py, origins, "origins")?;
        let d = ray_array(py, directions, "directions")?;
        let (o_rows, d_rows) = (o.rows, d.rows);
        let n = match (o_rows, d_rows) {
            (a, b) if a == b => a,
            (1, b) => b,
            (a, 1) => a,
            (a, b) => {
                return Err(PyValueError::new_err(format!(
                    "origins has {a} rows but directions has {b}: give the same number (or one row for all)"
                )));
            }
        };
        // The result (8 bytes per ray, for first hits) and any float64 copy of the rays
        // (none when they are read in place), before either is made.
        let distance_bytes = if all_crossings { 0 } else { n as u64 * 8 };
        check_memory(distance_bytes + o.copy_bytes + d.copy_bytes, "rays")?;
        let held = [
            ("ray copies", o.copy_bytes + d.copy_bytes),
            ("distances", distance_bytes),
        ];
        if let Some(b) = &self.budget {
            b.check_with(&self.scene, &held).map_err(over_budget)?;
        }
        let o = o.read(py, "origins")?;
        let d = d.read(py, "directions")?;
        let not_contiguous = |e: numpy::AsSliceError| PyValueError::new_err(e.to_string());
        let os = o.as_slice().map_err(not_contiguous)?;
        let ds = d.as_slice().map_err(not_contiguous)?;
        // One row is given to every ray (stride 0).
        let stride = |rows: usize| if rows == 1 { 0 } else { 3 };
        let rows = render::RayRows::new(os, stride(o_rows), ds, stride(d_rows), n)
            .ok_or_else(|| PyValueError::new_err("origins/directions: fewer numbers than rows"))?;
        let scene = &*self.scene;
        let budget = self.budget;
        let (out, stats, per_iso, rays_s, trace_s) = run_cancellable(
            py,
            |cancel| {
                in_pool(threads, || {
                    // Bad rays are refused before the threshold is prepared, as before
                    // (the inner result: reported as `trace: ...`).
                    let start = Instant::now();
                    let rays = match rows.check() {
                        Ok(rays) => rays,
                        Err(e) => return Ok(Err(TraceRefusal::Rays(e))),
                    };
                    let rays_s = start.elapsed().as_secs_f64();
                    let prepared =
                        match prepare_within(scene, budget, &held, (method, &isos, &options))? {
                            Ok(p) => p,
                            Err(o) => return Ok(Err(TraceRefusal::Budget(o))),
                        };
                    let control = Control {
                        cancel: Some(cancel),
                        no_culling: !culling,
                        ..Control::default()
                    };
                    let start = Instant::now();
                    let (out, stats) = if all_crossings {
                        let (c, stats) = render::trace_crossings_rows_clipped(
                            &prepared, &rays, &clip, &control,
                        )?;
                        (Traced::Crossings(c), stats)
                    } else {
                        let (t, stats) =
                            render::trace_rows_clipped(&prepared, &rays, &clip, &control)?;
                        (Traced::FirstHits(t), stats)
                    };
                    let trace_s = start.elapsed().as_secs_f64();
                    Ok(Ok((out, stats, prepared.build_seconds, rays_s, trace_s)))
                })
            },
            core_err,
        )?
        .map_err(|refusal| match refusal {
            TraceRefusal::Rays(e) => core_err_in("trace", e),
            TraceRefusal::Budget(o) => over_budget(o),
        })?;
        // The arrays were borrowed (read in place) until here.
        drop((o, d));
        warn_if_missed(py, &stats, &isos, &self.scene, &self.ranges)?;
        let result = match out {
            Traced::FirstHits(t) => PyArray1::from_vec(py, t).into_any(),
            Traced::Crossings(c) => {
                // The iso index refers to the values sorted ascending.
                let ray: Vec<i64> = c.iter().map(|(r, _)| *r as i64).collect();
                let t: Vec<f64> = c.iter().map(|(_, x)| x.t).collect();
                let iso: Vec<i64> = c.iter().map(|(_, x)| x.iso as i64).collect();
                let dir: Vec<f64> = c.iter().map(|(_, x)| x.direction()).collect();
                (
                    PyArray1::from_vec(py, ray),
                    PyArray1::from_vec(py, t),
                    PyArray1::from_vec(py, iso),
                    PyArray1::from_vec(py, dir),
                )
                    .into_pyobject(py)?
                    .into_any()
            }
        };
        if return_stats {
            let s = stats_dict(py, &stats)?;
            s.set_item("build_per_iso_ms", 1e3 * per_iso)?;
            s.set_item("rays_ms", 1e3 * rays_s)?;
            s.set_item("trace_ms", 1e3 * trace_s)?;
            s.set_item(
                "threads",
                threads.unwrap_or_else(rayon::current_num_threads),
            )?;
            Ok((result, s).into_pyobject(py)?.into_any())
        } else {
            Ok(result)
        }
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "lipvol.Renderer({}, build_seconds={:.3})",
            self.volume.bind(py).get().summary(),
            self.build_seconds
        )
    }
}

/// `iso=`: a number, or a string `"p99"` / `"auto"` resolved on the volume's samples (the
/// CLI's `--iso` forms).
fn iso_arg(py: Python<'_>, iso: &Bound<'_, PyAny>, scene: &Arc<Scene>) -> PyResult<f64> {
    if let Ok(text) = iso.extract::<String>() {
        let spec = IsoSpec::parse(&text).map_err(|e| PyValueError::new_err(format!("iso: {e}")))?;
        let scene = scene.clone();
        return py
            .detach(move || spec.resolve(scene.volume()))
            .map_err(|e| PyValueError::new_err(format!("iso {text:?}: {e}")));
    }
    args::number(iso, "iso")
}

/// `iso=` of `trace`: a number, a "pN"/"auto" string (resolved on the volume), or a
/// sequence of numbers (several surfaces).
fn iso_args(py: Python<'_>, iso: &Bound<'_, PyAny>, scene: &Arc<Scene>) -> PyResult<Vec<f64>> {
    if iso.extract::<String>().is_ok() {
        return Ok(vec![iso_arg(py, iso, scene)?]);
    }
    args::numbers(iso, "iso")
}

/// A `UserWarning` when no ray hit the surface, with the data's range (one per iso-value).
fn warn_if_missed(
    py: Python<'_>,
    stats: &lipvol::RenderStats,
    isos: &[f64],
    scene: &Scene,
    ranges: &FieldRanges,
) -> PyResult<()> {
    // No rays asked for is not a miss.
    if stats.hit_rays > 0 || stats.rays == 0 {
        return Ok(());
    }
    // Scanned once per renderer (a pass over every sample), not on every missed call.
    let range = Some(ranges.value(scene.volume()));
    for &iso in isos {
        let text = lipvol::iso::miss_message(iso, range).replace(
            "a percentile (p99) or auto",
            "a percentile (\"p99\") or \"auto\"",
        );
        let msg = std::ffi::CString::new(text).expect("no NUL in the message");
        PyErr::warn(py, &py.get_type::<PyUserWarning>(), &msg, 1)?;
    }
    Ok(())
}

/// `step=` of the sampling methods (`None`: the core's default), checked by the core.
fn options_arg(step: Option<&Bound<'_, PyAny>>) -> PyResult<MethodOptions> {
    let mut options = MethodOptions::default();
    if let Some(s) = step.filter(|s| !s.is_none()) {
        options.step = args::number(s, "step")?;
    }
    options.validate().map_err(|e| core_err_in("step", e))?;
    Ok(options)
}

/// `(edges, counts)`: bin edges in cells (`BINS + 1`, float64) and counts (`BINS`, uint64).
fn histogram<'py>(py: Python<'py>, h: &StepHistogram) -> PyResult<Py<PyAny>> {
    let n = h.counts.len();
    let mut edges: Vec<f64> = (0..n).map(|b| StepHistogram::bin_range(b).0).collect();
    edges.push(StepHistogram::bin_range(n.saturating_sub(1)).1);
    let edges = PyArray1::from_vec(py, edges);
    let counts = PyArray1::from_vec(py, h.counts.clone());
    Ok((edges, counts).into_pyobject(py)?.into_any().unbind())
}

pub(crate) fn camera_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<PyCamera> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(PyCamera::default()),
        Some(o) => o.cast::<PyCamera>().map(|c| *c.get()).map_err(|_| {
            PyTypeError::new_err(format!(
                "camera must be a lipvol.Camera (e.g. lipvol.Camera.orbit(...)) or None, got {}",
                args::type_name(o)
            ))
        }),
    }
}

fn check_memory(need: u64, what: &str) -> PyResult<()> {
    let available = lipvol_io::default_max_bytes();
    if need > available {
        return Err(PyValueError::new_err(format!(
            "{what}: needs about {need} bytes of memory, more than the {available} available"
        )));
    }
    Ok(())
}

/// `(N, 3)` (or `(3,)`) real numbers as rows of float64, and how many rows. A C-contiguous,
/// aligned float64 array is read in place (`np.require` returns it as it is); other
/// integer and float dtypes and layouts are converted once, by NumPy, to float64 (exactly,
/// or to the nearest double for 64-bit integers); complex, bool, object and string arrays
/// are refused.
fn ray_array<'py>(py: Python<'py>, obj: &Bound<'py, PyAny>, name: &str) -> PyResult<RayArray<'py>> {
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|e| PyTypeError::new_err(format!("{name}: cannot be read as an array: {e}")))?
        .cast_into::<PyUntypedArray>()
        .map_err(|e| PyTypeError::new_err(e.to_string()))?;
    let kind = {
        use numpy::PyArrayDescrMethods;
        arr.dtype().kind()
    };
    if !matches!(kind, b'i' | b'u' | b'f') {
        return Err(PyTypeError::new_err(format!(
            "{name} must hold real numbers (an integer or float dtype), got dtype {}",
            arr.dtype().str().map(|s| s.to_string()).unwrap_or_default()
        )));
    }
    let shape = arr.shape().to_vec();
    let rows = match shape.as_slice() {
        [3] => 1,
        [n, 3] => *n,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape (N, 3) or (3,), got {shape:?}"
            )));
        }
    };
    // `np.require(a, float64, ("C", "A"))` returns `a` itself exactly when it is native
    // float64, C-contiguous and aligned; otherwise it makes a float64 copy.
    let in_place = {
        use numpy::PyArrayDescrMethods;
        let flags = arr.getattr("flags")?;
        arr.dtype().is_equiv_to(&numpy::dtype::<f64>(py))
            && flags.getattr("c_contiguous")?.extract::<bool>()?
            && flags.getattr("aligned")?.extract::<bool>()?
    };
    let copy_bytes = if in_place { 0 } else { rows as u64 * 24 };
    Ok(RayArray {
        arr,
        rows,
        copy_bytes,
    })
}

/// Why a trace stopped before its rays were traced: a bad ray, or `max_memory=`.
enum TraceRefusal {
    Rays(lipvol::Error),
    Budget(OverBudget),
}

/// A ray array as given, before any conversion: its rows, and the bytes a float64 copy
/// of it would take (0 when it is read in place), so a budget is checked before the copy.
struct RayArray<'py> {
    arr: Bound<'py, PyUntypedArray>,
    rows: usize,
    copy_bytes: u64,
}

impl<'py> RayArray<'py> {
    /// The rows as float64, C order and aligned: the array itself when it already is one.
    fn read(self, py: Python<'py>, name: &str) -> PyResult<numpy::PyReadonlyArrayDyn<'py, f64>> {
        let np = py.import("numpy")?;
        let f = np
            .getattr("require")?
            .call1((&self.arr, np.getattr("float64")?, ("C", "A")))?
            .cast_into::<numpy::PyArrayDyn<f64>>()
            .map_err(|e| PyTypeError::new_err(e.to_string()))?;
        let ro = f
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
        debug_assert_eq!(ro.len(), self.rows * 3);
        Ok(ro)
    }
}

/// The core's statistics summary (totals and per-ray averages) as a dict.
fn stats_dict<'py>(py: Python<'py>, stats: &lipvol::RenderStats) -> PyResult<Bound<'py, PyDict>> {
    let value =
        serde_json::to_value(stats.summary()).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    if let serde_json::Value::Object(map) = value {
        for (k, v) in map {
            d.set_item(k, json_to_py(py, &v)?)?;
        }
    }
    Ok(d)
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items: Vec<Bound<'py, PyAny>> = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<_>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// One rendered image: ``image`` (H x W x 4 uint8 RGBA, row 0 at the top), ``depth``
/// (H x W float32 world distance of the hit, ``inf`` for background), ``work`` (H x W
/// uint32 field samples per pixel) and ``stats`` (the core's statistics and timings).
/// Shows inline in Jupyter; ``to_pil()`` and ``save(path)`` convert and write it.
#[pyclass(name = "RenderResult", module = "lipvol", frozen)]
pub struct PyRenderResult {
    image: Py<PyAny>,
    depth: Py<PyAny>,
    work: Py<PyAny>,
    stats: Py<PyDict>,
    iso: f64,
    pub(crate) isos: Vec<f64>,
    method: &'static str,
    width: usize,
    height: usize,
    steps: Option<Py<PyAny>>,
    started: f64,
    finished: f64,
}

impl PyRenderResult {
    /// A result from arrays made elsewhere (`lipvol.dask` merges its blocks' images),
    /// shapes and dtypes checked by the caller.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_parts(
        image: Py<PyAny>,
        depth: Py<PyAny>,
        work: Py<PyAny>,
        stats: Py<PyDict>,
        iso: f64,
        method: &'static str,
        (width, height): (usize, usize),
        (started, finished): (f64, f64),
    ) -> PyRenderResult {
        PyRenderResult {
            image,
            depth,
            work,
            stats,
            iso,
            isos: vec![iso],
            method,
            width,
            height,
            steps: None,
            started,
            finished,
        }
    }

    /// The current RGBA bytes of `image` (which the caller may have edited in place).
    fn rgba(&self, py: Python<'_>) -> PyResult<Vec<u8>> {
        let img = self
            .image
            .bind(py)
            .cast::<numpy::PyArray3<u8>>()
            .map_err(|e| PyTypeError::new_err(e.to_string()))?;
        let ro = img.readonly();
        Ok(ro.as_array().iter().copied().collect())
    }
}

#[pymethods]
impl PyRenderResult {
    /// H x W x 4 uint8 RGBA, row 0 at the top.
    #[getter]
    fn image(&self, py: Python<'_>) -> Py<PyAny> {
        self.image.clone_ref(py)
    }
    /// H x W float32: world distance from the eye (or image plane) to the hit; ``inf`` where
    /// the ray found no surface.
    #[getter]
    fn depth(&self, py: Python<'_>) -> Py<PyAny> {
        self.depth.clone_ref(py)
    }
    /// H x W uint32: field samples taken per pixel.
    #[getter]
    fn work(&self, py: Python<'_>) -> Py<PyAny> {
        self.work.clone_ref(py)
    }
    /// The core's statistics (rays, hits, samples and steps per ray, ...) and timings in ms.
    #[getter]
    fn stats(&self, py: Python<'_>) -> Py<PyDict> {
        self.stats.clone_ref(py)
    }
    /// The (first) surface's iso-value.
    #[getter]
    fn iso(&self) -> f64 {
        self.iso
    }
    /// Every surface's iso-value, in the order given.
    #[getter]
    fn isos(&self) -> Vec<f64> {
        self.isos.clone()
    }
    #[getter]
    fn method(&self) -> &'static str {
        self.method
    }
    #[getter]
    fn width(&self) -> usize {
        self.width
    }
    #[getter]
    fn height(&self) -> usize {
        self.height
    }
    /// ``(edges, counts)`` of the step lengths (in cells) of every ray, in logarithmic bins,
    /// when rendered with ``step_histogram=True``; otherwise ``None``.
    #[getter]
    fn step_histogram(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.steps.as_ref().map(|s| s.clone_ref(py))
    }
    /// ``(start, end)``: ``time.perf_counter()`` readings taken inside the native render
    /// (GIL released) when its work began and ended.
    #[getter]
    fn interval(&self) -> (f64, f64) {
        (self.started, self.finished)
    }

    /// The image as PNG bytes (Jupyter calls this to show the result inline).
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let rgba = self.rgba(py)?;
        let png = lipvol_io::encode_png_rgba(self.width, self.height, &rgba)
            .map_err(PyValueError::new_err)?;
        Ok(PyBytes::new(py, &png))
    }

    /// Writes the image in the format the extension names, as the CLI's ``-o`` does:
    /// ``.png`` (8-bit RGBA) or ``.jpg``/``.jpeg`` (RGB, quality 90, alpha dropped);
    /// another extension raises ``ValueError`` before anything is written. Atomic.
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        lipvol_io::ImageFormat::from_path(&path)
            .map_err(|problem| PyValueError::new_err(format!("{}: {problem}", path.display())))?;
        let rgba = self.rgba(py)?;
        let (w, h) = (self.width, self.height);
        run_detached(
            py,
            move || lipvol_io::write_image_rgba(&path, w, h, &rgba),
            |e| io_err(py, e),
        )
    }

    /// The image as a ``PIL.Image.Image`` (RGBA); needs Pillow.
    fn to_pil<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let image = py.import("PIL.Image").map_err(|_| {
            PyImportError::new_err("RenderResult.to_pil() needs Pillow: pip install pillow")
        })?;
        image.call_method1("fromarray", (self.image.bind(py),))
    }

    fn __repr__(&self) -> String {
        format!(
            "lipvol.RenderResult({} x {}, iso={:?}, method='{}')",
            self.width, self.height, self.iso, self.method
        )
    }
}

/// What `Renderer.trace` computed: first-hit distances, or every crossing.
enum Traced {
    FirstHits(Vec<f64>),
    Crossings(Vec<(usize, lipvol::Crossing)>),
}

//! The render loop (the band scheduler): bands of image rows in parallel (rayon), each pixel's
//! colour from an integrator ([`crate::integrator::Look`]); and the batch tracers for
//! explicit rays (first hits, or every crossing).
//!
//! Nothing is allocated per ray: each band writes its own rows of the frame and keeps its
//! own statistics, and the traversals keep their state on the stack.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::camera::{Camera, PixelRays, Projection, add, dot, normalize};
use crate::clip::Clip;
use crate::crossing::{AllCrossings, Crossing, Segment};
use crate::cull::{CULL_TILE, Span, TileSpans};
use crate::error::{Error, Result};
use crate::integrator::Look;
use crate::ray::{IndexRay, Ray};
use crate::scene::Prepared;
use crate::shading::Shading;
use crate::stats::{RayLog, RenderStats, StepHistogram};

/// Rows of a band, the render loop's unit of work (a multiple of [`CULL_TILE`]).
pub const BAND: usize = 8;
const _: () = assert!(BAND.is_multiple_of(CULL_TILE));

/// Largest image side accepted.
pub const MAX_IMAGE_SIDE: usize = 32768;

/// Largest pixel count accepted: 16384^2. A render holds about 24 bytes per pixel while it
/// runs (colour, depth and work, per tile and in the frame), so this caps it near 6 GiB.
pub const MAX_IMAGE_PIXELS: usize = 1 << 28;

/// A rendered image and what it cost.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// Row-major RGBA, row 0 at the top.
    pub rgba: Vec<u8>,
    /// Ray parameter of the hit (world distance from the eye or image plane), +inf where
    /// the ray found nothing.
    pub depth: Vec<f32>,
    /// Field samples per pixel.
    pub work: Vec<u32>,
    pub stats: RenderStats,
    /// Step lengths of every ray, when [`Control::step_histogram`] asked for them.
    pub steps: Option<StepHistogram>,
    /// Time spent before the rays on per-threshold structures the view needed that the
    /// preparation leaves to the first frame of a threshold (`lipschitz+`'s forward
    /// distances of the rays' octants, [`Camera::octants`]); 0 once they exist. Not part
    /// of `render_seconds`: a bench counts it as per-threshold work, with
    /// [`Prepared::build_seconds`].
    pub view_build_seconds: f64,
    pub render_seconds: f64,
}

/// Hooks for a long render: progress (tiles done out of a total), cancellation, and
/// whether to collect a histogram of step lengths (slightly slower).
#[derive(Default)]
pub struct Control<'a> {
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
    pub cancel: Option<&'a AtomicBool>,
    pub step_histogram: bool,
    /// Trace every primary ray over its whole interval: no frame culling
    /// ([`crate::cull`]; the image is the same either way, only the work differs).
    pub no_culling: bool,
}

/// Checks an image size before any buffer is allocated.
pub fn check_image_size(width: usize, height: usize) -> Result<()> {
    let bad = |problem: &str| Error::BadImageSize {
        width,
        height,
        problem: problem.to_string(),
    };
    if width == 0 || height == 0 {
        return Err(bad("width and height must be at least 1"));
    }
    if width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(bad(&format!("each side must be at most {MAX_IMAGE_SIDE}")));
    }
    if width * height > MAX_IMAGE_PIXELS {
        return Err(bad(&format!(
            "at most {MAX_IMAGE_PIXELS} pixels (16384 x 16384) can be rendered at once"
        )));
    }
    Ok(())
}

/// Casts one ray: its hit parameter (if any), the samples it took, and its statistics
/// (and its steps, into `steps` when given).
#[inline]
pub fn cast(
    prepared: &Prepared<'_>,
    ray: &Ray,
    stats: &mut RenderStats,
    steps: Option<&mut StepHistogram>,
) -> (Option<(f64, IndexRay)>, u32) {
    cast_within(prepared, ray, Span::ALL, stats, steps)
}

/// [`cast`] with the ray cut to `span` (its tile's culling interval, [`crate::cull`]):
/// a ray left with nothing to search is counted as culled and not traversed.
#[inline]
pub fn cast_within(
    prepared: &Prepared<'_>,
    ray: &Ray,
    span: Span,
    stats: &mut RenderStats,
    steps: Option<&mut StepHistogram>,
) -> (Option<(f64, IndexRay)>, u32) {
    cast_index_ray(
        prepared,
        IndexRay::new(&prepared.grid, ray),
        span,
        stats,
        steps,
    )
}

/// [`cast_within`] of a ray already in index space ([`IndexRay::new`]'s answer: `None`
/// when it misses the volume).
#[inline(always)]
fn cast_index_ray(
    prepared: &Prepared<'_>,
    iray: Option<IndexRay>,
    span: Span,
    stats: &mut RenderStats,
    steps: Option<&mut StepHistogram>,
) -> (Option<(f64, IndexRay)>, u32) {
    let Some(iray) = iray else {
        stats.add(&RayLog::new(), false, false, 0.0);
        return (None, 0);
    };
    match iray.narrowed(span.t0, span.t1) {
        None => {
            stats.add_culled();
            (None, 0)
        }
        Some(iray) => {
            let mut log = match steps {
                Some(h) => RayLog::with_histogram(h, iray.cells_per_t),
                None => RayLog::new(),
            };
            let hit = prepared.first_hit(&iray, &mut log);
            stats.add(&log, true, hit.is_some(), iray.cells_per_t);
            (hit.map(|t| (t, iray)), log.samples)
        }
    }
}

/// Renders `width x height` pixels with the headlight surface integrator (the original
/// renderer's image).
pub fn render(
    prepared: &Prepared<'_>,
    camera: &Camera,
    width: usize,
    height: usize,
    shading: &Shading,
    control: &Control<'_>,
) -> Result<Frame> {
    render_look(
        prepared,
        camera,
        width,
        height,
        &Look::headlight(*shading),
        control,
    )
}

/// Renders `width x height` pixels, each coloured by `look`.
///
/// The frame is cut into bands of [`BAND`] rows, traced in parallel; each band writes its
/// own rows of the frame's buffers (disjoint slices), so nothing is copied after the
/// last band and no buffer is allocated per band. Inside a band the pixels go by culling
/// tile ([`CULL_TILE`] square, [`crate::cull`]): an empty tile of the default integrator
/// is filled with the background in one go.
pub fn render_look(
    prepared: &Prepared<'_>,
    camera: &Camera,
    width: usize,
    height: usize,
    look: &Look,
    control: &Control<'_>,
) -> Result<Frame> {
    check_image_size(width, height)?;
    look.check(prepared)?;
    // What the primary rays' octants need, built side by side before any ray asks for it
    // (a ray would build it alone, the other thread waiting for nothing).
    let view_start = Instant::now();
    prepared.prepare_octants(camera.octants(&prepared.grid, width, height));
    let view_build_seconds = view_start.elapsed().as_secs_f64();
    let start = Instant::now();
    // Per culling tile, the interval its primary rays are cut to (or none: empty).
    let spans = match &prepared.cull_boxes {
        Some(boxes) if !control.no_culling => {
            Some(TileSpans::new(boxes, &prepared.grid, camera, width, height))
        }
        _ => None,
    };
    let plain = look.is_plain();
    // The plain path's rays, per column and row ([`PixelRays`]), and a perspective eye's
    // index point, shared by every ray ([`IndexRay::from_index_origin`]).
    let pixel_rays = plain.then(|| camera.pixel_rays(width, height));
    let eye_index = pixel_rays
        .as_ref()
        .and_then(PixelRays::shared_origin)
        .map(|e| IndexRay::index_origin(&prepared.grid, e));
    let total = height.div_ceil(BAND);
    let done = AtomicUsize::new(0);
    let cancelled = || {
        control
            .cancel
            .map(|c| c.load(Ordering::Relaxed))
            .unwrap_or(false)
    };

    // Zeroed buffers come from the allocator's zeroed pages, so only the depths that stay
    // +inf and the pixels that stay background are written, each once, by its band.
    let mut rgba = vec![0u8; width * height * 4];
    let mut depth = vec![0f32; width * height];
    let mut work = vec![0u32; width * height];
    let parts: Vec<Option<(RenderStats, Option<StepHistogram>)>> = rgba
        .par_chunks_mut(4 * width * BAND)
        .zip(depth.par_chunks_mut(width * BAND))
        .zip(work.par_chunks_mut(width * BAND))
        .enumerate()
        .map(|(band, ((rgba, depth), work))| {
            if cancelled() {
                return None;
            }
            let mut stats = RenderStats::default();
            let mut steps = control.step_histogram.then(StepHistogram::default);
            let y0 = band * BAND;
            let h = depth.len() / width;
            for ty in (0..h).step_by(CULL_TILE) {
                let ys = ty..(ty + CULL_TILE).min(h);
                for tx in (0..width).step_by(CULL_TILE) {
                    let xs = tx..(tx + CULL_TILE).min(width);
                    let span = spans.as_ref().map_or(Span::ALL, |s| s.span(tx, y0 + ty));
                    if plain && span.is_empty() {
                        // The default integrator's background, with no ray cast at all
                        // (depth +inf, work 0).
                        for y in ys.clone() {
                            let row = y * width;
                            for i in row + xs.start..row + xs.end {
                                stats.add_culled();
                                rgba[4 * i..4 * i + 4].copy_from_slice(&look.shading.background);
                                depth[i] = f32::INFINITY;
                            }
                        }
                        continue;
                    }
                    for y in ys.clone() {
                        for x in xs.clone() {
                            let i = y * width + x;
                            let (px, d, samples) = match &pixel_rays {
                                // The default integrator, inlined: the first hit,
                                // headlight-shaded (what `Look::pixel` computes for it,
                                // without the general path's per-ray bookkeeping).
                                Some(rays) => {
                                    let ray = rays.ray(x, y0 + y);
                                    let iray = match eye_index {
                                        Some(o) => {
                                            IndexRay::from_index_origin(&prepared.grid, o, ray.dir)
                                        }
                                        None => IndexRay::new(&prepared.grid, &ray),
                                    };
                                    let (hit, samples) = cast_index_ray(
                                        prepared,
                                        iray,
                                        span,
                                        &mut stats,
                                        steps.as_mut(),
                                    );
                                    let shading = &look.shading;
                                    match hit {
                                        Some((t, iray)) => (
                                            shading.shade(prepared.gradient(iray.at(t)), ray.dir),
                                            t as f32,
                                            samples,
                                        ),
                                        None => (shading.background, f32::INFINITY, samples),
                                    }
                                }
                                None => look.pixel(
                                    prepared,
                                    camera,
                                    (x, y0 + y),
                                    (width, height),
                                    span,
                                    &mut stats,
                                    steps.as_mut(),
                                ),
                            };
                            work[i] = samples;
                            depth[i] = d;
                            rgba[4 * i..4 * i + 4].copy_from_slice(&px);
                        }
                    }
                }
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = control.progress {
                p(n, total);
            }
            Some((stats, steps))
        })
        .collect();
    if cancelled() {
        return Err(Error::Interrupted);
    }

    let mut frame = Frame {
        width,
        height,
        rgba,
        depth,
        work,
        stats: RenderStats::default(),
        steps: control.step_histogram.then(StepHistogram::default),
        view_build_seconds,
        render_seconds: 0.0,
    };
    for (stats, steps) in parts.into_iter().flatten() {
        frame.stats.merge(&stats);
        if let (Some(all), Some(part)) = (frame.steps.as_mut(), steps.as_ref()) {
            all.merge(part);
        }
    }
    frame.render_seconds = start.elapsed().as_secs_f64();
    Ok(frame)
}

/// Why a row `(origin xyz, direction xyz)` is not a ray, in [`Error::BadRay`]'s words, or
/// the ray (its direction normalised by [`Ray::new`]).
#[inline]
fn ray_of_row(r: [f64; 6]) -> std::result::Result<Ray, &'static str> {
    if r.iter().any(|v| !v.is_finite()) {
        return Err("origin or direction is not finite");
    }
    Ray::new([r[0], r[1], r[2]], [r[3], r[4], r[5]]).ok_or("direction has zero length")
}

/// Why a row is not a ray ([`ray_of_row`]'s verdict) without normalising it: a direction
/// has a length `sqrt(s)` that is finite and > 0 exactly when `s = |d|^2` is (the
/// components are finite here, so `s` is finite or `+inf`, never NaN; `sqrt` keeps 0 and
/// `+inf` and maps every other finite `s > 0` to a finite value > 0).
#[inline]
fn row_problem(r: [f64; 6]) -> Option<&'static str> {
    if r.iter().any(|v| !v.is_finite()) {
        return Some("origin or direction is not finite");
    }
    let s = r[3] * r[3] + r[4] * r[4] + r[5] * r[5];
    (!(s.is_finite() && s > 0.0)).then_some("direction has zero length")
}

/// Validates explicit rays given as `(origin, direction)` rows; zero-length or non-finite
/// rows are refused with their index.
pub fn rays_from_rows(rows: &[[f64; 6]]) -> Result<Vec<Ray>> {
    rows.iter()
        .enumerate()
        .map(|(index, r)| {
            ray_of_row(*r).map_err(|problem| Error::BadRay {
                index,
                problem: problem.into(),
            })
        })
        .collect()
}

/// Explicit rays read in place from arrays of numbers (a NumPy array's buffer, a .npy
/// file's values), so that a batch is never copied into rows or `Ray`s: ray `i`'s origin
/// is `origins[i * origin_stride..][..3]` and its direction
/// `directions[i * direction_stride..][..3]`. A stride of 0 gives every ray the same row
/// (one row broadcast to all). Build with [`RayRows::new`], then [`RayRows::check`] them.
#[derive(Clone, Copy, Debug)]
pub struct RayRows<'a> {
    origins: &'a [f64],
    origin_stride: usize,
    directions: &'a [f64],
    direction_stride: usize,
    len: usize,
}

impl<'a> RayRows<'a> {
    /// `len` rays over the two arrays (see the type); `None` when a slice is too short
    /// for `len` rows at its stride.
    pub fn new(
        origins: &'a [f64],
        origin_stride: usize,
        directions: &'a [f64],
        direction_stride: usize,
        len: usize,
    ) -> Option<RayRows<'a>> {
        // Row `len - 1` ends at `(len - 1) * stride + 3`.
        let fits = |s: &[f64], stride: usize| {
            len == 0
                || (len - 1)
                    .checked_mul(stride)
                    .and_then(|k| k.checked_add(3))
                    .is_some_and(|end| end <= s.len())
        };
        (fits(origins, origin_stride) && fits(directions, direction_stride)).then_some(RayRows {
            origins,
            origin_stride,
            directions,
            direction_stride,
            len,
        })
    }

    /// Rows of six numbers, origin xyz then direction xyz (an `(N, 6)` array, as `lipvol
    /// trace --rays` reads); `None` when the length is not a multiple of 6.
    pub fn interleaved(rows: &'a [f64]) -> Option<RayRows<'a>> {
        if !rows.len().is_multiple_of(6) {
            return None;
        }
        let directions = rows.get(3..).unwrap_or(&[]);
        RayRows::new(rows, 6, directions, 6, rows.len() / 6)
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline(always)]
    fn row(&self, i: usize) -> [f64; 6] {
        let o = &self.origins[i * self.origin_stride..][..3];
        let d = &self.directions[i * self.direction_stride..][..3];
        [o[0], o[1], o[2], d[0], d[1], d[2]]
    }

    /// Checks every row as [`rays_from_rows`] does (finite, a direction of non-zero
    /// length), in parallel, before anything is traced. The error names the first bad row
    /// (the smallest index, as the sequential check does) with the same words.
    ///
    /// The same pass finds whether the rays form a bundle that [`PinholeSpans`] can cull
    /// (one origin, within 60 degrees of a view), so that culling costs no pass of its own.
    pub fn check(self) -> Result<CheckedRays<'a>> {
        const CHUNK: usize = 4096;
        let n = self.len;
        let split = |r: [f64; 6]| ([r[0], r[1], r[2]], [r[3], r[4], r[5]]);
        let bundle = (n >= TRACE_CULL_MIN_RAYS)
            .then(|| Bundle::sample(n, |i| split(self.row(i))))
            .flatten();
        // Per chunk, in order: its first bad row (it stops there), else the widest
        // tangent of its rays against the bundle's view.
        let parts: Vec<(Option<(usize, &'static str)>, f64)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|k| {
                let mut widest: f64 = 0.0;
                for i in k * CHUNK..((k + 1) * CHUNK).min(n) {
                    let r = self.row(i);
                    if let Some(problem) = row_problem(r) {
                        return (Some((i, problem)), widest);
                    }
                    if let Some(b) = &bundle {
                        let (o, d) = split(r);
                        widest = widest.max(b.tangent(o, d));
                    }
                }
                (None, widest)
            })
            .collect();
        let mut widest: f64 = 0.0;
        for (bad, w) in parts {
            if let Some((index, problem)) = bad {
                return Err(Error::BadRay {
                    index,
                    problem: problem.into(),
                });
            }
            widest = widest.max(w);
        }
        let view = bundle.and_then(|b| b.camera(widest));
        Ok(CheckedRays { rows: self, view })
    }
}

/// Rows that passed [`RayRows::check`]: every one is a ray, normalised (by [`Ray::new`],
/// the same bits as [`rays_from_rows`]) when it is traced, never stored.
#[derive(Clone, Copy, Debug)]
pub struct CheckedRays<'a> {
    rows: RayRows<'a>,
    /// The synthetic camera of [`PinholeSpans`], when the rows are such a bundle.
    view: Option<Camera>,
}

impl CheckedRays<'_> {
    pub fn len(&self) -> usize {
        self.rows.len
    }

    pub fn is_empty(&self) -> bool {
        self.rows.len == 0
    }

    /// Ray `i`. `None` only if the numbers changed since the check (memory that another
    /// thread writes while it is traced, e.g. a NumPy array modified by Python code
    /// during the call); the tracers then count the ray as missing the volume.
    #[inline]
    pub fn ray(&self, i: usize) -> Option<Ray> {
        // `Ray::new` alone: the row's numbers were found finite, and it still refuses a
        // non-finite origin or length (so also a NaN or infinite component written since).
        let r = self.rows.row(i);
        Ray::new([r[0], r[1], r[2]], [r[3], r[4], r[5]])
    }
}

/// Explicit rays by index: a slice of [`Ray`]s, or checked rows read in place.
trait RaySource: Sync {
    fn count(&self) -> usize;
    fn get(&self, i: usize) -> Option<Ray>;
    /// Ray `i`'s origin and its direction as given (not normalised).
    fn row(&self, i: usize) -> ([f64; 3], [f64; 3]);
    /// The synthetic camera of [`PinholeSpans`] when the rays are a bundle it can cull
    /// (at least [`TRACE_CULL_MIN_RAYS`] of them).
    fn view(&self) -> Option<Camera>;
}

impl RaySource for [Ray] {
    fn count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn get(&self, i: usize) -> Option<Ray> {
        Some(self[i])
    }
    #[inline(always)]
    fn row(&self, i: usize) -> ([f64; 3], [f64; 3]) {
        (self[i].origin, self[i].dir)
    }
    fn view(&self) -> Option<Camera> {
        let n = self.len();
        if n < TRACE_CULL_MIN_RAYS {
            return None;
        }
        let bundle = Bundle::sample(n, |i| self.row(i))?;
        let widest = self
            .par_iter()
            .with_min_len(4096)
            .map(|r| bundle.tangent(r.origin, r.dir))
            .reduce(|| 0.0, f64::max);
        bundle.camera(widest)
    }
}

impl RaySource for CheckedRays<'_> {
    fn count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn get(&self, i: usize) -> Option<Ray> {
        self.ray(i)
    }
    #[inline(always)]
    fn row(&self, i: usize) -> ([f64; 3], [f64; 3]) {
        let r = self.rows.row(i);
        ([r[0], r[1], r[2]], [r[3], r[4], r[5]])
    }
    fn view(&self) -> Option<Camera> {
        self.view
    }
}

/// First-hit distances of explicit rays (`+inf` for a miss), in parallel.
pub fn trace(
    prepared: &Prepared<'_>,
    rays: &[Ray],
    control: &Control<'_>,
) -> Result<(Vec<f64>, RenderStats)> {
    trace_clipped(prepared, rays, &Clip::none(), control)
}

/// `ray` in index space cut to `clip`, as the integrator cuts a primary ray (see
/// [`crate::integrator`]); `None` when nothing of it is both in the volume and kept.
fn cut(prepared: &Prepared<'_>, clip: &Clip, ray: &Ray) -> Option<IndexRay> {
    IndexRay::new(&prepared.grid, ray)
        .and_then(|r| clip.cut(ray, &r))
        .map(|(r, _)| r)
}

/// [`trace`] with every ray cut to `clip` first, as a render cuts its primary rays: the
/// first hit of a camera's pixel ray is that pixel's depth in a render with the same clip
/// (caps are drawn faces, not hits of an iso-value, and are not reported).
pub fn trace_clipped(
    prepared: &Prepared<'_>,
    rays: &[Ray],
    clip: &Clip,
    control: &Control<'_>,
) -> Result<(Vec<f64>, RenderStats)> {
    trace_source(prepared, rays, clip, control)
}

/// [`trace_clipped`] of rays read in place ([`RayRows`]): the same distances, bit for bit.
pub fn trace_rows_clipped(
    prepared: &Prepared<'_>,
    rays: &CheckedRays<'_>,
    clip: &Clip,
    control: &Control<'_>,
) -> Result<(Vec<f64>, RenderStats)> {
    trace_source(prepared, rays, clip, control)
}

/// The fewest explicit rays that [`PinholeSpans`] culls: projecting the active boxes (on
/// one thread) costs about what culling saves on fewer rays. 2^14, the value of
/// [`MAX_BOXES`](crate::cull::MAX_BOXES) when this was set (session 7); the finer boxes of session 8 project in
/// about 4x the instructions on the lobster (still under 5% of a 512^2 frame), and a batch
/// this small gains less from them, so it is kept apart from `MAX_BOXES`.
pub const TRACE_CULL_MIN_RAYS: usize = 1 << 14;

/// Frame culling ([`crate::cull`]) for a batch of explicit rays that all leave one point
/// (every perspective camera's primary rays, or any batch given one origin row) or share one
/// direction (below). Rays of one point
/// are the primary rays of a pinhole camera at that point, whatever produced them, so the
/// same tiles and the same proof serve: a synthetic camera looks along the rays' mean
/// direction with a field of view just wider than the widest ray (every ray within 60
/// degrees of it, or no culling), its image about one pixel per ray; each ray's tile is
/// found from its direction, and the ray is cut to that tile's interval.
///
/// **Why it is exact.** A ray `x(t) = e + t d` (`|d| = 1`, `t >= 0`) from the camera's eye
/// is the camera's primary ray through the image position `(fx, fy)` of `e + d`, the
/// position every point of it projects to; [`crate::cull`]'s argument holds for a primary
/// ray through any position inside a tile's pixels (it covers sub-pixel samples), with
/// the ray parameter the world distance from the eye along the unit direction, which is
/// the traced `t`. That argument's margin (the padding of each active box, `BOX_PAD` of a
/// cell, next to rounding of relative `1e-15`) also absorbs that `(fx, fy)` is computed from
/// `e + d` rather than from the exact direction. Rays go forward of the camera (`d .
/// forward >= 0.5`), so boxes behind the eye are rightly dropped. A position outside the
/// image (rounding at its rim) is not culled.
///
/// **Rays of one direction** (an orthographic camera's primary rays, or any batch given
/// one direction row) are culled through a synthetic orthographic camera looking along
/// that direction, its image plane through row 0's origin, tall and wide enough to hold
/// every origin's projection. The orthographic camera's ray through the projection
/// `(fx, fy)` of an origin `o` is the line of the ray `o + t d`, with the camera's
/// parameter `t_c = (x - eye) . d = t + s`, `s = (o - eye) . d`, so the ray's interval is
/// its tile's `[t_near - s, t_far - s]`: [`crate::cull`]'s argument for that primary ray,
/// the parameter shifted by a constant. The rounding of `s` and of the projection (relative
/// `1e-16` of the distances involved) is again absorbed by the margin of the padded
/// boxes; the camera's intervals cover boxes on both sides of its image plane
/// (orthographic: no box is dropped), and a ray only searches `t >= 0` of its own.
struct PinholeSpans {
    camera: Camera,
    side: usize,
    spans: TileSpans,
}

impl PinholeSpans {
    /// `None` (no culling) for the sampling methods, fewer than [`TRACE_CULL_MIN_RAYS`]
    /// rays, rays neither of one origin nor of one direction, or rays of one origin not within
    /// 60 degrees of their mean.
    fn new<S: RaySource + ?Sized>(prepared: &Prepared<'_>, rays: &S) -> Option<PinholeSpans> {
        let boxes = prepared.cull_boxes.as_ref()?;
        let n = rays.count();
        if n < TRACE_CULL_MIN_RAYS {
            return None;
        }
        let camera = rays.view()?;
        // About one pixel per ray: a square view's rays meet tiles of its own size.
        let side = ((n as f64).sqrt() as usize).clamp(64, 4096);
        let spans = TileSpans::new(boxes, &prepared.grid, &camera, side, side);
        Some(PinholeSpans {
            camera,
            side,
            spans,
        })
    }

    /// The interval `ray` (one of the batch) is cut to.
    #[inline]
    fn span(&self, ray: &Ray) -> Span {
        let side = self.side as f64;
        let parallel = matches!(self.camera.projection, Projection::Orthographic { .. });
        // A pinhole ray's position is that of `eye + d`; a parallel ray's, its origin's
        // (the camera's `project` returns `depth = (p - eye) . forward`: the shift `s`).
        let p = if parallel {
            ray.origin
        } else {
            add(self.camera.eye, ray.dir)
        };
        match self.camera.project(p, self.side, self.side) {
            Some((fx, fy, s)) if fx >= 0.0 && fy >= 0.0 && fx < side && fy < side => {
                let span = self.spans.span(fx as usize, fy as usize);
                if parallel && !span.is_empty() {
                    Span {
                        t0: span.t0 - s,
                        t1: span.t1 - s,
                    }
                } else {
                    span
                }
            }
            _ => Span::ALL,
        }
    }
}

/// The view of a bundle of rays from one point, found before the pass over every ray
/// that decides whether [`PinholeSpans`] can cull them ([`Bundle::tangent`]).
#[derive(Clone, Copy, Debug)]
struct Bundle {
    /// At row 0's origin, looking along the mean of up to 4096 evenly spaced rows' unit
    /// directions (any direction inside the bundle will do: every ray is checked against
    /// it); `right` and `up` span the image plane. For a parallel bundle, looking along
    /// row 0's unit direction (the direction of every ray).
    basis: Camera,
    hint: [f64; 3],
    /// Row 0's direction as given, when the sampled rows all have it (and origins that
    /// differ): a parallel bundle, whose every row must then have it.
    parallel: Option<[f64; 3]>,
}

impl Bundle {
    /// `None` when a sampled row is not a ray or the sampled directions cancel out.
    fn sample(n: usize, row: impl Fn(usize) -> ([f64; 3], [f64; 3])) -> Option<Bundle> {
        let (eye, d0) = row(0);
        let mut sum = [0.0; 3];
        let (mut one_origin, mut one_direction) = (true, true);
        for i in (0..n).step_by(n.div_ceil(4096).max(1)) {
            let (o, d) = row(i);
            sum = add(sum, Ray::new(o, d)?.dir);
            one_origin &= o == eye;
            one_direction &= d == d0;
        }
        let parallel = (!one_origin && one_direction).then_some(d0);
        let forward = match parallel {
            // The traced rays' own unit direction, the same bits as `Ray::new`'s.
            Some(d) => Ray::new(eye, d)?.dir,
            None => normalize(sum)?,
        };
        // Up: the world axis least along the view (never parallel to it).
        let a = (0..3)
            .min_by(|&i, &j| forward[i].abs().total_cmp(&forward[j].abs()))
            .unwrap_or(2);
        let hint = std::array::from_fn(|k| if k == a { 1.0 } else { 0.0 });
        let basis = Camera::look_at(
            eye,
            add(eye, forward),
            hint,
            Projection::Perspective { fov_deg: 90.0 },
        )
        .ok()?;
        Some(Bundle {
            basis,
            hint,
            parallel,
        })
    }

    /// The tangent a square view must reach to hold the ray `o + t d`:
    /// `max(|d . right|, |d . up|) / (d . forward)`, invariant to `|d|` (so rows are read
    /// as given); `+inf` when the ray leaves another point or is more than 60 degrees off
    /// the view (`d . f >= |d| / 2`, squared: no square root).
    ///
    /// For a parallel bundle, the half-side a square view must reach to hold the ray's
    /// origin, `max(|(o - eye) . right|, |(o - eye) . up|)`, and `+inf` when the ray has
    /// another direction.
    #[inline]
    fn tangent(&self, o: [f64; 3], d: [f64; 3]) -> f64 {
        let b = &self.basis;
        if let Some(d0) = self.parallel {
            if d != d0 {
                return f64::INFINITY;
            }
            let r = [o[0] - b.eye[0], o[1] - b.eye[1], o[2] - b.eye[2]];
            return dot(r, b.right).abs().max(dot(r, b.up).abs());
        }
        let z = dot(d, b.forward);
        if o != b.eye || !(z > 0.0 && 4.0 * z * z >= dot(d, d)) {
            return f64::INFINITY;
        }
        dot(d, b.right).abs().max(dot(d, b.up).abs()) / z
    }

    /// The synthetic camera: a square view just wider than the widest ray.
    fn camera(&self, widest: f64) -> Option<Camera> {
        if !widest.is_finite() {
            return None;
        }
        if self.parallel.is_some() {
            // A square orthographic view `height` tall holds every origin's projection.
            let b = &self.basis;
            if widest <= 0.0 {
                return None; // every origin on one line along the rays: nothing to bin
            }
            let height = 2.0 * widest * (1.0 + 1e-6);
            return Camera::look_at(
                b.eye,
                add(b.eye, b.forward),
                self.hint,
                Projection::Orthographic { height },
            )
            .ok();
        }
        let tan_half = (widest * (1.0 + 1e-6)).max(1e-9);
        let fov_deg = 2.0 * tan_half.atan().to_degrees();
        let b = &self.basis;
        let target = add(b.eye, b.forward);
        Camera::look_at(
            b.eye,
            target,
            self.hint,
            Projection::Perspective { fov_deg },
        )
        .ok()
    }
}

/// The pinhole culling of `rays` unless `control` turns culling off.
fn pinhole<S: RaySource + ?Sized>(
    prepared: &Prepared<'_>,
    rays: &S,
    control: &Control<'_>,
) -> Option<PinholeSpans> {
    if control.no_culling {
        return None;
    }
    PinholeSpans::new(prepared, rays)
}

/// Ray `i` of `rays` in index space, cut to `clip` and to its culling interval: `Err(true)`
/// when culled, `Err(false)` when it misses the volume or the kept region.
#[inline]
fn prepare_ray<S: RaySource + ?Sized>(
    prepared: &Prepared<'_>,
    rays: &S,
    i: usize,
    clip: &Clip,
    spans: Option<&PinholeSpans>,
) -> std::result::Result<IndexRay, bool> {
    let r = rays.get(i).ok_or(false)?;
    let span = spans.map_or(Span::ALL, |s| s.span(&r));
    if span.is_empty() {
        return Err(true);
    }
    let iray = cut(prepared, clip, &r).ok_or(false)?;
    iray.narrowed(span.t0, span.t1).ok_or(true)
}

/// Whether `control` asks the work to stop.
fn cancelled(control: &Control<'_>) -> bool {
    control
        .cancel
        .map(|c| c.load(Ordering::Relaxed))
        .unwrap_or(false)
}

fn trace_source<S: RaySource + ?Sized>(
    prepared: &Prepared<'_>,
    rays: &S,
    clip: &Clip,
    control: &Control<'_>,
) -> Result<(Vec<f64>, RenderStats)> {
    const CHUNK: usize = 4096;
    // Each chunk writes its own part of the output; the chunks' statistics are merged in
    // ray order afterwards, so the sums do not depend on the scheduling.
    let spans = pinhole(prepared, rays, control);
    let mut out = vec![f64::INFINITY; rays.count()];
    let parts: Vec<RenderStats> = out
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(k, chunk)| {
            let mut stats = RenderStats::default();
            if cancelled(control) {
                return stats;
            }
            for (j, t) in chunk.iter_mut().enumerate() {
                match prepare_ray(prepared, rays, k * CHUNK + j, clip, spans.as_ref()) {
                    Err(false) => stats.add(&RayLog::new(), false, false, 0.0),
                    Err(true) => stats.add_culled(),
                    Ok(iray) => {
                        let mut log = RayLog::new();
                        let hit = prepared.first_hit(&iray, &mut log);
                        stats.add(&log, true, hit.is_some(), iray.cells_per_t);
                        *t = hit.unwrap_or(f64::INFINITY);
                    }
                }
            }
            stats
        })
        .collect();
    if cancelled(control) {
        return Err(Error::Interrupted);
    }
    let mut stats = RenderStats::default();
    for s in &parts {
        stats.merge(s);
    }
    Ok((out, stats))
}

/// Crossings of explicit rays: `(ray index, crossing)`, sorted by ray, then `t`.
pub type RayCrossings = Vec<(usize, Crossing)>;

/// Every crossing of explicit rays with the prepared iso-values, in parallel. Refused for
/// the sampling methods.
pub fn trace_crossings(
    prepared: &Prepared<'_>,
    rays: &[Ray],
    control: &Control<'_>,
) -> Result<(RayCrossings, RenderStats)> {
    trace_crossings_clipped(prepared, rays, &Clip::none(), control)
}

/// [`trace_crossings`] along each ray's part in `clip` (cut as [`trace_clipped`] cuts).
pub fn trace_crossings_clipped(
    prepared: &Prepared<'_>,
    rays: &[Ray],
    clip: &Clip,
    control: &Control<'_>,
) -> Result<(RayCrossings, RenderStats)> {
    crossings_source(prepared, rays, clip, control)
}

/// [`trace_crossings_clipped`] of rays read in place ([`RayRows`]).
pub fn trace_crossings_rows_clipped(
    prepared: &Prepared<'_>,
    rays: &CheckedRays<'_>,
    clip: &Clip,
    control: &Control<'_>,
) -> Result<(RayCrossings, RenderStats)> {
    crossings_source(prepared, rays, clip, control)
}

fn crossings_source<S: RaySource + ?Sized>(
    prepared: &Prepared<'_>,
    rays: &S,
    clip: &Clip,
    control: &Control<'_>,
) -> Result<(RayCrossings, RenderStats)> {
    const CHUNK: usize = 1024;
    let n = rays.count();
    let spans = pinhole(prepared, rays, control);
    let parts: Vec<Result<(RayCrossings, RenderStats)>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|k| {
            let mut stats = RenderStats::default();
            let mut out = Vec::new();
            if cancelled(control) {
                return Ok((out, stats));
            }
            let mut sink = AllCrossings::default();
            for i in k * CHUNK..((k + 1) * CHUNK).min(n) {
                let iray = match prepare_ray(prepared, rays, i, clip, spans.as_ref()) {
                    Ok(iray) => iray,
                    Err(false) => {
                        stats.add(&RayLog::new(), false, false, 0.0);
                        continue;
                    }
                    Err(true) => {
                        stats.add_culled();
                        continue;
                    }
                };
                let mut log = RayLog::new();
                sink.crossings.clear();
                prepared.crossings(&iray, &Segment::WHOLE, &mut sink, &mut log)?;
                stats.add(&log, true, !sink.crossings.is_empty(), iray.cells_per_t);
                out.extend(sink.crossings.iter().map(|c| (i, *c)));
            }
            Ok((out, stats))
        })
        .collect();
    if cancelled(control) {
        return Err(Error::Interrupted);
    }
    let mut out = Vec::new();
    let mut stats = RenderStats::default();
    for part in parts {
        let (c, s) = part?;
        out.extend(c);
        stats.merge(&s);
    }
    Ok((out, stats))
}

//! Integrators: what a primary ray's colour is, given the crossings query (pbrt's split of
//! integrator from the render loop). [`crate::render`] keeps the parallel tile loop and
//! asks [`Look::pixel`] for each pixel's colour, depth and work.
//!
//! - **Surface** (the default): the first hit, Blinn-Phong shaded. With the headlight and
//!   no shadows or occlusion this is the renderer's original image, bit for bit, and it
//!   runs through [`crate::Prepared::first_hit`], so every method (the sampling ones too)
//!   can draw it.
//! - **Composite** (several [`SurfaceStyle`]s, or one that is not opaque): every crossing
//!   of every surface front to back, each shaded with its colour and weighted by its
//!   opacity `a`, `C += (1 - A) a c`, `A += (1 - A) a`, stopping once `A >= 0.99`; the
//!   background shows through `1 - A`.
//! - **Shadows**: for a light other than the headlight, a shadow ray from each shaded point
//!   towards the light ([`Segment::leaving`]: it starts on the surface and does not report
//!   it), through the same query; every surface crossed before the light multiplies the
//!   light by `1 - a` (opaque surfaces block it).
//! - **Ambient occlusion**: `N` rays over the hemisphere on the viewer's side of the
//!   surface, up to `R` cells of index-space distance each; the unoccluded fraction scales
//!   the surface's diffuse colour. Directions are uniform in `cos(theta)`, stratified:
//!   `cos theta_k = (k + u) / N`, `phi_k = 2 pi frac(k / golden + v)` with `(u, v)` hashed
//!   from the pixel and sample, so an image is reproducible. Under uniform `cos theta`, a
//!   flat floor under a parallel ceiling at height `h < R` is occluded for
//!   `cos theta > h / R`: an unoccluded fraction of `h / R`.
//! - **Antialiasing**: `k x k` samples per pixel at the centres of a regular sub-grid,
//!   averaged before rounding; depth is the nearest sample's, work their sum.
//!
//! - **Clip** ([`crate::clip`]): every ray's interval, primary and secondary, is cut to
//!   the kept half-spaces before its traversal starts, so a clipped-away part is neither
//!   drawn nor casts a shadow nor occludes.
//! - **Caps**: where a primary ray enters the kept region through a clip plane at a point
//!   on the solid side of the surfaces (see [`Caps`]), the cut face is drawn there, opaque,
//!   coloured by the field's value through the caps' colormap and shaded with the plane's
//!   normal (its shadow and occlusion rays start off no surface).
//! - **Colour by a field** ([`crate::surface_color`]): each shaded point's base colour
//!   from a colormap over the field's value, its gradient magnitude or a second volume,
//!   instead of the surface's colour (opacity stays the surface's).
//!
//! Secondary rays need the crossings query, which the sampling methods do not answer:
//! [`Look::check`] refuses those combinations before a render starts.

use crate::camera::{Camera, cross, dot, normalize, sub};
use crate::clip::Clip;
use crate::colormap::Colormap;
use crate::crossing::{Crossing, Flow, Segment, Sink};
use crate::cull::Span;
use crate::error::{Error, Result};
use crate::ray::{IndexRay, Ray};
use crate::scene::Prepared;
use crate::shading::{Shading, quantize};
use crate::stats::{RayLog, RenderStats, StepHistogram};
use crate::surface_color::SurfaceColor;

/// Where the light is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// At the eye, shining along every view ray (no shadows possible).
    Headlight,
    /// Infinitely far away in this direction (towards the light; normalised on use).
    Directional([f64; 3]),
    /// At this world position.
    Point([f64; 3]),
}

/// One surface of a composite: its iso-value, colour (linear 0..1) and opacity (0..1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceStyle {
    pub iso: f64,
    pub color: [f64; 3],
    pub opacity: f64,
}

/// Ambient occlusion: `rays` hemisphere rays up to `radius` cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Occlusion {
    pub rays: u32,
    pub radius: f64,
}

/// Which side of the iso-values is solid, for caps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solid {
    /// At or above the iso-value (densities: CT, MRI intensities).
    Above,
    /// At or below it (distances, `r^2`).
    Below,
}

/// Caps on the clip planes: drawn where the field at the plane point is on the `solid`
/// side of any prepared iso-value (inside the outermost surface: `f >= min T` for
/// [`Solid::Above`], `f <= max T` for [`Solid::Below`]), coloured by `map` over `range`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caps {
    pub solid: Solid,
    pub map: Colormap,
    pub range: (f64, f64),
}

/// Opacity at which compositing stops.
pub const OPAQUE: f64 = 0.99;

/// Everything that turns crossings into colour: shading, surfaces, light, shadows,
/// occlusion and samples per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Look {
    pub shading: Shading,
    /// The surfaces, one per iso-value prepared; empty: every prepared iso-value opaque,
    /// in [`Shading::base`].
    pub surfaces: Vec<SurfaceStyle>,
    pub light: Light,
    /// Shadow rays towards the light (a light other than the headlight).
    pub shadows: bool,
    pub occlusion: Option<Occlusion>,
    /// `k`: `k x k` samples per pixel.
    pub spp: u32,
    /// The kept region (every ray, primary and secondary, is cut to it).
    pub clip: Clip,
    /// Caps on the clip planes.
    pub caps: Option<Caps>,
    /// Colour by a field instead of each surface's colour.
    pub color: Option<SurfaceColor>,
}

impl Look {
    /// The original renderer: one opaque surface, headlight, one sample per pixel.
    pub fn headlight(shading: Shading) -> Look {
        Look {
            shading,
            surfaces: Vec::new(),
            light: Light::Headlight,
            shadows: false,
            occlusion: None,
            spp: 1,
            clip: Clip::none(),
            caps: None,
            color: None,
        }
    }

    /// The front-ends' look: `styles` are `(iso, colour, opacity)` of `--surface` (empty
    /// for `--iso`; a missing colour is `shading.base`).
    pub fn styled(
        shading: Shading,
        styles: &[(f64, Option<[f64; 3]>, f64)],
        light: Light,
        shadows: bool,
        occlusion: Option<Occlusion>,
        spp: u32,
    ) -> Look {
        Look {
            surfaces: styles
                .iter()
                .map(|&(iso, color, opacity)| SurfaceStyle {
                    iso,
                    color: color.unwrap_or(shading.base),
                    opacity,
                })
                .collect(),
            light,
            shadows,
            occlusion,
            spp,
            ..Look::headlight(shading)
        }
    }

    /// Largest `k` of `k x k` samples.
    pub const MAX_SPP: u32 = 16;
    /// Most occlusion rays per sample.
    pub const MAX_AO_RAYS: u32 = 1024;

    /// Refuses what cannot be drawn with `prepared`, before any pixel is.
    pub fn check(&self, prepared: &Prepared<'_>) -> Result<()> {
        let bad = |m: String| Err(Error::Invalid(m));
        if self.spp == 0 || self.spp > Self::MAX_SPP {
            return bad(format!(
                "{} x {} samples per pixel: the side must be 1 to {}",
                self.spp,
                self.spp,
                Self::MAX_SPP
            ));
        }
        for s in &self.surfaces {
            if !(s.opacity > 0.0 && s.opacity <= 1.0) {
                return bad(format!(
                    "surface {}: opacity {} must be in (0, 1]",
                    s.iso, s.opacity
                ));
            }
            if s.color.iter().any(|c| !c.is_finite()) {
                return bad(format!("surface {}: colour is not finite", s.iso));
            }
        }
        if !self.surfaces.is_empty() {
            let mut want: Vec<f64> = self.surfaces.iter().map(|s| s.iso).collect();
            want.sort_by(f64::total_cmp);
            if want != prepared.isos.values() {
                return bad(format!(
                    "the surfaces' iso-values {want:?} are not the prepared ones {:?}",
                    prepared.isos.values()
                ));
            }
        }
        if let Some(o) = self.occlusion
            && (o.rays == 0
                || o.rays > Self::MAX_AO_RAYS
                || !(o.radius.is_finite() && o.radius > 0.0))
        {
            return bad(format!(
                "ambient occlusion with {} rays of radius {} cells: give 1 to {} rays and a radius > 0",
                o.rays,
                o.radius,
                Self::MAX_AO_RAYS
            ));
        }
        match self.light {
            Light::Headlight => {
                if self.shadows {
                    return bad(
                        "shadows need a light other than the headlight (a direction or a position)"
                            .into(),
                    );
                }
            }
            Light::Directional(d) => {
                if normalize(d).is_none() {
                    return bad(format!("light direction {d:?} has no length"));
                }
            }
            Light::Point(p) => {
                if p.iter().any(|v| !v.is_finite()) {
                    return bad(format!("light position {p:?} is not finite"));
                }
            }
        }
        if self.caps.is_some() && self.clip.is_empty() {
            return bad("caps are drawn on clip planes: give a clip plane or box".into());
        }
        if let Some(c) = &self.caps
            && !(c.range.0.is_finite() && c.range.1.is_finite() && c.range.0 <= c.range.1)
        {
            return bad(format!("caps colour range {:?} is not finite", c.range));
        }
        if self.needs_crossings() && !prepared.answers_crossings() {
            return bad(format!(
                "method {} answers first hits only; composites, shadows and ambient occlusion need an exact method",
                prepared.method
            ));
        }
        Ok(())
    }

    /// Whether the first hit alone does not decide the colour.
    fn composite(&self) -> bool {
        self.surfaces.len() > 1 || self.surfaces.iter().any(|s| s.opacity < 1.0)
    }

    /// The original renderer's look: one opaque surface in the shading's base colour,
    /// headlight, one sample. (A surface given its own colour is drawn by the general
    /// path, which reads the surface's style.)
    pub fn is_plain(&self) -> bool {
        self.light == Light::Headlight
            && self.spp == 1
            && !self.needs_crossings()
            && self.clip.is_empty()
            && self.color.is_none()
            && self.surfaces.iter().all(|s| s.color == self.shading.base)
    }

    fn needs_crossings(&self) -> bool {
        self.composite() || self.shadows || self.occlusion.is_some()
    }

    /// The style of iso index `i` of the prepared set.
    fn style(&self, prepared: &Prepared<'_>, i: usize) -> (f64, [f64; 3]) {
        let iso = prepared.isos.values()[i];
        match self.surfaces.iter().find(|s| s.iso == iso) {
            Some(s) => (s.opacity, s.color),
            None => (1.0, self.shading.base),
        }
    }

    /// Colour, depth and work of pixel `(px, py)` of a `width x height` image; its primary
    /// rays are searched within `span` (its tile's culling interval, [`crate::cull`]).
    #[allow(clippy::too_many_arguments)]
    pub fn pixel(
        &self,
        prepared: &Prepared<'_>,
        camera: &Camera,
        (px, py): (usize, usize),
        (width, height): (usize, usize),
        span: Span,
        stats: &mut RenderStats,
        mut steps: Option<&mut StepHistogram>,
    ) -> ([u8; 4], f32, u32) {
        let k = self.spp.max(1);
        if k == 1 {
            let ray = camera.ray(px, py, width, height);
            let s = self.sample(prepared, &ray, (px, py, 0), span, stats, steps);
            return (s.rgba.map(quantize), s.depth, s.work);
        }
        let mut sum = [0.0; 4];
        let mut depth = f32::INFINITY;
        let mut work = 0u32;
        for j in 0..k {
            for i in 0..k {
                let (fx, fy) = (
                    px as f64 + (i as f64 + 0.5) / k as f64,
                    py as f64 + (j as f64 + 0.5) / k as f64,
                );
                let ray = camera.ray_at(fx, fy, width, height);
                let at = (px, py, j * k + i);
                let s = self.sample(prepared, &ray, at, span, stats, steps.as_deref_mut());
                for c in 0..4 {
                    sum[c] += s.rgba[c];
                }
                depth = depth.min(s.depth);
                work = work.saturating_add(s.work);
            }
        }
        let n = (k * k) as f64;
        let rgba = if k == 1 { sum } else { sum.map(|c| c / n) };
        (rgba.map(quantize), depth, work)
    }

    /// One camera ray, searched within `span` (its tile's culling interval, after the
    /// clip cut and the caps test); `at` (pixel and sample index) seeds the occlusion rays.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &self,
        prepared: &Prepared<'_>,
        ray: &Ray,
        at: (usize, usize, u32),
        span: Span,
        stats: &mut RenderStats,
        steps: Option<&mut StepHistogram>,
    ) -> Sample {
        let bg = self.shading.background.map(|c| c as f64 / 255.0);
        let background = Sample {
            rgba: bg,
            depth: f32::INFINITY,
            work: 0,
        };
        let seed = || hash3(at.0 as u64, at.1 as u64, at.2 as u64);
        if span.is_empty() && self.caps.is_none() {
            // An empty tile: no crossing on this ray (see `cull.rs`), and no cap to draw.
            stats.add_culled();
            return background;
        }
        let Some((iray, entry)) =
            IndexRay::new(&prepared.grid, ray).and_then(|r| self.clip.cut(ray, &r))
        else {
            stats.add(&RayLog::new(), false, false, 0.0);
            return background;
        };
        if let Some(plane) = entry
            && let Some(caps) = &self.caps
            && let Some(rgb) = self.cap(prepared, ray, &iray, plane, caps, seed, stats)
        {
            return Sample {
                rgba: [rgb.0[0], rgb.0[1], rgb.0[2], 1.0],
                depth: iray.t_min as f32,
                work: rgb.1,
            };
        }
        // The primary ray only: its shadow and occlusion rays are not culled.
        let Some(iray) = iray.narrowed(span.t0, span.t1) else {
            stats.add_culled();
            return background;
        };
        let mut log = match steps {
            Some(h) => RayLog::with_histogram(h, iray.cells_per_t),
            None => RayLog::new(),
        };
        let mut secondary = 0u32;
        let out = if !self.needs_crossings() {
            let hit = prepared.first_hit(&iray, &mut log);
            stats.add(&log, true, hit.is_some(), iray.cells_per_t);
            match hit {
                None => background,
                Some(t) => {
                    let c = Crossing {
                        t,
                        iso: 0,
                        rising: true,
                    };
                    let (_, base) = self.style(prepared, 0);
                    let rgb = if self.occlusion.is_some() {
                        self.shade(prepared, ray, &iray, &c, base, seed(), &mut secondary)
                    } else {
                        self.shade(prepared, ray, &iray, &c, base, 0, &mut secondary)
                    };
                    Sample {
                        rgba: [rgb[0], rgb[1], rgb[2], 1.0],
                        depth: t as f32,
                        work: 0,
                    }
                }
            }
        } else {
            let mut comp = Compositor {
                look: self,
                prepared,
                ray,
                iray: &iray,
                seed: if self.occlusion.is_some() { seed() } else { 0 },
                color: [0.0; 3],
                alpha: 0.0,
                first: None,
                secondary: 0,
            };
            // `check` made sure the method answers the query.
            let answered = prepared.crossings(&iray, &Segment::WHOLE, &mut comp, &mut log);
            stats.add(&log, true, comp.first.is_some(), iray.cells_per_t);
            secondary = comp.secondary;
            match (answered, comp.first) {
                (Ok(()), Some(t)) => Sample {
                    rgba: composite_finish(comp.color, comp.alpha, bg),
                    depth: t as f32,
                    work: 0,
                },
                _ => background,
            }
        };
        Sample {
            work: log.samples.saturating_add(secondary),
            ..out
        }
    }

    /// The colour of crossing `c` of `ray`, lit, shadowed and occluded as asked; the
    /// secondary rays' samples are added to `work`.
    #[allow(clippy::too_many_arguments)]
    fn shade(
        &self,
        prepared: &Prepared<'_>,
        ray: &Ray,
        iray: &IndexRay,
        c: &Crossing,
        base: [f64; 3],
        seed: u64,
        work: &mut u32,
    ) -> [f64; 3] {
        let p = iray.at(c.t);
        let grad = prepared.gradient(p);
        let base = match &self.color {
            Some(sc) => sc.at(p, prepared.isos.values()[c.iso], grad),
            None => base,
        };
        self.light_point(prepared, ray, c.t, grad, base, Some(c.iso), seed, work)
    }

    /// The colour at `ray.at(t)` with world normal `grad` and colour `base`: headlight, or
    /// lit, shadowed and occluded as asked; `from` is the iso index of the surface the
    /// point lies on (`None` for a cap), so that its secondary rays do not report it.
    #[allow(clippy::too_many_arguments)]
    fn light_point(
        &self,
        prepared: &Prepared<'_>,
        ray: &Ray,
        t: f64,
        grad: [f64; 3],
        base: [f64; 3],
        from: Option<usize>,
        seed: u64,
        work: &mut u32,
    ) -> [f64; 3] {
        if self.light == Light::Headlight && self.occlusion.is_none() {
            return self.shading.shade_linear(grad, ray.dir, base);
        }
        let x = ray.at(t);
        let v = [-ray.dir[0], -ray.dir[1], -ray.dir[2]];
        let (l, light_t) = match self.light {
            Light::Headlight => (v, f64::INFINITY),
            Light::Directional(d) => (normalize(d).unwrap_or(v), f64::INFINITY),
            Light::Point(p) => {
                let to = sub(p, x);
                let dist = dot(to, to).sqrt();
                (normalize(to).unwrap_or(v), dist)
            }
        };
        let lit = if self.shadows {
            self.transmittance(prepared, x, l, from, light_t, work)
        } else {
            1.0
        };
        let open = match self.occlusion {
            Some(o) => {
                let n = match normalize(grad) {
                    Some(g) if dot(g, v) < 0.0 => [-g[0], -g[1], -g[2]],
                    Some(g) => g,
                    None => v,
                };
                self.unoccluded(prepared, x, n, from, o, seed, work)
            }
            None => 1.0,
        };
        self.shading.shade_lit(grad, ray.dir, base, l, lit, open)
    }

    /// Light reaching `x` (on the surface of iso index `iso`) from direction `l`, up to
    /// `t1`: the product of `1 - opacity` over the surfaces crossed.
    fn transmittance(
        &self,
        prepared: &Prepared<'_>,
        x: [f64; 3],
        l: [f64; 3],
        from: Option<usize>,
        t1: f64,
        work: &mut u32,
    ) -> f64 {
        let Some(r) = self.secondary_ray(prepared, x, l) else {
            return 1.0;
        };
        let mut sink = Transmittance {
            look: self,
            prepared,
            through: 1.0,
        };
        let mut log = RayLog::new();
        // `check` made sure the method answers the query.
        let _ = prepared.crossings(&r, &leaving(from, t1), &mut sink, &mut log);
        *work = work.saturating_add(log.samples);
        sink.through
    }

    /// The unoccluded fraction of `o.rays` hemisphere rays around `n` from `x`.
    #[allow(clippy::too_many_arguments)]
    fn unoccluded(
        &self,
        prepared: &Prepared<'_>,
        x: [f64; 3],
        n: [f64; 3],
        from: Option<usize>,
        o: Occlusion,
        seed: u64,
        work: &mut u32,
    ) -> f64 {
        let (b1, b2) = basis(n);
        let u = unit(seed);
        let w = unit(seed ^ 0x5851_f42d_4c95_7f2d);
        let mut open = 0u32;
        for k in 0..o.rays {
            let cos = (k as f64 + u) / o.rays as f64;
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            let phi = std::f64::consts::TAU * (k as f64 * GOLDEN + w).fract();
            let d: [f64; 3] =
                std::array::from_fn(|a| cos * n[a] + sin * (phi.cos() * b1[a] + phi.sin() * b2[a]));
            let Some(r) = self.secondary_ray(prepared, x, d) else {
                open += 1;
                continue;
            };
            let mut any = crate::crossing::AnyHit::default();
            let mut log = RayLog::new();
            let seg = leaving(from, o.radius / r.cells_per_t);
            let _ = prepared.crossings(&r, &seg, &mut any, &mut log);
            *work = work.saturating_add(log.samples);
            if !any.hit {
                open += 1;
            }
        }
        open as f64 / o.rays as f64
    }

    /// A secondary ray from `x` along `d`, in index space and cut to the kept region.
    fn secondary_ray(&self, prepared: &Prepared<'_>, x: [f64; 3], d: [f64; 3]) -> Option<IndexRay> {
        let ray = Ray::new(x, d)?;
        let r = IndexRay::new(&prepared.grid, &ray)?;
        self.clip.cut(&ray, &r).map(|(r, _)| r)
    }

    /// The cap where `iray` (cut by clip plane `plane`) starts, if the field there is on
    /// the solid side: its colour and the samples its secondary rays took.
    #[allow(clippy::too_many_arguments)]
    fn cap(
        &self,
        prepared: &Prepared<'_>,
        ray: &Ray,
        iray: &IndexRay,
        plane: usize,
        caps: &Caps,
        seed: impl Fn() -> u64,
        stats: &mut RenderStats,
    ) -> Option<([f64; 3], u32)> {
        let p = iray.at(iray.t_min);
        let value = prepared.value(p);
        let isos = prepared.isos.values();
        let inside = match caps.solid {
            Solid::Above => value >= isos[0],
            Solid::Below => value <= isos[isos.len() - 1],
        };
        if !inside {
            return None;
        }
        // The cap is a hit of the ray, found with one field sample.
        let mut log = RayLog::new();
        log.samples = 1;
        stats.add(&log, true, true, iray.cells_per_t);
        let normal = self.clip.planes()[plane].normal;
        let base = caps.map.of(value, caps.range);
        let mut work = 1u32;
        let seed = if self.occlusion.is_some() { seed() } else { 0 };
        let rgb = self.light_point(
            prepared, ray, iray.t_min, normal, base, None, seed, &mut work,
        );
        Some((rgb, work))
    }
}

/// The segment of a secondary ray from a surface (`Some(iso index)`) or from a point on
/// none (a cap): `[0, t1]`.
fn leaving(from: Option<usize>, t1: f64) -> Segment {
    match from {
        Some(iso) => Segment::leaving(iso, t1),
        None => Segment::new(0.0, t1),
    }
}

/// `1 / golden ratio`: the additive recurrence that spreads azimuths evenly.
const GOLDEN: f64 = 0.618_033_988_749_894_9;

struct Sample {
    rgba: [f64; 4],
    depth: f32,
    work: u32,
}

/// Front-to-back compositing of every crossing.
struct Compositor<'a> {
    look: &'a Look,
    prepared: &'a Prepared<'a>,
    ray: &'a Ray,
    iray: &'a IndexRay,
    seed: u64,
    color: [f64; 3],
    alpha: f64,
    first: Option<f64>,
    secondary: u32,
}

impl Sink for Compositor<'_> {
    fn crossing(&mut self, c: Crossing) -> Flow {
        let (a, base) = self.look.style(self.prepared, c.iso);
        let rgb = self.look.shade(
            self.prepared,
            self.ray,
            self.iray,
            &c,
            base,
            self.seed ^ (c.t.to_bits()),
            &mut self.secondary,
        );
        self.first.get_or_insert(c.t);
        composite_over(&mut self.color, &mut self.alpha, a, rgb)
    }
}

/// One front-to-back step of a composite: a crossing of opacity `a` and colour `rgb`
/// under the `color` and `alpha` gathered so far, `C += (1 - A) a c`, `A += (1 - A) a`;
/// `Stop` once `A >= OPAQUE`. The one place this arithmetic is written, so that a
/// composite assembled elsewhere from the same crossings in the same order
/// (`lipvol.dask`, [`crate::window`]) is this integrator's bit for bit.
#[inline]
pub fn composite_over(color: &mut [f64; 3], alpha: &mut f64, a: f64, rgb: [f64; 3]) -> Flow {
    let w = (1.0 - *alpha) * a;
    for k in 0..3 {
        color[k] += w * rgb[k];
    }
    *alpha += w;
    if *alpha >= OPAQUE {
        Flow::Stop
    } else {
        Flow::Continue
    }
}

/// A composite's pixel (linear RGBA): `color` and `alpha` over the background `bg`
/// (0..1), which shows through `1 - alpha`.
#[inline]
pub fn composite_finish(color: [f64; 3], alpha: f64, bg: [f64; 4]) -> [f64; 4] {
    let rgb: [f64; 3] = std::array::from_fn(|k| color[k] + (1.0 - alpha) * bg[k]);
    [rgb[0], rgb[1], rgb[2], alpha + (1.0 - alpha) * bg[3]]
}

/// The light let through by the surfaces a shadow ray crosses.
struct Transmittance<'a> {
    look: &'a Look,
    prepared: &'a Prepared<'a>,
    through: f64,
}

impl Sink for Transmittance<'_> {
    fn crossing(&mut self, c: Crossing) -> Flow {
        let (a, _) = self.look.style(self.prepared, c.iso);
        self.through *= 1.0 - a;
        if self.through <= 1.0 - OPAQUE {
            self.through = 0.0;
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// Two unit vectors completing unit `n` to an orthonormal basis.
fn basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let b1 = normalize(cross(n, helper)).unwrap_or([0.0, 0.0, 1.0]);
    (b1, cross(n, b1))
}

/// SplitMix64 of three integers: a reproducible per-pixel, per-sample seed.
fn hash3(a: u64, b: u64, c: u64) -> u64 {
    let mut z = a
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(b.wrapping_mul(0xbf58_476d_1ce4_e5b9))
        .wrapping_add(c.wrapping_mul(0x94d0_49bb_1331_11eb));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` from a seed.
fn unit(seed: u64) -> f64 {
    (hash3(seed, 0x2545_f491_4f6c_dd1d, 1) >> 11) as f64 / (1u64 << 53) as f64
}

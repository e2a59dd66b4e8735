//! One frame: render a request on the rayon pool and encode it, JPEG for the live view
//! (small and quick: a 1024^2 frame in a few ms) or PNG for screenshots (lossless).
//!
//! A frame message is binary: a 4-byte little-endian length `n`, `n` bytes of JSON
//! ([`FrameHeader`]: the request's `seq`, times, statistics), then the JPEG.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use lipvol::budget::image_part;
use lipvol::render::{self, Control};
use lipvol::stats::StatsSummary;
use lipvol::{Frame, Scene};
use serde::Serialize;

use crate::FrameBudget;
use crate::look::{ColorBy, FieldRanges};
use crate::request::FrameRequest;

/// What the page shows beside a frame.
#[derive(Clone, Debug, Serialize)]
pub struct FrameHeader {
    pub seq: u64,
    pub width: usize,
    pub height: usize,
    /// Rendering only (rays and shading).
    pub render_ms: f64,
    /// Per-threshold preparation of the method (`levoy`, `distance`; about 0 otherwise).
    pub prepare_ms: f64,
    pub encode_ms: f64,
    pub method: &'static str,
    pub iso: f64,
    pub stats: StatsSummary,
    /// Samples per pixel at the ends of the colour scale, when the work image is shown.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work_range: Option<[u32; 2]>,
    /// Surfaces drawn (the slider's and the added ones) and clip planes applied (a box is
    /// six): what the server made of the request's options.
    pub surfaces: usize,
    pub clip_planes: usize,
    /// The colormap and the range it spans, when surfaces or caps are colour-mapped (the
    /// range the page did not give is the field's own).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub color_scale: Option<ColorScale>,
}

/// A colormap over a range, as the page's legend shows it.
#[derive(Clone, Debug, Serialize)]
pub struct ColorScale {
    pub colormap: &'static str,
    pub range: [f64; 2],
}

/// A rendered request: RGBA pixels (the work image when asked for) and its header.
pub struct Rendered {
    pub rgba: Vec<u8>,
    pub header: FrameHeader,
}

/// Renders `req`; `Err(Interrupted)` when `cancel` turned true first. `ranges` are the
/// scene's volume's own ranges (see [`FieldRanges`]).
pub fn render_request(
    scene: &Scene,
    ranges: &FieldRanges,
    budget: Option<FrameBudget>,
    req: &FrameRequest,
    cancel: &AtomicBool,
) -> lipvol::Result<Rendered> {
    let start = Instant::now();
    let o = &req.options;
    let (look, isos, scale) = o
        .look(req.iso, scene.volume(), ranges)
        .map_err(lipvol::Error::Invalid)?;
    let prepared = scene.prepare_set(o.method, &isos, &o.method_options())?;
    let prepare_ms = 1e3 * start.elapsed().as_secs_f64();
    let camera = req.camera.camera(scene.grid())?;
    let [w, h] = req.size;
    // Checked once the threshold's structures exist, before the image buffers do.
    if let Some(b) = budget {
        b.budget
            .check_prepared(scene, &[image_part((w, h))], &prepared)
            .map_err(|o| {
                lipvol::Error::Invalid(format!("a {w} x {h} frame {}", o.describe(b.option)))
            })?;
    }
    // Composites, shadows and occlusion need an exact method (the crossings query).
    look.check(&prepared)?;
    let frame: Frame = render::render_look(
        &prepared,
        &camera,
        w,
        h,
        &look,
        &Control {
            cancel: Some(cancel),
            ..Control::default()
        },
    )?;
    let (rgba, work_range) = if o.work_image {
        let c = lipvol_plot::work_colours(&frame.work);
        (c.rgba, Some([c.min, c.max]))
    } else {
        let mut rgba = frame.rgba;
        if let Some(s) = scale.filter(|_| o.colorbar) {
            let what = match o.color_by {
                Some(ColorBy::Gradient) => "gradient",
                _ => "value",
            };
            lipvol_plot::draw_colorbar(Path::new("frame"), &mut rgba, (w, h), s.map, s.range, what)
                .map_err(|e| lipvol::Error::Invalid(e.to_string()))?;
        }
        (rgba, None)
    };
    Ok(Rendered {
        rgba,
        header: FrameHeader {
            seq: req.seq,
            width: w,
            height: h,
            render_ms: 1e3 * frame.render_seconds,
            prepare_ms: prepare_ms + 1e3 * frame.view_build_seconds,
            encode_ms: 0.0,
            method: o.method.name(),
            iso: req.iso,
            stats: frame.stats.summary(),
            work_range,
            surfaces: isos.len(),
            clip_planes: look.clip.planes().len(),
            color_scale: scale.map(|s| ColorScale {
                colormap: s.map.name(),
                range: [s.range.0, s.range.1],
            }),
        },
    })
}

/// The frame message: header length, header JSON, JPEG at `quality`.
pub fn jpeg_message(mut r: Rendered, quality: u8) -> Result<Vec<u8>, String> {
    let start = Instant::now();
    let (w, h) = (r.header.width, r.header.height);
    let jpeg = lipvol_io::encode_jpeg_rgba(w, h, &r.rgba, quality)?;
    r.header.encode_ms = 1e3 * start.elapsed().as_secs_f64();
    let head = serde_json::to_vec(&r.header).map_err(|e| e.to_string())?;
    let mut msg = Vec::with_capacity(4 + head.len() + jpeg.len());
    msg.extend_from_slice(&(head.len() as u32).to_le_bytes());
    msg.extend_from_slice(&head);
    msg.extend_from_slice(&jpeg);
    Ok(msg)
}

/// The full-quality image as PNG bytes.
pub fn png_bytes(r: &Rendered) -> Result<Vec<u8>, String> {
    lipvol_io::encode_png_rgba(r.header.width, r.header.height, &r.rgba)
}

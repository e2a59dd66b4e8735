//! Figures for lipvol, drawn with [`plotters`] into an RGB buffer and written as PNG or
//! JPEG, as the file's extension says, by [`lipvol_io::write_image_rgba`] (atomically). Text uses the embedded DejaVu Sans
//! (`assets/`), so no system font or library is needed.
//!
//! - [`work_image`] (the paper's Fig. 8): the *work* of a render, the number of field
//!   samples each pixel's ray took, as a colour-mapped image (viridis) with a colour bar.
//!   Each data pixel is one image pixel (small images are upscaled by an integer factor);
//!   row 0 is at the top. When the range is wide (`max + 1 >= 64 (min + 1)`) the colours
//!   follow `log1p(samples)`, and the legend says so; otherwise they are linear.
//! - [`step_histogram`] (the paper's Fig. 7): how many steps of each length the methods
//!   took, one line per method, over the logarithmic bins of
//!   [`StepHistogram`]; x is the step length in cells (log scale), y the count of steps
//!   (log scale, or linear with [`YScale::Linear`]). Each bin is drawn at its geometric
//!   centre; on a log y axis, empty bins break the line. The first bin also holds all
//!   shorter steps (zero-length ones included), the last all longer ones.
//! - [`step_histogram_csv`]: the same numbers as a table, one row per bin.
//! - [`draw_colorbar`]: a colormap's bar and range drawn over a rendered image's edge.
//!
//! Empty input (a 0 x 0 image, all-zero work, histograms with no steps) gives a figure
//! with a note instead of an error; input that contradicts itself (work of the wrong
//! length, a histogram with the wrong number of bins) is a [`PlotError::Data`].

mod colorbar;
pub use colorbar::draw_colorbar;

use std::fmt::Display;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use lipvol::stats::StepHistogram;
use lipvol_io::IoError;
use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// DejaVu Sans (Bitstream Vera licence; see `assets/README.md`).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name the embedded font is registered under (plotters' default family).
const FAMILY: &str = "sans-serif";

/// Why a figure could not be made. Every message starts with the output file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input data contradicts itself (e.g. `work.len() != width * height`).
    #[error("{}: {problem}", path.display())]
    Data { path: PathBuf, problem: String },
    /// plotters failed to draw (or the embedded font failed to load).
    #[error("{}: drawing failed: {problem}", path.display())]
    Draw { path: PathBuf, problem: String },
    /// Writing the file failed; the [`IoError`] names the file.
    #[error(transparent)]
    Write(#[from] IoError),
}

impl PlotError {
    /// The output file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            PlotError::Data { path, .. } | PlotError::Draw { path, .. } => path,
            PlotError::Write(e) => e.path(),
        }
    }
}

/// The y axis of [`step_histogram_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum YScale {
    /// Logarithmic counts (the default): empty bins are not drawn.
    #[default]
    Log,
    /// Linear counts from 0.
    Linear,
}

/// Registers the embedded font with plotters once per process.
fn ensure_font(path: &Path) -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(draw_err(path, "the embedded font could not be loaded"))
    }
}

fn draw_err(path: &Path, e: impl Display) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        problem: e.to_string(),
    }
}

fn data_err(path: &Path, problem: String) -> PlotError {
    PlotError::Data {
        path: path.to_path_buf(),
        problem,
    }
}

/// Draws into a white `w` x `h` RGB canvas with `paint`, then writes it (PNG or JPEG, by
/// the extension).
fn render_png(
    path: &Path,
    (w, h): (u32, u32),
    paint: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    // An extension that names no picture format is refused before anything is drawn.
    lipvol_io::ImageFormat::from_path(path).map_err(|problem| IoError::Format {
        path: path.to_path_buf(),
        problem,
    })?;
    ensure_font(path)?;
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        paint(&root)?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    let rgba: Vec<u8> = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    lipvol_io::write_image_rgba(path, w as usize, h as usize, &rgba)?;
    Ok(())
}

fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

// ---------------------------------------------------------------------------------------
// Fig. 8: work image
// ---------------------------------------------------------------------------------------

/// How values map to colours in [`work_image`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct ColourScale {
    log: bool,
    lo: f64,
    hi: f64,
}

impl ColourScale {
    fn new(min: u32, max: u32) -> Self {
        let log = (max as f64 + 1.0) >= 64.0 * (min as f64 + 1.0);
        let mut s = ColourScale {
            log,
            lo: 0.0,
            hi: 0.0,
        };
        s.lo = s.t(min as f64);
        s.hi = s.t(max as f64);
        s
    }
    /// Value in the scale's space (`log1p` or identity).
    fn t(&self, v: f64) -> f64 {
        if self.log { v.ln_1p() } else { v }
    }
    /// Position in `[0, 1]` of value `v`.
    fn frac(&self, v: f64) -> f64 {
        if self.hi > self.lo {
            ((self.t(v) - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
    fn colour(&self, v: f64) -> RGBColor {
        ViridisRGB.get_color(self.frac(v) as f32)
    }
}

/// Tick values for the colour bar: min and max always, plus round values between (powers
/// of ten on a log scale, a 1-2-5 step on a linear one).
fn bar_ticks(min: u32, max: u32, log: bool) -> Vec<u32> {
    let mut ticks = vec![min];
    if max > min {
        let (lo, hi) = (min as u64, max as u64);
        if log {
            let mut p = 1u64;
            while p < hi {
                if p > lo {
                    ticks.push(p as u32);
                }
                p *= 10;
            }
        } else {
            let raw = (hi - lo) as f64 / 5.0;
            let mag = 10f64.powf(raw.log10().floor());
            let step = [1.0, 2.0, 5.0, 10.0]
                .iter()
                .map(|m| m * mag)
                .find(|s| *s >= raw)
                .unwrap_or(10.0 * mag)
                .max(1.0) as u64;
            let mut v = (lo / step + 1) * step;
            while v < hi {
                ticks.push(v as u32);
                v += step;
            }
        }
        ticks.push(max);
    }
    ticks
}

// Layout of the work image, in output pixels.
const MARGIN: usize = 12;
const TITLE_H: usize = 40;
const TITLE_SIZE: u32 = 20;
const TEXT_SIZE: u32 = 14;
const BAR_GAP: usize = 18;
const BAR_W: usize = 22;
/// Tick mark plus the gap before its label.
const TICK_W: usize = 8;
const LEGEND_W: usize = 30;
const NOTE_H: usize = 24;
/// Smallest height of the colour bar (and width of the frame of an empty image).
const MIN_DATA: usize = 260;
/// Longest side of a work image accepted.
const MAX_SIDE: usize = 1 << 15;

/// The work image's pixels alone, without title or colour bar (for live views): RGBA per
/// entry of `work`, on [`work_image`]'s viridis scale, with that scale's ends.
pub struct WorkColours {
    pub rgba: Vec<u8>,
    pub min: u32,
    pub max: u32,
    /// Whether the scale is `log1p` (see [`work_image`]).
    pub log: bool,
}

pub fn work_colours(work: &[u32]) -> WorkColours {
    let min = work.iter().copied().min().unwrap_or(0);
    let max = work.iter().copied().max().unwrap_or(0);
    let scale = ColourScale::new(min, max);
    let mut rgba = Vec::with_capacity(4 * work.len());
    for &w in work {
        let c = scale.colour(w as f64);
        rgba.extend_from_slice(&[c.0, c.1, c.2, 255]);
    }
    WorkColours {
        rgba,
        min,
        max,
        log: scale.log,
    }
}

/// Where [`work_image`] puts things in its PNG (all in pixels of the PNG).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkLayout {
    /// Integer upscale: each data pixel is a `scale` x `scale` block.
    pub scale: usize,
    /// Top-left corner of data pixel `(0, 0)`.
    pub data_origin: (usize, usize),
    /// `(width * scale, height * scale)`.
    pub data_size: (usize, usize),
    /// Size of the whole PNG.
    pub size: (usize, usize),
}

/// Width of `text` at `size` in the embedded font (an estimate if it cannot be loaded).
fn text_width(text: &str, size: u32) -> usize {
    let estimate = text.chars().count() * size as usize * 2 / 3;
    if ensure_font(Path::new("")).is_err() {
        return estimate;
    }
    font(size)
        .font
        .box_size(text)
        .map_or(estimate, |(w, _)| w as usize)
}

/// Width of the widest colour-bar label (the maximum has the most digits).
fn tick_label_width(work: &[u32]) -> usize {
    text_width(&work.iter().max().unwrap_or(&0).to_string(), TEXT_SIZE)
}

/// The line under a work image.
fn work_note(width: usize, height: usize, scale: usize, work: &[u32]) -> String {
    if width == 0 || height == 0 {
        return format!("empty image ({width} x {height} pixels): no data");
    }
    let mut note = format!("{width} x {height} pixels");
    if scale > 1 {
        note += &format!(", each shown as {scale} x {scale}");
    }
    match work.first() {
        Some(&v) if work.iter().all(|&w| w == v) => note += &format!(", all with {v} samples"),
        _ => {}
    }
    note
}

/// The layout [`work_image`] uses for this `width` x `height` `work` and `title`: data
/// pixel `(x, y)` covers the `scale` x `scale` PNG pixels from
/// `data_origin + (x, y) * scale`.
pub fn work_image_layout(width: usize, height: usize, work: &[u32], title: &str) -> WorkLayout {
    let (width, height) = (width.min(MAX_SIDE), height.min(MAX_SIDE));
    let empty = width == 0 || height == 0;
    let up = (320 / width.max(height).max(1)).clamp(1, 16);
    let (dw, dh) = (width * up, height * up);
    let frame_w = if empty { MIN_DATA } else { dw };
    let label_w = tick_label_width(work);
    let w = MARGIN + frame_w + BAR_GAP + BAR_W + TICK_W + label_w + LEGEND_W + MARGIN;
    let note_w = text_width(&work_note(width, height, up, work), TEXT_SIZE) + 2 * MARGIN;
    let title_w = text_width(title, TITLE_SIZE) + 2 * MARGIN;
    WorkLayout {
        scale: up,
        data_origin: (MARGIN, TITLE_H),
        data_size: (dw, dh),
        size: (
            w.max(note_w).max(title_w),
            TITLE_H + dh.max(MIN_DATA) + NOTE_H + MARGIN,
        ),
    }
}

/// Writes the paper's Fig. 8: `work[y * width + x]` (field samples of pixel `(x, y)`, row
/// 0 on top) as a viridis image with a colour bar (min, max and round ticks), the legend
/// "field samples per pixel" (with the scale) and `title`, as a PNG at `path`.
///
/// The PNG is larger than `width` x `height` to fit the title and bar
/// ([`work_image_layout`] says where everything is); the data keeps a pixel-for-pixel
/// mapping (images under 320 pixels on their long side are upscaled by an integer factor,
/// up to 16). The scale is `log1p` when `max + 1 >= 64 (min + 1)`, else linear.
pub fn work_image(
    path: &Path,
    width: usize,
    height: usize,
    work: &[u32],
    title: &str,
) -> Result<(), PlotError> {
    if width.checked_mul(height) != Some(work.len()) {
        return Err(data_err(
            path,
            format!(
                "work image of {width} x {height} pixels needs {} values, got {}",
                width.saturating_mul(height),
                work.len()
            ),
        ));
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(data_err(
            path,
            format!("work image of {width} x {height} pixels is too large to plot"),
        ));
    }
    let empty = work.is_empty();
    let min = work.iter().copied().min().unwrap_or(0);
    let max = work.iter().copied().max().unwrap_or(0);
    let scale = ColourScale::new(min, max);
    let layout = work_image_layout(width, height, work, title);
    let up = layout.scale;
    let (dw, dh) = layout.data_size;
    let (cw, ch) = layout.size;
    let (x0, y0) = (layout.data_origin.0 as i32, layout.data_origin.1 as i32);
    let frame_w = if empty { MIN_DATA } else { dw };
    let bar_h = dh.max(MIN_DATA);

    render_png(path, (cw as u32, ch as u32), |root| {
        let e = |err| draw_err(path, err);
        root.fill(&WHITE).map_err(e)?;
        let centre = Pos::new(HPos::Center, VPos::Center);
        let left = Pos::new(HPos::Left, VPos::Center);
        root.draw(&Text::new(
            title.to_string(),
            (cw as i32 / 2, TITLE_H as i32 / 2),
            font(TITLE_SIZE).pos(centre),
        ))
        .map_err(e)?;

        // The data, one colour per data pixel, blitted as a bitmap.
        if empty {
            let (x1, y1) = (x0 + frame_w as i32 - 1, y0 + bar_h as i32 - 1);
            root.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.mix(0.3)))
                .map_err(e)?;
            root.draw(&Text::new(
                "no pixels",
                ((x0 + x1) / 2, (y0 + y1) / 2),
                font(TEXT_SIZE + 2).pos(centre),
            ))
            .map_err(e)?;
        } else {
            let mut px = vec![0u8; dw * dh * 3];
            for (row, line) in px.chunks_exact_mut(dw * 3).enumerate() {
                let src = &work[(row / up) * width..][..width];
                for (col, p) in line.chunks_exact_mut(3).enumerate() {
                    let c = scale.colour(src[col / up] as f64);
                    p.copy_from_slice(&[c.0, c.1, c.2]);
                }
            }
            root.draw(&bitmap(path, (x0, y0), (dw, dh), px)?)
                .map_err(e)?;
        }
        root.draw(&Text::new(
            work_note(width, height, up, work),
            (x0, y0 + bar_h as i32 + 6),
            font(TEXT_SIZE).pos(Pos::new(HPos::Left, VPos::Top)),
        ))
        .map_err(e)?;

        // The colour bar, top = max, with a frame.
        let bx = x0 + (frame_w + BAR_GAP) as i32;
        let bh = bar_h as i32;
        let mut px = Vec::with_capacity(BAR_W * bar_h * 3);
        for r in 0..bar_h {
            let c = ViridisRGB.get_color((1.0 - (r as f64 + 0.5) / bar_h as f64) as f32);
            for _ in 0..BAR_W {
                px.extend_from_slice(&[c.0, c.1, c.2]);
            }
        }
        root.draw(&bitmap(path, (bx, y0), (BAR_W, bar_h), px)?)
            .map_err(e)?;
        let bx1 = bx + BAR_W as i32;
        root.draw(&Rectangle::new([(bx - 1, y0 - 1), (bx1, y0 + bh)], BLACK))
            .map_err(e)?;

        // Ticks: min and max always; round values between where they do not crowd them.
        let tick_y = |v: u32| y0 + ((1.0 - scale.frac(v as f64)) * (bh - 1) as f64).round() as i32;
        let ticks = bar_ticks(min, max, scale.log);
        let (y_min, y_max) = (tick_y(min), tick_y(max));
        for (i, &v) in ticks.iter().enumerate() {
            let y = tick_y(v);
            let end = i == 0 || i + 1 == ticks.len();
            if !end && ((y - y_min).abs() < 16 || (y - y_max).abs() < 16) {
                continue;
            }
            root.draw(&PathElement::new(vec![(bx1, y), (bx1 + 5, y)], BLACK))
                .map_err(e)?;
            root.draw(&Text::new(
                v.to_string(),
                (bx1 + TICK_W as i32, y),
                font(TEXT_SIZE).pos(left),
            ))
            .map_err(e)?;
        }

        let legend = if scale.log {
            "field samples per pixel (log1p scale)"
        } else {
            "field samples per pixel (linear)"
        };
        root.draw(&Text::new(
            legend,
            (
                bx1 + (TICK_W + tick_label_width(work) + LEGEND_W / 2) as i32,
                y0 + bh / 2,
            ),
            font(TEXT_SIZE)
                .transform(FontTransform::Rotate270)
                .pos(centre),
        ))
        .map_err(e)?;
        Ok(())
    })
}

/// An RGB bitmap element of `size` at `pos`.
fn bitmap(
    path: &Path,
    pos: (i32, i32),
    (w, h): (usize, usize),
    rgb: Vec<u8>,
) -> Result<BitMapElement<'static, (i32, i32)>, PlotError> {
    BitMapElement::with_owned_buffer(pos, (w as u32, h as u32), rgb)
        .ok_or_else(|| draw_err(path, "bitmap buffer too small"))
}

// ---------------------------------------------------------------------------------------
// Fig. 7: step histogram
// ---------------------------------------------------------------------------------------

/// Distinguishable line colours (Tableau 10), cycled when there are more series.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn check_bins(path: &Path, series: &[(&str, &StepHistogram)]) -> Result<(), PlotError> {
    for (name, h) in series {
        if h.counts.len() != StepHistogram::BINS {
            return Err(data_err(
                path,
                format!(
                    "step histogram {name:?} has {} bins, expected {}",
                    h.counts.len(),
                    StepHistogram::BINS
                ),
            ));
        }
    }
    Ok(())
}

/// A length in cells for an axis label: `1/8`, `1`, `64`, `0.35`.
fn cells_label(v: f64) -> String {
    if v >= 1.0 {
        format!("{}", v.round())
    } else if (1.0 / v).fract().abs() < 1e-9 {
        format!("1/{}", (1.0 / v).round())
    } else {
        format!("{v:.2}")
    }
}

/// A count for an axis label: `0`, `2.5`, `500`, `1e4`.
fn count_label(v: f64) -> String {
    if v >= 1e4 {
        let e = v.log10();
        if (e - e.round()).abs() < 1e-9 {
            return format!("1e{}", e.round());
        }
        return format!("{v:.1e}");
    }
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round())
    } else {
        format!("{v:.1}")
    }
}

/// Writes the paper's Fig. 7 with a log y axis: see [`step_histogram_with`].
pub fn step_histogram(
    path_png: &Path,
    series: &[(&str, &StepHistogram)],
    title: &str,
) -> Result<(), PlotError> {
    step_histogram_with(path_png, series, title, YScale::Log)
}

/// Writes the paper's Fig. 7 as an 860 x 540 PNG: for each `(method, histogram)` in
/// `series`, a line of the count of steps in each bin of [`StepHistogram`] against the
/// step length in cells (log x axis, bins at their geometric centres), with a legend of
/// the methods. The x axis spans the bins that hold any step. `y_scale` picks a log or
/// linear count axis. No series, or no steps, gives an empty plot with a note.
pub fn step_histogram_with(
    path_png: &Path,
    series: &[(&str, &StepHistogram)],
    title: &str,
    y_scale: YScale,
) -> Result<(), PlotError> {
    let path = path_png;
    check_bins(path, series)?;
    let used = |b: usize| series.iter().any(|(_, h)| h.counts[b] > 0);
    let first = (0..StepHistogram::BINS).find(|&b| used(b));
    let last = (0..StepHistogram::BINS).rev().find(|&b| used(b));
    let empty = first.is_none();
    let (b0, b1) = match (first, last) {
        (Some(a), Some(b)) => (a, b),
        // Nothing to show: a plausible range, 1/4 to 16 cells.
        _ => (
            6 * StepHistogram::BINS_PER_OCTAVE,
            12 * StepHistogram::BINS_PER_OCTAVE,
        ),
    };
    let x_lo = StepHistogram::bin_range(b0).0;
    // At least two octaves across, so the log axis has labels.
    let x_hi = StepHistogram::bin_range(b1).1.max(x_lo * 4.0);
    let max_count = series
        .iter()
        .flat_map(|(_, h)| h.counts.iter().copied())
        .max()
        .unwrap_or(0)
        .max(10) as f64;
    let centre = |b: usize| {
        let (lo, hi) = StepHistogram::bin_range(b);
        (lo * hi).sqrt()
    };

    render_png(path, (860, 540), |root| {
        let e = |err| draw_err(path, err);
        root.fill(&WHITE).map_err(e)?;
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(title, font(22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(76);

        let bins = b0..=b1;
        match y_scale {
            YScale::Log => {
                let mut chart = builder
                    .build_cartesian_2d(
                        (x_lo..x_hi).log_scale().base(2.0),
                        (0.6..max_count * 2.0).log_scale(),
                    )
                    .map_err(e)?;
                // Runs of non-empty bins: a log axis has no place for 0.
                let runs = |h: &StepHistogram| {
                    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
                    let mut cur = Vec::new();
                    for b in bins.clone() {
                        if h.counts[b] > 0 {
                            cur.push((centre(b), h.counts[b] as f64));
                        } else if !cur.is_empty() {
                            runs.push(std::mem::take(&mut cur));
                        }
                    }
                    if !cur.is_empty() {
                        runs.push(cur);
                    }
                    runs
                };
                // Under 10 labels: plotters 0.3.7 repeats a label on log axes spanning
                // one decade when asked for more.
                draw_hist(path, &mut chart, series, runs, empty, 8)?;
            }
            YScale::Linear => {
                let mut chart = builder
                    .build_cartesian_2d((x_lo..x_hi).log_scale().base(2.0), 0.0..max_count * 1.08)
                    .map_err(e)?;
                let runs = |h: &StepHistogram| {
                    if h.total() == 0 {
                        return Vec::new();
                    }
                    vec![
                        bins.clone()
                            .map(|b| (centre(b), h.counts[b] as f64))
                            .collect::<Vec<_>>(),
                    ]
                };
                draw_hist(path, &mut chart, series, runs, empty, 10)?;
            }
        }
        Ok(())
    })
}

/// Draws the mesh (about `y_labels` y labels), one line with markers per series from
/// `runs` (its connected runs of points), the legend and, when `empty`, a note.
fn draw_hist<'a, Y>(
    path: &Path,
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<LogCoord<f64>, Y>>,
    series: &[(&str, &StepHistogram)],
    runs: impl Fn(&StepHistogram) -> Vec<Vec<(f64, f64)>>,
    empty: bool,
    y_labels: usize,
) -> Result<(), PlotError>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |err| draw_err(path, err);
    chart
        .configure_mesh()
        .x_desc("step length (cells)")
        .y_desc("steps")
        .y_labels(y_labels)
        .axis_desc_style(font(16))
        .label_style(font(14))
        .x_label_formatter(&|v: &f64| cells_label(*v))
        .y_label_formatter(&|v: &f64| count_label(*v))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(e)?;
    for (i, (name, h)) in series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let key = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
        };
        let runs = runs(h);
        if runs.is_empty() {
            // A series with no steps still gets its legend entry.
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(e)?
                .label(format!("{name} (no steps)"))
                .legend(key);
        }
        for (r, run) in runs.iter().enumerate() {
            let ann = chart
                .draw_series(LineSeries::new(run.iter().copied(), colour.stroke_width(2)))
                .map_err(e)?;
            if r == 0 {
                ann.label(name.to_string()).legend(key);
            }
            chart
                .draw_series(run.iter().map(|&p| Circle::new(p, 2, colour.filled())))
                .map_err(e)?;
        }
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(font(14))
            .draw()
            .map_err(e)?;
    }
    if empty {
        let area = chart.plotting_area();
        let (w, h) = area.dim_in_pixel();
        let note = if series.is_empty() {
            "no series to plot"
        } else {
            "no steps recorded"
        };
        area.strip_coord_spec()
            .draw(&Text::new(
                note,
                ((w / 2) as i32, (h / 2) as i32),
                font(18).pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(e)?;
    }
    Ok(())
}

/// Quotes a CSV field when it needs it.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes the numbers behind [`step_histogram`] as CSV: the header
/// `bin_lo_cells,bin_hi_cells,<method1>,<method2>,...`, then one row per bin of
/// [`StepHistogram`] (all [`StepHistogram::BINS`] of them, empty ones included) with the
/// bin's `[lo, hi)` bounds in cells and each method's count. Written atomically.
pub fn step_histogram_csv(
    path_csv: &Path,
    series: &[(&str, &StepHistogram)],
) -> Result<(), PlotError> {
    check_bins(path_csv, series)?;
    lipvol_io::write_atomically(path_csv, |out| {
        write!(out, "bin_lo_cells,bin_hi_cells")?;
        for (name, _) in series {
            write!(out, ",{}", csv_field(name))?;
        }
        writeln!(out)?;
        for b in 0..StepHistogram::BINS {
            let (lo, hi) = StepHistogram::bin_range(b);
            write!(out, "{lo},{hi}")?;
            for (_, h) in series {
                write!(out, ",{}", h.counts[b])?;
            }
            writeln!(out)?;
        }
        Ok(())
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_hold_min_and_max() {
        assert_eq!(bar_ticks(0, 0, false), vec![0]);
        assert_eq!(bar_ticks(3, 3, false), vec![3]);
        assert_eq!(bar_ticks(0, 500, true), vec![0, 1, 10, 100, 500]);
        let t = bar_ticks(2, 40, false);
        assert_eq!((t[0], *t.last().unwrap()), (2, 40));
        assert!(t.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn scale_choice() {
        assert!(!ColourScale::new(10, 40).log);
        assert!(ColourScale::new(0, 500).log);
        let s = ColourScale::new(0, 0);
        assert_eq!(s.frac(0.0), 0.0);
    }

    #[test]
    fn labels() {
        assert_eq!(cells_label(0.125), "1/8");
        assert_eq!(cells_label(16.0), "16");
        assert_eq!(count_label(100.0), "100");
        assert_eq!(count_label(1e5), "1e5");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
    }
}

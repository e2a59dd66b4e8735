//! `lipvol render`: one image of the iso-surface.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use clap::Args;
use lipvol::camera::{DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV};
use lipvol::render::{self, Control};
use lipvol::{Camera, Grid, Projection, Shading};
use serde::Serialize;

use crate::args;
use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::look_args::LookArgs;
use crate::output::{check_writable, write_json, write_png};
use crate::progress::Progress;
use crate::surface::SurfaceArgs;

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[command(flatten)]
    pub look: LookArgs,
    /// Output PNG (8-bit RGBA).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image size WxH (or N for N x N).
    #[arg(long, value_parser = args::image_size, default_value = "512x512")]
    pub size: (usize, usize),
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Background colour (#rrggbb[aa] or r,g,b[,a]).
    #[arg(long, value_parser = args::color, default_value = "0,0,0,255")]
    pub background: [u8; 4],
    /// Surface colour (#rrggbb or r,g,b).
    #[arg(long, value_parser = args::color)]
    pub color: Option<[u8; 4]>,
    /// Also write the depth (float32 H x W of t, +inf for background) as .npy.
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Also write render statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Also write the work image: field samples per pixel, colour-mapped (paper Fig. 8).
    #[arg(long)]
    pub work_image: Option<PathBuf>,
    /// Also write the histogram of step lengths (paper Fig. 7) as PNG, and as CSV beside it.
    #[arg(long)]
    pub step_histogram: Option<PathBuf>,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Camera choice: an explicit eye/look-at, or an orbit around the volume's centre.
#[derive(Args, Debug, Clone)]
pub struct CameraArgs {
    /// Eye position x,y,z (world units); with --look-at.
    #[arg(long, value_parser = args::triple, allow_hyphen_values = true, help_heading = "Camera")]
    pub eye: Option<[f64; 3]>,
    /// Point the camera looks at (default: the volume's centre).
    #[arg(long, value_parser = args::triple, allow_hyphen_values = true, help_heading = "Camera")]
    pub look_at: Option<[f64; 3]>,
    /// Up vector for --eye (default 0,0,1).
    #[arg(long, value_parser = args::triple, allow_hyphen_values = true, help_heading = "Camera")]
    pub up: Option<[f64; 3]>,
    /// Vertical field of view in degrees (perspective).
    #[arg(long, default_value_t = DEFAULT_FOV, help_heading = "Camera")]
    pub fov: f64,
    /// Orbit: degrees around the z axis, from +x towards +y.
    #[arg(long, allow_hyphen_values = true, default_value_t = DEFAULT_AZIMUTH, help_heading = "Camera")]
    pub azimuth: f64,
    /// Orbit: degrees above the xy plane.
    #[arg(long, allow_hyphen_values = true, default_value_t = DEFAULT_ELEVATION, help_heading = "Camera")]
    pub elevation: f64,
    /// Orbit: distance from the centre (default: frames the whole volume).
    #[arg(long, help_heading = "Camera")]
    pub distance: Option<f64>,
    /// Orthographic projection instead of perspective.
    #[arg(long, help_heading = "Camera")]
    pub ortho: bool,
    /// Orthographic view height in world units (default: frames the volume).
    #[arg(long, help_heading = "Camera")]
    pub ortho_height: Option<f64>,
}

impl CameraArgs {
    pub fn camera(&self, grid: &Grid) -> Result<Camera, CliError> {
        let projection = if self.ortho {
            Projection::Orthographic {
                height: self
                    .ortho_height
                    .unwrap_or_else(|| Camera::framing_height(grid)),
            }
        } else {
            Projection::Perspective { fov_deg: self.fov }
        };
        let cam = match self.eye {
            Some(eye) => Camera::look_at(
                eye,
                self.look_at.unwrap_or_else(|| grid.centre()),
                self.up.unwrap_or([0.0, 0.0, 1.0]),
                projection,
            ),
            None => {
                if self.look_at.is_some() || self.up.is_some() {
                    return Err(CliError::input("--look-at and --up need --eye"));
                }
                Camera::orbit(
                    grid,
                    self.azimuth,
                    self.elevation,
                    self.distance,
                    projection,
                )
            }
        };
        cam.map_err(|e| CliError::core("", e))
    }
}

/// The `--stats` record of one render.
#[derive(Serialize)]
pub struct RenderRecord {
    pub volume: String,
    pub dims: [usize; 3],
    pub dtype: String,
    pub iso: f64,
    pub method: String,
    pub width: usize,
    pub height: usize,
    pub threads: usize,
    pub build_once_ms: f64,
    pub build_per_iso_ms: f64,
    pub render_ms: f64,
    #[serde(flatten)]
    pub stats: lipvol::stats::StatsSummary,
}

pub fn run(a: RenderArgs) -> Result<(), CliError> {
    let (width, height) = a.size;
    let iso = a.surface.iso_or(&a.look.isos())?;
    render::check_image_size(width, height).map_err(|e| CliError::core("--size", e))?;
    check_writable(&a.output)?;
    for p in a
        .depth
        .iter()
        .chain(&a.stats)
        .chain(&a.work_image)
        .chain(&a.step_histogram)
    {
        check_writable(p)?;
    }
    let loaded = a.input.load()?;
    let grid = *loaded.volume().grid();
    let camera = a.camera.camera(&grid)?;
    let mut shading = Shading {
        background: a.background,
        ..Shading::default()
    };
    if let Some(c) = a.color {
        shading.base = [
            c[0] as f64 / 255.0,
            c[1] as f64 / 255.0,
            c[2] as f64 / 255.0,
        ];
    }
    let (scene, build_once) = loaded.scene()?;
    let prepared = a.surface.prepare_isos(&scene, &a.look.isos())?;
    let look = a.look.look(shading);
    look.check(&prepared).map_err(LookArgs::refused)?;
    let progress = Progress::new("rendering", a.quiet);
    let report = |done: usize, total: usize| progress.update(done, total);
    let cancel = AtomicBool::new(false);
    let frame = render::render_look(
        &prepared,
        &camera,
        width,
        height,
        &look,
        &Control {
            progress: Some(&report),
            cancel: Some(&cancel),
            step_histogram: a.step_histogram.is_some(),
        },
    )
    .map_err(|e| CliError::core(&loaded.name, e))?;
    progress.finish();

    write_png(&a.output, width, height, &frame.rgba)?;
    if let Some(p) = &a.depth {
        lipvol_io::write_npy_f32(p, &[height, width], &frame.depth)?;
    }
    let title = format!("{} iso {} ({})", loaded.name, iso, a.surface.method);
    let plot_failed = |e: lipvol_plot::PlotError| CliError::failure(e.to_string());
    if let Some(p) = &a.work_image {
        lipvol_plot::work_image(p, width, height, &frame.work, &title).map_err(plot_failed)?;
    }
    if let (Some(p), Some(h)) = (&a.step_histogram, &frame.steps) {
        let series = [(a.surface.method.name(), h)];
        lipvol_plot::step_histogram(p, &series, &title).map_err(plot_failed)?;
        lipvol_plot::step_histogram_csv(&p.with_extension("csv"), &series).map_err(plot_failed)?;
    }
    let record = RenderRecord {
        volume: loaded.name.clone(),
        dims: grid.dims,
        dtype: loaded.volume().dtype().name().to_string(),
        iso,
        method: a.surface.method.name().to_string(),
        width,
        height,
        threads: rayon::current_num_threads(),
        build_once_ms: 1e3 * build_once,
        build_per_iso_ms: 1e3 * prepared.build_seconds,
        render_ms: 1e3 * frame.render_seconds,
        stats: frame.stats.summary(),
    };
    if let Some(p) = &a.stats {
        write_json(p, &record)?;
    }
    if !a.quiet {
        eprintln!(
            "{}: {} iso {} {}x{} in {:.1} ms: {}",
            a.output.display(),
            a.surface.method,
            iso,
            width,
            height,
            record.render_ms,
            frame.stats.line()
        );
    }
    Ok(())
}

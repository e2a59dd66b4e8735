//! `lipvol render`: one image of the iso-surface.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use clap::Args;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use lipvol::Scene;
use lipvol::budget::image_part;
use lipvol::camera::DEFAULT_FOV;
use lipvol::render::{self, Control};
use lipvol::view::{DEFAULT_MARGIN, Framing, NamedView, Resolved, ViewSpec};
use serde::Serialize;

use crate::args;
use crate::clip_color_args::ClipColorArgs;
use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::look_args::LookArgs;
use crate::output::{check_extension, check_picture, check_writable, write_json, write_picture};
use crate::progress::Progress;
use crate::shading_args::ShadingArgs;
use crate::surface::{SurfaceArgs, warn_if_missed};

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    #[command(flatten)]
    #[allow(dead_code)] // read by scene::expand before clap parses
    pub scene: crate::scene::SceneArgs,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[command(flatten)]
    pub look: LookArgs,
    #[command(flatten)]
    pub clip_color: ClipColorArgs,
    /// Output image; the extension picks the format: .png (8-bit RGBA) or .jpg/.jpeg
    /// (RGB, quality 90, alpha dropped). Other extensions are refused.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image size WxH (or N for N x N).
    #[arg(long, value_parser = args::image_size, default_value = "512x512")]
    pub size: (usize, usize),
    #[command(flatten)]
    pub camera: CameraArgs,
    #[command(flatten)]
    pub shading: ShadingArgs,
    /// Also write the depth (float32 H x W of t, +inf for background) as .npy.
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Also write render statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Also write the work image: field samples per pixel, colour-mapped (paper Fig. 8);
    /// .png or .jpg/.jpeg.
    #[arg(long)]
    pub work_image: Option<PathBuf>,
    /// Also write the histogram of step lengths (paper Fig. 7) as a picture (.png or
    /// .jpg/.jpeg), and as CSV beside it.
    #[arg(long)]
    pub step_histogram: Option<PathBuf>,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Camera choice: an explicit eye/look-at, or an orbit around the surface or volume.
#[derive(Args, Debug, Clone)]
pub struct CameraArgs {
    /// Eye position x,y,z (world units): an explicit camera, looking at --look-at.
    #[arg(long, value_parser = args::triple, allow_hyphen_values = true, value_name = "X,Y,Z", help_heading = "Camera")]
    pub eye: Option<[f64; 3]>,
    /// Point the camera looks at (default: the volume's centre with --eye or --distance,
    /// else the centre of what is framed).
    #[arg(long, value_parser = args::triple, allow_hyphen_values = true, value_name = "X,Y,Z", help_heading = "Camera")]
    pub look_at: Option<[f64; 3]>,
    /// Up vector (default 0,0,1; 0,1,0 looking straight along z; the face for --view top/bottom).
    #[arg(long, value_parser = args::triple, allow_hyphen_values = true, value_name = "X,Y,Z", help_heading = "Camera")]
    pub up: Option<[f64; 3]>,
    /// Turn the camera about its viewing axis by this many degrees (the image turns
    /// counter-clockwise).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "DEG",
        help_heading = "Camera"
    )]
    pub roll: Option<f64>,
    /// Vertical field of view in degrees (perspective).
    #[arg(long, default_value_t = DEFAULT_FOV, value_name = "DEG", help_heading = "Camera")]
    pub fov: f64,
    /// Orbit: degrees around the z axis, from +x towards +y [default: -90]; values outside
    /// -180..180 are wrapped (with a note).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "DEG",
        help_heading = "Camera"
    )]
    pub azimuth: Option<f64>,
    /// Orbit: degrees above the xy plane, -90..90 [default: 55].
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "DEG",
        help_heading = "Camera"
    )]
    pub elevation: Option<f64>,
    /// Orbit: a named view in the patient frame (LPS: +x left, +y posterior, +z head),
    /// head up; instead of --azimuth/--elevation.
    #[arg(long, value_parser = PossibleValuesParser::new(NamedView::NAMES).map(|s| s.parse::<NamedView>().expect("listed")), help_heading = "Camera")]
    pub view: Option<NamedView>,
    /// Orbit: distance from the volume's centre (or --look-at). Without it the camera
    /// stands where the framed box just fits the image (see --frame, --margin, --zoom).
    #[arg(long, value_name = "WORLD", help_heading = "Camera")]
    pub distance: Option<f64>,
    /// What the automatic framing fits in the image: the box of the nodes that can hold
    /// the surface, or the whole volume.
    #[arg(long, default_value = "surface", value_parser = PossibleValuesParser::new(Framing::NAMES).map(|s| s.parse::<Framing>().expect("listed")), help_heading = "Camera")]
    pub frame: Framing,
    /// Fraction of the image's width and height kept free on each side by the framing.
    #[arg(long, default_value_t = DEFAULT_MARGIN, value_name = "FRACTION", help_heading = "Camera")]
    pub margin: f64,
    /// Magnify the framed view F times (narrows the field of view or orthographic height).
    #[arg(long, value_name = "F", help_heading = "Camera")]
    pub zoom: Option<f64>,
    /// Orthographic projection instead of perspective.
    #[arg(long, help_heading = "Camera")]
    pub ortho: bool,
    /// Orthographic view height in world units (default: fits the framed box; with --eye
    /// or --distance, the volume's bounding-sphere diameter).
    #[arg(long, value_name = "WORLD", help_heading = "Camera")]
    pub ortho_height: Option<f64>,
}

impl CameraArgs {
    pub fn spec(&self) -> ViewSpec {
        ViewSpec {
            eye: self.eye,
            look_at: self.look_at,
            up: self.up,
            azimuth: self.azimuth,
            elevation: self.elevation,
            roll: self.roll,
            distance: self.distance,
            view: self.view,
            fov: self.fov,
            ortho: self.ortho,
            ortho_height: self.ortho_height,
            framing: self.frame,
            zoom: self.zoom,
            margin: self.margin,
        }
    }

    /// The camera for a `width x height` image of the surface at `iso` (notes on stderr
    /// unless `quiet`).
    pub fn camera(
        &self,
        scene: &Scene,
        iso: f64,
        (width, height): (usize, usize),
        quiet: bool,
    ) -> Result<Resolved, CliError> {
        let r = self
            .spec()
            .resolve(scene, iso, width, height)
            .map_err(|e| CliError::core("", e))?;
        if !quiet {
            for n in &r.notes {
                eprintln!("lipvol: note: {n}");
            }
        }
        Ok(r)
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
    /// `prepare`'s per-threshold build and what the frame built for its view before its
    /// rays (`Frame::view_build_seconds`).
    pub build_per_iso_ms: f64,
    pub render_ms: f64,
    /// The resolved camera, as the options that repeat it.
    pub camera: String,
    #[serde(flatten)]
    pub stats: lipvol::stats::StatsSummary,
}

pub fn run(a: RenderArgs) -> Result<(), CliError> {
    let (width, height) = a.size;
    let surfaces = a.look.isos();
    a.surface.check_given(&surfaces)?;
    render::check_image_size(width, height).map_err(|e| CliError::core("--size", e))?;
    let shading = a.shading.shading()?;
    check_writable(&a.output)?;
    check_picture(&a.output, "the image")?;
    if let Some(p) = &a.depth {
        check_extension(p, &["npy"], "--depth")?;
    }
    if let Some(p) = &a.work_image {
        check_picture(p, "--work-image")?;
    }
    if let Some(p) = &a.step_histogram {
        check_picture(p, "--step-histogram")?;
    }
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
    let isos = a
        .surface
        .resolve_isos(loaded.volume(), &loaded.name, a.quiet, &surfaces)?;
    if !a.surface.iso.is_empty() {
        // --iso draws one surface; several are given with --surface.
        SurfaceArgs::single(&isos)?;
    }
    // The first surface names the render in records and frames the default view.
    let iso = isos[0];
    let grid = *loaded.volume().grid();
    let (mut scene, build_once) = loaded.scene()?;
    loaded.budget_render(&mut scene, a.size)?;
    let prepared = a.surface.prepare(&scene, &isos)?;
    loaded.budget_prepared(&scene, &[image_part(a.size)], &prepared)?;
    let mut look = a.look.look(shading);
    let bar = a.clip_color.apply(&mut look, loaded.volume())?;
    look.check(&prepared).map_err(LookArgs::refused)?;
    let view = a.camera.camera(&scene, iso, a.size, a.quiet)?;
    let camera = view.camera;

    let progress = Progress::new("rendering", a.quiet);
    let report = |done: usize, total: usize| progress.update(done, total);
    let cancel = AtomicBool::new(false);
    let mut frame = render::render_look(
        &prepared,
        &camera,
        width,
        height,
        &look,
        &Control {
            progress: Some(&report),
            cancel: Some(&cancel),
            step_histogram: a.step_histogram.is_some(),
            no_culling: a.surface.no_culling(),
        },
    )
    .map_err(|e| CliError::core(&loaded.name, e))?;
    progress.finish();
    warn_if_missed(&frame.stats, &isos, loaded.volume());

    if let Some(bar) = &bar {
        lipvol_plot::draw_colorbar(
            &a.output,
            &mut frame.rgba,
            (width, height),
            bar.scale.map,
            bar.scale.range,
            &bar.what,
        )
        .map_err(|e| CliError::failure(e.to_string()))?;
    }
    write_picture(&a.output, width, height, &frame.rgba)?;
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
        build_per_iso_ms: 1e3 * (prepared.build_seconds + frame.view_build_seconds),
        render_ms: 1e3 * frame.render_seconds,
        camera: view.repeat_options(),
        stats: frame.stats.summary(),
    };
    if let Some(p) = &a.stats {
        write_json(p, &record)?;
    }
    if !a.quiet {
        eprintln!(
            "{}: {} iso {} {}x{} in {:.1} ms: {}\n  camera: {}",
            a.output.display(),
            a.surface.method,
            iso,
            width,
            height,
            record.render_ms,
            frame.stats.line(),
            record.camera
        );
    }
    Ok(())
}

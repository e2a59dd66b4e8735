//! `lipvol animate`: a turntable (the orbit's azimuth over 360 degrees in `--frames`
//! steps, at the first frame's distance and target so that the framing does not breathe)
//! or a threshold sweep (`--iso-sweep A:B`: `--frames` iso-values from A to B, evenly,
//! the camera of the first), each frame drawn by `render_look` with the render options,
//! written as GIF, APNG (`.png`) or numbered PNGs into a directory. Every file is written
//! atomically; the frames are held in memory (refused beyond the memory limit) until the
//! animation is complete.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use clap::Args;
use lipvol::budget::image_part;
use lipvol::render::{self, Control};
use lipvol::{Camera, Shading};
use lipvol_io::AnimationFormat;

use crate::args;
use crate::clip_color_args::ClipColorArgs;
use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::look_args::LookArgs;
use crate::output::check_writable;
use crate::progress::Progress;
use crate::render_cmd::CameraArgs;
use crate::surface::SurfaceArgs;

#[derive(Args, Debug)]
pub struct AnimateArgs {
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
    /// Output: NAME.gif, NAME.png (animated PNG), or a directory (ending in / or
    /// existing) for frame_0000.png, frame_0001.png, ...
    #[arg(short, long)]
    pub output: PathBuf,
    /// Number of frames.
    #[arg(long, default_value_t = 36)]
    pub frames: usize,
    /// A threshold sweep from A to B (instead of a turntable): A:B.
    #[arg(long, value_parser = sweep, allow_hyphen_values = true, value_name = "A:B")]
    pub iso_sweep: Option<(f64, f64)>,
    /// Time each frame is shown, in milliseconds.
    #[arg(long, default_value_t = 80)]
    pub delay: u32,
    /// Image size WxH (or N for N x N).
    #[arg(long, value_parser = args::image_size, default_value = "256x256")]
    pub size: (usize, usize),
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Background colour (#rrggbb[aa] or r,g,b[,a]).
    #[arg(long, value_parser = args::color, default_value = "0,0,0,255")]
    pub background: [u8; 4],
    /// Surface colour (#rrggbb or r,g,b).
    #[arg(long, value_parser = args::color)]
    pub color: Option<[u8; 4]>,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Most frames of one animation.
const MAX_FRAMES: usize = 3600;

fn sweep(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("'{s}': expected A:B, two iso-values"))?;
    Ok((args::finite(a)?, args::finite(b)?))
}

/// Where the frames go.
enum Target {
    Animation(AnimationFormat),
    Directory,
}

fn target(path: &Path) -> Result<Target, CliError> {
    let text = path.to_string_lossy();
    if path.is_dir() || text.ends_with('/') {
        return Ok(Target::Directory);
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
    {
        Some(e) if e == "gif" => Ok(Target::Animation(AnimationFormat::Gif)),
        Some(e) if e == "png" || e == "apng" => Ok(Target::Animation(AnimationFormat::Apng)),
        _ => Err(CliError::input(format!(
            "{}: the animation is written as NAME.gif, NAME.png (animated PNG) or into a directory (end the name with /)",
            path.display()
        ))),
    }
}

pub fn run(a: AnimateArgs) -> Result<(), CliError> {
    let (width, height) = a.size;
    render::check_image_size(width, height).map_err(|e| CliError::core("--size", e))?;
    if a.frames == 0 || a.frames > MAX_FRAMES {
        return Err(CliError::input(format!(
            "--frames {}: give 1 to {MAX_FRAMES}",
            a.frames
        )));
    }
    let target = target(&a.output)?;
    match &target {
        Target::Directory => {
            if !a.output.is_dir() {
                std::fs::create_dir_all(&a.output).map_err(|e| {
                    CliError::input(format!(
                        "{}: cannot create the directory: {e}",
                        a.output.display()
                    ))
                })?;
            }
        }
        Target::Animation(_) => {
            check_writable(&a.output)?;
            let need = (a.frames as u64) * (width * height * 4) as u64;
            if need > lipvol_io::default_max_bytes() {
                return Err(CliError::input(format!(
                    "{} frames of {width} x {height} need {:.1} GiB in memory, more than allowed: fewer frames, a smaller --size, or a directory of PNGs",
                    a.frames,
                    need as f64 / (1u64 << 30) as f64
                )));
            }
        }
    }
    if a.iso_sweep.is_some() && (!a.surface.iso.is_empty() || !a.look.surfaces.is_empty()) {
        return Err(CliError::input(
            "--iso-sweep gives the iso-values: leave out --iso and --surface",
        ));
    }
    if a.iso_sweep.is_none() && a.camera.eye.is_some() {
        return Err(CliError::input(
            "a turntable orbits the volume: leave out --eye (or give --iso-sweep)",
        ));
    }
    let loaded = a.input.load()?;
    let isos = match a.iso_sweep {
        Some(_) => Vec::new(),
        None => {
            let surfaces = a.look.isos();
            let isos = a
                .surface
                .resolve_isos(loaded.volume(), &loaded.name, a.quiet, &surfaces)?;
            if !a.surface.iso.is_empty() {
                SurfaceArgs::single(&isos)?;
            }
            isos
        }
    };
    let mut shading = Shading {
        background: a.background,
        ..Shading::default()
    };
    if let Some(c) = a.color {
        shading.base = [0, 1, 2].map(|k| c[k] as f64 / 255.0);
    }
    let mut look = a.look.look(shading);
    let bar = a.clip_color.apply(&mut look, loaded.volume())?;
    let (mut scene, _) = loaded.scene()?;
    loaded.budget_render(&mut scene, a.size)?;

    // Each frame's iso-values and camera.
    let n = a.frames;
    let frame_isos = |k: usize| -> Vec<f64> {
        match a.iso_sweep {
            Some((lo, hi)) => {
                let f = if n > 1 {
                    k as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                vec![lo + (hi - lo) * f]
            }
            None => isos.clone(),
        }
    };
    let first = frame_isos(0)[0];
    let first_view = a.camera.camera(&scene, first, a.size, a.quiet)?;
    let cameras: Vec<Camera> = match a.iso_sweep {
        Some(_) => vec![first_view.camera; n],
        None => {
            let c0 = &first_view.camera;
            let t = first_view.target;
            let d = c0
                .eye
                .iter()
                .zip(&t)
                .map(|(e, t)| (e - t) * (e - t))
                .sum::<f64>()
                .sqrt();
            let az0 = a.camera.azimuth.unwrap_or(lipvol::camera::DEFAULT_AZIMUTH);
            // Frame 0 is `render`'s camera itself; the others orbit at its distance.
            std::iter::once(Ok(*c0))
                .chain((1..n).map(|k| {
                    let mut cam = a.camera.clone();
                    cam.azimuth = Some(wrap(az0 + 360.0 * k as f64 / n as f64));
                    cam.distance = Some(d);
                    cam.look_at = Some(t);
                    cam.view = None;
                    cam.camera(&scene, first, a.size, true).map(|r| r.camera)
                }))
                .collect::<Result<_, _>>()?
        }
    };

    let progress = Progress::new("animating", a.quiet);
    let cancel = AtomicBool::new(false);
    let mut frames: Vec<Vec<u8>> = Vec::new();
    for (k, camera) in cameras.iter().enumerate() {
        let isos_k = frame_isos(k);
        let prepared = a.surface.prepare(&scene, &isos_k)?;
        loaded.budget_prepared(&scene, &[image_part(a.size)], &prepared)?;
        let mut look_k = look.clone();
        if a.iso_sweep.is_some() {
            look_k.surfaces.clear();
        }
        look_k.check(&prepared).map_err(LookArgs::refused)?;
        let mut frame = render::render_look(
            &prepared,
            camera,
            width,
            height,
            &look_k,
            &Control {
                cancel: Some(&cancel),
                no_culling: a.surface.no_culling(),
                ..Control::default()
            },
        )
        .map_err(|e| CliError::core(&loaded.name, e))?;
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
        match target {
            Target::Directory => {
                let p = a.output.join(format!("frame_{k:04}.png"));
                lipvol_io::write_png_rgba(&p, width, height, &frame.rgba)?;
            }
            Target::Animation(_) => frames.push(frame.rgba),
        }
        progress.update(k + 1, n);
    }
    if let Target::Animation(format) = target {
        lipvol_io::write_animation(&a.output, format, (width, height), &frames, a.delay)?;
    }
    progress.finish();
    if !a.quiet {
        let what = match a.iso_sweep {
            Some((lo, hi)) => format!("iso {lo} to {hi}"),
            None => "turntable".into(),
        };
        eprintln!(
            "{}: {n} frames ({what}), {width}x{height}",
            a.output.display()
        );
    }
    Ok(())
}

/// An azimuth in -180..180 (the orbit's range, so no note is printed per frame).
fn wrap(deg: f64) -> f64 {
    let w = (deg + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

//! `lipvol bench --suite interactive`: what a user dragging the threshold slider while
//! orbiting waits for. Per volume, 36 frames 10 degrees apart, the threshold changing on
//! every frame over the surface's useful range; every frame is therefore the first after a
//! threshold change and pays the method's per-threshold build. Methods go round-robin
//! within each frame (the machine's load falls on all alike); every frame is compared with
//! `dda`'s (untimed) for the same rays.

use std::time::Instant;

use lipvol::render;
use lipvol::{AnyVolume, Method, Shading, generate};
use serde::Serialize;

use crate::bench_cmd::{
    BenchArgs, DEPTH_TOLERANCE_CELLS, data_dir, dda_reference, differing_pixels, read, scene_for,
    scenes, variants,
};
use crate::error::CliError;
use crate::output::{check_writable, write_json};

/// Frames per volume (the orbit and drag of [`lipvol::camera::drag_frame`]).
pub const FRAMES: usize = lipvol::camera::DRAG_FRAMES;

/// Methods timed when `--methods` is not given: the default and the structures it is
/// measured against (`dda` is the untimed reference).
const DEFAULT_METHODS: &[Method] = &[
    Method::LipschitzPlus,
    Method::MinMax,
    Method::Distance,
    Method::Macrocell,
];

/// One volume and the threshold range a slider drag covers.
struct SliderCase {
    name: String,
    volume: AnyVolume,
    from: f64,
    to: f64,
}

#[derive(Serialize)]
pub struct FrameRecord {
    pub volume: String,
    pub dims: [usize; 3],
    pub method: String,
    /// Whether frame culling cut this method's primary rays (`--culling`).
    pub culling: bool,
    pub frame: usize,
    pub iso: f64,
    pub azimuth: f64,
    pub width: usize,
    pub height: usize,
    pub threads: usize,
    /// The per-threshold build: inside `prepare` (leap map, distance map, ...) and what the
    /// frame builds for its view before its rays (`Frame::view_build_seconds`: the forward
    /// distances of its rays' octants).
    pub build_per_iso_ms: f64,
    pub render_ms: f64,
    /// Wall clock of prepare + render: the wait for this frame after its threshold
    /// change.
    pub frame_ms: f64,
    pub pixels_differing_from_dda: u64,
}

fn cases(a: &BenchArgs) -> Result<Vec<SliderCase>, CliError> {
    let dir = data_dir(a);
    let mut out = Vec::new();
    // Ranges from each volume's histogram (`lipvol info`): from the soft tissue or noise
    // floor to the densest structure that still forms a surface.
    for (file, from, to) in [
        ("lobster.nrrd", 30.0, 120.0),
        ("embryo.nrrd", 30.0, 100.0),
        ("stent.nrrd", 300.0, 1200.0),
        ("headsq.nrrd", 500.0, 1500.0),
    ] {
        let path = dir.join(file);
        if path.exists() {
            out.push(SliderCase {
                name: file.trim_end_matches(".nrrd").to_string(),
                volume: read(&path)?,
                from,
                to,
            });
        } else {
            eprintln!("note: {} not found; skipped", path.display());
        }
    }
    out.push(SliderCase {
        name: "blobs512".into(),
        volume: generate::blobs_u8([512; 3], 2).map_err(|e| CliError::core("blobs", e))?,
        from: 120.0,
        to: 200.0,
    });
    Ok(out)
}

/// The `q`-th percentile (0..100) by linear interpolation between ranks, as NumPy's
/// default.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let pos = q / 100.0 * (s.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    if i + 1 < s.len() {
        s[i] + frac * (s[i + 1] - s[i])
    } else {
        s[i]
    }
}

pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    let (width, height) = a.size;
    render::check_image_size(width, height).map_err(|e| CliError::core("--size", e))?;
    if let Some(p) = &a.json {
        check_writable(p)?;
    }
    let methods: Vec<Method> = if a.methods.is_empty() {
        DEFAULT_METHODS.to_vec()
    } else {
        a.methods.clone()
    };
    let variants = variants(&methods, a.culling);
    let shading = Shading::default();
    let mut records: Vec<FrameRecord> = Vec::new();
    println!(
        "{:<10} {:<17} {:>7} {:>7} {:>9} {:>9} {:>9} {:>7}",
        "volume", "method", "p50 ms", "p95 ms", "iso p50", "iso max", "rend p50", "diff px"
    );
    for case in cases(a)? {
        let scenes = scenes(&case.volume, a.culling).map_err(|e| CliError::core(&case.name, e))?;
        let scene = &scenes.0;
        let grid = *scene.grid();
        let tolerance =
            DEPTH_TOLERANCE_CELLS * grid.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
        let first = records.len();
        for frame in 0..FRAMES {
            let lipvol::camera::DragFrame {
                iso,
                azimuth,
                camera,
            } = lipvol::camera::drag_frame(&grid, case.from, case.to, frame, a.elevation)
                .map_err(|e| CliError::core("camera", e))?;
            let reference =
                dda_reference(scene, iso, &camera, (width, height), &shading, &case.name)?;
            for variant in &variants {
                let method = variant.method;
                let start = Instant::now();
                let prepared = scene_for(variant, a.culling, &scenes)
                    .prepare_with(method, iso, &lipvol::method::MethodOptions { step: a.step })
                    .map_err(|e| CliError::core(&case.name, e))?;
                let f = render::render(
                    &prepared,
                    &camera,
                    width,
                    height,
                    &shading,
                    &variant.control(),
                )
                .map_err(|e| CliError::core(&case.name, e))?;
                let frame_ms = 1e3 * start.elapsed().as_secs_f64();
                records.push(FrameRecord {
                    volume: case.name.clone(),
                    dims: grid.dims,
                    method: method.name().to_string(),
                    culling: variant.culling,
                    frame,
                    iso,
                    azimuth,
                    width,
                    height,
                    threads: rayon::current_num_threads(),
                    build_per_iso_ms: 1e3 * (prepared.build_seconds + f.view_build_seconds),
                    render_ms: 1e3 * f.render_seconds,
                    frame_ms,
                    pixels_differing_from_dda: differing_pixels(&f, &reference, tolerance),
                });
            }
            if let Some(p) = &a.json {
                // Rewritten after every frame, so an interrupted run keeps what it measured.
                write_json(p, &records)?;
            }
        }
        let (maps, bytes) = scene.leap_cache_usage();
        println!(
            "{:<10} lipschitz+ leap-map cache: {maps} map(s), {bytes} bytes = {:.2}% of the volume's {} bytes",
            case.name,
            100.0 * bytes as f64 / scene.volume().byte_size() as f64,
            scene.volume().byte_size()
        );
        for variant in &variants {
            let rs: Vec<&FrameRecord> = records[first..]
                .iter()
                .filter(|r| r.method == variant.method.name() && r.culling == variant.culling)
                .collect();
            let of = |f: fn(&FrameRecord) -> f64| rs.iter().map(|r| f(r)).collect::<Vec<_>>();
            let frame_ms = of(|r| r.frame_ms);
            let iso_ms = of(|r| r.build_per_iso_ms);
            println!(
                "{:<10} {:<17} {:>7.1} {:>7.1} {:>9.2} {:>9.2} {:>9.1} {:>7}",
                case.name,
                variant.label(),
                percentile(&frame_ms, 50.0),
                percentile(&frame_ms, 95.0),
                percentile(&iso_ms, 50.0),
                iso_ms.iter().cloned().fold(0.0, f64::max),
                percentile(&of(|r| r.render_ms), 50.0),
                rs.iter().map(|r| r.pixels_differing_from_dda).sum::<u64>()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::percentile;

    #[test]
    fn percentiles_interpolate_like_numpy() {
        // numpy.percentile([1, 2, 3, 4], [0, 50, 95, 100]) = [1, 2.5, 3.85, 4]
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 50.0), 2.5);
        assert!((percentile(&v, 95.0) - 3.85).abs() < 1e-12);
        assert_eq!(percentile(&v, 100.0), 4.0);
    }
}

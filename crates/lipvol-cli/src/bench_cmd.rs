//! `lipvol bench`: methods x volumes x thresholds x views, timed side by side.
//!
//! Every method renders the same rays of the same camera; render times are medians of
//! `--repeat` renders in the same process, so ratios between methods in one run are what
//! to compare (absolute times drift on shared machines). Each record also counts the pixels
//! whose hit differs from `dda`'s (a different hit/miss, or depths more than
//! [`DEPTH_TOLERANCE_CELLS`] cells apart), which must be 0 for every exact method.
//! `--culling both` times each exact method with and without frame culling
//! ([`lipvol::cull`]) in the same round-robin, so what culling saves is a ratio of one run.
//! `--look` times issue 9's integrators per exact method on the same rays (two surfaces
//! composited, shadows, ambient occlusion; [`BenchLook`]), each compared with `dda`'s image
//! of the same look, so what a look costs over `plain` is a ratio of one run too.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use lipvol::camera::DEFAULT_FOV;
use lipvol::integrator::{Light, Look, Occlusion};
use lipvol::render::{self, Control, Frame};
use lipvol::stats::StepHistogram;
use lipvol::{AnyVolume, Camera, Method, Projection, Scene, Shading, generate};
use serde::Serialize;

use crate::args;
use crate::error::CliError;
use crate::output::{check_writable, write_json};

/// Depth difference (in cells of the finest spacing) above which a pixel counts as
/// differing from `dda`.
pub const DEPTH_TOLERANCE_CELLS: f64 = 1e-3;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Extra volumes to bench (each needs --iso).
    pub volumes: Vec<PathBuf>,
    /// Iso-values for the volumes given on the command line (comma-separated).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub iso: Vec<f64>,
    /// Built-in set of volumes: `paper` (the four spheres and the lobster), `all` (adds
    /// 256^3 and 512^3 generated fields and the real CT/scan volumes in data/),
    /// `interactive` (a 36-frame orbit with the threshold changing every frame, per
    /// volume: lobster, embryo, stent, headsq, a 512^3 field), `none`.
    #[arg(long, default_value = "paper")]
    pub suite: String,
    /// Methods to run (comma-separated; default: all).
    #[arg(long, value_delimiter = ',', value_parser = crate::surface::method_parser())]
    pub methods: Vec<Method>,
    /// Sampling step of `march` and `macrocell`, in cells along the ray.
    #[arg(long, default_value_t = lipvol::method::MethodOptions::DEFAULT_STEP)]
    pub step: f64,
    /// Image size WxH.
    #[arg(long, value_parser = args::image_size, default_value = "512x512")]
    pub size: (usize, usize),
    /// Renders per record; the median is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Number of views per volume (orbit azimuths spread over 360 degrees).
    #[arg(long, default_value_t = 1)]
    pub views: usize,
    /// Orbit elevation of the views (degrees).
    #[arg(long, default_value_t = 35.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Write one JSON record per run.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the step-length histogram of every method (first volume, first view) as
    /// PNG, and the same numbers as CSV beside it.
    #[arg(long)]
    pub step_histogram: Option<PathBuf>,
    /// Directory holding the shipped volumes (default: ./data, else the source tree's).
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Frame culling of the exact methods: `on` (as every render does), `off`, or `both`
    /// (each exact method twice, the second record marked `"culling": false`).
    #[arg(long, value_enum, default_value_t = Culling::On)]
    pub culling: Culling,
    /// What each pixel computes (comma-separated): `plain` (the headlight first hit),
    /// `composite` (the threshold at opacity 0.4 over a second surface halfway to the
    /// value range's far end), `shadows` (a directional light 1,-1,2 with shadow rays),
    /// `ao` (8 occlusion rays of 4 cells). The looks other than plain run the exact
    /// methods only.
    #[arg(
        long = "look",
        value_enum,
        value_delimiter = ',',
        default_value = "plain"
    )]
    pub looks: Vec<BenchLook>,
}

/// The integrators a bench can time ([`BenchArgs::looks`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchLook {
    Plain,
    Composite,
    Shadows,
    Ao,
}

impl BenchLook {
    pub fn name(self) -> &'static str {
        match self {
            BenchLook::Plain => "plain",
            BenchLook::Composite => "composite",
            BenchLook::Shadows => "shadows",
            BenchLook::Ao => "ao",
        }
    }

    /// The iso-values to prepare and the look, for threshold `iso` of a volume whose
    /// values span `range`.
    fn build(self, iso: f64, range: (f64, f64), shading: Shading) -> (Vec<f64>, Look) {
        match self {
            BenchLook::Plain => (vec![iso], Look::headlight(shading)),
            BenchLook::Composite => {
                // A second surface halfway from the threshold to the far end of the value
                // range: inside the first for a density (values rising inwards), around it
                // for a distance; either way both are crossed by many rays.
                let far = if range.1 > iso { range.1 } else { range.0 };
                let second = iso + 0.5 * (far - iso);
                let styles = [
                    (iso, Some([0.25, 0.5, 1.0]), 0.4),
                    (second, Some([1.0, 0.8, 0.5]), 1.0),
                ];
                (
                    vec![iso, second],
                    Look::styled(shading, &styles, Light::Headlight, false, None, 1),
                )
            }
            BenchLook::Shadows => (
                vec![iso],
                Look::styled(
                    shading,
                    &[],
                    Light::Directional([1.0, -1.0, 2.0]),
                    true,
                    None,
                    1,
                ),
            ),
            BenchLook::Ao => (
                vec![iso],
                Look::styled(
                    shading,
                    &[],
                    Light::Headlight,
                    false,
                    Some(Occlusion {
                        rays: 8,
                        radius: 4.0,
                    }),
                    1,
                ),
            ),
        }
    }
}

/// Which frame-culling settings a bench times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Culling {
    On,
    Off,
    Both,
}

/// One timed configuration: a method, and whether its primary rays are culled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Variant {
    pub method: Method,
    /// Frame culling applies (only the exact methods are ever culled).
    pub culling: bool,
}

impl Variant {
    /// The method's name, with ` nocull` where an exact method runs without culling.
    pub fn label(&self) -> String {
        if self.method.is_exact() && !self.culling {
            format!("{} nocull", self.method.name())
        } else {
            self.method.name().to_string()
        }
    }

    pub fn control(&self) -> Control<'static> {
        Control {
            no_culling: !self.culling,
            ..Control::default()
        }
    }
}

/// The scene each configuration renders from: with `Both`, the unculled ones get a second
/// scene of the same samples, so that each configuration builds and fills its own
/// per-threshold caches (`lipschitz+`'s leap map and its lazily computed cell masks)
/// instead of finding them made by the other one's first render.
pub(crate) fn scene_for<'s>(
    v: &Variant,
    culling: Culling,
    scenes: &'s (Scene, Option<Scene>),
) -> &'s Scene {
    match (
        &scenes.1,
        culling == Culling::Both && v.method.is_exact() && !v.culling,
    ) {
        (Some(second), true) => second,
        _ => &scenes.0,
    }
}

/// The scenes [`scene_for`] picks from.
pub(crate) fn scenes(
    volume: &AnyVolume,
    culling: Culling,
) -> Result<(Scene, Option<Scene>), lipvol::Error> {
    let first = Scene::new(volume.clone())?;
    let second = match culling {
        Culling::Both => Some(Scene::new(volume.clone())?),
        _ => None,
    };
    Ok((first, second))
}

/// The configurations of `methods` under `culling`: with `Both`, each exact method culled
/// and then not; a sampling method once (it is never culled).
pub(crate) fn variants(methods: &[Method], culling: Culling) -> Vec<Variant> {
    let mut out = Vec::new();
    for &method in methods {
        let exact = method.is_exact();
        match culling {
            Culling::On => out.push(Variant {
                method,
                culling: exact,
            }),
            Culling::Off => out.push(Variant {
                method,
                culling: false,
            }),
            Culling::Both => {
                out.push(Variant {
                    method,
                    culling: exact,
                });
                if exact {
                    out.push(Variant {
                        method,
                        culling: false,
                    });
                }
            }
        }
    }
    out
}

/// One volume of a suite, with the thresholds to bench.
struct Case {
    name: String,
    volume: AnyVolume,
    isos: Vec<f64>,
}

#[derive(Serialize, Clone)]
pub struct Record {
    pub volume: String,
    pub dims: [usize; 3],
    pub dtype: String,
    pub iso: f64,
    /// The integrator ([`BenchLook`]): `plain`, `composite`, `shadows` or `ao`.
    pub look: String,
    /// The iso-values prepared for the look (two for `composite`).
    pub look_isos: Vec<f64>,
    pub method: String,
    pub exact: bool,
    /// Whether frame culling cut this method's primary rays (`--culling`).
    pub culling: bool,
    pub view: usize,
    pub azimuth: f64,
    pub elevation: f64,
    pub width: usize,
    pub height: usize,
    pub threads: usize,
    /// Threshold-independent preprocessing this method needs (hierarchy, macrocells).
    pub build_once_ms: f64,
    /// Per-threshold preprocessing (Levoy's pyramid, the distance map, the leap map and
    /// the forward distances of the octants the view's rays need, which its first frame
    /// builds before any ray: `Frame::view_build_seconds`).
    pub build_per_iso_ms: f64,
    /// Median render time.
    pub render_ms: f64,
    pub render_ms_all: Vec<f64>,
    /// Per-threshold build plus one render: the wait for a first image after a new
    /// threshold.
    pub first_image_ms: f64,
    pub rays: u64,
    pub hit_rays: u64,
    pub samples_per_ray_hit: f64,
    pub samples_per_ray_miss: f64,
    pub avg_step_hit: f64,
    pub avg_step_miss: f64,
    pub pixels_differing_from_dda: u64,
    /// Pixels whose RGBA differs from `dda`'s image of the same look at all (exact
    /// methods: 0, the same image for every integrator).
    pub pixels_rgba_differing_from_dda: u64,
}

pub(crate) fn data_dir(a: &BenchArgs) -> PathBuf {
    if let Some(d) = &a.data_dir {
        return d.clone();
    }
    let local = PathBuf::from("data");
    if local.join("lobster.nrrd").exists() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data")
}

pub(crate) fn read(path: &Path) -> Result<AnyVolume, CliError> {
    Ok(lipvol_io::read_volume(path, &Default::default())?.volume)
}

/// The sphere of the paper; the threshold puts the surface at radius 0.4 n (rounded).
fn sphere_case(n: usize) -> Result<Case, CliError> {
    let r = 0.4 * n as f64;
    Ok(Case {
        name: format!("sphere{n}"),
        volume: generate::sphere(n).map_err(|e| CliError::core("sphere", e))?,
        isos: vec![(r * r).round()],
    })
}

fn suite(a: &BenchArgs) -> Result<Vec<Case>, CliError> {
    let dir = data_dir(a);
    let file = |name: &str, isos: &[f64]| -> Result<Case, CliError> {
        Ok(Case {
            name: name.trim_end_matches(".nrrd").to_string(),
            volume: read(&dir.join(name))?,
            isos: isos.to_vec(),
        })
    };
    let mut cases = Vec::new();
    match a.suite.as_str() {
        "none" => {}
        "paper" | "all" => {
            for n in [32, 64, 128, 200] {
                cases.push(sphere_case(n)?);
            }
            cases.push(file("lobster.nrrd", &[40.0, 80.0])?);
            if a.suite == "all" {
                for (n, seed) in [(256usize, 1u64), (512, 2)] {
                    cases.push(Case {
                        name: format!("blobs{n}"),
                        volume: generate::blobs_u8([n; 3], seed)
                            .map_err(|e| CliError::core("blobs", e))?,
                        isos: vec![160.0],
                    });
                }
                for (name, isos) in [
                    ("headsq.nrrd", &[500.0, 1150.0][..]),
                    ("embryo.nrrd", &[40.0][..]),
                    ("stent.nrrd", &[800.0, 300.0][..]),
                ] {
                    if dir.join(name).exists() {
                        cases.push(file(name, isos)?);
                    }
                }
            }
        }
        other => {
            return Err(CliError::input(format!(
                "unknown suite '{other}' (choose paper, all, interactive or none)"
            )));
        }
    }
    if !a.volumes.is_empty() && a.iso.is_empty() {
        return Err(CliError::input(
            "volumes given on the command line need --iso T[,T...]",
        ));
    }
    for p in &a.volumes {
        cases.push(Case {
            name: p.display().to_string(),
            volume: read(p)?,
            isos: a.iso.clone(),
        });
    }
    Ok(cases)
}

/// Threshold-independent build that `method` relies on.
fn build_once_ms(method: Method, scene: &Scene) -> f64 {
    match method {
        Method::Dda | Method::March | Method::Levoy | Method::Distance => 0.0,
        Method::Macrocell => 1e3 * scene.macrocell_build_seconds().unwrap_or(0.0),
        Method::Global | Method::Lipschitz | Method::LipschitzPlus | Method::MinMax => {
            1e3 * scene.hierarchy().build_seconds
        }
    }
}

/// Pixels whose RGBA bytes differ at all.
fn differing_rgba(a: &Frame, b: &Frame) -> u64 {
    a.rgba
        .chunks_exact(4)
        .zip(b.rgba.chunks_exact(4))
        .filter(|(x, y)| x != y)
        .count() as u64
}

pub(crate) fn differing_pixels(a: &Frame, b: &Frame, tolerance_world: f64) -> u64 {
    a.depth
        .iter()
        .zip(&b.depth)
        .filter(|(x, y)| match (x.is_finite(), y.is_finite()) {
            (true, true) => ((**x - **y) as f64).abs() > tolerance_world,
            (false, false) => false,
            _ => true,
        })
        .count() as u64
}

/// The benches' camera: a perspective orbit at the default distance.
pub(crate) fn orbit_camera(
    grid: &lipvol::volume::Grid,
    azimuth: f64,
    elevation: f64,
) -> Result<Camera, CliError> {
    Camera::orbit(
        grid,
        azimuth,
        elevation,
        None,
        Projection::Perspective {
            fov_deg: DEFAULT_FOV,
        },
    )
    .map_err(|e| CliError::core("camera", e))
}

/// `dda`'s frame of the same rays and look: what every record of a look is compared with
/// (untimed, uncut rays as [`dda_reference`]).
fn dda_look_reference(
    scene: &Scene,
    isos: &[f64],
    camera: &Camera,
    (width, height): (usize, usize),
    look: &Look,
    name: &str,
) -> Result<Frame, CliError> {
    let p = scene
        .prepare_set(Method::Dda, isos, &Default::default())
        .map_err(|e| CliError::core(name, e))?;
    let control = Control {
        no_culling: true,
        ..Control::default()
    };
    render::render_look(&p, camera, width, height, look, &control)
        .map_err(|e| CliError::core(name, e))
}

/// `dda`'s frame of the same rays: what every record is compared with (untimed).
pub(crate) fn dda_reference(
    scene: &Scene,
    iso: f64,
    camera: &Camera,
    (width, height): (usize, usize),
    shading: &Shading,
    name: &str,
) -> Result<Frame, CliError> {
    let p = scene
        .prepare(Method::Dda, iso)
        .map_err(|e| CliError::core(name, e))?;
    // The uncut rays: the reference shares no code with frame culling.
    let control = Control {
        no_culling: true,
        ..Control::default()
    };
    render::render(&p, camera, width, height, shading, &control)
        .map_err(|e| CliError::core(name, e))
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

pub fn run(a: BenchArgs) -> Result<(), CliError> {
    if a.suite == "interactive" {
        return crate::bench_interactive::run(&a);
    }
    let (width, height) = a.size;
    render::check_image_size(width, height).map_err(|e| CliError::core("--size", e))?;
    if a.repeat == 0 || a.views == 0 {
        return Err(CliError::input("--repeat and --views must be at least 1"));
    }
    for p in a.json.iter().chain(&a.step_histogram) {
        check_writable(p)?;
    }
    let methods: Vec<Method> = if a.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        a.methods.clone()
    };
    let variants = variants(&methods, a.culling);
    let options = lipvol::method::MethodOptions { step: a.step };
    options
        .validate()
        .map_err(|e| CliError::core("--step", e))?;
    let cases = suite(&a)?;
    if cases.is_empty() {
        return Err(CliError::input("nothing to bench: give volumes or a suite"));
    }
    let shading = Shading::default();
    let mut records = Vec::new();
    let mut histograms: Vec<(String, StepHistogram)> = Vec::new();
    println!(
        "{:<12} {:>7} {:<9} {:<17} {:>4} {:>9} {:>9} {:>9} {:>8} {:>8} {:>7} {:>7} {:>7} {:>7}",
        "volume",
        "iso",
        "look",
        "method",
        "view",
        "once ms",
        "iso ms",
        "render ms",
        "smp hit",
        "smp miss",
        "step h",
        "step m",
        "diff px",
        "diff rgb"
    );
    for (case_index, case) in cases.iter().enumerate() {
        let scenes = scenes(&case.volume, a.culling).map_err(|e| CliError::core(&case.name, e))?;
        let scene = &scenes.0;
        let grid = *scene.grid();
        let min_spacing = grid.spacing.iter().cloned().fold(f64::INFINITY, f64::min);
        for &iso in &case.isos {
            for view in 0..a.views {
                let azimuth =
                    lipvol::camera::DEFAULT_AZIMUTH + 360.0 * view as f64 / a.views as f64;
                let camera = orbit_camera(&grid, azimuth, a.elevation)?;
                for &kind in &a.looks {
                    bench_look(
                        &a,
                        &BenchPoint {
                            case,
                            first_case: case_index == 0,
                            scenes: &scenes,
                            iso,
                            view,
                            azimuth,
                            camera: &camera,
                            kind,
                            shading: &shading,
                            min_spacing,
                        },
                        &variants,
                        &options,
                        &mut records,
                        &mut histograms,
                    )?;
                }
            }
        }
    }
    if let Some(p) = &a.step_histogram {
        let series: Vec<(&str, &StepHistogram)> =
            histograms.iter().map(|(n, h)| (n.as_str(), h)).collect();
        let title = format!("Step lengths, {} (iso {})", cases[0].name, cases[0].isos[0]);
        lipvol_plot::step_histogram(p, &series, &title)
            .map_err(|e| CliError::failure(e.to_string()))?;
        lipvol_plot::step_histogram_csv(&p.with_extension("csv"), &series)
            .map_err(|e| CliError::failure(e.to_string()))?;
    }
    Ok(())
}

/// One volume, threshold, view and look of a bench run.
struct BenchPoint<'a> {
    case: &'a Case,
    first_case: bool,
    scenes: &'a (Scene, Option<Scene>),
    iso: f64,
    view: usize,
    azimuth: f64,
    camera: &'a Camera,
    kind: BenchLook,
    shading: &'a Shading,
    min_spacing: f64,
}

/// Times every configuration on one [`BenchPoint`], prints and records a row for each.
fn bench_look(
    a: &BenchArgs,
    pt: &BenchPoint<'_>,
    variants: &[Variant],
    options: &lipvol::method::MethodOptions,
    records: &mut Vec<Record>,
    histograms: &mut Vec<(String, StepHistogram)>,
) -> Result<(), CliError> {
    let (width, height) = a.size;
    let (case, camera, iso) = (pt.case, pt.camera, pt.iso);
    let scene = &pt.scenes.0;
    let grid = *scene.grid();
    let plain = pt.kind == BenchLook::Plain;
    let (isos, look) = pt.kind.build(iso, case.volume.value_range(), *pt.shading);
    // The looks beyond the first hit need the crossings query: exact methods only.
    let variants: Vec<Variant> = variants
        .iter()
        .filter(|v| plain || v.method.is_exact())
        .copied()
        .collect();
    let reference = if plain {
        dda_reference(scene, iso, camera, (width, height), pt.shading, &case.name)?
    } else {
        dda_look_reference(scene, &isos, camera, (width, height), &look, &case.name)?
    };
    let prepared: Vec<_> = variants
        .iter()
        .map(|v| {
            let s = scene_for(v, a.culling, pt.scenes);
            if plain {
                s.prepare_with(v.method, iso, options)
            } else {
                s.prepare_set(v.method, &isos, options)
            }
            .map_err(|e| CliError::core("", e))
        })
        .collect::<Result<_, _>>()?;
    // Repeats go round-robin over the methods, so that a change in the machine's load
    // during the run falls on every method alike.
    let mut times = vec![Vec::with_capacity(a.repeat); variants.len()];
    let mut frames: Vec<Option<Frame>> = vec![None; variants.len()];
    // Per-threshold work a view leaves to its first frame (`Frame::view_build_seconds`).
    let mut view_build = vec![0.0; variants.len()];
    for _ in 0..a.repeat {
        for (i, p) in prepared.iter().enumerate() {
            let f = render::render_look(p, camera, width, height, &look, &variants[i].control())
                .map_err(|e| CliError::core(&case.name, e))?;
            times[i].push(1e3 * f.render_seconds);
            view_build[i] += f.view_build_seconds;
            frames[i] = Some(f);
        }
    }
    for (i, (variant, prepared)) in variants.iter().zip(&prepared).enumerate() {
        let method = variant.method;
        let times = &times[i];
        let frame = frames[i].take().expect("repeat >= 1");
        if a.step_histogram.is_some()
            && plain
            && pt.first_case
            && pt.view == 0
            && iso == case.isos[0]
        {
            let f = render::render_look(
                prepared,
                camera,
                width,
                height,
                &look,
                &Control {
                    step_histogram: true,
                    ..variant.control()
                },
            )
            .map_err(|e| CliError::core(&case.name, e))?;
            histograms.push((variant.label(), f.steps.unwrap_or_default()));
        }
        let st = &frame.stats;
        let rec = Record {
            volume: case.name.clone(),
            dims: grid.dims,
            dtype: case.volume.dtype().name().to_string(),
            iso,
            look: pt.kind.name().to_string(),
            look_isos: isos.clone(),
            method: method.name().to_string(),
            exact: method.is_exact(),
            culling: variant.culling,
            view: pt.view,
            azimuth: pt.azimuth,
            elevation: a.elevation,
            width,
            height,
            threads: rayon::current_num_threads(),
            build_once_ms: build_once_ms(method, scene),
            build_per_iso_ms: 1e3 * (prepared.build_seconds + view_build[i]),
            render_ms: median(times),
            render_ms_all: times.clone(),
            first_image_ms: 1e3 * (prepared.build_seconds + view_build[i]) + times[0],
            rays: st.rays,
            hit_rays: st.hit_rays,
            samples_per_ray_hit: st.samples_per_ray_hit(),
            samples_per_ray_miss: st.samples_per_ray_miss(),
            avg_step_hit: st.avg_step_hit(),
            avg_step_miss: st.avg_step_miss(),
            pixels_differing_from_dda: differing_pixels(
                &frame,
                &reference,
                DEPTH_TOLERANCE_CELLS * pt.min_spacing,
            ),
            pixels_rgba_differing_from_dda: differing_rgba(&frame, &reference),
        };
        println!(
            "{:<12} {:>7} {:<9} {:<17} {:>4} {:>9.1} {:>9.1} {:>9.2} {:>8.2} {:>8.2} {:>7.2} {:>7.2} {:>7} {:>7}",
            rec.volume,
            rec.iso,
            rec.look,
            variant.label(),
            rec.view,
            rec.build_once_ms,
            rec.build_per_iso_ms,
            rec.render_ms,
            rec.samples_per_ray_hit,
            rec.samples_per_ray_miss,
            rec.avg_step_hit,
            rec.avg_step_miss,
            rec.pixels_differing_from_dda,
            rec.pixels_rgba_differing_from_dda
        );
        records.push(rec);
        if let Some(p) = &a.json {
            // Rewritten after every record, so an interrupted run keeps what it measured.
            write_json(p, records)?;
        }
    }
    Ok(())
}

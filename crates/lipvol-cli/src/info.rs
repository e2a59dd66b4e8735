//! `lipvol info`: what a volume is and what its hierarchy costs.

use clap::Args;
use serde::Serialize;

use crate::error::CliError;
use crate::input::VolumeArgs;

#[derive(Args, Debug)]
pub struct InfoArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Bins of the value histogram.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u16).range(1..=4096))]
    pub bins: u16,
    /// Also say what a render will hold: samples, hierarchy, per-threshold structures
    /// (built once for the suggested iso-value to measure them) and image buffers.
    #[arg(long)]
    pub memory: bool,
}

/// What the samples hold: counts, histogram, percentiles, suggested iso-values.
#[derive(Serialize)]
struct Values {
    samples: lipvol::values::ValueCounts,
    histogram: Option<HistogramJson>,
    percentiles: Vec<(String, f64)>,
    suggested_iso: Option<lipvol::iso::Suggestions>,
}

#[derive(Serialize)]
struct HistogramJson {
    edges: Vec<f64>,
    counts: Vec<u64>,
}

#[derive(Serialize)]
struct HierarchyJson {
    levels: usize,
    stored_levels: usize,
    hierarchy_bytes: usize,
    hierarchy_percent_of_volume: f64,
    hierarchy_build_ms: f64,
}

#[derive(Serialize)]
struct Info {
    file: String,
    format: &'static str,
    dims: [usize; 3],
    dtype: &'static str,
    spacing: [f64; 3],
    origin: [f64; 3],
    value_range: Option<[f64; 2]>,
    #[serde(flatten)]
    values: Values,
    volume_bytes: usize,
    /// Absent when NaN/Inf samples leave no hierarchy to build.
    #[serde(flatten)]
    hierarchy: Option<HierarchyJson>,
    /// The 4x4 index-to-world affine (row-major): `world = A (i, j, k, 1)`.
    affine: [[f64; 4]; 4],
    /// Whether the index axes are the world axes.
    axis_aligned: bool,
    /// The anatomical frame of the world coordinates (`RAS`, `LPS`), when the file states one.
    frame: Option<&'static str>,
    /// `[slope, intercept]` applied to the stored values, when not the identity.
    rescale: Option<[f64; 2]>,
    notes: Vec<String>,
    /// `--memory`: what a render holds.
    #[serde(skip_serializing_if = "Option::is_none")]
    memory: Option<crate::memory::Memory>,
}

fn values(v: &lipvol::AnyVolume, bins: usize) -> Values {
    let counts = lipvol::values::counts(v);
    let histogram = lipvol::values::histogram(v, bins);
    let qs = lipvol::values::REPORTED_PERCENTILES;
    let percentiles = lipvol::values::percentiles(v, &qs)
        .map(|p| qs.iter().map(|q| format!("p{q}")).zip(p).collect())
        .unwrap_or_default();
    Values {
        samples: counts,
        histogram: histogram.map(|h| HistogramJson {
            edges: h.edges(),
            counts: h.counts,
        }),
        percentiles,
        suggested_iso: lipvol::iso::Suggestions::of(v).ok(),
    }
}

/// One character per bin, height on a log scale (so that a CT's air peak leaves the
/// tissue and bone modes visible).
fn sparkline(counts: &[u64]) -> String {
    const BARS: [char; 9] = [' ', '▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let top = (1.0 + counts.iter().copied().max().unwrap_or(0) as f64).ln();
    counts
        .iter()
        .map(|&c| {
            if c == 0 {
                return BARS[0];
            }
            let level = ((1.0 + c as f64).ln() / top * 8.0).round() as usize;
            BARS[level.clamp(1, 8)]
        })
        .collect()
}

fn list(xs: &[f64]) -> String {
    xs.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn run(a: InfoArgs) -> Result<(), CliError> {
    let loaded = a.input.load_keeping_nan()?;
    let v = loaded.volume();
    let g = v.grid();
    let values = values(v, a.bins as usize);
    let mut memory = None;
    let hierarchy = if values.samples.finite == g.sample_count() as u64 {
        let (scene, _) = loaded.scene()?;
        if a.memory {
            let iso = values
                .suggested_iso
                .as_ref()
                .and_then(|s| s.auto)
                .or(values.samples.range.map(|(lo, hi)| 0.5 * (lo + hi)))
                .unwrap_or(0.0);
            memory = Some(crate::memory::measure(
                &scene,
                loaded.samples_mapped(),
                iso,
                loaded.max_memory,
            ));
        }
        let h = scene.hierarchy();
        Some(HierarchyJson {
            levels: h.level_count(),
            stored_levels: h.levels.len(),
            hierarchy_bytes: h.memory_bytes(),
            hierarchy_percent_of_volume: 100.0 * h.memory_bytes() as f64 / v.byte_size() as f64,
            hierarchy_build_ms: 1e3 * h.build_seconds,
        })
    } else {
        None
    };
    let info = Info {
        file: loaded.name.clone(),
        format: loaded.read.format,
        dims: g.dims,
        dtype: v.dtype().name(),
        spacing: g.spacing,
        origin: g.origin,
        value_range: values.samples.range.map(|(lo, hi)| [lo, hi]),
        values,
        volume_bytes: v.byte_size(),
        hierarchy,
        affine: g.affine(),
        axis_aligned: g.is_axis_aligned(),
        frame: loaded.read.frame,
        rescale: loaded.read.rescale.map(|(a, b)| [a, b]),
        notes: loaded.read.notes.clone(),
        memory,
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&info).expect("plain data")
        );
        return Ok(());
    }
    println!("file        {} ({})", info.file, info.format);
    println!(
        "dims        {} x {} x {} samples (x y z)",
        g.dims[0], g.dims[1], g.dims[2]
    );
    println!("type        {}", info.dtype);
    println!(
        "spacing     {} {} {}",
        g.spacing[0], g.spacing[1], g.spacing[2]
    );
    println!(
        "origin      {} {} {}",
        g.origin[0], g.origin[1], g.origin[2]
    );
    let vals = &info.values;
    match info.value_range {
        Some([lo, hi]) => println!("value range {lo} .. {hi}"),
        None => println!("value range none: no sample is finite"),
    }
    let c = &vals.samples;
    if c.nan + c.pos_inf + c.neg_inf > 0 {
        println!(
            "non-finite  {} NaN, {} +Inf, {} -Inf of {} samples (render with --replace-nan VALUE)",
            c.nan,
            c.pos_inf,
            c.neg_inf,
            g.sample_count()
        );
    }
    if let Some(h) = &vals.histogram {
        let (lo, hi) = (h.edges[0], h.edges[h.edges.len() - 1]);
        let line = sparkline(&h.counts);
        println!(
            "histogram   |{line}| {} bins, log scale (counts: --json)",
            h.counts.len()
        );
        let left = format!("{lo}");
        let right = format!("{hi}");
        let gap = (h.counts.len() + 2).saturating_sub(left.len() + right.len());
        println!("            {left}{}{right}", " ".repeat(gap));
    }
    if !vals.percentiles.is_empty() {
        let p: Vec<String> = vals
            .percentiles
            .iter()
            .map(|(q, x)| format!("{q} {}", seven_digits(*x)))
            .collect();
        println!("percentiles {}", p.join("  "));
    }
    if let Some(s) = &vals.suggested_iso
        && let Some(auto) = s.auto
    {
        let why = if s.valleys.is_empty() {
            "Otsu's threshold: the histogram has one main mode".to_string()
        } else {
            format!(
                "valleys {} between the modes at {}",
                list(&s.valleys),
                list(&s.modes)
            )
        };
        println!("suggested   --iso {auto} (auto); {why}");
    }
    println!("volume      {} bytes", info.volume_bytes);
    match &info.hierarchy {
        Some(h) => println!(
            "hierarchy   {} levels (cells + {} stored), {} bytes = {:.1}% of the volume, built in {:.1} ms",
            h.levels,
            h.stored_levels,
            h.hierarchy_bytes,
            h.hierarchy_percent_of_volume,
            h.hierarchy_build_ms
        ),
        None => println!("hierarchy   not built: the volume has NaN/Inf samples"),
    }
    println!(
        "affine      index (i, j, k) to world{}{}:",
        match info.frame {
            Some(f) => format!(" ({f})"),
            None => String::new(),
        },
        if info.axis_aligned {
            ""
        } else {
            ", oblique axes"
        }
    );
    for row in &info.affine[..3] {
        println!(
            "            {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            row[0], row[1], row[2], row[3]
        );
    }
    if let Some(m) = &info.memory {
        crate::memory::print(m);
    }
    if let Some([a, b]) = info.rescale {
        println!("rescale     stored values x {a} + {b} (float32 in memory)");
    }
    for n in &info.notes {
        println!("note        {n}");
    }
    Ok(())
}

/// `x` rounded to 7 significant digits and printed in its shortest form: an interpolated
/// percentile such as 12720.520000000004 reads 12720.52 (`--json` keeps every digit).
fn seven_digits(x: f64) -> String {
    format!("{x:.6e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |r| r.to_string())
}

//! Every figure is drawn into a temporary directory (or `$LIPVOL_PLOT_OUT`, to look at
//! them) and decoded again.

use std::fs::File;
use std::path::{Path, PathBuf};

use lipvol::stats::StepHistogram;
use lipvol_plot::{
    PlotError, YScale, step_histogram, step_histogram_csv, step_histogram_with, work_image,
    work_image_layout,
};

/// The output directory: `$LIPVOL_PLOT_OUT` if set (kept), else a fresh temporary one.
fn out_dir() -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("LIPVOL_PLOT_OUT") {
        Some(d) => {
            std::fs::create_dir_all(&d).unwrap();
            (None, PathBuf::from(d))
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

/// Decodes an RGBA PNG: (width, height, pixels).
fn decode(path: &Path) -> (usize, usize, Vec<[u8; 4]>) {
    let dec = png::Decoder::new(std::io::BufReader::new(File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let px = buf[..info.buffer_size()]
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

fn distinct_colours(px: &[[u8; 4]]) -> usize {
    let mut v: Vec<[u8; 4]> = px.to_vec();
    v.sort_unstable();
    v.dedup();
    v.len()
}

/// A work image like a render's: 0 outside a disc, rising towards its rim.
fn disc_work(w: usize, h: usize) -> Vec<u32> {
    let mut work = vec![0; w * h];
    for y in 0..h {
        for x in 0..w {
            let dx = (x as f64 - w as f64 / 2.0) / (w as f64 / 2.5);
            let dy = (y as f64 - h as f64 / 2.0) / (h as f64 / 2.5);
            let r2 = dx * dx + dy * dy;
            if r2 < 1.0 {
                work[y * w + x] = (4.0 + 600.0 * r2.powi(6)) as u32;
            }
        }
    }
    work
}

#[test]
fn work_image_maps_every_pixel() {
    let (_t, dir) = out_dir();
    for (w, h) in [(150usize, 100usize), (400, 300), (7, 5)] {
        let work = disc_work(w, h);
        let path = dir.join(format!("work_{w}x{h}.png"));
        work_image(&path, w, h, &work, "lipschitz+: field samples per pixel").unwrap();
        let layout = work_image_layout(w, h, &work, "lipschitz+: field samples per pixel");
        let (pw, ph, px) = decode(&path);
        assert_eq!((pw, ph), layout.size);
        assert!(pw >= w && ph >= h);
        assert_eq!(layout.data_size, (w * layout.scale, h * layout.scale));
        assert!(distinct_colours(&px) > 20);
        let (min, max) = (*work.iter().min().unwrap(), *work.iter().max().unwrap());
        // Pixel-for-pixel: every block of `scale` x `scale` holds one value's colour; the
        // darkest viridis end is the minimum, the brightest the maximum.
        let (ox, oy) = layout.data_origin;
        let s = layout.scale;
        let at = |x: usize, y: usize| px[y * pw + x];
        for y in 0..h {
            for x in 0..w {
                let c = at(ox + x * s, oy + y * s);
                for (dx, dy) in [(s - 1, 0), (0, s - 1), (s - 1, s - 1)] {
                    assert_eq!(at(ox + x * s + dx, oy + y * s + dy), c);
                }
                let v = work[y * w + x];
                if v == min {
                    assert_eq!(c, [68, 1, 84, 255], "min at ({x}, {y})");
                }
                if v == max {
                    assert_eq!(c, [254, 232, 37, 255], "max at ({x}, {y})");
                }
                // Equal values, equal colours (the left neighbour).
                if x > 0 && work[y * w + x - 1] == v {
                    assert_eq!(at(ox + (x - 1) * s, oy + y * s), c);
                }
            }
        }
    }
}

#[test]
fn work_image_degenerate_inputs() {
    let (_t, dir) = out_dir();
    // All zero: one data colour, but a figure all the same.
    let path = dir.join("work_zero.png");
    work_image(&path, 64, 48, &[0; 64 * 48], "all zero").unwrap();
    let (pw, ph, px) = decode(&path);
    assert_eq!(
        (pw, ph),
        work_image_layout(64, 48, &[0; 64 * 48], "all zero").size
    );
    assert!(distinct_colours(&px) > 2);
    // Constant non-zero.
    let path = dir.join("work_const.png");
    work_image(&path, 10, 10, &[7; 100], "constant").unwrap();
    assert!(distinct_colours(&decode(&path).2) > 2);
    // No pixels.
    let path = dir.join("work_empty.png");
    work_image(&path, 0, 0, &[], "empty").unwrap();
    let (pw, ph, px) = decode(&path);
    assert_eq!((pw, ph), work_image_layout(0, 0, &[], "empty").size);
    assert!(distinct_colours(&px) > 2);
    // Wrong length: an error naming the file, and no file.
    let path = dir.join("work_bad.png");
    let err = work_image(&path, 4, 4, &[1; 15], "bad").unwrap_err();
    assert!(matches!(err, PlotError::Data { .. }));
    assert_eq!(err.path(), path);
    assert!(err.to_string().starts_with(&path.display().to_string()));
    assert!(!path.exists());
}

#[test]
fn write_errors_name_the_file() {
    let (_t, dir) = out_dir();
    let path = dir.join("no_such_dir").join("w.png");
    let err = work_image(&path, 2, 2, &[1, 2, 3, 4], "x").unwrap_err();
    assert!(matches!(err, PlotError::Write(_)), "{err:?}");
    assert_eq!(err.path(), path);
    assert!(err.to_string().contains("no_such_dir"), "{err}");
}

/// Steps of a marching method (all near `dt`) and of a Lipschitz one (spread wide).
fn histograms() -> (StepHistogram, StepHistogram, StepHistogram) {
    let mut march = StepHistogram::default();
    let mut lip = StepHistogram::default();
    let mut sparse = StepHistogram::default();
    for i in 0..20_000u32 {
        let u = (i as f64 + 0.5) / 20_000.0;
        march.add(0.5 * (1.0 + 0.1 * (u - 0.5)));
        lip.add(0.05 * (2000.0f64).powf(u * u));
        if i % 500 == 0 {
            sparse.add(2.0 + 60.0 * u);
        }
    }
    march.add(0.0); // a zero-length step: bin 0
    (march, lip, sparse)
}

#[test]
fn step_histogram_figures() {
    let (_t, dir) = out_dir();
    let (march, lip, sparse) = histograms();
    let series = [("march", &march), ("lipschitz+", &lip), ("sparse", &sparse)];
    for (name, y) in [("log", YScale::Log), ("linear", YScale::Linear)] {
        let path = dir.join(format!("steps_{name}.png"));
        step_histogram_with(&path, &series, "Step lengths (synthetic)", y).unwrap();
        let (w, h, px) = decode(&path);
        assert_eq!((w, h), (860, 540));
        assert!(distinct_colours(&px) > 10);
    }
    // Nothing to plot: an empty plot with a note, not a panic.
    let empty = StepHistogram::default();
    for (name, s) in [
        ("steps_empty.png", vec![("none", &empty)]),
        ("steps_no_series.png", vec![]),
    ] {
        let path = dir.join(name);
        step_histogram(&path, &s, "empty").unwrap();
        let (w, h, px) = decode(&path);
        assert_eq!((w, h), (860, 540));
        assert!(distinct_colours(&px) > 2);
        let path = dir.join(name.replace(".png", "_linear.png"));
        step_histogram_with(&path, &s, "empty", YScale::Linear).unwrap();
        assert_eq!(decode(&path).0, 860);
    }
    // A histogram with the wrong number of bins.
    let bad = StepHistogram { counts: vec![1; 3] };
    let path = dir.join("steps_bad.png");
    let err = step_histogram(&path, &[("bad", &bad)], "bad").unwrap_err();
    assert!(matches!(err, PlotError::Data { .. }));
    assert_eq!(err.path(), path);
}

#[test]
fn step_histogram_table() {
    let (_t, dir) = out_dir();
    let (march, lip, _) = histograms();
    let path = dir.join("steps.csv");
    step_histogram_csv(&path, &[("march", &march), ("lipschitz, plus", &lip)]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "bin_lo_cells,bin_hi_cells,march,\"lipschitz, plus\""
    );
    assert_eq!(lines.len(), 1 + StepHistogram::BINS);
    let (mut sum_m, mut sum_l) = (0, 0);
    for (b, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 4);
        let (lo, hi) = StepHistogram::bin_range(b);
        assert_eq!(f[0].parse::<f64>().unwrap(), lo);
        assert_eq!(f[1].parse::<f64>().unwrap(), hi);
        let (m, l): (u64, u64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        assert_eq!(m, march.counts[b]);
        assert_eq!(l, lip.counts[b]);
        sum_m += m;
        sum_l += l;
    }
    assert_eq!((sum_m, sum_l), (march.total(), lip.total()));
    // No series: the bounds alone.
    step_histogram_csv(&path, &[]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 1 + StepHistogram::BINS);
    assert!(text.starts_with("bin_lo_cells,bin_hi_cells\n"));
}

#[test]
fn work_colours_span_viridis_on_the_figure_scale() {
    let c = lipvol_plot::work_colours(&[3, 3, 10, 6]);
    assert_eq!((c.min, c.max, c.log), (3, 10, false));
    assert_eq!(c.rgba.len(), 16);
    // Viridis runs from dark purple (68, 1, 84) to yellow (253, 231, 37); plotters'
    // table rounds its ends within a level or two.
    let near = |px: &[u8], want: [u8; 4]| px.iter().zip(want).all(|(&a, b)| a.abs_diff(b) <= 2);
    assert!(near(&c.rgba[0..4], [68, 1, 84, 255]), "{:?}", &c.rgba[0..4]);
    assert_eq!(&c.rgba[0..4], &c.rgba[4..8]);
    assert!(
        near(&c.rgba[8..12], [253, 231, 37, 255]),
        "{:?}",
        &c.rgba[8..12]
    );
    let mid = &c.rgba[12..16];
    assert!(mid != &c.rgba[0..4] && mid != &c.rgba[8..12]);
    // A range over 64x switches to log1p, as the figure does.
    assert!(lipvol_plot::work_colours(&[0, 100]).log);
}

//! A colour bar drawn over the right edge of a rendered image: a vertical ramp of the
//! colormap from the range's low end (bottom) to its high end (top), its two values printed
//! beside it in the embedded font, and the name of what it shows.
//!
//! The bar takes a strip at the right as wide as its labels need (at least 56 pixels, at
//! most the image), `60 %` of the height, centred; only the strip's pixels are changed
//! (made opaque), so the rest of the image, its alpha included, is left as rendered.

use std::path::Path;

use lipvol::colormap::Colormap;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{FAMILY, PlotError, draw_err, ensure_font};

/// Draws the bar of `map` over `range` into the `width x height` RGBA image; `what` names
/// the values (`"value"`, a file name). `name` is used in error messages. Returns the width
/// of the strip drawn over.
pub fn draw_colorbar(
    name: &Path,
    rgba: &mut [u8],
    (width, height): (usize, usize),
    map: Colormap,
    (lo, hi): (f64, f64),
    what: &str,
) -> Result<usize, PlotError> {
    if rgba.len() != width * height * 4 {
        return Err(crate::data_err(
            name,
            format!(
                "{} bytes is not a {width} x {height} RGBA image",
                rgba.len()
            ),
        ));
    }
    ensure_font(name)?;
    let font_px = ((height as f64) / 28.0).clamp(9.0, 16.0) as u32;
    let (title, hi_text, lo_text) = (format!("{what} ({map})"), short(hi), short(lo));
    let font = (FAMILY, font_px).into_font();
    let text_w = |t: &str| {
        font.box_size(t)
            .map(|(w, _)| w as usize)
            .unwrap_or(8 * t.len())
    };
    let bar_w = ((height as f64) * 0.04).round().clamp(6.0, 16.0) as usize;
    let labels = text_w(&hi_text).max(text_w(&lo_text)) + bar_w + 16;
    let strip = labels.max(text_w(&title) + 10).max(56).min(width);
    let x0 = width - strip;
    let mut rgb: Vec<u8> = Vec::with_capacity(strip * height * 3);
    for y in 0..height {
        for x in x0..width {
            let i = 4 * (y * width + x);
            rgb.extend_from_slice(&rgba[i..i + 3]);
        }
    }
    {
        let area =
            BitMapBackend::with_buffer(&mut rgb, (strip as u32, height as u32)).into_drawing_area();
        let bar_h = ((height as f64) * 0.6).round().max(2.0) as i32;
        let top = (height as i32 - bar_h) / 2;
        let bar_w = bar_w as i32;
        let bar_x = strip as i32 - bar_w - 4;
        // A dark panel keeps the labels readable on any background.
        let panel = RGBAColor(0, 0, 0, 0.55);
        area.draw(&Rectangle::new(
            [
                (0, top - font_px as i32 - 6),
                (strip as i32, top + bar_h + font_px as i32 + 6),
            ],
            panel.filled(),
        ))
        .map_err(|e| draw_err(name, e))?;
        for row in 0..bar_h {
            let x = 1.0 - row as f64 / (bar_h - 1).max(1) as f64;
            let c = map.at(x).map(|v| (v * 255.0).round() as u8);
            area.draw(&Rectangle::new(
                [(bar_x, top + row), (bar_x + bar_w, top + row + 1)],
                RGBColor(c[0], c[1], c[2]).filled(),
            ))
            .map_err(|e| draw_err(name, e))?;
        }
        let style = (FAMILY, font_px).into_font().color(&WHITE);
        let right = style.pos(Pos::new(HPos::Right, VPos::Center));
        let label_x = bar_x - 4;
        area.draw_text(&hi_text, &right, (label_x, top))
            .map_err(|e| draw_err(name, e))?;
        area.draw_text(&lo_text, &right, (label_x, top + bar_h))
            .map_err(|e| draw_err(name, e))?;
        let above = style.pos(Pos::new(HPos::Right, VPos::Bottom));
        area.draw_text(&title, &above, (strip as i32 - 4, top - 4))
            .map_err(|e| draw_err(name, e))?;
        area.present().map_err(|e| draw_err(name, e))?;
    }
    for y in 0..height {
        for (k, x) in (x0..width).enumerate() {
            let i = 4 * (y * width + x);
            let j = 3 * (y * strip + k);
            if rgba[i..i + 3] != rgb[j..j + 3] {
                rgba[i..i + 3].copy_from_slice(&rgb[j..j + 3]);
                rgba[i + 3] = 255;
            }
        }
    }
    Ok(strip)
}

/// A range end as a short label: 4 significant digits.
fn short(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_the_ramp_in_the_strip_only() {
        let (w, h) = (200, 120);
        let mut img = vec![0u8; w * h * 4];
        for p in img.chunks_exact_mut(4) {
            p.copy_from_slice(&[10, 20, 30, 0]);
        }
        let strip = draw_colorbar(
            Path::new("test"),
            &mut img,
            (w, h),
            Colormap::Viridis,
            (0.0, 255.0),
            "value",
        )
        .unwrap();
        assert!((56..w).contains(&strip));
        // Left of the strip: untouched, alpha included.
        for y in 0..h {
            for x in 0..w - strip {
                assert_eq!(&img[4 * (y * w + x)..4 * (y * w + x) + 4], &[10, 20, 30, 0]);
            }
        }
        // The bar's top row is the map's high end, its bottom row the low end.
        let bar_h = 72;
        let top = (h - bar_h) / 2;
        let bar_w = 6;
        let x = w - 4 - bar_w / 2;
        let px = |y: usize| &img[4 * (y * w + x)..4 * (y * w + x) + 3];
        let to8 = |c: [f64; 3]| c.map(|v| (v * 255.0).round() as u8);
        assert_eq!(px(top), to8(Colormap::Viridis.at(1.0)));
        assert_eq!(px(top + bar_h - 1), to8(Colormap::Viridis.at(0.0)));
        assert_eq!(short(255.0), "255");
        assert_eq!(short(0.5), "0.5");
        assert_eq!(short(1e6), "1.000e6");
    }
}

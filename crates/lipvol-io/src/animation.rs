//! Animations: RGBA frames of one size written as an animated PNG (APNG, the `png` crate's
//! `acTL`/`fcTL` support) or a GIF (the `gif` crate; each frame quantised to 256 colours by
//! NeuQuant), looping forever, each frame shown for `delay_ms`; written atomically.
//!
//! GIF stores delays in hundredths of a second (rounded here, at least 1) and has no
//! partial transparency: a pixel is opaque or, where its alpha is 0, transparent.

use std::io;
use std::path::Path;

use crate::atomic::write_atomically;
use crate::error::IoError;

/// The container of an animation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimationFormat {
    Apng,
    Gif,
}

/// Writes `frames` (each `width x height` RGBA, row 0 at the top) as one animation.
pub fn write_animation(
    path: impl AsRef<Path>,
    format: AnimationFormat,
    (width, height): (usize, usize),
    frames: &[Vec<u8>],
    delay_ms: u32,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let bad = |problem: String| IoError::Format {
        path: path.to_path_buf(),
        problem,
    };
    if frames.is_empty() {
        return Err(bad("an animation needs at least one frame".into()));
    }
    if let Some(i) = frames.iter().position(|f| f.len() != width * height * 4) {
        return Err(bad(format!(
            "frame {i} is not {width} x {height} RGBA ({} bytes)",
            frames[i].len()
        )));
    }
    match format {
        AnimationFormat::Apng => {
            let (w, h) = (
                u32::try_from(width).map_err(|_| bad("image too wide".into()))?,
                u32::try_from(height).map_err(|_| bad("image too tall".into()))?,
            );
            let delay = u16::try_from(delay_ms).unwrap_or(u16::MAX);
            write_atomically(path, |out| {
                let mut enc = png::Encoder::new(out, w, h);
                enc.set_color(png::ColorType::Rgba);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_compression(png::Compression::Fast);
                enc.set_animated(frames.len() as u32, 0)
                    .map_err(io::Error::other)?;
                enc.set_frame_delay(delay, 1000).map_err(io::Error::other)?;
                let mut writer = enc.write_header().map_err(io::Error::other)?;
                for f in frames {
                    writer.write_image_data(f).map_err(io::Error::other)?;
                }
                writer.finish().map_err(io::Error::other)
            })
        }
        AnimationFormat::Gif => {
            let too_big = || {
                bad(format!(
                    "GIF images are at most 65535 x 65535, not {width} x {height}"
                ))
            };
            let (w, h) = (
                u16::try_from(width).map_err(|_| too_big())?,
                u16::try_from(height).map_err(|_| too_big())?,
            );
            let delay_cs = ((delay_ms as f64 / 10.0).round() as u16).max(1);
            write_atomically(path, |out| {
                let mut enc = gif::Encoder::new(out, w, h, &[]).map_err(io::Error::other)?;
                enc.set_repeat(gif::Repeat::Infinite)
                    .map_err(io::Error::other)?;
                for f in frames {
                    let mut rgba = f.clone();
                    // Speed 10: NeuQuant's usual balance of time and quality.
                    let mut frame = gif::Frame::from_rgba_speed(w, h, &mut rgba, 10);
                    frame.delay = delay_cs;
                    enc.write_frame(&frame).map_err(io::Error::other)?;
                }
                Ok(())
            })
        }
    }
}

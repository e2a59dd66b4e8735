//! Picture output whose format follows the file's extension: PNG (lossless 8-bit RGBA) or
//! JPEG (baseline, 8-bit RGB, quality [`JPEG_QUALITY`]); every write is atomic.
//!
//! Every front-end that writes a picture (the CLI's `-o`, `--work-image` and
//! `--step-histogram`, the figures, Python's `RenderResult.save`) asks [`ImageFormat::
//! from_path`] before any work is done, so an unknown extension is refused with the list
//! of choices instead of a file whose name lies about its content.
//!
//! JPEG has no alpha channel: the colour channels are written as they are and the alpha
//! is dropped (a transparent background comes out as its RGB colour, black by default).
//! The encoder is `jpeg-encoder` (pure Rust, no dependencies, the viewer's frame
//! encoder), chosen over the `image` crate, which would bring colour-management crates
//! for two formats we can write directly.

use std::io;
use std::path::Path;

use crate::atomic::write_atomically;
use crate::error::IoError;
use crate::png_image::write_png_rgba;

/// JPEG quality of written pictures (1-100): high enough that the shading's gradients
/// show no blocks (a 512^2 lobster is about 60 KB, against about 200 KB as PNG).
pub const JPEG_QUALITY: u8 = 90;

/// A picture format lipvol writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Jpeg,
}

impl ImageFormat {
    /// Every format with the extensions (lowercase, without the dot) that name it.
    pub const ALL: [(ImageFormat, &'static [&'static str]); 2] = [
        (ImageFormat::Png, &["png"]),
        (ImageFormat::Jpeg, &["jpg", "jpeg"]),
    ];

    /// The choices as a message lists them: `.png, .jpg or .jpeg`.
    pub fn choices() -> String {
        let all: Vec<String> = Self::ALL
            .iter()
            .flat_map(|(_, exts)| exts.iter().map(|e| format!(".{e}")))
            .collect();
        match all.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => all.join(""),
        }
    }

    /// The format the extension of `path` names (case-insensitive), or the problem (without
    /// the path) saying which extensions are possible.
    pub fn from_path(path: &Path) -> Result<ImageFormat, String> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        Self::ALL
            .iter()
            .find(|(_, exts)| exts.contains(&ext.as_str()))
            .map(|(f, _)| *f)
            .ok_or_else(|| {
                let found = if ext.is_empty() {
                    "no extension".to_string()
                } else {
                    format!("extension .{ext}")
                };
                format!(
                    "{found} names no picture format lipvol writes: name it {}",
                    Self::choices()
                )
            })
    }

    pub fn name(self) -> &'static str {
        match self {
            ImageFormat::Png => "PNG",
            ImageFormat::Jpeg => "JPEG",
        }
    }
}

/// Writes a row-major RGBA image (row 0 at the top) in the format its extension names
/// (see [`ImageFormat::from_path`]; an unknown extension is an [`IoError::Format`]).
pub fn write_image_rgba(
    path: impl AsRef<Path>,
    width: usize,
    height: usize,
    rgba: &[u8],
) -> Result<(), IoError> {
    let path = path.as_ref();
    let format = ImageFormat::from_path(path).map_err(|problem| IoError::Format {
        path: path.to_path_buf(),
        problem,
    })?;
    match format {
        ImageFormat::Png => write_png_rgba(path, width, height, rgba),
        ImageFormat::Jpeg => write_jpeg_rgba(path, width, height, rgba),
    }
}

/// Writes an RGBA image as a baseline JPEG of quality [`JPEG_QUALITY`], alpha dropped.
pub fn write_jpeg_rgba(
    path: impl AsRef<Path>,
    width: usize,
    height: usize,
    rgba: &[u8],
) -> Result<(), IoError> {
    let path = path.as_ref();
    let bytes =
        encode_jpeg_rgba(width, height, rgba, JPEG_QUALITY).map_err(|problem| IoError::Format {
            path: path.to_path_buf(),
            problem,
        })?;
    write_atomically(path, |w| io::Write::write_all(w, &bytes))
}

/// Encodes an RGBA image as JPEG bytes (alpha dropped); JPEG sides are at most 65535.
pub fn encode_jpeg_rgba(
    width: usize,
    height: usize,
    rgba: &[u8],
    quality: u8,
) -> Result<Vec<u8>, String> {
    if rgba.len() != width * height * 4 || width == 0 || height == 0 {
        return Err(format!(
            "image of {width} x {height} pixels needs {} bytes of RGBA, got {}",
            width * height * 4,
            rgba.len()
        ));
    }
    let side = |n: usize| {
        u16::try_from(n).map_err(|_| format!("a JPEG side is at most 65535 pixels, got {n}"))
    };
    let (w, h) = (side(width)?, side(height)?);
    let mut out = Vec::new();
    jpeg_encoder::Encoder::new(&mut out, quality)
        .encode(rgba, w, h, jpeg_encoder::ColorType::Rgba)
        .map_err(|e| format!("cannot encode JPEG: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_from_extensions() {
        let f = |p: &str| ImageFormat::from_path(Path::new(p));
        assert_eq!(f("a.png"), Ok(ImageFormat::Png));
        assert_eq!(f("a.PNG"), Ok(ImageFormat::Png));
        assert_eq!(f("d/a.b.jpg"), Ok(ImageFormat::Jpeg));
        assert_eq!(f("a.JPEG"), Ok(ImageFormat::Jpeg));
        let e = f("out.bmp").unwrap_err();
        assert_eq!(
            e,
            "extension .bmp names no picture format lipvol writes: name it .png, .jpg or .jpeg"
        );
        assert!(f("out").unwrap_err().contains("no extension"));
    }
}

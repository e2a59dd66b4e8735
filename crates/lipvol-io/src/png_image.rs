//! PNG output: 8-bit RGBA images, written atomically.

use std::io;
use std::path::Path;

use crate::atomic::write_atomically;
use crate::error::IoError;

/// Writes a row-major RGBA image (row 0 at the top) as an 8-bit RGBA PNG.
pub fn write_png_rgba(
    path: impl AsRef<Path>,
    width: usize,
    height: usize,
    rgba: &[u8],
) -> Result<(), IoError> {
    let path = path.as_ref();
    if rgba.len() != width * height * 4 || width == 0 || height == 0 {
        return Err(IoError::Format {
            path: path.to_path_buf(),
            problem: format!(
                "image of {width} x {height} pixels needs {} bytes of RGBA, got {}",
                width * height * 4,
                rgba.len()
            ),
        });
    }
    let (w, h) = (
        u32::try_from(width).map_err(|_| too_big(path))?,
        u32::try_from(height).map_err(|_| too_big(path))?,
    );
    write_atomically(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        // The specialised fast deflate: several times quicker than the default, files about as small.
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(io::Error::other)?;
        writer.write_image_data(rgba).map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    })
}

/// Encodes an RGBA image as PNG bytes in memory (for notebooks and previews).
pub fn encode_png_rgba(width: usize, height: usize, rgba: &[u8]) -> Result<Vec<u8>, String> {
    let (w, h) = (
        u32::try_from(width).map_err(|e| e.to_string())?,
        u32::try_from(height).map_err(|e| e.to_string())?,
    );
    if rgba.len() != width * height * 4 {
        return Err(format!(
            "image of {width} x {height} pixels needs {} bytes of RGBA",
            width * height * 4
        ));
    }
    let mut buf = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut buf, w, h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        // The specialised fast deflate: several times quicker than the default, files about as small.
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgba).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(buf)
}

fn too_big(path: &Path) -> IoError {
    IoError::Format {
        path: path.to_path_buf(),
        problem: "image too large for PNG".into(),
    }
}

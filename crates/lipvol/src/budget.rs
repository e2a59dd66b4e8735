//! Memory budgets (the CLI's `--max-memory`, Python's `max_memory=`): what a build or a
//! render will hold, part by part, checked before anything large is allocated.
//!
//! What counts: samples held in memory — not mapped ones, whose pages are page cache the
//! system evicts under pressure; the hierarchy (while it is built, the peak
//! [`Hierarchy::planned_memory`] gives, which is known before the build starts); a render's
//! image buffers ([`RENDER_BYTES_PER_PIXEL`]); a trace's rays and distances; a prepared
//! threshold's maps; and the cache of leap maps, which is given what is left
//! ([`Scene::cap_leap_cache`]; the map in use is always kept). What does not: the process
//! itself (code, thread stacks) and per-tile scratch, a few MiB in all.

use crate::hierarchy::Hierarchy;
use crate::method::Method;
use crate::scene::{Prepared, Scene};
use crate::volume::AnyVolume;

/// Bytes per pixel a render holds at its peak: RGBA, depth and work, per tile and in the
/// assembled frame (`render.rs`).
pub const RENDER_BYTES_PER_PIXEL: u64 = 24;

/// A limit on the bytes held at once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryBudget {
    pub limit_bytes: u64,
    /// Whether the samples are mapped from their file (then they do not count).
    pub samples_mapped: bool,
}

/// Why something does not fit: every part, and the limit.
#[derive(Clone, Debug, PartialEq)]
pub struct OverBudget {
    pub parts: Vec<(&'static str, u64)>,
    pub limit_bytes: u64,
}

impl OverBudget {
    /// "needs about 8.2 MiB (samples 5.2 MiB, hierarchy build 2.9 MiB), more than
    /// `limit_name` 8.0 MiB".
    pub fn describe(&self, limit_name: &str) -> String {
        let mib = |b: u64| format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64);
        let need: u64 = self.parts.iter().map(|p| p.1).sum();
        let listed: Vec<String> = self
            .parts
            .iter()
            .filter(|p| p.1 > 0)
            .map(|(what, b)| format!("{what} {}", mib(*b)))
            .collect();
        format!(
            "needs about {} ({}), more than {limit_name} {}",
            mib(need),
            listed.join(", "),
            mib(self.limit_bytes)
        )
    }
}

impl MemoryBudget {
    fn check(&self, parts: Vec<(&'static str, u64)>) -> Result<u64, OverBudget> {
        let need: u64 = parts.iter().map(|p| p.1).sum();
        if need <= self.limit_bytes {
            Ok(self.limit_bytes - need)
        } else {
            Err(OverBudget {
                parts,
                limit_bytes: self.limit_bytes,
            })
        }
    }

    fn samples(&self, volume: &AnyVolume) -> u64 {
        if self.samples_mapped {
            0
        } else {
            volume.byte_size() as u64
        }
    }

    /// Checks, before a scene is made, that the samples and the hierarchy fit: its build's
    /// peak, or (`loaded`) the stored levels of a saved index.
    pub fn check_scene(&self, volume: &AnyVolume, loaded: bool) -> Result<(), OverBudget> {
        let planned = Hierarchy::planned_memory(volume.grid().cell_dims(), volume.dtype());
        let hierarchy = if loaded {
            ("hierarchy", planned.stored_bytes)
        } else {
            ("hierarchy build", planned.build_peak_bytes)
        };
        self.check(vec![("samples", self.samples(volume)), hierarchy])
            .map(|_| ())
    }

    /// What a render of `width x height` holds besides per-threshold structures.
    fn render_parts(&self, scene: &Scene, size: (usize, usize)) -> Vec<(&'static str, u64)> {
        self.scene_parts(scene, &[image_part(size)])
    }

    /// The scene's parts (samples, hierarchy) and `extra`.
    fn scene_parts(
        &self,
        scene: &Scene,
        extra: &[(&'static str, u64)],
    ) -> Vec<(&'static str, u64)> {
        let mut parts = vec![
            ("samples", self.samples(scene.volume())),
            ("hierarchy", scene.hierarchy().memory_bytes() as u64),
        ];
        parts.extend_from_slice(extra);
        parts
    }

    /// Checks that `extra` (named parts such as a batch of rays and their results) fits
    /// beside the scene's samples and hierarchy; returns the bytes left.
    pub fn check_with(
        &self,
        scene: &Scene,
        extra: &[(&'static str, u64)],
    ) -> Result<u64, OverBudget> {
        self.check(self.scene_parts(scene, extra))
    }

    /// Checks that a render of `width x height` fits beside the scene's samples and
    /// hierarchy; returns the bytes left (for the cache of leap maps).
    pub fn check_render(&self, scene: &Scene, size: (usize, usize)) -> Result<u64, OverBudget> {
        self.check(self.render_parts(scene, size))
    }

    /// Checks, once a threshold is prepared (its per-threshold structures built, no ray
    /// cast yet), that they fit beside the scene's samples and hierarchy and `extra` (a
    /// render's [`image_part`], a trace's rays and distances): `lipschitz+`'s cached leap
    /// maps as held now, `distance`'s map of one byte per cell, `levoy`'s occupancy bits
    /// (a bit per cell and a seventh more for the upper levels).
    pub fn check_prepared(
        &self,
        scene: &Scene,
        extra: &[(&'static str, u64)],
        prepared: &Prepared<'_>,
    ) -> Result<(), OverBudget> {
        let mut parts = self.scene_parts(scene, extra);
        parts.extend(prepared_parts(scene, prepared));
        self.check(parts).map(|_| ())
    }

    /// [`MemoryBudget::check_render`], then caps the scene's cache of leap maps at what is
    /// left.
    pub fn fit_render(&self, scene: &mut Scene, size: (usize, usize)) -> Result<(), OverBudget> {
        let left = self.check_render(scene, size)?;
        scene.cap_leap_cache(usize::try_from(left).unwrap_or(usize::MAX));
        Ok(())
    }
}

/// A render's image buffers, `width x height` pixels of [`RENDER_BYTES_PER_PIXEL`].
pub fn image_part((width, height): (usize, usize)) -> (&'static str, u64) {
    let bytes = (width as u64)
        .saturating_mul(height as u64)
        .saturating_mul(RENDER_BYTES_PER_PIXEL);
    ("image buffers", bytes)
}

/// The per-threshold structures a preparation holds, named for [`OverBudget::describe`].
fn prepared_parts(scene: &Scene, prepared: &Prepared<'_>) -> Option<(&'static str, u64)> {
    let (name, bytes) = match prepared.method {
        // With the newest map's reserved octants, built by the rays that follow.
        Method::LipschitzPlus => ("leap maps", scene.leap_cache_counted_bytes()),
        Method::Distance => ("distance map", prepared.held_bytes()),
        Method::Levoy => ("occupancy bits", prepared.held_bytes()),
        _ => return None,
    };
    Some((name, bytes as u64))
}

/// Parses a memory size: a whole number of bytes, or a number with a binary unit
/// (`K`, `M`, `G`, `T`, with or without `iB`/`B`: `512M` is 512 MiB, `1.5G` 1.5 GiB).
pub fn parse_memory_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let digits = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(digits);
    let shift = match unit.trim().to_ascii_uppercase().as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        "T" | "TB" | "TIB" => 40,
        _ => {
            return Err(format!(
                "'{s}' is not a memory size (use bytes, or a number with K, M, G or T: 512M, 4G)"
            ));
        }
    };
    let n: f64 = number
        .parse()
        .map_err(|_| format!("'{s}' is not a memory size (use e.g. 512M or 4G)"))?;
    let bytes = n * (1u64 << shift) as f64;
    if !(bytes >= 1.0 && bytes < 2f64.powi(63)) {
        return Err(format!(
            "'{s}' is not a usable memory size (at least 1 byte)"
        ));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_memory_sizes() {
        assert_eq!(parse_memory_size("4096"), Ok(4096));
        assert_eq!(parse_memory_size("512M"), Ok(512 << 20));
        assert_eq!(parse_memory_size("512MiB"), Ok(512 << 20));
        assert_eq!(parse_memory_size("1.5g"), Ok(3 << 29));
        assert_eq!(parse_memory_size(" 2 GB "), Ok(2 << 30));
        for bad in ["", "M", "-1G", "0", "0.1", "4Q", "1e3", "12 apples"] {
            assert!(parse_memory_size(bad).is_err(), "{bad}");
        }
    }
}

//! Choosing an iso-value: how a front-end's `--iso` is spelled ([`IsoSpec`]), the
//! suggested values ([`suggest`]), and what to tell a user whose surface was not hit
//! ([`miss_message`]). The CLI, Python and the viewer call these so that `p99`, `auto`
//! and the messages mean the same everywhere.
//!
//! Suggestions are the boundaries between the main modes of the histogram, as a CT's air,
//! soft tissue and bone are told apart:
//!
//! 1. the finite samples go into [`SUGGEST_BINS`] equal bins, smoothed by a Gaussian of
//!    [`SMOOTH_SIGMA`] bins. Integer data with at most that many distinct values gets one
//!    bin per value instead ([`crate::values::integer_levels`]), and other integer data
//!    bins of a whole number of its value step ([`crate::values::value_step`]): data
//!    stored in coarse steps would otherwise show empty bins between its levels, false
//!    valleys;
//! 2. every local maximum of the smoothed counts is a mode and the lowest point between
//!    two neighbouring modes their valley;
//! 3. modes are merged while some valley is shallow (its height above half the lower of
//!    its two peaks) or some mode holds under [`MIN_MODE_MASS`] of the samples: the
//!    shallowest valley goes first, then the lightest mode joins its neighbour across the
//!    higher valley;
//! 4. each remaining valley's bin centre, rounded to four significant digits of the data
//!    range, is a suggestion.
//!
//! `auto` is the suggestion nearest to Otsu's threshold (the split of the histogram into two
//! classes of largest between-class variance): of the several boundaries, the one that
//! divides the data most. Without any valley (one mode), `auto` is Otsu's threshold.

use std::fmt;

use crate::values::{self, Histogram};
use crate::volume::AnyVolume;

/// Bins of the histogram the suggestions are read from.
pub const SUGGEST_BINS: usize = 256;
/// Standard deviation of the smoothing, in bins.
pub const SMOOTH_SIGMA: f64 = 2.0;
/// Smallest share of the samples a mode must hold to count.
pub const MIN_MODE_MASS: f64 = 0.01;
/// A valley separates two modes only when it is at most this fraction of the lower peak.
pub const MAX_VALLEY_RATIO: f64 = 0.5;

/// An iso-value as a user writes it: a number, a percentile of the samples (`p99`,
/// `p2.5`), or `auto` (the suggestion).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IsoSpec {
    Value(f64),
    Percentile(f64),
    Auto,
}

/// The forms [`IsoSpec::parse`] accepts, for help texts and errors.
pub const ISO_FORMS: &str = "a number, pN for the N-th percentile of the samples (p99, p2.5) or auto (the suggested iso-value)";

impl IsoSpec {
    pub fn parse(s: &str) -> Result<IsoSpec, String> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(IsoSpec::Auto);
        }
        if let Some(p) = t.strip_prefix(['p', 'P']) {
            return match p.parse::<f64>() {
                Ok(q) if (0.0..=100.0).contains(&q) => Ok(IsoSpec::Percentile(q)),
                _ => Err(format!(
                    "'{s}' is not a percentile: pN needs 0 <= N <= 100 (p99, p2.5)"
                )),
            };
        }
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(IsoSpec::Value(v)),
            Ok(_) => Err(format!("'{s}' is not a finite number")),
            Err(_) if t.ends_with('%') => Err(format!(
                "'{s}' is ambiguous: write p{} for that percentile of the samples, or the value itself",
                t.trim_end_matches('%')
            )),
            Err(_) => Err(format!("'{s}' is not an iso-value: use {ISO_FORMS}")),
        }
    }

    /// The value this spec names for `volume`. Percentiles and `auto` read the samples
    /// (one pass or a few); a plain value is returned as is.
    pub fn resolve(&self, volume: &AnyVolume) -> Result<f64, String> {
        match *self {
            IsoSpec::Value(v) => Ok(v),
            IsoSpec::Percentile(q) => values::percentiles(volume, &[q])
                .map(|p| p[0])
                .ok_or_else(|| "no sample is finite, so there is no percentile".to_string()),
            IsoSpec::Auto => Suggestions::of(volume)?
                .auto
                .ok_or_else(|| "the volume is constant: no iso-value separates it".into()),
        }
    }

    /// Whether resolving reads the samples (and so is worth printing).
    pub fn is_derived(&self) -> bool {
        !matches!(self, IsoSpec::Value(_))
    }
}

impl fmt::Display for IsoSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IsoSpec::Value(v) => write!(f, "{v}"),
            IsoSpec::Percentile(q) => write!(f, "p{q}"),
            IsoSpec::Auto => f.write_str("auto"),
        }
    }
}

/// Suggested iso-values of a volume (see the module notes for the method).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Suggestions {
    /// The valleys between the main modes, ascending.
    pub valleys: Vec<f64>,
    /// The centres of the main modes, ascending.
    pub modes: Vec<f64>,
    /// Otsu's threshold, rounded like the valleys.
    pub otsu: Option<f64>,
    /// What `auto` resolves to; `None` for a constant volume.
    pub auto: Option<f64>,
}

impl Suggestions {
    pub fn of(volume: &AnyVolume) -> Result<Suggestions, String> {
        let (lo, hi) = values::counts(volume)
            .range
            .ok_or_else(|| "no sample is finite, so there is nothing to suggest".to_string())?;
        if let Some(levels) = values::integer_levels(volume, SUGGEST_BINS) {
            // Few distinct values (data stored in coarse steps): one bin per value, so
            // that no empty bins between the values make false valleys.
            let counts: Vec<u64> = levels.iter().map(|l| l.1).collect();
            let value = |i: usize| levels[i].0;
            let between = |i: usize| 0.5 * (levels[i].0 + levels[(i + 1).min(levels.len() - 1)].0);
            return Ok(Suggestions::from_counts(&counts, value, between, hi - lo));
        }
        // Integer data in whole steps: bins of a whole number of steps, for the same reason.
        let h = match values::value_step(volume) {
            Some(q) => {
                let levels = ((hi - lo) / q).round() as usize + 1;
                let per_bin = levels.div_ceil(SUGGEST_BINS);
                let bins = levels.div_ceil(per_bin);
                let start = lo - 0.5 * q;
                values::histogram_over(volume, start, start + (bins * per_bin) as f64 * q, bins)
            }
            None => values::histogram_over(volume, lo, hi, SUGGEST_BINS),
        };
        Ok(Suggestions::from_histogram(&h))
    }

    /// The suggestions read from a histogram of the samples.
    pub fn from_histogram(h: &Histogram) -> Suggestions {
        Suggestions::from_counts(&h.counts, |i| h.centre(i), |i| h.edge(i + 1), h.hi - h.lo)
    }

    /// The suggestions from ordered bin counts, with `value(i)` the value bin `i` stands
    /// for, `between(i)` the boundary above it, and `width` the data's range.
    fn from_counts(
        counts: &[u64],
        value: impl Fn(usize) -> f64,
        between: impl Fn(usize) -> f64,
        width: f64,
    ) -> Suggestions {
        let total: u64 = counts.iter().sum();
        let constant = counts.iter().filter(|&&c| c > 0).count() <= 1;
        if total == 0 || constant {
            return Suggestions {
                valleys: vec![],
                modes: vec![],
                otsu: None,
                auto: None,
            };
        }
        let s = smooth(counts, SMOOTH_SIGMA);
        let (peaks, valleys) = main_modes(&s, counts);
        let quantum = nice_quantum(width);
        let round = |x: f64| (x / quantum).round() * quantum;
        let valleys: Vec<f64> = valleys.iter().map(|&v| round(value(v))).collect();
        let otsu = otsu_bin(counts).map(|b| round(between(b)));
        let auto = match otsu {
            Some(t) if !valleys.is_empty() => valleys
                .iter()
                .copied()
                .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs())),
            other => other,
        };
        Suggestions {
            valleys,
            modes: peaks.iter().map(|&p| round(value(p))).collect(),
            otsu,
            auto,
        }
    }
}

/// A power of ten giving about four significant digits over a range of width `w`.
fn nice_quantum(w: f64) -> f64 {
    if w > 0.0 && w.is_finite() {
        10f64.powi(w.log10().floor() as i32 - 3)
    } else {
        1.0
    }
}

fn smooth(counts: &[u64], sigma: f64) -> Vec<f64> {
    let r = (3.0 * sigma).ceil() as isize;
    let kernel: Vec<f64> = (-r..=r)
        .map(|d| (-0.5 * (d as f64 / sigma).powi(2)).exp())
        .collect();
    let n = counts.len() as isize;
    (0..n)
        .map(|i| {
            let (mut acc, mut wsum) = (0.0, 0.0);
            for (k, w) in (-r..=r).zip(&kernel) {
                let j = i + k;
                if (0..n).contains(&j) {
                    acc += w * counts[j as usize] as f64;
                    wsum += w;
                }
            }
            acc / wsum
        })
        .collect()
}

/// Indices of the main modes of smoothed counts `s` and of the valleys between them.
fn main_modes(s: &[f64], counts: &[u64]) -> (Vec<usize>, Vec<usize>) {
    let n = s.len();
    let mut peaks: Vec<usize> = (0..n)
        .filter(|&i| s[i] > 0.0 && (i == 0 || s[i] > s[i - 1]) && (i + 1 == n || s[i] >= s[i + 1]))
        .collect();
    let total: u64 = counts.iter().sum();
    loop {
        let valleys: Vec<usize> = peaks
            .windows(2)
            .map(|w| {
                (w[0] + 1..w[1])
                    .min_by(|&a, &b| s[a].total_cmp(&s[b]))
                    .unwrap_or(w[0])
            })
            .collect();
        if valleys.is_empty() {
            return (peaks, valleys);
        }
        // The shallowest valley, relative to the lower of its peaks.
        let ratio = |j: usize| s[valleys[j]] / s[peaks[j]].min(s[peaks[j + 1]]);
        let shallowest = (0..valleys.len())
            .max_by(|&a, &b| ratio(a).total_cmp(&ratio(b)))
            .expect("non-empty");
        if ratio(shallowest) > MAX_VALLEY_RATIO {
            let j = shallowest;
            let lower = if s[peaks[j]] < s[peaks[j + 1]] {
                j
            } else {
                j + 1
            };
            peaks.remove(lower);
            continue;
        }
        // The lightest mode: its samples between its valleys.
        let mass = |p: usize| -> u64 {
            let from = if p == 0 { 0 } else { valleys[p - 1] };
            let to = if p == peaks.len() - 1 { n } else { valleys[p] };
            counts[from..to].iter().sum()
        };
        let lightest = (0..peaks.len()).min_by_key(|&p| mass(p)).expect("peaks");
        if (mass(lightest) as f64) < MIN_MODE_MASS * total as f64 {
            peaks.remove(lightest);
            continue;
        }
        return (peaks, valleys);
    }
}

/// Otsu's threshold: the last bin of the lower class maximising the between-class
/// variance `w0 w1 (m0 - m1)^2`.
fn otsu_bin(counts: &[u64]) -> Option<usize> {
    let total: f64 = counts.iter().map(|&c| c as f64).sum();
    let sum_all: f64 = counts
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum();
    let (mut w0, mut sum0) = (0.0, 0.0);
    let mut best: Option<(f64, usize)> = None;
    for (i, &c) in counts.iter().enumerate().take(counts.len() - 1) {
        w0 += c as f64;
        sum0 += i as f64 * c as f64;
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let d = sum0 / w0 - (sum_all - sum0) / w1;
        let between = w0 * w1 * d * d;
        if best.is_none_or(|(b, _)| between > b) {
            best = Some((between, i));
        }
    }
    best.map(|(_, i)| i)
}

/// What to say when no ray hit the surface `f = iso` of data spanning `range`.
pub fn miss_message(iso: f64, range: Option<(f64, f64)>) -> String {
    match range {
        None => format!("no ray hit the surface at iso {iso}: the volume has no finite sample"),
        Some((lo, hi)) if iso < lo || iso > hi => format!(
            "no ray hit the surface at iso {iso}: the data range is {lo} .. {hi} and the iso-value is {} it, so there is no surface; try a value inside it, a percentile (p99) or auto",
            if iso < lo { "below" } else { "above" }
        ),
        Some((lo, hi)) => format!(
            "no ray hit the surface at iso {iso} (the data range is {lo} .. {hi}): the surface lies outside the view; try another camera"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hist(counts: Vec<u64>) -> Histogram {
        let n = counts.len();
        Histogram {
            lo: 0.0,
            hi: n as f64,
            counts,
        }
    }

    /// Two well-separated Gaussian bumps: one valley, between them.
    #[test]
    fn two_modes_give_the_valley_between() {
        let counts: Vec<u64> = (0..256)
            .map(|i| {
                let g = |m: f64, s: f64, a: f64| a * (-0.5 * ((i as f64 - m) / s).powi(2)).exp();
                (g(60.0, 10.0, 1000.0) + g(180.0, 15.0, 400.0)) as u64
            })
            .collect();
        let s = Suggestions::from_histogram(&hist(counts));
        assert_eq!(s.modes.len(), 2, "{s:?}");
        assert_eq!(s.valleys.len(), 1);
        let v = s.valleys[0];
        assert!(v > 100.0 && v < 140.0, "{v}");
        assert_eq!(s.auto, Some(v));
    }

    /// Noise on one bump makes no spurious modes; Otsu stands in for the missing valley.
    #[test]
    fn one_noisy_mode_falls_back_to_otsu() {
        let counts: Vec<u64> = (0..256)
            .map(|i| {
                let base = 1000.0 * (-0.5 * ((i as f64 - 128.0) / 30.0).powi(2)).exp();
                (base + if i % 2 == 0 { 15.0 } else { 0.0 }) as u64
            })
            .collect();
        let s = Suggestions::from_histogram(&hist(counts));
        assert!(s.valleys.is_empty(), "{s:?}");
        assert_eq!(s.auto, s.otsu);
        let t = s.otsu.expect("two classes");
        assert!((t - 128.0).abs() < 10.0, "{t}");
    }

    #[test]
    fn constant_data_has_no_suggestion() {
        let s = Suggestions::from_histogram(&hist(vec![0, 0, 50, 0]));
        assert_eq!(s.auto, None);
    }

    #[test]
    fn parses_the_forms() {
        assert_eq!(IsoSpec::parse("12.5"), Ok(IsoSpec::Value(12.5)));
        assert_eq!(IsoSpec::parse("-3"), Ok(IsoSpec::Value(-3.0)));
        assert_eq!(IsoSpec::parse("p99"), Ok(IsoSpec::Percentile(99.0)));
        assert_eq!(IsoSpec::parse("P2.5"), Ok(IsoSpec::Percentile(2.5)));
        assert_eq!(IsoSpec::parse("AUTO"), Ok(IsoSpec::Auto));
        assert!(IsoSpec::parse("p101").is_err());
        assert!(IsoSpec::parse("inf").is_err());
        let pct = IsoSpec::parse("50%").unwrap_err();
        assert!(pct.contains("p50"), "{pct}");
        assert!(IsoSpec::parse("x").unwrap_err().contains("auto"));
    }

    #[test]
    fn miss_messages_say_where_the_iso_is() {
        let above = miss_message(300.0, Some((0.0, 255.0)));
        assert!(
            above.contains("above") && above.contains("0 .. 255"),
            "{above}"
        );
        assert!(miss_message(-1.0, Some((0.0, 1.0))).contains("below"));
        assert!(miss_message(0.5, Some((0.0, 1.0))).contains("outside the view"));
    }
}

//! Work statistics, as NOTES.md section 7 defines them.
//!
//! A *field sample* is one position along the ray where a method reads the field to decide
//! what to do next: a point evaluation for a Lipschitz or marching step, or one cell's 8
//! corners for a cell test (a cell test at the position just sampled reuses those corners
//! and is not counted again). A *step* is the distance between consecutive samples, in
//! index-space cell units. For a hit ray the steps are counted until the sample that
//! reaches the cell holding the hit; for a miss ray until the ray leaves the volume (the
//! last step ends at the exit). The average step size is total distance over total steps.

use serde::Serialize;

/// What one ray did; filled in by a traversal.
#[derive(Debug, Default)]
pub struct RayLog<'h> {
    pub samples: u32,
    /// Steps between samples (and, for a miss, the last one to the exit).
    pub steps: u32,
    /// Sum of step lengths, in units of the ray parameter `t`.
    pub distance_t: f64,
    last_t: f64,
    /// Where each step's length goes when a histogram is collected, with the ray's
    /// cells per unit `t`.
    histogram: Option<(&'h mut StepHistogram, f64)>,
}

impl<'h> RayLog<'h> {
    pub fn new() -> Self {
        Self::default()
    }

    /// A log that also counts every step, in cells, into `histogram`.
    pub fn with_histogram(histogram: &'h mut StepHistogram, cells_per_t: f64) -> Self {
        RayLog {
            histogram: Some((histogram, cells_per_t)),
            ..Default::default()
        }
    }

    #[inline(always)]
    fn count_step(&mut self, step_t: f64) {
        if let Some((h, scale)) = &mut self.histogram {
            h.add(step_t * *scale);
        }
    }

    /// Records a field sample at parameter `t`; returns the step length in `t` (0 for the
    /// first sample).
    #[inline(always)]
    pub fn sample(&mut self, t: f64) -> f64 {
        let step = if self.samples > 0 {
            let s = (t - self.last_t).max(0.0);
            self.steps += 1;
            self.distance_t += s;
            self.count_step(s);
            s
        } else {
            0.0
        };
        self.samples += 1;
        self.last_t = t;
        step
    }

    /// Closes a miss: the last step runs to the exit at `t_exit`.
    #[inline(always)]
    pub fn exit(&mut self, t_exit: f64) -> f64 {
        if self.samples == 0 {
            return 0.0;
        }
        let s = (t_exit - self.last_t).max(0.0);
        self.steps += 1;
        self.distance_t += s;
        self.count_step(s);
        self.last_t = t_exit;
        s
    }
}

/// Totals over many rays, split into hit and miss rays.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RenderStats {
    /// Rays cast (pixels, or rows of a rays file).
    pub rays: u64,
    /// Rays that entered the volume's box.
    pub rays_in_volume: u64,
    pub hit_rays: u64,
    /// Rays that entered the box and found no surface.
    pub miss_rays: u64,
    /// Rays that frame culling proved to find no surface before any traversal
    /// ([`crate::cull`]): counted in `rays`, not in `rays_in_volume`, `hit_rays` or
    /// `miss_rays`.
    pub culled_rays: u64,
    pub samples_hit: u64,
    pub samples_miss: u64,
    pub steps_hit: u64,
    pub steps_miss: u64,
    /// Total step distance in cells.
    pub distance_hit: f64,
    pub distance_miss: f64,
}

impl RenderStats {
    /// Adds one ray (`in_volume` false for rays that miss the box; then `log` is empty).
    #[inline]
    pub fn add(&mut self, log: &RayLog<'_>, in_volume: bool, hit: bool, cells_per_t: f64) {
        self.rays += 1;
        if !in_volume {
            return;
        }
        self.rays_in_volume += 1;
        let dist = log.distance_t * cells_per_t;
        if hit {
            self.hit_rays += 1;
            self.samples_hit += log.samples as u64;
            self.steps_hit += log.steps as u64;
            self.distance_hit += dist;
        } else {
            self.miss_rays += 1;
            self.samples_miss += log.samples as u64;
            self.steps_miss += log.steps as u64;
            self.distance_miss += dist;
        }
    }

    /// Adds one ray that culling removed before its traversal.
    #[inline]
    pub fn add_culled(&mut self) {
        self.rays += 1;
        self.culled_rays += 1;
    }

    pub fn merge(&mut self, o: &RenderStats) {
        self.rays += o.rays;
        self.culled_rays += o.culled_rays;
        self.rays_in_volume += o.rays_in_volume;
        self.hit_rays += o.hit_rays;
        self.miss_rays += o.miss_rays;
        self.samples_hit += o.samples_hit;
        self.samples_miss += o.samples_miss;
        self.steps_hit += o.steps_hit;
        self.steps_miss += o.steps_miss;
        self.distance_hit += o.distance_hit;
        self.distance_miss += o.distance_miss;
    }

    pub fn samples_per_ray_hit(&self) -> f64 {
        ratio(self.samples_hit as f64, self.hit_rays as f64)
    }
    pub fn samples_per_ray_miss(&self) -> f64 {
        ratio(self.samples_miss as f64, self.miss_rays as f64)
    }
    pub fn avg_step_hit(&self) -> f64 {
        ratio(self.distance_hit, self.steps_hit as f64)
    }
    pub fn avg_step_miss(&self) -> f64 {
        ratio(self.distance_miss, self.steps_miss as f64)
    }

    /// The summary for JSON output: the totals and the derived per-ray averages.
    pub fn summary(&self) -> StatsSummary {
        StatsSummary {
            totals: *self,
            samples_per_ray_hit: self.samples_per_ray_hit(),
            samples_per_ray_miss: self.samples_per_ray_miss(),
            avg_step_hit: self.avg_step_hit(),
            avg_step_miss: self.avg_step_miss(),
        }
    }

    /// One line for stderr.
    pub fn line(&self) -> String {
        format!(
            "{} rays, {} hit; samples/ray hit {:.2} miss {:.2}; avg step (cells) hit {:.2} miss {:.2}",
            self.rays,
            self.hit_rays,
            self.samples_per_ray_hit(),
            self.samples_per_ray_miss(),
            self.avg_step_hit(),
            self.avg_step_miss()
        )
    }
}

/// Totals plus the averages of NOTES.md section 7 (NaN-free: 0 where nothing was counted).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StatsSummary {
    #[serde(flatten)]
    pub totals: RenderStats,
    pub samples_per_ray_hit: f64,
    pub samples_per_ray_miss: f64,
    pub avg_step_hit: f64,
    pub avg_step_miss: f64,
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { 0.0 }
}

/// Counts of step lengths (in cells) in logarithmic bins: [`StepHistogram::BINS_PER_OCTAVE`]
/// bins per factor of two, from `2^MIN_EXP` cells (everything shorter, zero-length steps
/// included, goes in bin 0) to `2^MAX_EXP` (everything longer goes in the last bin).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepHistogram {
    pub counts: Vec<u64>,
}

impl Default for StepHistogram {
    fn default() -> Self {
        StepHistogram {
            counts: vec![0; Self::BINS],
        }
    }
}

impl StepHistogram {
    pub const BINS_PER_OCTAVE: usize = 4;
    pub const MIN_EXP: i32 = -8;
    pub const MAX_EXP: i32 = 12;
    pub const BINS: usize = (Self::MAX_EXP - Self::MIN_EXP) as usize * Self::BINS_PER_OCTAVE;

    #[inline]
    pub fn add(&mut self, cells: f64) {
        let b = if cells > 0.0 {
            let x = (cells.log2() - Self::MIN_EXP as f64) * Self::BINS_PER_OCTAVE as f64;
            (x.max(0.0) as usize).min(Self::BINS - 1)
        } else {
            0
        };
        self.counts[b] += 1;
    }

    /// `[lo, hi)` bounds of bin `b`, in cells.
    pub fn bin_range(b: usize) -> (f64, f64) {
        let e =
            |i: usize| 2f64.powf(Self::MIN_EXP as f64 + i as f64 / Self::BINS_PER_OCTAVE as f64);
        (e(b), e(b + 1))
    }

    pub fn merge(&mut self, o: &StepHistogram) {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }
}

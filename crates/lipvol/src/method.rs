//! The names of the traversal methods, as the CLI, the benches and Python spell them, and
//! the parameters of the methods that take any ([`MethodOptions`]).

use std::fmt;
use std::str::FromStr;

use crate::error::Error;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    Dda,
    Global,
    Lipschitz,
    /// The hybrid: leaps between the octree's finest nodes by a per-threshold distance map
    /// built from their ranges, directional Lipschitz steps inside them (issues 5, 10).
    LipschitzPlus,
    /// Uniform ray marching, exact cell tests only where consecutive samples change side
    /// (inexact: may step over thin features).
    March,
    /// Min-max octree on the shared hierarchy (Wilhelms & Van Gelder 1992).
    MinMax,
    /// Levoy 1990: per-threshold binary occupancy pyramid.
    Levoy,
    /// Distance coding (Zuiderveld et al. 1992): per-threshold Chebyshev distance map.
    Distance,
    /// Production-renderer macrocells: 8^3-cell value ranges, sampling plus bisection
    /// inside active blocks (inexact).
    Macrocell,
}

impl Method {
    pub const ALL: &'static [Method] = &[
        Method::Dda,
        Method::Global,
        Method::Lipschitz,
        Method::LipschitzPlus,
        Method::March,
        Method::MinMax,
        Method::Levoy,
        Method::Distance,
        Method::Macrocell,
    ];

    /// The method used when none is named.
    pub const DEFAULT: Method = Method::LipschitzPlus;

    pub fn name(self) -> &'static str {
        match self {
            Method::Dda => "dda",
            Method::Global => "global",
            Method::Lipschitz => "lipschitz",
            Method::LipschitzPlus => "lipschitz+",
            Method::March => "march",
            Method::MinMax => "minmax",
            Method::Levoy => "levoy",
            Method::Distance => "distance",
            Method::Macrocell => "macrocell",
        }
    }

    /// Whether the method finds exactly the reference's hits (up to rounding). The sampling
    /// methods (`march`, `macrocell`) decide where to look from point samples, so a surface
    /// that enters and leaves between two samples is missed; they are the baselines the
    /// exact methods are measured against, not alternatives to them.
    pub fn is_exact(self) -> bool {
        !matches!(self, Method::March | Method::Macrocell)
    }

    /// Whether [`crate::Scene::prepare`] builds a structure for each threshold (timed in
    /// [`crate::Prepared::build_seconds`]).
    pub fn builds_per_threshold(self) -> bool {
        matches!(
            self,
            Method::LipschitzPlus | Method::Levoy | Method::Distance
        )
    }

    pub fn names() -> String {
        Method::ALL
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        Method::ALL
            .iter()
            .copied()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown method '{s}' (choose from: {})", Method::names()))
    }
}

/// Parameters of the methods that have any; [`MethodOptions::default`] is what
/// [`crate::Scene::prepare`] uses. Methods ignore the fields that do not concern them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodOptions {
    /// Sampling step of the sampling methods (`march`, `macrocell`), in cells of
    /// index-space distance along the ray. Smaller finds thinner features and costs more
    /// samples; nothing makes these methods exact.
    pub step: f64,
}

impl MethodOptions {
    /// Half a cell: two samples per cell along the ray.
    pub const DEFAULT_STEP: f64 = 0.5;
    /// The smallest accepted step: below it a ray through a large volume would take
    /// hundreds of millions of samples, and with `t` large the step would vanish in
    /// rounding.
    pub const MIN_STEP: f64 = 1e-4;

    /// Checks the values, so that the traversals may rely on them.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.step.is_finite() && self.step >= Self::MIN_STEP) {
            return Err(Error::Invalid(format!(
                "sampling step {} is invalid: it must be a finite number of cells >= {}",
                self.step,
                Self::MIN_STEP
            )));
        }
        Ok(())
    }
}

impl Default for MethodOptions {
    fn default() -> Self {
        MethodOptions {
            step: Self::DEFAULT_STEP,
        }
    }
}

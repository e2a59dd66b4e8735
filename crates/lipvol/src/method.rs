//! The names of the traversal methods, as the CLI, the benches and Python spell them.

use std::fmt;
use std::str::FromStr;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    Dda,
    Global,
    Lipschitz,
    /// The hybrid: range skips plus directional Lipschitz steps on one octree (issue 5).
    LipschitzPlus,
}

impl Method {
    pub const ALL: &'static [Method] = &[
        Method::Dda,
        Method::Global,
        Method::Lipschitz,
        Method::LipschitzPlus,
    ];

    /// The method used when none is named.
    pub const DEFAULT: Method = Method::LipschitzPlus;

    pub fn name(self) -> &'static str {
        match self {
            Method::Dda => "dda",
            Method::Global => "global",
            Method::Lipschitz => "lipschitz",
            Method::LipschitzPlus => "lipschitz+",
        }
    }

    /// Whether the method finds exactly the reference's hits (up to rounding).
    pub fn is_exact(self) -> bool {
        true
    }

    pub fn names() -> String {
        Method::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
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

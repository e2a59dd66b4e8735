//! The options that pick a surface and a way to find it, shared by `render` and `trace`:
//! the iso-value, the method, and the sampling step of the sampling methods.

use clap::Args;
use lipvol::method::MethodOptions;
use lipvol::{Method, Prepared, Scene};

use crate::args;
use crate::error::CliError;

#[derive(Args, Debug)]
pub struct SurfaceArgs {
    /// Iso-value T of the surface f(x) = T.
    #[arg(long, allow_hyphen_values = true, value_parser = args::finite)]
    pub iso: f64,
    /// Traversal method.
    #[arg(long, default_value_t = Method::DEFAULT, value_parser = parse_method)]
    pub method: Method,
    /// Sampling step of `march` and `macrocell`, in cells along the ray.
    #[arg(long, default_value_t = MethodOptions::DEFAULT_STEP)]
    pub step: f64,
}

pub fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

impl SurfaceArgs {
    /// The method ready for the iso-value (per-threshold structures built and timed).
    pub fn prepare<'s>(&self, scene: &'s Scene) -> Result<Prepared<'s>, CliError> {
        scene
            .prepare_with(self.method, self.iso, &MethodOptions { step: self.step })
            .map_err(|e| CliError::core("", e))
    }
}

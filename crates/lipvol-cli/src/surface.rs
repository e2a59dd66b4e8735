//! The options that pick a surface and a way to find it, shared by `render` and `trace`:
//! the iso-value(s), the method, and the sampling step of the sampling methods.

use clap::Args;
use lipvol::method::MethodOptions;
use lipvol::{Method, Prepared, Scene};

use crate::args;
use crate::error::CliError;

#[derive(Args, Debug)]
pub struct SurfaceArgs {
    /// Iso-value T of the surface f(x) = T (`trace`: several, comma-separated, T1,T2,...).
    #[arg(long, allow_hyphen_values = true, value_parser = args::finite, value_delimiter = ',', required = true, num_args = 1)]
    pub iso: Vec<f64>,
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
    /// The method ready for the iso-value(s) (per-threshold structures built and timed).
    pub fn prepare<'s>(&self, scene: &'s Scene) -> Result<Prepared<'s>, CliError> {
        scene
            .prepare_set(self.method, &self.iso, &MethodOptions { step: self.step })
            .map_err(|e| CliError::core("", e))
    }

    /// The one iso-value of a command that draws one surface.
    pub fn single_iso(&self) -> Result<f64, CliError> {
        match self.iso[..] {
            [iso] => Ok(iso),
            _ => Err(CliError::input(format!(
                "--iso takes one value here, {} were given",
                self.iso.len()
            ))),
        }
    }

    /// The iso-values as given, for messages and records: `40` or `40,80`.
    pub fn iso_label(&self) -> String {
        let v: Vec<String> = self.iso.iter().map(|x| x.to_string()).collect();
        v.join(",")
    }
}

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
    #[arg(long, allow_hyphen_values = true, value_parser = args::finite, value_delimiter = ',', num_args = 1)]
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
        self.prepare_isos(scene, &[])
    }

    /// The iso-values given (refused when none are).
    pub fn isos(&self) -> Result<&[f64], CliError> {
        if self.iso.is_empty() {
            return Err(CliError::input("--iso is required"));
        }
        Ok(&self.iso)
    }

    /// The one iso-value of a command that draws one surface.
    pub fn single_iso(&self) -> Result<f64, CliError> {
        match self.isos()? {
            [iso] => Ok(*iso),
            many => Err(CliError::input(format!(
                "--iso takes one value here, {} were given",
                many.len()
            ))),
        }
    }

    /// `render`: one --iso, or the iso-values of --surface (`others`, not both); the
    /// first one, for records.
    pub fn iso_or(&self, others: &[f64]) -> Result<f64, CliError> {
        match (self.iso.is_empty(), others) {
            (true, []) => Err(CliError::input("--iso (or --surface) is required")),
            (true, [first, ..]) => Ok(*first),
            (false, []) => self.single_iso(),
            (false, _) => Err(CliError::input(
                "give --iso for one surface or --surface for each, not both",
            )),
        }
    }

    /// The method ready for `others` if given, else for --iso.
    pub fn prepare_isos<'s>(
        &self,
        scene: &'s Scene,
        others: &[f64],
    ) -> Result<Prepared<'s>, CliError> {
        let isos = if others.is_empty() {
            self.isos()?
        } else {
            others
        };
        scene
            .prepare_set(self.method, isos, &MethodOptions { step: self.step })
            .map_err(|e| CliError::core("", e))
    }

    /// The iso-values as given, for messages and records: `40` or `40,80`.
    pub fn iso_label(&self) -> String {
        let v: Vec<String> = self.iso.iter().map(|x| x.to_string()).collect();
        v.join(",")
    }
}

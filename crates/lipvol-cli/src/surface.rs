//! The options that pick a surface and a way to find it, shared by `render` and `trace`:
//! the iso-value, the method, and the sampling step of the sampling methods.

use clap::Args;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use lipvol::iso::IsoSpec;
use lipvol::method::MethodOptions;
use lipvol::{AnyVolume, Method, Prepared, RenderStats, Scene};

use crate::error::CliError;

#[derive(Args, Debug)]
pub struct SurfaceArgs {
    /// Iso-value T of the surface f(x) = T: a number, pN for the N-th percentile of the
    /// samples (p99, p2.5), or auto (the suggested value `lipvol info` prints). A pN or
    /// auto is resolved once and printed.
    #[arg(long, allow_hyphen_values = true, value_parser = IsoSpec::parse, value_name = "T|pN|auto")]
    pub iso: IsoSpec,
    /// Traversal method.
    #[arg(long, default_value_t = Method::DEFAULT, value_parser = method_parser())]
    pub method: Method,
    /// Sampling step of `march` and `macrocell`, in cells along the ray.
    #[arg(long, default_value_t = MethodOptions::DEFAULT_STEP)]
    pub step: f64,
}

/// The method names as clap choices, so that `--help` lists them.
pub fn method_parser() -> impl TypedValueParser<Value = Method> {
    PossibleValuesParser::new(Method::ALL.iter().map(|m| m.name()))
        .map(|s| s.parse::<Method>().expect("a listed name"))
}

impl SurfaceArgs {
    /// The iso-value for `volume` (a percentile or `auto` resolved, and said so on stderr
    /// unless `quiet`).
    pub fn resolve_iso(
        &self,
        volume: &AnyVolume,
        name: &str,
        quiet: bool,
    ) -> Result<f64, CliError> {
        let iso = self
            .iso
            .resolve(volume)
            .map_err(|e| CliError::input(format!("{name}: --iso {}: {e}", self.iso)))?;
        if self.iso.is_derived() && !quiet {
            eprintln!("lipvol: --iso {} resolved to {iso}", self.iso);
        }
        Ok(iso)
    }

    /// The method ready for the iso-value (per-threshold structures built and timed).
    pub fn prepare<'s>(&self, scene: &'s Scene, iso: f64) -> Result<Prepared<'s>, CliError> {
        scene
            .prepare_with(self.method, iso, &MethodOptions { step: self.step })
            .map_err(|e| CliError::core("", e))
    }
}

/// Says on stderr that nothing was hit, with the data range (always: an empty result is
/// worth a line even under `--quiet`).
pub fn warn_if_missed(stats: &RenderStats, iso: f64, volume: &AnyVolume) {
    if stats.hit_rays == 0 && stats.rays > 0 {
        let range = lipvol::values::counts(volume).range;
        eprintln!("lipvol: warning: {}", lipvol::iso::miss_message(iso, range));
    }
}

//! The options that pick a surface and a way to find it, shared by `render` and `trace`:
//! the iso-value(s), the method, the sampling step of the sampling methods, and whether
//! the exact methods' primary rays are culled.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};
use lipvol::iso::IsoSpec;
use lipvol::method::MethodOptions;
use lipvol::{AnyVolume, Method, Prepared, RenderStats, Scene};

use crate::error::CliError;

#[derive(Args, Debug)]
pub struct SurfaceArgs {
    /// Iso-value T of the surface f(x) = T: a number, pN for the N-th percentile of the
    /// samples (p99, p2.5), or auto (the suggested value `lipvol info` prints). A pN or
    /// auto is resolved once and printed. `trace`: several, comma-separated (T1,T2,...).
    #[arg(long, allow_hyphen_values = true, value_parser = IsoSpec::parse, value_delimiter = ',', num_args = 1, value_name = "T|pN|auto")]
    pub iso: Vec<IsoSpec>,
    /// Traversal method.
    #[arg(long, default_value_t = Method::DEFAULT, value_parser = method_parser())]
    pub method: Method,
    /// Sampling step of `march` and `macrocell`, in cells along the ray.
    #[arg(long, default_value_t = MethodOptions::DEFAULT_STEP)]
    pub step: f64,
    /// Culling of the exact methods' rays (`lipvol::cull`; the same switch as `bench
    /// --culling`): `on`, or `off` to trace every ray over its whole interval. The image
    /// or the distances are the same either way; only the work differs.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub culling: OnOff,
}

/// A switch given as `on` or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

/// The method names as clap choices, so that `--help` lists them.
pub fn method_parser() -> impl TypedValueParser<Value = Method> {
    PossibleValuesParser::new(Method::ALL.iter().map(|m| m.name()))
        .map(|s| s.parse::<Method>().expect("a listed name"))
}

impl SurfaceArgs {
    /// What [`lipvol::render::Control::no_culling`] takes from `--culling`.
    pub fn no_culling(&self) -> bool {
        self.culling == OnOff::Off
    }

    /// Refuses a command line without any iso-value: `surfaces` are the iso-values of
    /// `render --surface` (empty elsewhere); --iso and --surface are not given together.
    pub fn check_given(&self, surfaces: &[f64]) -> Result<(), CliError> {
        match (self.iso.is_empty(), surfaces.is_empty()) {
            (true, true) => Err(CliError::input(
                "--iso is required (or --surface, for render)",
            )),
            (false, false) => Err(CliError::input(
                "give --iso for one surface or --surface for each, not both",
            )),
            _ => Ok(()),
        }
    }

    /// The iso-values for `volume`: each --iso resolved (a percentile or `auto` said so on
    /// stderr unless `quiet`), or `surfaces` when --iso was not given.
    pub fn resolve_isos(
        &self,
        volume: &AnyVolume,
        name: &str,
        quiet: bool,
        surfaces: &[f64],
    ) -> Result<Vec<f64>, CliError> {
        self.check_given(surfaces)?;
        if self.iso.is_empty() {
            return Ok(surfaces.to_vec());
        }
        self.iso
            .iter()
            .map(|spec| {
                let iso = spec
                    .resolve(volume)
                    .map_err(|e| CliError::input(format!("{name}: --iso {spec}: {e}")))?;
                if spec.is_derived() && !quiet {
                    eprintln!("lipvol: --iso {spec} resolved to {iso}");
                }
                Ok(iso)
            })
            .collect()
    }

    /// The one iso-value of a command that draws one surface.
    pub fn single(isos: &[f64]) -> Result<f64, CliError> {
        match isos {
            [iso] => Ok(*iso),
            many => Err(CliError::input(format!(
                "--iso takes one value here, {} were given",
                many.len()
            ))),
        }
    }

    /// The method ready for the iso-values (per-threshold structures built and timed).
    pub fn prepare<'s>(&self, scene: &'s Scene, isos: &[f64]) -> Result<Prepared<'s>, CliError> {
        scene
            .prepare_set(self.method, isos, &MethodOptions { step: self.step })
            .map_err(|e| CliError::core("", e))
    }
}

/// The iso-values as given, for messages and records: `40` or `40,80`.
pub fn iso_label(isos: &[f64]) -> String {
    let v: Vec<String> = isos.iter().map(|x| x.to_string()).collect();
    v.join(",")
}

/// Says on stderr that nothing was hit, with the data range, once per iso-value (always:
/// an empty result is worth a line even under `--quiet`).
pub fn warn_if_missed(stats: &RenderStats, isos: &[f64], volume: &AnyVolume) {
    if stats.hit_rays == 0 && stats.rays > 0 {
        let range = lipvol::values::counts(volume).range;
        for &iso in isos {
            eprintln!("lipvol: warning: {}", lipvol::iso::miss_message(iso, range));
        }
    }
}

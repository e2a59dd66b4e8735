//! Errors for inputs the library refuses. Each message says what is wrong and, where it
//! helps, what to do, without naming any front-end's options: the CLI and the Python
//! bindings prefix the file name and add their own hints.

use thiserror::Error as ThisError;

const AXES: [&str; 3] = ["x", "y", "z"];

fn axis_name(axis: &usize) -> &'static str {
    AXES.get(*axis).copied().unwrap_or("?")
}

#[derive(Debug, ThisError, Clone, PartialEq)]
pub enum Error {
    #[error("size {size} along {} is too small: a volume needs at least 2 samples per axis", axis_name(.axis))]
    TooSmall { axis: usize, size: usize },
    #[error("dimensions {dims:?} overflow the number of addressable samples")]
    SizeOverflow { dims: [usize; 3] },
    #[error("spacing along {} is {value}: it must be finite and greater than 0", axis_name(.axis))]
    BadSpacing { axis: usize, value: f64 },
    #[error("origin along {} is {value}: it must be finite", axis_name(.axis))]
    BadOrigin { axis: usize, value: f64 },
    #[error("axis directions: {0}")]
    BadDirection(String),
    #[error("dimensions {dims:?} need {expected} samples but {found} were given")]
    CountMismatch {
        dims: [usize; 3],
        expected: usize,
        found: usize,
    },
    #[error(
        "{count} sample(s) are NaN or infinite, the first at (x, y, z) = {first:?}; replace them or fix the data"
    )]
    NonFinite { count: usize, first: [usize; 3] },
    #[error("iso-value {0} is not a finite number")]
    BadIso(f64),
    #[error("ray {index}: {problem}")]
    BadRay { index: usize, problem: String },
    #[error("image size {width} x {height} is invalid: {problem}")]
    BadImageSize {
        width: usize,
        height: usize,
        problem: String,
    },
    #[error("camera: {0}")]
    BadCamera(String),
    #[error("{0}")]
    Invalid(String),
    #[error("interrupted")]
    Interrupted,
}

pub type Result<T> = std::result::Result<T, Error>;

//! lipvol: exact, accelerated ray casting of iso-surfaces `f(x) = T` in scalar volumes.
//!
//! The volume is a lattice of samples read as a continuous field by trilinear interpolation
//! ([`field`]). One pass, independent of `T`, builds a max-pyramid of local Lipschitz bounds
//! and value ranges ([`bounds`], [`hierarchy`]); rays ([`ray`]) then skip space in large safe
//! steps ([`traversal`]) and end in one exact cell test ([`cell`]) shared by every method, so
//! that all methods find the same first hit as the cell-by-cell reference.
//!
//! The map from modules to the math is in `docs/ARCHITECTURE.md`.

pub mod error;
pub mod volume;

pub use error::{Error, Result};
pub use volume::{AnyVolume, DType, Grid, Volume, Voxel};

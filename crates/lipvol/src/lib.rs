//! lipvol: exact, accelerated ray casting of iso-surfaces `f(x) = T` in scalar volumes.
//!
//! The volume is a lattice of samples read as a continuous field by trilinear interpolation
//! ([`field`]). One pass, independent of `T`, builds a max-pyramid of local Lipschitz bounds
//! and value ranges ([`bounds`], [`hierarchy`]); rays ([`ray`]) then skip space in large safe
//! steps ([`traversal`]) and end in one exact cell test ([`cell`]) shared by every method, so
//! that all methods find the same first hit as the cell-by-cell reference.
//!
//! A [`Scene`] holds a volume and its hierarchy; [`Scene::prepare`] readies a [`Method`] for
//! one threshold; [`render::render`] and [`render::trace`] cast the rays.
//! The map from modules to the math is in `docs/ARCHITECTURE.md`.

// Per-axis loops `for a in 0..3` index several arrays at once (origin, direction, spacing);
// the index reads closer to the math than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod affine;
pub mod bounds;
pub mod budget;
pub mod camera;
pub mod cell;
pub mod clip;
pub mod color;
pub mod colormap;
pub mod crossing;
pub mod cull;
pub mod error;
pub mod field;
pub mod generate;
pub mod hierarchy;
pub mod integrator;
pub mod iso;
pub mod look_options;
pub mod method;
pub mod ray;
pub mod render;
pub mod scene;
pub mod shading;
pub mod stats;
pub mod surface_color;
pub mod traversal;
pub mod values;
pub mod view;
pub mod volume;
pub mod window;

pub use camera::{Camera, Projection};
pub use crossing::{Crossing, IsoSet, Segment};
pub use error::{Error, Result};
pub use method::Method;
pub use ray::Ray;
pub use render::{Control, Frame};
pub use scene::{Prepared, Scene};
pub use shading::Shading;
pub use stats::RenderStats;
pub use volume::{AnyVolume, DType, Grid, Volume, Voxel};

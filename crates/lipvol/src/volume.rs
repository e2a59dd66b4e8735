//! Volumes: a lattice of samples in their native type, and where it sits in the world.
//!
//! Sample `(i, j, k)` lies at world position `origin + (i*sx, j*sy, k*sz)`; `i` runs along x
//! and is the fastest index in memory (`index = i + nx*(j + ny*k)`), which is the layout of
//! a C-ordered NumPy array `a[z, y, x]` and of NRRD files. Samples stay in the type they were
//! stored in (a u8 CT is never widened to an f64 copy); the field code reads them through
//! [`Voxel::to_f64`].

use std::fmt;
use std::sync::Arc;

use crate::error::Error;

/// The sample types lipvol reads and renders natively.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl DType {
    pub const ALL: [DType; 8] = [
        DType::U8,
        DType::I8,
        DType::U16,
        DType::I16,
        DType::U32,
        DType::I32,
        DType::F32,
        DType::F64,
    ];

    /// Bytes per sample.
    pub fn size(self) -> usize {
        match self {
            DType::U8 | DType::I8 => 1,
            DType::U16 | DType::I16 => 2,
            DType::U32 | DType::I32 | DType::F32 => 4,
            DType::F64 => 8,
        }
    }

    /// The lowercase name used on the command line and in NumPy (`u8` ~ `uint8`).
    pub fn name(self) -> &'static str {
        match self {
            DType::U8 => "uint8",
            DType::I8 => "int8",
            DType::U16 => "uint16",
            DType::I16 => "int16",
            DType::U32 => "uint32",
            DType::I32 => "int32",
            DType::F32 => "float32",
            DType::F64 => "float64",
        }
    }

    /// Parses the names people write for these types: `u8`, `uint8`, `uchar`, `float`, ...
    pub fn parse(name: &str) -> Option<DType> {
        let n = name.trim().to_ascii_lowercase();
        Some(match n.as_str() {
            "u8" | "uint8" | "uchar" | "unsigned char" | "uint8_t" => DType::U8,
            "i8" | "int8" | "char" | "signed char" | "int8_t" => DType::I8,
            "u16" | "uint16" | "ushort" | "unsigned short" | "uint16_t" => DType::U16,
            "i16" | "int16" | "short" | "signed short" | "int16_t" => DType::I16,
            "u32" | "uint32" | "uint" | "unsigned int" | "uint32_t" => DType::U32,
            "i32" | "int32" | "int" | "signed int" | "int32_t" => DType::I32,
            "f32" | "float32" | "float" => DType::F32,
            "f64" | "float64" | "double" => DType::F64,
            _ => return None,
        })
    }

    pub fn is_float(self) -> bool {
        matches!(self, DType::F32 | DType::F64)
    }
}

impl fmt::Display for DType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A sample type. Conversions to `f64` are exact for every supported type.
pub trait Voxel: bytemuck::Pod + Send + Sync + PartialOrd + fmt::Debug + 'static {
    const DTYPE: DType;
    fn to_f64(self) -> f64;
    /// Whether the value is a finite number (always true for integers).
    fn is_finite(self) -> bool;
    /// Converts from f64, used by generators and replacement values (saturating for integers).
    fn from_f64(v: f64) -> Self;
}

macro_rules! int_voxel {
    ($t:ty, $d:ident) => {
        impl Voxel for $t {
            const DTYPE: DType = DType::$d;
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                true
            }
            fn from_f64(v: f64) -> Self {
                v.round() as $t
            }
        }
    };
}
int_voxel!(u8, U8);
int_voxel!(i8, I8);
int_voxel!(u16, U16);
int_voxel!(i16, I16);
int_voxel!(u32, U32);
int_voxel!(i32, I32);

impl Voxel for f32 {
    const DTYPE: DType = DType::F32;
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

impl Voxel for f64 {
    const DTYPE: DType = DType::F64;
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn from_f64(v: f64) -> Self {
        v
    }
}

/// Where the lattice sits in the world: sample counts, spacing, origin and the direction of
/// each index axis.
///
/// The index-to-world map is the affine `x = origin + D S p`, with `p` the index-space point,
/// `S = diag(spacing)` and `D` the direction matrix whose column `c` is the unit world
/// direction of index axis `c` (`D = I` for axis-aligned data). `A = D S` is the affine's
/// linear part; its inverse moves rays into index space ([`crate::IndexRay::new`]) and its
/// inverse transpose moves gradients out ([`Grid::gradient_to_world`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Samples along x, y, z; each at least 2.
    pub dims: [usize; 3],
    /// World distance between neighbouring samples along each index axis; finite and > 0.
    pub spacing: [f64; 3],
    /// World position of sample (0, 0, 0).
    pub origin: [f64; 3],
    /// `D`: `direction[r][c]` is world component `r` of the unit direction of index axis `c`.
    direction: [[f64; 3]; 3],
    /// `D^-1`, kept beside `D` so that no ray pays for an inversion.
    inverse: [[f64; 3]; 3],
    /// The smallest singular value of `D` (1 for orthonormal axes), see [`Grid::bound_spacing`].
    sigma_min: f64,
}

/// The 3x3 identity: the direction matrix of axis-aligned data.
pub const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Grid {
    /// Checks the dimensions and spacing, so that every later computation may rely on them.
    /// The axes are the world axes (`D = I`).
    pub fn new(dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3]) -> Result<Grid, Error> {
        for (axis, &n) in dims.iter().enumerate() {
            if n < 2 {
                return Err(Error::TooSmall { axis, size: n });
            }
        }
        sample_count(dims)?;
        for (axis, &s) in spacing.iter().enumerate() {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::BadSpacing { axis, value: s });
            }
        }
        for (axis, &o) in origin.iter().enumerate() {
            if !o.is_finite() {
                return Err(Error::BadOrigin { axis, value: o });
            }
        }
        Ok(Grid {
            dims,
            spacing,
            origin,
            direction: IDENTITY,
            inverse: IDENTITY,
            sigma_min: 1.0,
        })
    }

    /// The same grid with index axis `c` pointing along column `c` of `direction` (each
    /// column is normalised here; its length is ignored). Refused when a column is zero or
    /// not finite, or the columns are (nearly) linearly dependent.
    pub fn with_direction(mut self, direction: [[f64; 3]; 3]) -> Result<Grid, Error> {
        let mut d = [[0.0; 3]; 3];
        for c in 0..3 {
            let col = [direction[0][c], direction[1][c], direction[2][c]];
            let len = crate::affine::norm(col);
            if !(len.is_finite() && len > 0.0) {
                return Err(Error::BadDirection(format!(
                    "axis {c} has direction {col:?}, which is zero or not finite"
                )));
            }
            for r in 0..3 {
                d[r][c] = col[r] / len;
            }
        }
        let sigma_min = crate::affine::smallest_singular_value(&d);
        // Below this the inverse amplifies rounding by > 1e6 and the walk loses exactness.
        if sigma_min.is_nan() || sigma_min <= 1e-6 {
            return Err(Error::BadDirection(format!(
                "the axis directions {d:?} are (nearly) linearly dependent"
            )));
        }
        let inverse = crate::affine::inverse(&d).ok_or_else(|| {
            Error::BadDirection(format!("the axis directions {d:?} are not invertible"))
        })?;
        self.direction = d;
        self.inverse = inverse;
        self.sigma_min = sigma_min;
        Ok(self)
    }

    /// `D`, the unit world direction of each index axis (columns).
    pub fn direction(&self) -> &[[f64; 3]; 3] {
        &self.direction
    }

    /// `D^-1`.
    pub fn inverse_direction(&self) -> &[[f64; 3]; 3] {
        &self.inverse
    }

    /// Whether the index axes are the world axes (`D = I`).
    pub fn is_axis_aligned(&self) -> bool {
        self.direction == IDENTITY
    }

    /// The 4x4 index-to-world affine `[[D S, origin], [0 0 0 1]]`, row-major.
    pub fn affine(&self) -> [[f64; 4]; 4] {
        let mut m = [[0.0; 4]; 4];
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] = self.direction[r][c] * self.spacing[c];
            }
            m[r][3] = self.origin[r];
        }
        m[3][3] = 1.0;
        m
    }

    /// World position of index-space point `p`: `origin + D S p`.
    pub fn index_to_world(&self, p: [f64; 3]) -> [f64; 3] {
        let q = [
            p[0] * self.spacing[0],
            p[1] * self.spacing[1],
            p[2] * self.spacing[2],
        ];
        let w = crate::affine::mul(&self.direction, q);
        [
            self.origin[0] + w[0],
            self.origin[1] + w[1],
            self.origin[2] + w[2],
        ]
    }

    /// A world-space gradient from one per index axis in world units per unit of distance
    /// along that axis (`g_a = (df/dp_a) / s_a`): `D^-T g`. For `D = I` it is `g` itself.
    pub fn gradient_to_world(&self, g: [f64; 3]) -> [f64; 3] {
        if self.is_axis_aligned() {
            return g;
        }
        crate::affine::mul_transposed(&self.inverse, g)
    }

    /// The spacing that world gradient bounds divide by: `spacing * sigma_min(D)`, the
    /// spacing itself for orthonormal axes. Along a unit world direction `d` the index-space
    /// step is `S^-1 D^-1 d`, and `|D^-1 d| <= 1 / sigma_min(D)`, so the isotropic bound
    /// `sqrt(sum (L_a / s_a)^2)` of an axis-aligned grid stays a bound on `|df/dt|` when
    /// `s_a` is replaced by this.
    pub fn bound_spacing(&self) -> [f64; 3] {
        if self.sigma_min == 1.0 {
            return self.spacing;
        }
        // A hair smaller than sigma_min, so that its rounding can only make steps shorter.
        let f = self.sigma_min * (1.0 - 1e-12);
        [
            self.spacing[0] * f,
            self.spacing[1] * f,
            self.spacing[2] * f,
        ]
    }

    pub fn sample_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Cells along each axis: `dims - 1`.
    pub fn cell_dims(&self) -> [usize; 3] {
        [self.dims[0] - 1, self.dims[1] - 1, self.dims[2] - 1]
    }

    /// The eight world corners of the volume's (oriented) box, corner `b` at index
    /// `(b & 1, b >> 1 & 1, b >> 2 & 1) * (dims - 1)`.
    pub fn world_corners(&self) -> [[f64; 3]; 8] {
        let mut out = [[0.0; 3]; 8];
        for (b, corner) in out.iter_mut().enumerate() {
            let p = [0, 1, 2].map(|a| {
                if (b >> a) & 1 == 1 {
                    (self.dims[a] - 1) as f64
                } else {
                    0.0
                }
            });
            *corner = self.index_to_world(p);
        }
        out
    }

    /// World-space axis-aligned extent `(min corner, max corner)` of the volume's box (of
    /// its eight corners when the axes are oblique).
    pub fn world_bounds(&self) -> ([f64; 3], [f64; 3]) {
        if self.is_axis_aligned() {
            let mut hi = [0.0; 3];
            for a in 0..3 {
                hi[a] = self.origin[a] + (self.dims[a] - 1) as f64 * self.spacing[a];
            }
            return (self.origin, hi);
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for c in self.world_corners() {
            for a in 0..3 {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        (lo, hi)
    }

    /// World position of the box's centre: the point the default cameras look at.
    pub fn centre(&self) -> [f64; 3] {
        let (lo, hi) = self.world_bounds();
        [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ]
    }

    /// Linear index of sample `(i, j, k)`.
    #[inline(always)]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }
}

/// Number of samples, or an error when the product overflows `usize`.
pub fn sample_count(dims: [usize; 3]) -> Result<usize, Error> {
    dims[0]
        .checked_mul(dims[1])
        .and_then(|n| n.checked_mul(dims[2]))
        .ok_or(Error::SizeOverflow { dims })
}

/// Storage that can lend a slice of samples: a `Vec`, or memory owned elsewhere (a NumPy
/// array, a memory map) that outlives the volume.
pub trait SampleStore<T>: Send + Sync {
    fn samples(&self) -> &[T];
}

impl<T: Voxel> SampleStore<T> for Vec<T> {
    fn samples(&self) -> &[T] {
        self
    }
}

/// A scalar volume of one sample type.
#[derive(Clone)]
pub struct Volume<T: Voxel> {
    grid: Grid,
    store: Arc<dyn SampleStore<T>>,
}

impl<T: Voxel> fmt::Debug for Volume<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Volume")
            .field("dtype", &T::DTYPE)
            .field("grid", &self.grid)
            .finish()
    }
}

impl<T: Voxel> Volume<T> {
    /// A volume owning its samples. The sample count must match the grid.
    pub fn new(grid: Grid, samples: Vec<T>) -> Result<Volume<T>, Error> {
        Self::from_store(grid, Arc::new(samples))
    }

    /// A volume over samples owned by someone else (zero-copy).
    pub fn from_store(grid: Grid, store: Arc<dyn SampleStore<T>>) -> Result<Volume<T>, Error> {
        let n = store.samples().len();
        if n != grid.sample_count() {
            return Err(Error::CountMismatch {
                dims: grid.dims,
                expected: grid.sample_count(),
                found: n,
            });
        }
        Ok(Volume { grid, store })
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    #[inline(always)]
    pub fn samples(&self) -> &[T] {
        self.store.samples()
    }

    /// `(count, first linear index)` of samples that are NaN or infinite.
    pub fn non_finite(&self) -> Option<(usize, [usize; 3])> {
        if !T::DTYPE.is_float() {
            return None;
        }
        let s = self.samples();
        let first = s.iter().position(|v| !v.is_finite())?;
        let count = s[first..].iter().filter(|v| !v.is_finite()).count();
        let nx = self.grid.dims[0];
        let ny = self.grid.dims[1];
        Some((count, [first % nx, (first / nx) % ny, first / (nx * ny)]))
    }

    /// Smallest and largest sample (ignoring nothing: call after checking [`non_finite`]).
    pub fn value_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in self.samples() {
            let x = v.to_f64();
            lo = lo.min(x);
            hi = hi.max(x);
        }
        (lo, hi)
    }
}

impl<T: Voxel> Volume<T> {
    /// Replaces every NaN/Inf sample with `value`, making an owned copy.
    pub fn replace_non_finite(&self, value: f64) -> Volume<T> {
        let v = T::from_f64(value);
        let samples: Vec<T> = self
            .samples()
            .iter()
            .map(|&x| if x.is_finite() { x } else { v })
            .collect();
        Volume {
            grid: self.grid,
            store: Arc::new(samples),
        }
    }
}

/// A volume of any supported sample type.
#[derive(Clone, Debug)]
pub enum AnyVolume {
    U8(Volume<u8>),
    I8(Volume<i8>),
    U16(Volume<u16>),
    I16(Volume<i16>),
    U32(Volume<u32>),
    I32(Volume<i32>),
    F32(Volume<f32>),
    F64(Volume<f64>),
}

/// Runs `$body` with `$v` bound to the typed `Volume<T>` inside an [`AnyVolume`].
#[macro_export]
macro_rules! with_volume {
    ($any:expr, $v:ident => $body:expr) => {
        match $any {
            $crate::volume::AnyVolume::U8($v) => $body,
            $crate::volume::AnyVolume::I8($v) => $body,
            $crate::volume::AnyVolume::U16($v) => $body,
            $crate::volume::AnyVolume::I16($v) => $body,
            $crate::volume::AnyVolume::U32($v) => $body,
            $crate::volume::AnyVolume::I32($v) => $body,
            $crate::volume::AnyVolume::F32($v) => $body,
            $crate::volume::AnyVolume::F64($v) => $body,
        }
    };
}

/// Conversion of a typed volume into the type-erased one.
pub trait IntoAnyVolume {
    fn into_any(self) -> AnyVolume;
}

macro_rules! into_any {
    ($t:ty, $d:ident) => {
        impl IntoAnyVolume for Volume<$t> {
            fn into_any(self) -> AnyVolume {
                AnyVolume::$d(self)
            }
        }
        impl From<Volume<$t>> for AnyVolume {
            fn from(v: Volume<$t>) -> AnyVolume {
                AnyVolume::$d(v)
            }
        }
    };
}
into_any!(u8, U8);
into_any!(i8, I8);
into_any!(u16, U16);
into_any!(i16, I16);
into_any!(u32, U32);
into_any!(i32, I32);
into_any!(f32, F32);
into_any!(f64, F64);

impl AnyVolume {
    pub fn grid(&self) -> &Grid {
        with_volume!(self, v => v.grid())
    }

    pub fn dtype(&self) -> DType {
        match self {
            AnyVolume::U8(_) => DType::U8,
            AnyVolume::I8(_) => DType::I8,
            AnyVolume::U16(_) => DType::U16,
            AnyVolume::I16(_) => DType::I16,
            AnyVolume::U32(_) => DType::U32,
            AnyVolume::I32(_) => DType::I32,
            AnyVolume::F32(_) => DType::F32,
            AnyVolume::F64(_) => DType::F64,
        }
    }

    /// Bytes taken by the samples themselves.
    pub fn byte_size(&self) -> usize {
        self.grid().sample_count() * self.dtype().size()
    }

    pub fn value_range(&self) -> (f64, f64) {
        with_volume!(self, v => v.value_range())
    }

    pub fn non_finite(&self) -> Option<(usize, [usize; 3])> {
        with_volume!(self, v => v.non_finite())
    }

    pub fn replace_non_finite(&self, value: f64) -> AnyVolume {
        with_volume!(self, v => v.replace_non_finite(value).into_any())
    }

    /// Builds a volume by evaluating `f(i, j, k)` at every sample (used by generators/tests).
    pub fn from_fn_f32(grid: Grid, f: impl Fn(usize, usize, usize) -> f32) -> AnyVolume {
        let [nx, ny, nz] = grid.dims;
        let mut data = Vec::with_capacity(grid.sample_count());
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    data.push(f(i, j, k));
                }
            }
        }
        AnyVolume::F32(Volume::new(grid, data).expect("count matches by construction"))
    }
}

//! The element types a file's values are read into and written from: `f32` and `f64`.

use std::fmt::Debug;
use std::str::FromStr;

use super::Dtype;

mod sealed {
    /// Keeps [`Element`](super::Element) to the two IEEE types the formats store.
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A float type that rows are read into and written from (`f32`, `f64`), sealed: the formats
/// store only these two.
pub trait Element:
    bytemuck::Pod + PartialEq + Debug + FromStr + Send + Sync + sealed::Sealed
{
    /// The storage precision that holds this type unchanged.
    const DTYPE: Dtype;
    /// The nearest value to `x` (exact for `f64`, rounded once for `f32`).
    fn from_f64(x: f64) -> Self;
    /// The value of `x` (exact for both types).
    fn from_f32(x: f32) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// The nearest `f32` (rounded once from `f64`).
    fn to_f32(self) -> f32;
    /// The value whose bytes are this one's reversed (a value read in the other byte order).
    fn swap_bytes(self) -> Self;
}

impl Element for f32 {
    const DTYPE: Dtype = Dtype::F32;
    fn from_f64(x: f64) -> f32 {
        x as f32
    }
    fn from_f32(x: f32) -> f32 {
        x
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn to_f32(self) -> f32 {
        self
    }
    fn swap_bytes(self) -> f32 {
        f32::from_bits(self.to_bits().swap_bytes())
    }
}

impl Element for f64 {
    const DTYPE: Dtype = Dtype::F64;
    fn from_f64(x: f64) -> f64 {
        x
    }
    fn from_f32(x: f32) -> f64 {
        x as f64
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn to_f32(self) -> f32 {
        self as f32
    }
    fn swap_bytes(self) -> f64 {
        f64::from_bits(self.to_bits().swap_bytes())
    }
}

//! The scalar type the flight code is generic over.

use core::fmt::Debug;
use num_traits::Float;

/// A floating-point word the flight code can run in (`f64` or `f32`).
///
/// Transcendental functions come from [`num_traits::Float`], which maps to `libm` in `no_std`.
pub trait Real: Float + Default + Debug + Send + Sync + 'static {
    /// Short name of the word (`"f64"`, `"f32"`), for reports.
    const NAME: &'static str;
    /// Converts an `f64` constant to this word (exact for `f64`, rounded to nearest for `f32`).
    fn lit(x: f64) -> Self;
    /// Widens to `f64` (exact for both implementations).
    fn wide(self) -> f64;
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self
    }
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self as f64
    }
}

/// IEEE binary16 (11-bit significand, epsilon 9.8e-4, range 6e-5 .. 65504): a 16-bit word,
/// for word-length studies (feature `half`). Each operation is done in f32 and rounded to f16,
/// which is correctly rounded since f32 carries more than 2 x 11 + 2 significand bits.
#[cfg(feature = "half")]
impl Real for half::f16 {
    const NAME: &'static str = "f16";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        half::f16::from_f64(x)
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self.to_f64()
    }
}

/// bfloat16 (8-bit significand, epsilon 7.8e-3, the range of f32): a 16-bit word with f32's
/// exponent, for word-length studies (feature `half`).
#[cfg(feature = "half")]
impl Real for half::bf16 {
    const NAME: &'static str = "bf16";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        half::bf16::from_f64(x)
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self.to_f64()
    }
}

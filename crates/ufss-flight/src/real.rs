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

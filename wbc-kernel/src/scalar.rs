//! The scalar trait every kernel algorithm is written over.

use nalgebra::RealField;

/// A floating-point scalar the kernel can compute in: `f32` (the microcontroller path, hardware
/// FPU on a Cortex-M4F) or `f64` (the host reference path).
///
/// It is nalgebra's [`RealField`] plus `Copy`, and a few constants the solver's default
/// tolerances are derived from.
pub trait Real: RealField + Copy + core::fmt::Debug + Default {
    /// Machine epsilon of the type.
    const EPSILON: Self;
    /// Largest finite value of the type.
    const MAX: Self;
    /// Positive infinity (an unbounded constraint side).
    const INFINITY: Self;

    /// Converts an `f64` constant into this type (rounding for `f32`).
    fn c(x: f64) -> Self;
    /// Converts to `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
    /// `true` when the value is neither NaN nor infinite.
    fn finite(self) -> bool;
    /// `true` when the value is NaN.
    fn nan(self) -> bool;
}

impl Real for f64 {
    const EPSILON: Self = f64::EPSILON;
    const MAX: Self = f64::MAX;
    const INFINITY: Self = f64::INFINITY;
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn nan(self) -> bool {
        self.is_nan()
    }
}

impl Real for f32 {
    const EPSILON: Self = f32::EPSILON;
    const MAX: Self = f32::MAX;
    const INFINITY: Self = f32::INFINITY;
    #[inline(always)]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn nan(self) -> bool {
        self.is_nan()
    }
}

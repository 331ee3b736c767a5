//! The scalar trait the generated code is generic over, for `f32` and `f64`.

use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar: `f32` or `f64`. Transcendental functions come from `libm`, except the
/// `f32` sine and cosine, which are [`crate::trig::sin_cos`] (integer arithmetic, the same
/// bits on every target); so the trait works without `std`. With the crate's `std` feature
/// the square root is the standard library's: the same correctly rounded value, but one
/// instruction the compiler schedules, where `libm`'s is an `asm!` block of the legacy SSE
/// `sqrtsd` (code built with AVX, `-C target-cpu=native`, stalls on it: in
/// `scripts/peers.sh` the Panda's regressor, 7 square roots, took 2.2x as long).
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// A constant of generated code, converted from `f64` (rounded once for `f32`).
    fn lit(x: f64) -> Self;
    /// The value as `f64` (exact for both types).
    fn to_f64(self) -> f64;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// `(sin, cos)` in one call.
    fn sin_cos(self) -> (Self, Self);
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self` clipped to `[-bound, bound]` (`bound >= 0`); NaN stays NaN.
    #[inline(always)]
    fn clamp_abs(self, bound: Self) -> Self {
        if self > bound {
            bound
        } else if self < -bound {
            -bound
        } else {
            self
        }
    }
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    #[inline(always)]
    fn lit(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin(self) -> f64 {
        libm::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> f64 {
        libm::cos(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        libm::sincos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        #[cfg(feature = "std")]
        {
            f64::sqrt(self)
        }
        #[cfg(not(feature = "std"))]
        {
            libm::sqrt(self)
        }
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        libm::fabs(self)
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    #[inline(always)]
    fn lit(x: f64) -> f32 {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sin(self) -> f32 {
        crate::trig::sin_cos(self).0
    }
    #[inline(always)]
    fn cos(self) -> f32 {
        crate::trig::sin_cos(self).1
    }
    #[inline(always)]
    fn sin_cos(self) -> (f32, f32) {
        crate::trig::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        #[cfg(feature = "std")]
        {
            f32::sqrt(self)
        }
        #[cfg(not(feature = "std"))]
        {
            libm::sqrtf(self)
        }
    }
    #[inline(always)]
    fn abs(self) -> f32 {
        libm::fabsf(self)
    }
    /// Compares bit patterns, which order non-negative floats as their values: two integer
    /// comparisons instead of two soft-float calls on chips without an FPU.
    #[inline(always)]
    fn clamp_abs(self, bound: f32) -> f32 {
        let bits = self.to_bits();
        let magnitude = bits & 0x7fff_ffff;
        if magnitude > bound.to_bits() && magnitude <= 0x7f80_0000 {
            f32::from_bits(bound.to_bits() | (bits & 0x8000_0000))
        } else {
            self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Real;

    /// The square root is the same value with or without the `std` feature: both are the
    /// correctly rounded IEEE square root (checked against libm's on bit patterns spread
    /// over every exponent, the signed zeros, infinities, NaN and negative numbers).
    #[test]
    fn square_roots_agree_with_libm() {
        let mut bits: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            bits
        };
        let specials = [
            0.0,
            -0.0,
            1.0,
            4.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -1.0,
        ];
        let values = specials
            .into_iter()
            .chain((0..100_000).map(|_| f64::from_bits(next())));
        for x in values {
            let (a, b) = (Real::sqrt(x), libm::sqrt(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "sqrt({x:e})"
            );
            let x = x as f32;
            let (a, b) = (Real::sqrt(x), libm::sqrtf(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "sqrtf({x:e})"
            );
        }
    }
}

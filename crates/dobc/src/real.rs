//! The float types the fixed-size observer computes in: `f64` (the default, bit for bit the
//! `std` observer) and `f32` (for cores with a single-precision FPU, such as the Cortex-M4F).

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A float type of the fixed-size observer: `f64` or `f32` (sealed).
///
/// It has only what the observer computes with, each an IEEE 754 operation of the type,
/// correctly rounded: `+ − × ÷`, negation, `max`/`min`/`clamp` with the semantics of the
/// inherent methods of `f64` (NaN and signed zeros included), and conversions from and to `f64`
/// (and from a sample count).
/// No fused multiply-add and no library function (`libm`), so an observer gives the same bits
/// on every target that has IEEE arithmetic, hardware or software.
pub trait Real:
    sealed::Sealed
    + Copy
    + Debug
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + AddAssign
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Send
    + Sync
    + 'static
    + crate::Lane<Scalar = Self>
{
    /// `+0.0`.
    const ZERO: Self;
    /// `1.0`.
    const ONE: Self;
    /// The type's name (`"f32"`, `"f64"`), for error messages.
    const NAME: &'static str;

    /// `x` rounded to nearest (ties to even); the identity for `f64`.
    fn from_f64(x: f64) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// `n` rounded to nearest (exact below `2²⁴` for `f32`, `2⁵³` for `f64`).
    fn from_u64(n: u64) -> Self;
    /// As `f64::max`: the larger, or the other operand if one is NaN.
    fn max(self, other: Self) -> Self;
    /// As `f64::min`: the smaller, or the other operand if one is NaN.
    fn min(self, other: Self) -> Self;
    /// As `f64::clamp`: `lo` if `self < lo`, `hi` if `self > hi`, else `self` (so NaN
    /// stays NaN and `±0` stay as they are). `lo ≤ hi`.
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// `|x|` (clears the sign bit).
    fn abs(self) -> Self;
    /// Neither infinite nor NaN.
    fn is_finite(self) -> bool;
}

macro_rules! real {
    ($t:ident) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const NAME: &'static str = stringify!($t);

            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn from_u64(n: u64) -> Self {
                n as $t
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                $t::max(self, other)
            }
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                $t::min(self, other)
            }
            #[inline(always)]
            fn clamp(self, lo: Self, hi: Self) -> Self {
                $t::clamp(self, lo, hi)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $t::abs(self)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
        }
    };
}

real!(f32);
real!(f64);

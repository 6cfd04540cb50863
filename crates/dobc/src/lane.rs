//! Lanes: one signal component of W runs side by side, so that one source serves a single run
//! and a batch of runs.
//!
//! The fixed-size observer ([`FixedObserver`](crate::FixedObserver)) and the plant blocks of
//! the workspace are written once over [`Lane`], and instantiated with
//! - `f64` or `f32`: one run (W = 1), as on a microcontroller;
//! - `[f64; W]`: W runs in an array, whose loops over lanes the compiler vectorises;
//! - [`F64x4`] (x86-64): four runs in one AVX register, for a batch of four.
//!
//! Every operation is one IEEE operation per lane, with the operands in the order they are
//! written (no fused multiply-add, no reassociation), so each lane of an instance has the bits
//! of the scalar instance on that lane's inputs.

use crate::Real;

/// One signal component of W runs, `Scalar` per run.
///
/// Values are only made from other values (the methods take `self`), so a register type needs
/// no constructor here: its first values, loaded with the proof that the CPU runs its
/// instructions, prove it for every value made from them.
pub trait Lane: Copy {
    /// The float of one run.
    type Scalar: Real;
    /// W, the runs side by side.
    const LANES: usize;
    /// A lane of this kind with `k` in every run (`self`'s values are not read).
    fn splat(self, k: Self::Scalar) -> Self;
    /// `self + o`, run by run.
    fn add(self, o: Self) -> Self;
    /// `self − o`, run by run.
    fn sub(self, o: Self) -> Self;
    /// `self · o`, run by run.
    fn mul(self, o: Self) -> Self;
    /// `−self` (the sign flipped), run by run.
    fn neg(self) -> Self;
    /// `f` applied to each run's value (a scalar function: a saturation, a table lookup).
    fn map(self, f: impl Fn(Self::Scalar) -> Self::Scalar) -> Self;
    /// `k · self`, run by run (`k` the left operand, as a matrix entry times a signal).
    #[inline(always)]
    fn scaled(self, k: Self::Scalar) -> Self {
        self.splat(k).mul(self)
    }
    /// The switching terms' saturation `sat(x) = clamp(x, −1, 1)`, run by run (NaN stays NaN,
    /// `−0.0` stays `−0.0`).
    #[inline(always)]
    fn sat(self) -> Self {
        self.map(|x| x.clamp(-Self::Scalar::ONE, Self::Scalar::ONE))
    }
}

macro_rules! scalar_lane {
    ($t:ty) => {
        impl Lane for $t {
            type Scalar = $t;
            const LANES: usize = 1;
            #[inline(always)]
            fn splat(self, k: $t) -> $t {
                k
            }
            #[inline(always)]
            fn add(self, o: $t) -> $t {
                self + o
            }
            #[inline(always)]
            fn sub(self, o: $t) -> $t {
                self - o
            }
            #[inline(always)]
            fn mul(self, o: $t) -> $t {
                self * o
            }
            #[inline(always)]
            fn neg(self) -> $t {
                -self
            }
            #[inline(always)]
            fn map(self, f: impl Fn($t) -> $t) -> $t {
                f(self)
            }
        }
    };
}

scalar_lane!(f32);
scalar_lane!(f64);

impl<const W: usize> Lane for [f64; W] {
    type Scalar = f64;
    const LANES: usize = W;
    #[inline(always)]
    fn splat(self, k: f64) -> Self {
        [k; W]
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        core::array::from_fn(|l| self[l] + o[l])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        core::array::from_fn(|l| self[l] - o[l])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        core::array::from_fn(|l| self[l] * o[l])
    }
    #[inline(always)]
    fn neg(self) -> Self {
        core::array::from_fn(|l| -self[l])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        core::array::from_fn(|l| f(self[l]))
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx::{Avx, F64x4};

#[cfg(target_arch = "x86_64")]
mod avx {
    use core::arch::x86_64::*;

    use super::Lane;

    /// Proof that the CPU runs AVX, the only way to make an [`F64x4`].
    #[derive(Clone, Copy, Debug)]
    pub struct Avx(());

    impl Avx {
        /// The token, if the CPU has AVX.
        #[cfg(feature = "std")]
        pub fn detect() -> Option<Self> {
            std::arch::is_x86_feature_detected!("avx").then_some(Self(()))
        }

        /// The token, unchecked.
        ///
        /// # Safety
        /// The CPU must run AVX.
        pub const unsafe fn new_unchecked() -> Self {
            Self(())
        }

        /// Four runs' values as one register.
        #[inline(always)]
        pub fn load(self, x: &[f64; 4]) -> F64x4 {
            // SAFETY: the token proves AVX; `x` has 4 elements.
            F64x4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
        }

        /// A register as four runs' values, for code that computes some steps with the
        /// intrinsics themselves (a shuffle) and the rest through [`Lane`].
        #[inline(always)]
        pub fn wrap(self, x: __m256d) -> F64x4 {
            F64x4(x)
        }
    }

    /// Four runs in one AVX register (lane l = run l). Made only through an [`Avx`] token, or
    /// from another `F64x4`, so every value proves that the CPU runs its instructions.
    #[derive(Clone, Copy, Debug)]
    pub struct F64x4(__m256d);

    impl F64x4 {
        /// The register, for the intrinsics.
        #[inline(always)]
        pub fn raw(self) -> __m256d {
            self.0
        }

        /// The four runs' values.
        #[inline(always)]
        pub fn store(self) -> [f64; 4] {
            let mut out = [0.0; 4];
            // SAFETY: a value of this type proves AVX; `out` has 4 elements.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }
    }

    // SAFETY (every method): `self` proves that the CPU runs AVX.
    impl Lane for F64x4 {
        type Scalar = f64;
        const LANES: usize = 4;
        #[inline(always)]
        fn splat(self, k: f64) -> Self {
            Self(unsafe { _mm256_set1_pd(k) })
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            Self(unsafe { _mm256_add_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            Self(unsafe { _mm256_sub_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            Self(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn neg(self) -> Self {
            Self(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
        #[inline(always)]
        fn map(self, f: impl Fn(f64) -> f64) -> Self {
            let a = self.store();
            let b = [f(a[0]), f(a[1]), f(a[2]), f(a[3])];
            Self(unsafe { _mm256_loadu_pd(b.as_ptr()) })
        }
        /// `x.clamp(−1, 1)` in two instructions: `max(−1, x)` is `−1 > x ? −1 : x` (so NaN
        /// stays NaN and ±0 stay as they are, as in clamp's `if x < −1`), then `min(1, ·)`
        /// likewise.
        #[inline(always)]
        fn sat(self) -> Self {
            Self(unsafe {
                _mm256_min_pd(
                    _mm256_set1_pd(1.0),
                    _mm256_max_pd(_mm256_set1_pd(-1.0), self.0),
                )
            })
        }
    }
}

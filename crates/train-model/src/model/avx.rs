//! [`FixedPlant::acceleration`] in explicit AVX registers, four units per register, for a
//! unit count that is a multiple of 4 (up to 48): the form the fixed-size simulation loop of a
//! long train (n = 8, 12, 24, 48) calls from its AVX build.
//!
//! Left to the auto-vectoriser, the whole-array steps of `acceleration` come out as a mix of
//! 4-, 2- and 1-wide operations with shuffles between them (the coupler force needs each
//! unit's neighbour, which is one element over); here every step is one operation per
//! register and a neighbour is two shuffles. Each unit sees the operations of `acceleration`
//! in its order (no fused multiply-add, no reassociation), so the bits are the same; the one
//! operation left out is the drag term's `− 0.0` on every unit but the first, which is the
//! identity for every value.
//!
//! Every function is `unsafe` for one reason only, that the CPU must support AVX; inside,
//! the intrinsics are called without a block of their own. The functions are
//! `#[inline(always)]` and carry no `#[target_feature]` of their own (the two attributes do
//! not combine on stable Rust, and with `#[target_feature]` alone LLVM kept them out of line
//! in the n = 12 loop): call them from a function compiled with AVX
//! (`#[target_feature(enable = "avx")]`), into which they and the intrinsics inline. From
//! other code they still give the same results, with each intrinsic a call.
#![allow(unsafe_op_in_unsafe_fn)]

use core::arch::x86_64::*;

use dobc::Avx;

use super::{FixedPlant, unit_force};

/// Units up to 4 × this.
const MAX_REGS: usize = 12;

/// Units `4r .. 4r + 4` of `a`.
#[inline(always)]
unsafe fn load<const N: usize>(a: &[f64; N], r: usize) -> __m256d {
    _mm256_loadu_pd(a[4 * r..4 * r + 4].as_ptr())
}

/// Each element's successor, `[cur₁, cur₂, cur₃, hi₀]`, `hi` being the register after `cur`.
#[inline(always)]
unsafe fn successor(cur: __m256d, hi: __m256d) -> __m256d {
    let t = _mm256_permute2f128_pd::<0x21>(cur, hi);
    _mm256_shuffle_pd::<0b0101>(cur, t)
}

/// Each element's predecessor, `[lo₃, cur₀, cur₁, cur₂]`, `lo` being the register before `cur`.
#[inline(always)]
unsafe fn predecessor(lo: __m256d, cur: __m256d) -> __m256d {
    let t = _mm256_permute2f128_pd::<0x21>(lo, cur);
    _mm256_shuffle_pd::<0b0101>(t, cur)
}

impl<const N: usize> FixedPlant<'_, N> {
    /// [`acceleration`](Self::acceleration) (bit for bit), with four units per AVX register
    /// when `N` is a multiple of 4 up to 48; for any other `N` it calls `acceleration`.
    ///
    /// # Safety
    /// The CPU must support AVX (`is_x86_feature_detected!("avx")`). Call it from a function
    /// compiled with AVX, so that it inlines (module documentation).
    #[inline(always)]
    pub unsafe fn acceleration_avx(
        &self,
        x: &[f64; N],
        v: &[f64; N],
        u: &[f64; N],
        o: &[f64; N],
    ) -> [f64; N] {
        let regs = N / 4;
        if N % 4 != 0 || regs > MAX_REGS {
            return self.acceleration(x, v, u, o);
        }
        // SAFETY: this function's contract, the CPU runs AVX.
        let avx = Avx::new_unchecked();
        let zero = _mm256_setzero_pd();
        let (kappa, spacing) = (_mm256_set1_pd(self.kappa), _mm256_set1_pd(self.spacing));
        // f: the coupler force behind each unit, 0.0 behind the last (acceleration computes
        // it on the last unit's own position and overwrites it, as the blend does here).
        let mut f = [zero; MAX_REGS];
        for r in 0..regs {
            let cur = load(x, r);
            let hi = if r + 1 < regs { load(x, r + 1) } else { zero };
            let d = _mm256_sub_pd(_mm256_sub_pd(cur, successor(cur, hi)), spacing);
            f[r] = _mm256_mul_pd(kappa, d);
        }
        f[regs - 1] = _mm256_blend_pd::<0b1000>(f[regs - 1], zero);
        let drag0 = self.drag * v[0] * v[0];
        let mut force = [zero; MAX_REGS];
        for r in 0..regs {
            let f_front = predecessor(if r > 0 { f[r - 1] } else { zero }, f[r]);
            let mut fr = unit_force(
                avx.wrap(load(&self.rho, r)),
                avx.wrap(load(u, r)),
                avx.wrap(f[r]),
                avx.wrap(f_front),
                avx.wrap(load(&self.const_force, r)),
                avx.wrap(load(&self.m_b, r)),
                avx.wrap(load(v, r)),
                avx.wrap(load(o, r)),
            )
            .raw();
            // − drag: drag₀ on the first unit, 0.0 on the others, and x − 0.0 is x for every
            // x (−0.0, ±∞ and NaN included), so only the first unit's lane subtracts. (A
            // [drag₀, 0, 0, 0] register would compile to a register vmovq, which valgrind
            // 3.19, how the loop's instructions are counted, cannot decode.)
            if r == 0 {
                fr = _mm256_blend_pd::<0b0001>(fr, _mm256_sub_pd(fr, _mm256_set1_pd(drag0)));
            }
            force[r] = fr;
        }
        if let Some(track) = self.track {
            let per_kg: [f64; N] = core::array::from_fn(|i| self.masses[i] * track.per_kg(x[i]));
            for (r, force) in force.iter_mut().enumerate().take(regs) {
                *force = _mm256_sub_pd(*force, load(&per_kg, r));
            }
        }
        let mut dv = [0.0; N];
        for (r, force) in force.iter().enumerate().take(regs) {
            let a = _mm256_mul_pd(*force, load(&self.inv_m, r));
            _mm256_storeu_pd(dv[4 * r..4 * r + 4].as_mut_ptr(), a);
        }
        dv
    }
}

#[cfg(test)]
mod tests {
    use crate::model::tests::model;

    /// Bits, with every NaN as one value (Rust leaves a NaN result's sign and payload open).
    fn bits<const N: usize>(a: &[f64; N]) -> [u64; N] {
        a.map(|x| {
            if x.is_nan() {
                f64::NAN.to_bits()
            } else {
                x.to_bits()
            }
        })
    }

    fn check<const N: usize>() {
        const SPECIAL: [f64; 6] = [f64::NAN, f64::INFINITY, -0.0, 0.0, 1e300, -1e-310];
        for segmented in [false, true] {
            let m = model(N, segmented);
            let f = m.fixed::<N>().unwrap();
            for k in 0..60 {
                let g = |i: usize| ((k * 5 + i * 11) as f64 * 0.41).sin();
                let special = |i: usize, v: f64| {
                    if k % 9 == 4 && (i + k) % 4 == 0 {
                        SPECIAL[(i + k) % SPECIAL.len()]
                    } else {
                        v
                    }
                };
                let x: [f64; N] =
                    std::array::from_fn(|i| special(i, 150.0 + 60.0 * g(i) - 46.6 * i as f64));
                let v: [f64; N] = std::array::from_fn(|i| special(i + 1, 15.0 + g(i + 3)));
                let u: [f64; N] = std::array::from_fn(|i| special(i + 2, 1e5 * g(i + 6)));
                let o: [f64; N] = std::array::from_fn(|i| special(i + 3, 5e3 * g(i + 9)));
                // SAFETY: the caller checked that the CPU supports AVX.
                let a = unsafe { f.acceleration_avx(&x, &v, &u, &o) };
                assert_eq!(
                    bits(&a),
                    bits(&f.acceleration(&x, &v, &u, &o)),
                    "n = {N}, segmented = {segmented}, sample {k}"
                );
            }
        }
    }

    /// `acceleration_avx` is `acceleration` bit for bit: in registers for n = 4, 8, 12, 16,
    /// 24, 48, through the fallback for n = 3 and 6; with a constant and with a segmented
    /// track.
    #[test]
    fn acceleration_avx_is_acceleration_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("SKIPPED: this CPU has no AVX; acceleration_avx cannot run here");
            return;
        }
        check::<3>();
        check::<4>();
        check::<6>();
        check::<8>();
        check::<12>();
        check::<16>();
        check::<24>();
        check::<48>();
    }
}

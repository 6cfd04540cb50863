//! The [`FixedObserver`] methods in explicit AVX registers, four channels per register, for
//! chain plants (`NX = 2M`, the train) with `M` a multiple of 4 up to 48: what a fixed-size
//! simulation loop of a long train (n = 8, 12, 24, 48) calls from its AVX build.
//!
//! Left to the auto-vectoriser, the band products come out as a mix of 4-, 2- and 1-wide
//! operations with shuffles and stack copies between them (a band reads each channel's
//! neighbours, one element over). Here the neighbours of X are formed once per call, two
//! shuffles a register, and every other step is one operation per register. Each channel sees
//! the operations of the portable method in its order (no fused multiply-add, no
//! reassociation), so the bits are the same; `sat` is `max` then `min` with the operands in
//! the order that makes them `f64::clamp` (NaN and signed zeros included).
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

use super::{FixedObserver, FixedRows};
use crate::{Avx, F64x4, Real, terms};

/// Channels up to 4 × this.
pub(super) const MAX_REGS: usize = 12;

type Regs = [__m256d; MAX_REGS];

/// Channels `4r .. 4r + 4` of `a`, from `a[at]` on.
#[inline(always)]
unsafe fn load<const L: usize>(a: &[f64; L], at: usize) -> __m256d {
    _mm256_loadu_pd(a[at..at + 4].as_ptr())
}

/// `x` as a lane value, for the strategies' terms (`crate::terms`). Safety: as every function
/// here, the CPU runs AVX.
#[inline(always)]
unsafe fn reg(x: __m256d) -> F64x4 {
    Avx::new_unchecked().wrap(x)
}

#[inline(always)]
unsafe fn load_all<const L: usize>(a: &[f64; L], from: usize, regs: usize) -> Regs {
    let mut v = [_mm256_setzero_pd(); MAX_REGS];
    for (r, v) in v.iter_mut().enumerate().take(regs) {
        *v = load(a, from + 4 * r);
    }
    v
}

#[inline(always)]
unsafe fn store_all<const M: usize>(v: &Regs, regs: usize) -> [f64; M] {
    let mut a = [0.0; M];
    for (r, v) in v.iter().enumerate().take(regs) {
        _mm256_storeu_pd(a[4 * r..4 * r + 4].as_mut_ptr(), *v);
    }
    a
}

/// X split into its positions and speeds, with each position's neighbours (`+0.0` beyond
/// either end, as the portable band products).
struct Split {
    pos: Regs,
    vel: Regs,
    prev: Regs,
    next: Regs,
}

#[inline(always)]
unsafe fn split<const M: usize, const NX: usize>(X: &[f64; NX], regs: usize) -> Split {
    let zero = _mm256_setzero_pd();
    let pos = load_all(X, 0, regs);
    let vel = load_all(X, M, regs);
    let (mut prev, mut next) = ([zero; MAX_REGS], [zero; MAX_REGS]);
    for r in 0..regs {
        let lo = if r > 0 { pos[r - 1] } else { zero };
        let hi = if r + 1 < regs { pos[r + 1] } else { zero };
        // [lo₃, cur₀, cur₁, cur₂] and [cur₁, cur₂, cur₃, hi₀].
        prev[r] = _mm256_shuffle_pd::<0b0101>(_mm256_permute2f128_pd::<0x21>(lo, pos[r]), pos[r]);
        next[r] = _mm256_shuffle_pd::<0b0101>(pos[r], _mm256_permute2f128_pd::<0x21>(pos[r], hi));
    }
    Split {
        pos,
        vel,
        prev,
        next,
    }
}

/// `out += rows·X`, as `FixedRows::add_mul` (a chain or a speed diagonal; the caller has
/// checked that `rows` is not dense).
#[inline(always)]
unsafe fn add_mul<const M: usize, const NX: usize>(
    rows: &FixedRows<M, NX, f64>,
    out: &mut Regs,
    x: &Split,
    regs: usize,
) {
    match rows {
        FixedRows::Chain(_, speed, c) => {
            for r in 0..regs {
                let at = 4 * r;
                let mut o = _mm256_add_pd(out[r], _mm256_mul_pd(load(&c.sub, at), x.prev[r]));
                o = _mm256_add_pd(o, _mm256_mul_pd(load(&c.diag, at), x.pos[r]));
                o = _mm256_add_pd(o, _mm256_mul_pd(load(&c.sup, at), x.next[r]));
                out[r] = _mm256_add_pd(o, _mm256_mul_pd(load(speed, at), x.vel[r]));
            }
        }
        FixedRows::SpeedDiag(diag) => {
            for r in 0..regs {
                out[r] = _mm256_add_pd(out[r], _mm256_mul_pd(load(diag, 4 * r), x.vel[r]));
            }
        }
        FixedRows::Dense(_) => unreachable!("FixedObserver::blocked excludes dense rows"),
    }
}

/// The portable method, out of line: inlined, its code would hold registers that the AVX
/// path then spills (measured at n = 12: 9 stores and loads per call).
#[cold]
#[inline(never)]
fn cold<T>(f: impl FnOnce() -> T) -> T {
    f()
}

impl<const M: usize, const NX: usize, T: Real> FixedObserver<M, NX, T> {
    /// Whether the AVX forms apply to this structure: `NX = 2M`, `M` a multiple of 4 up to
    /// 48, `L·B` diagonal and every matrix a chain or a speed diagonal (the forms exist for
    /// `T = f64` only).
    pub(super) fn blockable(&self) -> bool {
        let banded = |r: &FixedRows<M, NX, T>| !matches!(r, FixedRows::Dense(_));
        NX == 2 * M
            && M % 4 == 0
            && M / 4 <= MAX_REGS
            && self.neg_LB_off.is_none()
            && banded(&self.L)
            && banded(&self.neg_G)
            && banded(&self.H)
            && banded(&self.Bplus)
    }
}

/// The AVX forms, `f64` only.
impl<const M: usize, const NX: usize> FixedObserver<M, NX, f64> {
    /// [`d_hat`](Self::d_hat), bit for bit, four channels per AVX register when the observer
    /// has that form (chain plant, `M` a multiple of 4 up to 48, diagonal `L·B`); otherwise
    /// it calls `d_hat`.
    ///
    /// # Safety
    /// The CPU must support AVX (`is_x86_feature_detected!("avx")`). Call it from a function
    /// compiled with AVX, so that it inlines (module documentation).
    #[inline(always)]
    pub unsafe fn d_hat_avx(&self, P: &[f64; M], X: &[f64; NX]) -> [f64; M] {
        if !self.blocked {
            return cold(|| self.d_hat(P, X));
        }
        let regs = M / 4;
        let x = split::<M, NX>(X, regs);
        let mut d = load_all(P, 0, regs);
        add_mul(&self.L, &mut d, &x, regs);
        store_all(&d, regs)
    }

    /// [`derivative_tdobc`](Self::derivative_tdobc) in AVX registers, as
    /// [`d_hat_avx`](Self::d_hat_avx).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn derivative_tdobc_avx(
        &self,
        P: &[f64; M],
        X: &[f64; NX],
        w_m: &[f64; M],
        dP: &mut [f64; M],
    ) {
        if !self.blocked {
            return cold(|| self.derivative_tdobc(P, X, w_m, dP));
        }
        let regs = M / 4;
        let x = split::<M, NX>(X, regs);
        let mut p = [_mm256_setzero_pd(); MAX_REGS];
        for (r, p) in p.iter_mut().enumerate().take(regs) {
            let pw = _mm256_add_pd(load(P, 4 * r), load(w_m, 4 * r));
            *p = terms::tdobc(reg(load(&self.neg_LB_diag, 4 * r)), reg(pw)).raw();
        }
        add_mul(&self.neg_G, &mut p, &x, regs);
        *dP = store_all(&p, regs);
    }

    /// [`derivative_oracle`](Self::derivative_oracle) in AVX registers, as
    /// [`d_hat_avx`](Self::d_hat_avx).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn derivative_oracle_avx(
        &self,
        P: &[f64; M],
        X: &[f64; NX],
        w_m: &[f64; M],
        e_true: &[f64; M],
        dP: &mut [f64; M],
    ) {
        if !self.blocked {
            return cold(|| self.derivative_oracle(P, X, w_m, e_true, dP));
        }
        if self.g.c == 0.0 {
            return self.derivative_tdobc_avx(P, X, w_m, dP);
        }
        let regs = M / 4;
        let (c, k) = (
            reg(_mm256_set1_pd(self.g.c)),
            reg(_mm256_set1_pd(self.g.inv_delta)),
        );
        let x = split::<M, NX>(X, regs);
        let mut p = [_mm256_setzero_pd(); MAX_REGS];
        for (r, p) in p.iter_mut().enumerate().take(regs) {
            let at = 4 * r;
            let (g, e) = (reg(load(&self.neg_LB_diag, at)), reg(load(e_true, at)));
            *p = terms::oracle(g, reg(load(P, at)), reg(load(w_m, at)), e, c, k).raw();
        }
        add_mul(&self.neg_G, &mut p, &x, regs);
        *dP = store_all(&p, regs);
    }

    /// [`derivative_causal`](Self::derivative_causal) in AVX registers, as
    /// [`d_hat_avx`](Self::d_hat_avx).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn derivative_causal_avx(
        &self,
        P: &[f64; M],
        zeta: &[f64; M],
        X: &[f64; NX],
        w_m: &[f64; M],
        dP: &mut [f64; M],
        dzeta: &mut [f64; M],
    ) {
        let k = [self.g.ell_inv_delta; M];
        self.derivative_robust_avx(P, zeta, X, w_m, &k, dP, dzeta);
    }

    /// [`derivative_robust`](Self::derivative_robust) in AVX registers, as
    /// [`d_hat_avx`](Self::d_hat_avx).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    pub unsafe fn derivative_robust_avx(
        &self,
        P: &[f64; M],
        zeta: &[f64; M],
        X: &[f64; NX],
        w_m: &[f64; M],
        ell_inv_delta: &[f64; M],
        dP: &mut [f64; M],
        dzeta: &mut [f64; M],
    ) {
        if !self.blocked {
            return cold(|| self.derivative_robust(P, zeta, X, w_m, ell_inv_delta, dP, dzeta));
        }
        let regs = M / 4;
        let x = split::<M, NX>(X, regs);
        let sign = _mm256_set1_pd(-0.0);
        // r = B⁺X − ζ, from −ζ.
        let mut res = load_all(zeta, 0, regs);
        for r in res.iter_mut().take(regs) {
            *r = _mm256_xor_pd(*r, sign);
        }
        add_mul(&self.Bplus, &mut res, &x, regs);
        let (c, ell) = (
            reg(_mm256_set1_pd(self.g.c)),
            reg(_mm256_set1_pd(self.g.ell)),
        );
        let (mut p, mut z) = (
            [_mm256_setzero_pd(); MAX_REGS],
            [_mm256_setzero_pd(); MAX_REGS],
        );
        for r in 0..regs {
            let at = 4 * r;
            let (g, k) = (
                reg(load(&self.neg_LB_diag, at)),
                reg(load(ell_inv_delta, at)),
            );
            let pw = reg(_mm256_add_pd(load(P, at), load(w_m, at)));
            let (dp, dz) = terms::causal(g, pw, reg(res[r]), c, ell, k);
            (p[r], z[r]) = (dp.raw(), dz.raw());
        }
        add_mul(&self.H, &mut z, &x, regs);
        add_mul(&self.neg_G, &mut p, &x, regs);
        *dP = store_all(&p, regs);
        *dzeta = store_all(&z, regs);
    }
}

//! The right-hand side of a single run (W = 1) in explicit AVX registers, four units per
//! register, for the long trains whose unit count is a whole number of registers
//! ([`blocked`](super::kernel::blocked)).
//!
//! Left to the auto-vectoriser, the whole-array steps of [`Kernel::rhs`] come out as a mix of
//! 4-, 2- and 1-wide operations with shuffles and stack copies between them, because the
//! couplers and the observer's bands read each unit's neighbour, one element over (at
//! n = 12, writing the steps out here took a fifth of the instructions of a run away). Here every step is one operation per
//! register: the plant and the observer through their own AVX forms
//! (`FixedPlant::acceleration_avx`, `FixedObserver::*_avx`), K X through
//! [`mul_columns`], and the rest below. Each unit sees the operations of [`Kernel::rhs`] in
//! its order (no fused multiply-add, no reassociation), so the bits are the same.
//!
//! [`Kernel::rhs_blocked`] is a function of its own, not inlined into the RK4 loop: the loop
//! with four inlined evaluations needs more registers than there are and spills (measured at
//! n = 12: 4 % more instructions than with calls).

use std::arch::x86_64::*;

use super::kernel::{Kernel, MAX_REGISTERS, Signals};
use super::plant::AtTime;
use crate::kernel::{as_lanes, flat, flat_mut};
use crate::runner::code::{ORACLE, TDOBC};

/// Elements `at .. at + 4` of `a`.
#[target_feature(enable = "avx")]
#[inline]
fn load<const L: usize>(a: &[f64; L], at: usize) -> __m256d {
    // SAFETY: the slice is 4 elements long (or the indexing panics).
    unsafe { _mm256_loadu_pd(a[at..at + 4].as_ptr()) }
}

#[target_feature(enable = "avx")]
#[inline]
fn store<const L: usize>(a: &mut [f64; L], at: usize, v: __m256d) {
    // SAFETY: the slice is 4 elements long (or the indexing panics).
    unsafe { _mm256_storeu_pd(a[at..at + 4].as_mut_ptr(), v) }
}

/// [`crate::kernel::mul_columns`] for N a multiple of 4, up to 4·[`MAX_REGISTERS`]: each lane
/// holds one row's sum, from 0.0, one rounded multiply and one rounded add per term, j
/// increasing (the scalar row's operations, so its bits).
///
/// Left to itself, LLVM splits the rows of `mul_columns` differently at each RK4 stage
/// (sometimes one 4-wide and four 2-wide registers for 12 rows, half again as many
/// instructions); here every stage gets N/4 registers of 4 rows, in blocks of at most
/// [`ROW_BLOCK`] registers that stay in registers over all columns (with all 12 registers of
/// n = 48 at once, the sums went through the stack and the product waited on store-to-load
/// latency).
#[target_feature(enable = "avx")]
#[inline]
pub(super) fn mul_columns<const N: usize, const NX: usize>(
    M: &[[f64; N]; NX],
    x: &[f64; NX],
) -> [f64; N] {
    let regs = N / 4;
    assert!(regs <= MAX_REGISTERS && 4 * regs == N);
    let mut out = [0.0; N];
    // The block sizes as constants, so that every loop over registers unrolls.
    match regs {
        1 => rows::<N, NX, 1>(M, x, 0, &mut out),
        2 => rows::<N, NX, 2>(M, x, 0, &mut out),
        3 => rows::<N, NX, 3>(M, x, 0, &mut out),
        4 => rows::<N, NX, 4>(M, x, 0, &mut out),
        5 => rows::<N, NX, 5>(M, x, 0, &mut out),
        _ => {
            let mut first = 0;
            while first + ROW_BLOCK <= regs {
                rows::<N, NX, ROW_BLOCK>(M, x, first, &mut out);
                first += ROW_BLOCK;
            }
            for r in first..regs {
                rows::<N, NX, 1>(M, x, r, &mut out);
            }
        }
    }
    out
}

/// Registers of rows that [`mul_columns`] sums together: six sums, a broadcast and a product
/// fit in the 16 AVX registers.
const ROW_BLOCK: usize = 6;

/// Rows `4·first .. 4·(first + B)` of `M x` into `out`.
#[target_feature(enable = "avx")]
#[inline]
fn rows<const N: usize, const NX: usize, const B: usize>(
    M: &[[f64; N]; NX],
    x: &[f64; NX],
    first: usize,
    out: &mut [f64; N],
) {
    let mut acc = [_mm256_setzero_pd(); B];
    // Eight columns per round (the loop counter and branch are then a fifth of what one
    // column per round costs).
    let mut j = 0;
    while j + 8 <= NX {
        for c in j..j + 8 {
            column(&mut acc, &M[c], x[c], first);
        }
        j += 8;
    }
    for c in j..NX {
        column(&mut acc, &M[c], x[c], first);
    }
    for (a, acc) in acc.iter().enumerate() {
        store(out, 4 * (first + a), *acc);
    }
}

/// `acc[a] += m[4(first + a) ..][..4]·x_c` for every a.
#[target_feature(enable = "avx")]
#[inline]
fn column<const N: usize, const B: usize>(
    acc: &mut [__m256d; B],
    m: &[f64; N],
    xc: f64,
    first: usize,
) {
    let xb = _mm256_set1_pd(xc);
    for (a, acc) in acc.iter_mut().enumerate() {
        *acc = _mm256_add_pd(*acc, _mm256_mul_pd(load(m, 4 * (first + a)), xb));
    }
}

impl<const N: usize, const NX: usize, const W: usize> Kernel<'_, N, NX, W> {
    /// [`Kernel::rhs`] of a single run (W = 1) for [`blocked`](super::kernel::blocked) N, bit
    /// for bit.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[target_feature(enable = "avx")]
    #[inline(never)]
    pub(super) unsafe fn rhs_blocked<const D: usize, const S: u8, const TRUTH: bool>(
        &self,
        at: &AtTime<N, W>,
        y: &[[f64; W]; D],
        dy: &mut [[f64; W]; D],
        sig: &mut Signals<N, W>,
    ) {
        let regs = N / 4;
        assert!(4 * regs == N && regs <= MAX_REGISTERS && NX == 2 * N);
        let (y, dy, o) = (flat(y), flat_mut(dy), flat(&at.o));
        let r = at.r;
        let X: &[f64; NX] = y[..NX].try_into().unwrap();
        let P: &[f64; N] = y[NX..NX + N].try_into().unwrap();
        let (rx, rv, ra) = (
            _mm256_set1_pd(r.x),
            _mm256_set1_pd(r.v),
            _mm256_set1_pd(r.a),
        );
        let (mut sx, mut sv) = ([0.0; N], [0.0; N]);
        for q in (0..N).step_by(4) {
            let x = _mm256_add_pd(load(X, q), rx);
            store(&mut sx, q, _mm256_sub_pd(x, load(&self.plant.offset, q)));
            store(&mut sv, q, _mm256_add_pd(load(X, N + q), rv));
        }
        // SAFETY (the `_avx` calls): this function runs on AVX CPUs only.
        let d_hat = unsafe { self.obs.d_hat_avx(P, X) };
        let kx = mul_columns(&self.KT, X);
        let mut u = [0.0; N];
        for q in (0..N).step_by(4) {
            let ue_dh = _mm256_sub_pd(load(&at.u_e, q), load(&d_hat, q));
            let v = _mm256_mul_pd(ue_dh, load(&self.inv_rho_hat, q));
            store(&mut u, q, _mm256_add_pd(v, load(&kx, q)));
        }
        let dv = unsafe { self.plant.plant.acceleration_avx(&sx, &sv, &u, o) };
        let (dX, dz) = dy.split_at_mut(NX);
        let dX: &mut [f64; NX] = dX.try_into().unwrap();
        let (dP, dzeta) = dz.split_at_mut(N);
        let dP: &mut [f64; N] = dP.try_into().unwrap();
        let mut w_m = [0.0; N];
        for q in (0..N).step_by(4) {
            store(dX, q, _mm256_sub_pd(load(&sv, q), rv));
            store(dX, N + q, _mm256_sub_pd(load(&dv, q), ra));
            let ru = _mm256_mul_pd(load(&self.rho_hat, q), load(&u, q));
            store(&mut w_m, q, _mm256_sub_pd(ru, load(&at.u_e, q)));
        }
        // The sample's signals go straight into `sig` (a whole Signals is 392 bytes at n = 12,
        // which LLVM copies by a call to memcpy).
        let mut e = [0.0; N];
        if TRUTH {
            sig.power[0] = self.truth_blocked(
                X,
                dX,
                &w_m,
                &d_hat,
                &u,
                &sv,
                flat_mut(&mut sig.d),
                flat_mut(&mut sig.e),
            );
            *flat_mut(&mut sig.d_hat) = d_hat;
            *flat_mut(&mut sig.u) = u;
            if S == ORACLE {
                e = *flat(&sig.e);
            }
        } else if S == ORACLE {
            let mut d = [0.0; N];
            self.truth_blocked(X, dX, &w_m, &d_hat, &u, &sv, &mut d, &mut e);
        }
        match S {
            TDOBC => unsafe { self.obs.derivative_tdobc_avx(P, X, &w_m, dP) },
            ORACLE => unsafe { self.obs.derivative_oracle_avx(P, X, &w_m, &e, dP) },
            _ => {
                let zeta: &[f64; N] = y[NX + N..NX + 2 * N].try_into().unwrap();
                let dzeta: &mut [f64; N] = (&mut dzeta[..N]).try_into().unwrap();
                unsafe { self.obs.derivative_causal_avx(P, zeta, X, &w_m, dP, dzeta) };
            }
        }
    }

    /// The truth of [`PlantLanes::truth_of`](super::PlantLanes) in registers when [A X]_v is a
    /// [`VelocityChain`](crate::kernel::VelocityChain) (the power is still summed one unit after
    /// another, as there): d and e into `d` and `e`, the power returned.
    #[target_feature(enable = "avx")]
    #[inline]
    fn truth_blocked(
        &self,
        X: &[f64; NX],
        dX: &[f64; NX],
        w_m: &[f64; N],
        d_hat: &[f64; N],
        u: &[f64; N],
        sv: &[f64; N],
        d: &mut [f64; N],
        e: &mut [f64; N],
    ) -> f64 {
        let pl = &self.plant;
        let Some(c) = &pl.a_v_chain else {
            let power;
            (*d, *e, power) = cold(|| {
                let (d, e, power) = pl.truth_of(
                    as_lanes(X),
                    as_lanes(dX),
                    as_lanes(sv),
                    as_lanes(u),
                    as_lanes(w_m),
                    as_lanes(d_hat),
                );
                (*flat(&d), *flat(&e), power[0])
            });
            return power;
        };
        let regs = N / 4;
        let zero = _mm256_setzero_pd();
        let mut p = [0.0; N];
        for r in 0..regs {
            let q = 4 * r;
            let x = load(X, q);
            let lo = if r > 0 { load(X, q - 4) } else { zero };
            let hi = if r + 1 < regs { load(X, q + 4) } else { zero };
            // ((((0.0 + sub·x_{i−1}) + diag·x_i) + sup·x_{i+1}) + speed·ṽ_i), VelocityChain::mul.
            let mut ax = _mm256_add_pd(zero, _mm256_mul_pd(load(&c.sub, q), predecessor(lo, x)));
            ax = _mm256_add_pd(ax, _mm256_mul_pd(load(&c.diag, q), x));
            ax = _mm256_add_pd(ax, _mm256_mul_pd(load(&c.sup, q), successor(x, hi)));
            ax = _mm256_add_pd(ax, _mm256_mul_pd(load(&c.speed, q), load(X, N + q)));
            let m = _mm256_mul_pd(load(&pl.masses, q), _mm256_sub_pd(load(dX, N + q), ax));
            let dr = _mm256_sub_pd(m, load(w_m, q));
            store(d, q, dr);
            store(e, q, _mm256_sub_pd(load(d_hat, q), dr));
            let ru = _mm256_mul_pd(load(&pl.rho, q), load(u, q));
            store(&mut p, q, _mm256_mul_pd(ru, load(sv, q)));
        }
        let mut power = 0.0;
        for p in p {
            power += p;
        }
        power
    }
}

/// The portable form, out of line (inlined, its code would hold registers that the AVX path
/// then spills).
#[cold]
#[inline(never)]
fn cold<T>(f: impl FnOnce() -> T) -> T {
    f()
}

/// Each element's predecessor, `[lo₃, cur₀, cur₁, cur₂]`, `lo` being the register before `cur`.
#[target_feature(enable = "avx")]
#[inline]
fn predecessor(lo: __m256d, cur: __m256d) -> __m256d {
    _mm256_shuffle_pd::<0b0101>(_mm256_permute2f128_pd::<0x21>(lo, cur), cur)
}

/// Each element's successor, `[cur₁, cur₂, cur₃, hi₀]`, `hi` being the register after `cur`.
#[target_feature(enable = "avx")]
#[inline]
fn successor(cur: __m256d, hi: __m256d) -> __m256d {
    _mm256_shuffle_pd::<0b0101>(cur, _mm256_permute2f128_pd::<0x21>(cur, hi))
}

//! Level-3 BLAS: `dgemm_`, `dsyrk_`, `dsyr2k_`.
//!
//! Argument errors: the reference BLAS calls `xerbla`, which prints and
//! stops the program. Here a bad argument makes the routine return without
//! touching any output, since aborting a solver from a library is worse than
//! leaving `C` unchanged, and BLAS has no `info` to report through.
//! The checks and their order are the reference ones.

use core::ffi::c_char;

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, MatRef, Par};

use crate::util::{
    char_arg, f64_arg, guarded, int_arg, mat_mut, mat_ref, scale_rect, scale_triangle,
};

/// `true` for a transposing flag ('T' or 'C', real data), `false` for 'N'.
#[inline]
fn trans_flag(c: Option<u8>) -> Option<bool> {
    match c {
        Some(b'N') => Some(false),
        Some(b'T') | Some(b'C') => Some(true),
        _ => None,
    }
}

/// `true` for 'U', `false` for 'L'.
#[inline]
pub(crate) fn uplo_flag(c: Option<u8>) -> Option<bool> {
    match c {
        Some(b'U') => Some(true),
        Some(b'L') => Some(false),
        _ => None,
    }
}

/// `C := alpha * op(A) * op(B) + beta * C` (reference BLAS `DGEMM`).
///
/// `op(X)` is `X` for 'N' and `Xᵀ` for 'T' or 'C'. With `beta = 0`, `C` is
/// not read (it may hold NaN); with `alpha = 0`, `A` and `B` are not read.
///
/// # Safety
/// Every pointer must be valid as for the reference BLAS: scalars readable,
/// `A`, `B` readable and `C` writable over their leading-dimension extents.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dgemm_(
    transa: *const c_char,
    transb: *const c_char,
    m: *const i32,
    n: *const i32,
    k: *const i32,
    alpha: *const f64,
    a: *const f64,
    lda: *const i32,
    b: *const f64,
    ldb: *const i32,
    beta: *const f64,
    c: *mut f64,
    ldc: *const i32,
) {
    let _ = guarded(|| unsafe {
        let (Some(ta), Some(tb)) = (trans_flag(char_arg(transa)), trans_flag(char_arg(transb)))
        else {
            return;
        };
        let (m, n, k) = (int_arg(m), int_arg(n), int_arg(k));
        let (lda, ldb, ldc) = (int_arg(lda), int_arg(ldb), int_arg(ldc));
        let nrowa = if ta { k } else { m };
        let nrowb = if tb { n } else { k };
        if m < 0 || n < 0 || k < 0 {
            return;
        }
        if lda < nrowa.max(1) || ldb < nrowb.max(1) || ldc < m.max(1) {
            return;
        }
        let (alpha, beta) = (f64_arg(alpha), f64_arg(beta));
        let (m, n, k) = (m as usize, n as usize, k as usize);
        let (lda, ldb, ldc) = (lda as usize, ldb as usize, ldc as usize);
        if m == 0 || n == 0 || ((alpha == 0.0 || k == 0) && beta == 1.0) {
            return;
        }
        if alpha == 0.0 || k == 0 {
            scale_rect(c, m, n, ldc, beta);
            return;
        }
        let a = op(mat_ref(a, nrowa as usize, if ta { m } else { k }, lda), ta);
        let b = op(mat_ref(b, nrowb as usize, if tb { k } else { n }, ldb), tb);
        let accum = accumulate(beta, || scale_rect(c, m, n, ldc, beta));
        matmul(mat_mut(c, m, n, ldc), accum, a, b, alpha, Par::Seq);
    });
}

/// `C := alpha * A * Aᵀ + beta * C` ('N') or `alpha * Aᵀ * A + beta * C`
/// ('T'/'C') on the `uplo` triangle of `C` only (reference BLAS `DSYRK`).
///
/// # Safety
/// As for the reference BLAS (see [`dgemm_`]).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dsyrk_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const i32,
    k: *const i32,
    alpha: *const f64,
    a: *const f64,
    lda: *const i32,
    beta: *const f64,
    c: *mut f64,
    ldc: *const i32,
) {
    let _ = guarded(|| unsafe {
        let Some(upper) = uplo_flag(char_arg(uplo)) else {
            return;
        };
        let Some(t) = trans_flag(char_arg(trans)) else {
            return;
        };
        let (n, k, lda, ldc) = (int_arg(n), int_arg(k), int_arg(lda), int_arg(ldc));
        let nrowa = if t { k } else { n };
        if n < 0 || k < 0 || lda < nrowa.max(1) || ldc < n.max(1) {
            return;
        }
        let (alpha, beta) = (f64_arg(alpha), f64_arg(beta));
        let (n, k, lda, ldc) = (n as usize, k as usize, lda as usize, ldc as usize);
        if n == 0 || ((alpha == 0.0 || k == 0) && beta == 1.0) {
            return;
        }
        if alpha == 0.0 || k == 0 {
            scale_triangle(c, n, ldc, upper, beta);
            return;
        }
        // op(A) is n x k; C = alpha op(A) op(A)ᵀ.
        let a = op(mat_ref(a, nrowa as usize, if t { n } else { k }, lda), t);
        let accum = accumulate(beta, || scale_triangle(c, n, ldc, upper, beta));
        triangular::matmul(
            mat_mut(c, n, n, ldc),
            structure(upper),
            accum,
            a,
            BlockStructure::Rectangular,
            a.transpose(),
            BlockStructure::Rectangular,
            alpha,
            Par::Seq,
        );
    });
}

/// `C := alpha * (A Bᵀ + B Aᵀ) + beta * C` ('N') or
/// `alpha * (Aᵀ B + Bᵀ A) + beta * C` ('T'/'C') on the `uplo` triangle of `C`
/// only (reference BLAS `DSYR2K`).
///
/// # Safety
/// As for the reference BLAS (see [`dgemm_`]).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dsyr2k_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const i32,
    k: *const i32,
    alpha: *const f64,
    a: *const f64,
    lda: *const i32,
    b: *const f64,
    ldb: *const i32,
    beta: *const f64,
    c: *mut f64,
    ldc: *const i32,
) {
    let _ = guarded(|| unsafe {
        let Some(upper) = uplo_flag(char_arg(uplo)) else {
            return;
        };
        let Some(t) = trans_flag(char_arg(trans)) else {
            return;
        };
        let (n, k) = (int_arg(n), int_arg(k));
        let (lda, ldb, ldc) = (int_arg(lda), int_arg(ldb), int_arg(ldc));
        let nrowa = if t { k } else { n };
        if n < 0 || k < 0 || lda < nrowa.max(1) || ldb < nrowa.max(1) || ldc < n.max(1) {
            return;
        }
        let (alpha, beta) = (f64_arg(alpha), f64_arg(beta));
        let (n, k) = (n as usize, k as usize);
        let (lda, ldb, ldc) = (lda as usize, ldb as usize, ldc as usize);
        if n == 0 || ((alpha == 0.0 || k == 0) && beta == 1.0) {
            return;
        }
        if alpha == 0.0 || k == 0 {
            scale_triangle(c, n, ldc, upper, beta);
            return;
        }
        let ncola = if t { n } else { k };
        let a = op(mat_ref(a, nrowa as usize, ncola, lda), t);
        let b = op(mat_ref(b, nrowa as usize, ncola, ldb), t);
        let accum = accumulate(beta, || scale_triangle(c, n, ldc, upper, beta));
        let dst = structure(upper);
        let rect = BlockStructure::Rectangular;
        let mut cm = mat_mut(c, n, n, ldc);
        triangular::matmul(
            cm.as_mut(),
            dst,
            accum,
            a,
            rect,
            b.transpose(),
            rect,
            alpha,
            Par::Seq,
        );
        triangular::matmul(
            cm,
            dst,
            Accum::Add,
            b,
            rect,
            a.transpose(),
            rect,
            alpha,
            Par::Seq,
        );
    });
}

#[inline]
fn op(x: MatRef<'_, f64>, t: bool) -> MatRef<'_, f64> {
    if t { x.transpose() } else { x }
}

#[inline]
fn structure(upper: bool) -> BlockStructure {
    if upper {
        BlockStructure::TriangularUpper
    } else {
        BlockStructure::TriangularLower
    }
}

/// How the product is combined with `C`: `beta = 0` overwrites without
/// reading, `beta = 1` adds, any other `beta` scales `C` first (`prescale`).
#[inline]
fn accumulate(beta: f64, prescale: impl FnOnce()) -> Accum {
    if beta == 0.0 {
        Accum::Replace
    } else {
        if beta != 1.0 {
            prescale();
        }
        Accum::Add
    }
}

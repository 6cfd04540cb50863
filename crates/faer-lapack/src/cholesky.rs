//! Cholesky factorization and solve: `dpotrf_`, `dpotrs_`.

use core::ffi::c_char;

use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};

use crate::blas3::uplo_flag;
use crate::util::{char_arg, guarded, int_arg, mat_mut, mat_ref, set_info};

/// Cholesky factorization `A = Uᵀ U` ('U') or `A = L Lᵀ` ('L') in place
/// (LAPACK `DPOTRF`).
///
/// Only the `uplo` triangle of `A` is read and overwritten; the other strict
/// triangle is left untouched. `info = k > 0` when the leading minor of order
/// `k` is not positive definite (its pivot is `<= 0` or NaN); the factor is
/// then incomplete, as in LAPACK.
///
/// Allocates nothing.
///
/// # Safety
/// As for LAPACK: `uplo`, `n`, `lda` readable, `A` writable over `lda x n`,
/// `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dpotrf_(
    uplo: *const c_char,
    n: *const i32,
    a: *mut f64,
    lda: *const i32,
    info: *mut i32,
) {
    let out = guarded(|| unsafe {
        let Some(upper) = uplo_flag(char_arg(uplo)) else {
            return -1;
        };
        let (n, lda) = (int_arg(n), int_arg(lda));
        if n < 0 {
            return -2;
        }
        if lda < n.max(1) {
            return -4;
        }
        let a = mat_mut(a, n as usize, n as usize, lda as usize);
        factor(if upper { a.transpose_mut() } else { a })
    });
    unsafe { set_info(info, out) };
}

/// Solves `A X = B` in place of `B` with the factor from [`dpotrf_`]
/// (LAPACK `DPOTRS`).
///
/// # Safety
/// As for LAPACK: scalars readable, `A` readable over `lda x n`, `B` writable
/// over `ldb x nrhs`, `info` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dpotrs_(
    uplo: *const c_char,
    n: *const i32,
    nrhs: *const i32,
    a: *const f64,
    lda: *const i32,
    b: *mut f64,
    ldb: *const i32,
    info: *mut i32,
) {
    let out = guarded(|| unsafe {
        let Some(upper) = uplo_flag(char_arg(uplo)) else {
            return -1;
        };
        let (n, nrhs, lda, ldb) = (int_arg(n), int_arg(nrhs), int_arg(lda), int_arg(ldb));
        if n < 0 {
            return -2;
        }
        if nrhs < 0 {
            return -3;
        }
        if lda < n.max(1) {
            return -5;
        }
        if ldb < n.max(1) {
            return -7;
        }
        if n == 0 || nrhs == 0 {
            return 0;
        }
        let (n, nrhs) = (n as usize, nrhs as usize);
        let a = mat_ref(a, n, n, lda as usize);
        let b = mat_mut(b, n, nrhs, ldb as usize);
        solve(if upper { a.transpose() } else { a }, b);
        0
    });
    unsafe { set_info(info, out) };
}

/// Factors the lower triangle of `l` in place; LAPACK's `info`.
fn factor(l: MatMut<'_, f64>) -> i32 {
    match llt_lower(l, 0) {
        Ok(()) => 0,
        Err(index) => i32::try_from(index + 1).unwrap_or(i32::MAX),
    }
}

/// Columns below which the factorization is done by plain loops.
const LEAF: usize = 32;

/// Recursive right-looking Cholesky of the lower triangle of `a`, reading and
/// writing nothing above the diagonal.
///
/// faer's own `llt::cholesky_in_place` uses the strict upper triangle as
/// scratch (its SIMD kernel writes whole diagonal blocks), while LAPACK
/// leaves it untouched and Clarabel multiplies the factor as a full matrix.
/// So the recursion is done here, and the bulk of the work still runs in
/// faer's triangular solve and triangular-output matmul, which respect the
/// triangle. `Err(j)`: the pivot of column `offset + j` is not positive.
fn llt_lower(mut a: MatMut<'_, f64>, offset: usize) -> Result<(), usize> {
    let n = a.nrows();
    if n <= LEAF {
        return llt_leaf(a).map_err(|j| offset + j);
    }
    // Split on a multiple of the leaf size so leaves stay full.
    let h = (n / 2).div_ceil(LEAF) * LEAF;
    let (mut a00, _, mut a10, mut a11) = a.rb_mut().split_at_mut(h, h);
    llt_lower(a00.rb_mut(), offset)?;
    // A10 := A10 L00⁻ᵀ, i.e. L00 A10ᵀ = A10ᵀ.
    triangular_solve::solve_lower_triangular_in_place(
        a00.rb(),
        a10.rb_mut().transpose_mut(),
        Par::Seq,
    );
    // A11 := A11 - A10 A10ᵀ on the lower triangle only.
    triangular::matmul(
        a11.rb_mut(),
        BlockStructure::TriangularLower,
        Accum::Add,
        a10.rb(),
        BlockStructure::Rectangular,
        a10.rb().transpose(),
        BlockStructure::Rectangular,
        -1.0,
        Par::Seq,
    );
    llt_lower(a11, offset + h)
}

/// Unblocked right-looking Cholesky (LAPACK's `dpotf2` order of updates, by
/// columns, so that inner loops are contiguous).
fn llt_leaf(mut a: MatMut<'_, f64>) -> Result<(), usize> {
    let n = a.nrows();
    for j in 0..n {
        let d = a[(j, j)];
        // NaN fails too, as LAPACK's `DISNAN` test does.
        if d.is_nan() || d <= 0.0 {
            return Err(j);
        }
        let ljj = d.sqrt();
        a[(j, j)] = ljj;
        let inv = 1.0 / ljj;
        for i in j + 1..n {
            a[(i, j)] *= inv;
        }
        for k in j + 1..n {
            let lkj = a[(k, j)];
            for i in k..n {
                let lij = a[(i, j)];
                a[(i, k)] -= lij * lkj;
            }
        }
    }
    Ok(())
}

/// `B := (L Lᵀ)⁻¹ B` with `L` the lower triangle of `l`.
fn solve(l: MatRef<'_, f64>, mut b: MatMut<'_, f64>) {
    triangular_solve::solve_lower_triangular_in_place(l, b.as_mut(), Par::Seq);
    triangular_solve::solve_upper_triangular_in_place(l.transpose(), b, Par::Seq);
}

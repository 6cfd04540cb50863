//! Symmetric eigendecomposition: `dsyevr_` (all eigenvalues, range 'A').

use core::ffi::c_char;

use faer::dyn_stack::StackReq;
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{ColMut, MatMut, Par};

use crate::blas3::uplo_flag;
use crate::util::{
    char_arg, guarded, has_non_finite, int_arg, mat_mut, mat_ref, set_info, with_work, work_words,
    write_lwork,
};

/// All eigenvalues, and optionally the eigenvectors, of a symmetric matrix
/// (LAPACK `DSYEVR` with `range = 'A'`).
///
/// `W[0..n]` receives the eigenvalues in ascending order, `M = n`, and for
/// `jobz = 'V'` the columns of `Z` (leading dimension `ldz`) the orthonormal
/// eigenvectors, with `ISUPPZ[2i] = 1, ISUPPZ[2i+1] = n` (each vector's
/// support is reported as the full range: faer does not track it).
///
/// Differences from LAPACK, all documented:
/// - `range = 'V'` and `'I'` are not implemented: `info = -2`.
/// - `abstol` is ignored: faer's tridiagonal QR / divide-and-conquer always
///   runs to full accuracy.
/// - `A` is only read (LAPACK destroys its `uplo` triangle).
/// - `iwork` is not used; `liwork` is still checked against LAPACK's minimum.
///
/// `lwork = -1` or `liwork = -1` is a workspace query: `work[0]` receives the
/// size that lets faer run entirely inside `work`, `iwork[0]` LAPACK's
/// `10 n`. A `work` smaller than that but at least LAPACK's minimum `26 n` is
/// accepted, and faer's scratch is then allocated on the heap.
/// `info > 0` means faer's iteration did not converge. NaN or infinite
/// entries in the referenced triangle give NaN in `W` (and `Z`) with
/// `info = 0`, a deliberate deviation: reference LAPACK may return
/// `info > 0` there, and Clarabel panics on a nonzero `info` from this
/// routine while it handles NaN iterates itself.
///
/// # Safety
/// As for LAPACK: scalars readable, arrays valid for the sizes their
/// arguments state (`Z` is not touched for `jobz = 'N'`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dsyevr_(
    jobz: *const c_char,
    range: *const c_char,
    uplo: *const c_char,
    n: *const i32,
    a: *mut f64,
    lda: *const i32,
    _vl: *const f64,
    _vu: *const f64,
    _il: *const i32,
    _iu: *const i32,
    _abstol: *const f64,
    m: *mut i32,
    w: *mut f64,
    z: *mut f64,
    ldz: *const i32,
    isuppz: *mut i32,
    work: *mut f64,
    lwork: *const i32,
    iwork: *mut i32,
    liwork: *const i32,
    info: *mut i32,
) {
    let out = guarded(|| unsafe {
        let wantz = match char_arg(jobz) {
            Some(b'V') => true,
            Some(b'N') => false,
            _ => return -1,
        };
        if char_arg(range) != Some(b'A') {
            return -2;
        }
        let Some(upper) = uplo_flag(char_arg(uplo)) else {
            return -3;
        };
        let (n, lda, ldz) = (int_arg(n), int_arg(lda), int_arg(ldz));
        let (lwork, liwork) = (int_arg(lwork), int_arg(liwork));
        if n < 0 {
            return -4;
        }
        if lda < n.max(1) {
            return -6;
        }
        if ldz < 1 || (wantz && ldz < n) {
            return -15;
        }
        let nu = n as usize;
        let compute = if wantz {
            ComputeEigenvectors::Yes
        } else {
            ComputeEigenvectors::No
        };
        // faer's scratch formula takes n − 1 and would wrap (panic unoptimized) at n = 0,
        // which needs no scratch: LAPACK returns at once.
        let req = if nu == 0 {
            StackReq::EMPTY
        } else {
            evd::self_adjoint_evd_scratch::<f64>(nu, compute, Par::Seq, Default::default())
        };
        let lwmin = (26 * nu).max(1);
        let liwmin = (10 * n).max(1);
        let lquery = lwork == -1 || liwork == -1;
        if lquery {
            write_lwork(work, lwmin.max(work_words(req)));
            if !iwork.is_null() {
                *iwork = liwmin;
            }
            return 0;
        }
        if (lwork as usize) < lwmin || lwork < 1 {
            return -18;
        }
        if liwork < liwmin {
            return -20;
        }
        if !m.is_null() {
            *m = n;
        }
        if n == 0 {
            return 0;
        }
        let a = mat_ref(a, nu, nu, lda as usize);
        let a_lower = if upper { a.transpose() } else { a };
        let mut wcol = ColMut::from_raw_parts_mut(w, nu, 1);
        // NaN or infinite input would run faer's iteration to its limit
        // (seconds at n = 130) and end in `info > 0`, which Clarabel
        // `expect`s away with a panic. Answer NaN at once instead and let
        // Clarabel's own NaN checks see it: an O(n²) scan, under 1% of the
        // decomposition.
        if has_non_finite(a_lower, true) {
            wcol.fill(f64::NAN);
            if wantz {
                mat_mut(z, nu, nu, ldz as usize).fill(f64::NAN);
            }
            return 0;
        }
        let zmat = if wantz {
            Some(mat_mut(z, nu, nu, ldz as usize))
        } else {
            None
        };
        let res = with_work(work, lwork, req, |stack| {
            evd::self_adjoint_evd(
                a_lower,
                wcol.as_mut().as_diagonal_mut(),
                zmat,
                Par::Seq,
                stack,
                Default::default(),
            )
        });
        if res.is_err() {
            return 1;
        }
        if wantz {
            sort_ascending(wcol, Some(mat_mut(z, nu, nu, ldz as usize)));
            if !isuppz.is_null() {
                for i in 0..nu {
                    *isuppz.add(2 * i) = 1;
                    *isuppz.add(2 * i + 1) = n;
                }
            }
        } else {
            sort_ascending(wcol, None);
        }
        0
    });
    unsafe { set_info(info, out) };
}

/// faer documents its eigenvalues as nondecreasing; this restores the order
/// (permuting eigenvectors along) should an iteration ever leave a pair
/// swapped, so that callers can rely on LAPACK's ordering. It is a single
/// pass over `w` in the expected case.
fn sort_ascending(mut w: ColMut<'_, f64>, mut z: Option<MatMut<'_, f64>>) {
    let n = w.nrows();
    if (1..n).all(|i| w[i - 1] <= w[i]) {
        return;
    }
    // Insertion sort: n is small and the input nearly sorted.
    for i in 1..n {
        let mut j = i;
        while j > 0 && w[j - 1] > w[j] {
            let t = w[j - 1];
            w[j - 1] = w[j];
            w[j] = t;
            if let Some(z) = z.as_mut() {
                for r in 0..z.nrows() {
                    let t = z[(r, j - 1)];
                    z[(r, j - 1)] = z[(r, j)];
                    z[(r, j)] = t;
                }
            }
            j -= 1;
        }
    }
}

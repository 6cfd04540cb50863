//! Glue shared by every routine: Fortran argument decoding, faer views over
//! caller memory, workspace handling and the panic firewall.

use core::ffi::c_char;
use core::mem::MaybeUninit;
use core::ptr::NonNull;
use std::panic::{AssertUnwindSafe, catch_unwind};

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::{MatMut, MatRef};

/// `info` written when a Rust panic was caught inside a LAPACK routine.
///
/// A panic is a bug in this crate (or in faer), never a property of the
/// input; LAPACK has no code for it, so we use a value no reference routine
/// returns and that every caller treats as failure.
pub(crate) const INFO_INTERNAL_ERROR: i32 = i32::MIN;

/// Upper-cased Fortran character argument; `None` for a null pointer.
#[inline]
pub(crate) unsafe fn char_arg(p: *const c_char) -> Option<u8> {
    if p.is_null() {
        None
    } else {
        Some(unsafe { *p as u8 }.to_ascii_uppercase())
    }
}

/// Value of a Fortran integer argument passed by pointer (0 for null, which
/// the callers' dimension checks then reject or treat as a quick return).
#[inline]
pub(crate) unsafe fn int_arg(p: *const i32) -> i32 {
    if p.is_null() { 0 } else { unsafe { *p } }
}

/// Value of a Fortran double argument passed by pointer.
#[inline]
pub(crate) unsafe fn f64_arg(p: *const f64) -> f64 {
    if p.is_null() { 0.0 } else { unsafe { *p } }
}

/// A column-major view of `nrows x ncols` doubles with leading dimension `ld`.
///
/// Zero-sized views never dereference their pointer, but faer requires it to
/// be non-null, and Fortran callers may pass anything for an empty matrix.
#[inline]
pub(crate) unsafe fn mat_ref<'a>(
    ptr: *const f64,
    nrows: usize,
    ncols: usize,
    ld: usize,
) -> MatRef<'a, f64> {
    let ptr = if nrows == 0 || ncols == 0 || ptr.is_null() {
        NonNull::<f64>::dangling().as_ptr() as *const f64
    } else {
        ptr
    };
    unsafe { MatRef::from_raw_parts(ptr, nrows, ncols, 1, ld as isize) }
}

/// Mutable counterpart of [`mat_ref`].
#[inline]
pub(crate) unsafe fn mat_mut<'a>(
    ptr: *mut f64,
    nrows: usize,
    ncols: usize,
    ld: usize,
) -> MatMut<'a, f64> {
    let ptr = if nrows == 0 || ncols == 0 || ptr.is_null() {
        NonNull::<f64>::dangling().as_ptr()
    } else {
        ptr
    };
    unsafe { MatMut::from_raw_parts_mut(ptr, nrows, ncols, 1, ld as isize) }
}

/// Runs `f`, turning a panic into `None` so that it never unwinds across the
/// `extern "C"` boundary (which would abort the process).
#[inline]
pub(crate) fn guarded<R>(f: impl FnOnce() -> R) -> Option<R> {
    catch_unwind(AssertUnwindSafe(f)).ok()
}

/// Number of `f64` words of a LAPACK `work` array that hold `req` whatever
/// the alignment of the array.
pub(crate) fn work_words(req: StackReq) -> usize {
    req.unaligned_bytes_required().div_ceil(size_of::<f64>())
}

/// Runs `f` with a faer [`MemStack`] laid over the caller's `work` array when
/// it is large enough (the size our workspace query reports), and over a
/// heap buffer otherwise (a caller that passed LAPACK's documented minimum).
pub(crate) unsafe fn with_work<R>(
    work: *mut f64,
    lwork: i32,
    req: StackReq,
    f: impl FnOnce(&mut MemStack) -> R,
) -> R {
    let have = usize::try_from(lwork).unwrap_or(0) * size_of::<f64>();
    if req.size_bytes() == 0 {
        return f(MemStack::new(&mut []));
    }
    if !work.is_null() && have >= req.unaligned_bytes_required() {
        let bytes = unsafe { core::slice::from_raw_parts_mut(work as *mut MaybeUninit<u8>, have) };
        f(MemStack::new(bytes))
    } else {
        let mut buf = MemBuffer::new(req);
        f(MemStack::new(&mut buf))
    }
}

/// Writes the integer workspace size `words` into `work[0]` as LAPACK does.
#[inline]
pub(crate) unsafe fn write_lwork(work: *mut f64, words: usize) {
    if !work.is_null() {
        unsafe { *work = words as f64 };
    }
}

/// Multiplies the `uplo` triangle (diagonal included) of the `n x n` matrix
/// at `c` by `beta`; `beta = 0` stores zeros without reading, as BLAS does.
pub(crate) unsafe fn scale_triangle(c: *mut f64, n: usize, ldc: usize, upper: bool, beta: f64) {
    for j in 0..n {
        let (lo, hi) = if upper { (0, j + 1) } else { (j, n) };
        let col = unsafe { core::slice::from_raw_parts_mut(c.add(j * ldc + lo), hi - lo) };
        scale_slice(col, beta);
    }
}

/// Multiplies the `m x n` matrix at `c` by `beta` (zeros without reading for
/// `beta = 0`).
pub(crate) unsafe fn scale_rect(c: *mut f64, m: usize, n: usize, ldc: usize, beta: f64) {
    for j in 0..n {
        let col = unsafe { core::slice::from_raw_parts_mut(c.add(j * ldc), m) };
        scale_slice(col, beta);
    }
}

#[inline]
fn scale_slice(x: &mut [f64], beta: f64) {
    if beta == 0.0 {
        x.fill(0.0);
    } else {
        x.iter_mut().for_each(|v| *v *= beta);
    }
}

/// Stores a routine's result in `info`, or [`INFO_INTERNAL_ERROR`] if it
/// panicked.
#[inline]
pub(crate) unsafe fn set_info(info: *mut i32, out: Option<i32>) {
    if !info.is_null() {
        unsafe { *info = out.unwrap_or(INFO_INTERNAL_ERROR) };
    }
}

/// Whether any entry of `a` (its lower triangle only, if `lower_only`) is
/// NaN or infinite.
pub(crate) fn has_non_finite(a: MatRef<'_, f64>, lower_only: bool) -> bool {
    (0..a.ncols()).any(|j| {
        let start = if lower_only { j } else { 0 };
        (start..a.nrows()).any(|i| !a[(i, j)].is_finite())
    })
}

//! The batched instances of the continuous RK4 loop, W runs in the lanes of one register.

use super::super::RunOutcome;
use super::super::batch::{self, Batch};

/// One batched instance of the continuous loop, a function of its own (see
/// [`super::sampled::sampled_go`]). None when the batch's kernel or initial state does not fit
/// the instance's sizes (the dispatch reports it as an unbatched observer).
///
/// # Safety
/// On x86-64 the CPU must have AVX2.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2"))]
#[inline(never)]
pub(in crate::runner) unsafe fn go<
    const N: usize,
    const NX: usize,
    const D: usize,
    const S: u8,
    const W: usize,
>(
    b: &Batch<'_>,
) -> Option<Vec<RunOutcome>> {
    let k = b.kernel::<N, NX, W>()?;
    let y0: [f64; D] = b.initial().try_into().ok()?;
    // SAFETY: as this function's.
    Some(unsafe { go_with::<N, NX, D, S, W>(b, &k, &y0) })
}

/// [`go`]'s loop, with the kernel a parameter, a shared reference, so that LLVM knows it
/// unchanged over the loop (as for the single-run instances).
///
/// # Safety
/// As [`go`].
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2"))]
#[inline(never)]
unsafe fn go_with<const N: usize, const NX: usize, const D: usize, const S: u8, const W: usize>(
    b: &Batch<'_>,
    k: &batch::Kernel<'_, N, NX, W>,
    y0: &[f64; D],
) -> Vec<RunOutcome> {
    // SAFETY: AVX = false (the batched lanes do not take the blocked form).
    unsafe {
        batch::rk4::<N, NX, D, S, W, false>(k, y0, b.steps(), b.dt(), b.recovery(), b.used(), None)
    }
}

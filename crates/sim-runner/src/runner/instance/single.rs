//! The single-run instances of the continuous RK4 loop: [`single_go`] picks the AVX2 or the
//! portable build of one fixed-size instance.

use super::super::RunOutcome;
use super::super::batch::{self, Batch};
#[cfg(target_arch = "x86_64")]
use crate::base::isa::Isa;
use crate::metrics::trace::TraceRecorder;

/// One compiled single-run instance: with AVX2 when the run's instruction set has it (its
/// three-operand forms save the register copies that SSE2 needs, and the long trains take the
/// blocked right-hand side; as no FMA is enabled, every operation rounds as in the SSE2 build).
/// AVX2 rather than AVX alone: built for AVX, LLVM chose a register form of `vmovq` for the
/// n = 12 instance that valgrind 3.19, and so the instruction-count gate, cannot decode.
///
/// None when the batch's kernel or initial state does not fit the instance's sizes.
#[inline(never)]
pub(in crate::runner) fn single_go<const N: usize, const NX: usize, const D: usize, const S: u8>(
    b: &Batch<'_>,
    rec: Option<&mut TraceRecorder>,
) -> Option<RunOutcome> {
    let k = b.kernel::<N, NX, 1>()?;
    let y0: [f64; D] = b.initial().try_into().ok()?;
    #[cfg(target_arch = "x86_64")]
    if b.p.isa() >= Isa::Avx2 {
        // SAFETY: a Prepared's instruction set is one the CPU runs.
        return unsafe { single_avx::<N, NX, D, S>(b, &k, &y0, rec) };
    }
    single_plain::<N, NX, D, S>(b, &k, &y0, rec)
}

/// The kernel is a parameter, a shared reference, so that LLVM knows it unchanged over the
/// loop (built in the loop's function, behind its Box, its matrix kinds were reloaded at
/// every stage: +4 % instructions on the paper case).
#[inline(never)]
fn single_plain<const N: usize, const NX: usize, const D: usize, const S: u8>(
    b: &Batch<'_>,
    k: &batch::Kernel<'_, N, NX, 1>,
    y0: &[f64; D],
    rec: Option<&mut TraceRecorder>,
) -> Option<RunOutcome> {
    // SAFETY: AVX = false, the portable right-hand side.
    let mut out = unsafe {
        batch::rk4::<N, NX, D, S, 1, false>(k, y0, b.steps(), b.dt(), b.recovery(), 1, rec)
    };
    out.pop()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
fn single_avx<const N: usize, const NX: usize, const D: usize, const S: u8>(
    b: &Batch<'_>,
    k: &batch::Kernel<'_, N, NX, 1>,
    y0: &[f64; D],
    rec: Option<&mut TraceRecorder>,
) -> Option<RunOutcome> {
    // SAFETY: this function's contract is AVX2 on the CPU, as AVX = true requires.
    let mut out = unsafe {
        batch::rk4::<N, NX, D, S, 1, true>(k, y0, b.steps(), b.dt(), b.recovery(), 1, rec)
    };
    out.pop()
}

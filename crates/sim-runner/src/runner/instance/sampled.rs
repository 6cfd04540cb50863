//! The batched instances of the sampled loop.

use super::super::sampled::lanes as sampled_lanes;
use super::super::{Prepared, RunOutcome, RunSpec};
use crate::blocks::disturbance::Disturbance;

/// One batched instance of the sampled loop. Each instance is a function of its own, not
/// inlined into the dispatch: inlined, the 24 of them made one function that took LLVM twice
/// as long as the same code in 24 (`docs/performance.md#build-time-instances`). Compiled for
/// AVX2 (the one batched kernel, `BatchKernel::Avx2x4`); no fused multiply-add is enabled
/// (and rustc contracts none without `mul_add`), so every operation rounds as in the scalar
/// build.
///
/// # Safety
/// On x86-64 the CPU must have AVX2.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2"))]
#[inline(never)]
pub(in crate::runner) unsafe fn sampled_go<const N: usize, const NX: usize, const W: usize>(
    p: &Prepared,
    specs: &[RunSpec],
    dists: &[Disturbance],
) -> Vec<RunOutcome> {
    sampled_lanes::run::<N, NX, W>(p, specs, dists, None)
}

//! Runtime CPU dispatch of the batched kernel: the lane count W and the instruction set, then
//! the unit count and the strategy as compile-time parameters.

use std::fmt;

use dobc::Strategy;

use crate::isa::Isa;

use super::kernel::{CAUSAL, Kernel, ORACLE, TDOBC};
use super::rk4::rk4;
use super::{Batch, Unbatched};
use crate::runner::RunOutcome;
use crate::runner::sampled::lanes as sampled;

/// The batched kernels: lanes per batch and the instruction set they are compiled for.
///
/// Every kernel gives the same bits as the scalar path; kernels differ in speed only. One is
/// built: 4 lanes on AVX2. Eight lanes, as two AVX2 vectors ("2×4") or one AVX-512 vector, were
/// measured slower on the paper case (`docs/performance.md#batched-runs`) and would add a
/// minute of build time each, so they are not compiled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BatchKernel {
    /// 4 lanes, one AVX2 vector of f64 per signal component.
    Avx2x4,
}

impl BatchKernel {
    /// Every kernel built.
    pub const ALL: [Self; 1] = [Self::Avx2x4];

    /// The kernel of this process: the first this CPU runs within the process's instruction
    /// set ([`Isa::current`], `URT_ISA`), or None (runs are then not batched; so too when
    /// `URT_ISA` is invalid, which [`crate::prepare`] reports).
    pub fn detect() -> Option<Self> {
        let isa = Isa::current().ok()?;
        Self::ALL
            .into_iter()
            .find(|k| k.isa() <= isa && k.supported())
    }

    /// The instruction set the kernel is compiled for.
    pub fn isa(self) -> Isa {
        match self {
            Self::Avx2x4 => Isa::Avx2,
        }
    }

    /// Lanes per batch.
    pub fn lanes(self) -> usize {
        match self {
            Self::Avx2x4 => 4,
        }
    }

    /// Whether this CPU runs the kernel (whatever the instruction set asked for).
    pub fn supported(self) -> bool {
        self.isa().supported()
    }
}

impl fmt::Display for BatchKernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Avx2x4 => "AVX2, 4 lanes",
        })
    }
}

/// Runs a batch of at most `kernel.lanes()` runs on `kernel` (which the caller has checked
/// the CPU supports).
pub(super) fn run(b: &Batch<'_>, kernel: BatchKernel) -> Result<Vec<RunOutcome>, Unbatched> {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `kernel.supported()` was checked by the caller (run_batch_with), so the CPU
        // has the features each function is compiled for.
        unsafe {
            match kernel {
                BatchKernel::Avx2x4 => by_size_avx2::<4>(b),
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (b, kernel);
        Err(Unbatched::Cpu)
    }
}

/// No fused multiply-add is enabled (and rustc contracts none without `mul_add` anyway), so
/// every operation rounds as in the scalar build.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn by_size_avx2<const W: usize>(b: &Batch<'_>) -> Result<Vec<RunOutcome>, Unbatched> {
    by_size::<W>(b)
}

/// The unit counts with a batched kernel.
pub(super) const UNITS: [usize; 6] = [2, 3, 4, 6, 8, 12];

#[inline(always)]
fn by_size<const W: usize>(b: &Batch<'_>) -> Result<Vec<RunOutcome>, Unbatched> {
    if b.p.scenario.is_sampled() {
        // The sampled loop's grid does not depend on the strategy (the observer runs in each
        // lane's controller), so only n is a compile-time parameter.
        macro_rules! sampled {
            ($($n:literal),*) => {
                match b.n() {
                    $($n => Ok(sampled::run::<$n, { 2 * $n }, W>(b.p, b.specs, &b.dists)),)*
                    n => Err(Unbatched::Units(n)),
                }
            };
        }
        return sampled!(2, 3, 4, 6, 8, 12);
    }
    macro_rules! sizes {
        ($($n:literal),*) => {
            match (b.n(), b.strategy()) {
                $(
                    ($n, Strategy::Tdobc) => go::<$n, { 2 * $n }, { 3 * $n }, TDOBC, W>(b),
                    ($n, Strategy::IdobcOracle { .. }) => go::<$n, { 2 * $n }, { 3 * $n }, ORACLE, W>(b),
                    // As the scalar continuous loop: the robust strategy is the causal kernel
                    // with its own c, δ, ℓ (docs/observer.md#robust).
                    ($n, Strategy::IdobcCausal { .. } | Strategy::IdobcRobust { .. }) => go::<$n, { 2 * $n }, { 4 * $n }, CAUSAL, W>(b),
                )*
                (n, _) => Err(Unbatched::Units(n)),
            }
        };
    }
    sizes!(2, 3, 4, 6, 8, 12)
}

#[inline(always)]
fn go<const N: usize, const NX: usize, const D: usize, const S: u8, const W: usize>(
    b: &Batch<'_>,
) -> Result<Vec<RunOutcome>, Unbatched> {
    let k: Kernel<'_, N, NX, W> = b.kernel().ok_or(Unbatched::Observer)?;
    let y0: [f64; D] = b.initial().try_into().map_err(|_| Unbatched::Observer)?;
    Ok(rk4::<N, NX, D, S, W>(
        &k,
        &y0,
        b.steps(),
        b.dt(),
        b.recovery(),
        b.used(),
    ))
}

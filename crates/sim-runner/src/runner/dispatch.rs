//! Which loop and which compiled instance runs a design: [`Prepared::run`] (the sampled or
//! the continuous loop, RK4 or dopri5, the fixed-size instance for the unit count and the
//! strategy), and the batched runs ([`Prepared::run_batch`]: grouping runs into batches, the
//! batched kernels [`BatchKernel`] and why a design is [`Unbatched`]).
//!
//! Above every loop: the loops import nothing from here.

use std::fmt;

use super::batch::Batch;
use super::closed_loop::{Loop, rk4};
use super::code::{self, CAUSAL, ORACLE, TDOBC};
use super::instance::{self, batched, single};
use super::sampled::{self, lanes as sampled_lanes};
use super::{Prepared, RunOutcome, RunSpec, StrategyKind, dopri5};
use crate::base::isa::Isa;
use crate::config::scenario::Integrator;
use crate::metrics::MetricsAccumulator;
use crate::metrics::trace::TraceRecorder;

impl Prepared {
    /// Runs one strategy. `traces`: records the run's samples when given.
    ///
    /// # Panics
    /// If `spec.rho` is invalid (wrong length or outside (0, 1]); check it first with
    /// [`Prepared::check_spec`] (or use [`Prepared::with_rho`]).
    pub fn run(&self, spec: &RunSpec, traces: Option<&mut TraceRecorder>) -> RunOutcome {
        if let Err(e) = self.check_spec(spec) {
            panic!("Prepared::run: {e}");
        }
        run(self, spec, traces)
    }
}

/// Runs one strategy of a prepared scenario: the sampled loop when the scenario has a
/// controller, sensors or actuators, else the continuous loop with its integrator.
fn run(p: &Prepared, spec: &RunSpec, rec: Option<&mut TraceRecorder>) -> RunOutcome {
    if p.scenario.is_sampled() {
        return sampled_run(p, spec, rec);
    }
    continuous(p, spec, rec, false)
}

/// The continuous loop; `reference`: the slice loop with K X row by row.
fn continuous(
    p: &Prepared,
    spec: &RunSpec,
    mut rec: Option<&mut TraceRecorder>,
    reference: bool,
) -> RunOutcome {
    let n = p.scenario.n();
    if let Some(r) = rec.as_deref_mut() {
        r.start(spec.strategy.as_str(), n, p.steps as usize + 1);
    }
    if !reference
        && p.scenario.sim.integrator == Integrator::Rk4
        && let Some(out) = single(p, spec, rec.as_deref_mut())
    {
        return out;
    }
    let mut lp = Loop::new(p, spec);
    if reference {
        lp.plain_kx();
    }
    let mut acc = MetricsAccumulator::new(lp.n, p.recovery);
    let mut y = lp.initial();
    let dt = p.scenario.sim.dt_s;
    let diverged_at_s = match p.scenario.sim.integrator {
        Integrator::Rk4 => rk4(&mut lp, p.steps, dt, &mut y, &mut acc, &mut rec),
        Integrator::Dopri5 => dopri5::run(&mut lp, p, &mut y, &mut acc, &mut rec),
    };
    RunOutcome {
        metrics: acc.finish(),
        diverged_at_s,
    }
}

/// The one list of unit counts with compiled instances, handed to a table macro after its
/// own arguments: first the counts with every instance (the single continuous and sampled
/// runs, the batched loops, continuous and sampled), then those with the single continuous
/// run only.
macro_rules! unit_counts {
    ($table:ident!($($arg:tt)*)) => {
        $table!($($arg)*; 2, 3, 4, 6, 8, 12; 24, 48)
    };
}

/// The continuous fixed-size instance for (n, strategy code), one table over both groups of
/// [`unit_counts`]; None when there is none.
macro_rules! continuous_table {
    ($call:ident, $n:expr, $s:expr; $($a:literal),*; $($b:literal),*) => {
        match ($n, $s) {
            $(
                ($a, TDOBC) => Some($call!($a, TDOBC)),
                ($a, ORACLE) => Some($call!($a, ORACLE)),
                ($a, CAUSAL) => Some($call!($a, CAUSAL)),
            )*
            $(
                ($b, TDOBC) => Some($call!($b, TDOBC)),
                ($b, ORACLE) => Some($call!($b, ORACLE)),
                ($b, CAUSAL) => Some($call!($b, CAUSAL)),
            )*
            _ => None,
        }
    };
}

/// Fixed-step RK4 of a single run on its compiled instance (the batched kernel with one lane,
/// the unit count and the strategy known at compile time); None when there is none (the unit
/// count has no instance, or the observer or the plant no fixed form), and the caller then
/// takes the slice loop.
fn single(p: &Prepared, spec: &RunSpec, rec: Option<&mut TraceRecorder>) -> Option<RunOutcome> {
    let b = Batch::new(p, std::slice::from_ref(spec), 1);
    macro_rules! call {
        ($n:literal, $s:ident) => {
            single::single_go::<$n, { 2 * $n }, { code::state_len($n, $s) }, $s>(&b, rec)
        };
    }
    unit_counts!(continuous_table!(call, b.n(), code::of(&b.strategy()))).flatten()
}

impl Prepared {
    /// Runs one strategy on the reference loop: the slice loop for any n, which every compiled
    /// instance (fixed-size, AVX, batched) gives bit for bit. The continuous loop then computes
    /// K X row by row (as for short trains) and integrates with the scenario's integrator; the
    /// sampled loop runs its slice form. The outcome equals [`Prepared::run`]'s; it is slower,
    /// and it is there to check an instance (see [`Prepared::fixed_instance`]).
    ///
    /// # Panics
    /// As [`Prepared::run`].
    pub fn run_reference(&self, spec: &RunSpec, traces: Option<&mut TraceRecorder>) -> RunOutcome {
        if let Err(e) = self.check_spec(spec) {
            panic!("Prepared::run_reference: {e}");
        }
        if self.scenario.is_sampled() {
            return sampled::run_slice(self, spec, traces);
        }
        continuous(self, spec, traces, true)
    }

    /// Whether [`Prepared::run`] takes a compiled fixed-size instance for `strategy` (the unit
    /// count has one, for RK4 in the continuous loop, and the observer has a fixed-size form);
    /// otherwise it runs the reference loop, with the vectorised K X from 8 units on.
    pub fn fixed_instance(&self, strategy: StrategyKind) -> bool {
        let n = self.scenario.n();
        if self.scenario.is_sampled() {
            return UNITS.contains(&n);
        }
        if self.scenario.sim.integrator != Integrator::Rk4 {
            return false;
        }
        let obs = &self.observers[strategy.index()];
        macro_rules! probe {
            ($n:literal, $s:ident) => {
                has_fixed_forms::<$n, { 2 * $n }>(obs, &self.model)
            };
        }
        unit_counts!(continuous_table!(probe, n, code::of(&obs.strategy()))).unwrap_or(false)
    }
}

/// Whether the observer and the plant have fixed forms of size N. Not inlined: an unoptimized
/// build would otherwise give each arm of the table its own stack slot for the forms (a
/// `FixedObserver<48, 96>` alone is 150 kB), more than a test thread's 2 MiB of stack.
#[inline(never)]
fn has_fixed_forms<const N: usize, const NX: usize>(
    obs: &dobc::Observer,
    model: &train_model::TrainModel,
) -> bool {
    super::fixed_forms::<N, NX>(obs, model).is_some()
}

/// The sampled loop: its fixed-size instance for the unit counts of the first group of
/// [`unit_counts`], the slice loop otherwise.
fn sampled_run(p: &Prepared, spec: &RunSpec, rec: Option<&mut TraceRecorder>) -> RunOutcome {
    macro_rules! sampled_table {
        ($p:ident, $spec:ident, $rec:ident; $($a:literal),*; $($b:literal),*) => {
            match $p.scenario.n() {
                $($a => sampled_lanes::run_one::<$a, { 2 * $a }>($p, $spec, $rec),)*
                _ => sampled::run_slice($p, $spec, $rec),
            }
        };
    }
    unit_counts!(sampled_table!(p, spec, rec))
}

/// Why the runs of a design are not batched (they then take the scalar path).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unbatched {
    /// The scenario integrates with dopri5.
    Dopri5,
    /// No batched kernel for this number of units.
    Units(usize),
    /// The CPU lacks the instruction set (AVX2) of every batched kernel, or of the one asked for.
    Cpu,
    /// The design's instruction set ([`Prepared::isa`], `URT_ISA`) is below every batched
    /// kernel's, or the one asked for.
    Isa(Isa),
    /// The observer has no fixed-size form.
    Observer,
}

impl fmt::Display for Unbatched {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dopri5 => f.write_str("the dopri5 integrator is not batched"),
            Self::Units(n) => write!(f, "n = {n} has no batched kernel (n ∈ {:?} have)", UNITS),
            Self::Cpu => f.write_str("this CPU has no AVX2"),
            Self::Isa(isa) => write!(f, "the instruction set is forced to {isa} (URT_ISA)"),
            Self::Observer => f.write_str("the observer has no fixed-size form"),
        }
    }
}

impl Prepared {
    /// The batched kernel [`Prepared::run_batch`] uses for this design on this CPU and its
    /// instruction set ([`Prepared::isa`]), or why its runs are not batched.
    pub fn batch_kernel(&self) -> Result<BatchKernel, Unbatched> {
        self.batchable()?;
        let mut on_cpu = BatchKernel::ALL.into_iter().filter(|k| k.supported());
        let mut any = false;
        on_cpu
            .find(|k| {
                any = true;
                k.isa() <= self.isa
            })
            .ok_or(if any {
                Unbatched::Isa(self.isa)
            } else {
                Unbatched::Cpu
            })
    }

    fn batchable(&self) -> Result<(), Unbatched> {
        let s = &self.scenario;
        if s.sim.integrator != Integrator::Rk4 {
            return Err(Unbatched::Dopri5);
        }
        let n = s.n();
        if !UNITS.contains(&n) {
            return Err(Unbatched::Units(n));
        }
        Ok(())
    }

    /// Runs `specs` (no traces), batched where the design allows ([`Prepared::batch_kernel`]),
    /// one by one on the scalar path otherwise. Outcome k equals `self.run(&specs[k], None)`
    /// bit for bit; consecutive specs with the same strategy and ρ override share batches.
    ///
    /// # Panics
    /// If a `spec.rho` is invalid, as [`Prepared::run`].
    pub fn run_batch(&self, specs: &[RunSpec]) -> Vec<RunOutcome> {
        match self.batch_kernel() {
            Ok(k) => self
                .run_batch_with(specs, k)
                .unwrap_or_else(|_| self.run_scalar(specs)),
            Err(_) => self.run_scalar(specs),
        }
    }

    fn run_scalar(&self, specs: &[RunSpec]) -> Vec<RunOutcome> {
        specs.iter().map(|s| self.run(s, None)).collect()
    }

    /// [`Prepared::run_batch`] on the given kernel (for comparing kernels): an error when the
    /// design is not batched, the CPU lacks the kernel's instruction set or the design's
    /// instruction set ([`Prepared::isa`]) is below it.
    ///
    /// # Panics
    /// If a `spec.rho` is invalid, as [`Prepared::run`].
    pub fn run_batch_with(
        &self,
        specs: &[RunSpec],
        kernel: BatchKernel,
    ) -> Result<Vec<RunOutcome>, Unbatched> {
        self.batchable()?;
        if !kernel.supported() {
            return Err(Unbatched::Cpu);
        }
        if kernel.isa() > self.isa {
            return Err(Unbatched::Isa(self.isa));
        }
        for spec in specs {
            if let Err(e) = self.check_spec(spec) {
                panic!("Prepared::run_batch: {e}");
            }
        }
        let lanes = kernel.lanes();
        let mut out = Vec::with_capacity(specs.len());
        let mut rest = specs;
        while let Some(first) = rest.first() {
            let len = rest
                .iter()
                .take(lanes)
                .take_while(|s| s.strategy == first.strategy && s.rho == first.rho)
                .count();
            let batch = Batch::new(self, &rest[..len], lanes);
            out.extend(run_batch(&batch, kernel)?);
            rest = &rest[len..];
        }
        Ok(out)
    }
}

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
fn run_batch(b: &Batch<'_>, kernel: BatchKernel) -> Result<Vec<RunOutcome>, Unbatched> {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `kernel.supported()` was checked by the caller (run_batch_with), so the CPU
        // has the features each function is compiled for.
        unsafe {
            match kernel {
                BatchKernel::Avx2x4 => by_size::<4>(b),
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (b, kernel);
        Err(Unbatched::Cpu)
    }
}

/// The batched instances: for the sampled loop by n alone (its grid does not depend on the
/// strategy: the observer runs in each lane's controller), for the continuous loop by
/// (n, strategy code); the first group of [`unit_counts`] only.
///
/// Expanded inside [`by_size`], whose contract (AVX2) makes each instance's call safe.
macro_rules! batched_table {
    ($b:ident, $W:ident; $($a:literal),*; $($long:literal),*) => {
        if $b.p.scenario.is_sampled() {
            match $b.n() {
                $($a => Ok(unsafe { instance::sampled::sampled_go::<$a, { 2 * $a }, $W>($b.p, $b.specs, &$b.dists) }),)*
                n => Err(Unbatched::Units(n)),
            }
        } else {
            match ($b.n(), code::of(&$b.strategy())) {
                $(
                    ($a, TDOBC) => unsafe { batched::go::<$a, { 2 * $a }, { code::state_len($a, TDOBC) }, TDOBC, $W>($b) }.ok_or(Unbatched::Observer),
                    ($a, ORACLE) => unsafe { batched::go::<$a, { 2 * $a }, { code::state_len($a, ORACLE) }, ORACLE, $W>($b) }.ok_or(Unbatched::Observer),
                    ($a, CAUSAL) => unsafe { batched::go::<$a, { 2 * $a }, { code::state_len($a, CAUSAL) }, CAUSAL, $W>($b) }.ok_or(Unbatched::Observer),
                )*
                (n, _) => Err(Unbatched::Units(n)),
            }
        }
    };
}

/// The unit counts with a batched kernel (the first group of [`unit_counts`]).
const UNITS: &[usize] = {
    macro_rules! first {
        (; $($a:literal),*; $($b:literal),*) => {
            &[$($a),*]
        };
    }
    unit_counts!(first!())
};

/// The AVX2 instances by size and strategy ([`batched::go`], [`instance::sampled::sampled_go`]).
///
/// # Safety
/// On x86-64 the CPU must have AVX2 (every instance is compiled for it).
#[inline(always)]
unsafe fn by_size<const W: usize>(b: &Batch<'_>) -> Result<Vec<RunOutcome>, Unbatched> {
    unit_counts!(batched_table!(b, W))
}

//! The firmware of `cargo xtask embedded`: steps dobc's `FixedDiscreteObserver` on the
//! reference plant (TDOBC, causal and robust IDOBC, at m = 1 and m = 4) and prints one line per
//! run over semihosting:
//!
//! ```text
//! row m=4 strategy=causal float=f64 hash=… d_hat=…,… settled_err=… rel_err=… insns_mean=979
//!     insns_min=… insns_max=… stack=… observer=…
//! ```
//!
//! then the same rows with the `f32` observer (`float=f32`, dobc_fw_reference::run_f32: the
//! instructions are the `f32` step's; `rel_err` its distance to the `f64` observer).
//!
//! - `hash`, `d_hat`, `settled_err`: the estimates' bits (dobc_fw_reference), compared by the
//!   host with its own run;
//! - `insns_*`: guest instructions per `step` call (QEMU `-icount`; see dobc_fw_board);
//! - `stack`: bytes of stack one `step` call reaches below its caller (painting);
//! - `observer`: `size_of` the `FixedDiscreteObserver` (RAM, wherever the caller keeps it).
//!
//! Exits with status 0 when every observer settled on the disturbance, 1 otherwise.
#![no_std]
#![no_main]
#![allow(non_snake_case)]

use core::fmt::Write;
use core::hint::black_box;
use core::sync::atomic::{Ordering::SeqCst, compiler_fence};

use dobc::{FixedDiscreteObserver, ObserverError, Real};
use dobc_fw_board::{self as board, Calibration, Out};
use dobc_fw_reference::{self as reference, Kind, Outcome, Plant, STEPS};
use panic_halt as _;

/// The measured call: what a control loop does once per sample.
#[inline(never)]
fn step_once<const M: usize, const NX: usize, T: Real>(
    ob: &mut FixedDiscreteObserver<M, NX, T>,
    dt: T,
    X: &[T; NX],
    w_m: &[T; M],
) -> [T; M] {
    ob.step(dt, X, w_m, None)
}

/// Instructions of the counted calls: sum, fewest, most (in counter ticks).
struct Count {
    sum: u64,
    min: u32,
    max: u32,
}

impl Count {
    fn new() -> Self {
        Count {
            sum: 0,
            min: u32::MAX,
            max: 0,
        }
    }

    /// One counted [`step_once`].
    #[allow(non_snake_case)]
    fn step<const M: usize, const NX: usize, T: Real>(
        &mut self,
        cal: &Calibration,
        ob: &mut FixedDiscreteObserver<M, NX, T>,
        dt: T,
        X: &[T; NX],
        w_m: &[T; M],
    ) -> [T; M] {
        let (d, ticks) = timed_step(ob, dt, X, w_m);
        let t = ticks.saturating_sub(cal.overhead);
        self.sum += t as u64;
        self.min = self.min.min(t);
        self.max = self.max.max(t);
        d
    }
}

/// [`step_once`] between two counter reads, and the ticks between them. A function of its
/// own, never inlined, so that none of the caller's work (the simulated plant, the noise, the
/// comparisons) can be scheduled between the reads: a compiler fence orders memory accesses
/// only, and float arithmetic on registers (or soft-float calls, which the compiler knows to be
/// pure) may otherwise move into the measured window.
#[inline(never)]
#[allow(non_snake_case)]
fn timed_step<const M: usize, const NX: usize, T: Real>(
    ob: &mut FixedDiscreteObserver<M, NX, T>,
    dt: T,
    X: &[T; NX],
    w_m: &[T; M],
) -> ([T; M], u32) {
    let t0 = board::now();
    compiler_fence(SeqCst);
    let d = step_once(ob, black_box(dt), black_box(X), black_box(w_m));
    compiler_fence(SeqCst);
    let t1 = board::now();
    (d, board::elapsed(t0, t1))
}

/// The `f64` row of `kind`: the reference loop with every `step` counted.
fn row<const M: usize, const NX: usize>(
    plant: &Plant<M, NX>,
    kind: Kind,
    cal: &Calibration,
) -> bool {
    let mut count = Count::new();
    let run = reference::run(plant, kind, STEPS, |ob, dt, X, w| {
        count.step(cal, ob, dt, X, w)
    });
    report(kind, run, &count, cal)
}

/// The `f32` row of `kind`: the `f32` observer's `step` counted.
fn row_f32<const M: usize, const NX: usize>(
    plant: &Plant<M, NX>,
    kind: Kind,
    cal: &Calibration,
) -> bool {
    let mut count = Count::new();
    let run = reference::run_f32(plant, kind, STEPS, |ob, dt, X, w| {
        count.step(cal, ob, dt, X, w)
    });
    report(kind, run, &count, cal)
}

/// Measures the stack of a step and prints the row.
fn report<const M: usize, const NX: usize, T: Real>(
    kind: Kind,
    run: Result<(Outcome<M, T>, FixedDiscreteObserver<M, NX, T>), ObserverError>,
    count: &Count,
    cal: &Calibration,
) -> bool {
    let (outcome, mut ob) = match run {
        Ok(r) => r,
        Err(_) => {
            let _ = writeln!(
                Out,
                "error m={} strategy={} float={}: construction failed",
                M,
                kind.name(),
                T::NAME
            );
            return false;
        }
    };
    // The stack one step reaches below this frame: paint, step a few times (nothing else runs
    // in between, so only the observer's calls touch the painted words).
    let (X, w) = ([T::ZERO; NX], [T::ZERO; M]);
    let dt = T::from_f64(reference::DT);
    let lo = board::stack_floor();
    let hi = board::paint_below_sp(lo);
    for _ in 0..4 {
        black_box(step_once(
            &mut ob,
            black_box(dt),
            black_box(&X),
            black_box(&w),
        ));
    }
    let stack = board::stack_used(lo, hi);
    let mut out = Out;
    let _ = write!(out, "row ");
    let _ = reference::write_row(&mut out, kind, &outcome);
    let _ = writeln!(
        out,
        " insns_mean={} insns_min={} insns_max={} stack={} observer={}",
        cal.insns_mean(count.sum, STEPS as u64),
        cal.insns(count.min as u64),
        cal.insns(count.max as u64),
        stack,
        core::mem::size_of::<FixedDiscreteObserver<M, NX, T>>(),
    );
    outcome.settled()
}

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    board::init();
    let (core, fpu64) = board::core_name();
    let cal = board::calibrate();
    let _ = writeln!(
        Out,
        "core {} (f64 in hardware: {}); counter {}: {} instructions = {} ticks, read overhead {}",
        core,
        if fpu64 { "yes" } else { "no" },
        board::COUNTER,
        cal.insns,
        cal.ticks,
        cal.overhead
    );
    if cal.ticks == 0 {
        let _ = writeln!(Out, "error: the counter does not count");
        board::exit(1);
    }
    let mut ok = true;
    let p1 = reference::mass_spring();
    for kind in Kind::ALL {
        ok &= row(&p1, kind, &cal);
    }
    let p4 = reference::chain4();
    for kind in Kind::ALL {
        ok &= row(&p4, kind, &cal);
    }
    for kind in Kind::ALL {
        ok &= row_f32(&p1, kind, &cal);
    }
    for kind in Kind::ALL {
        ok &= row_f32(&p4, kind, &cal);
    }
    let _ = writeln!(
        Out,
        "{}",
        if ok {
            "done: all settled"
        } else {
            "done: FAILED"
        }
    );
    board::exit(if ok { 0 } else { 1 })
}

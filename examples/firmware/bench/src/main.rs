//! The firmware of `cargo xtask embedded`: steps dobc's `FixedDiscreteObserver` on the
//! reference plant (TDOBC, causal and robust IDOBC, at m = 1 and m = 4) and prints one line per
//! run over semihosting:
//!
//! ```text
//! row m=4 strategy=causal float=f64 hash=… d_hat=…,… settled_err=… insns_mean=979 insns_min=…
//!     insns_max=… stack=… observer=…
//! ```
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

use dobc::FixedDiscreteObserver;
use dobc_fw_board::{self as board, Calibration, Out};
use dobc_fw_reference::{self as reference, Kind, Plant, STEPS};
use panic_halt as _;

/// The measured call: what a control loop does once per sample.
#[inline(never)]
fn step_once<const M: usize, const NX: usize>(
    ob: &mut FixedDiscreteObserver<M, NX>,
    dt: f64,
    X: &[f64; NX],
    w_m: &[f64; M],
) -> [f64; M] {
    ob.step(dt, X, w_m, None)
}

/// One run of the reference loop with every `step` counted; prints its row.
#[allow(non_snake_case)]
fn row<const M: usize, const NX: usize>(
    plant: &Plant<M, NX>,
    kind: Kind,
    cal: &Calibration,
) -> bool {
    let (mut sum, mut min, mut max) = (0u64, u32::MAX, 0u32);
    let run = reference::run(plant, kind, STEPS, |ob, dt, X, w_m| {
        let t0 = board::now();
        compiler_fence(SeqCst);
        let d = step_once(ob, black_box(dt), black_box(X), black_box(w_m));
        compiler_fence(SeqCst);
        let t1 = board::now();
        let t = board::elapsed(t0, t1).saturating_sub(cal.overhead);
        sum += t as u64;
        min = min.min(t);
        max = max.max(t);
        d
    });
    let (outcome, mut ob) = match run {
        Ok(r) => r,
        Err(_) => {
            let _ = writeln!(
                Out,
                "error m={} strategy={}: construction failed",
                M,
                kind.name()
            );
            return false;
        }
    };
    // The stack one step reaches below this frame: paint, step a few times (nothing else runs
    // in between, so only the observer's calls touch the painted words).
    let (X, w) = ([0.0; NX], [0.0; M]);
    let lo = board::stack_floor();
    let hi = board::paint_below_sp(lo);
    for _ in 0..4 {
        black_box(step_once(
            &mut ob,
            black_box(reference::DT),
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
        cal.insns(sum) / STEPS as u64,
        cal.insns(min as u64),
        cal.insns(max as u64),
        stack,
        core::mem::size_of::<FixedDiscreteObserver<M, NX>>(),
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

//! The images that give the flash figures: each builds one observer of the reference plant from
//! its arrays and runs the closed loop (estimate, compensate, step, advance the plant) for
//! [`STEPS`] samples, printing nothing: no `core::fmt`, so the image holds what dobc, the float
//! routines and the runtime take. The smallest, `img-causal-m1`, is the smallest useful image
//! of docs/embedding.md.
//!
//! Each image is what a firmware that uses one strategy would carry: the observer's matrices
//! formed at compile time (`const`, [`Plant::matrices`]), so that no `f64` arithmetic is
//! linked for them, and the step compiled for that strategy alone
//! ([`FixedDiscreteObserver::step_only`] with a constant kind).
//!
//! The `f32` images (`img-*-f32`) run the same loop in `f32` throughout: the observer from
//! [`FixedObserver::from_f64`] and the plant rounded to `f32` ([`Plant::to`]), as a firmware
//! for a single-precision FPU would.
//!
//! The result goes out through the exit status alone (semihosting): 255 when the observer did
//! not settle on the disturbance, otherwise `ceil(stack / 64)` (1..=254), where `stack` is the
//! whole program's stack in bytes (from the initial stack pointer down to the deepest word
//! written, by painting).
#![no_std]
#![allow(non_snake_case)]

use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, Real};
use dobc_fw_board as board;
use dobc_fw_reference::{DT, Kind, Plant, SETTLED_TOL, STEPS};

/// Bytes of stack per unit of the exit status.
pub const STACK_UNIT: usize = 64;

/// Runs the loop in `T` with the observer of `kind` made from `mats` (the plant's
/// [`Plant::matrices`], which a binary forms at compile time: `const MATS`) and exits (see the
/// crate's documentation).
pub fn image<const M: usize, const NX: usize, T: Real>(
    plant: &Plant<M, NX>,
    mats: &FixedMatrices<M, NX>,
    kind: Kind,
) -> ! {
    let lo = board::stack_floor();
    let sp = board::paint_below_sp(lo);
    let settled = closed_loop::<M, NX, T>(plant, mats, kind);
    // Everything above the painted range is in use (this frame, the runtime's start), and
    // below it down to the deepest word the loop wrote.
    let stack = board::stack_top() - (sp - board::stack_used(lo, sp));
    if !settled {
        board::exit(255);
    }
    board::exit(stack.div_ceil(STACK_UNIT).clamp(1, 254) as u8)
}

#[inline(never)]
fn closed_loop<const M: usize, const NX: usize, T: Real>(
    plant: &Plant<M, NX>,
    mats: &FixedMatrices<M, NX>,
    kind: Kind,
) -> bool {
    let Ok(obs) = FixedObserver::<M, NX, T>::from_f64(kind.strategy(), mats) else {
        return false;
    };
    let sim = plant.to::<T>();
    let dt = T::from_f64(DT);
    let mut X = [T::ZERO; NX];
    let mut ob = FixedDiscreteObserver::new(obs, &X);
    let mut err = T::ZERO;
    for k in 0..STEPS {
        let d_hat = ob.estimate(&X);
        let d = sim.d(k, STEPS);
        let (mut w, mut u) = ([T::ZERO; M], [T::ZERO; M]);
        for i in 0..M {
            w[i] = -d_hat[i];
            u[i] = w[i] + d[i];
            if k >= STEPS - STEPS / 10 {
                err = err.max((d_hat[i] - d[i]).abs());
            }
        }
        // The step compiled for this strategy alone (a constant kind): no other strategy's
        // derivative is in the image.
        if ob.step_only(kind.step_kind(), dt, &X, &w, None).is_none() {
            return false;
        }
        sim.rk4(&mut X, &u, dt);
    }
    err < T::from_f64(SETTLED_TOL)
}

//! The C ABI from Rust: the observer it makes equals dobc's, and every bad argument (NULL,
//! misaligned, wrong length, unsupported size, unknown strategy, bad parameter, non-finite
//! entry, non-Hurwitz gain, bad left inverse, bad dt) is refused with its status and a
//! message naming it.

use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, Strategy};
use dobc_ffi::*;
use std::ffi::CStr;
use std::ptr::{null, null_mut};

// The plant of dobc's FixedObserver example: ẋ = v, v̇ = −2x − 0.5v + w + d, L = [0, 30].
const A: [f64; 4] = [0.0, 1.0, -2.0, -0.5];
const B: [f64; 2] = [0.0, 1.0];
const L: [f64; 2] = [0.0, 30.0];
const BPLUS: [f64; 2] = [0.0, 1.0];
const X0: [f64; 2] = [0.1, -0.2];

fn causal() -> DobcStrategy {
    DobcStrategy {
        kind: DobcStrategyKind::IdobcCausal as u32,
        c: 2.0,
        delta: 0.5,
        ell: 20.0,
        noise_gain: 0.0,
        noise_tau_s: 0.0,
    }
}

fn last_error() -> String {
    let mut buf = [0 as std::ffi::c_char; 512];
    let n = unsafe { dobc_last_error(buf.as_mut_ptr(), buf.len()) };
    let s = unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_string();
    assert_eq!(n, s.len(), "the whole message fits");
    s
}

/// Creates from the plant with the given arrays; returns the status and the handle.
fn from_plant(
    m: usize,
    nx: usize,
    s: &DobcStrategy,
    a: &[f64],
    b: &[f64],
    l: &[f64],
    bplus: &[f64],
    x0: &[f64],
) -> (DobcStatus, *mut DobcObserver) {
    // A non-NULL value that must be overwritten with NULL on error.
    let mut out = std::ptr::NonNull::<DobcObserver>::dangling().as_ptr();
    let st = unsafe {
        dobc_observer_new_from_plant(
            m,
            nx,
            s,
            a.as_ptr(),
            a.len(),
            b.as_ptr(),
            b.len(),
            l.as_ptr(),
            l.len(),
            bplus.as_ptr(),
            bplus.len(),
            x0.as_ptr(),
            x0.len(),
            &mut out,
        )
    };
    if st != DobcStatus::Ok {
        assert!(out.is_null(), "{st:?}: *out is NULL on error");
    }
    (st, out)
}

fn example() -> *mut DobcObserver {
    let (st, h) = from_plant(1, 2, &causal(), &A, &B, &L, &BPLUS, &X0);
    assert_eq!(st, DobcStatus::Ok, "{}", last_error());
    h
}

/// Refused with `status`, and the message contains `needle`.
fn refused(st: DobcStatus, status: DobcStatus, needle: &str) {
    assert_eq!(st, status);
    let msg = last_error();
    assert!(msg.contains(needle), "{msg:?} should name {needle:?}");
}

fn d_hat(h: *const DobcObserver) -> f64 {
    let mut d = [f64::NAN];
    assert_eq!(
        unsafe { dobc_observer_d_hat(h, d.as_mut_ptr(), 1) },
        DobcStatus::Ok
    );
    d[0]
}

#[test]
fn steps_equal_dobc_bit_for_bit_from_the_plant_and_from_the_matrices() {
    let rows = |v: &[f64]| [[v[0], v[1]]];
    let mats = FixedMatrices::<1, 2>::from_plant(
        &[[A[0], A[1]], [A[2], A[3]]],
        &[[B[0]], [B[1]]],
        &rows(&L),
        &rows(&BPLUS),
    );
    let strategy = Strategy::IdobcCausal {
        c: 2.0,
        delta: 0.5,
        ell: 20.0,
    };
    let mut rust = FixedDiscreteObserver::new(FixedObserver::new(strategy, &mats).unwrap(), &X0);
    let plant = example();
    let flat = |m: &[[f64; 2]; 1]| m[0].to_vec();
    let mut matrices = std::ptr::null_mut();
    let st = unsafe {
        dobc_observer_new_from_matrices(
            1,
            2,
            &causal(),
            flat(&mats.L).as_ptr(),
            2,
            mats.LB[0].as_ptr(),
            1,
            flat(&mats.G).as_ptr(),
            2,
            flat(&mats.H).as_ptr(),
            2,
            flat(&mats.Bplus).as_ptr(),
            2,
            X0.as_ptr(),
            2,
            &mut matrices,
        )
    };
    assert_eq!(st, DobcStatus::Ok, "{}", last_error());
    for k in 0..400 {
        let t = k as f64 * 0.01;
        let x = [0.1 * (t * 1.3).sin(), 0.13 * (t * 1.3).cos()];
        let w = [0.5 * (0.7 * t).sin()];
        let want = rust.step(0.01, &x, &w, None)[0];
        for h in [plant, matrices] {
            let st =
                unsafe { dobc_observer_step(h, 0.01, x.as_ptr(), 2, w.as_ptr(), 1, null(), 0) };
            assert_eq!(st, DobcStatus::Ok);
            assert_eq!(d_hat(h).to_bits(), want.to_bits(), "sample {k}");
        }
    }
    assert!(rust.d_hat()[0].abs() > 0.1, "the observer moved");
    // estimate: d̂ = P + L x without a step.
    let x = [0.3, 0.4];
    let want = rust.estimate(&x)[0];
    assert_eq!(
        unsafe { dobc_observer_estimate(plant, x.as_ptr(), 2) },
        DobcStatus::Ok
    );
    assert_eq!(d_hat(plant).to_bits(), want.to_bits());
    unsafe {
        dobc_observer_free(plant);
        dobc_observer_free(matrices);
    }
}

#[test]
fn reset_restarts_the_observer_as_created() {
    let (a, b) = (example(), example());
    let x = [0.05, 0.02];
    let w = [1.0];
    let step = |h| unsafe { dobc_observer_step(h, 0.02, x.as_ptr(), 2, w.as_ptr(), 1, null(), 0) };
    for _ in 0..50 {
        assert_eq!(step(a), DobcStatus::Ok);
    }
    assert_ne!(d_hat(a), 0.0);
    assert_eq!(
        unsafe { dobc_observer_reset(a, X0.as_ptr(), 2) },
        DobcStatus::Ok
    );
    assert_eq!(d_hat(a), 0.0, "d̂ = 0 after a reset");
    for _ in 0..50 {
        step(a);
        step(b);
        assert_eq!(d_hat(a).to_bits(), d_hat(b).to_bits());
    }
    let (mut m, mut nx) = (0, 0);
    assert_eq!(
        unsafe { dobc_observer_dims(a, &mut m, &mut nx) },
        DobcStatus::Ok
    );
    assert_eq!((m, nx), (1, 2));
    unsafe {
        dobc_observer_free(a);
        dobc_observer_free(b);
        dobc_observer_free(null_mut());
    }
}

#[test]
fn creation_refuses_bad_arguments_naming_them() {
    let s = causal();
    let (st, _) = from_plant(1, 2, &s, &A[..3], &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::WrongLength, "A has length 3, expected 4");
    let (st, _) = from_plant(1, 2, &s, &A, &B, &L, &BPLUS, &X0[..1]);
    refused(st, DobcStatus::WrongLength, "x0 has length 1, expected 2");
    let (st, _) = from_plant(2, 3, &s, &A, &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::UnsupportedSize, "(m, nx) = (2, 3)");
    let (st, _) = from_plant(0, 0, &s, &A, &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::UnsupportedSize, "(3, 6)");
    let bad_kind = DobcStrategy { kind: 7, ..s };
    let (st, _) = from_plant(1, 2, &bad_kind, &A, &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::UnknownStrategy, "strategy.kind = 7");
    let bad_delta = DobcStrategy { delta: 0.0, ..s };
    let (st, _) = from_plant(1, 2, &bad_delta, &A, &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::InvalidParameter, "delta");
    let bad_ell = DobcStrategy { ell: f64::NAN, ..s };
    let (st, _) = from_plant(1, 2, &bad_ell, &A, &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::InvalidParameter, "ell");
    let mut a = A;
    a[2] = f64::INFINITY;
    let (st, _) = from_plant(1, 2, &s, &a, &B, &L, &BPLUS, &X0);
    refused(st, DobcStatus::NonFiniteEntry, "A[1][0] = inf");
    let (st, _) = from_plant(1, 2, &s, &A, &B, &[0.0, -30.0], &BPLUS, &X0);
    refused(st, DobcStatus::NotHurwitz, "Hurwitz");
    let (st, _) = from_plant(1, 2, &s, &A, &B, &L, &[0.0, 2.0], &X0);
    refused(st, DobcStatus::NotLeftInverse, "(Bplus·B)[0][0] = 2");
    // TDOBC never reads B⁺: zeros are accepted.
    let tdobc = DobcStrategy {
        kind: DobcStrategyKind::Tdobc as u32,
        ..s
    };
    let (st, h) = from_plant(1, 2, &tdobc, &A, &B, &L, &[0.0, 0.0], &X0);
    assert_eq!(st, DobcStatus::Ok);
    unsafe { dobc_observer_free(h) };
    // NULL pointers.
    let mut out = null_mut();
    let st = unsafe {
        dobc_observer_new_from_plant(
            1,
            2,
            &s,
            null(),
            4,
            B.as_ptr(),
            2,
            L.as_ptr(),
            2,
            BPLUS.as_ptr(),
            2,
            X0.as_ptr(),
            2,
            &mut out,
        )
    };
    refused(st, DobcStatus::NullPointer, "A is NULL");
    let st = unsafe {
        dobc_observer_new_from_plant(
            1,
            2,
            null(),
            A.as_ptr(),
            4,
            B.as_ptr(),
            2,
            L.as_ptr(),
            2,
            BPLUS.as_ptr(),
            2,
            X0.as_ptr(),
            2,
            &mut out,
        )
    };
    refused(st, DobcStatus::NullPointer, "strategy is NULL");
    let st = unsafe {
        dobc_observer_new_from_plant(
            1,
            2,
            &s,
            A.as_ptr(),
            4,
            B.as_ptr(),
            2,
            L.as_ptr(),
            2,
            BPLUS.as_ptr(),
            2,
            X0.as_ptr(),
            2,
            null_mut(),
        )
    };
    refused(st, DobcStatus::NullPointer, "out is NULL");
}

#[test]
fn calls_refuse_bad_arguments_naming_them() {
    let h = example();
    let x = [0.0; 2];
    let w = [0.0; 1];
    let step = |h, dt: f64, x: *const f64, xl, w: *const f64, wl, e: *const f64, el| unsafe {
        dobc_observer_step(h, dt, x, xl, w, wl, e, el)
    };
    refused(
        step(null_mut(), 0.01, x.as_ptr(), 2, w.as_ptr(), 1, null(), 0),
        DobcStatus::NullPointer,
        "obs is NULL",
    );
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        refused(
            step(h, dt, x.as_ptr(), 2, w.as_ptr(), 1, null(), 0),
            DobcStatus::InvalidTimeStep,
            "dt",
        );
    }
    refused(
        step(h, 0.01, x.as_ptr(), 3, w.as_ptr(), 1, null(), 0),
        DobcStatus::WrongLength,
        "x has length 3, expected 2",
    );
    refused(
        step(h, 0.01, x.as_ptr(), 2, null(), 1, null(), 0),
        DobcStatus::NullPointer,
        "w_m is NULL",
    );
    refused(
        step(h, 0.01, x.as_ptr(), 2, w.as_ptr(), 1, w.as_ptr(), 2),
        DobcStatus::WrongLength,
        "e_true has length 2, expected 1",
    );
    // A double pointer one byte off.
    let bytes = [0u64; 4];
    let odd = unsafe { bytes.as_ptr().cast::<u8>().add(1) }.cast::<f64>();
    refused(
        step(h, 0.01, odd, 2, w.as_ptr(), 1, null(), 0),
        DobcStatus::MisalignedPointer,
        "x is not aligned",
    );
    let mut d = [0.0; 2];
    refused(
        unsafe { dobc_observer_d_hat(h, d.as_mut_ptr(), 2) },
        DobcStatus::WrongLength,
        "d_hat has length 2, expected 1",
    );
    refused(
        unsafe { dobc_observer_d_hat(h, null_mut(), 1) },
        DobcStatus::NullPointer,
        "d_hat is NULL",
    );
    refused(
        unsafe { dobc_observer_reset(h, x.as_ptr(), 1) },
        DobcStatus::WrongLength,
        "x0 has length 1",
    );
    refused(
        unsafe { dobc_observer_estimate(h, null(), 2) },
        DobcStatus::NullPointer,
        "x is NULL",
    );
    // A refused call leaves the observer as it was.
    assert_eq!(d_hat(h), 0.0);
    unsafe { dobc_observer_free(h) };
}

#[test]
fn status_messages_and_the_last_error_buffer() {
    for code in 0..14 {
        let s = unsafe { CStr::from_ptr(dobc_status_message(code)) };
        assert!(!s.to_bytes().is_empty());
        assert_ne!(s.to_str().unwrap(), "unknown status", "{code}");
    }
    let s = unsafe { CStr::from_ptr(dobc_status_message(99)) };
    assert_eq!(s.to_str().unwrap(), "unknown status");
    let (st, _) = from_plant(1, 2, &causal(), &A[..1], &B, &L, &BPLUS, &X0);
    assert_eq!(st, DobcStatus::WrongLength);
    let full = "A has length 1, expected 4";
    assert_eq!(unsafe { dobc_last_error(null_mut(), 0) }, full.len());
    let mut small = [0x55 as std::ffi::c_char; 6];
    assert_eq!(
        unsafe { dobc_last_error(small.as_mut_ptr(), small.len()) },
        full.len()
    );
    let got = unsafe { CStr::from_ptr(small.as_ptr()) };
    assert_eq!(
        got.to_str().unwrap(),
        "A has",
        "truncated and NUL-terminated"
    );
    assert!(dobc_size_supported(3, 6) && dobc_size_supported(48, 96));
    assert!(!dobc_size_supported(3, 5) && !dobc_size_supported(0, 0));
    assert_eq!(SUPPORTED.len(), 18);
}

#[test]
fn every_supported_size_builds_and_steps_on_a_chain_plant() {
    // The m = 48 creation needs 3 MiB unoptimized (the_largest_size_is_created_on_a_small_stack),
    // more than a test thread's 2 MiB.
    on_stack(8 << 20, every_supported_size);
}

/// Runs `f` on a thread with `bytes` of stack; a panic in `f` fails the caller.
fn on_stack(bytes: usize, f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(bytes)
        .spawn(f)
        .expect("a test thread")
        .join()
        .expect("the checks");
}

fn every_supported_size() {
    for &(m, nx) in SUPPORTED {
        // ẋ_i = v_i (when nx = 2m), v̇ = −v + w + d, L = 10·[0, I], B⁺ = [0, I]; the
        // single-channel plants put the channel on the last state.
        let mut a = vec![0.0; nx * nx];
        let mut b = vec![0.0; nx * m];
        let mut l = vec![0.0; m * nx];
        for i in 0..m {
            let s = nx - m + i;
            if nx == 2 * m {
                a[i * nx + s] = 1.0;
            }
            a[s * nx + s] = -1.0;
            b[s * m + i] = 1.0;
            l[i * nx + s] = 10.0;
        }
        let bplus = l.iter().map(|v| v / 10.0).collect::<Vec<_>>();
        let x0 = vec![0.0; nx];
        let (st, h) = from_plant(m, nx, &causal(), &a, &b, &l, &bplus, &x0);
        assert_eq!(st, DobcStatus::Ok, "({m}, {nx}): {}", last_error());
        // A constant disturbance d = 1 on every channel with w = 0: v̇ = −v + 1.
        let (mut x, w, dt) = (vec![0.0; nx], vec![0.0; m], 0.01);
        for _ in 0..1000 {
            for i in 0..m {
                let s = nx - m + i;
                x[s] += dt * (-x[s] + 1.0);
            }
            let st = unsafe { dobc_observer_step(h, dt, x.as_ptr(), nx, w.as_ptr(), m, null(), 0) };
            assert_eq!(st, DobcStatus::Ok);
        }
        let mut d = vec![0.0; m];
        assert_eq!(
            unsafe { dobc_observer_d_hat(h, d.as_mut_ptr(), m) },
            DobcStatus::Ok
        );
        for (i, di) in d.iter().enumerate() {
            assert!((di - 1.0).abs() < 0.05, "({m}, {nx}) channel {i}: d̂ = {di}");
        }
        unsafe { dobc_observer_free(h) };
    }
}

/// Creating the largest observer (m = 48, nx = 96: about 0.2 MB of matrices, built on the
/// stack and moved into the handle) fits in a 1 MiB stack when optimized, 3 MiB in a debug
/// build. Measured: 512 KiB overflows in both, and 2 MiB (Rust's default for a spawned
/// thread) in a debug build (Rust 1.95).
#[test]
fn the_largest_size_is_created_on_a_small_stack() {
    let stack = if cfg!(debug_assertions) {
        3 << 20
    } else {
        1 << 20
    };
    on_stack(stack, || {
        let (m, nx) = (48, 96);
        let mut l = vec![0.0; m * nx];
        let mut b = vec![0.0; nx * m];
        for i in 0..m {
            l[i * nx + m + i] = 10.0;
            b[(m + i) * m + i] = 1.0;
        }
        let a = vec![0.0; nx * nx];
        let bplus = l.iter().map(|v| v / 10.0).collect::<Vec<_>>();
        let (st, h) = from_plant(m, nx, &causal(), &a, &b, &l, &bplus, &vec![0.0; nx]);
        assert_eq!(st, DobcStatus::Ok);
        unsafe { dobc_observer_free(h) };
    });
}

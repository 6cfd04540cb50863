//! The AVX forms of the [`FixedObserver`] methods (`*_avx`) against the portable methods, bit
//! for bit: for every strategy, on train-like chain plants of 4, 8, 12, 16, 24 and 48 channels (the
//! AVX forms apply), with an `L` that has a position band (so that `L` is a chain too), and
//! where they fall back (3 and 6 channels, a dense `L`). Inputs include NaN, ±∞, ±0 and
//! values on the switching term's kinks, where `sat` must behave as `f64::clamp`.
#![cfg(target_arch = "x86_64")]

use crate::common;

use dobc::{FixedObserver, Observer, Strategy};
use faer::Mat;

/// Sample `k`, element `i`, scaled by `s`; every seventh sample puts special values in.
fn value(k: usize, i: usize, s: f64) -> f64 {
    const SPECIAL: [f64; 8] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        1e300,
        -1e-310,
        f64::MIN_POSITIVE,
    ];
    if k % 7 == 3 && (i + k) % 3 == 0 {
        SPECIAL[(i + k) % SPECIAL.len()]
    } else {
        s * common::noise(k, i)
    }
}

/// The bits, with every NaN as one value: Rust leaves the sign and payload of a NaN result
/// unspecified (the compiler may swap the operands of an addition), and a simulation stops at
/// its first non-finite value, so no NaN payload reaches a result.
fn bits<const M: usize>(a: &[f64; M]) -> [u64; M] {
    a.map(|x| {
        if x.is_nan() {
            f64::NAN.to_bits()
        } else {
            x.to_bits()
        }
    })
}

/// Every `_avx` method equals its portable twin on 200 samples; returns whether the AVX
/// form applied.
fn check<const M: usize, const NX: usize>(L: &Mat<f64>) -> bool {
    let (A, B, _) = common::chain_plant(M);
    let mut applied = false;
    for s in common::strategies() {
        let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
        let f: FixedObserver<M, NX> = obs.fixed().unwrap();
        applied = f.avx_applies();
        for k in 0..200 {
            let P: [f64; M] = core::array::from_fn(|i| value(k, i, 1e3));
            let zeta: [f64; M] = core::array::from_fn(|i| value(k, i + M, 0.1));
            let X: [f64; NX] = core::array::from_fn(|i| value(k, i + 2 * M, 0.05));
            let w: [f64; M] = core::array::from_fn(|i| value(k, i + 4 * M, 1e4));
            // e·(1/δ) and the causal −r·(ℓ/δ) land on ±1 exactly for some channels.
            let e: [f64; M] = core::array::from_fn(|i| {
                if i % 4 == 1 {
                    50.0
                } else {
                    value(k, i + 5 * M, 80.0)
                }
            });
            let ell_inv_delta: [f64; M] = core::array::from_fn(|i| 0.4 + 0.1 * i as f64);
            // SAFETY: the CPU supports AVX (checked by the caller).
            let (dh, mut dP, mut dz) = (unsafe { f.d_hat_avx(&P, &X) }, [0.0; M], [0.0; M]);
            assert_eq!(bits(&dh), bits(&f.d_hat(&P, &X)), "{M} {s:?} d̂ at {k}");
            let (mut sp, mut sz) = ([0.0; M], [0.0; M]);
            match s {
                Strategy::Tdobc => {
                    unsafe { f.derivative_tdobc_avx(&P, &X, &w, &mut dP) };
                    f.derivative_tdobc(&P, &X, &w, &mut sp);
                }
                Strategy::IdobcOracle { .. } => {
                    unsafe { f.derivative_oracle_avx(&P, &X, &w, &e, &mut dP) };
                    f.derivative_oracle(&P, &X, &w, &e, &mut sp);
                }
                _ => {
                    unsafe { f.derivative_causal_avx(&P, &zeta, &X, &w, &mut dP, &mut dz) };
                    f.derivative_causal(&P, &zeta, &X, &w, &mut sp, &mut sz);
                    assert_eq!(bits(&dP), bits(&sp), "{M} {s:?} Ṗ at {k}");
                    assert_eq!(bits(&dz), bits(&sz), "{M} {s:?} ζ̇ at {k}");
                    let (mut rp, mut rz) = ([0.0; M], [0.0; M]);
                    unsafe {
                        f.derivative_robust_avx(&P, &zeta, &X, &w, &ell_inv_delta, &mut dP, &mut dz)
                    };
                    f.derivative_robust(&P, &zeta, &X, &w, &ell_inv_delta, &mut rp, &mut rz);
                    sp = rp;
                    sz = rz;
                }
            }
            assert_eq!(bits(&dP), bits(&sp), "{M} {s:?} Ṗ at {k}");
            assert_eq!(bits(&dz), bits(&sz), "{M} {s:?} ζ̇ at {k}");
        }
    }
    applied
}

/// The train's `L` (speeds only) plus a position diagonal, so that `L` is stored as a chain
/// (a wider position band would make `G = LB·L + L·A` dense in its speed block).
fn banded_L(n: usize) -> Mat<f64> {
    let (_, _, L) = common::chain_plant(n);
    Mat::from_fn(n, 2 * n, |i, j| {
        L[(i, j)] + if j == i { 300.0 + 10.0 * j as f64 } else { 0.0 }
    })
}

#[test]
fn avx_forms_are_the_portable_methods_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx") {
        eprintln!("SKIPPED: this CPU has no AVX; the AVX forms cannot run here");
        return;
    }
    // A FixedObserver<48, 96> holds its matrices inline (about 160 KiB: four 48 × 96 slots
    // and the 48 × 48 off-diagonal LB), and an unoptimised build keeps several copies of it in
    // one frame: more than the test thread's 2 MiB (`cargo test -p dobc` without --release).
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(every_size)
        .expect("a test thread")
        .join()
        .expect("the checks");
}

fn every_size() {
    let train = |n: usize| common::chain_plant(n).2;
    assert!(check::<4, 8>(&train(4)));
    assert!(check::<8, 16>(&train(8)));
    assert!(check::<12, 24>(&train(12)));
    assert!(check::<16, 32>(&train(16)));
    assert!(check::<24, 48>(&train(24)));
    assert!(check::<48, 96>(&train(48)));
    assert!(check::<8, 16>(&banded_L(8)));
    assert!(check::<12, 24>(&banded_L(12)));
    // Fallbacks: not a whole number of registers, and a dense L.
    assert!(!check::<3, 6>(&train(3)));
    assert!(!check::<6, 12>(&train(6)));
    let dense = Mat::from_fn(8, 16, |i, j| {
        train(8)[(i, j)] + 50.0 * (1.0 + i as f64 - 0.3 * j as f64)
    });
    assert!(!check::<8, 16>(&dense));
}

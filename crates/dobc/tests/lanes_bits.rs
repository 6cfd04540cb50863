//! The fixed observer on lanes against one run: every method on `[f64; W]` (W runs side by
//! side) and, on x86-64 with AVX, on `F64x4` registers, gives each lane the bits of the method
//! on that lane's values alone.

use dobc::{Observer, Strategy};
use faer::Mat;

/// A three-unit train's A and B, with the chain L of the train and a dense L.
fn plant() -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let A = Mat::from_fn(6, 6, |i, j| match (i, j) {
        (0, 3) | (1, 4) | (2, 5) => 1.0,
        (3, 0) => -0.8,
        (3, 1) | (4, 0) => 0.8,
        (4, 1) => -1.6,
        (4, 2) | (5, 1) => 0.8,
        (5, 2) => -0.8,
        (i, j) if i >= 3 && i == j => -0.06,
        _ => 0.0,
    });
    let B = Mat::from_fn(6, 3, |i, j| if i == j + 3 { 1.0e-5 } else { 0.0 });
    let chain = Mat::from_fn(3, 6, |i, j| if j == i + 3 { 3.0e4 } else { 0.0 });
    let dense = Mat::from_fn(3, 6, |i, j| {
        if j == i + 3 {
            3.0e4
        } else {
            ((i * 7 + j) as f64).sin()
        }
    });
    (A, B, chain, dense)
}

/// Each lane of every lane method equals the scalar method on that lane, bit for bit, for
/// every strategy, with the chain L of the train and with a dense L.
#[test]
fn lanes_equal_scalar_bits() {
    let (A, B, chain, dense) = plant();
    let strategies = [
        Strategy::Tdobc,
        Strategy::IdobcOracle {
            c: 2.0e4,
            delta: 50.0,
        },
        Strategy::IdobcCausal {
            c: 2.0e4,
            delta: 50.0,
            ell: 20.0,
        },
    ];
    const W: usize = 5;
    for L in [&chain, &dense] {
        for s in strategies {
            let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
            let f = obs.fixed::<3, 6>().unwrap();
            for k in 0..20 {
                let g = |i: usize, l: usize| ((k * 13 + i * 5 + l * 17) as f64 * 0.37).sin();
                let P: [[f64; W]; 3] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 1e3 * g(i, l)));
                let zeta: [[f64; W]; 3] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 0.1 * g(i + 3, l)));
                let X: [[f64; W]; 6] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 0.05 * g(i + 6, l)));
                let w: [[f64; W]; 3] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 1e4 * g(i + 12, l)));
                let e: [[f64; W]; 3] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 80.0 * g(i + 15, l)));
                let lane3 =
                    |a: &[[f64; W]; 3], l: usize| -> [f64; 3] { core::array::from_fn(|i| a[i][l]) };
                let lane6 =
                    |a: &[[f64; W]; 6], l: usize| -> [f64; 6] { core::array::from_fn(|i| a[i][l]) };
                let dh = f.d_hat(&P, &X);
                #[cfg(target_arch = "x86_64")]
                registers(&f, s, &P, &zeta, &X, &w, &e);
                let (mut dP, mut dz) = ([[0.0; W]; 3], [[0.0; W]; 3]);
                match s {
                    Strategy::Tdobc => f.derivative_tdobc(&P, &X, &w, &mut dP),
                    Strategy::IdobcOracle { .. } => f.derivative_oracle(&P, &X, &w, &e, &mut dP),
                    _ => f.derivative_causal(&P, &zeta, &X, &w, &mut dP, &mut dz),
                }
                for l in 0..W {
                    let (p, x, wl) = (lane3(&P, l), lane6(&X, l), lane3(&w, l));
                    let bits = |a: [f64; 3]| a.map(f64::to_bits);
                    assert_eq!(bits(lane3(&dh, l)), bits(f.d_hat(&p, &x)));
                    let (mut sp, mut sz) = ([0.0; 3], [0.0; 3]);
                    match s {
                        Strategy::Tdobc => f.derivative_tdobc(&p, &x, &wl, &mut sp),
                        Strategy::IdobcOracle { .. } => {
                            f.derivative_oracle(&p, &x, &wl, &lane3(&e, l), &mut sp)
                        }
                        _ => f.derivative_causal(&p, &lane3(&zeta, l), &x, &wl, &mut sp, &mut sz),
                    }
                    assert_eq!(bits(lane3(&dP, l)), bits(sp));
                    assert_eq!(bits(lane3(&dz, l)), bits(sz));
                }
            }
        }
    }
}

/// The same methods on `F64x4` (the first four lanes as registers) against the arrays.
#[cfg(target_arch = "x86_64")]
fn registers<const W: usize>(
    f: &dobc::FixedObserver<3, 6>,
    s: Strategy,
    P: &[[f64; W]; 3],
    zeta: &[[f64; W]; 3],
    X: &[[f64; W]; 6],
    w: &[[f64; W]; 3],
    e: &[[f64; W]; 3],
) {
    use dobc::{Avx, F64x4};
    let Some(avx) = Avx::detect() else {
        assert!(std::env::var("CI").is_err(), "CI runs on AVX machines");
        eprintln!("skipped: this CPU has no AVX");
        return;
    };
    fn four<const K: usize, const W: usize>(avx: Avx, a: &[[f64; W]; K]) -> [F64x4; K] {
        core::array::from_fn(|i| avx.load(a[i][..4].try_into().unwrap()))
    }
    fn first4<const K: usize, const W: usize>(a: &[[f64; W]; K]) -> [[u64; 4]; K] {
        core::array::from_fn(|i| core::array::from_fn(|l| a[i][l].to_bits()))
    }
    let bits = |a: [F64x4; 3]| -> [[u64; 4]; 3] { a.map(|r| r.store().map(f64::to_bits)) };
    let (p4, z4, x4, w4, e4) = (
        four(avx, P),
        four(avx, zeta),
        four(avx, X),
        four(avx, w),
        four(avx, e),
    );
    assert_eq!(bits(f.d_hat(&p4, &x4)), first4(&f.d_hat(P, X)));
    let (mut dP, mut dz) = ([[0.0; W]; 3], [[0.0; W]; 3]);
    let (mut dP4, mut dz4) = (p4, z4);
    match s {
        Strategy::Tdobc => {
            f.derivative_tdobc(P, X, w, &mut dP);
            f.derivative_tdobc(&p4, &x4, &w4, &mut dP4);
        }
        Strategy::IdobcOracle { .. } => {
            f.derivative_oracle(P, X, w, e, &mut dP);
            f.derivative_oracle(&p4, &x4, &w4, &e4, &mut dP4);
        }
        _ => {
            f.derivative_causal(P, zeta, X, w, &mut dP, &mut dz);
            f.derivative_causal(&p4, &z4, &x4, &w4, &mut dP4, &mut dz4);
            assert_eq!(bits(dz4), first4(&dz));
        }
    }
    assert_eq!(bits(dP4), first4(&dP));
}

/// `FixedObserver::step_lanes` over many samples: four runs side by side (on `[f64; 4]` and,
/// with AVX, on `F64x4` registers) keep each run's `FixedDiscreteObserver::step` state bit for
/// bit, and `set_state` gives that run's d̂; the robust strategy and a kind that is not the
/// observer's are refused with nothing changed.
#[test]
fn discrete_step_lanes_equal_step_bits() {
    use dobc::{FixedDiscreteObserver, StepKind};
    let (A, B, chain, dense) = plant();
    let (c, delta, ell) = (2.0e4, 50.0, 20.0);
    let cases = [
        (Strategy::Tdobc, StepKind::Tdobc),
        (Strategy::IdobcOracle { c, delta }, StepKind::Oracle),
        (Strategy::IdobcCausal { c, delta, ell }, StepKind::Causal),
    ];
    const W: usize = 4;
    let dt = 0.02;
    for L in [&chain, &dense] {
        for (s, kind) in cases {
            let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
            let f = obs.fixed::<3, 6>().unwrap();
            let sig =
                |k: usize, i: usize, l: usize| ((k * 13 + i * 5 + l * 17) as f64 * 0.37).sin();
            let X_at = |k: usize, l: usize| -> [f64; 6] {
                core::array::from_fn(|i| 0.05 * sig(k, i + 6, l))
            };
            let mut one: Vec<FixedDiscreteObserver<3, 6>> = (0..W)
                .map(|l| FixedDiscreteObserver::new(f.clone(), &X_at(0, l)))
                .collect();
            let lanes = |a: &dyn Fn(usize) -> [f64; 3]| -> [[f64; W]; 3] {
                core::array::from_fn(|i| core::array::from_fn(|l| a(l)[i]))
            };
            let mut P = lanes(&|l| *one[l].p());
            let mut zeta = lanes(&|l| *one[l].zeta());
            #[cfg(target_arch = "x86_64")]
            let avx = dobc::Avx::detect();
            #[cfg(target_arch = "x86_64")]
            let (mut P4, mut zeta4) = (P, zeta);
            for k in 0..300 {
                let X: [[f64; W]; 6] =
                    core::array::from_fn(|i| core::array::from_fn(|l| X_at(k, l)[i]));
                let w: [[f64; W]; 3] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 1e4 * sig(k, i + 12, l)));
                let e: [[f64; W]; 3] =
                    core::array::from_fn(|i| core::array::from_fn(|l| 80.0 * sig(k, i + 15, l)));
                let e_lanes = (kind == StepKind::Oracle).then_some(&e);
                assert!(f.step_lanes(kind, dt, &mut P, &mut zeta, &X, &w, e_lanes));
                #[cfg(target_arch = "x86_64")]
                if let Some(avx) = avx {
                    let reg = |a: &[[f64; W]; 3]| -> [dobc::F64x4; 3] {
                        core::array::from_fn(|i| avx.load(&a[i]))
                    };
                    let (mut p4, mut z4) = (reg(&P4), reg(&zeta4));
                    let x4: [dobc::F64x4; 6] = core::array::from_fn(|i| avx.load(&X[i]));
                    let e4 = reg(&e);
                    let e4 = (kind == StepKind::Oracle).then_some(&e4);
                    assert!(f.step_lanes(kind, dt, &mut p4, &mut z4, &x4, &reg(&w), e4));
                    (P4, zeta4) = (p4.map(dobc::F64x4::store), z4.map(dobc::F64x4::store));
                    assert_eq!(
                        P4.map(|r| r.map(f64::to_bits)),
                        P.map(|r| r.map(f64::to_bits))
                    );
                    assert_eq!(
                        zeta4.map(|r| r.map(f64::to_bits)),
                        zeta.map(|r| r.map(f64::to_bits))
                    );
                }
                for (l, ob) in one.iter_mut().enumerate() {
                    let x: [f64; 6] = core::array::from_fn(|i| X[i][l]);
                    let wl: [f64; 3] = core::array::from_fn(|i| w[i][l]);
                    let el: [f64; 3] = core::array::from_fn(|i| e[i][l]);
                    let d_hat = ob.step(dt, &x, &wl, Some(&el));
                    let bits = |a: [f64; 3]| a.map(f64::to_bits);
                    let (p, z): ([f64; 3], [f64; 3]) = (
                        core::array::from_fn(|i| P[i][l]),
                        core::array::from_fn(|i| zeta[i][l]),
                    );
                    assert_eq!(bits(p), bits(*ob.p()), "{s:?} sample {k} lane {l}");
                    assert_eq!(bits(z), bits(*ob.zeta()), "{s:?} sample {k} lane {l}");
                    let mut back = ob.clone();
                    back.set_state(&p, &z, &x);
                    assert_eq!(bits(back.d_hat()), bits(d_hat));
                }
            }
            // A kind that is not the observer's, and the robust strategy: refused, untouched.
            let other = if kind == StepKind::Tdobc {
                StepKind::Causal
            } else {
                StepKind::Tdobc
            };
            let (P0, z0) = (P, zeta);
            let X = [[0.01; W]; 6];
            assert!(!f.step_lanes(other, dt, &mut P, &mut zeta, &X, &[[1.0; W]; 3], None));
            assert_eq!((P, zeta), (P0, z0));
        }
    }
    let robust = Strategy::IdobcRobust {
        c,
        delta,
        ell,
        noise_gain: 1.0,
        noise_tau_s: 1.0,
    };
    {
        let obs = Observer::new(A.as_ref(), B.as_ref(), chain.as_ref(), robust).unwrap();
        let f = obs.fixed::<3, 6>().unwrap();
        let (mut P, mut zeta) = ([[1.0; W]; 3], [[2.0; W]; 3]);
        let X = [[0.01; W]; 6];
        assert!(!f.step_lanes(
            StepKind::Robust,
            dt,
            &mut P,
            &mut zeta,
            &X,
            &[[1.0; W]; 3],
            None
        ));
        assert_eq!((P, zeta), ([[1.0; W]; 3], [[2.0; W]; 3]));
    }
}

/// `Lane::sat` is `clamp(x, −1, 1)` for every lane type, bit for bit: on the kinks, just past
/// them, at ±0, ±∞ and NaN (compared as NaN: Rust leaves a NaN's payload open).
#[test]
fn sat_is_clamp_on_every_lane_type() {
    use dobc::Lane;
    let next =
        |x: f64, up: bool| f64::from_bits(if up { x.to_bits() + 1 } else { x.to_bits() - 1 });
    let specials = [
        f64::NAN,
        0.0,
        -0.0,
        1.0,
        -1.0,
        next(1.0, true),
        next(1.0, false),
        next(-1.0, true),
        next(-1.0, false),
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.5,
        -3.0,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        1e300,
    ];
    let same = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits();
    for chunk in specials.chunks(4) {
        let x: [f64; 4] = core::array::from_fn(|l| chunk[l]);
        let want = x.map(|v| v.clamp(-1.0, 1.0));
        let arrays = x.sat();
        #[cfg(target_arch = "x86_64")]
        let registers = dobc::Avx::detect().map(|avx| avx.load(&x).sat().store());
        #[cfg(not(target_arch = "x86_64"))]
        let registers: Option<[f64; 4]> = None;
        for l in 0..4 {
            assert!(same(x[l].sat(), want[l]), "f64 sat({:e})", x[l]);
            assert!(same(arrays[l], want[l]), "[f64; 4] sat({:e})", x[l]);
            if let Some(r) = registers {
                assert!(same(r[l], want[l]), "F64x4 sat({:e}) = {:e}", x[l], r[l]);
            }
            let x32 = x[l] as f32;
            let s32 = x32.sat();
            let w32 = x32.clamp(-1.0, 1.0);
            assert!((s32.is_nan() && w32.is_nan()) || s32.to_bits() == w32.to_bits());
        }
    }
}

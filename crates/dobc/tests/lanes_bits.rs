//! The fixed observer on lanes against one run: every method on `[f64; W]` (W runs side by
//! side) and, on x86-64 with AVX, on `F64x4` registers, gives each lane the bits of the method
//! on that lane's values alone.

use dobc::{Observer, Strategy};
use faer::Mat;

/// Each lane of every lane method equals the scalar method on that lane, bit for bit, for
/// every strategy, with the chain L of the train and with a dense L.
#[test]
fn lanes_equal_scalar_bits() {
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

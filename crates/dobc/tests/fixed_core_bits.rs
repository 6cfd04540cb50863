//! The fixed-size core (the `no_std` part of the crate) against the `std` observer, bit for
//! bit: a [`FixedDiscreteObserver`] built from the arrays that `Observer::fixed_matrices`
//! exports, stepped beside a [`DiscreteObserver`] on the same samples, for every strategy,
//! on the train-like chain plant (banded matrices) and with a dense `L`.

use crate::common;

use dobc::{DiscreteObserver, FixedDiscreteObserver, FixedObserver, Observer, Strategy};
use faer::Mat;

const M: usize = 3;
const NX: usize = 6;

fn run(L: &Mat<f64>) {
    let (A, B, _) = common::chain_plant(M);
    for s in common::strategies() {
        let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
        let mats = obs.fixed_matrices::<M, NX>().unwrap();
        let fixed = FixedObserver::new(s, &mats).unwrap();
        let X0: [f64; NX] = std::array::from_fn(|i| 0.02 * common::noise(0, i));
        let mut std_obs = DiscreteObserver::new(obs, &X0);
        let mut core_obs = FixedDiscreteObserver::new(fixed, &X0);
        assert_eq!(std_obs.d_hat(), core_obs.d_hat());
        let dt = 0.01;
        for k in 1..2000 {
            // Slow motion plus noise, large enough to cross the sat kinks both ways.
            let t = k as f64 * dt;
            let X: [f64; NX] = std::array::from_fn(|i| {
                0.01 * (0.3 * t + i as f64).sin() + 1e-3 * common::noise(k, i)
            });
            let w: [f64; M] = std::array::from_fn(|i| 5e3 * (0.1 * t * (i + 1) as f64).cos());
            let e: [f64; M] = std::array::from_fn(|i| 80.0 * common::noise(k, i + NX));
            let e_true = matches!(s, Strategy::IdobcOracle { .. }).then_some(e);
            let a = std_obs.estimate(&X).to_vec();
            let b = core_obs.estimate(&X);
            assert_eq!(a, b, "{s:?}: estimate at sample {k}");
            let a = std_obs
                .step(dt, &X, &w, e_true.as_ref().map(|e| &e[..]))
                .to_vec();
            let b = core_obs.step(dt, &X, &w, e_true.as_ref());
            // Bits, not values: also tells −0.0 from 0.0.
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "{s:?}: d̂ after sample {k}");
            let z = std_obs.state();
            assert_eq!(
                bits(&z[..M]),
                bits(core_obs.p()),
                "{s:?}: P after sample {k}"
            );
            if z.len() == 2 * M {
                assert_eq!(bits(&z[M..]), bits(core_obs.zeta()), "{s:?}: ζ after {k}");
            }
            if let Some(d) = std_obs.boundary_layer() {
                let c = core_obs.boundary_layer().unwrap();
                assert_eq!(bits(&d), bits(&c), "{s:?}: boundary layer after {k}");
            }
        }
        // The run did exercise the estimator: d̂ moved away from 0.
        assert!(core_obs.d_hat().iter().any(|d| d.abs() > 1.0), "{s:?}");
    }
}

#[test]
fn core_steps_bit_identical_to_std_on_the_chain_plant() {
    let (_, _, L) = common::chain_plant(M);
    run(&L);
}

#[test]
fn core_steps_bit_identical_to_std_with_a_dense_gain() {
    let (_, _, L) = common::chain_plant(M);
    let L = Mat::from_fn(M, NX, |i, j| {
        L[(i, j)]
            + if j == i + M {
                0.0
            } else {
                50.0 * (1.0 + i as f64 - 0.3 * j as f64)
            }
    });
    run(&L);
}

/// `FixedMatrices::from_plant` (plain loops, for users without `std`) forms the same products
/// as the faer construction to rounding.
#[test]
fn from_plant_matches_std_products() {
    let (A, B, L) = common::chain_plant(M);
    let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), common::strategies()[2]).unwrap();
    let exact = obs.fixed_matrices::<M, NX>().unwrap();
    let arr = |X: &Mat<f64>| -> Vec<Vec<f64>> {
        (0..X.nrows())
            .map(|i| (0..X.ncols()).map(|j| X[(i, j)]).collect())
            .collect()
    };
    let (a, b, l) = (arr(&A), arr(&B), arr(&L));
    let A_: [[f64; NX]; NX] = std::array::from_fn(|i| std::array::from_fn(|j| a[i][j]));
    let B_: [[f64; M]; NX] = std::array::from_fn(|i| std::array::from_fn(|j| b[i][j]));
    let L_: [[f64; NX]; M] = std::array::from_fn(|i| std::array::from_fn(|j| l[i][j]));
    let mine = dobc::FixedMatrices::from_plant(&A_, &B_, &L_, &exact.Bplus);
    let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-12 * scale;
    for i in 0..M {
        for j in 0..M {
            assert!(close(mine.LB[i][j], exact.LB[i][j], 1.0), "LB[{i}][{j}]");
        }
        for j in 0..NX {
            let gs = exact
                .G
                .iter()
                .flatten()
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            let hs = exact
                .H
                .iter()
                .flatten()
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            assert!(close(mine.G[i][j], exact.G[i][j], gs), "G[{i}][{j}]");
            assert!(close(mine.H[i][j], exact.H[i][j], hs), "H[{i}][{j}]");
        }
    }
}

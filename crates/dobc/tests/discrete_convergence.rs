//! The discrete form (one RK4 step per sample, zero-order hold of X, w_m and e_true) against
//! the continuous form integrated together with the plant, as dt → 0, with the observed
//! order of convergence: 4 when the held inputs really are constant (pure RK4), 1 when they
//! vary (the hold itself is first order).

use crate::common;

use common::rk4_step;
use dobc::{DiscreteObserver, Observer, Strategy};
use faer::mat;

fn observer(strategy: Strategy) -> Observer {
    let A = mat![[0.0, 1.0], [-0.5, -0.25]];
    let B = mat![[0.0], [0.5]];
    let L = mat![[0.0, 4.0]];
    Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), strategy).unwrap()
}

/// The causal case with a wide δ stays in the linear part of sat (a smooth right-hand
/// side); its switching version is checked separately, because RK4 loses its order at the
/// kinks of sat (measured: irregular orders between 2 and 5.5 with constant inputs).
fn strategies() -> [Strategy; 3] {
    [
        Strategy::Tdobc,
        Strategy::IdobcOracle { c: 1.0, delta: 0.5 },
        Strategy::IdobcCausal {
            c: 1.0,
            delta: 50.0,
            ell: 5.0,
        },
    ]
}

const SWITCHING_CAUSAL: Strategy = Strategy::IdobcCausal {
    c: 1.0,
    delta: 0.5,
    ell: 5.0,
};

fn d(t: f64) -> f64 {
    (2.0 * t).sin() + 0.5
}

fn w(t: f64) -> f64 {
    t.cos()
}

const T: f64 = 2.0;
const H0: f64 = 0.02;
const LEVELS: usize = 4;
const REF_DIV: usize = 128;

/// Reference: plant and continuous observer in one RK4 at H0/REF_DIV. Returns the plant
/// state at every fine grid point and the final d̂.
fn reference(obs: &Observer) -> (Vec<[f64; 2]>, f64) {
    let h = H0 / REF_DIV as f64;
    let nz = obs.state_len();
    let mut y = vec![0.0; 2 + nz];
    y[0] = 0.2;
    let X0 = [y[0], y[1]];
    obs.init(&X0, &mut y[2..]);
    let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
        let (X, z) = y.split_at(2);
        let (dX, dz) = dy.split_at_mut(2);
        let mut dh = [0.0];
        obs.d_hat(z, X, &mut dh);
        obs.derivative(z, X, &[w(t)], Some(&[dh[0] - d(t)]), dz);
        dX[0] = X[1];
        dX[1] = -0.5 * X[0] - 0.25 * X[1] + 0.5 * (w(t) + d(t));
    };
    let steps = (T / h).round() as usize;
    let mut s = vec![0.0; 5 * (2 + nz)];
    let mut Xs = Vec::with_capacity(steps + 1);
    for k in 0..steps {
        Xs.push([y[0], y[1]]);
        rk4_step(&mut f, k as f64 * h, h, &mut y, &mut s);
    }
    Xs.push([y[0], y[1]]);
    let mut dh = [0.0];
    obs.d_hat(&y[2..], &y[..2], &mut dh);
    (Xs, dh[0])
}

fn orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|p| (p[0] / p[1]).log2()).collect()
}

fn zoh_errors(strategy: Strategy, levels: usize) -> Vec<f64> {
    let obs = observer(strategy);
    let (Xs, d_ref) = reference(&obs);
    let mut errs = Vec::new();
    for level in 0..levels {
        let stride = REF_DIV >> level;
        let h = H0 / (1 << level) as f64;
        let mut disc = DiscreteObserver::new(obs.clone(), &Xs[0]);
        let steps = (T / h).round() as usize;
        for k in 0..steps {
            let t = k as f64 * h;
            let X = Xs[k * stride];
            let e = disc.estimate(&X)[0] - d(t);
            disc.step(h, &X, &[w(t)], Some(&[e]));
        }
        errs.push((disc.estimate(&Xs[steps * stride])[0] - d_ref).abs());
    }
    errs
}

#[test]
fn zero_order_hold_converges_with_order_one() {
    for strategy in strategies() {
        let errs = zoh_errors(strategy, LEVELS);
        let p = orders(&errs);
        println!("{}: errors {}, orders {p:.3?}", strategy.name(), sci(&errs));
        for q in &p {
            assert!(
                (q - 1.0).abs() < 0.1,
                "{}: observed order {q}, expected 1",
                strategy.name()
            );
        }
        assert!(errs[LEVELS - 1] < 1e-2);
    }
}

#[test]
fn switching_causal_converges_and_reaches_order_one() {
    // Pre-asymptotic orders 0.86, 0.89 at the coarse steps (sat kinks), 1.00 at the finest.
    let errs = zoh_errors(SWITCHING_CAUSAL, LEVELS + 1);
    let p = orders(&errs);
    println!("switching causal: errors {}, orders {p:.3?}", sci(&errs));
    assert!(p.iter().all(|q| *q > 0.7), "{p:?}");
    assert!((p[p.len() - 1] - 1.0).abs() < 0.1, "{p:?}");
}

#[test]
fn constant_inputs_converge_with_order_four() {
    // X, w_m and e_true really constant: the discrete step is exactly RK4 of the continuous
    // form, checked against an independent RK4 at a much finer step.
    let X = [0.3, -0.4];
    let wm = [0.7];
    let e = [0.2];
    for strategy in strategies() {
        let obs = observer(strategy);
        let nz = obs.state_len();
        let mut f = |_t: f64, z: &[f64], dz: &mut [f64]| obs.derivative(z, &X, &wm, Some(&e), dz);
        let mut z = vec![0.0; nz];
        obs.init(&[0.0, 0.0], &mut z);
        let hr = H0 / 1024.0;
        let mut s = vec![0.0; 5 * nz];
        for k in 0..(T / hr).round() as usize {
            rk4_step(&mut f, k as f64 * hr, hr, &mut z, &mut s);
        }
        let mut errs = Vec::new();
        for level in 0..LEVELS {
            let h = 4.0 * H0 / (1 << level) as f64;
            let mut disc = DiscreteObserver::new(obs.clone(), &[0.0, 0.0]);
            for _ in 0..(T / h).round() as usize {
                disc.step(h, &X, &wm, Some(&e));
            }
            let err = disc
                .state()
                .iter()
                .zip(&z)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            errs.push(err);
        }
        let p = orders(&errs);
        println!(
            "{} (constant inputs): errors {}, orders {p:.3?}",
            strategy.name(),
            sci(&errs)
        );
        for q in &p {
            assert!(
                *q > 3.7 && *q < 4.3,
                "{}: observed order {q}, expected 4",
                strategy.name()
            );
        }
    }
}

fn sci(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

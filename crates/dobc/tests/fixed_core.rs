//! The fixed-size core on its own, as a `no_std` user has it (this test also runs with
//! `--no-default-features`): construction from arrays, parameter checks, and the sampled
//! observer estimating a constant force on a mass–spring–damper.

use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, ObserverError, Strategy};

// ẋ = v,  mass·v̇ = −k x − b v + w + d
const MASS: f64 = 2.0;
const K: f64 = 1.0;
const B: f64 = 3.0;

fn matrices() -> FixedMatrices<1, 2> {
    let A = [[0.0, 1.0], [-K / MASS, -B / MASS]];
    let B_ = [[0.0], [1.0 / MASS]];
    // L·B = 4: the estimation error decays like exp(−4 t).
    let L = [[0.0, 4.0 * MASS]];
    let Bplus = [[0.0, MASS]];
    FixedMatrices::from_plant(&A, &B_, &L, &Bplus)
}

fn simulate(strategy: Strategy) -> f64 {
    let obs = FixedObserver::new(strategy, &matrices()).unwrap();
    let mut X = [0.0, 0.0];
    let mut ob = FixedDiscreteObserver::new(obs, &X);
    let d = 1.5;
    let dt = 1e-3;
    let f = |X: [f64; 2]| [X[1], (-K * X[0] - B * X[1] + d) / MASS];
    for _ in 0..20_000 {
        let k1 = f(X);
        let k2 = f([X[0] + 0.5 * dt * k1[0], X[1] + 0.5 * dt * k1[1]]);
        let k3 = f([X[0] + 0.5 * dt * k2[0], X[1] + 0.5 * dt * k2[1]]);
        let k4 = f([X[0] + dt * k3[0], X[1] + dt * k3[1]]);
        ob.step(dt, &X, &[0.0], None);
        for i in 0..2 {
            X[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    ob.estimate(&X)[0] - d
}

#[test]
fn sampled_core_estimates_a_constant_force() {
    assert!(simulate(Strategy::Tdobc).abs() < 1e-5);
    let causal = Strategy::IdobcCausal {
        c: 0.2,
        delta: 0.05,
        ell: 20.0,
    };
    assert!(simulate(causal).abs() < 1e-5);
}

#[test]
fn core_construction_checks_parameters_and_matrices() {
    let mats = matrices();
    let bad = Strategy::IdobcOracle {
        c: -1.0,
        delta: 1.0,
    };
    assert!(matches!(
        FixedObserver::new(bad, &mats),
        Err(ObserverError::InvalidParameter { name: "c", .. })
    ));
    let mut nan = mats;
    nan.G[0][1] = f64::NAN;
    assert!(matches!(
        FixedObserver::new(Strategy::Tdobc, &nan),
        Err(ObserverError::NonFiniteEntry {
            name: "G",
            row: 0,
            col: 1,
            ..
        })
    ));
    let mut unstable = mats;
    unstable.LB[0][0] = -4.0;
    assert!(matches!(
        FixedObserver::new(Strategy::Tdobc, &unstable),
        Err(ObserverError::NotHurwitz { .. })
    ));
}

/// The noise-robust strategy in the core: with white noise on the measured speed its boundary
/// layer widens above δ, and the estimate still settles on the constant force.
#[test]
fn robust_core_widens_its_layer_with_noise_and_still_estimates() {
    let s = Strategy::IdobcRobust {
        c: 0.2,
        delta: 0.05,
        ell: 5.0,
        noise_gain: 2.0,
        noise_tau_s: 1.0,
    };
    let obs = FixedObserver::new(s, &matrices()).unwrap();
    let mut X = [0.0, 0.0];
    let mut ob = FixedDiscreteObserver::new(obs, &X);
    assert_eq!(ob.boundary_layer(), Some([0.05]));
    let (d, dt) = (1.5, 1e-3);
    // A fixed-seed uniform noise of ±2 cm/s (xorshift; no std needed).
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut noise = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4e-2
    };
    let f = |X: [f64; 2]| [X[1], (-K * X[0] - B * X[1] + d) / MASS];
    let mut mean_err = 0.0;
    for k in 0..20_000 {
        let k1 = f(X);
        let k2 = f([X[0] + 0.5 * dt * k1[0], X[1] + 0.5 * dt * k1[1]]);
        let k3 = f([X[0] + 0.5 * dt * k2[0], X[1] + 0.5 * dt * k2[1]]);
        let k4 = f([X[0] + dt * k3[0], X[1] + dt * k3[1]]);
        let Xm = [X[0], X[1] + noise()];
        ob.step(dt, &Xm, &[0.0], None);
        if k >= 15_000 {
            mean_err += (ob.p()[0] + 8.0 * X[1] - d) / 5000.0;
        }
        for i in 0..2 {
            X[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let layer = ob.boundary_layer().unwrap()[0];
    assert!(layer > 0.05, "layer {layer}");
    // P + L·X with the true X: the slow part of d̂ (the noise through L·X left out).
    assert!(
        mean_err.abs() < 0.01,
        "mean error of the slow estimate {mean_err}"
    );
}

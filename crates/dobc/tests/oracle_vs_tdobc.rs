//! After a step in `d`, IDOBC with the oracle converges faster than TDOBC (and so does the
//! causal surrogate), on a two-state plant with `L·B = 1`.

use crate::common;

use common::rk4_step;
use dobc::{Observer, Strategy};
use faer::mat;

/// Returns (settling time to |e| < 0.02 after the step, ∫|e| dt after the step).
fn run(strategy: Strategy) -> (f64, f64) {
    let A = mat![[0.0, 1.0], [-0.5, -0.25]];
    let B = mat![[0.0], [0.5]];
    let L = mat![[0.0, 2.0]];
    let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), strategy).unwrap();
    let t_step = 1.0;
    let d = |t: f64| if t >= t_step { 1.0 } else { 0.0 };
    let h = 1e-4;
    let nz = obs.state_len();
    let mut y = vec![0.0; 2 + nz];
    obs.init(&[0.0, 0.0], &mut y[2..]);
    // The step sits on a grid point and d is held per RK4 step, as a sampled truth.
    let mut dk;
    let mut s = vec![0.0; 5 * (2 + nz)];
    let (mut settle, mut iae) = (f64::NAN, 0.0);
    let steps = (8.0 / h) as usize;
    for k in 0..=steps {
        let t = k as f64 * h;
        dk = d(t);
        let mut dh = [0.0];
        obs.d_hat(&y[2..], &y[..2], &mut dh);
        let e = dh[0] - dk;
        if t >= t_step {
            iae += e.abs() * h;
            if e.abs() >= 0.02 {
                settle = f64::NAN;
            } else if settle.is_nan() {
                settle = t - t_step;
            }
        }
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            let (X, z) = y.split_at(2);
            let (dX, dz) = dy.split_at_mut(2);
            let mut dh = [0.0];
            obs.d_hat(z, X, &mut dh);
            obs.derivative(z, X, &[0.0], Some(&[dh[0] - dk]), dz);
            dX[0] = X[1];
            dX[1] = -0.5 * X[0] - 0.25 * X[1] + 0.5 * dk;
        };
        rk4_step(&mut f, t, h, &mut y, &mut s);
    }
    (settle, iae)
}

#[test]
fn oracle_beats_tdobc_after_a_step() {
    let (ts_t, iae_t) = run(Strategy::Tdobc);
    let (ts_o, iae_o) = run(Strategy::IdobcOracle {
        c: 2.0,
        delta: 0.05,
    });
    let (ts_c, iae_c) = run(Strategy::IdobcCausal {
        c: 2.0,
        delta: 0.05,
        ell: 20.0,
    });
    println!("settling [s]: tdobc {ts_t:.3}, oracle {ts_o:.3}, causal {ts_c:.3}");
    println!("IAE: tdobc {iae_t:.4}, oracle {iae_o:.4}, causal {iae_c:.4}");
    // TDOBC: e = −exp(−t), so it settles after ln 50.
    assert!((ts_t - 50f64.ln()).abs() < 1e-3, "{ts_t}");
    assert!(ts_o < 0.5 * ts_t, "oracle {ts_o} vs tdobc {ts_t}");
    assert!(iae_o < 0.5 * iae_t, "oracle {iae_o} vs tdobc {iae_t}");
    assert!(ts_c < ts_t && iae_c < iae_t, "causal {ts_c}, {iae_c}");
}

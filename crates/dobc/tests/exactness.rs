//! For a linear plant with a constant `d`, `d̂ → d` at the rate set by the eigenvalues of
//! `L·B` (TDOBC: `e(t) = exp(−LB t) e(0)` exactly), or of the linearized switching loop.

use crate::common;

use common::{norm, rk4_step};
use dobc::{Observer, Strategy};
use faer::{Mat, mat};

/// nx = 4, m = 2, with a non-diagonal `L·B = [[1, 0.5], [0, 3]]` (`L = LB·B⁺`).
fn plant() -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let A = mat![
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-2.0, 1.0, -0.5, 0.0],
        [1.0, -1.0, 0.0, -0.3],
    ];
    let B = mat![[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.5, 2.0]];
    let LB = mat![[1.0, 0.5], [0.0, 3.0]];
    let Bplus = mat![[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, -0.25, 0.5]];
    let L = &LB * &Bplus;
    (A, B, L, LB)
}

const D: [f64; 2] = [2.0, -1.0];

/// Joint RK4 of plant and observer; returns `e(t_k) = d̂ − d` at `t_k = k·h`.
fn simulate(obs: &Observer, A: &Mat<f64>, B: &Mat<f64>, h: f64, t_end: f64) -> Vec<[f64; 2]> {
    let (nx, nz) = (4, obs.state_len());
    let mut y = vec![0.0; nx + nz];
    y[0] = 0.3;
    y[3] = -0.2;
    let X0 = y[..nx].to_vec();
    obs.init(&X0, &mut y[nx..]);
    let w = |t: f64| [0.5 * t.sin(), (0.7 * t).cos()];
    let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
        let (X, z) = y.split_at(nx);
        let (dX, dz) = dy.split_at_mut(nx);
        let wm = w(t);
        obs.derivative(z, X, &wm, None, dz);
        for i in 0..nx {
            dX[i] = (0..nx).map(|j| A[(i, j)] * X[j]).sum::<f64>()
                + (0..2).map(|j| B[(i, j)] * (wm[j] + D[j])).sum::<f64>();
        }
    };
    let steps = (t_end / h).round() as usize;
    let mut s = vec![0.0; 5 * (nx + nz)];
    let mut out = Vec::with_capacity(steps + 1);
    let mut dh = [0.0; 2];
    for k in 0..=steps {
        obs.d_hat(&y[nx..], &y[..nx], &mut dh);
        out.push([dh[0] - D[0], dh[1] - D[1]]);
        rk4_step(&mut f, k as f64 * h, h, &mut y, &mut s);
    }
    out
}

fn log_slope(e: &[[f64; 2]], h: f64, t1: f64, t2: f64) -> f64 {
    let k1 = (t1 / h).round() as usize;
    let k2 = (t2 / h).round() as usize;
    (norm(&e[k2]).ln() - norm(&e[k1]).ln()) / (t2 - t1)
}

#[test]
fn tdobc_error_is_exp_of_minus_lb_t() {
    let (A, B, L, LB) = plant();
    let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap();
    let h = 1e-3;
    let e = simulate(&obs, &A, &B, h, 10.0);
    // exp(−M t) for M = [[a, b], [0, d]]: off-diagonal b(e^{−at} − e^{−dt})/(a − d).
    let (a, b, d) = (LB[(0, 0)], LB[(0, 1)], LB[(1, 1)]);
    let e0 = [-D[0], -D[1]];
    for (k, ek) in e.iter().enumerate().step_by(500) {
        let t = k as f64 * h;
        let (ea, ed) = ((-a * t).exp(), (-d * t).exp());
        let exact = [ea * e0[0] + b * (ea - ed) / (a - d) * e0[1], ed * e0[1]];
        let err = norm(&[ek[0] - exact[0], ek[1] - exact[1]]);
        assert!(
            err <= 1e-9 * norm(&exact) + 1e-13,
            "t = {t}: e = {ek:?}, exact {exact:?}"
        );
    }
    // The decay rate is the smallest eigenvalue of L·B (1 here), not just a small end value.
    let slope = log_slope(&e, h, 4.0, 9.0);
    assert!(
        (slope + 1.0).abs() < 1e-3,
        "log‖e‖ slope {slope}, expected −1"
    );
}

#[test]
fn oracle_in_its_linear_region_decays_at_lb_plus_c_over_delta() {
    let (A, B, L, _) = plant();
    // |e| ≤ ‖d‖ < δ throughout: sat is linear, so ė = −(LB + c/δ·I) e, slowest rate 1 + c/δ.
    let (c, delta) = (5.0, 10.0);
    let obs = Observer::new(
        A.as_ref(),
        B.as_ref(),
        L.as_ref(),
        Strategy::IdobcOracle { c, delta },
    )
    .unwrap();
    let h = 1e-3;
    let steps = 8000;
    let nx = 4;
    let nz = obs.state_len();
    let mut y = vec![0.0; nx + nz];
    let X0 = y[..nx].to_vec();
    obs.init(&X0, &mut y[nx..]);
    let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
        let (X, z) = y.split_at(nx);
        let (dX, dz) = dy.split_at_mut(nx);
        let mut dh = [0.0; 2];
        obs.d_hat(z, X, &mut dh);
        let e = [dh[0] - D[0], dh[1] - D[1]];
        obs.derivative(z, X, &[0.0, 0.0], Some(&e), dz);
        for i in 0..nx {
            dX[i] = (0..nx).map(|j| A[(i, j)] * X[j]).sum::<f64>()
                + (0..2).map(|j| B[(i, j)] * D[j]).sum::<f64>();
        }
    };
    let mut s = vec![0.0; 5 * (nx + nz)];
    let mut e = Vec::new();
    let mut dh = [0.0; 2];
    for k in 0..=steps {
        obs.d_hat(&y[nx..], &y[..nx], &mut dh);
        e.push([dh[0] - D[0], dh[1] - D[1]]);
        rk4_step(&mut f, k as f64 * h, h, &mut y, &mut s);
    }
    assert!(e.iter().all(|x| norm(x) < delta));
    let slope = log_slope(&e, h, 3.0, 7.0);
    assert!(
        (slope + 1.0 + c / delta).abs() < 1e-3,
        "slope {slope}, expected {}",
        -1.0 - c / delta
    );
}

#[test]
fn causal_in_its_linear_region_decays_at_the_predicted_rate() {
    let (A, B, L, LB) = plant();
    // Linear region: ė = −LB e + κ η, η̇ = −e − ℓ η with η = B⁺(X − X̂), κ = cℓ/δ. Per
    // eigenvalue λ of LB the rates solve s² + (λ + ℓ)s + λℓ + κ = 0.
    let (c, delta, ell) = (5.0, 10.0, 20.0);
    let obs = Observer::new(
        A.as_ref(),
        B.as_ref(),
        L.as_ref(),
        Strategy::IdobcCausal { c, delta, ell },
    )
    .unwrap();
    let h = 1e-3;
    let e = simulate(&obs, &A, &B, h, 8.0);
    let kappa = c * ell / delta;
    let slowest = [LB[(0, 0)], LB[(1, 1)]]
        .iter()
        .map(|&lam| {
            let (p, q) = (lam + ell, lam * ell + kappa);
            let disc = p * p - 4.0 * q;
            if disc >= 0.0 {
                (p - disc.sqrt()) / 2.0
            } else {
                p / 2.0
            }
        })
        .fold(f64::INFINITY, f64::min);
    let slope = log_slope(&e, h, 3.0, 7.0);
    assert!(
        (slope + slowest).abs() < 2e-3,
        "slope {slope}, predicted {}",
        -slowest
    );
    assert!(slowest > 1.0, "faster than TDOBC's rate 1");
}

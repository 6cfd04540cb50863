//! Shared helpers of the integration tests: a plain RK4 and random-free matrix builders.
#![allow(dead_code)]

use dobc::Strategy;
use faer::Mat;

/// One classical RK4 step of `ẏ = f(t, y)` in place; `s` is scratch of length `5·y.len()`.
pub fn rk4_step(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]),
    t: f64,
    h: f64,
    y: &mut [f64],
    s: &mut [f64],
) {
    let n = y.len();
    let (k1, rest) = s.split_at_mut(n);
    let (k2, rest) = rest.split_at_mut(n);
    let (k3, rest) = rest.split_at_mut(n);
    let (k4, tmp) = rest.split_at_mut(n);
    let tmp = &mut tmp[..n];
    f(t, y, k1);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * h * k1[i];
    }
    f(t + 0.5 * h, tmp, k2);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * h * k2[i];
    }
    f(t + 0.5 * h, tmp, k3);
    for i in 0..n {
        tmp[i] = y[i] + h * k3[i];
    }
    f(t + h, tmp, k4);
    for i in 0..n {
        y[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Train-like structure of any size, built by hand: L = l_b·[0, I], B = [0; M⁻¹],
/// A = [[0, I], [−κM⁻¹T, −diag(b)]].
pub fn chain_plant(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mass = |i: usize| 9.5e4 + 1e3 * (i % 3) as f64;
    let kappa = 8e4;
    let A = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == i + n { 1.0 } else { 0.0 }
        } else {
            let r = i - n;
            if j < n {
                let deg = if n == 1 {
                    0.0
                } else if r == 0 || r == n - 1 {
                    1.0
                } else {
                    2.0
                };
                let t = if j == r {
                    deg
                } else if j + 1 == r || r + 1 == j {
                    -1.0
                } else {
                    0.0
                };
                -kappa * t / mass(r)
            } else if j - n == r {
                -0.0622 - if r == 0 { 0.01 } else { 0.0 }
            } else {
                0.0
            }
        }
    });
    let B = Mat::from_fn(
        2 * n,
        n,
        |i, j| if i == j + n { 1.0 / mass(j) } else { 0.0 },
    );
    let L = Mat::from_fn(n, 2 * n, |i, j| if j == i + n { 3e4 } else { 0.0 });
    (A, B, L)
}

/// A deterministic pseudo-random sequence in (−1, 1) (no rand dependency).
pub fn noise(k: usize, i: usize) -> f64 {
    let mut x = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (i as u64 + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 31;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Every strategy, with the train-like parameters of the bit-identity tests.
pub fn strategies() -> [Strategy; 4] {
    [
        Strategy::Tdobc,
        Strategy::IdobcOracle {
            c: 2e4,
            delta: 50.0,
        },
        Strategy::IdobcCausal {
            c: 2e4,
            delta: 50.0,
            ell: 20.0,
        },
        Strategy::IdobcRobust {
            c: 2e4,
            delta: 50.0,
            ell: 20.0,
            noise_gain: 3.0,
            noise_tau_s: 0.5,
        },
    ]
}

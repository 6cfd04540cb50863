//! Shared helpers of the integration tests: a plain RK4 and random-free matrix builders.
//! Everything but [`chain_plant`] (faer matrices) is available without the `std` feature.
#![allow(dead_code)]

use dobc::Strategy;
#[cfg(feature = "std")]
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

/// The coupling stiffness of the chain plants [N/m].
pub const KAPPA: f64 = 8e4;
/// The observer gain of the chain plants: `L = L_GAIN·[0, I]`.
pub const L_GAIN: f64 = 3e4;

/// Unit `i`'s mass in the train-like chain [kg].
pub fn train_mass(i: usize) -> f64 {
    9.5e4 + 1e3 * (i % 3) as f64
}

/// Unit `i`'s damping in the train-like chain [1/s] (the front unit carries the drag).
pub fn train_damping(i: usize) -> f64 {
    0.0622 + if i == 0 { 0.01 } else { 0.0 }
}

/// Entry `(i, j)` of `A = [[0, I], [−κM⁻¹T, −diag(b)]]` for a chain of `n` units (`T` the path
/// Laplacian), with the masses `mass(r)` and dampings `damping(r)`.
pub fn chain_A(
    n: usize,
    i: usize,
    j: usize,
    mass: impl Fn(usize) -> f64,
    damping: impl Fn(usize) -> f64,
) -> f64 {
    if i < n {
        return if j == i + n { 1.0 } else { 0.0 };
    }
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
        -KAPPA * t / mass(r)
    } else if j - n == r {
        -damping(r)
    } else {
        0.0
    }
}

/// Entry `(i, j)` of `B = [0; M⁻¹]` for a chain of `n` units.
pub fn chain_B(n: usize, i: usize, j: usize, mass: impl Fn(usize) -> f64) -> f64 {
    if i == j + n { 1.0 / mass(j) } else { 0.0 }
}

/// Entry `(i, j)` of `L = L_GAIN·[0, I]` for a chain of `n` units.
pub fn chain_L(n: usize, i: usize, j: usize) -> f64 {
    if j == i + n { L_GAIN } else { 0.0 }
}

/// Train-like structure of any size, built by hand: L = l_b·[0, I], B = [0; M⁻¹],
/// A = [[0, I], [−κM⁻¹T, −diag(b)]] ([`chain_A`] with [`train_mass`], [`train_damping`]).
#[cfg(feature = "std")]
pub fn chain_plant(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let A = Mat::from_fn(2 * n, 2 * n, |i, j| {
        chain_A(n, i, j, train_mass, train_damping)
    });
    let B = Mat::from_fn(2 * n, n, |i, j| chain_B(n, i, j, train_mass));
    let L = Mat::from_fn(n, 2 * n, |i, j| chain_L(n, i, j));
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

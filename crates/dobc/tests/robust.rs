//! The noise-robust causal IDOBC in the sampled form: its boundary layer follows the measured
//! noise, it equals the causal strategy when `noise_gain = 0` or without noise, and its
//! parameters are checked like the others'.

use crate::common;

use dobc::{DiscreteObserver, Observer, ObserverError, Strategy};

const N: usize = 3;

fn robust(noise_gain: f64) -> Strategy {
    Strategy::IdobcRobust {
        c: 2e4,
        delta: 50.0,
        ell: 20.0,
        noise_gain,
        noise_tau_s: 1.0,
    }
}

/// Standard normal draws from a fixed-seed xorshift and Box–Muller (no rand dependency).
struct Gauss(u64);
impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// Steps the observer at 10 ms on measurements of a resting chain plant with white speed
/// noise σ [m/s]; returns the observer.
fn run(strategy: Strategy, sigma: f64, samples: usize) -> DiscreteObserver {
    let (A, B, L) = common::chain_plant(N);
    let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), strategy).unwrap();
    let mut d = DiscreteObserver::new(obs, &[0.0; 2 * N]);
    let mut g = Gauss(0x2545_F491_4F6C_DD1D);
    for _ in 0..samples {
        let X: Vec<f64> = (0..2 * N)
            .map(|i| if i < N { 0.0 } else { sigma * g.next() })
            .collect();
        d.estimate(&X);
        d.step(0.01, &X, &[0.0; N], None);
    }
    d
}

/// The measured boundary layer is `g·ℓ·σ_r` with `σ_r ≈ M·σ` (the residual `B⁺X − ζ` is the
/// momentum error), within the bias of the difference estimator: the predictor follows part
/// of each sample's noise (through `ℓ·dt = 0.2` and through `d̂ = P + L X`), so successive
/// residuals are correlated and `Δr` is smaller than for independent samples (measured: 0.79
/// of `g·ℓ·M·σ` here). `g` is tuned with this estimator, bias included.
#[test]
fn boundary_layer_follows_the_noise_level() {
    for sigma in [1e-3, 1e-2] {
        let d = run(robust(3.0), sigma, 3000);
        let layer = d.boundary_layer().unwrap();
        for (i, &l) in layer.iter().enumerate() {
            let mass = 9.5e4 + 1e3 * (i % 3) as f64;
            let expected = 3.0 * 20.0 * mass * sigma;
            let ratio = l / expected;
            assert!(
                (0.7..1.0).contains(&ratio),
                "σ = {sigma}, unit {i}: δ_i/(gℓMσ) = {ratio}"
            );
        }
    }
    // No noise: the nominal δ.
    let d = run(robust(3.0), 0.0, 100);
    assert_eq!(d.boundary_layer().unwrap(), vec![50.0; N]);
}

/// With `noise_gain = 0` the robust observer is the causal one, bit for bit, even with noise.
#[test]
fn zero_noise_gain_is_the_causal_strategy() {
    let causal = Strategy::IdobcCausal {
        c: 2e4,
        delta: 50.0,
        ell: 20.0,
    };
    let a = run(robust(0.0), 1e-2, 500);
    let b = run(causal, 1e-2, 500);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.state()), bits(b.state()));
    assert_eq!(bits(a.d_hat()), bits(b.d_hat()));
    // And it is not the causal one with a noise gain: the noise widens the layer.
    let c = run(robust(3.0), 1e-2, 500);
    assert_ne!(bits(c.state()), bits(b.state()));
}

/// The failure the robust strategy exists for: at 1 cm/s of speed noise the causal
/// switching term saturates on noise and random-walks d̂; the robust one stays near 0.
#[test]
fn noise_alone_moves_the_robust_estimate_much_less() {
    let rms =
        |d: &DiscreteObserver| (d.d_hat().iter().map(|x| x * x).sum::<f64>() / N as f64).sqrt();
    let causal = Strategy::IdobcCausal {
        c: 2e4,
        delta: 50.0,
        ell: 20.0,
    };
    // Mean over the last 10 s of a 30 s run of |d̂| (d = 0: all of it is noise).
    let mean_abs = |s: Strategy| {
        let (A, B, L) = common::chain_plant(N);
        let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
        let mut d = DiscreteObserver::new(obs, &[0.0; 2 * N]);
        let mut g = Gauss(7);
        let mut acc = 0.0;
        for k in 0..3000 {
            let X: Vec<f64> = (0..2 * N)
                .map(|i| if i < N { 0.0 } else { 1e-2 * g.next() })
                .collect();
            d.estimate(&X);
            // d̂ without the direct L·X term: what moves slowly (the random walk of P).
            let p: f64 = d.state()[..N].iter().map(|x| x.abs()).sum::<f64>() / N as f64;
            if k >= 2000 {
                acc += p / 1000.0;
            }
            d.step(0.01, &X, &[0.0; N], None);
        }
        let _ = rms(&d);
        acc
    };
    let (c, r) = (mean_abs(causal), mean_abs(robust(3.0)));
    assert!(r < 0.25 * c, "mean |P|: robust {r:.1} N, causal {c:.1} N");
}

#[test]
fn parameters_are_checked() {
    let (A, B, L) = common::chain_plant(N);
    let make = |s| Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).map(|_| ());
    let with = |noise_gain, noise_tau_s| Strategy::IdobcRobust {
        c: 2e4,
        delta: 50.0,
        ell: 20.0,
        noise_gain,
        noise_tau_s,
    };
    assert!(make(with(3.0, 1.0)).is_ok());
    assert!(matches!(
        make(with(-1.0, 1.0)),
        Err(ObserverError::InvalidParameter {
            name: "noise_gain",
            ..
        })
    ));
    assert!(matches!(
        make(with(3.0, 0.0)),
        Err(ObserverError::InvalidParameter {
            name: "noise_tau_s",
            ..
        })
    ));
    assert!(matches!(
        make(with(f64::NAN, 1.0)),
        Err(ObserverError::InvalidParameter {
            name: "noise_gain",
            ..
        })
    ));
    let mut s = with(3.0, 1.0);
    if let Strategy::IdobcRobust { ref mut ell, .. } = s {
        *ell = 0.0;
    }
    assert!(matches!(
        make(s),
        Err(ObserverError::InvalidParameter { name: "ell", .. })
    ));
    assert_eq!(with(3.0, 1.0).name(), "idobc_robust");
}

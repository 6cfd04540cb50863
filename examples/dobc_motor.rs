//! Embedding only the `dobc` crate in a custom controller on a plant that is not a train.
//!
//! A DC servo (angle θ, speed ω) must hold θ = 1 rad against an unknown load torque: a 0.5 N·m
//! step at t = 1 s, then a 0.2 N·m oscillation from t = 3 s. The controller runs at 1 kHz: it
//! samples X = [θ − θ_r, ω], asks the observer for d̂, applies u = K X − d̂, and tells the
//! observer what it applied. Three variants are compared: no observer, TDOBC and the realizable
//! IDOBC (its causal form; the paper's oracle form needs the true error and is not usable here).
//!
//! Both forms of the crate are shown: the `std` construction (checked: rank of B, −L·B
//! Hurwitz) with [`DiscreteObserver`], and the `no_std` fixed-size core
//! ([`FixedDiscreteObserver`], what a controller without an operating system links) built from
//! the arrays the checked construction exports. The two give the same bits.
//!
//! Run with `cargo run --release -p urt-examples --example dobc_motor`.

use dobc::{DiscreteObserver, FixedDiscreteObserver, FixedObserver, Observer, Strategy};
use faer::mat;

/// Motor inertia [kg·m²] and viscous friction [N·m·s/rad].
const J: f64 = 0.01;
const FRICTION: f64 = 0.1;
/// Controller sample time [s] and run length [s].
const DT: f64 = 1e-3;
const T_END: f64 = 6.0;

/// The unknown load torque [N·m].
fn load(t: f64) -> f64 {
    let step = if t >= 1.0 { 0.5 } else { 0.0 };
    let wave = if t >= 3.0 {
        0.2 * (2.0 * std::f64::consts::PI * 1.5 * (t - 3.0)).sin()
    } else {
        0.0
    };
    step + wave
}

/// ẋ of the servo error state for applied torque `u` at time `t`: J ω̇ = −b ω + u + d.
fn plant(t: f64, X: [f64; 2], u: f64) -> [f64; 2] {
    [X[1], (-FRICTION * X[1] + u + load(t)) / J]
}

/// The observer in either form (or none). The core variant holds its matrices inline (that is
/// the point of it: no allocation), hence the size difference.
#[allow(clippy::large_enum_variant)]
enum Estimator {
    None,
    /// `std`: sizes at run time, checked construction.
    Std(DiscreteObserver),
    /// `no_std` core: sizes at compile time (1 channel, 2 states), arrays only.
    Core(FixedDiscreteObserver<1, 2>),
}

impl Estimator {
    fn reset(&mut self, X: &[f64; 2]) {
        match self {
            Self::None => {}
            Self::Std(o) => o.reset(X),
            Self::Core(o) => o.reset(X),
        }
    }
    fn estimate(&mut self, X: &[f64; 2]) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Std(o) => o.estimate(X)[0],
            Self::Core(o) => o.estimate(X)[0],
        }
    }
    fn step(&mut self, X: &[f64; 2], u: f64) {
        match self {
            Self::None => {}
            Self::Std(o) => {
                o.step(DT, X, &[u], None);
            }
            Self::Core(o) => {
                o.step(DT, X, &[u], None);
            }
        }
    }
}

/// Runs the loop; returns (largest |θ error| after the load step, RMS θ error over the last 3 s).
fn run(mut observer: Estimator) -> (f64, f64) {
    // State feedback placing both closed-loop poles at −20 rad/s.
    let K = [-400.0 * J, -(40.0 * J - FRICTION)];
    let mut X = [-1.0, 0.0]; // start at θ = 0, target θ_r = 1 rad
    observer.reset(&X);
    let (mut worst, mut sum_sq, mut count) = (0.0_f64, 0.0, 0usize);
    let steps = (T_END / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        let d_hat = observer.estimate(&X);
        let u = K[0] * X[0] + K[1] * X[1] - d_hat;
        observer.step(&X, u);
        // The plant between samples: RK4 with the torque held (zero-order hold).
        let h = DT;
        let k1 = plant(t, X, u);
        let k2 = plant(
            t + h / 2.0,
            [X[0] + h / 2.0 * k1[0], X[1] + h / 2.0 * k1[1]],
            u,
        );
        let k3 = plant(
            t + h / 2.0,
            [X[0] + h / 2.0 * k2[0], X[1] + h / 2.0 * k2[1]],
            u,
        );
        let k4 = plant(t + h, [X[0] + h * k3[0], X[1] + h * k3[1]], u);
        for i in 0..2 {
            X[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let t_next = t + DT;
        if t_next > 1.0 {
            worst = worst.max(X[0].abs());
        }
        if t_next > T_END - 3.0 {
            sum_sq += X[0] * X[0];
            count += 1;
        }
    }
    (worst, (sum_sq / count as f64).sqrt())
}

fn main() -> Result<(), dobc::ObserverError> {
    let A = mat![[0.0, 1.0], [0.0, -FRICTION / J]];
    let B = mat![[0.0], [1.0 / J]];
    // L = [0, 50·J] gives L·B = 50 s⁻¹: the traditional observer's bandwidth.
    let L = mat![[0.0, 50.0 * J]];
    let X0 = [-1.0, 0.0];
    let tdobc = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc)?;
    let idobc = Observer::new(
        A.as_ref(),
        B.as_ref(),
        L.as_ref(),
        Strategy::IdobcCausal {
            c: 2.0,
            delta: 0.02,
            ell: 200.0,
        },
    )?;

    // The no_std core from the checked construction's arrays (a firmware would store these).
    let core = FixedObserver::new(idobc.strategy(), &idobc.fixed_matrices::<1, 2>().unwrap())?;

    println!("DC servo holding θ = 1 rad against an unknown load torque (1 kHz controller)");
    println!(
        "{:<24} {:>22} {:>24}",
        "observer", "max |θ error| [rad]", "RMS θ error, t>3 s [rad]"
    );
    let mut results = Vec::new();
    for (name, obs) in [
        ("none", Estimator::None),
        ("TDOBC", Estimator::Std(DiscreteObserver::new(tdobc, &X0))),
        (
            "IDOBC causal (std)",
            Estimator::Std(DiscreteObserver::new(idobc, &X0)),
        ),
        (
            "IDOBC causal (no_std)",
            Estimator::Core(FixedDiscreteObserver::new(core, &X0)),
        ),
    ] {
        let (worst, rms) = run(obs);
        println!("{name:<24} {worst:>22.3e} {rms:>24.3e}");
        results.push((worst, rms));
    }
    let (std_run, core_run) = (results[2], results[3]);
    assert!(
        std_run.0.to_bits() == core_run.0.to_bits() && std_run.1.to_bits() == core_run.1.to_bits(),
        "the no_std core must give the std observer's bits"
    );
    println!("the no_std core and the std observer agree bit for bit");
    Ok(())
}

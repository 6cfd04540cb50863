//! The drive model against direct computations: an exact fine-grid solution of the lag with
//! the dead time on that grid (as a simulator's drive does it), the plain on-grid formula bit
//! for bit, and the slice form against the fixed-size form bit for bit.

use dobc::{DriveCoefficients, FixedDriveModel, ObserverError};

/// A deterministic command sequence with steps of both signs (no RNG crate needed).
fn command(k: usize, unit: usize) -> f64 {
    let x = ((k * 7919 + unit * 104_729) % 1009) as f64 / 1009.0;
    6e4 * (x - 0.4) + if k % 37 < 11 { 2e4 } else { -1e4 }
}

/// Fine-grid truth: the command of sample k held over [t_k, t_{k+1}), delayed by `delay_steps`
/// grid steps of `dt`, then the lag solved exactly over each grid step, F(t+dt) =
/// c + (F(t) − c)·e^{−dt/τ}; the mean over a period integrates each step exactly,
/// ∫ = c·dt + (F(t) − c)·τ·(1 − e^{−dt/τ}). Starts in steady state at the first command.
/// Returns F at every sample and the mean over every period.
#[cfg(feature = "std")]
fn fine_grid(
    tau: f64,
    delay_steps: usize,
    dt: f64,
    per_period: usize,
    samples: usize,
    unit: usize,
) -> (Vec<f64>, Vec<f64>) {
    let e = (-dt / tau).exp();
    let one_minus_e = -(-dt / tau).exp_m1();
    let held = |j: usize| command(j / per_period, unit);
    let mut f = command(0, unit);
    let (mut at_samples, mut means) = (vec![f], Vec::new());
    for k in 0..samples {
        let mut integral = 0.0;
        for s in 0..per_period {
            let j = k * per_period + s;
            let c = if j >= delay_steps {
                held(j - delay_steps)
            } else {
                command(0, unit)
            };
            integral += c * dt + (f - c) * tau * one_minus_e;
            f = c + (f - c) * e;
        }
        at_samples.push(f);
        means.push(integral / (per_period as f64 * dt));
    }
    (at_samples, means)
}

/// Steps a fixed-size model of one unit through the command sequence (steady start at the
/// first command, as the fine grid), returning F̂ at every sample and every period's mean.
fn model_run<const H: usize>(c: DriveCoefficients, samples: usize) -> (Vec<f64>, Vec<f64>) {
    let mut m = FixedDriveModel::<1, H>::new([c]).unwrap();
    m.start(&[command(0, 0)]);
    let (mut f, mut means) = (vec![m.force()[0]], Vec::new());
    for k in 0..samples {
        means.push(m.step(&[command(k, 0)])[0]);
        f.push(m.force()[0]);
    }
    (f, means)
}

/// |a − b| ≤ rel·1e5 N, the scale of the commands.
#[cfg(feature = "std")]
fn assert_close(a: &[f64], b: &[f64], rel: f64, what: &str) {
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= rel * 1e5,
            "{what}, sample {k}: {x} vs {y} (diff {:e})",
            x - y
        );
    }
}

#[cfg(feature = "std")]
#[test]
fn matches_the_exact_fine_grid_lag_on_and_off_the_sample_grid() {
    // T_s = 20 ms on a 1 ms grid; dead times 0 (Q = 0), 0.1 s (on the grid, Q = 5),
    // 0.013 s (0.65 of a sample) and 0.1 s + 1 sample of controller delay + 7 ms.
    let (dt, per) = (1e-3, 20);
    let period = dt * per as f64;
    // (τ, whole dead time in grid steps, L̂, controller delay d in samples)
    let cases = [
        (0.3, 0, 0.0, 0),
        (0.3, 100, 0.1, 0),
        (0.3, 13, 0.013, 0),
        (0.05, 127, 0.107, 1),
        (0.6, 120, 0.1, 1),
    ];
    for (tau, steps, l, d) in cases {
        let c = DriveCoefficients::new(tau, l, period, d).unwrap();
        let (f_ref, mean_ref) = fine_grid(tau, steps, dt, per, 400, 0);
        let (f, mean) = model_run::<16>(c, 400);
        let what = format!("τ = {tau}, dead time {steps} ms");
        // Products of 20 step factors against one e^{−T/τ}: rounding of the force scale.
        assert_close(&f, &f_ref, 1e-13, &format!("{what}: F̂"));
        assert_close(&mean, &mean_ref, 1e-13, &format!("{what}: mean"));
        assert_eq!(c.b_old == 0.0, steps % per == 0, "{what}");
    }
}

#[test]
fn on_the_grid_it_is_the_plain_zoh_formula_bit_for_bit() {
    let (tau, period, q) = (0.3f64, 0.02, 6usize);
    let a = (-period / tau).exp();
    let c = DriveCoefficients::from_decay(a, tau, period, q).unwrap();
    let m_f = tau / period * (1.0 - a);
    let (f, mean) = model_run::<8>(c, 300);
    // Direct: F̂[k+1] = u[k−Q] + a·(F̂[k] − u[k−Q]), mean = u[k−Q] + m_f·(F̂[k] − u[k−Q]).
    let mut fr = command(0, 0);
    for k in 0..300usize {
        let u = command(k.saturating_sub(q), 0);
        assert_eq!(
            mean[k].to_bits(),
            (u + m_f * (fr - u)).to_bits(),
            "mean {k}"
        );
        fr = u + a * (fr - u);
        assert_eq!(f[k + 1].to_bits(), fr.to_bits(), "F̂ {k}");
    }
}

#[test]
fn steady_state_stays_exactly_steady() {
    let c = DriveCoefficients::from_decay(0.9, 0.3, 0.0316, 2).unwrap();
    let mut m = FixedDriveModel::<3, 4>::new([c; 3]).unwrap();
    let u = [12345.678, -9876.54321, 0.1];
    m.start(&u);
    for _ in 0..50 {
        assert_eq!(m.step(&u), u);
        assert_eq!(m.force(), &u);
    }
}

#[test]
fn command_history_is_newest_first() {
    let c = DriveCoefficients::from_decay(0.5, 1.0, 0.5, 1).unwrap();
    let mut m = FixedDriveModel::<1, 3>::new([c]).unwrap();
    m.start(&[0.0]);
    for k in 1..=5 {
        m.step(&[k as f64]);
    }
    assert_eq!(
        [m.command(0)[0], m.command(1)[0], m.command(2)[0]],
        [5.0, 4.0, 3.0]
    );
}

#[test]
fn bad_coefficients_and_short_history_are_named_errors() {
    let name = |e: ObserverError| match e {
        ObserverError::InvalidParameter { name, .. } => name,
        other => panic!("{other}"),
    };
    assert_eq!(
        name(DriveCoefficients::from_decay(1.0, 0.3, 0.02, 0).unwrap_err()),
        "a"
    );
    assert_eq!(
        name(DriveCoefficients::from_decay(0.9, 0.0, 0.02, 0).unwrap_err()),
        "tau_s"
    );
    assert_eq!(
        name(DriveCoefficients::from_decay(0.9, 0.3, f64::NAN, 0).unwrap_err()),
        "period_s"
    );
    let c = DriveCoefficients::from_decay(0.9, 0.3, 0.02, 6).unwrap();
    assert_eq!(
        name(FixedDriveModel::<1, 7>::new([c]).unwrap_err()),
        "delay_samples"
    );
    assert!(FixedDriveModel::<1, 8>::new([c]).is_ok());
    let mut bad = c;
    bad.m_old = f64::INFINITY;
    assert_eq!(
        name(FixedDriveModel::<1, 8>::new([bad]).unwrap_err()),
        "m_old"
    );
}

#[cfg(feature = "std")]
mod std_forms {
    use super::*;
    use dobc::DriveModel;

    #[test]
    fn constructor_checks_name_the_field() {
        let name = |e: ObserverError| match e {
            ObserverError::InvalidParameter { name, .. } => name,
            other => panic!("{other}"),
        };
        assert_eq!(
            name(DriveCoefficients::new(-0.3, 0.1, 0.02, 1).unwrap_err()),
            "tau_s"
        );
        assert_eq!(
            name(DriveCoefficients::new(0.3, -1e-3, 0.02, 1).unwrap_err()),
            "dead_time_s"
        );
        assert_eq!(
            name(DriveCoefficients::new(0.3, 0.1, 0.0, 1).unwrap_err()),
            "period_s"
        );
        assert!(matches!(
            DriveModel::new(&[]),
            Err(ObserverError::SliceLength { .. })
        ));
    }

    #[test]
    fn on_grid_dead_time_snaps_and_agrees_with_from_decay() {
        for (l, q) in [(0.1, 5), (0.06, 3), (0.3, 15), (0.0, 0)] {
            let c = DriveCoefficients::new(0.3, l, 0.02, 1).unwrap();
            assert_eq!(
                (c.delay_samples, c.b_old, c.m_old),
                (q + 1, 0.0, 0.0),
                "L̂ = {l}"
            );
            let d = DriveCoefficients::from_decay(c.a, 0.3, 0.02, q + 1).unwrap();
            assert_eq!(c.a, d.a);
            assert!((c.m_f - d.m_f).abs() < 1e-14, "{} vs {}", c.m_f, d.m_f);
        }
    }

    #[test]
    fn slice_form_is_the_fixed_form_bit_for_bit() {
        // Three units with different lags and dead times, one off the grid.
        let c = [
            DriveCoefficients::new(0.3, 0.1, 0.02, 1).unwrap(),
            DriveCoefficients::new(0.6, 0.013, 0.02, 1).unwrap(),
            DriveCoefficients::new(0.1, 0.0, 0.02, 0).unwrap(),
        ];
        let mut s = DriveModel::new(&c).unwrap();
        assert_eq!(s.history_len(), 8);
        let mut f = FixedDriveModel::<3, 8>::new(c).unwrap();
        let u0 = [command(0, 0), command(0, 1), command(0, 2)];
        s.start(&u0);
        f.start(&u0);
        for k in 0..500 {
            let u = [command(k, 0), command(k, 1), command(k, 2)];
            let ms = s.step(&u).to_vec();
            let mf = f.step(&u);
            for i in 0..3 {
                assert_eq!(ms[i].to_bits(), mf[i].to_bits(), "mean, k = {k}, unit {i}");
                assert_eq!(s.force()[i].to_bits(), f.force()[i].to_bits(), "F̂, k = {k}");
                assert_eq!(s.mean()[i].to_bits(), mf[i].to_bits());
            }
            for back in 0..8 {
                assert_eq!(s.command(back), &f.command(back)[..]);
            }
        }
    }
}

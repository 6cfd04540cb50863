//! The linear error model A (docs/model.md#error-model) is the Jacobian of the nonlinear plant (docs/model.md#plant) at the
//! equilibrium of docs/model.md#feedforward, checked by central finite differences.

use crate::common;
use train_model::{PerUnit, TrackParams, TrackSegment, TrainModel, TrainParams};

fn train(n: usize, per_unit: bool) -> TrainParams {
    // Unequal masses and (optionally) per-unit Davis coefficients so that a row/column mix-up shows.
    let masses: Vec<f64> = (0..n)
        .map(|i| 95_800.0 - 700.0 * i as f64 + 150.0 * (i % 2) as f64)
        .collect();
    let (a, b) = if per_unit {
        (
            PerUnit::Each((0..n).map(|i| 2.031 + 0.01 * i as f64).collect()),
            PerUnit::Each((0..n).map(|i| 0.0622 + 0.003 * i as f64).collect()),
        )
    } else {
        (PerUnit::Scalar(2.031), PerUnit::Scalar(0.0622))
    };
    TrainParams {
        masses_kg: masses,
        davis_a: a,
        davis_b: b,
        davis_c: 0.00187,
        coupler_stiffness: 80_000.0,
        spacing_m: 46.6,
        g: 9.8,
    }
}

/// Error dynamics f(X) = dX/dt at x_r, v_r = v*, a_r = 0 with command u_e/ρ (so w = 0) and
/// O = −f_a (so d = 0): then X = 0 is an equilibrium and the Jacobian at 0 must be A.
fn error_rhs(
    model: &TrainModel,
    x_r: f64,
    v_star: f64,
    u: &[f64],
    o: &[f64],
    X: &[f64],
    out: &mut [f64],
) {
    let n = model.n();
    let mut state = vec![0.0; 2 * n];
    model.state_from_error(x_r, v_star, X, &mut state);
    let mut ds = vec![0.0; 2 * n];
    model.derivative(0.0, &state, u, o, &mut ds);
    // dx̃/dt = v_i − v_r, dṽ/dt = v̇_i − a_r (a_r = 0).
    for i in 0..n {
        out[i] = ds[i] - v_star;
        out[n + i] = ds[n + i];
    }
}

fn check(n: usize, v_star: f64, per_unit: bool, track: &TrackParams, x_r: f64) {
    let rho: Vec<f64> = (0..n).map(|i| 1.0 - 0.05 * i as f64).collect();
    let model = TrainModel::new(&train(n, per_unit), track, &rho).unwrap();
    let mut u_e = vec![0.0; n];
    model.feedforward(v_star, 0.0, true, &mut u_e);
    let u: Vec<f64> = u_e.iter().zip(&rho).map(|(u, r)| u / r).collect();
    let spacing = model.spacing();
    let o: Vec<f64> = (0..n)
        .map(|i| -model.additional_resistance(i, x_r - i as f64 * spacing))
        .collect();
    let a = model.error_model(v_star).A;

    // Equilibrium: f(0) = 0 (docs/model.md#feedforward). Forces are O(1e5 N) so rounding leaves ~1e-15 m/s².
    let zero = vec![0.0; 2 * n];
    let mut f0 = vec![0.0; 2 * n];
    error_rhs(&model, x_r, v_star, &u, &o, &zero, &mut f0);
    for (k, f) in f0.iter().enumerate() {
        assert!(
            f.abs() < 1e-12,
            "n={n}: f(0)[{k}] = {f}, expected equilibrium"
        );
    }

    // Step per state: the plant is affine in x and in v except for the drag M·c·v₁², so central
    // differences have no truncation error and the only error is rounding, ≈ ε·|x|/h. The step is
    // scaled by each state's own magnitude (h_x relative to the absolute positions x_r and S,
    // h_v to v*), small enough (1e-4 relative) that a nonlinearity in x or v other than the
    // quadratic drag would show well above the 1e-6 tolerance.
    let h_x = 1e-4 * (x_r.abs() + spacing);
    let h_v = 1e-4 * v_star.abs().max(1.0);
    let mut fp = vec![0.0; 2 * n];
    let mut fm = vec![0.0; 2 * n];
    let mut X = vec![0.0; 2 * n];
    let norm = (0..2 * n)
        .flat_map(|i| (0..2 * n).map(move |j| (i, j)))
        .map(|(i, j)| a[(i, j)].abs())
        .fold(0.0, f64::max);
    for j in 0..2 * n {
        let h = if j < n { h_x } else { h_v };
        X.fill(0.0);
        X[j] = h;
        error_rhs(&model, x_r, v_star, &u, &o, &X, &mut fp);
        X[j] = -h;
        error_rhs(&model, x_r, v_star, &u, &o, &X, &mut fm);
        for i in 0..2 * n {
            let jac = (fp[i] - fm[i]) / (2.0 * h);
            // Per entry, relative to the entry with a floor of 1e-3·max|A| (so structural zeros
            // must come out below 1e-9·max|A|): |J_ij − A_ij| ≤ 1e-6·max(|A_ij|, 1e-3·max|A|).
            let tol = 1e-6 * a[(i, j)].abs().max(1e-3 * norm);
            assert!(
                (jac - a[(i, j)]).abs() <= tol,
                "n={n}, v*={v_star}: J[{i}][{j}] = {jac}, A = {}, tol {tol}",
                a[(i, j)]
            );
        }
    }
}

#[test]
fn jacobian_equals_a_paper_speed() {
    let v_c = 17.718088974125116; // paper trapezoid cruise speed
    for n in [1, 2, 3, 7] {
        check(n, v_c, false, &common::paper_track(), 0.0);
        check(n, v_c, true, &common::paper_track(), 1234.5);
    }
}

#[test]
fn jacobian_equals_a_second_design_speed() {
    for n in [1, 2, 3, 7] {
        check(n, 8.0, false, &common::paper_track(), 500.0);
        check(n, 22.2, true, &common::paper_track(), 2000.0);
    }
}

#[test]
fn jacobian_equals_a_inside_track_segments() {
    // Position-dependent resistance is piecewise constant: inside a segment it adds nothing to A.
    let mut track = common::paper_track();
    track.segments = vec![
        TrackSegment {
            start_m: -1000.0,
            end_m: 700.0,
            curve_length_m: None,
            curve_angle_rad: Some(0.0),
            slope_rad: Some(-0.01),
            tunnel_length_m: Some(0.0),
        },
        TrackSegment {
            start_m: 700.0,
            end_m: 5000.0,
            curve_length_m: Some(400.0),
            curve_angle_rad: Some(1.0),
            slope_rad: None,
            tunnel_length_m: None,
        },
    ];
    for n in [1, 2, 3, 7] {
        check(n, 12.0, true, &track, 1100.0);
    }
}

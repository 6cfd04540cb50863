//! The nonlinear plant (docs/model.md#plant) and the resistance formulas against hand computations.

use crate::common;
use common::*;
use train_model::resistance::{
    additional_resistance, aerodynamic_drag, curve_resistance, davis, ramp_resistance,
    tunnel_resistance,
};
use train_model::{TrackSegment, TrainModel};

#[test]
fn paper_additional_resistance_by_hand() {
    let (m, g) = (95_800.0, 9.8);
    // d_c = 10.5·α·m·g/(10³·l_r) = 10.5·2.0943951·95800·9.8/10⁶ = 20.64607...
    let d_c = curve_resistance(m, g, 2.0943951, 1000.0);
    assert!((d_c - 10.5 * 2.0943951 * 938_840.0 / 1e6).abs() < 1e-9);
    assert!((d_c - 20.646).abs() < 1e-3);
    // d_r = m·g·sin θ = 938840·sin(0.0087266) = 8193.0...
    let d_r = ramp_resistance(m, g, 0.0087266);
    assert!((d_r - 938_840.0 * 0.0087266_f64.sin()).abs() < 1e-9);
    assert!((d_r - 8193.0).abs() < 0.5);
    // d_t = 1.3e-4·l_s·m·g/10³ = 1.3e-4·5000·938840/1000 = 610.246
    let d_t = tunnel_resistance(m, g, 5000.0);
    assert!((d_t - 610.246).abs() < 1e-9);
    let f_a = additional_resistance(m, g, 2.0943951, 1000.0, 0.0087266, 5000.0);
    assert_eq!(f_a, d_c + d_r + d_t);
    let model = TrainModel::new(&paper_train(), &paper_track(), &PAPER_RHO).unwrap();
    assert!((model.additional_resistance(0, 123.0) - f_a).abs() < 1e-9);
    // Paper section 4: the 5 kN disturbance "is about 60% of the additional resistance".
    assert!((5000.0 / f_a - 0.57).abs() < 0.01);
}

#[test]
fn davis_literal_units() {
    // Drag on the front unit only, with the whole-train mass.
    let (m1, m_tot) = (95_800.0, 287_200.0);
    assert_eq!(
        aerodynamic_drag(m_tot, 0.00187, 20.0),
        287_200.0 * 0.00187 * 400.0
    );
    assert_eq!(
        davis(1, m1, m_tot, 2.031, 0.0622, 0.00187, 20.0),
        m1 * (2.031 + 0.0622 * 20.0)
    );
    assert_eq!(
        davis(0, m1, m_tot, 2.031, 0.0622, 0.00187, 20.0),
        m1 * (2.031 + 0.0622 * 20.0) + 287_200.0 * 0.00187 * 400.0
    );
}

#[test]
fn derivative_by_hand() {
    let model = TrainModel::new(&paper_train(), &paper_track(), &PAPER_RHO).unwrap();
    let f_a = |i: usize| model.additional_resistance(i, 0.0);
    // Coupler 1 compressed by 0.1 m, coupler 2 stretched by 0.05 m; speeds 10, 11, 12.
    let state = [0.0, -46.5, -93.15, 10.0, 11.0, 12.0];
    let u = [300_000.0, 250_000.0, 200_000.0];
    let o = [1000.0, 0.0, -500.0];
    let mut ds = [0.0; 6];
    model.derivative(3.0, &state, &u, &o, &mut ds);
    assert_eq!(&ds[..3], &[10.0, 11.0, 12.0]);
    // F_1 = κ(x1 − x2 − S) = 80000·(46.5 − 46.6) = −8000 N; F_2 = 80000·(−46.5 + 93.15 − 46.6) = 80000·0.05 = 4000 N
    // (floating point: x2 − x3 − S = 0.05 up to rounding).
    let f1: f64 = 80_000.0 * (0.0 - -46.5 - 46.6);
    let f2: f64 = 80_000.0 * (-46.5 - -93.15 - 46.6);
    assert!((f1 + 8000.0).abs() < 1e-6 && (f2 - 4000.0).abs() < 1e-6);
    let want = [
        (1.0 * 300_000.0
            - f1
            - 95_800.0 * (2.031 + 0.0622 * 10.0)
            - 287_200.0 * 0.00187 * 100.0
            - f_a(0)
            - 1000.0)
            / 95_800.0,
        (0.8 * 250_000.0 - f2 + f1 - 95_600.0 * (2.031 + 0.0622 * 11.0) - f_a(1)) / 95_600.0,
        (0.6 * 200_000.0 + f2 - 95_800.0 * (2.031 + 0.0622 * 12.0) - f_a(2) + 500.0) / 95_800.0,
    ];
    for i in 0..3 {
        assert!(
            (ds[3 + i] - want[i]).abs() < 1e-12,
            "v̇[{i}] = {}, hand {}",
            ds[3 + i],
            want[i]
        );
    }
}

#[test]
fn feedforward_with_acceleration_tracks_the_reference() {
    // With u = u_e(v_r, a_r)/ρ, relaxed couplers, v = v_r and O = −f_a, every unit accelerates at
    // exactly a_r (docs/model.md#feedforward, our acceleration term); without the term it coasts at 0.
    let model = TrainModel::new(&paper_train(), &paper_track(), &PAPER_RHO).unwrap();
    let (x_r, v_r, a_r) = (100.0, 12.0, 0.7);
    let mut state = [0.0; 6];
    model.state_from_error(x_r, v_r, &[0.0; 6], &mut state);
    let mut err = [1.0; 6];
    model.error_from_state(x_r, v_r, &state, &mut err);
    assert_eq!(err, [0.0; 6]);
    let o: Vec<f64> = (0..3)
        .map(|i| -model.additional_resistance(i, state[i]))
        .collect();
    for (include, want) in [(true, a_r), (false, 0.0)] {
        let mut u_e = [0.0; 3];
        model.feedforward(v_r, a_r, include, &mut u_e);
        let u: Vec<f64> = (0..3).map(|i| u_e[i] / PAPER_RHO[i]).collect();
        let mut ds = [0.0; 6];
        model.derivative(0.0, &state, &u, &o, &mut ds);
        for i in 0..3 {
            assert!(
                (ds[3 + i] - want).abs() < 1e-12,
                "include={include}: v̇[{i}] = {}",
                ds[3 + i]
            );
        }
    }
}

#[test]
fn segments_change_resistance_by_position() {
    let mut track = paper_track();
    track.segments = vec![
        TrackSegment {
            start_m: 0.0,
            end_m: 1000.0,
            curve_length_m: None,
            curve_angle_rad: Some(0.0),
            slope_rad: Some(0.0),
            tunnel_length_m: Some(0.0),
        },
        TrackSegment {
            start_m: 1500.0,
            end_m: 2000.0,
            curve_length_m: None,
            curve_angle_rad: None,
            slope_rad: Some(-0.01),
            tunnel_length_m: None,
        },
    ];
    let model = TrainModel::new(&paper_train(), &track, &PAPER_RHO).unwrap();
    let m = 95_800.0;
    let base = additional_resistance(m, 9.8, 2.0943951, 1000.0, 0.0087266, 5000.0);
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    // f_a = m·(per-kg value) in the model, so equal to the formula up to rounding.
    assert!(same(model.additional_resistance(0, -0.1), base)); // before any segment
    assert_eq!(model.additional_resistance(0, 0.0), 0.0); // flat, straight, open air; start inclusive
    assert_eq!(model.additional_resistance(0, 999.9), 0.0);
    assert!(same(model.additional_resistance(0, 1000.0), base)); // end exclusive
    let down = additional_resistance(m, 9.8, 2.0943951, 1000.0, -0.01, 5000.0);
    assert!(same(model.additional_resistance(0, 1750.0), down));
    assert!(down < 0.0, "downhill pushes: {down}");
    assert!(same(model.additional_resistance(0, 2500.0), base));

    // The dynamics use each unit's own position: unit 1 on the flat, units 2, 3 before it.
    let state = [10.0, 10.0 - 46.6, 10.0 - 93.2, 0.0, 0.0, 0.0];
    let (u, o) = ([0.0; 3], [0.0; 3]);
    let mut ds = [0.0; 6];
    model.derivative(0.0, &state, &u, &o, &mut ds);
    let coupler = |d: f64| 80_000.0 * (d - 46.6);
    let f1 = coupler(state[0] - state[1]);
    let f2 = coupler(state[1] - state[2]);
    assert!((ds[3] - (-f1 - 95_800.0 * 2.031) / 95_800.0).abs() < 1e-12);
    assert!(
        (ds[4]
            - (f1 - f2 - 95_600.0 * 2.031 - model.additional_resistance(1, state[1])) / 95_600.0)
            .abs()
            < 1e-12
    );
    assert!(same(
        model.additional_resistance(1, state[1]),
        base * 95_600.0 / 95_800.0
    ));
}

//! Target profiles (docs/model.md#profiles): end conditions, closed-form cruise speed, continuity, limits.

use proptest::prelude::*;
use train_model::{JerkLimited, ModelError, Profile, ProfileParams, Reference, Trapezoid};

/// Largest distance a jerk-limited profile can cover in T (pulse of T/2 each way, no cruise),
/// derived independently of the crate: v_max = a(T/2 − a/j) if T/2 ≥ 2a/j else jT²/16, D = v_max·T/2.
fn jerk_max_distance(t: f64, a: f64, j: f64) -> f64 {
    let v_max = if t / 2.0 >= 2.0 * a / j {
        a * (t / 2.0 - a / j)
    } else {
        j * t * t / 16.0
    };
    v_max * t / 2.0
}

/// Walks a fine grid and checks the profile against its limits and itself: x(T) = D, v(T) = 0,
/// 0 ≤ v ≤ v_c, |a| ≤ a_max, x nondecreasing, x' = v and v' = a (trapezoid rule), and, for
/// jerk-limited profiles, |Δa| ≤ j·Δt (continuous acceleration).
fn check_profile(p: &Profile, a_max: f64, jerk: Option<f64>) {
    let (d, t_end, v_c) = (p.distance(), p.duration(), p.cruise_speed());
    assert_eq!(
        p.sample(t_end),
        Reference {
            x: d,
            v: 0.0,
            a: 0.0
        }
    );
    assert_eq!(
        p.sample(t_end + 5.0),
        Reference {
            x: d,
            v: 0.0,
            a: 0.0
        }
    );
    assert_eq!(
        p.sample(-1.0),
        Reference {
            x: 0.0,
            v: 0.0,
            a: 0.0
        }
    );
    // Right-continuous at 0: at rest in position and speed, a_r(0) already that of the first
    // phase (the value just after 0).
    let r0 = p.sample(0.0);
    assert_eq!((r0.x, r0.v), (0.0, 0.0));
    let r_eps = p.sample(1e-9);
    assert!(
        (r0.a - r_eps.a).abs() <= jerk.unwrap_or(0.0) * 1e-9 + 1e-15,
        "a_r(0) = {} but a_r(0+) = {}",
        r0.a,
        r_eps.a
    );
    // Left limit at T: the curve really arrives, not just the t ≥ T branch.
    let end = p.sample(t_end * (1.0 - 1e-12));
    assert!((end.x - d).abs() < 1e-6 * d, "x(T-) = {} vs D = {d}", end.x);
    assert!(end.v.abs() < 1e-6 * v_c.max(1.0), "v(T-) = {}", end.v);

    let steps = 20_000;
    let dt = t_end / steps as f64;
    let mut prev = p.sample(0.0);
    for k in 1..steps {
        let r = p.sample(k as f64 * dt);
        let tol = 1e-9 * (1.0 + v_c + d);
        assert!(
            r.v >= -tol && r.v <= v_c + tol,
            "v = {} outside [0, v_c = {v_c}]",
            r.v
        );
        assert!(
            r.a.abs() <= a_max * (1.0 + 1e-12),
            "|a| = {} > {a_max}",
            r.a.abs()
        );
        assert!(r.x >= prev.x - tol, "x decreased at step {k}");
        // Position and speed are integrals of speed and acceleration: the trapezoid rule is exact
        // for the trapezoid's pieces up to one jump of a per step, and O(j·dt³) for the S-curve.
        let dx = r.x - prev.x - 0.5 * (r.v + prev.v) * dt;
        assert!(
            dx.abs() <= a_max * dt * dt + tol,
            "x' != v at step {k}: {dx}"
        );
        let dv = r.v - prev.v - 0.5 * (r.a + prev.a) * dt;
        assert!(dv.abs() <= a_max * dt + tol, "v' != a at step {k}: {dv}");
        if let Some(j) = jerk {
            assert!(
                (r.a - prev.a).abs() <= j * dt * (1.0 + 1e-9) + 1e-12,
                "acceleration jumps by {} at step {k} (j·dt = {})",
                r.a - prev.a,
                j * dt
            );
            let jump = (r.v - prev.v).abs();
            assert!(
                jump <= a_max * dt * (1.0 + 1e-9) + 1e-12,
                "speed jumps by {jump} at step {k}"
            );
        }
        prev = r;
    }
}

#[test]
fn paper_trapezoid_cruise_and_end() {
    let p = Profile::from_params(&ProfileParams::Trapezoid {
        distance_m: 2265.3,
        duration_s: 150.0,
        accel_mps2: 0.8,
    })
    .unwrap();
    // (aT − √((aT)² − 4aD))/2 = (120 − √7151.04)/2
    let closed = (120.0 - 7151.04_f64.sqrt()) / 2.0;
    assert!(
        (p.cruise_speed() - closed).abs() < 1e-12,
        "{} vs {closed}",
        p.cruise_speed()
    );
    assert!((p.cruise_speed() - 17.7181).abs() < 1e-4);
    check_profile(&p, 0.8, None);
    // Phase values: x at the end of the acceleration equals v_c²/(2a); mid-run cruise.
    let r = p.sample(75.0);
    assert!((r.v - closed).abs() < 1e-12 && r.a == 0.0, "{r:?}");
    assert!(
        (r.x - 2265.3 / 2.0).abs() < 1e-9,
        "symmetric: x(T/2) = D/2, got {}",
        r.x
    );
    let r = p.sample(1.0);
    assert!((r.x - 0.4).abs() < 1e-15 && (r.v - 0.8).abs() < 1e-15 && r.a == 0.8);
    let r = p.sample(149.0);
    assert!((r.x - (2265.3 - 0.4)).abs() < 1e-9 && (r.v - 0.8).abs() < 1e-12 && r.a == -0.8);
}

#[test]
fn triangle_trapezoid_limit() {
    // (aT)² = 4aD exactly: D = aT²/4 = 0.8·100²/4 = 2000, v_c = aT/2 = 40, no cruise.
    let p = Trapezoid::new(2000.0, 100.0, 0.8).unwrap();
    assert!((p.cruise_speed() - 40.0).abs() < 1e-12);
    check_profile(&Profile::Trapezoid(p), 0.8, None);
}

#[test]
fn paper_jerk_limited() {
    let p = Profile::from_params(&ProfileParams::JerkLimited {
        distance_m: 2265.3,
        duration_s: 150.0,
        accel_mps2: 0.8,
        jerk_mps3: 0.5,
    })
    .unwrap();
    // High branch closed form: v²/a − v(T − a/j) + D = 0 → v = a[(T − a/j) − √((T − a/j)² − 4D/a)]/2
    // with T − a/j = 148.4: v = 0.4·(148.4 − √(22022.56 − 11326.5)) = 0.4·(148.4 − √10696.06).
    let closed = 0.4 * (148.4 - 10696.06_f64.sqrt());
    assert!(
        (p.cruise_speed() - closed).abs() < 1e-10,
        "{} vs {closed}",
        p.cruise_speed()
    );
    check_profile(&p, 0.8, Some(0.5));
}

#[test]
fn low_jerk_branch_never_reaches_accel_limit() {
    // j small: the pulse never reaches a = 0.8 (knee a²/j = 64 m/s ≫ v_c), t_a = 2√(v/j).
    // T = 100, j = 0.01, v = 4: t_a = 2·√400 = 40 ≤ T/2, D = v·(T − t_a) = 4·60 = 240;
    // peak acceleration j·t_a/2 = 0.2.
    let p = JerkLimited::new(240.0, 100.0, 0.8, 0.01).unwrap();
    assert!(
        (p.cruise_speed() - 4.0).abs() < 1e-9,
        "v_c = {}",
        p.cruise_speed()
    );
    assert!(
        (p.peak_accel() - 0.2).abs() < 1e-9,
        "peak = √(v j) = 0.2, got {}",
        p.peak_accel()
    );
    check_profile(&Profile::JerkLimited(p), 0.8, Some(0.01));
}

#[test]
fn unreachable_profiles_say_what_is_needed() {
    // aT²/4 = 0.8·100²/4 = 2000 m < 3000 m; needs T ≥ 2√(D/a) = 122.47 s or a ≥ 4D/T² = 1.2.
    let e = Trapezoid::new(3000.0, 100.0, 0.8).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, ModelError::Unreachable { .. }));
    assert!(msg.contains("distance_m = 3000"), "{msg}");
    assert!(msg.contains("duration_s = 100"), "{msg}");
    assert!(msg.contains("at most 2000.000000 m"), "{msg}");
    assert!(msg.contains("duration_s >= 122.474487"), "{msg}");
    assert!(msg.contains("accel_mps2 >= 1.200000"), "{msg}");

    // Jerk-limited: the same numbers with j = 0.5 reach even less.
    let d_max = jerk_max_distance(100.0, 0.8, 0.5);
    assert!(JerkLimited::new(d_max * 0.999, 100.0, 0.8, 0.5).is_ok());
    let e = JerkLimited::new(d_max * 1.001, 100.0, 0.8, 0.5).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("jerk_limited") && msg.contains("jerk_mps3 = 0.5"),
        "{msg}"
    );
    if let ModelError::Unreachable {
        max_distance_m,
        min_duration_s,
        ..
    } = e
    {
        assert!((max_distance_m - d_max).abs() < 1e-9 * d_max);
        // The shortest duration it names does reach the distance (and a bit less does not).
        assert!(JerkLimited::new(d_max * 1.001, min_duration_s * (1.0 + 1e-9), 0.8, 0.5).is_ok());
        assert!(JerkLimited::new(d_max * 1.001, min_duration_s * (1.0 - 1e-6), 0.8, 0.5).is_err());
    } else {
        panic!("expected Unreachable, got {e:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn trapezoid_random_feasible(t in 10.0..400.0f64, a in 0.05..2.0f64, frac in 0.01..1.0f64) {
        let d = frac * a * t * t / 4.0;
        let p = Trapezoid::new(d, t, a).unwrap();
        let closed = (a * t - ((a * t).powi(2) - 4.0 * a * d).sqrt()) / 2.0;
        prop_assert!((p.cruise_speed() - closed).abs() <= 1e-9 * closed.max(1.0));
        check_profile(&Profile::Trapezoid(p), a, None);
    }

    #[test]
    fn jerk_limited_random_feasible(
        t in 10.0..400.0f64, a in 0.05..2.0f64, j in 0.01..3.0f64, frac in 0.01..1.0f64,
    ) {
        let d = frac * jerk_max_distance(t, a, j);
        let p = JerkLimited::new(d, t, a, j).unwrap();
        // D = v_c·(T − t_a(v_c)): the cruise speed reproduces the distance.
        let v = p.cruise_speed();
        let t_a = if v >= a * a / j { v / a + a / j } else { 2.0 * (v / j).sqrt() };
        prop_assert!((v * (t - t_a) - d).abs() <= 1e-9 * d, "v = {v}, D = {d}");
        prop_assert!(p.peak_accel() <= a * (1.0 + 1e-12));
        check_profile(&Profile::JerkLimited(p), a, Some(j));
    }

    #[test]
    fn jerk_limited_random_unreachable(
        t in 10.0..400.0f64, a in 0.05..2.0f64, j in 0.01..3.0f64, over in 1.0001..3.0f64,
    ) {
        let d = over * jerk_max_distance(t, a, j);
        let is_unreachable = matches!(JerkLimited::new(d, t, a, j), Err(ModelError::Unreachable { .. }));
        prop_assert!(is_unreachable);
    }
}

/// The profiles are right-continuous at t = 0: the first phase starts at t = 0, so the
/// trapezoid's a_r(0) is its acceleration (not the rest value 0), and the jerk-limited profile,
/// whose acceleration is continuous, gives a_r(0) = 0. Before t = 0 both are at rest.
#[test]
fn value_at_t0_is_right_continuous() {
    let trap = Profile::from_params(&ProfileParams::Trapezoid {
        distance_m: 2265.3,
        duration_s: 150.0,
        accel_mps2: 0.8,
    })
    .unwrap();
    assert_eq!(
        trap.sample(0.0),
        Reference {
            x: 0.0,
            v: 0.0,
            a: 0.8
        }
    );
    let jerk = Profile::from_params(&ProfileParams::JerkLimited {
        distance_m: 2265.3,
        duration_s: 150.0,
        accel_mps2: 0.8,
        jerk_mps3: 0.5,
    })
    .unwrap();
    assert_eq!(
        jerk.sample(0.0),
        Reference {
            x: 0.0,
            v: 0.0,
            a: 0.0
        }
    );
    for p in [&trap, &jerk] {
        let before = p.sample(-1e-12);
        assert_eq!((before.x, before.v, before.a), (0.0, 0.0, 0.0));
        // Right-continuity: the limit from above equals the value at 0.
        let just_after = p.sample(1e-12);
        assert!(
            (just_after.a - p.sample(0.0).a).abs() < 1e-10,
            "{just_after:?}"
        );
    }
}

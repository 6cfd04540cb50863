//! The sampled digital controller: convergence to the continuous loop as T_s shrinks, sensors
//! and their noise streams, and the deployment metrics.

use std::sync::OnceLock;

use serde_json::{Value, json};
use sim_runner::{Metrics, Prepared, RunSpec, Scenario, StrategyKind, TraceRecorder, prepare};

fn paper_json() -> Value {
    let path = format!("{}/../../scenarios/paper.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn prepared(f: impl FnOnce(&mut Value)) -> Prepared {
    let mut v = paper_json();
    f(&mut v);
    prepare(&Scenario::from_json_str(&v.to_string()).unwrap()).unwrap()
}

fn run(p: &Prepared, k: StrategyKind) -> Metrics {
    let out = p.run(&RunSpec::new(k), None);
    assert_eq!(out.diverged_at_s, None);
    out.metrics
}

/// The continuous loop of the paper case, every strategy.
fn continuous() -> &'static Vec<Metrics> {
    static M: OnceLock<Vec<Metrics>> = OnceLock::new();
    M.get_or_init(|| {
        let p = prepared(|_| ());
        StrategyKind::ALL.iter().map(|&k| run(&p, k)).collect()
    })
}

/// The six figures of the paper's Tables 3 and 4.
fn paper_metrics(m: &Metrics) -> [(&'static str, f64); 6] {
    [
        ("position mpe", m.position_m.mpe),
        ("position mne", m.position_m.mne),
        ("position mae", m.position_m.mae),
        ("speed mpe", m.speed_mps.mpe),
        ("speed mne", m.speed_mps.mne),
        ("speed mae", m.speed_mps.mae),
    ]
}

#[test]
fn at_ts_equal_dt_tdobc_agrees_within_one_percent_and_idobc_within_fifteen() {
    let p = prepared(|s| s["controller"] = json!({"period_s": 0.001}));
    let cont = continuous();
    for (i, &k) in StrategyKind::ALL.iter().enumerate() {
        let m = run(&p, k);
        assert!(m.deployment.is_some() && cont[i].deployment.is_none());
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        if k == StrategyKind::Tdobc {
            for ((name, a), (_, b)) in paper_metrics(&m).into_iter().zip(paper_metrics(&cont[i])) {
                assert!(
                    rel(a, b) < 0.01,
                    "{k} {name}: sampled {a:e}, continuous {b:e}"
                );
            }
        } else {
            let (a, b) = (m.position_m.mae, cont[i].position_m.mae);
            assert!(
                rel(a, b) < 0.15,
                "{k}: position MAE sampled {a:e}, continuous {b:e}"
            );
        }
    }
}

#[test]
fn the_difference_to_the_continuous_loop_shrinks_with_ts() {
    let cont = continuous();
    let mut last = vec![f64::INFINITY; StrategyKind::ALL.len()];
    for ts in [0.02, 0.01, 0.005, 0.002, 0.001] {
        let p = prepared(|s| s["controller"] = json!({"period_s": ts}));
        for (i, &k) in StrategyKind::ALL.iter().enumerate() {
            let diff = (run(&p, k).position_m.mae - cont[i].position_m.mae).abs();
            assert!(
                diff < last[i],
                "{k} at T_s = {ts}: |ΔMAE| {diff:e} >= {:e}",
                last[i]
            );
            last[i] = diff;
        }
    }
}

/// The paper case on a 40 s line, disturbance at 10–20 s.
fn short(f: impl FnOnce(&mut Value)) -> Prepared {
    prepared(|v| {
        v["profile"] =
            json!({"kind": "trapezoid", "distance_m": 300, "duration_s": 40, "accel_mps2": 0.8});
        v["disturbance"]["t_on_s"] = 10.into();
        v["disturbance"]["t_off_s"] = 20.into();
        f(v)
    })
}

#[test]
fn ideal_sensors_and_no_limits_are_the_sampled_loop_at_dt() {
    let a = short(|s| s["controller"] = json!({"period_s": 0.001}));
    let b = short(|s| {
        s["sensors"] = json!({"speed": {"kind": "ideal"}, "position": [{"kind": "ideal"}, {"kind": "ideal"}, {"kind": "ideal"}]});
        s["actuators"] = json!({});
    });
    for k in StrategyKind::ALL {
        assert_eq!(run(&a, k), run(&b, k), "{k}");
    }
}

#[test]
fn sensor_noise_does_not_change_the_disturbance_draw() {
    let clean = short(|s| s["controller"] = json!({"period_s": 0.01}));
    let noisy = short(|s| {
        s["controller"] = json!({"period_s": 0.01});
        s["sensors"] = json!({"speed": {"kind": "noisy", "noise_std_mps": 0.01},
                              "position": {"kind": "noisy", "noise_std_m": 0.01}});
    });
    let trace = |p: &Prepared, seed| {
        let mut rec = TraceRecorder::new(100);
        let spec = RunSpec {
            seed: Some(seed),
            ..RunSpec::new(StrategyKind::IdobcCausal)
        };
        let m = p.run(&spec, Some(&mut rec)).metrics;
        (m, rec.take())
    };
    for seed in [1, 2] {
        let (mc, tc) = trace(&clean, seed);
        let (mn, tn) = trace(&noisy, seed);
        assert!(tc.o.iter().any(|&o| o != 0.0));
        assert_eq!(tc.o, tn.o, "seed {seed}: O(t) changed with sensors");
        // The noise itself does change the run, and repeats for a seed.
        assert_ne!(mc, mn);
        assert_eq!(mn, trace(&noisy, seed).0);
    }
    assert_ne!(trace(&noisy, 1).0, trace(&noisy, 2).0);
}

#[test]
fn deployment_metrics_are_reported_overall_and_per_unit() {
    let p = short(|s| {
        s["controller"] = json!({"period_s": 0.01});
        s["actuators"] = json!({"max_traction_n": 5.5e5, "time_constant_s": 0.1});
    });
    let m = run(&p, StrategyKind::Tdobc);
    let d = m.deployment.as_ref().unwrap();
    // With the literal Davis reading unit 1 needs ~500 kN at cruise, more while accelerating:
    // the limiter acts
    // while accelerating.
    assert!(d.saturated_s > 1.0 && d.saturated_s < 30.0, "{d:?}");
    assert!(d.stop_error_m.abs() < 0.3, "{d:?}");
    assert_eq!(d.stop_error_end_m, None);
    assert!(d.jerk_mps3.rms > 0.0 && d.jerk_mps3.max >= d.jerk_mps3.rms);
    assert!(d.effort_rms_n > 1e4);
    let u1 = m.per_unit[0].deployment.as_ref().unwrap();
    assert_eq!(u1.stop_error_m, d.stop_error_m);
    assert_eq!(u1.jerk_mps3, d.jerk_mps3);
    let v = serde_json::to_value(&m).unwrap();
    for k in ["stop_error_m", "saturated_s", "jerk_mps3", "effort_rms_n"] {
        assert!(
            v.get(k).is_some() && v["per_unit"][2].get(k).is_some(),
            "{k}"
        );
    }
    assert!(v["jerk_mps3"].get("rms").is_some() && v["jerk_mps3"].get("max").is_some());
    let back: Metrics = serde_json::from_value(v).unwrap();
    assert_eq!(back, m);
}

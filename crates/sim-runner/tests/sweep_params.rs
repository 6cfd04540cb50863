//! Swept scenario parameters: exact grid values, paths into the scenario's JSON, and the rule
//! that K is shared exactly between points that differ only in fields the synthesis does not read.

use serde_json::{Value, json};
use sim_runner::sweep::{self, Points};
use sim_runner::{Scenario, prepare};
use std::path::Path;

fn paper() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.json"))
        .unwrap()
}

#[test]
fn linear_grid_values_are_the_typed_decimals_not_accumulated_steps() {
    assert_eq!(
        sweep::grid_values("0.1:0.4:4").unwrap(),
        vec![0.1, 0.2, 0.3, 0.4]
    );
    // Adding the step up would give 0.30000000000000004 here.
    let acc: Vec<f64> = (0..4)
        .scan(0.1, |x, _| {
            let v = *x;
            *x += 0.1;
            Some(v)
        })
        .collect();
    assert_ne!(acc[2], 0.3);
    assert_eq!(
        sweep::grid_values("5e3:4e4:4").unwrap(),
        vec![5000.0, 50000.0 / 3.0, 85000.0 / 3.0, 40000.0]
    );
    assert_eq!(
        sweep::grid_values("-1:1:5").unwrap(),
        vec![-1.0, -0.5, 0.0, 0.5, 1.0]
    );
    assert_eq!(sweep::grid_values("2.5:7:1").unwrap(), vec![2.5]);
    let l = sweep::grid_values("1e-3:1e3:7:log").unwrap();
    assert_eq!((l[0], l[6]), (1e-3, 1e3));
    for (k, v) in l.iter().enumerate() {
        let want = 10f64.powi(k as i32 - 3);
        assert!((v / want - 1.0).abs() < 1e-13, "{k}: {v}");
    }
    assert_eq!(
        sweep::grid_values("0.25:8:6:log").unwrap(),
        vec![0.25, 0.5, 1.0, 2.0, 4.0, 8.0]
    );
    for bad in [
        "1:2",
        "1:2:0",
        "1:2:-3",
        "0:1:3:log",
        "-1:1:3:log",
        "1:x:3",
        "1:2:3:lin",
    ] {
        assert!(sweep::grid_values(bad).is_err(), "{bad}");
    }
}

#[test]
fn paths_reach_nested_fields_array_elements_and_the_default_objective() {
    let base = paper();
    let axes = vec![
        sweep::parse_set("train.masses_kg[1]=90000,100000").unwrap(),
        sweep::parse_grid("synthesis.objective.decay_rate=0.5:2:2").unwrap(),
        sweep::parse_set("sim.integrator=rk4,dopri5").unwrap(),
    ];
    let points = Points::new(&base, axes).unwrap();
    assert_eq!(points.count(), 8);
    // First axis slowest, last fastest.
    let s = points.scenario(5).unwrap();
    assert_eq!(s.train.masses_kg, vec![95800.0, 100000.0, 95800.0]);
    assert_eq!(
        s.synthesis.objective,
        Some(lmi_synth::Objective::MinGain {
            decay_rate: 0.5,
            h1_min: 1e-3
        })
    );
    assert_eq!(s.sim.integrator, sim_runner::scenario::Integrator::Dopri5);
    let p = sweep::point_values(points.axes(), 5);
    assert_eq!(
        Value::Object(p),
        json!({"train.masses_kg[1]": 100000, "synthesis.objective.decay_rate": 0.5, "sim.integrator": "dopri5"})
    );
}

#[test]
fn bad_paths_and_values_name_the_option_and_the_value() {
    let base = paper();
    let err = |set: &str| {
        let axis = sweep::parse_set(set).and_then(|a| Points::new(&base, vec![a]));
        let e = axis.unwrap_err();
        assert!(e.is_input(), "{e}");
        e.to_string()
    };
    assert!(err("observer.nope=1").contains("unknown field `nope`"));
    assert!(err("train.masses_kg[3]=1").contains("index 3 is beyond the length 3"));
    assert!(err("observer.c=-1").contains("--set observer.c=-1"));
    assert!(err("observer.c=\"x\"").contains("invalid type"));
    assert!(err("observer.c[0]=1").contains("not an array"));
    assert!(!err("observer.c=-1").contains(" at line "));
}

/// A field the synthesis does not read changes nothing in K; so points that differ only in
/// such fields may share K. Checked against real syntheses, one per field.
#[test]
fn fields_not_read_by_the_synthesis_leave_k_unchanged() {
    let base = paper();
    let k0 = prepare(&base).unwrap().gain().to_vec();
    let key0 = sweep::design_key(&base);
    let changed: [(&str, Value); 18] = [
        ("name", json!("other")),
        ("disturbance", json!({"kind": "none"})),
        ("observer.c", json!(1234.5)),
        ("observer.delta", json!(7.0)),
        ("observer.predictor_gain", json!(3.0)),
        ("observer.robust_noise_gain", json!(3.0)),
        ("observer.robust_noise_tau_s", json!(0.5)),
        ("observer.robust_predictor_gain", json!(4.0)),
        ("controller", json!({"period_s": 0.01, "delay_samples": 1})),
        (
            "sensors",
            json!({"speed": {"kind": "noisy", "noise_std_mps": 0.01}}),
        ),
        (
            "actuators",
            json!({"max_traction_n": 3e5, "time_constant_s": 0.2}),
        ),
        ("sim.dt_s", json!(0.002)),
        ("sim.integrator", json!("dopri5")),
        ("sim.rtol", json!(1e-6)),
        ("sim.atol", json!(1e-6)),
        ("sim.h_max_s", json!(0.05)),
        ("sim.feedforward_accel", json!(false)),
        ("sim.recovery_band_m", json!(1e-3)),
    ];
    assert_eq!(
        changed.iter().map(|c| c.0).collect::<Vec<_>>(),
        sweep::NOT_READ_BY_SYNTHESIS.to_vec()
    );
    for (path, v) in changed {
        let axis = sweep::parse_set(&format!("{path}={v}")).unwrap();
        let s = Points::new(&base, vec![axis]).unwrap().scenario(0).unwrap();
        assert_eq!(sweep::design_key(&s), key0, "{path}");
        assert_eq!(prepare(&s).unwrap().gain(), &k0[..], "{path}");
    }
    // And a field it reads is another design, with another K.
    let axis = sweep::parse_set("observer.l_b=20000").unwrap();
    let s = Points::new(&base, vec![axis]).unwrap().scenario(0).unwrap();
    assert_ne!(sweep::design_key(&s), key0);
    assert_ne!(prepare(&s).unwrap().gain(), &k0[..]);
}

#[test]
fn cases_share_k_per_design_and_equal_a_fresh_prepare() {
    let base = paper();
    let prepared = prepare(&base).unwrap();
    let axes = vec![
        sweep::parse_set("observer.c=0,5e3,2e4").unwrap(),
        sweep::parse_set("observer.l_b=2e4,3e4").unwrap(),
    ];
    let points = Points::new(&base, axes).unwrap();
    let rho = vec![vec![1.0, 0.8, 0.6], vec![1.0, 1.0, 1.0]];
    let cases = sweep::prepare_cases(&prepared, &points, &rho, 2)
        .unwrap()
        .unwrap();
    // l_b and ρ (the controller knows the faults) are read by the synthesis, c is not.
    assert_eq!(cases.designs, 4);
    assert_eq!(cases.prepared.len(), 12);
    for p in 0..points.count() {
        for (k, r) in rho.iter().enumerate() {
            let mut s = points.scenario(p).unwrap();
            s.faults.rho = Some(r.clone());
            let fresh = prepare(&s).unwrap();
            let case = &cases.prepared[p as usize * rho.len() + k];
            assert_eq!(case.gain(), fresh.gain(), "point {p}, rho {k}");
            assert_eq!(case.scenario(), fresh.scenario(), "point {p}, rho {k}");
        }
    }
}

/// The drive-aware gain reads the controller's period, delay and drive model: with `"gain"`
/// they are part of the design (one K and predictive law each), without it the whole
/// `controller` block is not (one K for every period). Checked against fresh preparations.
#[test]
fn the_drive_aware_gain_is_never_shared_across_drive_designs() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/metro-b6-drive-aware.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    // The nominal design (no robust interval), which the LMI solves at 2/s for every point.
    v["controller"]["drive_model"] = json!({"time_constant_s": 0.3, "delay_s": 0.1});
    v["synthesis"] = json!({"objective": {"kind": "min_gain", "decay_rate": 2.0, "h1_min": 1e-3}});
    let base = Scenario::from_json_str(&v.to_string()).unwrap();
    let prepared = prepare(&base).unwrap();
    assert_eq!(prepared.gain().len(), 27, "n × 3n");
    let axes = vec![
        sweep::parse_set("controller.period_s=0.02,0.01").unwrap(),
        sweep::parse_set("controller.drive_model.time_constant_s=0.3,0.2").unwrap(),
        sweep::parse_set("observer.c=2e4,1e4").unwrap(),
    ];
    let points = Points::new(&base, axes).unwrap();
    let rho = vec![vec![1.0; 3]];
    let cases = sweep::prepare_cases(&prepared, &points, &rho, 2)
        .unwrap()
        .unwrap();
    assert_eq!(cases.designs, 4, "period × τ̂; c is not read");
    for p in 0..points.count() {
        let fresh = prepare(&points.scenario(p).unwrap()).unwrap();
        let case = &cases.prepared[p as usize];
        assert_eq!(case.gain(), fresh.gain(), "point {p}");
        assert_eq!(case.synthesis(), fresh.synthesis(), "point {p}");
    }
    let delay = sweep::parse_set("controller.delay_samples=1,2").unwrap();
    let s = Points::new(&base, vec![delay])
        .unwrap()
        .scenario(1)
        .unwrap();
    assert_ne!(sweep::design_key(&s), sweep::design_key(&base));
    // Without "gain" the controller block is not part of the design.
    v["controller"]["drive_model"]["use"] = json!(["observer", "feedforward"]);
    let blind = Scenario::from_json_str(&v.to_string()).unwrap();
    let axis = sweep::parse_set("controller.drive_model.time_constant_s=0.3,0.2").unwrap();
    let s = Points::new(&blind, vec![axis])
        .unwrap()
        .scenario(1)
        .unwrap();
    assert_eq!(sweep::design_key(&s), sweep::design_key(&blind));
}

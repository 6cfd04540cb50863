//! metro-b6 with the speed an ATO measures: the odometry estimator (edge-timed encoder and
//! Kalman filter, `docs/scenario.md#odometry`) as the only speed and position sensor. Every
//! run must stop within the ATO's ±0.30 m (`docs/deployment.md#ato-speed`).

use sim_runner::{RunSpec, Scenario, StrategyKind, prepare};

fn metro_with_odometry() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/metro-b6.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("metro-b6.json")).unwrap();
    v["sensors"] = serde_json::json!({ "odometry": {
        "wheel_diameter_m": 0.84, "pulses_per_rev": 200, "timer_resolution_s": 1e-6 } });
    Scenario::from_json_str(&v.to_string()).expect("valid scenario")
}

#[test]
fn tdobc_stops_within_the_ato_tolerance_on_odometry_alone() {
    let p = prepare(&metro_with_odometry()).expect("prepares");
    let specs: Vec<RunSpec> = (0..4)
        .map(|seed| RunSpec {
            seed: Some(seed),
            ..RunSpec::new(StrategyKind::Tdobc)
        })
        .collect();
    for (spec, o) in specs.iter().zip(p.run_batch(&specs)) {
        assert!(o.diverged_at_s.is_none(), "{spec:?} diverged");
        let stop = o.metrics.deployment.as_ref().unwrap().stop_error_m;
        assert!(stop.abs() <= 0.30, "{spec:?}: stop error {stop} m");
        let worst = o.metrics.position_m.mpe.max(-o.metrics.position_m.mne);
        assert!(worst < 0.30, "{spec:?}: |x̃| reaches {worst} m");
    }
}

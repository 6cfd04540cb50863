//! metro-b6 with the speed an ATO measures: the odometry estimator (edge-timed encoder and
//! Kalman filter, `docs/scenario.md#odometry`) as the only speed and position sensor. Every
//! run must stop within the ATO's ±0.30 m (`docs/deployment.md#ato-speed`).

use sim_runner::{RunSpec, Scenario, StrategyKind, prepare};

fn metro(sensors: Option<serde_json::Value>) -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/metro-b6.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("metro-b6.json")).unwrap();
    if let Some(s) = sensors {
        v["sensors"] = s;
    }
    Scenario::from_json_str(&v.to_string()).expect("valid scenario")
}

/// Every strategy on 4 seeds with the odometry estimator (1 µs timer) as the only sensor:
/// no run diverges, every run stops within ±0.30 m and its |x̃| stays below 0.30 m, and each
/// strategy's mean x̃ MAE is at most 1.5× that of metro-b6 as given (noisy speed, position
/// tachometer). Measured over 20 seeds: `docs/deployment.md#ato-speed`.
#[test]
fn every_strategy_stops_within_the_ato_tolerance_on_odometry_alone() {
    let odo = prepare(&metro(Some(
        serde_json::json!({ "odometry": encoder(1e-6) }),
    )))
    .expect("prepares");
    let given = prepare(&metro(None)).expect("prepares");
    for k in StrategyKind::ALL {
        let specs: Vec<RunSpec> = (0..4)
            .map(|seed| RunSpec {
                seed: Some(seed),
                ..RunSpec::new(k)
            })
            .collect();
        let mae = |out: &[sim_runner::RunOutcome]| {
            out.iter().map(|o| o.metrics.position_m.mae).sum::<f64>() / out.len() as f64
        };
        let out = odo.run_batch(&specs);
        for (spec, o) in specs.iter().zip(&out) {
            assert!(o.diverged_at_s.is_none(), "{spec:?} diverged");
            let stop = o.metrics.deployment.as_ref().unwrap().stop_error_m;
            assert!(stop.abs() <= 0.30, "{spec:?}: stop error {stop} m");
            let worst = o.metrics.position_m.mpe.max(-o.metrics.position_m.mne);
            assert!(worst < 0.30, "{spec:?}: |x̃| reaches {worst} m");
        }
        let (a, b) = (mae(&out), mae(&given.run_batch(&specs)));
        assert!(
            a <= 1.5 * b,
            "{k}: x̃ MAE {a} with odometry against {b} as given"
        );
    }
}

/// metro-b6's encoder (840 mm wheel, 200 pulses a revolution) with a timer of resolution `q`.
fn encoder(q: f64) -> serde_json::Value {
    serde_json::json!({"wheel_diameter_m": 0.84, "pulses_per_rev": 200, "timer_resolution_s": q})
}

/// The figures of `docs/deployment.md#ato-speed` (not a check; half a minute at 20 seeds):
/// `cargo test --release -p sim-runner --test integration ato_sensors:: -- --ignored --nocapture`.
/// First the largest error of the edge-timed speed at constant speeds, then metro-b6 with its
/// sensors replaced, every strategy over `ATO_SEEDS` seeds (default 5; the run's seed draws the
/// disturbance's r and the sensor noise).
#[test]
#[ignore = "prints the figures of docs/deployment.md#ato-speed"]
fn figures() {
    use serde_json::json;
    use sim_runner::sensors::{Sensors, SensorsParams};
    let ts = 0.02;
    let p_m = std::f64::consts::PI * 0.84 / 200.0;
    let timers = [1e-6, 1e-5, 1e-4];
    print!("| v [m/s] | count per period |");
    for q in timers {
        print!(" q = {q:e} s |");
    }
    println!("\n|---|---|{}", "---|".repeat(timers.len()));
    for v in [0.05, 0.1, 0.3, 1.0, 3.0, 10.0, 15.0] {
        print!("| {v} | {:.1e} |", p_m / ts);
        for q in timers {
            let mut sp = encoder(q);
            sp["kind"] = json!("edge_timed");
            let p: SensorsParams = serde_json::from_value(json!({ "speed": sp })).unwrap();
            let mut s = Sensors::new(&p, 1, &[0.0], None);
            let (mut xm, mut vm) = ([0.0], [0.0]);
            let mut worst = 0.0f64;
            let settled = 2.0 * p_m / v + 2.0 * ts;
            for k in 0..3000 {
                let t = k as f64 * ts;
                // The pulses start at an arbitrary phase.
                s.measure(&[0.004 + v * t], &[v], ts, &mut xm, &mut vm);
                if t > settled {
                    worst = worst.max((vm[0] - v).abs());
                }
            }
            print!(" {worst:.1e} |");
        }
        println!();
    }
    let seeds: u64 = std::env::var("ATO_SEEDS").map_or(5, |s| s.parse().unwrap());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/metro-b6.json");
    let base: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    // K synthesized once and reused, so the variants differ only in their sensors.
    let p0 = prepare(&Scenario::from_json_str(&base.to_string()).unwrap()).unwrap();
    let n = p0.scenario().n();
    let mut base = base;
    base["synthesis"]["K"] = json!(
        p0.gain()
            .chunks(2 * n)
            .map(<[f64]>::to_vec)
            .collect::<Vec<_>>()
    );
    let mut edge = encoder(1e-6);
    edge["kind"] = json!("edge_timed");
    let variants: Vec<(&str, serde_json::Value)> = vec![
        (
            "as given (speed noise 1 cm/s, position tachometer)",
            base["sensors"].clone(),
        ),
        (
            "speed edge-timed (q = 1 µs), position tachometer",
            json!({"speed": edge, "position": base["sensors"]["position"]}),
        ),
        (
            "odometry estimator alone (q = 1 µs)",
            json!({"odometry": encoder(1e-6)}),
        ),
        (
            "odometry estimator alone (q = 100 µs)",
            json!({"odometry": encoder(1e-4)}),
        ),
    ];
    println!("\nmetro-b6, {seeds} seeds\n");
    print!("| sensors | metric |");
    for k in StrategyKind::ALL {
        print!(" {k} |");
    }
    println!("\n|---|---|{}", "---|".repeat(StrategyKind::ALL.len()));
    let names = [
        "mean x̃ MAE [m]",
        "mean ṽ MAE [m/s]",
        "largest abs x̃ [m]",
        "largest abs stop error [m]",
        "mean jerk RMS [m/s³]",
    ];
    for (label, sensors) in variants {
        let mut v = base.clone();
        v["sensors"] = sensors;
        let p = prepare(&Scenario::from_json_str(&v.to_string()).unwrap()).unwrap();
        let mut rows = vec![Vec::new(); names.len()];
        for k in StrategyKind::ALL {
            let specs: Vec<RunSpec> = (0..seeds)
                .map(|seed| RunSpec {
                    seed: Some(seed),
                    ..RunSpec::new(k)
                })
                .collect();
            let out = p.run_batch(&specs);
            if out.iter().any(|o| o.diverged_at_s.is_some()) {
                rows.iter_mut().for_each(|r| r.push(f64::INFINITY));
                continue;
            }
            let m: Vec<_> = out.iter().map(|o| &o.metrics).collect();
            let dep = |m: &sim_runner::Metrics| m.deployment.clone().unwrap();
            let mean = |f: &dyn Fn(&sim_runner::Metrics) -> f64| {
                m.iter().map(|&m| f(m)).sum::<f64>() / m.len() as f64
            };
            let largest = |f: &dyn Fn(&sim_runner::Metrics) -> f64| {
                m.iter().map(|&m| f(m)).fold(0.0, f64::max)
            };
            rows[0].push(mean(&|m| m.position_m.mae));
            rows[1].push(mean(&|m| m.speed_mps.mae));
            rows[2].push(largest(&|m| m.position_m.mpe.max(-m.position_m.mne)));
            rows[3].push(largest(&|m| dep(m).stop_error_m.abs()));
            rows[4].push(mean(&|m| dep(m).jerk_mps3.rms));
        }
        for (i, name) in names.iter().enumerate() {
            print!("| {} | {name} |", if i == 0 { label } else { "" });
            for x in &rows[i] {
                print!(" {x:.2e} |");
            }
            println!();
        }
    }
}

//! The closed loop: determinism, seeds, divergence, given gains, integrators, faults, outputs.

use std::sync::OnceLock;

use sim_runner::scenario::Integrator;
use sim_runner::{
    Prepared, RunSpec, Scenario, StrategyKind, TraceRecorder, outputs, prepare, report,
};

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(path.as_ref()).unwrap()
}

/// The paper case on a shorter line (40 s; disturbance at 10–20 s), prepared once.
fn short() -> &'static Prepared {
    static P: OnceLock<Prepared> = OnceLock::new();
    P.get_or_init(|| prepare(&short_scenario()).unwrap())
}

fn short_scenario() -> Scenario {
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!(
            "{}/../../scenarios/paper.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
    )
    .unwrap();
    v["profile"] = serde_json::json!({"kind": "trapezoid", "distance_m": 300, "duration_s": 40, "accel_mps2": 0.8});
    v["disturbance"]["t_on_s"] = 10.into();
    v["disturbance"]["t_off_s"] = 20.into();
    Scenario::from_json_str(&v.to_string()).unwrap()
}

#[test]
fn same_spec_gives_bit_identical_metrics() {
    let p = short();
    for k in StrategyKind::ALL {
        let a = p.run(&RunSpec::new(k), None);
        let b = p.run(&RunSpec::new(k), None);
        assert_eq!(a, b);
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        assert!(a.diverged_at_s.is_none());
        assert_eq!(a.metrics.samples, p.steps() + 1);
    }
    // Prepared is shared across threads; results do not depend on which thread runs.
    let spec = RunSpec::new(StrategyKind::IdobcCausal);
    let here = p.run(&spec, None);
    let there = std::thread::scope(|s| s.spawn(|| p.run(&spec, None)).join().unwrap());
    assert_eq!(here, there);
}

#[test]
fn seeds_draw_r() {
    let p = short();
    let spec = |seed| RunSpec {
        strategy: StrategyKind::Tdobc,
        seed,
        rho: None,
    };
    let a = p.run(&spec(Some(7)), None);
    assert_eq!(a, p.run(&spec(Some(7)), None));
    assert_ne!(a.metrics, p.run(&spec(Some(8)), None).metrics);
    assert_ne!(a.metrics, p.run(&spec(None), None).metrics);
}

#[test]
fn destabilizing_gain_is_recorded_as_diverged() {
    let mut s = short_scenario();
    // Positive position feedback of 1e9 N/m: the loop blows up within seconds.
    s.synthesis.K = Some(
        (0..3)
            .map(|i| (0..6).map(|j| if j == i { 1e9 } else { 0.0 }).collect())
            .collect(),
    );
    let p = prepare(&s).unwrap();
    assert_eq!(p.synthesis().status, "given");
    assert!(p.synthesis().closed_loop_max_real_eig > 0.0);
    let out = p.run(&RunSpec::new(StrategyKind::Tdobc), None);
    let t = out.diverged_at_s.expect("must diverge");
    assert!(t > 0.0 && t < 40.0, "{t}");
    assert!(out.metrics.samples < p.steps() + 1);
    assert!(out.metrics.samples >= 1);
    assert!(out.metrics.position_m.mae.is_finite());
    // The sample count matches the grid up to the divergence time.
    let dt = s.sim.dt_s;
    let k = (t / dt).round() as u64;
    assert!(
        out.metrics.samples == k || out.metrics.samples == k + 1,
        "{} vs {k}",
        out.metrics.samples
    );
}

#[test]
fn given_gain_is_used_as_is() {
    let p0 = short();
    let K: Vec<Vec<f64>> = p0.gain().chunks(6).map(|r| r.to_vec()).collect();
    let mut s = short_scenario();
    s.synthesis.K = Some(K.clone());
    let p = prepare(&s).unwrap();
    assert_eq!(p.synthesis().status, "given");
    assert_eq!(p.synthesis().K.rows(), K);
    assert!(p.synthesis().H1.is_none() && p.synthesis().lambda.is_none());
    let eig = p.synthesis().closed_loop_max_real_eig;
    assert!(
        (eig - p0.synthesis().closed_loop_max_real_eig).abs() < 1e-6 * eig.abs().max(1.0),
        "{eig}"
    );
    // Same K, same runs.
    let spec = RunSpec::new(StrategyKind::IdobcOracle);
    assert_eq!(p.run(&spec, None).metrics, p0.run(&spec, None).metrics);
}

#[test]
fn rk4_and_dopri5_agree() {
    let mut s = short_scenario();
    s.sim.integrator = Integrator::Dopri5;
    s.synthesis.K = Some(short().gain().chunks(6).map(|r| r.to_vec()).collect());
    let dp = prepare(&s).unwrap();
    for k in StrategyKind::ALL {
        let a = short().run(&RunSpec::new(k), None).metrics;
        let b = dp.run(&RunSpec::new(k), None).metrics;
        assert_eq!(a.samples, b.samples);
        let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(1e-300);
        assert!(
            rel(a.position_m.mae, b.position_m.mae) < 1e-3,
            "{k}: {} vs {}",
            a.position_m.mae,
            b.position_m.mae
        );
        assert!(rel(a.speed_mps.mae, b.speed_mps.mae) < 1e-3, "{k}");
        assert!(rel(a.energy_kwh, b.energy_kwh) < 1e-6, "{k}");
        assert!(rel(a.coupler_m.min, b.coupler_m.min) < 1e-3, "{k}");
    }
}

#[test]
fn faults_and_with_rho() {
    let p = short();
    assert_eq!(p.rho_hat(), &[1.0, 0.8, 0.6]);
    let q = p.with_rho(&[1.0, 1.0, 0.5]).unwrap();
    assert_eq!(q.rho_hat(), &[1.0, 1.0, 0.5]);
    assert_ne!(q.gain(), p.gain(), "a known fault re-synthesizes K");
    assert!(
        p.with_rho(&[1.0, 2.0, 0.5])
            .unwrap_err()
            .to_string()
            .contains("rho[1]")
    );
    assert!(p.with_rho(&[1.0]).is_err());

    let mut s = short_scenario();
    s.faults.controller_knows = false;
    let u = prepare(&s).unwrap();
    assert_eq!(u.rho_hat(), &[1.0; 3]);
    let u2 = u.with_rho(&[0.9, 0.9, 0.9]).unwrap();
    assert_eq!(u2.gain(), u.gain(), "an unknown fault keeps K");
    let known = p.run(&RunSpec::new(StrategyKind::IdobcCausal), None);
    let unknown = u.run(&RunSpec::new(StrategyKind::IdobcCausal), None);
    assert!(unknown.diverged_at_s.is_none());
    assert_ne!(known.metrics, unknown.metrics);
    // The RunSpec override changes the physical ρ only.
    let spec = RunSpec {
        strategy: StrategyKind::Tdobc,
        seed: None,
        rho: Some(vec![1.0, 1.0, 1.0]),
    };
    assert!(p.check_spec(&spec).is_ok());
    assert_ne!(
        p.run(&spec, None).metrics,
        p.run(&RunSpec::new(StrategyKind::Tdobc), None).metrics
    );
    let bad = RunSpec {
        rho: Some(vec![0.5]),
        ..spec
    };
    assert!(p.check_spec(&bad).is_err());
}

#[test]
fn traces_match_metrics() {
    let p = short();
    let mut rec = TraceRecorder::new(10);
    let out = p.run(&RunSpec::new(StrategyKind::Tdobc), Some(&mut rec));
    let tr = rec.take();
    assert_eq!(tr.len() as u64, p.steps() / 10 + 1);
    assert_eq!(*tr.t.last().unwrap(), 40.0);
    let max = tr.x_err.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = tr.x_err.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(max <= out.metrics.position_m.mpe && min >= out.metrics.position_m.mne);
    // Every 10th sample: the decimated MAE is close to the full one.
    let mae = tr.x_err.iter().map(|x| x.abs()).sum::<f64>() / tr.x_err.len() as f64;
    assert!((mae / out.metrics.position_m.mae - 1.0).abs() < 0.05);
    // Recording does not change the run.
    assert_eq!(out, p.run(&RunSpec::new(StrategyKind::Tdobc), None));
    // At t = T the target is (D, 0).
    assert_eq!(
        (*tr.x_r.last().unwrap(), *tr.v_r.last().unwrap()),
        (300.0, 0.0)
    );
}

#[test]
fn outputs_are_written_atomically() {
    let p = short();
    let (rep, traces) = report::run_report(p, true).unwrap();
    let dir = std::env::temp_dir().join(format!("sim-runner-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    outputs::write_outputs(&dir, &rep, traces.as_ref(), true).unwrap();
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    for k in ["tdobc", "idobc_oracle", "idobc_causal", "idobc_robust"] {
        let s = &json["strategies"][k];
        for f in ["position_m", "speed_mps"] {
            for g in ["mpe", "mne", "mae"] {
                assert!(s[f][g].is_number(), "{k}.{f}.{g}");
            }
        }
        assert!(s["coupler_m"]["min"].is_number() && s["estimation_n"]["max_abs"].is_number());
        assert!(s["energy_kwh"].is_number());
    }
    for f in [
        "K",
        "lambda",
        "status",
        "closed_loop_max_real_eig",
        "H1",
        "H2",
        "H3",
    ] {
        assert!(!json["synthesis"][f].is_null(), "synthesis.{f}");
    }
    assert_eq!(json["synthesis"]["K"].as_array().unwrap().len(), 3);
    let back: sim_runner::Report = serde_json::from_value(json).unwrap();
    assert_eq!(back, rep);
    let csv = std::fs::read_to_string(dir.join("traces.csv")).unwrap();
    let runs = sim_runner::StrategyKind::ALL.len();
    assert_eq!(
        csv.lines().count(),
        1 + runs * (p.steps() as usize / 10 + 1)
    );
    let svgs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    // Fig. 5's two, four per strategy, and the x̃ overlay of every strategy on one axis.
    assert!(
        svgs.iter().any(|n| n == "position_error_overlay.svg"),
        "{svgs:?}"
    );
    assert_eq!(svgs.len(), 3 + 4 * runs, "{svgs:?}");
    assert!(
        !std::fs::read_dir(&dir).unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp"))
    );
    // Plots without traces are refused before anything is written.
    let dir2 = dir.join("none");
    assert!(outputs::write_outputs(&dir2, &rep, None, true).is_err());
    assert!(!dir2.exists());
    let table = report::paper_comparison(&rep);
    assert!(
        table.contains("Table 3") && table.contains("idobc_causal") && table.contains("4.3076e-4")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn example_scenarios_run() {
    for name in ["step-disturbance", "fault-unknown", "noise-ramp-dopri5"] {
        let p = prepare(&load(name)).unwrap();
        let out = p.run(&RunSpec::new(StrategyKind::IdobcCausal), None);
        assert!(out.diverged_at_s.is_none(), "{name}");
        assert_eq!(out.metrics.samples, p.steps() + 1, "{name}");
        // Unknown faults leave a large unmodelled force ((ρ − 1)·u ≈ 80 kN while accelerating):
        // errors grow to decimetres but stay bounded.
        let bound = if name == "fault-unknown" { 1.0 } else { 0.3 };
        let m = &out.metrics.position_m;
        assert!(m.mpe.abs() < bound && m.mne.abs() < bound, "{name}: {m:?}");
        assert!(out.metrics.energy_kwh > 0.0, "{name}");
    }
}

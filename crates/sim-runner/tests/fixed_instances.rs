//! Every compiled fixed-size instance of a single run (`Prepared::run`) against the reference
//! loop (`Prepared::run_reference`: the slice loop for any n), bit for bit: the continuous loop
//! at n = 2, 3, 4, 6, 8, 12, 24, 48 (and n = 20, which has no instance: the slice loop's
//! vectorised K X against the row-by-row one), the sampled loop at n = 2, 3, 4, 6, 8, 12 with
//! every block of the deployed loop, a drive model and an encoder model; every strategy, with
//! the scenario's draw and with a seed and a ρ override. Run under the default instruction set
//! and under `URT_ISA=scalar` (`.ci/run`).
//!
//! Short runs through the disturbance onset; release profile.

use sim_runner::{Prepared, RunOutcome, RunSpec, Scenario, StrategyKind, TraceRecorder, prepare};

/// The paper case with its masses and ρ = (1, 0.8, 0.6) repeated to `n` units, a given
/// decentralized PD gain u_i = −m_i·(x̃_i + 2ṽ_i) times `gain_scale` (so that no LMI is solved;
/// a negative scale makes the loop unstable), a `duration_s` run over `distance_m`, and the
/// top-level blocks of `extra` merged in.
fn scaled(
    n: usize,
    gain_scale: f64,
    duration_s: f64,
    distance_m: f64,
    extra: serde_json::Value,
) -> Prepared {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    let text = std::fs::read_to_string(path).expect("scenarios/paper.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("paper.json is JSON");
    let masses: Vec<f64> = (0..n).map(|i| [95800.0, 95600.0, 95800.0][i % 3]).collect();
    let rho: Vec<f64> = (0..n).map(|i| [1.0, 0.8, 0.6][i % 3]).collect();
    let K: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = vec![0.0; 2 * n];
            row[i] = -masses[i] * gain_scale;
            row[n + i] = -masses[i] * 2.0 * gain_scale;
            row
        })
        .collect();
    v["name"] = format!("paper-n{n}").into();
    v["train"]["masses_kg"] = serde_json::json!(masses);
    v["faults"]["rho"] = serde_json::json!(rho);
    v["synthesis"] = serde_json::json!({ "K": K });
    v["profile"]["duration_s"] = duration_s.into();
    v["profile"]["distance_m"] = distance_m.into();
    if let serde_json::Value::Object(extra) = extra {
        for (k, x) in extra {
            v[k] = x;
        }
    }
    let s = Scenario::from_json_str(&v.to_string()).expect("scaled scenario is valid");
    prepare(&s).expect("scaled scenario prepares")
}

/// Asserts that two outcomes are equal bit for bit: serde_json writes each finite f64 in the
/// shortest form that reads back to the same bits (and −0 as `-0.0`), so equal texts mean
/// equal bits; NaN and None both become `null`, so a NaN is compared as "is NaN".
fn assert_same_bits(a: &RunOutcome, b: &RunOutcome, what: &str) {
    let (ta, tb) = (
        serde_json::to_string(a).expect("outcome serializes"),
        serde_json::to_string(b).expect("outcome serializes"),
    );
    assert!(ta == tb, "{what}: the outcomes differ\n{ta}\n{tb}");
}

/// Every strategy, with the scenario's draw and with a seed and a ρ override: `run` gives the
/// reference loop's outcome bit for bit; `instance`: whether `run` must take a compiled
/// fixed-size instance (else it must not). Returns the outcomes.
fn run_is_the_reference(p: &Prepared, instance: bool) -> Vec<RunOutcome> {
    let n = p.scenario().n();
    let mut rho = vec![0.9; n];
    rho[n / 2] = 0.7;
    let mut out = Vec::new();
    for k in StrategyKind::ALL {
        assert_eq!(
            p.fixed_instance(k),
            instance,
            "n = {n}, {k}: fixed-size instance"
        );
        let specs = [
            RunSpec::new(k),
            RunSpec {
                strategy: k,
                seed: Some(7),
                rho: Some(rho.clone()),
            },
        ];
        for spec in specs {
            let a = p.run(&spec, None);
            assert_same_bits(
                &a,
                &p.run_reference(&spec, None),
                &format!("n = {n}, {spec:?}"),
            );
            out.push(a);
        }
    }
    out
}

/// The continuous loop: the fixed-size instance of each train size (n = 2 … 48; with AVX on
/// the AVX2 path, portable under `URT_ISA=scalar`; at 48 two blocks of rows in its K X) and, at
/// n = 20, the slice loop's vectorised K X (5 registers of 4 rows with AVX, no tail), against
/// the reference. None diverges.
#[test]
fn continuous_instances_are_the_reference_loop_bit_for_bit() {
    // The n = 48 instance holds its observer and its matrices inline (a `FixedObserver<48, 96>`
    // is about 160 KiB), and an unoptimised build keeps several copies of them in one frame
    // while it builds them: more than a test thread's 2 MiB (`cargo test` without --release).
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(continuous_instances)
        .expect("a test thread")
        .join()
        .expect("the checks");
}

fn continuous_instances() {
    for (n, instance) in [
        (2, true),
        (3, true),
        (4, true),
        (6, true),
        (8, true),
        (12, true),
        (20, false),
        (24, true),
        (48, true),
    ] {
        let p = scaled(n, 1.0, 65.0, 500.0, serde_json::json!({}));
        let outs = run_is_the_reference(&p, instance);
        assert!(outs.iter().all(|o| o.diverged_at_s.is_none()), "n = {n}");
    }
}

/// A short run with every block of the deployed loop: sampled controller with a delay,
/// noisy and quantised speeds, encoder positions, limits (the traction of
/// the ρ = 0.6 units saturates while accelerating), lag and dead time.
fn deployed(n: usize, gain_scale: f64) -> Prepared {
    scaled(
        n,
        gain_scale,
        75.0,
        600.0,
        serde_json::json!({
            "controller": {"period_s": 0.01, "delay_samples": 1},
            "sensors": {
                "speed": {"kind": "noisy", "noise_std_mps": 0.01, "bias_mps": 0.001,
                          "quantum_mps": 0.0005},
                "position": {"kind": "tachometer", "wheel_diameter_m": 0.84,
                             "pulses_per_rev": 200}
            },
            "actuators": {"max_traction_n": 400000, "max_brake_n": 400000,
                          "rate_n_per_s": 3000000, "time_constant_s": 0.1, "delay_s": 0.01}
        }),
    )
}

#[test]
fn sampled_instances_are_the_reference_loop_bit_for_bit() {
    let outs = run_is_the_reference(&deployed(3, 1.0), true);
    let dep = |o: &RunOutcome| o.metrics.deployment.clone().expect("deployment metrics");
    assert!(outs.iter().all(|o| o.diverged_at_s.is_none()));
    assert!(
        outs.iter().any(|o| dep(o).saturated_s > 0.0),
        "the limiter acts"
    );
    for n in [2, 4, 6, 8, 12] {
        run_is_the_reference(&deployed(n, 1.0), true);
    }
    // No instance: the reference loop itself.
    run_is_the_reference(&deployed(5, 1.0), false);
}

/// [`deployed`] with no command delay and with two samples of it, and with a controller that
/// does not know its limits (w_m from the command before the limiter): the command's delay
/// line and both of its rings give the reference loop's bits, batched as single.
#[test]
fn sampled_instances_are_the_reference_loop_for_every_delay_line() {
    for (delay, knows) in [(0, true), (2, true), (0, false), (2, false)] {
        let p = scaled(
            3,
            1.0,
            75.0,
            600.0,
            serde_json::json!({
                "controller": {"period_s": 0.01, "delay_samples": delay},
                "sensors": {
                    "speed": {"kind": "noisy", "noise_std_mps": 0.01, "quantum_mps": 0.0005},
                    "position": {"kind": "tachometer", "wheel_diameter_m": 0.84,
                                 "pulses_per_rev": 200}
                },
                "actuators": {"max_traction_n": 400000, "max_brake_n": 400000,
                              "rate_n_per_s": 3000000, "time_constant_s": 0.1,
                              "delay_s": 0.01, "controller_knows_limits": knows}
            }),
        );
        let outs = run_is_the_reference(&p, true);
        let what = format!("delay {delay}, knows its limits: {knows}");
        assert!(outs.iter().all(|o| o.diverged_at_s.is_none()), "{what}");
        assert!(
            outs.iter().any(|o| {
                let dep = o.metrics.deployment.as_ref().expect("deployment metrics");
                dep.saturated_s > 0.0
            }),
            "{what}: the limiter acts"
        );
        let specs: Vec<RunSpec> = (0..5)
            .map(|k| RunSpec {
                strategy: StrategyKind::IdobcCausal,
                seed: Some(11 + k),
                rho: None,
            })
            .collect();
        for (b, spec) in p.run_batch(&specs).iter().zip(&specs) {
            assert_same_bits(b, &p.run_reference(spec, None), &format!("{what}, batched"));
        }
    }
}

/// The deployed loop of [`deployed`] whose controller models its drive (`use` as given;
/// with `"gain"`, K is synthesized on the augmented model instead of the given PD gain).
fn drive_aware(n: usize, uses: serde_json::Value) -> Prepared {
    let gain = uses
        .as_array()
        .is_some_and(|u| u.iter().any(|x| x == "gain"));
    let mut extra = serde_json::json!({
            "controller": {"period_s": 0.01, "delay_samples": 1,
                           "drive_model": {"time_constant_s": 0.1, "delay_s": 0.015,
                                           "use": uses}},
            "sensors": {
                "speed": {"kind": "noisy", "noise_std_mps": 0.01},
                "position": {"kind": "tachometer", "wheel_diameter_m": 0.84,
                             "pulses_per_rev": 200}
            },
            "actuators": {"max_traction_n": 400000, "max_brake_n": 400000,
                          "rate_n_per_s": 3000000, "time_constant_s": 0.1, "delay_s": 0.01}
    });
    if gain {
        extra["synthesis"] = serde_json::json!({"objective": {"kind": "min_gain", "decay_rate": 2.0, "h1_min": 1e-3}});
    }
    scaled(n, 1.0, 75.0, 600.0, extra)
}

#[test]
fn sampled_instances_are_the_reference_loop_with_a_drive_model() {
    let all = serde_json::json!(["observer", "feedforward"]);
    run_is_the_reference(&drive_aware(3, all.clone()), true);
    run_is_the_reference(&drive_aware(8, all), true);
    let gain = serde_json::json!(["observer", "gain", "feedforward"]);
    let p = drive_aware(3, gain);
    assert_eq!(p.gain().len(), 3 * 3 * 3, "the drive-aware K is n × 3n");
    let outs = run_is_the_reference(&p, true);
    assert!(outs.iter().all(|o| o.diverged_at_s.is_none()));
    run_is_the_reference(&drive_aware(4, serde_json::json!(["gain"])), true);
}

/// The deployed loop with the controller's encoder model (the measured speed, then the
/// speed from the count over 30 ms as well): the fixed-size loops are the reference loop, bit
/// for bit, and the model changes the runs.
#[test]
fn sampled_instances_are_the_reference_loop_with_an_encoder_model() {
    let base = deployed(3, 1.0);
    let plain = base.run(&RunSpec::new(StrategyKind::Tdobc), None);
    for window in [None, Some(0.03)] {
        let em = Some(sim_runner::encoder_model::EncoderModelParams {
            wheel_diameter_m: 0.84,
            pulses_per_rev: 200,
            speed_window_s: window,
        });
        let mut s = base.scenario().clone();
        s.controller.as_mut().unwrap().encoder_model = em.clone();
        let outs = run_is_the_reference(&prepare(&s).unwrap(), true);
        assert!(outs.iter().all(|o| o.diverged_at_s.is_none()));
        assert_ne!(
            serde_json::to_string(&outs[0]).unwrap(),
            serde_json::to_string(&plain).unwrap(),
            "{window:?}"
        );
        let mut s8 = deployed(8, 1.0).scenario().clone();
        s8.controller.as_mut().unwrap().encoder_model = em;
        run_is_the_reference(&prepare(&s8).unwrap(), true);
    }
}

/// A drive model that nothing uses changes nothing, bit for bit; each use changes the run.
#[test]
fn a_drive_model_nobody_uses_changes_nothing() {
    let unused = drive_aware(3, serde_json::json!([]));
    let mut s = unused.scenario().clone();
    s.controller.as_mut().unwrap().drive_model = None;
    let plain = prepare(&s).unwrap();
    for k in StrategyKind::ALL {
        let spec = RunSpec::new(k);
        assert_same_bits(
            &plain.run(&spec, None),
            &unused.run(&spec, None),
            &format!("{k}"),
        );
    }
    let base = plain.run(&RunSpec::new(StrategyKind::Tdobc), None);
    for uses in [
        serde_json::json!(["observer"]),
        serde_json::json!(["feedforward"]),
        serde_json::json!(["gain"]),
    ] {
        let p = drive_aware(3, uses.clone());
        let o = p.run(&RunSpec::new(StrategyKind::Tdobc), None);
        assert_ne!(
            serde_json::to_string(&o).unwrap(),
            serde_json::to_string(&base).unwrap(),
            "{uses}"
        );
    }
}

#[test]
fn sampled_instances_diverge_where_the_reference_loop_does() {
    let outs = run_is_the_reference(&deployed(3, -5.0), true);
    assert!(outs.iter().all(|o| o.diverged_at_s.is_some()));
}

/// Traces: a single run's compiled instance records what the reference loop records, bit for
/// bit (every kept sample, with a stride, and the last one), at n = 3 (the portable right-hand
/// side) and n = 12 (the blocked AVX one on the AVX2 path); and a diverging run (a negative
/// gain) ends its trace, its metrics and its divergence time where the reference loop does.
#[test]
fn instance_traces_are_the_reference_loop_bit_for_bit() {
    for (n, gain_scale) in [(3, 1.0), (12, 1.0), (3, -40.0), (12, -40.0)] {
        let p = scaled(n, gain_scale, 65.0, 500.0, serde_json::json!({}));
        for k in StrategyKind::ALL {
            assert!(p.fixed_instance(k), "n = {n}, {k}: fixed-size instance");
            let spec = RunSpec::new(k);
            let (mut a, mut b) = (TraceRecorder::new(7), TraceRecorder::new(7));
            let out = p.run(&spec, Some(&mut a));
            let what = format!("n = {n}, gain × {gain_scale}, {k}");
            assert_same_bits(&out, &p.run_reference(&spec, Some(&mut b)), &what);
            assert_eq!(out.diverged_at_s.is_some(), gain_scale < 0.0, "{what}");
            let (ta, tb) = (a.take(), b.take());
            assert!(ta.t.len() > 2, "{what}: {} samples kept", ta.t.len());
            // Debug prints every f64 in its shortest round-trip form: equal texts, equal bits.
            assert!(
                format!("{ta:?}") == format!("{tb:?}"),
                "{what}: the traces differ"
            );
        }
    }
}

//! Batched runs (`Prepared::run_batch`, `sim_runner::runner::batch`) against the scalar path
//! (`Prepared::run`): every metric of every lane equal by `to_bits()` (the deployment metrics
//! too), for every strategy, every batched kernel this CPU has, partial batches, ρ overrides, a
//! position-dependent track, noise disturbances, the sampled controller with noisy sensors, an
//! encoder, limits, drive lag and dead time, and runs that diverge (each lane at its own step).
//!
//! Short scenarios (30 s profile at dt = 2 ms) keep this lean; release profile.

use std::sync::OnceLock;

use proptest::prelude::*;
use sim_runner::{BatchKernel, Prepared, RunOutcome, RunSpec, Scenario, StrategyKind, prepare};

/// The paper case on a 30 s, 150 m profile with the disturbance window at 10–15 s, and
/// `disturbance`, `track_extra` and the top-level blocks `blocks` (each with a leading comma)
/// spliced in.
fn scenario(masses: &str, disturbance: &str, track_extra: &str, blocks: &str) -> Scenario {
    let json = format!(
        r#"{{
        "name": "batch-test",
        "train": {{ "masses_kg": {masses}, "davis_a": 2.031, "davis_b": 0.0622,
            "davis_c": 0.00187, "coupler_stiffness": 80000, "spacing_m": 46.6, "g": 9.8 }},
        "track": {{ "curve_length_m": 1000, "curve_angle_rad": 2.0943951, "slope_rad": 0.0087266,
            "tunnel_length_m": 5000 {track_extra} }},
        "profile": {{ "kind": "trapezoid", "distance_m": 150, "duration_s": 30, "accel_mps2": 0.8 }},
        "disturbance": {disturbance},
        "observer": {{ "l_b": 30000, "c": 20000, "delta": 50, "predictor_gain": 20 }},
        "synthesis": {{ "margin": 1e-6, "objective": {{"kind": "two_stage", "decay_rate": 1.0, "h1_min": 1e-3}} }},
        "sim": {{ "dt_s": 0.002, "integrator": "rk4" }} {blocks}
    }}"#
    );
    serde_json::from_str(&json).expect("test scenario parses")
}

const SINE: &str = r#"{ "kind": "paper_sine", "amplitude_n": 5000, "phase_rad": 5,
    "freq_scale": 0.1, "t_on_s": 10, "t_off_s": 15 }"#;
/// Sine plus band-limited noise (per-seed knots) and a step on unit 2.
const NOISY: &str = r#"{ "kind": "sum", "terms": [
    { "kind": "paper_sine", "amplitude_n": 5000, "phase_rad": 5, "freq_scale": 0.1, "t_on_s": 10, "t_off_s": 15 },
    { "kind": "noise", "std_n": 800, "bandwidth_hz": 5 },
    { "kind": "step", "amplitude_n": 2000, "t_on_s": 12, "t_off_s": 20, "units": [2] } ] }"#;
/// A sine so large that the runs blow up (the quadratic drag) within about a second of its
/// onset, each at a step that depends on its draw r.
const HUGE: &str = r#"{ "kind": "paper_sine", "amplitude_n": 1e9, "phase_rad": 0,
    "freq_scale": 10, "t_on_s": 10, "t_off_s": 15 }"#;
const SEGMENTS: &str = r#", "segments": [ { "start_m": 40, "end_m": 90, "slope_rad": 0.02 } ]"#;
/// The deployed loop's sensors, as JSON members: noisy quantised speeds and a biased encoder.
macro_rules! noisy_speed_sensors {
    () => {
        r#""sensors": {
        "speed": { "kind": "noisy", "noise_std_mps": 0.01, "bias_mps": 0.001, "quantum_mps": 0.0005 },
        "position": { "kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200 } }"#
    };
}
/// The deployed loop's drive: traction limits that bind while accelerating, a rate limit, drive
/// lag and dead time.
macro_rules! drive {
    () => {
        r#""actuators": { "max_traction_n": 300000, "max_brake_n": 400000, "rate_n_per_s": 3000000,
        "time_constant_s": 0.1, "delay_s": 0.01 }"#
    };
}
/// The deployed loop: a 10 ms controller with one sample of delay, [`noisy_speed_sensors`] and
/// [`drive`].
const DEPLOYED: &str = concat!(
    r#", "controller": { "period_s": 0.01, "delay_samples": 1 }, "#,
    noisy_speed_sensors!(),
    ", ",
    drive!()
);
/// The deployed loop whose controller models its drive (`controller.drive_model`): per-unit
/// lags, a dead time off the controller's sample grid on unit 2 (a fraction of a period), the
/// observer's input and the feed-forward through the model.
const DRIVE_AWARE: &str = concat!(
    r#", "controller": { "period_s": 0.01, "delay_samples": 1,
        "drive_model": { "time_constant_s": [0.1, 0.12, 0.1], "delay_s": [0.01, 0.014, 0.01],
            "use": ["observer", "feedforward"] } }, "#,
    noisy_speed_sensors!(),
    ", ",
    drive!()
);
/// [`DRIVE_AWARE`] with the drive-aware gain too (`"gain"`: K n × 3n on [X; F] and the
/// predictive law over the common dead time).
const DRIVE_GAIN: &str = concat!(
    r#", "controller": { "period_s": 0.01, "delay_samples": 1,
        "drive_model": { "time_constant_s": [0.1, 0.12, 0.1], "delay_s": 0.01 } }, "#,
    noisy_speed_sensors!(),
    ", ",
    drive!()
);

/// [`DEPLOYED`] whose controller models its position count (`controller.encoder_model`):
/// the position dead-reckoned inside the count's interval.
const ENCODER: &str = concat!(
    r#", "controller": { "period_s": 0.01, "delay_samples": 1,
        "encoder_model": { "wheel_diameter_m": 0.84, "pulses_per_rev": 200 } }, "#,
    noisy_speed_sensors!(),
    ", ",
    drive!()
);
/// The speed a count per period too, which the encoder model replaces by the count over a
/// 50 ms window.
const COUNT_SPEED: &str = concat!(
    r#", "controller": { "period_s": 0.01, "delay_samples": 1,
        "encoder_model": { "wheel_diameter_m": 0.84, "pulses_per_rev": 200,
            "speed_window_s": 0.05 } },
    "sensors": {
        "speed": { "kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200 },
        "position": { "kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200 } }, "#,
    drive!()
);

/// [`scenario`] with the min-gain objective at decay rate 1/s, which the drive-aware LMI
/// solves on this train (two_stage is the template's).
fn drive_gain_scenario() -> Scenario {
    let mut v = serde_json::to_value(scenario(
        "[95800, 95600, 95800]",
        NOISY,
        SEGMENTS,
        DRIVE_GAIN,
    ))
    .expect("serializes");
    v["synthesis"] = serde_json::json!({ "objective":
        { "kind": "min_gain", "decay_rate": 1.0, "h1_min": 1e-3 } });
    serde_json::from_value(v).expect("test scenario parses")
}

/// A 4 ms controller with noisy speeds and a direct drive (no lag, no dead time).
const SENSED: &str = r#", "controller": { "period_s": 0.004 },
    "sensors": { "speed": { "kind": "noisy", "noise_std_mps": 0.02 } }"#;

/// The ATO's speed sensing: a 10 ms controller with one sample of delay, limits, lag and dead
/// time (`ATO_LOOP`), with the odometry estimator (edge-timed encoder and Kalman filter) as the
/// only sensor, or with the edge-timed speed beside the position tachometer.
const ATO_LOOP: &str = r#", "controller": { "period_s": 0.01, "delay_samples": 1 },
    "actuators": { "max_traction_n": 300000, "max_brake_n": 400000, "rate_n_per_s": 3000000,
        "time_constant_s": 0.1, "delay_s": 0.01 }"#;
const ODOMETRY: &str = r#", "sensors": { "odometry": { "wheel_diameter_m": 0.84,
    "pulses_per_rev": 200, "timer_resolution_s": 1e-5 } }"#;
const EDGE_TIMED: &str = r#", "sensors": {
    "speed": { "kind": "edge_timed", "wheel_diameter_m": 0.84, "pulses_per_rev": 200,
        "timer_resolution_s": 1e-6, "timeout_s": 0.5 },
    "position": { "kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200 } }"#;

/// The designs of the property test, prepared once.
fn designs() -> &'static [Prepared] {
    static D: OnceLock<Vec<Prepared>> = OnceLock::new();
    D.get_or_init(|| {
        let m = "[95800, 95600, 95800]";
        [
            scenario(m, SINE, "", ""),
            scenario(m, NOISY, SEGMENTS, ""),
            scenario(m, HUGE, "", ""),
            scenario(m, NOISY, SEGMENTS, DEPLOYED),
            scenario(m, SINE, "", SENSED),
            scenario(m, HUGE, "", DEPLOYED),
            scenario(m, NOISY, SEGMENTS, &format!("{ATO_LOOP}{ODOMETRY}")),
            scenario(m, SINE, "", &format!("{ATO_LOOP}{EDGE_TIMED}")),
            scenario(m, NOISY, SEGMENTS, DRIVE_AWARE),
            drive_gain_scenario(),
            scenario(m, NOISY, SEGMENTS, ENCODER),
            scenario(m, SINE, "", COUNT_SPEED),
        ]
        .iter()
        .map(|s| prepare(s).expect("test design prepares"))
        .collect()
    })
}

/// Every metric and the divergence time, as bits (serde_json would print NaN as null).
fn bits(o: &RunOutcome) -> Vec<u64> {
    let m = &o.metrics;
    let mut v = vec![
        m.position_m.mpe,
        m.position_m.mne,
        m.position_m.mae,
        m.speed_mps.mpe,
        m.speed_mps.mne,
        m.speed_mps.mae,
        m.coupler_m.min,
        m.coupler_m.max,
        m.estimation_n.mae,
        m.estimation_n.max_abs,
        m.energy_kwh,
        m.recovery_time_s.unwrap_or(-1.0),
        m.samples as f64,
        o.diverged_at_s.unwrap_or(-1.0),
    ];
    for u in &m.per_unit {
        v.extend([
            u.position_m.mpe,
            u.position_m.mne,
            u.position_m.mae,
            u.speed_mps.mpe,
            u.speed_mps.mne,
            u.speed_mps.mae,
            u.estimation_n.mae,
            u.estimation_n.max_abs,
            u.recovery_time_s.unwrap_or(-1.0),
        ]);
        if let Some(c) = u.coupler_m {
            v.extend([c.min, c.max]);
        }
    }
    let deployments =
        std::iter::once(&m.deployment).chain(m.per_unit.iter().map(|u| &u.deployment));
    for d in deployments.flatten() {
        v.extend([
            d.stop_error_m,
            d.stop_error_end_m.unwrap_or(-1.0),
            d.saturated_s,
            d.jerk_mps3.rms,
            d.jerk_mps3.max,
            d.effort_rms_n,
        ]);
    }
    let mut b: Vec<u64> = v.into_iter().map(f64::to_bits).collect();
    b.push(m.recovery_time_s.is_some() as u64);
    b.push(m.deployment.is_some() as u64);
    b
}

/// Batched (auto and every kernel of this CPU within the design's instruction set, `URT_ISA`)
/// against scalar, run by run; returns the scalar outcomes.
fn check(p: &Prepared, specs: &[RunSpec]) -> Vec<RunOutcome> {
    let scalar: Vec<RunOutcome> = specs.iter().map(|s| p.run(s, None)).collect();
    let want: Vec<Vec<u64>> = scalar.iter().map(bits).collect();
    let mut kernels: Vec<Option<BatchKernel>> = vec![None];
    kernels.extend(
        BatchKernel::ALL
            .into_iter()
            .filter(|k| k.supported() && k.isa() <= p.isa())
            .map(Some),
    );
    for k in kernels {
        let got = match k {
            None => p.run_batch(specs),
            Some(k) => p.run_batch_with(specs, k).expect("batched"),
        };
        assert_eq!(got.len(), specs.len());
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(&bits(g), w, "kernel {k:?}, run {i} ({:?})", specs[i]);
        }
    }
    scalar
}

fn specs(strategy: StrategyKind, seeds: &[u64], rho: Option<Vec<f64>>) -> Vec<RunSpec> {
    seeds
        .iter()
        .map(|&s| RunSpec {
            strategy,
            seed: Some(s),
            rho: rho.clone(),
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random seeds (1–11 runs: full and partial batches), strategies, designs and
    /// ρ overrides.
    #[test]
    fn batched_equals_scalar(
        design in 0usize..12,
        strategy in 0usize..4,
        first in 0u64..1_000_000,
        count in 1usize..12,
        rho in proptest::option::of(proptest::collection::vec(0.3f64..=1.0, 3)),
    ) {
        let p = &designs()[design];
        let seeds: Vec<u64> = (0..count as u64).map(|k| first + 7919 * k).collect();
        check(p, &specs(StrategyKind::ALL[strategy], &seeds, rho));
    }
}

/// Every strategy on the diverging designs (continuous and sampled): every run diverges, not
/// all at the same step, and each lane stops exactly where its scalar run does.
#[test]
fn diverging_lanes_stop_at_their_own_step() {
    let seeds: Vec<u64> = (0..9).collect();
    for (p, s) in [2, 5]
        .into_iter()
        .flat_map(|d| StrategyKind::ALL.map(|s| (&designs()[d], s)))
    {
        let scalar = check(p, &specs(s, &seeds, None));
        let times: Vec<f64> = scalar
            .iter()
            .map(|o| o.diverged_at_s.expect("diverges"))
            .collect();
        assert!(
            times.iter().any(|&t| t != times[0]),
            "{s}: every run diverged at {} s; the test wants lanes that stop at different steps",
            times[0]
        );
    }
}

/// A batch mixing strategies and ρ overrides is split where they change; the seedless run
/// (the scenario's own r) batches too.
#[test]
fn mixed_specs_split_into_batches() {
    let p = &designs()[0];
    let mut all = specs(StrategyKind::Tdobc, &[1, 2, 3], None);
    all.push(RunSpec::new(StrategyKind::Tdobc));
    all.extend(specs(
        StrategyKind::IdobcCausal,
        &[4, 5],
        Some(vec![1.0, 0.5, 0.9]),
    ));
    all.extend(specs(StrategyKind::IdobcCausal, &[6], None));
    all.extend(specs(
        StrategyKind::IdobcOracle,
        &[7, 8, 9, 10, 11, 12, 13, 14, 15],
        None,
    ));
    check(p, &all);
}

/// Every unit count with a batched kernel, every strategy, a partial batch; the continuous
/// and the sampled loop.
#[test]
fn every_batched_unit_count() {
    for n in [2usize, 3, 4, 6, 8, 12] {
        let masses = format!("[{}]", vec!["95800"; n].join(", "));
        for blocks in ["", DEPLOYED] {
            let p = prepare(&scenario(&masses, SINE, "", blocks)).expect("prepares");
            assert_eq!(
                p.batch_kernel().is_ok(),
                BatchKernel::detect().is_some(),
                "n = {n}"
            );
            for s in StrategyKind::ALL {
                check(&p, &specs(s, &[3, 14, 15, 92, 65], None));
            }
        }
    }
}

/// The sampled designs' runs use their blocks: the limiter binds on the deployed design, and
/// the sensor noise makes runs with different seeds differ (so the lanes are really different
/// runs).
#[test]
fn sampled_designs_exercise_their_blocks() {
    let p = &designs()[3];
    let out = check(p, &specs(StrategyKind::IdobcCausal, &[1, 2], None));
    let dep = out[0]
        .metrics
        .deployment
        .as_ref()
        .expect("deployment metrics");
    assert!(dep.saturated_s > 0.0, "the traction limit binds");
    assert_ne!(bits(&out[0]), bits(&out[1]), "seeds give different runs");
    assert!(out.iter().all(|o| o.diverged_at_s.is_none()));
}

/// The ATO speed sensors (odometry estimator; edge-timed speed): every strategy batches, bit
/// for bit the scalar runs, and the runs really are sampled through them (they differ from the
/// same loop with ideal sensors).
#[test]
fn ato_sensor_designs_batch_bit_identically() {
    let m = "[95800, 95600, 95800]";
    let ideal = [
        prepare(&scenario(m, NOISY, SEGMENTS, ATO_LOOP)).expect("prepares"),
        prepare(&scenario(m, SINE, "", ATO_LOOP)).expect("prepares"),
    ];
    for (d, q) in [6, 7].into_iter().zip(&ideal) {
        let p = &designs()[d];
        assert_eq!(p.batch_kernel().is_ok(), BatchKernel::detect().is_some());
        let rho = Some(vec![1.0, 0.8, 0.9]);
        for s in StrategyKind::ALL {
            let out = check(p, &specs(s, &[3, 14, 15, 92, 65], rho.clone()));
            assert!(
                out.iter().all(|o| o.diverged_at_s.is_none()),
                "design {d}, {s}"
            );
            let base = q.run(&specs(s, &[3], rho.clone())[0], None);
            assert_ne!(
                bits(&out[0]),
                bits(&base),
                "design {d}, {s}: the sensors act"
            );
        }
    }
}

/// The design with a drive model: every strategy batched bit for bit, the model changes the
/// runs (against the same design without it), and the limiter still binds.
#[test]
fn drive_model_runs_batch_bit_for_bit() {
    let p = &designs()[8];
    let plain = &designs()[3];
    for s in StrategyKind::ALL {
        let out = check(p, &specs(s, &[1, 2, 3, 4, 5], None));
        let without = plain.run(&specs(s, &[1], None)[0], None);
        assert_ne!(
            bits(&out[0]),
            bits(&without),
            "{s}: the drive model is used"
        );
        assert!(out.iter().all(|o| o.diverged_at_s.is_none()), "{s}");
    }
}

/// The design with the drive-aware gain: every strategy batched bit for bit, K is n × 3n, and
/// the gain changes the runs (against the same drive model without `"gain"`).
#[test]
fn drive_gain_runs_batch_bit_for_bit() {
    let p = &designs()[9];
    assert_eq!(p.gain().len(), 27, "K is n × 3n");
    let d = p.synthesis().drive.as_ref().expect("drive-aware synthesis");
    assert!(d.sampled_loop_spectral_radius < 1.0);
    let without = &designs()[8];
    for s in StrategyKind::ALL {
        let out = check(p, &specs(s, &[1, 2, 3, 4, 5], None));
        assert_ne!(
            bits(&out[0]),
            bits(&without.run(&specs(s, &[1], None)[0], None)),
            "{s}: the gain is used"
        );
        assert!(out.iter().all(|o| o.diverged_at_s.is_none()), "{s}");
    }
    // A ρ override (the law is the prepared one, ρ̂ follows ρ in the observer and eq. 20).
    check(
        p,
        &specs(
            StrategyKind::IdobcCausal,
            &[3, 4, 5],
            Some(vec![1.0, 0.8, 0.6]),
        ),
    );
}

/// The designs with an encoder model (the position dead-reckoned inside the count; the speed
/// from the count over a window too): every strategy batched bit for bit, and the model
/// changes the runs (against [`DEPLOYED`], the same loop without it).
#[test]
fn encoder_model_runs_batch_bit_for_bit() {
    let plain = &designs()[3];
    for d in [10, 11] {
        let p = &designs()[d];
        for s in StrategyKind::ALL {
            let out = check(p, &specs(s, &[1, 2, 3, 4, 5], Some(vec![1.0, 0.8, 0.9])));
            assert!(out.iter().all(|o| o.diverged_at_s.is_none()), "{d}, {s}");
            if d == 10 {
                assert_ne!(
                    bits(&out[0]),
                    bits(&plain.run(&specs(s, &[1], Some(vec![1.0, 0.8, 0.9]))[0], None)),
                    "{s}: the encoder model is used"
                );
            }
        }
    }
}

/// A real sweep (two fault vectors, every strategy, 7 seeds: partial batches) batched on 2
/// threads and on the scalar path on 1 thread, for the continuous and the sampled loop:
/// byte-identical `summary.json`, and the same journal lines once sorted.
#[test]
fn batched_and_scalar_sweeps_write_the_same_bytes() {
    use sim_runner::sweep::{self, NoProgress, Shard, SweepConfig, run_sweep};
    for design in [1, 3] {
        let base = designs()[design].clone();
        let rho = vec![base.scenario().rho(), vec![1.0, 0.7, 0.9]];
        let prepared = sweep::prepare_fault_vectors(&base, &rho, 2)
            .unwrap()
            .unwrap();
        let strategies = StrategyKind::ALL.to_vec();
        let mut out = Vec::new();
        for (batched, threads) in [(true, 2), (false, 1)] {
            let dir = std::env::temp_dir().join(format!(
                "urt-batch-sweep-{}-{design}-{batched}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            let config = SweepConfig {
                scenario: sweep::scenario_id(base.scenario()),
                seeds: 7,
                rho: rho.clone(),
                params: Vec::new(),
                strategies: sweep::strategy_names(&strategies),
                shard: Shard::WHOLE,
                threads,
                out: dir.clone(),
            };
            let run = sweep::simulate(&prepared, &strategies).batched(batched);
            let done = run_sweep(&config, &run, &NoProgress).unwrap();
            assert_eq!(done.ran, 56);
            let summary = std::fs::read(dir.join(sweep::SUMMARY)).unwrap();
            let mut lines: Vec<String> = std::fs::read_to_string(dir.join(sweep::RUNS))
                .unwrap()
                .lines()
                .map(str::to_owned)
                .collect();
            lines.sort();
            out.push((summary, lines));
            std::fs::remove_dir_all(&dir).unwrap();
        }
        assert_eq!(out[0].0, out[1].0, "design {design}");
        assert_eq!(out[0].1, out[1].1, "design {design}");
    }
}

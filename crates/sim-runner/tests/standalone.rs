//! The sampled controller stepped from outside (`SampledController`, what the FMU runs) gives a
//! recorded run's commands and estimates bit for bit when fed that run's measurements.

use sim_runner::{
    Prepared, RunSpec, SampledController, Scenario, SimError, StrategyKind, TraceRecorder, prepare,
};

fn scenario(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(std::path::Path::new(&path)).unwrap()
}

/// Feeds a recorded run's measurements to a fresh controller; returns the number of samples.
fn replay(p: &Prepared, k: StrategyKind) -> usize {
    let mut rec = TraceRecorder::new(1_000_000).with_controller_samples();
    let out = p.run(&RunSpec::new(k), Some(&mut rec));
    assert_eq!(out.diverged_at_s, None);
    let rec = rec.take().controller.expect("controller samples recorded");
    let mut ctl = SampledController::new(p, k).unwrap();
    let n = ctl.n();
    assert_eq!(n, p.scenario().n());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut limited = 0;
    for (s, &t) in rec.t.iter().enumerate() {
        assert_eq!(ctl.time_of(s).to_bits(), t.to_bits(), "{k}: t_{s}");
        let row = s * n..(s + 1) * n;
        ctl.sample(&rec.x_m[row.clone()], &rec.v_m[row.clone()]);
        assert_eq!(
            bits(ctl.command()),
            bits(&rec.u[row.clone()]),
            "{k}: u at t = {t}"
        );
        assert_eq!(
            bits(ctl.d_hat()),
            bits(&rec.d_hat[row]),
            "{k}: d̂ at t = {t}"
        );
        limited += ctl.saturated().iter().filter(|&&b| b).count();
        ctl.advance();
    }
    assert!(limited > 0, "{k}: the limiter acts somewhere in the run");
    rec.t.len()
}

#[test]
fn metro_b6_commands_are_the_runs_bit_for_bit() {
    let p = prepare(&scenario("metro-b6.json")).unwrap();
    let samples = (p.steps() / p.scenario().period_steps() + 1) as usize;
    for k in [
        StrategyKind::Tdobc,
        StrategyKind::IdobcCausal,
        StrategyKind::IdobcRobust,
    ] {
        assert_eq!(replay(&p, k), samples);
    }
}

/// The shipped metro-b6-drive-aware: the drive model in the observer (w_m from F̂), the gain
/// (robust over an interval of τ̂) and the feed-forward; the replay gives the run's commands and
/// estimates bit for bit.
#[test]
fn metro_b6_drive_aware_commands_are_the_runs_bit_for_bit() {
    let s = scenario("metro-b6-drive-aware.json");
    let uses = s
        .controller
        .as_ref()
        .and_then(|c| c.drive_model.as_ref())
        .expect("a drive model")
        .uses();
    assert!(uses.observer && uses.feedforward && uses.gain, "{uses:?}");
    let p = prepare(&s).unwrap();
    let samples = (p.steps() / p.scenario().period_steps() + 1) as usize;
    for k in [
        StrategyKind::Tdobc,
        StrategyKind::IdobcCausal,
        StrategyKind::IdobcRobust,
    ] {
        assert_eq!(replay(&p, k), samples);
    }
}

/// The drive model matters to the replay: metro-b6's recorded measurements fed to the
/// drive-aware controller give other commands (so the bit-for-bit replay above is not the
/// drive-blind controller's by accident).
#[test]
fn the_drive_model_changes_the_commands() {
    let blind = prepare(&scenario("metro-b6.json")).unwrap();
    let aware = prepare(&scenario("metro-b6-drive-aware.json")).unwrap();
    let k = StrategyKind::IdobcRobust;
    let mut rec = TraceRecorder::new(1_000_000).with_controller_samples();
    blind.run(&RunSpec::new(k), Some(&mut rec));
    let rec = rec.take().controller.expect("controller samples recorded");
    let (mut a, mut b) = (
        SampledController::new(&blind, k).unwrap(),
        SampledController::new(&aware, k).unwrap(),
    );
    let n = a.n();
    let mut differ = 0;
    for s in 0..rec.t.len() {
        let row = s * n..(s + 1) * n;
        a.sample(&rec.x_m[row.clone()], &rec.v_m[row.clone()]);
        b.sample(&rec.x_m[row.clone()], &rec.v_m[row]);
        differ += (a.command() != b.command()) as usize;
        a.advance();
        b.advance();
    }
    assert!(
        differ > rec.t.len() / 2,
        "{differ} of {} samples differ",
        rec.t.len()
    );
}

/// metro-b6-drive-aware with the drive model in the observer and the feed-forward only (the
/// drive-blind K of n × 2n).
fn drive_no_gain_scenario() -> Scenario {
    let path = format!(
        "{}/../../scenarios/metro-b6-drive-aware.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["controller"]["drive_model"]["use"] = serde_json::json!(["observer", "feedforward"]);
    let dm = v["controller"]["drive_model"].as_object_mut().unwrap();
    dm.remove("robust_time_constant_s");
    v.as_object_mut().unwrap().remove("synthesis");
    Scenario::from_json_str(&v.to_string()).unwrap()
}

/// Without the gain (observer input and feed-forward only): bit for bit too.
#[test]
fn metro_b6_drive_no_gain_commands_are_the_runs_bit_for_bit() {
    let p = prepare(&drive_no_gain_scenario()).unwrap();
    assert_eq!(p.gain().len(), 3 * 2 * 3, "K is n × 2n");
    let samples = (p.steps() / p.scenario().period_steps() + 1) as usize;
    for k in [
        StrategyKind::Tdobc,
        StrategyKind::IdobcCausal,
        StrategyKind::IdobcRobust,
    ] {
        assert_eq!(replay(&p, k), samples);
    }
}

#[test]
fn a_snapshot_taken_before_a_sample_gives_it_again() {
    let p = prepare(&scenario("metro-b6.json")).unwrap();
    let mut a = SampledController::new(&p, StrategyKind::IdobcRobust).unwrap();
    let (x, v) = (vec![0.0, -39.0, -78.0], vec![0.0; 3]);
    a.sample(&x, &v);
    a.advance();
    let mut b = a.clone();
    a.sample(&[0.1, -38.9, -77.9], &[0.2, 0.2, 0.2]);
    let first = a.command().to_vec();
    b.sample(&[0.1, -38.9, -77.9], &[0.2, 0.2, 0.2]);
    assert_eq!(b.command(), &first[..]);
}

#[test]
fn no_controller_block_or_the_oracle_is_refused() {
    let p = prepare(&scenario("paper.json")).unwrap();
    let e = SampledController::new(&p, StrategyKind::IdobcCausal).err();
    assert!(
        matches!(&e, Some(SimError::Invalid { field, .. }) if field == "controller"),
        "{e:?}"
    );
    let p = prepare(&scenario("metro-b6.json")).unwrap();
    let e = SampledController::new(&p, StrategyKind::IdobcOracle).err();
    assert!(
        matches!(&e, Some(SimError::Invalid { field, .. }) if field == "strategy"),
        "{e:?}"
    );
}

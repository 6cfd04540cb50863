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

//! The paper case (docs/reproduction.md#paper-case; issue 5 "What the paper case must show"), run with the documented
//! defaults exactly as `scenarios/paper.json` states them. Nothing here is tuned; a claim that
//! does not hold is `#[ignore]`d with the reason, and `docs/reproduction.md` explains it.

use std::sync::OnceLock;

use sim_runner::report::{PAPER_TABLE3, Report, paper_comparison, paper_row, run_report};
use sim_runner::{Scenario, StrategyKind, prepare};

fn paper() -> &'static Report {
    static R: OnceLock<Report> = OnceLock::new();
    R.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
        let s = Scenario::load(path.as_ref()).unwrap();
        let p = prepare(&s).unwrap();
        let (r, _) = run_report(&p, false).unwrap();
        eprintln!("{}", paper_comparison(&r));
        r
    })
}

fn mae(k: StrategyKind) -> f64 {
    paper()
        .strategies
        .get(k)
        .expect("every strategy ran")
        .metrics
        .position_m
        .mae
}

#[test]
fn every_strategy_runs_to_the_end() {
    for k in StrategyKind::ALL {
        let r = paper().strategies.get(k).expect("every strategy ran");
        assert!(r.diverged_at_s.is_none(), "{k}");
        assert_eq!(r.metrics.samples, 150_001, "{k}");
    }
}

#[test]
fn position_error_within_30_cm() {
    for k in StrategyKind::ALL {
        let m = paper()
            .strategies
            .get(k)
            .expect("every strategy ran")
            .metrics
            .position_m;
        assert!(m.mpe <= 0.3 && m.mne >= -0.3, "{k}: {m:?}");
    }
}

#[test]
fn coupler_deformation_within_1_cm() {
    for k in StrategyKind::ALL {
        let c = paper()
            .strategies
            .get(k)
            .expect("every strategy ran")
            .metrics
            .coupler_m;
        assert!(c.max <= 0.01 && c.min >= -0.01, "{k}: {c:?}");
    }
}

#[test]
fn idobc_position_mae_at_most_a_fifth_of_tdobc() {
    let t = mae(StrategyKind::Tdobc);
    for k in [StrategyKind::IdobcOracle, StrategyKind::IdobcCausal] {
        assert!(mae(k) <= t / 5.0, "{k}: {} vs TDOBC {t}", mae(k));
    }
}

#[test]
fn causal_idobc_within_1_5x_of_the_oracle() {
    let (c, o) = (
        mae(StrategyKind::IdobcCausal),
        mae(StrategyKind::IdobcOracle),
    );
    assert!(c <= 1.5 * o, "causal {c} vs oracle {o}");
}

#[test]
fn idobc_recovers_faster_than_tdobc() {
    // Recovery on max_i |x̃_i| into the ±0.1 mm band within the disturbance window (docs):
    // TDOBC does not get back into the band before the disturbance ends (None).
    let rec = |k| {
        paper()
            .strategies
            .get(k)
            .expect("every strategy ran")
            .metrics
            .recovery_time_s
    };
    let t = rec(StrategyKind::Tdobc).unwrap_or(f64::INFINITY);
    for k in [StrategyKind::IdobcOracle, StrategyKind::IdobcCausal] {
        let r = rec(k).expect("IDOBC recovers inside the window");
        assert!(2.0 * r <= t, "{k}: {r} s vs TDOBC {t} s");
    }
}

#[test]
#[ignore = "fails with the documented defaults: position MAE is 7-8x the paper's Table 3 for both \
            strategies (the unknown 8.8 kN track resistance at start-up and the min-gain K); \
            see docs/reproduction.md"]
fn position_mae_within_3x_of_table_3() {
    for k in StrategyKind::ALL {
        let paper_mae = paper_row(k, &PAPER_TABLE3)[2];
        let ratio = mae(k) / paper_mae;
        assert!(
            (1.0 / 3.0..=3.0).contains(&ratio),
            "{k}: ours {} paper {paper_mae} ratio {ratio}",
            mae(k)
        );
    }
}

//! The paper case (spec 8, issue 5 "What the paper case must show"), with the spec's defaults.

use std::sync::OnceLock;

use sim_runner::report::{PAPER_TABLE3, Report, paper_comparison, run_report};
use sim_runner::{Scenario, StrategyKind, prepare};

fn paper() -> &'static Report {
    static R: OnceLock<Report> = OnceLock::new();
    R.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
        let s = Scenario::load(path.as_ref()).unwrap();
        let p = prepare(&s).unwrap();
        let (r, _) = run_report(&p, false).unwrap();
        eprintln!("{}", paper_comparison(&r));
        eprintln!("K = {:?}", p.synthesis().K);
        r
    })
}

#[test]
fn prints() {
    let r = paper();
    for k in StrategyKind::ALL {
        assert!(r.strategies.get(k).diverged_at_s.is_none());
    }
    let _ = PAPER_TABLE3;
}

//! report.json (docs/report.md#report-json) and the comparison with the paper's Tables 3 and 4;
//! [`crate::output::outputs`] writes them.

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::scenario::Scenario;
use crate::metrics::Metrics;
use crate::metrics::trace::{TraceRecorder, Traces};
use crate::runner::{Prepared, RunSpec, SimError, StrategyKind, SynthesisReport};

/// One strategy's entry of `"strategies"`: the metrics (flattened, report.json names of docs/report.md#report-json) and the
/// divergence time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrategyReport {
    /// Metrics of the run.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Some(t) when the run diverged at t.
    pub diverged_at_s: Option<f64>,
}

/// `"strategies"`: one entry per observer that was run (all four unless `xtask run
/// --strategies` chose fewer; an absent one is left out of report.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Strategies {
    /// Traditional DOBC.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tdobc: Option<StrategyReport>,
    /// IDOBC with the truth's e (oracle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idobc_oracle: Option<StrategyReport>,
    /// Realizable IDOBC.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idobc_causal: Option<StrategyReport>,
    /// Realizable IDOBC for noisy measurements.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idobc_robust: Option<StrategyReport>,
}

impl Strategies {
    /// The entry of `kind`, None when it was not run.
    pub fn get(&self, kind: StrategyKind) -> Option<&StrategyReport> {
        match kind {
            StrategyKind::Tdobc => self.tdobc.as_ref(),
            StrategyKind::IdobcOracle => self.idobc_oracle.as_ref(),
            StrategyKind::IdobcCausal => self.idobc_causal.as_ref(),
            StrategyKind::IdobcRobust => self.idobc_robust.as_ref(),
        }
    }

    /// The strategies that were run with their entries, in the order of [`StrategyKind::ALL`].
    pub fn iter(&self) -> impl Iterator<Item = (StrategyKind, &StrategyReport)> {
        StrategyKind::ALL
            .into_iter()
            .filter_map(|k| self.get(k).map(|r| (k, r)))
    }
}

/// report.json (docs/report.md#report-json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The scenario as run (defaults filled in).
    pub scenario: Scenario,
    /// Per-strategy results.
    pub strategies: Strategies,
    /// The gain and its certificate.
    pub synthesis: SynthesisReport,
}

/// Runs every strategy of a prepared scenario (in parallel; results do not depend on the
/// thread count) with the scenario's own disturbance (no seed).
pub fn run_report(prepared: &Prepared, traces: bool) -> Result<(Report, Option<Traces>), SimError> {
    run_report_for(prepared, &StrategyKind::ALL, traces)
}

/// [`run_report`] for the given strategies only; they run, and appear in the report and the
/// traces, in the order of [`StrategyKind::ALL`] whatever the order given. Each strategy's
/// results are those of the run of all four, bit for bit.
pub fn run_report_for(
    prepared: &Prepared,
    strategies: &[StrategyKind],
    traces: bool,
) -> Result<(Report, Option<Traces>), SimError> {
    let stride = prepared.scenario().sim.trace_stride;
    let kinds: Vec<StrategyKind> = StrategyKind::ALL
        .into_iter()
        .filter(|k| strategies.contains(k))
        .collect();
    let results: Vec<_> = kinds
        .par_iter()
        .map(|&k| {
            let mut rec = traces.then(|| TraceRecorder::new(stride));
            let out = prepared.run(&RunSpec::new(k), rec.as_mut());
            (k, out, rec.map(|mut r| r.take()))
        })
        .collect();
    let mut strategies = Strategies {
        tdobc: None,
        idobc_oracle: None,
        idobc_causal: None,
        idobc_robust: None,
    };
    let mut runs = Vec::new();
    for (k, out, tr) in results {
        runs.extend(tr);
        let entry = Some(StrategyReport {
            metrics: out.metrics,
            diverged_at_s: out.diverged_at_s,
        });
        match k {
            StrategyKind::Tdobc => strategies.tdobc = entry,
            StrategyKind::IdobcOracle => strategies.idobc_oracle = entry,
            StrategyKind::IdobcCausal => strategies.idobc_causal = entry,
            StrategyKind::IdobcRobust => strategies.idobc_robust = entry,
        }
    }
    let report = Report {
        scenario: prepared.scenario().clone(),
        strategies,
        synthesis: prepared.synthesis().clone(),
    };
    Ok((report, traces.then_some(Traces { runs })))
}

/// The paper's Table 3 (position error \[m\]) and Table 4 (speed error \[m/s\]): (MPE, MNE, MAE)
/// of IDOBC and TDOBC (docs/reproduction.md#paper-case).
pub const PAPER_TABLE3: [(&str, [f64; 3]); 2] = [
    ("IDOBC", [2.7326e-4, -7.8091e-4, 2.1734e-5]),
    ("TDOBC", [4.5e-3, -9.5e-3, 4.3076e-4]),
];
/// See [`PAPER_TABLE3`].
pub const PAPER_TABLE4: [(&str, [f64; 3]); 2] = [
    ("IDOBC", [0.0018, -0.0035, 6.8497e-6]),
    ("TDOBC", [0.0042, -0.006, 8.9933e-5]),
];

/// The paper's row a strategy is compared with (both IDOBC variants with the paper's IDOBC).
pub fn paper_row(kind: StrategyKind, table: &[(&str, [f64; 3]); 2]) -> [f64; 3] {
    match kind {
        StrategyKind::Tdobc => table[1].1,
        _ => table[0].1,
    }
}

/// Tables 3 and 4 side by side with the paper's numbers and the ratios ours/paper (Markdown).
pub fn paper_comparison(report: &Report) -> String {
    let mut s = String::new();
    let tables = [
        ("Table 3: position error x̃ [m]", &PAPER_TABLE3, true),
        ("Table 4: speed error ṽ [m/s]", &PAPER_TABLE4, false),
    ];
    for (title, table, position) in tables {
        let _ = writeln!(s, "{title}\n");
        let _ = writeln!(
            s,
            "| strategy | MPE ours | MPE paper | ratio | MNE ours | MNE paper | ratio | MAE ours | MAE paper | ratio |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for (k, r) in report.strategies.iter() {
            let m = &r.metrics;
            let e = if position { m.position_m } else { m.speed_mps };
            let ours = [e.mpe, e.mne, e.mae];
            let paper = paper_row(k, table);
            let _ = write!(s, "| {} ", k.as_str());
            for j in 0..3 {
                let _ = write!(
                    s,
                    "| {:.4e} | {:.4e} | {:.3} ",
                    ours[j],
                    paper[j],
                    ours[j] / paper[j]
                );
            }
            let _ = writeln!(s, "|");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "Other metrics\n");
    let _ = writeln!(
        s,
        "| strategy | coupler min [m] | coupler max [m] | e MAE [N] | e max abs [N] | energy [kWh] | recovery [s] | diverged at [s] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (k, r) in report.strategies.iter() {
        let m = &r.metrics;
        let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
        let _ = writeln!(
            s,
            "| {} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.3} | {} | {} |",
            k.as_str(),
            m.coupler_m.min,
            m.coupler_m.max,
            m.estimation_n.mae,
            m.estimation_n.max_abs,
            m.energy_kwh,
            opt(m.recovery_time_s),
            opt(r.diverged_at_s)
        );
    }
    s
}

//! report.json (docs/report.md#report-json), the comparison with the paper's Tables 3 and 4, and writing every
//! output of a scenario run atomically.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;
use crate::runner::{Prepared, RunSpec, SimError, StrategyKind, SynthesisReport};
use crate::scenario::Scenario;
use crate::trace::{TraceRecorder, Traces};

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

/// `"strategies"`: one entry per observer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Strategies {
    /// Traditional DOBC.
    pub tdobc: StrategyReport,
    /// IDOBC with the truth's e (oracle).
    pub idobc_oracle: StrategyReport,
    /// Realizable IDOBC.
    pub idobc_causal: StrategyReport,
    /// Realizable IDOBC for noisy measurements.
    pub idobc_robust: StrategyReport,
}

impl Strategies {
    /// The entry of `kind`.
    pub fn get(&self, kind: StrategyKind) -> &StrategyReport {
        match kind {
            StrategyKind::Tdobc => &self.tdobc,
            StrategyKind::IdobcOracle => &self.idobc_oracle,
            StrategyKind::IdobcCausal => &self.idobc_causal,
            StrategyKind::IdobcRobust => &self.idobc_robust,
        }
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

/// Runs the three strategies of a prepared scenario (in parallel; results do not depend on
/// the thread count) with the scenario's own disturbance (no seed).
pub fn run_report(prepared: &Prepared, traces: bool) -> Result<(Report, Option<Traces>), SimError> {
    let stride = prepared.scenario().sim.trace_stride;
    let results: Vec<_> = StrategyKind::ALL
        .par_iter()
        .map(|&k| {
            let mut rec = traces.then(|| TraceRecorder::new(stride));
            let out = prepared.run(&RunSpec::new(k), rec.as_mut());
            (out, rec.map(|mut r| r.take()))
        })
        .collect();
    let mut it = results.into_iter();
    let mut runs = Vec::new();
    let mut next = || {
        let (out, tr) = it.next().expect("one result per strategy");
        runs.extend(tr);
        StrategyReport {
            metrics: out.metrics,
            diverged_at_s: out.diverged_at_s,
        }
    };
    let strategies = Strategies {
        tdobc: next(),
        idobc_oracle: next(),
        idobc_causal: next(),
        idobc_robust: next(),
    };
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
        for k in StrategyKind::ALL {
            let m = &report.strategies.get(k).metrics;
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
    for k in StrategyKind::ALL {
        let r = report.strategies.get(k);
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

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SimError + '_ {
    move |source| SimError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Writes `report.json`, `traces.csv` (when `traces` is given) and, when `plots` (they need
/// the traces), the SVG figures and `index.html`, one page holding the tables, the synthesis
/// summary, every figure and the scenario (see [`crate::report_page`]) into `dir`, creating
/// it. Every file is rendered in memory first, written to a temporary name and renamed, so a
/// failure leaves no half-written output.
pub fn write_outputs(
    dir: &Path,
    report: &Report,
    traces: Option<&Traces>,
    plots: bool,
) -> Result<(), SimError> {
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let json = serde_json::to_vec_pretty(report).map_err(|e| SimError::Io {
        path: dir.join("report.json"),
        source: e.into(),
    })?;
    files.push(("report.json".into(), json));
    if let Some(tr) = traces {
        let mut csv = Vec::new();
        tr.write_csv(&mut csv)
            .map_err(io_err(&dir.join("traces.csv")))?;
        files.push(("traces.csv".into(), csv));
    }
    if plots {
        let Some(tr) = traces else {
            return Err(SimError::Invalid {
                field: "plots".into(),
                value: "true".into(),
                expected: "traces to plot (run with traces)".into(),
            });
        };
        let figures = crate::plot::captioned_figures(tr);
        let page = crate::report_page::index_html(report, &figures);
        for f in figures {
            files.push((f.file, f.svg.into_bytes()));
        }
        files.push(("index.html".into(), page.into_bytes()));
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
    for (name, bytes) in &files {
        let tmp = dir.join(format!(".{name}.tmp"));
        if let Err(e) = std::fs::write(&tmp, bytes) {
            for (t, _) in &temps {
                let _ = std::fs::remove_file(t);
            }
            let _ = std::fs::remove_file(&tmp);
            return Err(io_err(&tmp)(e));
        }
        temps.push((tmp, dir.join(name)));
    }
    for (tmp, dst) in &temps {
        std::fs::rename(tmp, dst).map_err(io_err(dst))?;
    }
    Ok(())
}

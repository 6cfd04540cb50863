//! Writing a run's outputs: `report.json`, `traces.csv`, the figures and the run page, all or
//! nothing ([`write_outputs`]).

use std::path::{Path, PathBuf};

use crate::metrics::trace::Traces;
use crate::output::report::Report;
use crate::runner::SimError;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SimError + '_ {
    move |source| SimError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Writes `report.json`, `traces.csv` (when `traces` is given) and, when `plots` (they need
/// the traces), the SVG figures and `index.html`, one page holding the tables, the synthesis
/// summary, every figure and the scenario (see [`crate::output::report_page`]) into `dir`, creating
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
        let figures = crate::output::plot::run_figures(tr, &report.scenario);
        let page = crate::output::report_page::index_html(report, &figures);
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

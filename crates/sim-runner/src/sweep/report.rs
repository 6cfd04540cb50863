//! `sweep-report`: pictures and tables of a finished (or partial) sweep directory.
//!
//! Writes, beside the sweep's files (or into another directory):
//! - `metric-vs-<param>.svg` for each swept parameter (and `metric-vs-rho.svg` with several fault
//!   vectors): the metric against the parameter, per strategy, the median as a line and p5–p95 as
//!   a band, pooling the runs of every point with that value (the other parameters and the seeds
//!   vary inside the band);
//! - `boxplots.svg`: the distribution over seeds per strategy and point (× fault vector);
//! - `runs.csv`: one row per run (index order) with its seed, point, fault vector, strategy,
//!   divergence time and every metric as a flattened column;
//! - `index.html`: a self-contained page with the figures inline, a table of the metric per
//!   point and strategy, and links to the files.
//!
//! Quantiles are nearest-rank over the non-diverged runs, as in `summary.json`.

use super::error::SweepError;
use super::figures::{Abscissae, Band, BoxGroup, Quantiles, band_chart, box_chart};
use super::files::{self, Manifest, config_of, read_manifest};
use super::table::{RunTable, read_table};
use crate::output::html::{Page, Table};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The metric drawn when none is asked for.
pub const DEFAULT_METRIC: &str = "position_m.mae";

/// At most this many points (× fault vectors) get a box in `boxplots.svg`; `runs.csv` has all.
pub const MAX_BOXES: usize = 60;

/// What [`sweep_report`] wrote.
#[derive(Clone, Debug)]
pub struct ReportFiles {
    /// The files written, in writing order (`index.html` last).
    pub files: Vec<PathBuf>,
    /// Runs in the table (of the sweep's runs).
    pub runs: usize,
}

/// One axis of the figures: a swept parameter or the fault vector.
struct FigAxis {
    path: String,
    labels: Vec<String>,
    numbers: Option<Vec<f64>>,
}

/// A value as text: strings bare, numbers as JSON (exact; for `runs.csv`).
fn label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A value for a figure's label: numbers to 5 significant digits (16666.666666666668 → 16667).
fn short_label(v: &Value) -> String {
    match v.as_f64() {
        Some(x) if x != 0.0 && x.is_finite() && !v.is_i64() && !v.is_u64() => {
            let mag = x.abs().log10().floor() as i32;
            if (-4..6).contains(&mag) {
                let digits = (4 - mag).clamp(0, 9) as usize;
                let s = format!("{x:.digits$}");
                if s.contains('.') {
                    s.trim_end_matches('0').trim_end_matches('.').to_string()
                } else {
                    s
                }
            } else {
                format!("{x:.4e}")
            }
        }
        _ => label(v),
    }
}

fn slug(path: &str) -> String {
    path.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect::<String>()
        .trim_matches('_')
        .to_string()
}

fn short(path: &str) -> &str {
    path.rsplit('.').next().unwrap_or(path)
}

fn rho_text(rho: &[f64]) -> String {
    rho.iter()
        .map(|r| r.to_string())
        .collect::<Vec<_>>()
        .join(";")
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes the figures, `runs.csv` and `index.html` of the sweep in `dir` into `out` (default:
/// `dir`), drawing `metric` (a dotted metric path of `summary.json`, e.g. `position_m.mae`).
/// Errors: `dir` is not a sweep directory or its journal is damaged; `metric` is no metric of
/// the sweep (an input error naming `--metric` and listing some that are).
pub fn sweep_report(
    dir: &Path,
    out: Option<&Path>,
    metric: &str,
) -> Result<ReportFiles, SweepError> {
    let manifest = read_manifest(dir)?;
    let table = read_table(dir, &manifest, false)?;
    let Some(column) = table.column_by_name(metric) else {
        let mut names: Vec<&str> = table.names().iter().map(String::as_str).collect();
        names.sort_unstable();
        let some: Vec<&str> = names
            .iter()
            .copied()
            .filter(|n| !n.starts_with("per_unit."))
            .take(12)
            .collect();
        return Err(SweepError::arg(
            "--metric",
            format!(
                "{metric:?} is no metric of the sweep in {} (its runs have {}{})",
                dir.display(),
                if some.is_empty() {
                    "none".to_string()
                } else {
                    some.join(", ")
                },
                if names.len() > some.len() {
                    ", …"
                } else {
                    ""
                }
            ),
        ));
    };
    let out = out.unwrap_or(dir);
    std::fs::create_dir_all(out).map_err(SweepError::io(out))?;
    let config = config_of(&manifest, dir);
    let (ns, nr, np) = (
        manifest.strategies.len(),
        manifest.rho.len(),
        config.points() as usize,
    );

    let mut axes: Vec<FigAxis> = manifest
        .params
        .iter()
        .map(|a| FigAxis {
            path: a.path.clone(),
            labels: a.values.iter().map(label).collect(),
            numbers: a.values.iter().map(Value::as_f64).collect(),
        })
        .collect();
    if nr > 1 {
        axes.push(FigAxis {
            path: "rho".into(),
            labels: manifest.rho.iter().map(|r| rho_text(r)).collect(),
            numbers: None,
        });
    }
    // The metric's values, bucketed: [axis][strategy][value] and [case][strategy].
    let mut by_axis: Vec<Vec<Vec<Vec<f64>>>> = axes
        .iter()
        .map(|a| vec![vec![Vec::new(); a.labels.len()]; ns])
        .collect();
    let mut by_case: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); ns]; np * nr];
    let mut diverged_case = vec![vec![0usize; ns]; np * nr];
    let n_params = manifest.params.len();
    for pos in 0..table.positions() {
        if !table.present_at(pos) {
            continue;
        }
        let (_, p, r, s) = config.coordinates(table.index(pos));
        let case = p as usize * nr + r;
        if table.diverged_at(pos) {
            diverged_case[case][s] += 1;
            continue;
        }
        let v = column[pos];
        if v.is_nan() {
            continue;
        }
        let mut rest = p;
        for k in (0..n_params).rev() {
            let len = axes[k].labels.len() as u64;
            by_axis[k][s][(rest % len) as usize].push(v);
            rest /= len;
        }
        if nr > 1 {
            by_axis[n_params][s][r].push(v);
        }
        by_case[case][s].push(v);
    }

    let mut files = Vec::new();
    let mut figures: Vec<(String, String, String)> = Vec::new();
    let write = |name: &str, bytes: &[u8], files: &mut Vec<PathBuf>| -> Result<(), SweepError> {
        let path = out.join(name);
        files::write_atomic(&path, bytes)?;
        files.push(path);
        Ok(())
    };
    for (k, a) in axes.iter().enumerate() {
        let bands: Vec<Band> = manifest
            .strategies
            .iter()
            .enumerate()
            .map(|(s, name)| Band {
                label: name.clone(),
                points: by_axis[k][s].iter_mut().map(|v| Quantiles::of(v)).collect(),
            })
            .collect();
        let x = match &a.numbers {
            Some(n) => Abscissae::Numbers(n.clone()),
            None => Abscissae::Categories(a.labels.clone()),
        };
        let name = format!("metric-vs-{}.svg", slug(&a.path));
        let svg = band_chart(
            &format!("{metric} against {}", a.path),
            &a.path,
            metric,
            &x,
            &bands,
        );
        write(&name, svg.as_bytes(), &mut files)?;
        figures.push((
            name,
            svg,
            format!(
                "{metric} against {} per strategy: median (line) and p5–p95 (band) over the seeds{}",
                a.path,
                if axes.len() > 1 { " and the other swept values" } else { "" }
            ),
        ));
    }
    let case_label = |case: usize| {
        let (p, r) = (case / nr, case % nr);
        let mut parts: Vec<String> = super::params::point_values(&manifest.params, p as u64)
            .iter()
            .map(|(path, v)| format!("{}={}", short(path), short_label(v)))
            .collect();
        if nr > 1 {
            parts.push(format!("rho={}", rho_text(&manifest.rho[r])));
        }
        if parts.is_empty() {
            "all runs".to_string()
        } else {
            parts.join(", ")
        }
    };
    let quantiles: Vec<Vec<Option<Quantiles>>> = by_case
        .iter_mut()
        .map(|per| per.iter_mut().map(|v| Quantiles::of(v)).collect())
        .collect();
    let groups: Vec<BoxGroup> = quantiles
        .iter()
        .take(MAX_BOXES)
        .enumerate()
        .map(|(c, q)| BoxGroup {
            label: case_label(c),
            boxes: q.clone(),
        })
        .collect();
    let svg = box_chart(
        &format!("{metric}: distribution over seeds"),
        metric,
        &manifest.strategies,
        &groups,
    );
    write("boxplots.svg", svg.as_bytes(), &mut files)?;
    let shown = if quantiles.len() > MAX_BOXES {
        format!(
            " (the first {MAX_BOXES} of {} points; runs.csv has all)",
            quantiles.len()
        )
    } else {
        String::new()
    };
    figures.push((
        "boxplots.svg".into(),
        svg,
        format!("{metric} per strategy and point: box p25–p75, median line, whiskers p5–p95, dots min and max{shown}"),
    ));

    let csv = out.join("runs.csv");
    files::write_atomic_with(&csv, |w| write_csv(w, &manifest, &table, &csv))?;
    files.push(csv);

    let html = page(
        &manifest,
        &table,
        metric,
        &figures,
        &quantiles,
        &diverged_case,
        &case_label,
        (out == dir).then_some(dir),
    );
    write("index.html", html.as_bytes(), &mut files)?;
    Ok(ReportFiles {
        files,
        runs: table.len(),
    })
}

fn write_csv(
    w: &mut impl Write,
    manifest: &Manifest,
    table: &RunTable,
    path: &Path,
) -> Result<(), SweepError> {
    let config = config_of(manifest, Path::new("."));
    let mut order: Vec<usize> = (0..table.names().len()).collect();
    order.sort_by(|&a, &b| table.names()[a].cmp(&table.names()[b]));
    let io = SweepError::io(path);
    let mut head = vec!["index".to_string(), "seed".to_string()];
    if !manifest.params.is_empty() {
        head.push("point_index".into());
        head.extend(manifest.params.iter().map(|a| a.path.clone()));
    }
    head.extend(["rho_index", "rho", "strategy", "diverged_at_s"].map(String::from));
    head.extend(order.iter().map(|&k| table.names()[k].clone()));
    let line: Vec<String> = head.iter().map(|h| csv_field(h)).collect();
    let mut buf = line.join(",");
    buf.push('\n');
    let mut result = w.write_all(buf.as_bytes());
    for pos in 0..table.positions() {
        if result.is_err() {
            break;
        }
        if !table.present_at(pos) {
            continue;
        }
        let index = table.index(pos);
        let (seed, p, r, s) = config.coordinates(index);
        buf.clear();
        use std::fmt::Write as _;
        let _ = write!(buf, "{index},{seed}");
        if !manifest.params.is_empty() {
            let _ = write!(buf, ",{p}");
            let mut rest = p;
            let mut cells = vec![String::new(); manifest.params.len()];
            for (k, a) in manifest.params.iter().enumerate().rev() {
                let len = a.values.len() as u64;
                cells[k] = csv_field(&label(&a.values[(rest % len) as usize]));
                rest /= len;
            }
            for c in cells {
                buf.push(',');
                buf.push_str(&c);
            }
        }
        let _ = write!(
            buf,
            ",{r},{},{},",
            rho_text(&manifest.rho[r]),
            csv_field(&manifest.strategies[s])
        );
        if let Some(t) = table.diverged_time(pos) {
            let _ = write!(buf, "{t}");
        }
        for &k in &order {
            buf.push(',');
            let v = table.column(k)[pos];
            if !v.is_nan() {
                let _ = write!(buf, "{v}");
            }
        }
        buf.push('\n');
        result = w.write_all(buf.as_bytes());
    }
    result.map_err(io)
}

#[allow(clippy::too_many_arguments)]
fn page(
    manifest: &Manifest,
    table: &RunTable,
    metric: &str,
    figures: &[(String, String, String)],
    quantiles: &[Vec<Option<Quantiles>>],
    diverged: &[Vec<usize>],
    case_label: &dyn Fn(usize) -> String,
    beside_sweep: Option<&Path>,
) -> String {
    let mut page = Page::new(format!("urt-dobc sweep: {}", manifest.scenario.name));
    page.paragraph(&format!(
        "Scenario {:?} (hash {}), {} seeds, {} strategies, {} fault vector(s){}; {} of {} runs in this directory, {} diverged. Metric: {metric}.",
        manifest.scenario.name,
        manifest.scenario.hash,
        manifest.seeds,
        manifest.strategies.len(),
        manifest.rho.len(),
        if manifest.params.is_empty() {
            String::new()
        } else {
            format!(
                ", swept: {}",
                manifest
                    .params
                    .iter()
                    .map(|a| format!("{} ({} values)", a.path, a.values.len()))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        table.len(),
        manifest.total_runs,
        table.diverged()
    ));
    page.section("metric", &format!("{metric} per point and strategy"));
    let mut t = Table::new([
        "point", "strategy", "runs", "diverged", "p5", "median", "p95", "min", "max",
    ]);
    t.caption("Nearest-rank percentiles over the seeds (non-diverged runs).");
    for (c, per) in quantiles.iter().enumerate().take(500) {
        for (s, q) in per.iter().enumerate() {
            let f = |x: f64| format!("{x:.4e}");
            let (n, cells) = match q {
                Some(q) => (q.n, [f(q.p5), f(q.p50), f(q.p95), f(q.min), f(q.max)]),
                None => (0, Default::default()),
            };
            t.row(
                [
                    case_label(c),
                    manifest.strategies[s].clone(),
                    n.to_string(),
                    diverged[c][s].to_string(),
                ]
                .into_iter()
                .chain(cells),
            );
        }
    }
    page.table(&t);
    if quantiles.len() > 500 {
        page.paragraph(&format!(
            "(the first 500 of {} points; runs.csv has every run)",
            quantiles.len()
        ));
    }
    page.section("figures", "Figures");
    for (name, svg, caption) in figures {
        page.figure_svg(name, svg, &format!("{caption} ({name})"));
    }
    page.section("files", "Files");
    let _ = page.link(
        "One row per run, every metric as a column: ",
        "runs.csv",
        "runs.csv",
    );
    if let Some(dir) = beside_sweep {
        for (lead, file) in [
            ("Statistics of every metric: ", files::SUMMARY),
            ("The sweep's identity: ", files::MANIFEST),
            ("Every run as JSON: ", files::RUNS),
        ] {
            if dir.join(file).exists() {
                let _ = page.link(lead, file, file);
            }
        }
    }
    page.render()
}

//! `<target>/bench/index.html`: the benchmark dashboard. One self-contained page (inline SVG,
//! no script, nothing from the network): per bench, its instruction counts over the history
//! `bench/history.jsonl` with one curve per instruction set (the current run, not yet recorded,
//! as the last point), then the tables of the current counts and criterion's medians.

use super::bench::{BenchRow, human};
use super::instructions::{Entry, InstructionRow, IsaRun};
use sim_runner::html::{Page, Table};
use sim_runner::plot::{Series, line_chart};
use std::collections::BTreeSet;

/// The page.
pub fn render(
    history: &[Entry],
    current: &[IsaRun],
    instruction_rows: &[InstructionRow],
    criterion: &[BenchRow],
    machine: &str,
) -> String {
    let mut page = Page::new("urt-dobc benchmarks");
    page.paragraph(&format!(
        "Machine of this run: {machine}. History: {} recorded entries of bench/history.jsonl \
         (x axis: entry number, oldest first; the last point of each curve, marked \"this \
         run\" in the table, is the run that wrote this page when it was not recorded).",
        history.len()
    ));
    let ids: BTreeSet<&str> = history
        .iter()
        .flat_map(|e| e.counts.keys())
        .chain(current.iter().flat_map(|r| r.counts.keys()))
        .map(String::as_str)
        .collect();
    let isas: BTreeSet<&str> = history
        .iter()
        .map(|e| e.isa.as_str())
        .chain(current.iter().map(|r| r.isa.as_str()))
        .collect();
    page.section("history", "Instruction counts over the history");
    for id in &ids {
        let mut series = Vec::new();
        for isa in &isas {
            let mut s = Series {
                label: (*isa).to_string(),
                x: Vec::new(),
                y: Vec::new(),
            };
            for (k, e) in history.iter().enumerate() {
                if e.isa == *isa
                    && let Some(&n) = e.counts.get(*id)
                {
                    s.x.push((k + 1) as f64);
                    s.y.push(n as f64 / 1e6);
                }
            }
            for r in current.iter().filter(|r| r.isa == *isa) {
                if let Some(&n) = r.counts.get(*id) {
                    s.x.push((history.len() + 1) as f64);
                    s.y.push(n as f64 / 1e6);
                }
            }
            if !s.x.is_empty() {
                series.push(s);
            }
        }
        let svg = line_chart(id, "history entry", "instructions [millions]", &series);
        page.figure_svg(
            &sim_runner::html::anchor(id),
            &svg,
            &format!("{id}: instructions per run, one curve per instruction set"),
        );
    }
    page.section("entries", "Recorded entries");
    let mut t = Table::new(["#", "date", "commit", "ISA", "machine", "note"]);
    for (k, e) in history.iter().enumerate() {
        let commit = format!(
            "{}{}",
            e.commit.get(..12).unwrap_or(&e.commit),
            if e.dirty { " (+ changes)" } else { "" }
        );
        t.row([
            (k + 1).to_string(),
            e.date.clone(),
            commit,
            e.isa.clone(),
            e.machine.clone(),
            e.note.clone().unwrap_or_default(),
        ]);
    }
    page.table(&t);
    if !instruction_rows.is_empty() {
        page.section("this-run", "This run's instruction counts");
        let mut t = Table::new([
            "bench",
            "ISA",
            "instructions",
            "recorded",
            "change",
            "first entry",
            "change",
        ]);
        let count = |n: Option<u64>| n.map_or_else(|| "–".into(), |n| n.to_string());
        let change =
            |c: Option<f64>| c.map_or_else(|| "–".into(), |c| format!("{:+.2} %", 100.0 * c));
        for r in instruction_rows {
            t.row([
                r.id.clone(),
                r.isa.clone(),
                r.instructions.to_string(),
                count(r.recorded),
                change(r.change),
                count(r.first),
                change(r.change_first),
            ]);
        }
        page.table(&t);
    }
    if !criterion.is_empty() {
        page.section("criterion", "Criterion medians (wall time, last run)");
        let mut t = Table::new(["bench", "median", "95 % interval", "change"]);
        for r in criterion {
            t.row([
                r.id.clone(),
                human(r.median_s),
                format!("{} .. {}", human(r.median_ci_s[0]), human(r.median_ci_s[1])),
                r.change
                    .map_or_else(|| "–".into(), |c| format!("{:+.1} %", 100.0 * c)),
            ]);
        }
        page.table(&t);
    }
    page.render()
}

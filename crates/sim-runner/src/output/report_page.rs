//! `index.html` of a scenario run: one self-contained page with the comparison with the
//! paper's Tables 3 and 4, the metrics of every strategy, the synthesis summary (K, the
//! closed-loop eigenvalues, the certificate's margins), every figure inline with a caption, and
//! the scenario as run. Built with [`crate::output::html`]; written by [`crate::output::outputs::write_outputs`].

use crate::output::html::{Page, Table};
use crate::output::plot::Figure;
use crate::output::report::{PAPER_TABLE3, PAPER_TABLE4, Report, paper_row};
use crate::runner::StrategyKind;

/// The synthesis certificate re-checked in f64 from the scenario's own model: eigenvalues of
/// A + BρK at v* and, when an LMI was solved, the margins of Theorem 2 (paper eq. 23).
#[derive(Clone, Debug, PartialEq)]
pub struct CertificateSummary {
    /// Eigenvalues (re, im) of A + Bρ̂K at v*.
    pub eigs: Vec<[f64; 2]>,
    /// max Re eig(A + Bρ̂K).
    pub max_real_eig: f64,
    /// λ_max(Ω), the round-off allowance it must stay below (negated), λ_min(H1), λ_min(H2);
    /// None for a gain given as is.
    pub lmi: Option<LmiMargins>,
    /// Whether every check passed.
    pub passed: bool,
}

/// The margins of the LMI certificate (see [`CertificateSummary::lmi`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmiMargins {
    /// λ_max(Ω): must be < −`omega_tolerance`.
    pub omega_max_eig: f64,
    /// Round-off allowance of the Ω test.
    pub omega_tolerance: f64,
    /// λ_min(H1): must be > 0.
    pub H1_min_eig: f64,
    /// λ_min(H2): must be > 0.
    pub H2_min_eig: f64,
}

/// Recomputes the checks of the report's gain (as `cargo xtask synth` prints them). An error
/// is a message: the page shows it in place of the summary.
pub fn certificate_summary(report: &Report) -> Result<CertificateSummary, String> {
    let check = crate::runner::recheck(&report.scenario, &report.synthesis)?;
    let gain = check.gain;
    let mut passed = gain.stable;
    let lmi = check.certificate.map(|v| {
        passed &= v.passed;
        LmiMargins {
            omega_max_eig: v.omega_max_eig,
            omega_tolerance: v.omega_tolerance,
            H1_min_eig: v.H1_min_eig,
            H2_min_eig: v.H2_min_eig,
        }
    });
    Ok(CertificateSummary {
        eigs: gain.eigs.into_iter().next().unwrap_or_default(),
        max_real_eig: gain.closed_loop_max_real_eig,
        lmi,
        passed,
    })
}

fn e4(v: f64) -> String {
    format!("{v:.4e}")
}

fn opt(v: Option<f64>) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.3}"))
}

fn matrix_text(rows: &[Vec<f64>]) -> String {
    let mut s = String::new();
    for r in rows {
        for x in r {
            s.push_str(&format!("{x:>14.6e}"));
        }
        s.push('\n');
    }
    s
}

fn paper_tables(page: &mut Page, report: &Report) {
    page.section(
        "paper-comparison",
        "Comparison with the paper (Tables 3 and 4)",
    );
    page.paragraph(
        "Ours against the paper's published numbers, and the ratio ours/paper. The paper's \
         numbers are for its own case (scenario paper); every IDOBC variant is compared with \
         the paper's IDOBC row.",
    );
    let tables = [
        (
            "table-3",
            "Table 3: position error x̃ [m]",
            &PAPER_TABLE3,
            true,
        ),
        (
            "table-4",
            "Table 4: speed error ṽ [m/s]",
            &PAPER_TABLE4,
            false,
        ),
    ];
    for (id, title, table, position) in tables {
        page.subsection(id, title);
        let mut t = Table::new([
            "strategy",
            "MPE ours",
            "MPE paper",
            "ratio",
            "MNE ours",
            "MNE paper",
            "ratio",
            "MAE ours",
            "MAE paper",
            "ratio",
        ]);
        for (k, r) in report.strategies.iter() {
            let m = &r.metrics;
            let e = if position { m.position_m } else { m.speed_mps };
            let ours = [e.mpe, e.mne, e.mae];
            let paper = paper_row(k, table);
            let mut row = vec![k.as_str().to_string()];
            for j in 0..3 {
                row.push(e4(ours[j]));
                row.push(e4(paper[j]));
                row.push(format!("{:.3}", ours[j] / paper[j]));
            }
            t.row(row);
        }
        page.table(&t);
    }
}

fn metrics_table(page: &mut Page, report: &Report) {
    page.section("metrics", "Metrics");
    page.paragraph(
        "Over every unit and every grid sample t_k = k·dt (docs/closed-loop.md#metrics): position and \
         speed errors (max, min, mean |·|), coupler deformation x_i − x_{i+1} − S, estimation \
         error e = d̂ − d, traction energy, and the recovery time after the disturbance onset.",
    );
    let mut t = Table::new([
        "strategy",
        "x̃ MPE [m]",
        "x̃ MNE [m]",
        "x̃ MAE [m]",
        "ṽ MPE [m/s]",
        "ṽ MNE [m/s]",
        "ṽ MAE [m/s]",
    ]);
    t.caption("Tracking errors");
    for (k, r) in report.strategies.iter() {
        let m = &r.metrics;
        t.row([
            k.as_str().to_string(),
            e4(m.position_m.mpe),
            e4(m.position_m.mne),
            e4(m.position_m.mae),
            e4(m.speed_mps.mpe),
            e4(m.speed_mps.mne),
            e4(m.speed_mps.mae),
        ]);
    }
    page.table(&t);
    let mut t = Table::new([
        "strategy",
        "coupler min [m]",
        "coupler max [m]",
        "e MAE [N]",
        "e max |·| [N]",
        "energy [kWh]",
        "recovery [s]",
        "diverged at [s]",
    ]);
    t.caption("Couplers, estimation error, energy, recovery");
    for (k, r) in report.strategies.iter() {
        let m = &r.metrics;
        t.row([
            k.as_str().to_string(),
            e4(m.coupler_m.min),
            e4(m.coupler_m.max),
            e4(m.estimation_n.mae),
            e4(m.estimation_n.max_abs),
            format!("{:.3}", m.energy_kwh),
            opt(m.recovery_time_s),
            opt(r.diverged_at_s),
        ]);
    }
    page.table(&t);
}

/// Stopping error, saturation, jerk and effort, for runs with a controller, sensors or
/// actuators block (docs/scenario.md#deployment-metrics); nothing otherwise.
fn deployment_table(page: &mut Page, report: &Report) {
    let rows: Vec<_> = report
        .strategies
        .iter()
        .filter_map(|(k, r)| Some((k, r.metrics.deployment.as_ref()?)))
        .collect();
    if rows.is_empty() {
        return;
    }
    let mut t = Table::new([
        "strategy",
        "stop error at T [m]",
        "stop error at end [m]",
        "saturated [s]",
        "jerk rms [m/s³]",
        "jerk max [m/s³]",
        "effort rms [N]",
    ]);
    t.caption("Deployment: the sampled controller, sensors and drives (docs/scenario.md#deployment-metrics)");
    for (k, d) in rows {
        t.row([
            k.as_str().to_string(),
            e4(d.stop_error_m),
            d.stop_error_end_m.map_or("–".to_string(), e4),
            format!("{:.3}", d.saturated_s),
            e4(d.jerk_mps3.rms),
            e4(d.jerk_mps3.max),
            e4(d.effort_rms_n),
        ]);
    }
    page.table(&t);
}

fn synthesis_summary(page: &mut Page, report: &Report) {
    let syn = &report.synthesis;
    let n = report.scenario.n();
    page.section("synthesis", "Synthesis: K and its certificate");
    let source = if syn.status == "given" {
        "synthesis.K of the scenario, used as given (no LMI solved)".to_string()
    } else {
        format!(
            "Theorem 2 (LMI of paper eq. 23, docs/synthesis.md), solver status {}",
            syn.status
        )
    };
    let mut t = Table::new(["quantity", "value"]);
    t.row(["K from", source.as_str()]);
    t.row(["design speed v* [m/s]", &format!("{:.6}", syn.v_star_mps)]);
    let rho: Vec<String> = syn.rho_hat.iter().map(|r| format!("{r}")).collect();
    t.row(["ρ̂ (controller's belief)", &rho.join(", ")]);
    if let Some(l) = syn.lambda {
        t.row(["λ", &e4(l)]);
    }
    t.row([
        "max Re eig(A + Bρ̂K) (report)",
        &e4(syn.closed_loop_max_real_eig),
    ]);
    page.table(&t);
    page.subsection("gain-k", &format!("K ({n}×{}) [N/m, N·s/m]", 2 * n));
    page.pre(&matrix_text(&syn.K.rows()));
    page.subsection("certificate", "f64 re-check");
    match certificate_summary(report) {
        Ok(c) => {
            let mut t = Table::new(["check", "value", "must be", "holds"]);
            let yes = |b: bool| if b { "yes" } else { "NO" };
            t.row([
                "max Re eig(A + Bρ̂K)".to_string(),
                e4(c.max_real_eig),
                "< 0".into(),
                yes(c.max_real_eig < 0.0).into(),
            ]);
            if let Some(m) = c.lmi {
                t.row([
                    "λ_max(Ω)".to_string(),
                    e4(m.omega_max_eig),
                    format!("< −{:.1e}", m.omega_tolerance),
                    yes(m.omega_max_eig < -m.omega_tolerance).into(),
                ]);
                t.row([
                    "λ_min(H1)".to_string(),
                    e4(m.H1_min_eig),
                    "> 0".into(),
                    yes(m.H1_min_eig > 0.0).into(),
                ]);
                t.row([
                    "λ_min(H2)".to_string(),
                    e4(m.H2_min_eig),
                    "> 0".into(),
                    yes(m.H2_min_eig > 0.0).into(),
                ]);
            }
            page.table(&t);
            page.paragraph(if c.passed {
                "Verification passed."
            } else {
                "VERIFICATION FAILED: the gain does not satisfy the checks above."
            });
            let eigs: Vec<String> = c
                .eigs
                .iter()
                .map(|[re, im]| format!("{re:>13.6e} {im:+.6e}i"))
                .collect();
            page.subsection("eigenvalues", "Eigenvalues of A + Bρ̂K at v*");
            page.pre(&eigs.join("\n"));
        }
        Err(e) => {
            page.paragraph(&format!("The re-check could not be computed: {e}"));
        }
    }
}

/// What a strategy is, in a few words, for the page's opening paragraph.
fn strategy_blurb(k: StrategyKind) -> &'static str {
    match k {
        StrategyKind::Tdobc => "the traditional observer",
        StrategyKind::IdobcOracle => {
            "the paper's improved observer, fed the simulator's true estimation error"
        }
        StrategyKind::IdobcCausal => "the realizable improved observer",
        StrategyKind::IdobcRobust => "the realizable one for noisy measurements",
    }
}

/// The page for a report and its figures (in the order given).
pub fn index_html(report: &Report, figures: &[Figure]) -> String {
    let mut page = Page::new(format!("urt-dobc run: {}", report.scenario.name));
    let ran: Vec<String> = report
        .strategies
        .iter()
        .map(|(k, _)| format!("{k} ({})", strategy_blurb(k)))
        .collect();
    page.paragraph(&format!(
        "The strategies run on this scenario: {}. Their equations are documented in the \
         urt-dobc source tree, not beside this page: docs/observer.md, section 2 \
         \"Strategies\" (docs/observer.md#strategies).",
        ran.join(", ")
    ));
    // Both files are written with this page (plots need the traces), so the links hold.
    for (lead, file) in [
        ("Every number in full: ", "report.json"),
        ("The recorded signals: ", "traces.csv"),
    ] {
        let _ = page.link(lead, file, file);
    }
    paper_tables(&mut page, report);
    metrics_table(&mut page, report);
    deployment_table(&mut page, report);
    synthesis_summary(&mut page, report);
    page.section("figures", "Figures");
    for f in figures {
        let id = f.file.trim_end_matches(".svg");
        page.figure_svg(id, &f.svg, &format!("{} ({})", f.caption, f.file));
    }
    page.section("scenario", "Scenario");
    page.paragraph("The scenario as run, with every default filled in (docs/scenario.md).");
    let json = serde_json::to_string_pretty(&report.scenario)
        .unwrap_or_else(|e| format!("(the scenario could not be serialized: {e})"));
    page.pre(&json);
    page.render()
}

//! index.html without a browser: what the page holds (the report's own numbers, K, the
//! certificate or its absence for a given K, every figure, the scenario), that it is written only
//! with the figures, and that a failed write leaves no page behind.

use std::path::{Path, PathBuf};

use sim_runner::{Scenario, html, outputs, plot, prepare, report, report_page};

/// The paper train on a short trip (30 s, dt = 10 ms), so that the test is cheap.
fn short_scenario(given_k: Option<Vec<Vec<f64>>>) -> Scenario {
    short_scenario_with(given_k, None)
}

fn short_scenario_with(
    given_k: Option<Vec<Vec<f64>>>,
    controller: Option<serde_json::Value>,
) -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("scenarios/paper.json")).expect("paper.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    v["name"] = "short <&> trip".into();
    v["profile"]["distance_m"] = 150.0.into();
    v["profile"]["duration_s"] = 30.0.into();
    v["disturbance"]["t_on_s"] = 10.0.into();
    v["disturbance"]["t_off_s"] = 15.0.into();
    v["sim"]["dt_s"] = 0.01.into();
    if let Some(k) = given_k {
        v["synthesis"]["K"] = serde_json::to_value(k).expect("K");
    }
    if let Some(c) = controller {
        v["controller"] = c;
    }
    Scenario::from_json_str(&v.to_string()).expect("valid scenario")
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn page_holds_tables_certificate_figures_and_scenario() {
    let prepared = prepare(&short_scenario(None)).expect("prepare");
    let (rep, traces) = report::run_report(&prepared, true).expect("run");
    let traces = traces.expect("traces");
    let figures = plot::captioned_figures(&traces);
    let page = report_page::index_html(&rep, &figures);

    // The scenario name is escaped, in the title and in the scenario block.
    assert!(page.contains("<title>urt-dobc run: short &lt;&amp;&gt; trip</title>"));
    assert!(!page.contains("short <&> trip"));
    // Numbers come from the report, formatted as the tables print them.
    for k in sim_runner::StrategyKind::ALL {
        let m = &rep.strategies.get(k).expect("every strategy ran").metrics;
        assert!(
            page.contains(&format!("<td>{:.4e}</td>", m.position_m.mae)),
            "{k:?}"
        );
        assert!(page.contains(&format!("<td>{:.4e}</td>", m.estimation_n.max_abs)));
    }
    let k00 = rep.synthesis.K.rows()[0][0];
    assert!(page.contains(&format!("{k00:>14.6e}")), "K is printed");
    // The LMI certificate re-check, with its margins, passes for the synthesized K.
    let c = report_page::certificate_summary(&rep).expect("re-check");
    let m = c.lmi.expect("an LMI was solved");
    assert!(c.passed && m.omega_max_eig < -m.omega_tolerance && m.H1_min_eig > 0.0);
    assert_eq!(c.eigs.len(), 6);
    assert_eq!(
        c.max_real_eig.to_bits(),
        rep.synthesis.closed_loop_max_real_eig.to_bits()
    );
    assert!(page.contains("λ_max(Ω)") && page.contains("Verification passed."));
    // Every figure, in order, with its caption.
    let mut at = 0;
    for f in &figures {
        let id = html::anchor(f.file.trim_end_matches(".svg"));
        let k = page[at..]
            .find(&format!("<figure id=\"{id}\">"))
            .unwrap_or_else(|| panic!("figure {id} missing or out of order"));
        at += k;
        assert!(page.contains(&html::escape(&f.caption)), "caption of {id}");
    }
    // The target curves, the overlay of every strategy, four per strategy.
    assert_eq!(figures.len(), 3 + 4 * sim_runner::StrategyKind::ALL.len());
    // The scenario as run, defaults included.
    assert!(page.contains("&quot;trace_stride&quot;: 10"));
}

#[test]
fn given_gain_has_no_lmi_certificate() {
    let synthesized = prepare(&short_scenario(None)).expect("prepare");
    let K = synthesized.synthesis().K.rows();
    let prepared = prepare(&short_scenario(Some(K))).expect("prepare with K");
    let (rep, traces) = report::run_report(&prepared, true).expect("run");
    let page = report_page::index_html(&rep, &plot::captioned_figures(&traces.expect("traces")));
    assert_eq!(rep.synthesis.status, "given");
    assert!(page.contains("synthesis.K of the scenario, used as given"));
    assert!(!page.contains("λ_max(Ω)"));
    let c = report_page::certificate_summary(&rep).expect("re-check");
    assert!(c.lmi.is_none() && c.passed);
}

#[test]
fn index_html_only_with_plots_and_never_half_written() {
    let prepared = prepare(&short_scenario(None)).expect("prepare");
    let (rep, traces) = report::run_report(&prepared, true).expect("run");
    let traces = traces.expect("traces");

    let dir = out_dir("report_page_no_plots");
    outputs::write_outputs(&dir, &rep, Some(&traces), false).expect("write");
    assert!(dir.join("report.json").exists() && !dir.join("index.html").exists());

    let dir = out_dir("report_page_plots");
    outputs::write_outputs(&dir, &rep, Some(&traces), true).expect("write");
    let page = std::fs::read_to_string(dir.join("index.html")).expect("index.html");
    for (name, _) in plot::figures(&traces) {
        assert!(dir.join(&name).exists(), "{name}");
    }
    assert!(page.ends_with("</html>\n"));

    // A target that cannot be a directory: an error, and nothing written anywhere.
    let blocker = out_dir("report_page_blocked");
    std::fs::write(&blocker, b"a file").expect("blocker");
    let inside = blocker.join("out");
    assert!(outputs::write_outputs(&inside, &rep, Some(&traces), true).is_err());
    assert!(!inside.exists());
    std::fs::remove_file(&blocker).expect("cleanup");
}

#[test]
fn deployment_table_only_for_sampled_runs() {
    let continuous = prepare(&short_scenario(None)).expect("prepare");
    let (rep, traces) = report::run_report(&continuous, true).expect("run");
    let page = report_page::index_html(&rep, &plot::captioned_figures(&traces.expect("traces")));
    assert!(!page.contains("stop error at T"));

    let sampled = short_scenario_with(None, Some(serde_json::json!({ "period_s": 0.02 })));
    let prepared = prepare(&sampled).expect("prepare sampled");
    let (rep, traces) = report::run_report(&prepared, true).expect("run sampled");
    let page = report_page::index_html(&rep, &plot::captioned_figures(&traces.expect("traces")));
    assert!(page.contains("stop error at T"));
    let d = rep
        .strategies
        .tdobc
        .as_ref()
        .expect("tdobc ran")
        .metrics
        .deployment
        .as_ref()
        .expect("deployment metrics");
    assert!(page.contains(&format!("<td>{:.4e}</td>", d.stop_error_m)));
}

/// A report of some strategies only: the page's tables list those alone (each with the numbers
/// of the run of all four), and its opening paragraph names them and says where their
/// documentation is.
#[test]
fn page_of_some_strategies_lists_them_and_says_where_the_docs_are() {
    use sim_runner::StrategyKind as K;
    let prepared = prepare(&short_scenario(None)).expect("prepare");
    let (all, _) = report::run_report(&prepared, false).expect("run");
    let (some, traces) =
        report::run_report_for(&prepared, &[K::IdobcCausal, K::Tdobc], true).expect("run");
    let ran: Vec<K> = some.strategies.iter().map(|(k, _)| k).collect();
    assert_eq!(
        ran,
        [K::Tdobc, K::IdobcCausal],
        "in the order of StrategyKind::ALL"
    );
    for k in ran {
        assert_eq!(some.strategies.get(k), all.strategies.get(k), "{k}");
    }
    assert!(some.strategies.get(K::IdobcOracle).is_none());
    let json = serde_json::to_string(&some).expect("JSON");
    assert!(!json.contains("idobc_oracle") && !json.contains("idobc_robust"));
    let back: report::Report = serde_json::from_str(&json).expect("report.json reads back");
    assert_eq!(back, some);
    let traces = traces.expect("traces");
    assert_eq!(traces.runs.len(), 2);
    let page = report_page::index_html(&some, &plot::captioned_figures(&traces));
    assert!(page.contains("The strategies run on this scenario: tdobc ("));
    assert!(page.contains("idobc_causal (the realizable improved observer)"));
    assert!(!page.contains("idobc_oracle"), "an oracle that did not run");
    assert!(page.contains(
        "documented in the urt-dobc source tree, not beside this page: docs/observer.md, section 2"
    ));
}

/// A sampled run's page has, per strategy, the figure of unit 1's command, modelled force and
/// applied force with the limits, and every run page the overlay of x̃ of all strategies.
#[test]
fn drive_and_overlay_figures() {
    let continuous = prepare(&short_scenario(None)).expect("prepare");
    let (rep, traces) = report::run_report(&continuous, true).expect("run");
    let figs = plot::run_figures(&traces.expect("traces"), &rep.scenario);
    assert!(figs.iter().any(|f| f.file == "position_error_overlay.svg"));
    assert!(!figs.iter().any(|f| f.file.ends_with("_drive.svg")));

    let mut sampled = short_scenario_with(
        None,
        Some(serde_json::json!({ "period_s": 0.02, "delay_samples": 1,
            "drive_model": { "time_constant_s": 0.2, "delay_s": 0.04, "use": ["observer"] } })),
    );
    sampled.actuators = Some(
        serde_json::from_value(
            serde_json::json!({ "max_traction_n": 4e5, "max_power_w": 5e6,
            "max_brake_n": 4e5, "time_constant_s": 0.2, "delay_s": 0.04 }),
        )
        .expect("actuators"),
    );
    let prepared = prepare(&sampled).expect("prepare sampled");
    let (rep, traces) = report::run_report(&prepared, true).expect("run sampled");
    let traces = traces.expect("traces");
    let figs = plot::run_figures(&traces, &rep.scenario);
    for k in sim_runner::StrategyKind::ALL {
        let f = figs
            .iter()
            .find(|f| f.file == format!("{k}_drive.svg"))
            .unwrap_or_else(|| panic!("{k}: no drive figure"));
        for label in [
            "command",
            "modelled F̂",
            "applied",
            "traction limit",
            "brake limit",
        ] {
            assert!(f.svg.contains(label), "{k}: no {label} in the drive figure");
        }
    }
    let overlay = figs
        .iter()
        .find(|f| f.file == "position_error_overlay.svg")
        .expect("overlay");
    for k in sim_runner::StrategyKind::ALL {
        assert!(overlay.svg.contains(k.as_str()), "{k} not in the overlay");
    }
    // The modelled force is recorded and differs from the applied one (the plant's lag is
    // integrated on the grid, the model holds F̂ of the latest sample).
    let tr = &traces.runs[0];
    assert_eq!(tr.f_model.len(), tr.u.len());
    assert_eq!(tr.command.len(), tr.u.len());
    let page = report_page::index_html(&rep, &figs);
    assert!(page.contains("tdobc_drive"));
}

/// The run page re-checks the drive-aware gain (n × 3n on [X; F]) in f64: the closed loop at
/// the augmented vertices and Theorem 2's certificate in its design coordinates; a reported
/// certificate that was tampered with fails.
#[test]
fn drive_aware_gain_is_rechecked_on_the_augmented_model() {
    let s = short_scenario_with(
        None,
        Some(serde_json::json!({ "period_s": 0.02, "delay_samples": 1,
            "drive_model": { "time_constant_s": 0.2, "delay_s": 0.04 } })),
    );
    let prepared = prepare(&s).expect("prepare drive-aware");
    let (mut rep, _) = report::run_report(&prepared, false).expect("run");
    assert_eq!(rep.synthesis.K.rows()[0].len(), 9, "K is n × 3n");
    let d = rep.synthesis.drive.clone().expect("drive-aware report");
    assert!(d.sampled_loop_spectral_radius < 1.0 && (d.horizon_s - 0.06).abs() < 1e-12);
    let c = report_page::certificate_summary(&rep).expect("re-check");
    let m = c.lmi.expect("an LMI was solved");
    assert!(c.passed && m.omega_max_eig < -m.omega_tolerance, "{m:?}");
    assert_eq!(c.eigs.len(), 9, "eigenvalues of A_a + B_a K");
    assert_eq!(
        c.max_real_eig.to_bits(),
        rep.synthesis.closed_loop_max_real_eig.to_bits()
    );
    // A destabilising K (the sign flipped): the re-check fails.
    let rows: Vec<Vec<f64>> = rep
        .synthesis
        .K
        .rows()
        .into_iter()
        .map(|r| r.into_iter().map(|x| -x).collect())
        .collect();
    rep.synthesis.K = lmi_synth::Matrix::from_rows(rows).expect("K");
    assert!(
        !report_page::certificate_summary(&rep)
            .expect("re-check")
            .passed
    );
}

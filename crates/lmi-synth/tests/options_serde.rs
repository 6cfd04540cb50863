//! SynthesisOptions and Synthesis as JSON (scenario `synthesis` section, docs/scenario.md#synthesis, docs/report.md#report-json).

use lmi_synth::*;

#[test]
fn options_from_json_with_defaults() {
    let o: SynthesisOptions = serde_json::from_str(r#"{ "margin": 1e-7 }"#).unwrap();
    assert_eq!(o.margin, 1e-7);
    assert_eq!(o.objective, Objective::default());
    let o: SynthesisOptions = serde_json::from_str(
        r#"{ "objective": { "kind": "feasibility", "lambda": 1e-5 }, "form": "full" }"#,
    )
    .unwrap();
    assert_eq!(o.objective, Objective::Feasibility { lambda: 1e-5 });
    assert_eq!(o.form, FormChoice::Full);
    let o: SynthesisOptions =
        serde_json::from_str(r#"{ "objective": { "kind": "min_gain", "decay_rate": 0.5, "h1_min": 1e-2 }, "solver": { "threads": 1 } }"#)
            .unwrap();
    assert_eq!(
        o.objective,
        Objective::MinGain {
            decay_rate: 0.5,
            h1_min: 1e-2
        }
    );
    assert_eq!(o.solver.threads, 1);
    assert!(serde_json::from_str::<SynthesisOptions>(r#"{ "margn": 1e-7 }"#).is_err());
    assert!(
        serde_json::from_str::<SynthesisOptions>(r#"{ "objective": { "kind": "min_lambda" } }"#)
            .is_err()
    );
}

#[test]
fn matrix_json_is_rows_and_rejects_ragged() {
    let m: Matrix = serde_json::from_str("[[1, 2, 3], [4, 5, 6]]").unwrap();
    assert_eq!((m.nrows(), m.ncols()), (2, 3));
    assert_eq!(m.get(1, 2), 6.0);
    assert_eq!(Matrix::from_faer(m.to_faer().as_ref()), m);
    assert!(serde_json::from_str::<Matrix>("[[1, 2], [3]]").is_err());
}

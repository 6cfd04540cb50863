//! The paper case (docs/reproduction.md#paper-case): n = 3, ρ = (1, 0.8, 0.6), v* = cruise speed.

use crate::common;
use lmi_synth::*;

#[test]
fn paper_case_min_gain_synthesizes_and_verifies() {
    let (B, LB, v) = common::paper_like(3, common::v_cruise());
    let s = synthesize(
        B.as_ref(),
        LB.as_ref(),
        std::slice::from_ref(&v),
        &SynthesisOptions::default(),
    )
    .unwrap();
    assert_eq!(s.status, "Solved");
    assert_eq!(s.form, Form::Reduced);
    assert!(s.verification.passed);
    assert!(s.verification.omega_max_eig < 0.0);
    let kmax = s.K.max_abs();
    assert!(kmax < 1e7 && kmax > 1e4, "max |K| = {kmax}");
    // Decay rate 1 s⁻¹ is certified.
    assert!(
        s.closed_loop_max_real_eig < -1.0,
        "{}",
        s.closed_loop_max_real_eig
    );
    // Independent re-check of the closed loop with the public verifier.
    let g = verify(&[v], s.K.to_faer().as_ref()).unwrap();
    assert!(g.stable);
    assert_eq!(g.closed_loop_max_real_eig, s.closed_loop_max_real_eig);
    // report.json names (docs/report.md#report-json).
    let j = serde_json::to_value(&s).unwrap();
    for k in [
        "K",
        "lambda",
        "status",
        "closed_loop_max_real_eig",
        "H1",
        "H2",
        "H3",
    ] {
        assert!(j.get(k).is_some(), "missing {k}");
    }
    assert_eq!(j["K"].as_array().unwrap().len(), 3);
    assert_eq!(j["K"][0].as_array().unwrap().len(), 6);
}

#[test]
fn paper_case_feasibility_form_full_and_reduced() {
    let (B, LB, v) = common::paper_like(3, common::v_cruise());
    for form in [FormChoice::Full, FormChoice::Reduced, FormChoice::Auto] {
        let o = SynthesisOptions {
            objective: Objective::Feasibility { lambda: 1e-5 },
            form,
            ..Default::default()
        };
        let s = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o).unwrap();
        assert!(s.verification.passed, "{form:?}");
        assert!(s.closed_loop_max_real_eig < 0.0);
        assert_eq!(s.lambda, 1e-5);
        if form == FormChoice::Auto {
            assert_eq!(s.form, Form::Eliminated);
        }
        // The feasibility form leaves K to wherever the interior point stops: on the full Ω
        // that is |K| ≈ 5e7 (docs/synthesis.md); the smaller forms land near 1e6.
        if form != FormChoice::Full {
            assert!(s.K.max_abs() < 1e7, "{form:?}: {}", s.K.max_abs());
        }
    }
}

/// Determinism: the same problem gives a bit-identical K on 1 and 2 threads.
#[test]
fn same_answer_on_one_and_two_threads() {
    let (B, LB, v) = common::paper_like(6, common::v_cruise());
    let mut answers = Vec::new();
    for threads in [1, 2] {
        let mut o = SynthesisOptions::default();
        o.solver.threads = threads;
        let s = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o).unwrap();
        answers.push((s.K, s.iterations, s.objective.to_bits()));
    }
    assert_eq!(answers[0], answers[1]);
}

//! `Objective::TwoStage`: eliminated LMI for H1 (min trace above the floor), then the Finsler
//! gain by bisection (docs/synthesis.md, section 2.1).

use crate::common;
use faer::Mat;
use lmi_synth::*;
use proptest::prelude::*;

fn two_stage() -> SynthesisOptions {
    SynthesisOptions {
        objective: Objective::TwoStage {
            decay_rate: 1.0,
            h1_min: 1e-3,
        },
        ..Default::default()
    }
}

#[test]
fn paper_case_two_stage_synthesizes_and_verifies() {
    let (B, LB, v) = common::paper_like(3, common::v_cruise());
    let s = synthesize(
        B.as_ref(),
        LB.as_ref(),
        std::slice::from_ref(&v),
        &two_stage(),
    )
    .unwrap();
    assert_eq!(s.status, "Solved");
    assert_eq!(s.form, Form::Eliminated);
    assert!(s.verification.passed);
    assert!(s.verification.omega_max_eig < -s.verification.omega_tolerance);
    let kmax = s.K.max_abs();
    assert!(kmax < 1e7 && kmax > 1e4, "max |K| = {kmax}");
    assert!(
        s.closed_loop_max_real_eig < -1.0,
        "{}",
        s.closed_loop_max_real_eig
    );
    let g = verify(std::slice::from_ref(&v), s.K.to_faer().as_ref()).unwrap();
    assert_eq!(g.closed_loop_max_real_eig, s.closed_loop_max_real_eig);
    // K = H3·H1⁻¹ with the Finsler H3 = −(σ/2)·Bρᵀ: H3 is a negative multiple of Bρᵀ.
    let (H1, H3) = (s.H1.unwrap().to_faer(), s.H3.unwrap().to_faer());
    let ratio = H3[(0, 3)] / v.B_rho[(3, 0)];
    assert!(ratio < 0.0);
    let diff = &H3 - v.B_rho.transpose() * faer::Scale(ratio);
    assert!(diff.norm_max() <= 1e-12 * H3.norm_max(), "{diff:?}");
    let kh = s.K.to_faer() * &H1 - &H3;
    assert!(kh.norm_max() <= 1e-8 * H3.norm_max());
    // The objective is trace(H1), and the floor holds.
    let tr: f64 = (0..6).map(|i| H1[(i, i)]).sum();
    assert!(
        (s.objective - tr).abs() <= 1e-6 * tr,
        "{} vs {tr}",
        s.objective
    );
    assert!(s.verification.H1_min_eig >= 1e-3 * (1.0 - 1e-5));
    assert_eq!(s.gain_bound, None);
}

/// Well posed: the gain does not follow the strictness margin ε (unlike min-λ).
#[test]
fn two_stage_gain_converges_as_margin_shrinks() {
    let (B, LB, v) = common::paper_like(3, common::v_cruise());
    let k = |margin: f64| {
        let o = SynthesisOptions {
            margin,
            ..two_stage()
        };
        synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o)
            .unwrap()
            .K
            .max_abs()
    };
    let (k5, k7, k8) = (k(1e-5), k(1e-7), k(1e-8));
    assert!((k7 - k8).abs() <= 1e-3 * k8, "{k7} vs {k8}");
    assert!((k5 - k8).abs() <= 1e-2 * k8, "{k5} vs {k8}");
}

#[test]
fn two_stage_robust_over_eight_vertices() {
    let (Bu, LB, vertices) = common::robust_n2();
    let s = synthesize(Bu.as_ref(), LB.as_ref(), &vertices, &two_stage()).unwrap();
    assert_eq!(s.n_vertices, 8);
    assert!(s.verification.passed);
    for (i, v) in vertices.iter().enumerate() {
        let g = verify(std::slice::from_ref(v), s.K.to_faer().as_ref()).unwrap();
        assert!(
            g.closed_loop_max_real_eig < -1.0,
            "vertex {i}: {}",
            g.closed_loop_max_real_eig
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    /// Train-like plants: the two-stage objective succeeds and certifies the decay rate.
    #[test]
    fn random_train_plants_two_stage((m, kappa, b, rho, lb) in common::train_case()) {
        let (B, LB, v) = common::train_like(&m, kappa, b, &rho, lb);
        let s = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &two_stage())
            .unwrap_or_else(|e| panic!("{e}"));
        prop_assert!(s.verification.passed);
        prop_assert!(s.closed_loop_max_real_eig < -1.0, "{}", s.closed_loop_max_real_eig);
        // The floor holds to Clarabel's feasibility tolerance (1e-8 on its equilibrated
        // data; 1.7e-6 relative below the floor was seen on one plant).
        prop_assert!(s.verification.H1_min_eig >= 1e-3 * (1.0 - 1e-5), "{}", s.verification.H1_min_eig);
        // No bound on |K| here: TwoStage does not minimise the gain, and on these plants its
        // largest |K_ij| ranged from 1.5× to 54× MinGain's (up to 1.7e7, 150 random cases;
        // docs/synthesis.md §2.1). The paper case's |K| < 1e7 is checked above.
        prop_assert!(s.K.max_abs().is_finite());
    }
}

/// n = 2: unit 0's position and speed are an unstable, unreachable pair (zero input column).
#[test]
fn unstabilizable_plant_is_infeasible_for_two_stage() {
    let mut A = Mat::<f64>::zeros(4, 4);
    A[(0, 2)] = 1.0;
    A[(2, 2)] = 0.5;
    A[(1, 3)] = 1.0;
    A[(3, 1)] = -1.0;
    A[(3, 3)] = -0.2;
    let B = Mat::from_fn(4, 2, |i, j| if i == 2 + j { 1.0 } else { 0.0 });
    let B_rho = Mat::from_fn(4, 2, |i, j| if j == 0 { 0.0 } else { B[(i, j)] });
    let LB = Mat::identity(2, 2);
    let o = SynthesisOptions {
        lambda: Some(1.0),
        ..two_stage()
    };
    match synthesize(B.as_ref(), LB.as_ref(), &[PlantVertex { A, B_rho }], &o) {
        Err(SynthError::Infeasible { report }) => {
            assert!(report.status.contains("Infeasible"), "{}", report.status)
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
}

#[test]
fn two_stage_bad_options_are_typed_errors() {
    let (B, LB, v) = common::paper_like(2, common::v_cruise());
    let vs = std::slice::from_ref(&v);
    let o = SynthesisOptions {
        objective: Objective::TwoStage {
            decay_rate: 0.0,
            h1_min: 1e-3,
        },
        ..Default::default()
    };
    let e = synthesize(B.as_ref(), LB.as_ref(), vs, &o).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "objective.decay_rate"),
        "{e}"
    );
    for form in [FormChoice::Full, FormChoice::Reduced] {
        let o = SynthesisOptions {
            form,
            ..two_stage()
        };
        let e = synthesize(B.as_ref(), LB.as_ref(), vs, &o).unwrap_err();
        assert!(
            matches!(e, SynthError::InvalidInput { ref field, .. } if field == "form"),
            "{e}"
        );
    }
    // L·B not symmetric positive definite: the eliminated form does not apply.
    let bad = -LB.clone();
    let e = synthesize(B.as_ref(), bad.as_ref(), vs, &two_stage()).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "form"),
        "{e}"
    );
    let j: SynthesisOptions = serde_json::from_str(
        r#"{ "objective": { "kind": "two_stage", "decay_rate": 0.5, "h1_min": 1e-2 } }"#,
    )
    .unwrap();
    assert_eq!(
        j.objective,
        Objective::TwoStage {
            decay_rate: 0.5,
            h1_min: 1e-2
        }
    );
}

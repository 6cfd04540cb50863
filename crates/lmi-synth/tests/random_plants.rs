//! Random stabilizable plants synthesize and verify; an unstabilizable one is infeasible.

use crate::common;

use faer::Mat;
use lmi_synth::*;
use proptest::prelude::*;

/// A random plant with n inputs and 2n states, matched disturbance (B = B_u) and
/// Bρ = B_u·diag(ρ): generically controllable, hence stabilizable.
fn plant(
    n: usize,
    a: &[f64],
    b: &[f64],
    rho: &[f64],
    l: &[f64],
) -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let nx = 2 * n;
    let A = Mat::from_fn(nx, nx, |i, j| a[i * nx + j]);
    let Bu = Mat::from_fn(nx, n, |i, j| {
        b[i * n + j] + if i == n + j { 2.0 } else { 0.0 }
    });
    let B_rho = Mat::from_fn(nx, n, |i, j| Bu[(i, j)] * rho[j]);
    let LB = Mat::from_fn(n, n, |i, j| if i == j { l[i] } else { 0.0 });
    (Bu, LB, PlantVertex { A, B_rho })
}

/// σ_min/σ_max of [B AB], the controllability matrix of a plant with 2n states and n inputs
/// (full rank is enough for controllability: the plant then reaches every state in two steps).
fn controllability_ratio(A: &Mat<f64>, B: &Mat<f64>) -> f64 {
    let (nx, n) = (B.nrows(), B.ncols());
    let AB = A * B;
    let C = Mat::from_fn(
        nx,
        2 * n,
        |i, j| if j < n { B[(i, j)] } else { AB[(i, j - n)] },
    );
    let s = C
        .singular_values()
        .expect("an SVD of a small finite matrix");
    s[s.len() - 1] / s[0]
}

fn case() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (1usize..=2).prop_flat_map(|n| {
        (
            Just(n),
            prop::collection::vec(-2.0f64..2.0, 4 * n * n),
            prop::collection::vec(-0.5f64..0.5, 2 * n * n),
            prop::collection::vec(0.5f64..1.0, n),
            prop::collection::vec(0.5f64..2.0, n),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// Generic plants: the paper's form (feasibility) must succeed for every stabilizable
    /// plant with a matched disturbance (the eliminated LMI does not depend on λ then).
    #[test]
    fn random_plants_synthesize_and_verify((n, a, b, rho, l) in case()) {
        let (B, LB, v) = plant(n, &a, &b, &rho, &l);
        // Controllable, not nearly uncontrollable: for a draw such as A = [[1.30, 0.29],
        // [−0.42, −0.44]], B = [−0.33, 1.85]ᵀ, [B AB] has σ_min/σ_max = 0.0016 and the interior
        // point method stalls (InsufficientProgress, a typed error), as it may for any plant
        // that close to losing controllability.
        prop_assume!(controllability_ratio(&v.A, &B) > 1e-2);
        for form in [FormChoice::Auto, FormChoice::Reduced] {
            let o = SynthesisOptions { objective: Objective::Feasibility { lambda: 1.0 }, form, ..Default::default() };
            let s = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o)
                .unwrap_or_else(|e| panic!("{form:?}: {e}"));
            prop_assert!(s.verification.passed);
            prop_assert!(s.verification.omega_max_eig < 0.0);
            prop_assert!(s.closed_loop_max_real_eig < 0.0);
            let g = verify(std::slice::from_ref(&v), s.K.to_faer().as_ref()).unwrap();
            prop_assert!(g.stable);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]

    /// Train-like plants: the default objective (decay rate 1, minimum gain) succeeds,
    /// certifies the decay rate and bounds ‖K‖₂.
    #[test]
    fn random_train_plants_min_gain((m, kappa, b, rho, lb) in common::train_case()) {
        let (B, LB, v) = common::train_like(&m, kappa, b, &rho, lb);
        let s = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &SynthesisOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        prop_assert!(s.verification.passed);
        prop_assert!(s.closed_loop_max_real_eig < -1.0);
        let k = s.K.to_faer();
        let smax = k.singular_values().unwrap()[0];
        prop_assert!(smax <= s.gain_bound.unwrap() * (1.0 + 1e-6));
        prop_assert!(s.K.max_abs() < 1e7);
    }
}

/// n = 2: unit 0's position and speed are an unstable, unreachable pair (zero input column).
fn unstabilizable() -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let mut A = Mat::<f64>::zeros(4, 4);
    // States (x0, x1, v0, v1): x0' = v0, v0' = 0.5·v0 (unstable), unit 1 a stable oscillator.
    A[(0, 2)] = 1.0;
    A[(2, 2)] = 0.5;
    A[(1, 3)] = 1.0;
    A[(3, 1)] = -1.0;
    A[(3, 3)] = -0.2;
    let B = Mat::from_fn(4, 2, |i, j| if i == 2 + j { 1.0 } else { 0.0 });
    let B_rho = Mat::from_fn(4, 2, |i, j| if j == 0 { 0.0 } else { B[(i, j)] });
    let LB = Mat::identity(2, 2);
    (B, LB, PlantVertex { A, B_rho })
}

#[test]
fn unstabilizable_plant_is_infeasible_not_solved() {
    let (B, LB, v) = unstabilizable();
    for objective in [Objective::default(), Objective::Feasibility { lambda: 1.0 }] {
        let o = SynthesisOptions {
            objective: objective.clone(),
            lambda: Some(1.0),
            ..Default::default()
        };
        match synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o) {
            Err(SynthError::Infeasible { report }) => {
                assert!(
                    report.status.contains("Infeasible"),
                    "{objective:?}: {}",
                    report.status
                )
            }
            other => panic!("{objective:?}: expected Infeasible, got {other:?}"),
        }
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let (B, LB, v) = unstabilizable();
    let o = SynthesisOptions::default();
    let e = synthesize(B.as_ref(), LB.as_ref(), &[], &o).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "vertices"),
        "{e}"
    );
    let short = Mat::<f64>::zeros(3, 2);
    let e = synthesize(short.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "B"),
        "{e}"
    );
    let mut nan = v.clone();
    nan.A[(1, 1)] = f64::NAN;
    let e = synthesize(B.as_ref(), LB.as_ref(), &[nan], &o).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "vertices[0].A"),
        "{e}"
    );
    let o = SynthesisOptions {
        margin: -1.0,
        ..Default::default()
    };
    let e = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "margin"),
        "{e}"
    );
    let o = SynthesisOptions {
        objective: Objective::Feasibility { lambda: 0.0 },
        ..Default::default()
    };
    let e = synthesize(B.as_ref(), LB.as_ref(), std::slice::from_ref(&v), &o).unwrap_err();
    assert!(
        matches!(e, SynthError::InvalidInput { ref field, .. } if field == "lambda"),
        "{e}"
    );
}

//! The normal-equations method (docs/synthesis.md#normal-equations) against Clarabel on the
//! default min-gain objective: the same optimum (γ to 1e-5, max|K| to 1 %), a verified
//! certificate, and `SdpMethod::Auto` choosing as documented.
//!
//! The larger plants (n = 12 and 24, minutes with Clarabel) are in the ignored test at the
//! end: `cargo test --release -p lmi-synth --test integration normal_equations:: -- --ignored`.

use crate::common;
use faer::Mat;
use lmi_synth::lmi::SdpMethod;
use lmi_synth::*;

fn with(method: SdpMethod) -> SynthesisOptions {
    let mut o = SynthesisOptions::default();
    o.solver.method = method;
    o
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Solves with both methods and checks that they agree; returns (Clarabel, normal equations).
fn both(
    B: &Mat<f64>,
    LB: &Mat<f64>,
    vertices: &[PlantVertex],
    what: &str,
) -> (Synthesis, Synthesis) {
    let c = synthesize(
        B.as_ref(),
        LB.as_ref(),
        vertices,
        &with(SdpMethod::Clarabel),
    )
    .unwrap_or_else(|e| panic!("{what}, Clarabel: {e}"));
    let ne = synthesize(
        B.as_ref(),
        LB.as_ref(),
        vertices,
        &with(SdpMethod::NormalEquations),
    )
    .unwrap_or_else(|e| panic!("{what}, normal equations: {e}"));
    for s in [&c, &ne] {
        assert_eq!(s.status, "Solved", "{what}");
        assert!(s.verification.passed, "{what}");
        assert!(s.verification.omega_max_eig < 0.0, "{what}");
        // α = 1 is certified at every vertex.
        assert!(
            s.closed_loop_max_real_eig < -1.0,
            "{what}: {}",
            s.closed_loop_max_real_eig
        );
    }
    let (kc, kn) = (c.K.max_abs(), ne.K.max_abs());
    eprintln!(
        "{what}: γ {:.8e} / {:.8e}, max|K| {kc:.6e} / {kn:.6e} ({:+.3} %), iterations {} / {}",
        c.objective,
        ne.objective,
        100.0 * (kn - kc) / kc,
        c.iterations,
        ne.iterations
    );
    assert!(
        rel(ne.objective, c.objective) < 1e-5,
        "{what}: γ {} vs {}",
        ne.objective,
        c.objective
    );
    assert!(rel(kn, kc) < 0.01, "{what}: max|K| {kn} vs {kc}");
    (c, ne)
}

#[test]
fn same_optimum_as_clarabel_n3_n6() {
    for n in [3, 6] {
        let (B, LB, v) = common::paper_like(n, common::v_cruise());
        both(&B, &LB, &[v], &format!("n = {n}"));
    }
}

#[test]
fn same_optimum_as_clarabel_robust_n2_eight_vertices() {
    let (Bu, LB, vertices) = common::robust_n2();
    let (_, ne) = both(&Bu, &LB, &vertices, "robust n = 2, 8 vertices");
    assert_eq!(ne.verification.gain.max_real_eig.len(), 8);
}

#[test]
fn same_optimum_as_clarabel_train_like_plants() {
    // Stiffer and softer couplers, light and heavy damping, slow and fast observers.
    for (kappa, b, lb) in [(2e4, 0.01, 1e4), (2e5, 0.2, 1e5), (8e4, 0.05, 3e4)] {
        let m = [6e4, 1.5e5, 9e4, 1.2e5];
        let rho = [1.0, 0.7, 0.5, 0.9];
        let (B, LB, v) = common::train_like(&m, kappa, b, &rho, lb);
        both(
            &B,
            &LB,
            &[v],
            &format!("n = 4, κ = {kappa:e}, b = {b}, l_b = {lb:e}"),
        );
    }
}

#[test]
fn auto_picks_by_n() {
    // Below NORMAL_EQUATIONS_MIN_N: Clarabel, bit for bit (the paper case's reports rely on it).
    let (B, LB, v) = common::paper_like(3, common::v_cruise());
    let vs = [v];
    let auto = synthesize(B.as_ref(), LB.as_ref(), &vs, &SynthesisOptions::default()).unwrap();
    let c = synthesize(B.as_ref(), LB.as_ref(), &vs, &with(SdpMethod::Clarabel)).unwrap();
    assert_eq!(auto.K, c.K);
    assert_eq!(auto.iterations, c.iterations);
    // From NORMAL_EQUATIONS_MIN_N on: the normal equations, bit for bit.
    let n = NORMAL_EQUATIONS_MIN_N;
    let (B, LB, v) = common::paper_like(n, common::v_cruise());
    let vs = [v];
    let auto = synthesize(B.as_ref(), LB.as_ref(), &vs, &SynthesisOptions::default()).unwrap();
    let ne = synthesize(
        B.as_ref(),
        LB.as_ref(),
        &vs,
        &with(SdpMethod::NormalEquations),
    )
    .unwrap();
    assert_eq!(auto.K, ne.K);
    assert_eq!(auto.iterations, ne.iterations);
    assert!(auto.verification.passed);
}

#[test]
fn auto_leaves_an_infeasible_problem_to_clarabel() {
    // h1_min = 1 is infeasible (docs/synthesis.md#objectives): the normal equations cannot
    // certify that, Clarabel does, and Auto reports Clarabel's verdict.
    let n = NORMAL_EQUATIONS_MIN_N;
    let (B, LB, v) = common::paper_like(n, common::v_cruise());
    let o = SynthesisOptions {
        objective: Objective::MinGain {
            decay_rate: 1.0,
            h1_min: 1.0,
        },
        ..Default::default()
    };
    let e = synthesize(B.as_ref(), LB.as_ref(), &[v], &o).unwrap_err();
    assert!(matches!(e, SynthError::Infeasible { .. }), "{e}");
}

#[test]
fn deterministic_normal_equations() {
    let (B, LB, v) = common::paper_like(6, common::v_cruise());
    let vs = [v];
    let a = synthesize(
        B.as_ref(),
        LB.as_ref(),
        &vs,
        &with(SdpMethod::NormalEquations),
    )
    .unwrap();
    let b = synthesize(
        B.as_ref(),
        LB.as_ref(),
        &vs,
        &with(SdpMethod::NormalEquations),
    )
    .unwrap();
    assert_eq!(a.K, b.K);
    assert_eq!(a.objective.to_bits(), b.objective.to_bits());
}

/// n = 12 and 24 against Clarabel (about 2 minutes of Clarabel at n = 24 on 2 cores).
#[test]
#[ignore]
fn same_optimum_as_clarabel_n12_n24() {
    for n in [12, 24] {
        let (B, LB, v) = common::paper_like(n, common::v_cruise());
        let (c, ne) = both(&B, &LB, &[v], &format!("n = {n}"));
        eprintln!(
            "n = {n}: wall time Clarabel {:.2} s, normal equations {:.2} s",
            c.wall_time_s, ne.wall_time_s
        );
    }
}

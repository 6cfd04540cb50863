//! The LMI layer against problems with known answers (checks the svec convention).

use faer::{Mat, mat};
use lmi_synth::lmi::svec::{smat, svec};
use lmi_synth::lmi::*;

#[test]
fn svec_round_trip_and_inner_product() {
    let x = mat![[1.0, 2.0, 3.0], [2.0, 4.0, 5.0], [3.0, 5.0, 6.0]];
    let y = mat![[2.0, -1.0, 0.5], [-1.0, 3.0, 1.0], [0.5, 1.0, -2.0]];
    let (sx, sy) = (svec(&x), svec(&y));
    assert_eq!(sx.len(), 6);
    // Column-major upper triangle: (0,0), (0,1), (1,1), (0,2), (1,2), (2,2).
    assert_eq!(sx[0], 1.0);
    assert!((sx[1] - 2.0 * 2f64.sqrt()).abs() < 1e-15);
    assert_eq!(sx[2], 4.0);
    let tr: f64 = (0..3).map(|i| (&x * &y)[(i, i)]).sum();
    let ip: f64 = sx.iter().zip(&sy).map(|(a, b)| a * b).sum();
    assert!((tr - ip).abs() < 1e-12);
    assert!((smat(&sx, 3) - &x).norm_max() < 1e-14);
}

/// min t s.t. [[t, a], [a, 1]] ⪰ 0 has t* = a²: an off-diagonal block scaled wrongly
/// (by 1 or 2 instead of √2 in svec) would give a different optimum.
#[test]
fn schur_complement_optimum_is_exact() {
    for a in [0.5, 2.0, -3.0] {
        let mut lmi = LmiProblem::new();
        let t = lmi.scalar();
        let mut F = BlockMatrix::new(&[1, 1]);
        F.set(0, 0, t.expr())
            .set(1, 0, Expr::constant(mat![[a]]))
            .set(1, 1, Expr::identity(1, 1.0));
        lmi.add("schur", &F, Sense::Psd, 0.0).unwrap();
        lmi.minimize_scalar(t, 1.0);
        let s = lmi.solve(&SolverOptions::default()).unwrap();
        assert!(s.is_solved());
        assert!(
            (s.value(t)[(0, 0)] - a * a).abs() < 1e-6 * (1.0 + a * a),
            "a = {a}: {}",
            s.value(t)[(0, 0)]
        );
    }
}

/// min trace(X) s.t. X ⪰ C has X* = C; and a full variable Y with [[I, Yᵀ], [Y, I]] ⪰ 0
/// maximising ⟨G, Y⟩ gives the polar factor of G (‖Y‖₂ ≤ 1).
#[test]
fn matrix_variables_round_trip() {
    let C = mat![[2.0, 0.3, -0.1], [0.3, 1.0, 0.2], [-0.1, 0.2, 0.5]];
    let mut lmi = LmiProblem::new();
    let X = lmi.symmetric(3);
    lmi.add(
        "X >= C",
        &BlockMatrix::single(X.expr() - Expr::constant(C.clone())),
        Sense::Psd,
        0.0,
    )
    .unwrap();
    lmi.minimize_trace(X, 1.0);
    let s = lmi.solve(&SolverOptions::default()).unwrap();
    assert!(s.is_solved());
    assert!((s.value(X) - &C).norm_max() < 1e-6);

    // Y (2×3) with ‖Y‖₂ ≤ 1 maximising Σ G∘Y: Y* = U Vᵀ of G's thin SVD, value = nuclear norm.
    let G = mat![[1.0, 2.0, 0.0], [0.0, 1.0, -1.0]];
    let mut lmi = LmiProblem::new();
    let Y = lmi.full(2, 3);
    let mut F = BlockMatrix::new(&[3, 2]);
    F.set(0, 0, Expr::identity(3, 1.0))
        .set(1, 0, Y.expr())
        .set(1, 1, Expr::identity(2, 1.0));
    lmi.add("norm", &F, Sense::Psd, 0.0).unwrap();
    // Objective −Σ G∘Y through a scalar epigraph: t ≤ Σ G∘Y is linear, write it as a 1×1 LMI.
    let t = lmi.scalar();
    let mut e = -1.0 * t.expr();
    for i in 0..2 {
        for j in 0..3 {
            if G[(i, j)] != 0.0 {
                let l = Mat::from_fn(1, 2, |_, k| if k == i { G[(i, j)] } else { 0.0 });
                let r = Mat::from_fn(3, 1, |k, _| if k == j { 1.0 } else { 0.0 });
                e = e + Expr::product(1.0, Some(l), Y, false, Some(r));
            }
        }
    }
    lmi.add("epigraph", &BlockMatrix::single(e), Sense::Psd, 0.0)
        .unwrap();
    lmi.minimize_scalar(t, -1.0);
    let s = lmi.solve(&SolverOptions::default()).unwrap();
    assert!(s.is_solved());
    let nuclear: f64 = G.singular_values().unwrap().iter().sum();
    assert!(
        (-s.objective - nuclear).abs() < 1e-6,
        "{} vs {nuclear}",
        -s.objective
    );
}

#[test]
fn shape_errors_are_typed() {
    let mut lmi = LmiProblem::new();
    let X = lmi.symmetric(2);
    let mut F = BlockMatrix::new(&[3]);
    F.set(0, 0, X.expr());
    let e = lmi.add("bad", &F, Sense::Psd, 0.0).unwrap_err();
    assert!(
        matches!(
            e,
            LmiError::BlockShape {
                rows: 2,
                exp_rows: 3,
                ..
            }
        ),
        "{e}"
    );
    let mut other = LmiProblem::new();
    let _ = other.symmetric(5);
    let Z = other.symmetric(2);
    let e = lmi
        .add("foreign", &BlockMatrix::single(Z.expr()), Sense::Psd, 0.0)
        .unwrap_err();
    assert!(matches!(e, LmiError::ForeignVariable { .. }), "{e}");
    let e = lmi
        .add(
            "margin",
            &BlockMatrix::single(X.expr()),
            Sense::Psd,
            f64::NAN,
        )
        .unwrap_err();
    assert!(matches!(e, LmiError::BadMargin { .. }), "{e}");
}

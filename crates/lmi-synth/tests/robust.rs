//! Robust synthesis: one certificate over ρ̂ ∈ Π[ρ_min,i, 1] × v* ∈ [v_lo, v_hi].

use crate::common;
use faer::Mat;
use lmi_synth::*;

#[test]
fn one_certificate_for_every_vertex_n2() {
    let (Bu, LB, vertices) = common::robust_n2();
    assert_eq!(vertices.len(), 8);
    let s = synthesize(
        Bu.as_ref(),
        LB.as_ref(),
        &vertices,
        &SynthesisOptions::default(),
    )
    .unwrap();
    assert_eq!(s.n_vertices, 8);
    assert_eq!(s.form, Form::Reduced);
    assert!(s.verification.passed);
    assert_eq!(s.verification.gain.max_real_eig.len(), 8);
    for (i, v) in vertices.iter().enumerate() {
        let g = verify(std::slice::from_ref(v), s.K.to_faer().as_ref()).unwrap();
        assert!(
            g.closed_loop_max_real_eig < -1.0,
            "vertex {i}: {}",
            g.closed_loop_max_real_eig
        );
    }
    // A vertex inside the box is covered too (convexity of the certificate in (A, Bρ)).
    let mid = PlantVertex {
        A: common::model(&[9.58e4, 9.56e4], &[1.0, 1.0])
            .error_model(16.0)
            .A
            .clone(),
        B_rho: Mat::from_fn(4, 2, |i, j| Bu[(i, j)] * [0.8, 0.9][j]),
    };
    let g = verify(&[mid], s.K.to_faer().as_ref()).unwrap();
    assert!(g.stable);
}

#[test]
fn too_many_vertices_is_a_clear_error() {
    let Bu = Mat::<f64>::zeros(20, 10);
    let e = robust_vertices(
        Bu.as_ref(),
        &[0.5; 10],
        [1.0, 2.0],
        |_| Mat::zeros(20, 20),
        256,
    )
    .unwrap_err();
    match e {
        SynthError::TooManyVertices { count, limit } => assert_eq!((count, limit), (2048, 256)),
        other => panic!("{other}"),
    }
    // Fixed coordinates contribute one value each.
    let v = robust_vertices(
        Bu.as_ref(),
        &[1.0; 10],
        [1.0, 1.0],
        |_| Mat::zeros(20, 20),
        1,
    )
    .unwrap();
    assert_eq!(v.len(), 1);
}

//! Construction and the checked methods reject bad input with typed errors.

use dobc::{DiscreteObserver, Observer, ObserverError, Strategy, iss_bound};
use faer::{Mat, mat};

fn plant() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    (
        mat![[0.0, 1.0], [-1.0, -0.5]],
        mat![[0.0], [2.0]],
        mat![[0.0, 1.5]],
    )
}

#[test]
fn valid_plant_builds_for_every_strategy() {
    let (A, B, L) = plant();
    for s in [
        Strategy::Tdobc,
        Strategy::IdobcOracle { c: 0.0, delta: 1.0 },
        Strategy::IdobcCausal {
            c: 1.0,
            delta: 1.0,
            ell: 3.0,
        },
    ] {
        let o = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
        assert_eq!((o.nx(), o.m()), (2, 1));
        assert_eq!(o.lb()[(0, 0)], 3.0);
        assert_eq!(
            o.state_len(),
            if matches!(s, Strategy::IdobcCausal { .. }) {
                2
            } else {
                1
            }
        );
    }
}

#[test]
fn wrong_shapes_are_named() {
    let (A, B, L) = plant();
    let L3 = mat![[0.0, 1.0, 2.0]];
    let err = Observer::new(A.as_ref(), B.as_ref(), L3.as_ref(), Strategy::Tdobc).unwrap_err();
    assert_eq!(
        err,
        ObserverError::Dimension {
            name: "L",
            expected_rows: 1,
            expected_cols: 2,
            rows: 1,
            cols: 3
        }
    );
    let B3 = mat![[0.0], [1.0], [2.0]];
    let err = Observer::new(A.as_ref(), B3.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap_err();
    assert!(
        matches!(err, ObserverError::Dimension { name: "B", .. }),
        "{err}"
    );
    let E = Mat::<f64>::zeros(0, 0);
    let err = Observer::new(E.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap_err();
    assert!(
        matches!(err, ObserverError::Empty { name: "A", .. }),
        "{err}"
    );
}

#[test]
fn non_finite_entries_and_parameters_are_named() {
    let (mut A, B, L) = plant();
    A[(1, 0)] = f64::NAN;
    let err = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap_err();
    assert!(
        matches!(
            err,
            ObserverError::NonFiniteEntry {
                name: "A",
                row: 1,
                col: 0,
                ..
            }
        ),
        "{err}"
    );
    let (A, B, L) = plant();
    let cases = [
        (
            Strategy::IdobcOracle {
                c: -1.0,
                delta: 1.0,
            },
            "c",
        ),
        (Strategy::IdobcOracle { c: 1.0, delta: 0.0 }, "delta"),
        (
            Strategy::IdobcCausal {
                c: 1.0,
                delta: f64::INFINITY,
                ell: 1.0,
            },
            "delta",
        ),
        (
            Strategy::IdobcCausal {
                c: 1.0,
                delta: 1.0,
                ell: -2.0,
            },
            "ell",
        ),
    ];
    for (s, field) in cases {
        let err = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap_err();
        assert!(
            matches!(err, ObserverError::InvalidParameter { name, .. } if name == field),
            "{err}"
        );
        assert!(err.to_string().contains(field));
    }
}

#[test]
fn non_hurwitz_and_rank_deficient_are_rejected() {
    let (A, B, _) = plant();
    let L = mat![[0.0, -1.0]]; // L·B = −2
    let err = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap_err();
    assert_eq!(err, ObserverError::NotHurwitz { re: -2.0, im: 0.0 });
    // A rotation: L·B = [[0, 1], [−1, 0]] has eigenvalues ±i, on the axis.
    let A2 = Mat::<f64>::identity(2, 2) * -1.0;
    let B2 = Mat::<f64>::identity(2, 2);
    let L2 = mat![[0.0, 1.0], [-1.0, 0.0]];
    let err = Observer::new(A2.as_ref(), B2.as_ref(), L2.as_ref(), Strategy::Tdobc).unwrap_err();
    assert!(matches!(err, ObserverError::NotHurwitz { .. }), "{err}");
    let Bs = mat![[1.0, 2.0], [2.0, 4.0]];
    let err = Observer::new(A2.as_ref(), Bs.as_ref(), L2.as_ref(), Strategy::Tdobc).unwrap_err();
    assert!(
        matches!(
            err,
            ObserverError::RankDeficient {
                rows: 2,
                cols: 2,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn checked_methods_report_lengths_and_missing_oracle_error() {
    let (A, B, L) = plant();
    let o = Observer::new(
        A.as_ref(),
        B.as_ref(),
        L.as_ref(),
        Strategy::IdobcOracle { c: 1.0, delta: 1.0 },
    )
    .unwrap();
    let mut z = [0.0];
    let mut dz = [0.0];
    o.init(&[0.0, 0.0], &mut z);
    let err = o
        .try_derivative(&z, &[0.0, 0.0], &[0.0], None, &mut dz)
        .unwrap_err();
    assert_eq!(err, ObserverError::MissingOracleError);
    let err = o
        .try_derivative(&z, &[0.0], &[0.0], Some(&[0.0]), &mut dz)
        .unwrap_err();
    assert_eq!(
        err,
        ObserverError::SliceLength {
            name: "X",
            len: 1,
            expected: 2
        }
    );
    // Unchecked: None means no switching term, i.e. exactly TDOBC.
    let t = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap();
    let (mut a, mut b) = ([0.0], [0.0]);
    o.derivative(&[0.3], &[0.1, 0.2], &[0.5], None, &mut a);
    t.derivative(&[0.3], &[0.1, 0.2], &[0.5], None, &mut b);
    assert_eq!(a, b);
    let mut disc = DiscreteObserver::new(o, &[0.0, 0.0]);
    assert_eq!(
        disc.try_step(1e-3, &[0.0, 0.0], &[0.0], None).unwrap_err(),
        ObserverError::MissingOracleError
    );
    let err = disc
        .try_step(-1.0, &[0.0, 0.0], &[0.0], Some(&[0.0]))
        .unwrap_err();
    assert!(
        matches!(err, ObserverError::InvalidParameter { name: "dt", .. }),
        "{err}"
    );
}

#[test]
fn iss_bound_rejects_bad_parameters() {
    let LB = mat![[1.0]];
    let Q = mat![[1.0]];
    for (eps, c, th, field) in [
        (-1.0, 0.0, 0.5, "eps"),
        (0.0, -1.0, 0.5, "c"),
        (0.0, 0.0, 1.0, "vartheta"),
        (0.0, 0.0, 0.0, "vartheta"),
    ] {
        let err = iss_bound(LB.as_ref(), Q.as_ref(), eps, c, th).unwrap_err();
        assert!(
            matches!(err, ObserverError::InvalidParameter { name, .. } if name == field),
            "{err}"
        );
    }
    let Qbad = mat![[-1.0]];
    assert!(matches!(
        iss_bound(LB.as_ref(), Qbad.as_ref(), 0.1, 0.1, 0.5),
        Err(ObserverError::NotPositiveDefinite { .. })
    ));
    let Qasym = mat![[1.0, 0.5], [0.0, 1.0]];
    let LB2 = Mat::<f64>::identity(2, 2);
    assert!(matches!(
        iss_bound(LB2.as_ref(), Qasym.as_ref(), 0.1, 0.1, 0.5),
        Err(ObserverError::NotPositiveDefinite { .. })
    ));
}

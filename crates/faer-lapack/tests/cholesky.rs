//! `dpotrf_` and `dpotrs_`: reconstruction `A = L Lᵀ` / `Uᵀ U`, solve
//! residuals, untouched other triangle and padding, `info` codes.

use crate::common;

use common::*;
use faer_lapack as _;

const SIZES: [usize; 7] = [0, 1, 2, 5, 17, 64, 150];

fn upper(c: u8) -> bool {
    c == b'U' || c == b'u'
}

fn potrf(uplo: u8, a: &mut Padded) -> i32 {
    let (n, lda) = (a.rows as i32, a.ld_i32());
    let mut info = 99;
    unsafe { dpotrf_(&ch(uplo), &n, a.ptr_mut(), &lda, &mut info) };
    info
}

/// Strict "other" triangle of `a` (relative to `uplo`) set to `v`.
fn fill_other(a: &mut Padded, up: bool, v: f64) {
    let n = a.rows;
    for j in 0..n {
        for i in 0..n {
            if (up && i > j) || (!up && i < j) {
                a.set(i, j, v);
            }
        }
    }
}

/// Factor entry F(i, j) with `A = F Fᵀ` (F = L, or F = Uᵀ).
fn factor_entry(f: &Padded, up: bool, i: usize, j: usize) -> f64 {
    if up {
        if j <= i { f.get(j, i) } else { 0.0 }
    } else if i >= j {
        f.get(i, j)
    } else {
        0.0
    }
}

#[test]
fn dpotrf_reconstructs_and_keeps_other_triangle() {
    let mut rng = Rng::new(10);
    for &uplo in b"ULul" {
        let up = upper(uplo);
        for &n in &SIZES {
            let a0 = spd(n, 3, &mut rng);
            let mut a = a0.clone();
            fill_other(&mut a, up, SENTINEL);
            assert_eq!(potrf(uplo, &mut a), 0, "dpotrf {} n={n}", uplo as char);
            a.assert_padding("dpotrf A");
            for j in 0..n {
                for i in 0..n {
                    if (up && i > j) || (!up && i < j) {
                        assert_eq!(
                            a.get(i, j).to_bits(),
                            SENTINEL.to_bits(),
                            "dpotrf touched ({i},{j})"
                        );
                    }
                }
            }
            for i in 0..n {
                assert!(
                    factor_entry(&a, up, i, i) > 0.0,
                    "dpotrf diagonal must be positive"
                );
                for j in 0..n {
                    let s: f64 = (0..n)
                        .map(|l| factor_entry(&a, up, i, l) * factor_entry(&a, up, j, l))
                        .sum();
                    let err = (s - a0.get(i, j)).abs();
                    assert!(
                        err <= 1e-13 * (n as f64 + 1.0),
                        "dpotrf {} n={n} ({i},{j}) err {err}",
                        uplo as char
                    );
                }
            }
            // The other triangle is never read: NaN there changes nothing.
            let mut b = a0.clone();
            fill_other(&mut b, up, f64::NAN);
            assert_eq!(potrf(uplo, &mut b), 0);
            for j in 0..n {
                for i in 0..n {
                    if (up && i <= j) || (!up && i >= j) {
                        assert_eq!(b.get(i, j).to_bits(), a.get(i, j).to_bits());
                    }
                }
            }
        }
    }
}

#[test]
fn dpotrf_reports_first_non_positive_minor() {
    let mut rng = Rng::new(11);
    for &uplo in b"UL" {
        // Indefinite 2x2 block at the start: leading minor 2 fails.
        let mut a = Padded::from_fn(2, 2, 1, |i, j| if i == j { 1.0 } else { 2.0 });
        assert_eq!(potrf(uplo, &mut a), 2);
        // SPD matrix with one diagonal entry made very negative: the first
        // failing minor is at that index (1-based) or, never earlier.
        for &(n, bad) in &[(5usize, 0usize), (6, 3), (40, 29)] {
            let mut a = spd(n, 2, &mut rng);
            a.set(bad, bad, -100.0);
            assert_eq!(potrf(uplo, &mut a), bad as i32 + 1, "n={n} bad={bad}");
        }
        // A NaN pivot fails, as in reference LAPACK (DISNAN); OpenBLAS's own
        // kernel only tests `<= 0` and lets it through.
        let mut a = spd(4, 0, &mut rng);
        a.set(0, 0, f64::NAN);
        let info = potrf(uplo, &mut a);
        if cfg!(not(feature = "system-openblas")) {
            assert_eq!(info, 1);
        }
        // Positive semidefinite but singular: minor 3 of diag(1, 2, 0, 3).
        let mut a = Padded::from_fn(
            4,
            4,
            0,
            |i, j| if i == j { [1.0, 2.0, 0.0, 3.0][i] } else { 0.0 },
        );
        assert_eq!(potrf(uplo, &mut a), 3);
    }
}

#[test]
fn dpotrs_solves_with_small_residual() {
    let mut rng = Rng::new(12);
    for &uplo in b"ULul" {
        for &n in &SIZES {
            for &nrhs in &[0usize, 1, 3] {
                let a0 = spd(n, 2, &mut rng);
                let mut f = a0.clone();
                assert_eq!(potrf(uplo, &mut f), 0);
                // dpotrs reads only the factor's triangle.
                fill_other(&mut f, upper(uplo), f64::NAN);
                let b0 = Padded::random(n, nrhs, 4, &mut rng);
                let mut x = b0.clone();
                let (ni, nr, lda, ldb) = (n as i32, nrhs as i32, f.ld_i32(), x.ld_i32());
                let mut info = 99;
                unsafe {
                    dpotrs_(
                        &ch(uplo),
                        &ni,
                        &nr,
                        f.ptr(),
                        &lda,
                        x.ptr_mut(),
                        &ldb,
                        &mut info,
                    )
                };
                assert_eq!(info, 0);
                x.assert_padding("dpotrs B");
                for r in 0..nrhs {
                    for i in 0..n {
                        let ax: f64 = (0..n).map(|l| a0.get(i, l) * x.get(l, r)).sum();
                        let err = (ax - b0.get(i, r)).abs();
                        assert!(
                            err <= 1e-12 * (n as f64 + 1.0),
                            "dpotrs {} n={n} residual {err}",
                            uplo as char
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn dpotrf_dpotrs_bad_arguments() {
    let mut a = Padded::new(4, 4, 0, 1.0);
    let mut b = Padded::new(4, 2, 0, 1.0);
    let call_f = |uplo: u8, n: i32, lda: i32, a: &mut Padded| {
        let mut info = 0;
        unsafe { dpotrf_(&ch(uplo), &n, a.ptr_mut(), &lda, &mut info) };
        info
    };
    assert_eq!(call_f(b'X', 4, 4, &mut a), -1);
    assert_eq!(call_f(b'U', -1, 4, &mut a), -2);
    assert_eq!(call_f(b'U', 4, 3, &mut a), -4);
    assert_eq!(call_f(b'L', 0, 1, &mut a), 0);
    let mut call_s = |uplo: u8, n: i32, nrhs: i32, lda: i32, ldb: i32| {
        let mut info = 0;
        unsafe {
            dpotrs_(
                &ch(uplo),
                &n,
                &nrhs,
                a.ptr(),
                &lda,
                b.ptr_mut(),
                &ldb,
                &mut info,
            )
        };
        info
    };
    assert_eq!(call_s(b'X', 4, 2, 4, 4), -1);
    assert_eq!(call_s(b'U', -1, 2, 4, 4), -2);
    assert_eq!(call_s(b'U', 4, -1, 4, 4), -3);
    assert_eq!(call_s(b'U', 4, 2, 3, 4), -5);
    assert_eq!(call_s(b'U', 4, 2, 4, 3), -7);
}

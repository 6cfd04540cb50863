//! `dgemm_`, `dsyrk_`, `dsyr2k_` against naive triple loops, over every flag
//! (both cases), padded leading dimensions, special alpha/beta and empty
//! sizes, called through the Fortran symbols.

use crate::common;

use common::*;
use faer_lapack as _;

const TRANS: &[u8; 6] = b"NTCntc";
const UPLO: &[u8; 4] = b"ULul";
const ALPHAS: [f64; 3] = [0.0, 1.0, -0.7];
const BETAS: [f64; 3] = [0.0, 1.0, 2.5];

/// Reference BLAS does not read A, B for alpha = 0, and this crate follows
/// it; OpenBLAS does read them (NaN propagates), so the cross-check build
/// feeds finite data there.
const NAN_SAFE_ALPHA0: bool = cfg!(not(feature = "system-openblas"));

fn is_t(c: u8) -> bool {
    c != b'N' && c != b'n'
}

fn is_upper(c: u8) -> bool {
    c == b'U' || c == b'u'
}

/// Relative-to-scale closeness used for products of entries in [-1, 1].
fn close(got: f64, want: f64, k: usize) -> bool {
    (got - want).abs() <= 1e-14 * (k as f64 + 1.0) * (1.0 + want.abs())
}

#[allow(clippy::too_many_arguments)]
unsafe fn call_gemm(
    ta: u8,
    tb: u8,
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: &Padded,
    b: &Padded,
    beta: f64,
    c: &mut Padded,
) {
    let (m, n, k) = (m as i32, n as i32, k as i32);
    let (lda, ldb, ldc) = (a.ld_i32(), b.ld_i32(), c.ld_i32());
    unsafe {
        dgemm_(
            &ch(ta),
            &ch(tb),
            &m,
            &n,
            &k,
            &alpha,
            a.ptr(),
            &lda,
            b.ptr(),
            &ldb,
            &beta,
            c.ptr_mut(),
            &ldc,
        )
    };
}

#[test]
fn dgemm_matches_naive_for_all_flags() {
    let mut rng = Rng::new(1);
    let sizes = [
        (0, 3, 2),
        (3, 0, 2),
        (3, 4, 0),
        (1, 1, 1),
        (5, 3, 4),
        (7, 9, 6),
        (33, 20, 37),
    ];
    let mut calls = 0;
    for &ta in TRANS {
        for &tb in TRANS {
            for &(m, n, k) in &sizes {
                let (ra, ca) = if is_t(ta) { (k, m) } else { (m, k) };
                let (rb, cb) = if is_t(tb) { (n, k) } else { (k, n) };
                let a = Padded::random(ra, ca, 3, &mut rng);
                let b = Padded::random(rb, cb, 2, &mut rng);
                let c0 = Padded::random(m, n, 4, &mut rng);
                let prod = naive_matmul(&a, is_t(ta), &b, is_t(tb), m, n, k);
                for &alpha in &ALPHAS {
                    for &beta in &BETAS {
                        let mut c = c0.clone();
                        if beta == 0.0 {
                            // beta = 0 must not read C.
                            c = Padded::new(m, n, 4, f64::NAN);
                        }
                        let (mut a_in, mut b_in) = (a.clone(), b.clone());
                        if alpha == 0.0 && NAN_SAFE_ALPHA0 {
                            // alpha = 0 must not read A or B.
                            a_in = Padded::new(ra, ca, 3, f64::NAN);
                            b_in = Padded::new(rb, cb, 2, f64::NAN);
                        }
                        unsafe { call_gemm(ta, tb, m, n, k, alpha, &a_in, &b_in, beta, &mut c) };
                        calls += 1;
                        c.assert_padding("dgemm C");
                        for i in 0..m {
                            for j in 0..n {
                                let old = if beta == 0.0 {
                                    0.0
                                } else {
                                    beta * c0.get(i, j)
                                };
                                let want = alpha * prod[i][j] + old;
                                let got = c.get(i, j);
                                assert!(
                                    close(got, want, k),
                                    "dgemm {} {} m={m} n={n} k={k} alpha={alpha} beta={beta} ({i},{j}): {got} vs {want}",
                                    ta as char,
                                    tb as char
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    assert_eq!(calls, 6 * 6 * 7 * 9);
}

/// Reference BLAS rejects these (xerbla); we must leave C untouched.
#[test]
fn dgemm_bad_arguments_leave_c_untouched() {
    let mut rng = Rng::new(2);
    let a = Padded::random(4, 4, 0, &mut rng);
    let b = Padded::random(4, 4, 0, &mut rng);
    let c0 = Padded::random(4, 4, 0, &mut rng);
    let (four, neg, three) = (4i32, -1i32, 3i32);
    let (one, zero) = (1.0f64, 0.0f64);
    // (what, transa, transb, m, n, k, lda, ldb, ldc)
    type Case = (&'static str, u8, u8, i32, i32, i32, i32, i32, i32);
    let cases: Vec<Case> = vec![
        ("transa", b'X', b'N', four, four, four, four, four, four),
        ("transb", b'N', b'Q', four, four, four, four, four, four),
        ("m<0", b'N', b'N', neg, four, four, four, four, four),
        ("n<0", b'N', b'N', four, neg, four, four, four, four),
        ("k<0", b'N', b'N', four, four, neg, four, four, four),
        ("lda", b'N', b'N', four, four, four, three, four, four),
        ("ldb", b'N', b'N', four, four, four, four, three, four),
        ("ldc", b'N', b'N', four, four, four, four, four, three),
    ];
    for (what, ta, tb, m, n, k, lda, ldb, ldc) in cases {
        let mut c = c0.clone();
        unsafe {
            dgemm_(
                &ch(ta),
                &ch(tb),
                &m,
                &n,
                &k,
                &one,
                a.ptr(),
                &lda,
                b.ptr(),
                &ldb,
                &zero,
                c.ptr_mut(),
                &ldc,
            )
        };
        assert_eq!(c.data, c0.data, "dgemm bad {what} changed C");
    }
}

/// `(i, j)` lies in the `uplo` triangle (diagonal included).
fn in_triangle(upper: bool, i: usize, j: usize) -> bool {
    if upper { i <= j } else { i >= j }
}

#[test]
fn dsyrk_matches_naive_and_keeps_other_triangle() {
    let mut rng = Rng::new(3);
    let sizes = [(0, 3), (3, 0), (1, 1), (4, 3), (9, 5), (31, 40)];
    for &uplo in UPLO {
        let upper = is_upper(uplo);
        for &tr in b"NTCntc" {
            let t = is_t(tr);
            for &(n, k) in &sizes {
                let (ra, ca) = if t { (k, n) } else { (n, k) };
                let a = Padded::random(ra, ca, 2, &mut rng);
                let prod = naive_matmul(&a, t, &a, !t, n, n, k);
                let c0 = Padded::random(n, n, 3, &mut rng);
                for &alpha in &ALPHAS {
                    for &beta in &BETAS {
                        let mut c = c0.clone();
                        if beta == 0.0 {
                            for j in 0..n {
                                for i in 0..n {
                                    if in_triangle(upper, i, j) {
                                        c.set(i, j, f64::NAN);
                                    }
                                }
                            }
                        }
                        let a_in = if alpha == 0.0 && NAN_SAFE_ALPHA0 {
                            Padded::new(ra, ca, 2, f64::NAN)
                        } else {
                            a.clone()
                        };
                        let (ni, ki, lda, ldc) = (n as i32, k as i32, a_in.ld_i32(), c.ld_i32());
                        unsafe {
                            dsyrk_(
                                &ch(uplo),
                                &ch(tr),
                                &ni,
                                &ki,
                                &alpha,
                                a_in.ptr(),
                                &lda,
                                &beta,
                                c.ptr_mut(),
                                &ldc,
                            )
                        };
                        c.assert_padding("dsyrk C");
                        for j in 0..n {
                            for i in 0..n {
                                let got = c.get(i, j);
                                if in_triangle(upper, i, j) {
                                    let old = if beta == 0.0 {
                                        0.0
                                    } else {
                                        beta * c0.get(i, j)
                                    };
                                    let want = alpha * prod[i][j] + old;
                                    assert!(
                                        close(got, want, k),
                                        "dsyrk {} {} n={n} k={k} a={alpha} b={beta} ({i},{j}): {got} vs {want}",
                                        uplo as char,
                                        tr as char
                                    );
                                } else {
                                    assert_eq!(
                                        got.to_bits(),
                                        c0.get(i, j).to_bits(),
                                        "dsyrk touched ({i},{j})"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn dsyr2k_matches_naive_and_keeps_other_triangle() {
    let mut rng = Rng::new(4);
    let sizes = [(0, 3), (3, 0), (1, 1), (4, 3), (9, 5), (31, 40)];
    for &uplo in UPLO {
        let upper = is_upper(uplo);
        for &tr in b"NTCntc" {
            let t = is_t(tr);
            for &(n, k) in &sizes {
                let (ra, ca) = if t { (k, n) } else { (n, k) };
                let a = Padded::random(ra, ca, 2, &mut rng);
                let b = Padded::random(ra, ca, 5, &mut rng);
                let ab = naive_matmul(&a, t, &b, !t, n, n, k);
                let ba = naive_matmul(&b, t, &a, !t, n, n, k);
                let c0 = Padded::random(n, n, 1, &mut rng);
                for &alpha in &ALPHAS {
                    for &beta in &BETAS {
                        let mut c = c0.clone();
                        if beta == 0.0 {
                            for j in 0..n {
                                for i in 0..n {
                                    if in_triangle(upper, i, j) {
                                        c.set(i, j, f64::NAN);
                                    }
                                }
                            }
                        }
                        let (a_in, b_in) = if alpha == 0.0 && NAN_SAFE_ALPHA0 {
                            (
                                Padded::new(ra, ca, 2, f64::NAN),
                                Padded::new(ra, ca, 5, f64::NAN),
                            )
                        } else {
                            (a.clone(), b.clone())
                        };
                        let (ni, ki) = (n as i32, k as i32);
                        let (lda, ldb, ldc) = (a_in.ld_i32(), b_in.ld_i32(), c.ld_i32());
                        unsafe {
                            dsyr2k_(
                                &ch(uplo),
                                &ch(tr),
                                &ni,
                                &ki,
                                &alpha,
                                a_in.ptr(),
                                &lda,
                                b_in.ptr(),
                                &ldb,
                                &beta,
                                c.ptr_mut(),
                                &ldc,
                            )
                        };
                        c.assert_padding("dsyr2k C");
                        for j in 0..n {
                            for i in 0..n {
                                let got = c.get(i, j);
                                if in_triangle(upper, i, j) {
                                    let old = if beta == 0.0 {
                                        0.0
                                    } else {
                                        beta * c0.get(i, j)
                                    };
                                    let want = alpha * (ab[i][j] + ba[i][j]) + old;
                                    assert!(
                                        close(got, want, 2 * k),
                                        "dsyr2k {} {} n={n} k={k} a={alpha} b={beta} ({i},{j}): {got} vs {want}",
                                        uplo as char,
                                        tr as char
                                    );
                                } else {
                                    assert_eq!(
                                        got.to_bits(),
                                        c0.get(i, j).to_bits(),
                                        "dsyr2k touched ({i},{j})"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn dsyrk_dsyr2k_bad_arguments_leave_c_untouched() {
    let mut rng = Rng::new(5);
    let a = Padded::random(4, 4, 0, &mut rng);
    let c0 = Padded::random(4, 4, 0, &mut rng);
    let one = 1.0f64;
    // (what, uplo, trans, n, k, lda, ldc)
    let cases = [
        ("uplo", b'X', b'N', 4, 4, 4, 4),
        ("trans", b'U', b'X', 4, 4, 4, 4),
        ("n<0", b'U', b'N', -1, 4, 4, 4),
        ("k<0", b'U', b'N', 4, -1, 4, 4),
        ("lda", b'U', b'N', 4, 4, 3, 4),
        ("ldc", b'U', b'N', 4, 4, 4, 3),
    ];
    for (what, uplo, tr, n, k, lda, ldc) in cases {
        let mut c = c0.clone();
        unsafe {
            dsyrk_(
                &ch(uplo),
                &ch(tr),
                &n,
                &k,
                &one,
                a.ptr(),
                &lda,
                &one,
                c.ptr_mut(),
                &ldc,
            )
        };
        assert_eq!(c.data, c0.data, "dsyrk bad {what} changed C");
        let mut c = c0.clone();
        unsafe {
            dsyr2k_(
                &ch(uplo),
                &ch(tr),
                &n,
                &k,
                &one,
                a.ptr(),
                &lda,
                a.ptr(),
                &lda,
                &one,
                c.ptr_mut(),
                &ldc,
            )
        };
        assert_eq!(c.data, c0.data, "dsyr2k bad {what} changed C");
    }
    // ldb is checked separately for dsyr2k.
    let mut c = c0.clone();
    let (n, k, lda, ldb, ldc) = (4, 4, 4, 3, 4);
    unsafe {
        dsyr2k_(
            &ch(b'U'),
            &ch(b'N'),
            &n,
            &k,
            &one,
            a.ptr(),
            &lda,
            a.ptr(),
            &ldb,
            &one,
            c.ptr_mut(),
            &ldc,
        )
    };
    assert_eq!(c.data, c0.data, "dsyr2k bad ldb changed C");
}

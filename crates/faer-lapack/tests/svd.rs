//! `dgesdd_` and `dgesvd_`: `U Σ Vᵀ = A`, orthonormal factors, descending
//! singular values, every supported job, padding, queries, `info` codes.

use crate::common;

use common::*;
use faer_lapack as _;

/// Which routine and jobs.
#[derive(Clone, Copy, Debug)]
enum Call {
    Gesdd(u8),
    Gesvd(u8, u8),
}

struct Svd {
    info: i32,
    s: Vec<f64>,
    u: Padded,
    vt: Padded,
}

fn ncols_for(job: u8, dim: usize, mn: usize) -> usize {
    match job.to_ascii_uppercase() {
        b'A' => dim,
        b'S' => mn,
        _ => 0,
    }
}

/// Query then compute, as Clarabel does; `min_work` uses LAPACK's minimum
/// `lwork` instead of the queried optimum.
fn run(call: Call, a: &Padded, min_work: bool) -> Svd {
    let (m, n) = (a.rows, a.cols);
    let mn = m.min(n);
    let (ju, jv) = match call {
        Call::Gesdd(j) => (j, j),
        Call::Gesvd(u, v) => (u, v),
    };
    let ucols = ncols_for(ju, m, mn);
    let vrows = ncols_for(jv, n, mn);
    let mut u = Padded::new(if ucols > 0 { m } else { 1 }, ucols.max(1), 2, SENTINEL);
    let mut vt = Padded::new(vrows.max(1), n.max(1), 3, SENTINEL);
    let mut a = a.clone();
    let mut s = vec![SENTINEL; mn + 1];
    let (mi, ni, lda, ldu, ldvt) = (m as i32, n as i32, a.ld_i32(), u.ld_i32(), vt.ld_i32());
    let mut iwork = vec![0i32; 8 * mn.max(1)];
    let mut work = vec![0.0; 1];
    let mut info = 99;
    let exec = |work: &mut Vec<f64>,
                lwork: i32,
                a: &mut Padded,
                s: &mut Vec<f64>,
                u: &mut Padded,
                vt: &mut Padded,
                iwork: &mut Vec<i32>,
                info: &mut i32| unsafe {
        match call {
            Call::Gesdd(j) => dgesdd_(
                &ch(j),
                &mi,
                &ni,
                a.ptr_mut(),
                &lda,
                s.as_mut_ptr(),
                u.ptr_mut(),
                &ldu,
                vt.ptr_mut(),
                &ldvt,
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                info,
            ),
            Call::Gesvd(ju, jv) => dgesvd_(
                &ch(ju),
                &ch(jv),
                &mi,
                &ni,
                a.ptr_mut(),
                &lda,
                s.as_mut_ptr(),
                u.ptr_mut(),
                &ldu,
                vt.ptr_mut(),
                &ldvt,
                work.as_mut_ptr(),
                &lwork,
                info,
            ),
        }
    };
    exec(
        &mut work, -1, &mut a, &mut s, &mut u, &mut vt, &mut iwork, &mut info,
    );
    assert_eq!(info, 0, "{call:?} query");
    let mut lwork = work[0] as i32;
    let minwrk = min_lwork(call, m, n) as i32;
    assert!(
        lwork >= minwrk,
        "{call:?}: query {lwork} below LAPACK minimum {minwrk}"
    );
    if min_work {
        lwork = minwrk;
    }
    let mut work = vec![0.0; lwork as usize];
    exec(
        &mut work, lwork, &mut a, &mut s, &mut u, &mut vt, &mut iwork, &mut info,
    );
    assert_eq!(
        s[mn].to_bits(),
        SENTINEL.to_bits(),
        "S written past min(m,n)"
    );
    s.truncate(mn);
    Svd { info, s, u, vt }
}

/// Reference LAPACK's MINWRK (its formulas, path choice included).
fn min_lwork(call: Call, m: usize, n: usize) -> usize {
    let (mn, mx) = (m.min(n), m.max(n));
    if mn == 0 {
        return 1;
    }
    match call {
        Call::Gesdd(j) => {
            let j = j.to_ascii_uppercase();
            let bdspac = if j == b'N' {
                7 * mn
            } else {
                3 * mn * mn + 4 * mn
            };
            if mx >= mn * 11 / 6 {
                match j {
                    b'N' => bdspac + mn,
                    b'S' => bdspac + mn * mn + 3 * mn,
                    _ => mn * mn + (3 * mn + bdspac).max(mn + mx),
                }
            } else {
                3 * mn + mx.max(bdspac)
            }
        }
        Call::Gesvd(ju, jv) => {
            let long = if m >= n { ju } else { jv };
            if mx >= (mn as f32 * 1.6) as usize && long.eq_ignore_ascii_case(&b'N') {
                5 * mn
            } else {
                (3 * mn + mx).max(5 * mn)
            }
        }
    }
}

fn check(a: &Padded, call: Call, r: &Svd, what: &str) {
    let (m, n) = (a.rows, a.cols);
    let mn = m.min(n);
    let (ju, jv) = match call {
        Call::Gesdd(j) => (j, j),
        Call::Gesvd(u, v) => (u, v),
    };
    let tol = 1e-13 * (m.max(n) as f64 + 1.0);
    assert_eq!(r.info, 0, "{what}");
    assert!(r.s.iter().all(|&x| x >= 0.0), "{what}: negative σ");
    assert!(
        r.s.windows(2).all(|p| p[0] >= p[1]),
        "{what}: not descending"
    );
    r.u.assert_padding("U");
    r.vt.assert_padding("VT");
    let ucols = ncols_for(ju, m, mn);
    let vrows = ncols_for(jv, n, mn);
    if mn == 0 {
        // LAPACK's quick return: nothing is written, not even for job 'A'.
        assert!(
            r.u.data
                .iter()
                .chain(&r.vt.data)
                .all(|x| x.to_bits() == SENTINEL.to_bits()),
            "{what}: quick return wrote"
        );
        return;
    }
    for i in 0..ucols {
        for j in 0..ucols {
            let d: f64 = (0..m).map(|l| r.u.get(l, i) * r.u.get(l, j)).sum();
            assert!(
                (d - if i == j { 1.0 } else { 0.0 }).abs() <= tol,
                "{what}: UᵀU({i},{j}) = {d}"
            );
        }
    }
    for i in 0..vrows {
        for j in 0..vrows {
            let d: f64 = (0..n).map(|l| r.vt.get(i, l) * r.vt.get(j, l)).sum();
            assert!(
                (d - if i == j { 1.0 } else { 0.0 }).abs() <= tol,
                "{what}: VᵀV({i},{j}) = {d}"
            );
        }
    }
    if ucols >= mn && vrows >= mn {
        let scale = a.max_abs().max(1e-300);
        for i in 0..m {
            for j in 0..n {
                let x: f64 = (0..mn)
                    .map(|l| r.u.get(i, l) * r.s[l] * r.vt.get(l, j))
                    .sum();
                assert!(
                    (x - a.get(i, j)).abs() <= tol * scale,
                    "{what}: (UΣVᵀ - A)({i},{j})"
                );
            }
        }
    }
}

const SHAPES: [(usize, usize); 11] = [
    (0, 3),
    (3, 0),
    (1, 1),
    (1, 4),
    (4, 1),
    (5, 3),
    (3, 5),
    (8, 8),
    (40, 7),
    (7, 40),
    (130, 129),
];

#[test]
fn dgesdd_all_jobs() {
    let mut rng = Rng::new(30);
    for &(m, n) in &SHAPES {
        let a = Padded::random(m, n, 2, &mut rng);
        let mut s_ref: Option<Vec<f64>> = None;
        for &j in b"SANsan" {
            for &min_work in &[false, true] {
                let call = Call::Gesdd(j);
                let r = run(call, &a, min_work);
                let what = format!("dgesdd {} {m}x{n} min_work={min_work}", j as char);
                check(&a, call, &r, &what);
                match &s_ref {
                    None => s_ref = Some(r.s.clone()),
                    Some(s) => {
                        for (x, y) in s.iter().zip(&r.s) {
                            assert!(
                                (x - y).abs() <= 1e-13 * (m + n) as f64,
                                "{what}: σ differs by job"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn dgesvd_all_job_pairs() {
    let mut rng = Rng::new(31);
    for &(m, n) in &SHAPES {
        let a = Padded::random(m, n, 1, &mut rng);
        for &ju in b"SAN" {
            for &jv in b"san" {
                for min_work in [false, true] {
                    let call = Call::Gesvd(ju, jv);
                    let r = run(call, &a, min_work);
                    let what = format!(
                        "dgesvd {} {} {m}x{n} min_work={min_work}",
                        ju as char, jv as char
                    );
                    check(&a, call, &r, &what);
                }
            }
        }
    }
}

/// Known singular values: A = diag(σ) with rows/columns permuted and signs
/// flipped, so the SVD must sort and take absolute values.
#[test]
fn known_singular_values() {
    let sig = [3.0, -0.5, 7.0, 0.0, 1e-3];
    let perm = [2usize, 4, 0, 1, 3];
    let a = Padded::from_fn(
        5,
        6,
        1,
        |i, j| if j < 5 && perm[i] == j { sig[j] } else { 0.0 },
    );
    for call in [Call::Gesdd(b'S'), Call::Gesvd(b'S', b'S')] {
        let r = run(call, &a, false);
        check(&a, call, &r, "known");
        let want = [7.0, 3.0, 0.5, 1e-3, 0.0];
        for (x, y) in r.s.iter().zip(&want) {
            assert!((x - y).abs() <= 1e-14, "{call:?}: {x} vs {y}");
        }
    }
}

#[test]
fn svd_bad_arguments() {
    let mut a = Padded::new(4, 3, 0, 1.0);
    let mut s = vec![0.0; 3];
    let mut u = vec![0.0; 16];
    let mut vt = vec![0.0; 9];
    let mut work = vec![0.0; 200];
    let mut iwork = vec![0; 24];
    let mut gesdd = |j: u8, m: i32, n: i32, lda: i32, ldu: i32, ldvt: i32, lwork: i32| {
        let mut info = 0;
        unsafe {
            dgesdd_(
                &ch(j),
                &m,
                &n,
                a.ptr_mut(),
                &lda,
                s.as_mut_ptr(),
                u.as_mut_ptr(),
                &ldu,
                vt.as_mut_ptr(),
                &ldvt,
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                &mut info,
            )
        };
        info
    };
    assert_eq!(gesdd(b'S', 4, 3, 4, 4, 3, 200), 0);
    assert_eq!(gesdd(b'X', 4, 3, 4, 4, 3, 200), -1);
    #[cfg(not(feature = "system-openblas"))]
    assert_eq!(
        gesdd(b'O', 4, 3, 4, 4, 3, 200),
        -1,
        "'O' is not implemented"
    );
    assert_eq!(gesdd(b'S', -1, 3, 4, 4, 3, 200), -2);
    assert_eq!(gesdd(b'S', 4, -1, 4, 4, 3, 200), -3);
    assert_eq!(gesdd(b'S', 4, 3, 3, 4, 3, 200), -5);
    assert_eq!(gesdd(b'S', 4, 3, 4, 3, 3, 200), -8);
    assert_eq!(gesdd(b'S', 4, 3, 4, 4, 2, 200), -10);
    assert_eq!(gesdd(b'N', 4, 3, 4, 1, 1, 200), 0);
    // MINWRK = 3 mn + max(mx, 3 mn² + 4 mn) = 48 for 4 x 3 (mx < MNTHR = 5).
    assert_eq!(gesdd(b'S', 4, 3, 4, 4, 3, 47), -12);
    assert_eq!(gesdd(b'S', 4, 3, 4, 4, 3, 48), 0);
    let mut gesvd = |ju: u8, jv: u8, m: i32, n: i32, lda: i32, ldu: i32, ldvt: i32, lwork: i32| {
        let mut info = 0;
        unsafe {
            dgesvd_(
                &ch(ju),
                &ch(jv),
                &m,
                &n,
                a.ptr_mut(),
                &lda,
                s.as_mut_ptr(),
                u.as_mut_ptr(),
                &ldu,
                vt.as_mut_ptr(),
                &ldvt,
                work.as_mut_ptr(),
                &lwork,
                &mut info,
            )
        };
        info
    };
    assert_eq!(gesvd(b'S', b'S', 4, 3, 4, 4, 3, 200), 0);
    assert_eq!(gesvd(b'X', b'S', 4, 3, 4, 4, 3, 200), -1);
    assert_eq!(gesvd(b'S', b'X', 4, 3, 4, 4, 3, 200), -2);
    assert_eq!(gesvd(b'S', b'S', -1, 3, 4, 4, 3, 200), -3);
    assert_eq!(gesvd(b'S', b'S', 4, -1, 4, 4, 3, 200), -4);
    assert_eq!(gesvd(b'S', b'S', 4, 3, 3, 4, 3, 200), -6);
    assert_eq!(gesvd(b'S', b'S', 4, 3, 4, 3, 3, 200), -9);
    assert_eq!(gesvd(b'S', b'S', 4, 3, 4, 4, 2, 200), -11);
    // max(3 mn + mx, 5 mn) = 15.
    assert_eq!(gesvd(b'S', b'S', 4, 3, 4, 4, 3, 14), -13);
    assert_eq!(gesvd(b'S', b'S', 4, 3, 4, 4, 3, 15), 0);
}

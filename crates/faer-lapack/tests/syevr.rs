//! `dsyevr_` (range 'A'): known spectra, `A Z = Z Λ`, `Zᵀ Z = I`, ascending
//! order, `jobz` 'N' against 'V', padding, workspace queries, `info` codes.

use crate::common;

use common::*;
use faer_lapack as _;

struct Eig {
    info: i32,
    m: i32,
    w: Vec<f64>,
    z: Padded,
    isuppz: Vec<i32>,
}

/// Calls dsyevr_ like Clarabel: workspace query, then the computation.
/// `min_work` passes LAPACK's minimum sizes instead of the queried ones.
fn syevr(jobz: u8, uplo: u8, a: &Padded, zpad: usize, min_work: bool) -> Eig {
    let n = a.rows;
    let mut a = a.clone();
    let wantz = jobz == b'V' || jobz == b'v';
    let mut z = if wantz {
        Padded::new(n, n, zpad, 0.0)
    } else {
        Padded::new(1, 1, 0, SENTINEL)
    };
    let ldz = if wantz { z.ld_i32() } else { (n as i32).max(1) };
    let (ni, lda) = (n as i32, a.ld_i32());
    let (vl, vu, il, iu, abstol) = (0.0, 0.0, 0, 0, -1.0);
    let mut m = -7;
    let mut w = vec![SENTINEL; n + 2];
    let mut isuppz = vec![-9; 2 * n + 2];
    let mut work = vec![0.0; 1];
    let mut iwork = vec![0; 1];
    let mut info = 99;
    let q = -1;
    unsafe {
        dsyevr_(
            &ch(jobz),
            &ch(b'A'),
            &ch(uplo),
            &ni,
            a.ptr_mut(),
            &lda,
            &vl,
            &vu,
            &il,
            &iu,
            &abstol,
            &mut m,
            w.as_mut_ptr(),
            z.ptr_mut(),
            &ldz,
            isuppz.as_mut_ptr(),
            work.as_mut_ptr(),
            &q,
            iwork.as_mut_ptr(),
            &q,
            &mut info,
        )
    };
    assert_eq!(info, 0, "workspace query");
    let (mut lwork, mut liwork) = (work[0] as i32, iwork[0]);
    assert!(lwork >= (26 * n as i32).max(1) && liwork >= (10 * n as i32).max(1));
    if min_work {
        lwork = (26 * n as i32).max(1);
        liwork = (10 * n as i32).max(1);
    }
    let mut work = vec![0.0; lwork as usize];
    let mut iwork = vec![0; liwork as usize];
    unsafe {
        dsyevr_(
            &ch(jobz),
            &ch(b'A'),
            &ch(uplo),
            &ni,
            a.ptr_mut(),
            &lda,
            &vl,
            &vu,
            &il,
            &iu,
            &abstol,
            &mut m,
            w.as_mut_ptr(),
            z.ptr_mut(),
            &ldz,
            isuppz.as_mut_ptr(),
            work.as_mut_ptr(),
            &lwork,
            iwork.as_mut_ptr(),
            &liwork,
            &mut info,
        )
    };
    // W is written in 0..n only.
    assert_eq!(w[n].to_bits(), SENTINEL.to_bits());
    if !wantz {
        assert_eq!(
            z.data[0].to_bits(),
            SENTINEL.to_bits(),
            "jobz N must not touch Z"
        );
    }
    w.truncate(n);
    Eig {
        info,
        m,
        w,
        z,
        isuppz,
    }
}

/// Sets the strict triangle that `uplo` says is not referenced to NaN.
fn poison_other(a: &mut Padded, uplo: u8) {
    let up = uplo == b'U' || uplo == b'u';
    for j in 0..a.cols {
        for i in 0..a.rows {
            if (up && i > j) || (!up && i < j) {
                a.set(i, j, f64::NAN);
            }
        }
    }
}

fn check_decomposition(a: &Padded, e: &Eig, what: &str) {
    let n = a.rows;
    let scale = a.max_abs().max(1e-300) * n as f64;
    for j in 0..n {
        for i in 0..n {
            let az: f64 = (0..n).map(|l| a.get(i, l) * e.z.get(l, j)).sum();
            let r = (az - e.w[j] * e.z.get(i, j)).abs();
            assert!(r <= 1e-13 * scale, "{what}: (A Z - Z Λ)({i},{j}) = {r}");
            let ztz: f64 = (0..n).map(|l| e.z.get(l, i) * e.z.get(l, j)).sum();
            let target = if i == j { 1.0 } else { 0.0 };
            assert!(
                (ztz - target).abs() <= 1e-13 * n as f64,
                "{what}: ZᵀZ({i},{j}) = {ztz}"
            );
        }
    }
}

#[test]
fn dsyevr_recovers_known_spectra_all_flags() {
    let mut rng = Rng::new(20);
    // 130 > 128 exercises faer's divide and conquer, below it QR sweeps.
    for &n in &[0usize, 1, 2, 3, 4, 7, 10, 50, 130] {
        // Distinct, repeated and zero eigenvalues, unsorted.
        let mut d: Vec<f64> = (0..n).map(|i| ((i * 7919) % 23) as f64 - 11.0).collect();
        if n > 3 {
            d[1] = d[0];
            d[2] = 0.0;
        }
        let a0 = with_eigenvalues(&d, 3, &mut rng);
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        for &uplo in b"ULul" {
            let mut a = a0.clone();
            poison_other(&mut a, uplo);
            let mut wn = None;
            for &jobz in b"NVnv" {
                for &min_work in &[false, true] {
                    let what = format!(
                        "n={n} uplo={} jobz={} min_work={min_work}",
                        uplo as char, jobz as char
                    );
                    let e = syevr(jobz, uplo, &a, 2, min_work);
                    assert_eq!(e.info, 0, "{what}");
                    assert_eq!(e.m, n as i32, "{what}: m");
                    assert!(
                        e.w.windows(2).all(|p| p[0] <= p[1]),
                        "{what}: not ascending"
                    );
                    for (got, want) in e.w.iter().zip(&sorted) {
                        assert!(
                            (got - want).abs() <= 1e-12 * 11.0 * (n as f64 + 1.0),
                            "{what}: λ {got} vs {want}"
                        );
                    }
                    if jobz == b'V' || jobz == b'v' {
                        e.z.assert_padding("dsyevr Z");
                        check_decomposition(&a0, &e, &what);
                        // A valid 1-based support range for every vector;
                        // ours is always the full range, LAPACK's the true one.
                        for i in 0..n {
                            let (lo, hi) = (e.isuppz[2 * i], e.isuppz[2 * i + 1]);
                            assert!(1 <= lo && lo <= hi && hi <= n as i32, "{what}: isuppz");
                            if cfg!(not(feature = "system-openblas")) {
                                assert_eq!((lo, hi), (1, n as i32), "{what}: isuppz");
                            }
                        }
                    } else if cfg!(not(feature = "system-openblas")) {
                        // Bit-identical whatever the flag case and workspace
                        // (OpenBLAS's blocked/unblocked paths differ slightly).
                        match &wn {
                            None => wn = Some(e.w.clone()),
                            Some(w) => assert_eq!(w, &e.w, "{what}: deterministic"),
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn dsyevr_random_symmetric_residuals() {
    let mut rng = Rng::new(21);
    for &n in &[5usize, 31, 144] {
        let m = Padded::random(n, n, 0, &mut rng);
        let a = Padded::from_fn(n, n, 1, |i, j| m.get(i, j) + m.get(j, i));
        let e = syevr(b'V', b'U', &a, 0, false);
        assert_eq!(e.info, 0);
        check_decomposition(&a, &e, &format!("random n={n}"));
        let e_n = syevr(b'N', b'L', &a, 0, false);
        for (x, y) in e.w.iter().zip(&e_n.w) {
            assert!((x - y).abs() <= 1e-12 * n as f64, "jobz N vs V: {x} vs {y}");
        }
        let trace: f64 = (0..n).map(|i| a.get(i, i)).sum();
        let sum: f64 = e.w.iter().sum();
        assert!((trace - sum).abs() <= 1e-12 * n as f64);
    }
}

#[test]
fn dsyevr_bad_arguments() {
    let n = 4usize;
    let mut a = Padded::new(n, n, 0, 1.0);
    let mut z = Padded::new(n, n, 0, 0.0);
    let mut w = vec![0.0; n];
    let mut isuppz = vec![0; 2 * n];
    let mut work = vec![0.0; 26 * n];
    let mut iwork = vec![0; 10 * n];
    let mut call =
        |jobz: u8, range: u8, uplo: u8, n: i32, lda: i32, ldz: i32, lwork: i32, liwork: i32| {
            let (vl, vu, il, iu, abstol) = (0.0, 1.0, 1, 1, 0.0);
            let (mut m, mut info) = (0, 0);
            unsafe {
                dsyevr_(
                    &ch(jobz),
                    &ch(range),
                    &ch(uplo),
                    &n,
                    a.ptr_mut(),
                    &lda,
                    &vl,
                    &vu,
                    &il,
                    &iu,
                    &abstol,
                    &mut m,
                    w.as_mut_ptr(),
                    z.ptr_mut(),
                    &ldz,
                    isuppz.as_mut_ptr(),
                    work.as_mut_ptr(),
                    &lwork,
                    iwork.as_mut_ptr(),
                    &liwork,
                    &mut info,
                )
            };
            info
        };
    let (n4, lw, liw) = (4, 104, 40);
    assert_eq!(call(b'V', b'A', b'U', n4, 4, 4, lw, liw), 0);
    assert_eq!(call(b'X', b'A', b'U', n4, 4, 4, lw, liw), -1);
    // 'V' and 'I' ranges are not implemented here: reported as argument 2.
    #[cfg(not(feature = "system-openblas"))]
    {
        assert_eq!(call(b'V', b'V', b'U', n4, 4, 4, lw, liw), -2);
        assert_eq!(call(b'V', b'I', b'U', n4, 4, 4, lw, liw), -2);
    }
    assert_eq!(call(b'V', b'A', b'X', n4, 4, 4, lw, liw), -3);
    assert_eq!(call(b'V', b'A', b'U', -1, 4, 4, lw, liw), -4);
    assert_eq!(call(b'V', b'A', b'U', n4, 3, 4, lw, liw), -6);
    assert_eq!(call(b'V', b'A', b'U', n4, 4, 3, lw, liw), -15);
    assert_eq!(call(b'N', b'A', b'U', n4, 4, 0, lw, liw), -15);
    assert_eq!(call(b'N', b'A', b'U', n4, 4, 1, lw, liw), 0);
    assert_eq!(call(b'V', b'A', b'U', n4, 4, 4, lw - 1, liw), -18);
    assert_eq!(call(b'V', b'A', b'U', n4, 4, 4, lw, liw - 1), -20);
}

//! NaN or infinite input: the eigen and singular value routines return at
//! once with NaN output and `info = 0` (our deliberate choice: Clarabel
//! `expect`s `info = 0` from them and detects NaN iterates itself; OpenBLAS
//! returns `info > 0` for some of these, so that check is ours only), and
//! `dpotrf_` reports the NaN pivot like reference LAPACK.

use crate::common;

use common::*;
use faer_lapack as _;

fn poisoned(n: usize, bad: f64) -> Padded {
    Padded::from_fn(n, n, 1, |i, j| {
        if (i, j) == (2, 1) || (i, j) == (1, 2) {
            bad
        } else {
            1.0 / (1.0 + i as f64 + j as f64)
        }
    })
}

#[test]
fn eigen_and_svd_propagate_non_finite_input() {
    // 130 also covers faer's divide-and-conquer paths.
    for n in [5usize, 40, 130] {
        for bad in [f64::NAN, f64::INFINITY] {
            let ni = n as i32;
            let mut work = vec![0.0; 200_000];
            let lw = work.len() as i32;
            for jobz in [b'N', b'V'] {
                let mut a = poisoned(n, bad);
                let mut w = vec![0.0; n];
                let mut z = Padded::new(n, n, 0, 0.0);
                let mut isuppz = vec![0; 2 * n];
                let mut iwork = vec![0; 10 * n];
                let liw = iwork.len() as i32;
                let (mut info, mut m) = (99, 0);
                let (vl, vu, il, iu, tol) = (0.0, 0.0, 0, 0, -1.0);
                unsafe {
                    dsyevr_(
                        &ch(jobz),
                        &ch(b'L'),
                        &ch(b'L'),
                        &ni,
                        a.ptr_mut(),
                        &a.ld_i32(),
                        &vl,
                        &vu,
                        &il,
                        &iu,
                        &tol,
                        &mut m,
                        w.as_mut_ptr(),
                        z.ptr_mut(),
                        &ni,
                        isuppz.as_mut_ptr(),
                        work.as_mut_ptr(),
                        &lw,
                        iwork.as_mut_ptr(),
                        &liw,
                        &mut info,
                    )
                };
                // 'L' as range is invalid: argument 2.
                assert_eq!(info, -2);
                unsafe {
                    dsyevr_(
                        &ch(jobz),
                        &ch(b'A'),
                        &ch(b'L'),
                        &ni,
                        a.ptr_mut(),
                        &a.ld_i32(),
                        &vl,
                        &vu,
                        &il,
                        &iu,
                        &tol,
                        &mut m,
                        w.as_mut_ptr(),
                        z.ptr_mut(),
                        &ni,
                        isuppz.as_mut_ptr(),
                        work.as_mut_ptr(),
                        &lw,
                        iwork.as_mut_ptr(),
                        &liw,
                        &mut info,
                    )
                };
                if cfg!(not(feature = "system-openblas")) {
                    assert_eq!(info, 0, "dsyevr {} n={n} bad={bad}", jobz as char);
                    assert!(w.iter().all(|x| x.is_nan()), "dsyevr n={n}: W must be NaN");
                    if jobz == b'V' {
                        assert!(
                            z.data.iter().all(|x| x.is_nan()),
                            "dsyevr n={n}: Z must be NaN"
                        );
                    }
                }
            }
            for gesvd in [false, true] {
                let mut a = poisoned(n, bad);
                let mut s = vec![0.0; n];
                let mut u = Padded::new(n, n, 0, 0.0);
                let mut vt = Padded::new(n, n, 0, 0.0);
                let mut iw = vec![0; 8 * n];
                let mut info = 99;
                unsafe {
                    if gesvd {
                        dgesvd_(
                            &ch(b'S'),
                            &ch(b'S'),
                            &ni,
                            &ni,
                            a.ptr_mut(),
                            &a.ld_i32(),
                            s.as_mut_ptr(),
                            u.ptr_mut(),
                            &ni,
                            vt.ptr_mut(),
                            &ni,
                            work.as_mut_ptr(),
                            &lw,
                            &mut info,
                        )
                    } else {
                        dgesdd_(
                            &ch(b'S'),
                            &ni,
                            &ni,
                            a.ptr_mut(),
                            &a.ld_i32(),
                            s.as_mut_ptr(),
                            u.ptr_mut(),
                            &ni,
                            vt.ptr_mut(),
                            &ni,
                            work.as_mut_ptr(),
                            &lw,
                            iw.as_mut_ptr(),
                            &mut info,
                        )
                    }
                };
                if cfg!(not(feature = "system-openblas")) {
                    assert_eq!(info, 0, "svd gesvd={gesvd} n={n} bad={bad}");
                    assert!(s.iter().all(|x| x.is_nan()), "svd n={n}: S must be NaN");
                    assert!(
                        u.data.iter().chain(&vt.data).all(|x| x.is_nan()),
                        "svd n={n}: U, VT must be NaN"
                    );
                }
            }
        }
    }
}

#[test]
fn dpotrf_reports_non_finite_pivot() {
    for n in [5usize, 40, 130] {
        let mut a = poisoned(n, f64::NAN);
        let mut info = 0;
        unsafe { dpotrf_(&ch(b'L'), &(n as i32), a.ptr_mut(), &a.ld_i32(), &mut info) };
        // Column 1 picks up the NaN, so the pivot of column 2 (info 3) is NaN.
        if cfg!(not(feature = "system-openblas")) {
            assert_eq!(info, 3, "n={n}");
        }
    }
}

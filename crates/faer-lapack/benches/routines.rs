//! Each routine at the shapes Clarabel's PSD cone uses (n x n blocks of the
//! scaling matrices, `n` = cone dimension), through the Fortran symbols.
//! Run also with `--features system-openblas` to compare with OpenBLAS.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer_lapack as _;

#[path = "../tests/common/mod.rs"]
mod common;
use common::*;

const SIZES: [usize; 3] = [24, 72, 144];

fn bench(c: &mut Criterion) {
    let mut rng = Rng::new(7);
    let mut g = c.benchmark_group("faer-lapack");
    for &n in &SIZES {
        let ni = n as i32;
        let a = Padded::random(n, n, 0, &mut rng);
        let b = Padded::random(n, n, 0, &mut rng);
        let spd_a = spd(n, 0, &mut rng);
        let sym = Padded::from_fn(n, n, 0, |i, j| a.get(i, j) + a.get(j, i));
        let mut out = Padded::new(n, n, 0, 0.0);
        let (one, zero) = (1.0f64, 0.0f64);

        g.bench_function(BenchmarkId::new("dgemm_TN", n), |bch| {
            bch.iter(|| unsafe {
                dgemm_(
                    &ch(b'T'),
                    &ch(b'N'),
                    &ni,
                    &ni,
                    &ni,
                    &one,
                    a.ptr(),
                    &ni,
                    b.ptr(),
                    &ni,
                    &zero,
                    out.ptr_mut(),
                    &ni,
                );
                black_box(out.data[0])
            })
        });
        g.bench_function(BenchmarkId::new("dsyrk_UN", n), |bch| {
            bch.iter(|| unsafe {
                dsyrk_(
                    &ch(b'U'),
                    &ch(b'N'),
                    &ni,
                    &ni,
                    &one,
                    a.ptr(),
                    &ni,
                    &zero,
                    out.ptr_mut(),
                    &ni,
                );
                black_box(out.data[0])
            })
        });
        g.bench_function(BenchmarkId::new("dsyr2k_UN", n), |bch| {
            bch.iter(|| unsafe {
                dsyr2k_(
                    &ch(b'U'),
                    &ch(b'N'),
                    &ni,
                    &ni,
                    &one,
                    a.ptr(),
                    &ni,
                    b.ptr(),
                    &ni,
                    &zero,
                    out.ptr_mut(),
                    &ni,
                );
                black_box(out.data[0])
            })
        });
        g.bench_function(BenchmarkId::new("dpotrf_L", n), |bch| {
            bch.iter(|| unsafe {
                out.data.copy_from_slice(&spd_a.data);
                let mut info = 0;
                dpotrf_(&ch(b'L'), &ni, out.ptr_mut(), &ni, &mut info);
                black_box(info)
            })
        });
        let mut fac = spd_a.clone();
        let mut info = 0;
        unsafe { dpotrf_(&ch(b'L'), &ni, fac.ptr_mut(), &ni, &mut info) };
        assert_eq!(info, 0);
        g.bench_function(BenchmarkId::new("dpotrs_L", n), |bch| {
            bch.iter(|| unsafe {
                out.data.copy_from_slice(&b.data);
                let mut info = 0;
                dpotrs_(
                    &ch(b'L'),
                    &ni,
                    &ni,
                    fac.ptr(),
                    &ni,
                    out.ptr_mut(),
                    &ni,
                    &mut info,
                );
                black_box(info)
            })
        });
        for jobz in [b'N', b'V'] {
            let mut w = vec![0.0; n];
            let mut z = Padded::new(n, n, 0, 0.0);
            let mut isuppz = vec![0; 2 * n];
            let (mut work, mut iwork) = (vec![0.0; 1], vec![0; 1]);
            let mut m = 0;
            let mut lw = -1;
            let mut liw = -1;
            let mut scratch = sym.clone();
            let call = |scratch: &mut Padded,
                        w: &mut Vec<f64>,
                        z: &mut Padded,
                        isuppz: &mut Vec<i32>,
                        work: &mut Vec<f64>,
                        lw: i32,
                        iwork: &mut Vec<i32>,
                        liw: i32,
                        m: &mut i32| unsafe {
                let mut info = 0;
                let (vl, vu, il, iu, tol) = (0.0, 0.0, 0, 0, -1.0);
                dsyevr_(
                    &ch(jobz),
                    &ch(b'A'),
                    &ch(b'U'),
                    &ni,
                    scratch.ptr_mut(),
                    &ni,
                    &vl,
                    &vu,
                    &il,
                    &iu,
                    &tol,
                    m,
                    w.as_mut_ptr(),
                    z.ptr_mut(),
                    &ni,
                    isuppz.as_mut_ptr(),
                    work.as_mut_ptr(),
                    &lw,
                    iwork.as_mut_ptr(),
                    &liw,
                    &mut info,
                );
                info
            };
            call(
                &mut scratch,
                &mut w,
                &mut z,
                &mut isuppz,
                &mut work,
                lw,
                &mut iwork,
                liw,
                &mut m,
            );
            lw = work[0] as i32;
            liw = iwork[0];
            work.resize(lw as usize, 0.0);
            iwork.resize(liw as usize, 0);
            g.bench_function(
                BenchmarkId::new(format!("dsyevr_{}", jobz as char), n),
                |bch| {
                    bch.iter(|| {
                        scratch.data.copy_from_slice(&sym.data);
                        black_box(call(
                            &mut scratch,
                            &mut w,
                            &mut z,
                            &mut isuppz,
                            &mut work,
                            lw,
                            &mut iwork,
                            liw,
                            &mut m,
                        ))
                    })
                },
            );
        }
        {
            let mut s = vec![0.0; n];
            let mut u = Padded::new(n, n, 0, 0.0);
            let mut vt = Padded::new(n, n, 0, 0.0);
            let mut iwork = vec![0; 8 * n];
            let mut work = vec![0.0; 1];
            let mut scratch = a.clone();
            let call = |scratch: &mut Padded,
                        s: &mut Vec<f64>,
                        u: &mut Padded,
                        vt: &mut Padded,
                        work: &mut Vec<f64>,
                        lw: i32,
                        iwork: &mut Vec<i32>| unsafe {
                let mut info = 0;
                dgesdd_(
                    &ch(b'S'),
                    &ni,
                    &ni,
                    scratch.ptr_mut(),
                    &ni,
                    s.as_mut_ptr(),
                    u.ptr_mut(),
                    &ni,
                    vt.ptr_mut(),
                    &ni,
                    work.as_mut_ptr(),
                    &lw,
                    iwork.as_mut_ptr(),
                    &mut info,
                );
                info
            };
            call(
                &mut scratch,
                &mut s,
                &mut u,
                &mut vt,
                &mut work,
                -1,
                &mut iwork,
            );
            let lw = work[0] as i32;
            work.resize(lw as usize, 0.0);
            g.bench_function(BenchmarkId::new("dgesdd_S", n), |bch| {
                bch.iter(|| {
                    scratch.data.copy_from_slice(&a.data);
                    black_box(call(
                        &mut scratch,
                        &mut s,
                        &mut u,
                        &mut vt,
                        &mut work,
                        lw,
                        &mut iwork,
                    ))
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

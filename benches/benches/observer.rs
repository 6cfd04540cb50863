//! One discrete observer step (RK4, zero-order hold) and one continuous-form evaluation
//! for n = 3 and n = 24 with the train-like structure, built by hand so that the bench does
//! not depend on `train-model`: L = l_b·[0, I], B = [0; M⁻¹], A = [[0, I], [−κM⁻¹T, A22]].

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use dobc::{DiscreteObserver, Observer, Strategy};
use faer::Mat;
use std::hint::black_box;

fn chain(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mass = |i: usize| [95800.0, 95600.0, 95800.0][i % 3];
    let kappa = 8e4;
    let A = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == i + n { 1.0 } else { 0.0 }
        } else {
            let r = i - n;
            if j < n {
                let deg = if n == 1 {
                    0.0
                } else if r == 0 || r == n - 1 {
                    1.0
                } else {
                    2.0
                };
                let t = if j == r {
                    deg
                } else if j + 1 == r || r + 1 == j {
                    -1.0
                } else {
                    0.0
                };
                -kappa * t / mass(r)
            } else if j - n == r {
                -0.0622 - if r == 0 { 0.2 } else { 0.0 }
            } else {
                0.0
            }
        }
    });
    let B = Mat::from_fn(
        2 * n,
        n,
        |i, j| if i == j + n { 1.0 / mass(j) } else { 0.0 },
    );
    let L = Mat::from_fn(n, 2 * n, |i, j| if j == i + n { 3e4 } else { 0.0 });
    (A, B, L)
}

fn strategies() -> [Strategy; 3] {
    [
        Strategy::Tdobc,
        Strategy::IdobcOracle {
            c: 2e4,
            delta: 50.0,
        },
        Strategy::IdobcCausal {
            c: 2e4,
            delta: 50.0,
            ell: 20.0,
        },
    ]
}

fn bench(c: &mut Criterion) {
    for n in [3usize, 24] {
        let (A, B, L) = chain(n);
        let X: Vec<f64> = (0..2 * n).map(|i| 1e-3 * (i as f64 - 1.5)).collect();
        let w: Vec<f64> = (0..n).map(|i| 50.0 * i as f64).collect();
        let e: Vec<f64> = (0..n).map(|i| 20.0 - 3.0 * i as f64).collect();
        let mut g = c.benchmark_group(format!("observer/n={n}"));
        for s in strategies() {
            let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
            let mut z = vec![0.0; obs.state_len()];
            obs.init(&X, &mut z);
            let mut dz = vec![0.0; obs.state_len()];
            let mut dh = vec![0.0; n];
            g.bench_function(BenchmarkId::new("derivative", s.name()), |b| {
                b.iter(|| {
                    obs.derivative(
                        black_box(&z),
                        black_box(&X),
                        black_box(&w),
                        Some(black_box(&e)),
                        &mut dz,
                    );
                    black_box(&dz);
                })
            });
            g.bench_function(BenchmarkId::new("d_hat", s.name()), |b| {
                b.iter(|| {
                    obs.d_hat(black_box(&z), black_box(&X), &mut dh);
                    black_box(&dh);
                })
            });
            let mut disc = DiscreteObserver::new(obs, &X);
            g.bench_function(BenchmarkId::new("discrete_step", s.name()), |b| {
                b.iter(|| {
                    let d = disc.step(
                        black_box(1e-3),
                        black_box(&X),
                        black_box(&w),
                        Some(black_box(&e)),
                    );
                    black_box(d[0]);
                })
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Clarabel's SDP cone end to end through this crate's symbols.
//!
//! Both problems are `min tr(X)  s.t.  <M, X> = 1, X ⪰ 0`, whose optimum is
//! `1 / λmax(M)` when `λmax(M) > 0` (dual: `max y  s.t.  I - y M ⪰ 0`). The
//! first is Clarabel's own `examples/rust/example_sdp.rs` (n = 3, where
//! Clarabel uses its closed-form 3x3 kernels next to `dgemm`); the second has
//! n = 8 so that Clarabel's `dpotrf`, `dsyevr` and `dgesdd` paths run too.

#![allow(non_snake_case)]

use clarabel::algebra::*;
use clarabel::solver::*;
use faer_lapack as _;

/// Builds the problem for symmetric `M` (n x n, row-major nested Vec) in
/// Clarabel's `PSDTriangleConeT` convention: `x` holds the upper triangle of
/// `X` column by column, the cone sees `s = svec(X)` with off-diagonals
/// scaled by √2.
fn solve_trace_min(M: &[Vec<f64>]) -> (SolverStatus, f64, Vec<f64>) {
    let n = M.len();
    let nvec = n * (n + 1) / 2;
    let sqrt2 = 2f64.sqrt();
    let mut rows = vec![vec![0.0; nvec]; nvec + 1];
    let mut c = vec![0.0; nvec];
    let mut k = 0;
    for j in 0..n {
        for i in 0..=j {
            if i == j {
                rows[k][k] = -1.0;
                c[k] = 1.0;
                rows[nvec][k] = M[i][j];
            } else {
                rows[k][k] = -sqrt2;
                rows[nvec][k] = 2.0 * M[i][j];
            }
            k += 1;
        }
    }
    let A = CscMatrix::from(&rows);
    let P = CscMatrix::zeros((nvec, nvec));
    let mut b = vec![0.0; nvec];
    b.push(1.0);
    let cones = vec![PSDTriangleConeT(n), ZeroConeT(1)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&P, &c, &A, &b, &cones, settings).unwrap();
    solver.solve();
    (
        solver.solution.status,
        solver.info.cost_primal,
        solver.solution.x.clone(),
    )
}

/// λmax of a symmetric matrix with a positive dominant eigenvalue, by power
/// iteration: independent of the routines under test.
fn lambda_max(M: &[Vec<f64>]) -> f64 {
    let n = M.len();
    let mut v = vec![1.0; n];
    let mut lam = 0.0;
    for _ in 0..5000 {
        let w: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| M[i][j] * v[j]).sum())
            .collect();
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        lam = v.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>();
        v = w.iter().map(|x| x / norm).collect();
    }
    lam
}

#[test]
fn clarabel_example_sdp_solves() {
    // Row [1 4 3 8 10 6] of the example is <M, X> for this M.
    let M = vec![
        vec![1.0, 2.0, 4.0],
        vec![2.0, 3.0, 5.0],
        vec![4.0, 5.0, 6.0],
    ];
    let (status, cost, x) = solve_trace_min(&M);
    assert_eq!(status, SolverStatus::Solved);
    let want = 1.0 / lambda_max(&M);
    assert!(
        (cost - want).abs() <= 1e-7 * want.abs().max(1.0),
        "cost {cost} vs {want}"
    );
    // Constraint holds.
    let dot = x[0] + 4.0 * x[1] + 3.0 * x[2] + 8.0 * x[3] + 10.0 * x[4] + 6.0 * x[5];
    assert!((dot - 1.0).abs() <= 1e-7);
}

#[test]
fn clarabel_sdp_n8_solves() {
    // Spectrum known by construction; diagonal shift keeps λmax dominant for
    // the power iteration (eigenvalues -3..3.5, gap 0.5 at the top).
    let n = 8;
    let v: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64) - 5.0).collect();
    let vv: f64 = v.iter().map(|x| x * x).sum();
    let d: Vec<f64> = (0..n)
        .map(|i| -3.0 + 1.0 * i as f64 - if i == n - 1 { 0.5 } else { 0.0 })
        .collect();
    let q = |i: usize, j: usize| (if i == j { 1.0 } else { 0.0 }) - 2.0 * v[i] * v[j] / vv;
    let M: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).map(|l| q(i, l) * d[l] * q(j, l)).sum())
                .collect()
        })
        .collect();
    let lmax = d.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        (lambda_max(&M) - lmax).abs() < 1e-9,
        "power iteration check"
    );
    let (status, cost, _) = solve_trace_min(&M);
    assert_eq!(status, SolverStatus::Solved);
    let want = 1.0 / lmax;
    assert!((cost - want).abs() <= 1e-7, "cost {cost} vs {want}");
}

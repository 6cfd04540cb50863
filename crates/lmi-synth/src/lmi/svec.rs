//! Clarabel's packing of symmetric matrices (`PSDTriangleConeT`).
//!
//! Clarabel 0.11.1 (`algebra/dense/matrix_math.rs`, `mat_to_svec`) stores the upper triangle
//! column by column, entry (r, c) with r ≤ c at c(c+1)/2 + r, off-diagonals multiplied by √2
//! so that ⟨svec X, svec Y⟩ = trace(X·Y).

use faer::Mat;
use std::f64::consts::SQRT_2;

/// Position of upper-triangle entry (r, c), r ≤ c, in the packed vector.
#[inline]
pub fn svec_index(r: usize, c: usize) -> usize {
    debug_assert!(r <= c);
    c * (c + 1) / 2 + r
}

/// Packs a symmetric matrix (its symmetric part, if it is not symmetric).
pub fn svec(m: &Mat<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut out = vec![0.0; n * (n + 1) / 2];
    for c in 0..n {
        for r in 0..=c {
            out[svec_index(r, c)] = if r == c {
                m[(r, r)]
            } else {
                (m[(r, c)] + m[(c, r)]) / SQRT_2
            };
        }
    }
    out
}

/// Unpacks a vector made by [`svec`].
pub fn smat(x: &[f64], n: usize) -> Mat<f64> {
    assert_eq!(x.len(), n * (n + 1) / 2, "packed length does not match n");
    Mat::from_fn(n, n, |i, j| {
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        let v = x[svec_index(r, c)];
        if r == c { v } else { v / SQRT_2 }
    })
}

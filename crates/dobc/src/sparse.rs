//! Compact row-wise sparse matrices for the hot path.
//!
//! The observer's matrices (L, L·B, L·B·L + L·A, …) are very sparse for chain-like plants
//! (for the train: diagonal and tridiagonal blocks), and the simulator evaluates them
//! hundreds of thousands of times per run. A dense product would spend most of its time
//! multiplying zeros, so every matrix is stored once, at construction, as row-wise lists of
//! its exact non-zeros in flat vectors.

use faer::MatRef;

/// Row-compressed (CSR) matrix with `u32` column indices.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SparseRows {
    /// `ptr[i]..ptr[i+1]` indexes the non-zeros of row `i`.
    ptr: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl SparseRows {
    /// Keeps the entries that are not exactly zero: structural zeros of the plant stay zero
    /// through the products computed at construction, so nothing is lost by dropping them.
    pub(crate) fn from_dense(M: MatRef<'_, f64>) -> Self {
        let mut ptr = Vec::with_capacity(M.nrows() + 1);
        let mut col = Vec::new();
        let mut val = Vec::new();
        ptr.push(0);
        for i in 0..M.nrows() {
            for j in 0..M.ncols() {
                let v = M[(i, j)];
                if v != 0.0 {
                    col.push(j as u32);
                    val.push(v);
                }
            }
            ptr.push(col.len() as u32);
        }
        Self { ptr, col, val }
    }

    /// Number of stored non-zeros.
    pub(crate) fn nnz(&self) -> usize {
        self.val.len()
    }

    #[inline(always)]
    fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let a = self.ptr[i] as usize;
        let b = self.ptr[i + 1] as usize;
        (&self.col[a..b], &self.val[a..b])
    }

    /// `(M x)_i`.
    #[inline(always)]
    pub(crate) fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let (c, v) = self.row(i);
        let mut acc = 0.0;
        for (&j, &a) in c.iter().zip(v) {
            acc += a * x[j as usize];
        }
        acc
    }

    /// `(M (x + y))_i` without forming `x + y`.
    #[inline(always)]
    pub(crate) fn row_dot_sum(&self, i: usize, x: &[f64], y: &[f64]) -> f64 {
        let (c, v) = self.row(i);
        let mut acc = 0.0;
        for (&j, &a) in c.iter().zip(v) {
            let j = j as usize;
            acc += a * (x[j] + y[j]);
        }
        acc
    }

    /// `(M (x − y))_i` without forming `x − y`.
    #[inline(always)]
    pub(crate) fn row_dot_diff(&self, i: usize, x: &[f64], y: &[f64]) -> f64 {
        let (c, v) = self.row(i);
        let mut acc = 0.0;
        for (&j, &a) in c.iter().zip(v) {
            let j = j as usize;
            acc += a * (x[j] - y[j]);
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn products_match_dense() {
        let M = mat![[1.0, 0.0, -2.0], [0.0, 0.0, 0.0], [0.5, 3.0, 0.0]];
        let S = SparseRows::from_dense(M.as_ref());
        assert_eq!(S.nnz(), 4);
        let x = [1.0, 2.0, 3.0];
        let y = [0.5, -1.0, 2.0];
        for i in 0..3 {
            let dense = |f: &dyn Fn(usize) -> f64| (0..3).map(|j| M[(i, j)] * f(j)).sum::<f64>();
            assert_eq!(S.row_dot(i, &x), dense(&|j| x[j]));
            assert_eq!(S.row_dot_sum(i, &x, &y), dense(&|j| x[j] + y[j]));
            assert_eq!(S.row_dot_diff(i, &x, &y), dense(&|j| x[j] - y[j]));
        }
    }
}

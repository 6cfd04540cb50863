//! Compact structured matrices for the hot path.
//!
//! The observer's matrices (L, L·B, L·B·L + L·A, …) are very sparse for chain-like plants
//! (for the train: shifted diagonals and a tridiagonal block), and the simulator evaluates
//! them hundreds of thousands of times per run. A dense product would spend most of its
//! time multiplying zeros, and a row-wise sparse one spends it on short inner loops and
//! index checks. So every matrix is stored once, at construction, either by diagonals
//! (contiguous runs that the compiler vectorizes, no index arrays) when they hold at least
//! half non-zeros, or else row-wise as lists of its exact non-zeros.

use faer::MatRef;

/// `y += M x` kernels for one fixed matrix.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Structured {
    Diagonals(Diagonals),
    Rows(SparseRows),
}

impl Structured {
    /// Drops exact zeros: structural zeros of the plant stay exactly zero through the
    /// products formed at construction, so nothing is lost.
    pub(crate) fn from_dense(M: MatRef<'_, f64>) -> Self {
        let nnz = (0..M.nrows())
            .flat_map(|i| (0..M.ncols()).map(move |j| (i, j)))
            .filter(|&(i, j)| M[(i, j)] != 0.0)
            .count();
        let dia = Diagonals::from_dense(M);
        if dia.vals.len() <= 2 * nnz {
            Structured::Diagonals(dia)
        } else {
            Structured::Rows(SparseRows::from_dense(M))
        }
    }

    /// Stored values (a cost indicator).
    pub(crate) fn stored(&self) -> usize {
        match self {
            Structured::Diagonals(d) => d.vals.len(),
            Structured::Rows(r) => r.val.len(),
        }
    }

    /// `out += M x`.
    #[inline(always)]
    pub(crate) fn add_mul(&self, out: &mut [f64], x: &[f64]) {
        match self {
            Structured::Diagonals(d) => d.apply(out, |xs, v, o| {
                for ((o, &a), &b) in o.iter_mut().zip(v).zip(&x[xs..xs + v.len()]) {
                    *o += a * b;
                }
            }),
            Structured::Rows(r) => r.apply(out, |j| x[j]),
        }
    }

    /// `out += M (x + y)` without forming `x + y`.
    #[inline(always)]
    pub(crate) fn add_mul_sum(&self, out: &mut [f64], x: &[f64], y: &[f64]) {
        match self {
            Structured::Diagonals(d) => d.apply(out, |xs, v, o| {
                let n = v.len();
                for (((o, &a), &b), &c) in
                    o.iter_mut().zip(v).zip(&x[xs..xs + n]).zip(&y[xs..xs + n])
                {
                    *o += a * (b + c);
                }
            }),
            Structured::Rows(r) => r.apply(out, |j| x[j] + y[j]),
        }
    }

    /// `out += M (x − y)` without forming `x − y`.
    #[inline(always)]
    pub(crate) fn add_mul_diff(&self, out: &mut [f64], x: &[f64], y: &[f64]) {
        match self {
            Structured::Diagonals(d) => d.apply(out, |xs, v, o| {
                let n = v.len();
                for (((o, &a), &b), &c) in
                    o.iter_mut().zip(v).zip(&x[xs..xs + n]).zip(&y[xs..xs + n])
                {
                    *o += a * (b - c);
                }
            }),
            Structured::Rows(r) => r.apply(out, |j| x[j] - y[j]),
        }
    }
}

/// Storage by diagonals: diagonal `k` covers rows `lo..hi` with `x` indices from `xlo`,
/// trimmed to its first and last non-zero; values of all diagonals in one flat vector.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Diagonals {
    /// `(lo, hi, xlo, start in vals)` per stored diagonal.
    runs: Vec<[u32; 4]>,
    vals: Vec<f64>,
}

impl Diagonals {
    fn from_dense(M: MatRef<'_, f64>) -> Self {
        let (r, c) = (M.nrows() as isize, M.ncols() as isize);
        let mut runs = Vec::new();
        let mut vals = Vec::new();
        for k in -(r - 1)..c {
            // rows i with 0 ≤ i < r and 0 ≤ i + k < c
            let rows = (0.max(-k))..(r.min(c - k));
            let nz: Vec<isize> = rows
                .clone()
                .filter(|&i| M[(i as usize, (i + k) as usize)] != 0.0)
                .collect();
            if let (Some(&lo), Some(&hi)) = (nz.first(), nz.last()) {
                runs.push([
                    lo as u32,
                    (hi + 1) as u32,
                    (lo + k) as u32,
                    vals.len() as u32,
                ]);
                vals.extend((lo..=hi).map(|i| M[(i as usize, (i + k) as usize)]));
            }
        }
        Self { runs, vals }
    }

    /// Calls `f(xlo, values, out[lo..hi])` for every stored diagonal.
    #[inline(always)]
    fn apply(&self, out: &mut [f64], mut f: impl FnMut(usize, &[f64], &mut [f64])) {
        for &[lo, hi, xlo, v] in &self.runs {
            let (lo, hi, v) = (lo as usize, hi as usize, v as usize);
            f(xlo as usize, &self.vals[v..v + (hi - lo)], &mut out[lo..hi]);
        }
    }
}

/// Row-compressed (CSR) matrix with `u32` column indices, for matrices without diagonal
/// structure.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SparseRows {
    /// `ptr[i]..ptr[i+1]` indexes the non-zeros of row `i`.
    ptr: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl SparseRows {
    fn from_dense(M: MatRef<'_, f64>) -> Self {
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

    /// `out[i] += Σ_j M[i, j]·x(j)`.
    #[inline(always)]
    fn apply(&self, out: &mut [f64], x: impl Fn(usize) -> f64) {
        for (i, o) in out.iter_mut().enumerate().take(self.ptr.len() - 1) {
            let (a, b) = (self.ptr[i] as usize, self.ptr[i + 1] as usize);
            let mut acc = 0.0;
            for (&j, &v) in self.col[a..b].iter().zip(&self.val[a..b]) {
                acc += v * x(j as usize);
            }
            *o += acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::{Mat, mat};

    fn check(M: MatRef<'_, f64>, S: &Structured) {
        let (r, c) = (M.nrows(), M.ncols());
        let x: Vec<f64> = (0..c).map(|j| 1.0 + j as f64 * 0.5).collect();
        let y: Vec<f64> = (0..c).map(|j| (j as f64).sin()).collect();
        for (kind, f) in [(0, 1.0), (1, 1.0), (2, -1.0)] {
            let mut out: Vec<f64> = (0..r).map(|i| i as f64).collect();
            match kind {
                0 => S.add_mul(&mut out, &x),
                1 => S.add_mul_sum(&mut out, &x, &y),
                _ => S.add_mul_diff(&mut out, &x, &y),
            }
            for i in 0..r {
                let exact: f64 = i as f64
                    + (0..c)
                        .map(|j| M[(i, j)] * (x[j] + if kind == 0 { 0.0 } else { f * y[j] }))
                        .sum::<f64>();
                assert!(
                    (out[i] - exact).abs() <= 1e-14 * exact.abs().max(1.0),
                    "{kind}: {} vs {exact}",
                    out[i]
                );
            }
        }
    }

    #[test]
    fn banded_uses_diagonals_and_matches_dense() {
        let M = mat![
            [1.0, 0.0, 0.0, 2.0],
            [-1.0, 3.0, 0.0, 0.0],
            [0.0, -1.0, 4.0, 0.0]
        ];
        let S = Structured::from_dense(M.as_ref());
        assert!(matches!(S, Structured::Diagonals(_)));
        assert_eq!(S.stored(), 6);
        check(M.as_ref(), &S);
    }

    #[test]
    fn scattered_uses_rows_and_matches_dense() {
        // Two far-apart entries on the main diagonal: by diagonals that would store 8 values for 3.
        let M = Mat::from_fn(8, 8, |i, j| match (i, j) {
            (0, 0) => 1.0,
            (7, 7) => 2.0,
            (2, 5) => 3.0,
            _ => 0.0,
        });
        let S = Structured::from_dense(M.as_ref());
        assert!(matches!(S, Structured::Rows(_)), "{S:?}");
        check(M.as_ref(), &S);
        let D = Mat::from_fn(4, 6, |i, j| (1 + i * 6 + j) as f64);
        let S = Structured::from_dense(D.as_ref());
        check(D.as_ref(), &S);
    }
}

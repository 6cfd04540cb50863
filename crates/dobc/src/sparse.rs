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

/// Average diagonal length from which storage by diagonals beats a flat entry list.
const MIN_RUN: usize = 8;
/// Largest entry list (u32 indices): beyond it, or for unstructured matrices, rows.
const MAX_ENTRIES: usize = 1 << 16;

/// `y += M x` kernels for one fixed matrix.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Structured {
    Diagonals(Diagonals),
    Entries(Entries),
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
        let runs = dia.runs.len().max(1);
        if dia.vals.len() <= 2 * nnz && dia.vals.len() >= MIN_RUN * runs {
            // Long, dense diagonals: contiguous loops that vectorize.
            Structured::Diagonals(dia)
        } else if nnz <= MAX_ENTRIES {
            // Short or scattered structure: one flat loop over the entries, with no per-row
            // or per-diagonal overhead.
            Structured::Entries(Entries::from_dense(M))
        } else {
            Structured::Rows(SparseRows::from_dense(M))
        }
    }

    /// Stored values (a cost indicator).
    pub(crate) fn stored(&self) -> usize {
        match self {
            Structured::Diagonals(d) => d.vals.len(),
            Structured::Entries(e) => e.val.len(),
            Structured::Rows(r) => r.val.len(),
        }
    }

    /// Calls `f(i, j, M[i, j])` for every stored entry.
    pub(crate) fn for_each(&self, mut f: impl FnMut(usize, usize, f64)) {
        match self {
            Structured::Diagonals(d) => {
                for &[lo, hi, xlo, v] in &d.runs {
                    for (k, i) in (lo..hi).enumerate() {
                        f(i as usize, (xlo as usize) + k, d.vals[v as usize + k]);
                    }
                }
            }
            Structured::Entries(e) => {
                for ((&i, &j), &v) in e.row.iter().zip(&e.col).zip(&e.val) {
                    f(i as usize, j as usize, v);
                }
            }
            Structured::Rows(r) => {
                for i in 0..r.ptr.len() - 1 {
                    for k in r.ptr[i] as usize..r.ptr[i + 1] as usize {
                        f(i, r.col[k] as usize, r.val[k]);
                    }
                }
            }
        }
    }

    /// Whether `M x` sums every row in increasing column order (entry and diagonal storage),
    /// as a dense row loop does.
    pub(crate) fn sums_by_column(&self) -> bool {
        !matches!(self, Structured::Rows(_))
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
            Structured::Entries(e) => e.apply(out, x, x, |a, _| a),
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
            Structured::Entries(e) => e.apply(out, x, y, |a, b| a + b),
            Structured::Rows(r) => r.apply(out, |j| x[j] + y[j]),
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

/// Flat list of the non-zeros in diagonal-major order, so that consecutive updates go to
/// different rows and do not wait on each other.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entries {
    nrows: usize,
    ncols: usize,
    row: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl Entries {
    fn from_dense(M: MatRef<'_, f64>) -> Self {
        let (r, c) = (M.nrows() as isize, M.ncols() as isize);
        let (mut row, mut col, mut val) = (Vec::new(), Vec::new(), Vec::new());
        for k in -(r - 1)..c {
            for i in (0.max(-k))..(r.min(c - k)) {
                let v = M[(i as usize, (i + k) as usize)];
                if v != 0.0 {
                    row.push(i as u32);
                    col.push((i + k) as u32);
                    val.push(v);
                }
            }
        }
        Self {
            nrows: M.nrows(),
            ncols: M.ncols(),
            row,
            col,
            val,
        }
    }

    /// `out[i] += M[i, j]·op(x[j], y[j])` over the entries.
    ///
    /// # Panics
    /// If `out` is shorter than `nrows` or `x`, `y` shorter than `ncols`.
    #[inline(always)]
    fn apply(&self, out: &mut [f64], x: &[f64], y: &[f64], op: impl Fn(f64, f64) -> f64) {
        assert!(out.len() >= self.nrows && x.len() >= self.ncols && y.len() >= self.ncols);
        for ((&i, &j), &v) in self.row.iter().zip(&self.col).zip(&self.val) {
            let (i, j) = (i as usize, j as usize);
            // SAFETY: from_dense stores only i < nrows and j < ncols, and the assert above
            // checked the slice lengths against them; this loop is the observer's hot path.
            unsafe {
                let xy = op(*x.get_unchecked(j), *y.get_unchecked(j));
                *out.get_unchecked_mut(i) += v * xy;
            }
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
        for kind in [0, 1] {
            let mut out: Vec<f64> = (0..r).map(|i| i as f64).collect();
            match kind {
                0 => S.add_mul(&mut out, &x),
                _ => S.add_mul_sum(&mut out, &x, &y),
            }
            for i in 0..r {
                let exact: f64 = i as f64
                    + (0..c)
                        .map(|j| M[(i, j)] * (x[j] + if kind == 0 { 0.0 } else { y[j] }))
                        .sum::<f64>();
                assert!(
                    (out[i] - exact).abs() <= 1e-14 * exact.abs().max(1.0),
                    "{kind}: {} vs {exact}",
                    out[i]
                );
            }
        }
    }

    fn all_kinds(M: MatRef<'_, f64>) -> [Structured; 3] {
        [
            Structured::Diagonals(Diagonals::from_dense(M)),
            Structured::Entries(Entries::from_dense(M)),
            Structured::Rows(SparseRows::from_dense(M)),
        ]
    }

    #[test]
    fn every_storage_matches_dense() {
        let banded = mat![
            [1.0, 0.0, 0.0, 2.0],
            [-1.0, 3.0, 0.0, 0.0],
            [0.0, -1.0, 4.0, 0.0]
        ];
        let scattered = Mat::from_fn(8, 8, |i, j| match (i, j) {
            (0, 0) => 1.0,
            (7, 7) => 2.0,
            (2, 5) => 3.0,
            _ => 0.0,
        });
        let dense = Mat::from_fn(4, 6, |i, j| (1 + i * 6 + j) as f64);
        for M in [banded.as_ref(), scattered.as_ref(), dense.as_ref()] {
            for S in all_kinds(M) {
                check(M, &S);
            }
        }
        assert_eq!(
            Structured::Diagonals(Diagonals::from_dense(banded.as_ref())).stored(),
            6
        );
        assert_eq!(
            Structured::Entries(Entries::from_dense(banded.as_ref())).stored(),
            6
        );
    }

    #[test]
    fn long_diagonals_are_stored_by_diagonals_short_ones_as_entries() {
        let tri = |n: usize| {
            Mat::from_fn(n, n, |i, j| {
                if i.abs_diff(j) <= 1 {
                    1.0 + i as f64
                } else {
                    0.0
                }
            })
        };
        assert!(matches!(
            Structured::from_dense(tri(30).as_ref()),
            Structured::Diagonals(_)
        ));
        assert!(matches!(
            Structured::from_dense(tri(3).as_ref()),
            Structured::Entries(_)
        ));
    }
}

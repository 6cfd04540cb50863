//! The plant side of the slice loops (unit count known at run time): the continuous loop
//! (`runner/closed_loop.rs`, with the observer in its state) and the sampled one's grid
//! (`runner/sampled.rs`, the plant alone between controller samples) both evaluate it here.
//! The operations and their order are those of the fixed-size forms of [`super`], so every
//! loop gives the same bits.

use std::borrow::Cow;

use train_model::{Reference, TrainModel};

/// Row-sparse copy of the velocity rows of A, for [A X]_v in the truth.
///
/// Skipping the zero entries gives the dense sum's bits for a finite X: each sum starts from
/// +0.0, so it is never −0.0, and adding a ±0.0 product leaves it as it is. (A non-finite X
/// fails the loops' divergence check at that sample either way.)
#[derive(Clone, Debug)]
pub(crate) struct SparseRows {
    ptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl SparseRows {
    /// From the n dense rows of 2n entries each (row-major, n × 2n).
    pub(crate) fn new(rows: &[f64], n: usize) -> Self {
        let (mut ptr, mut col, mut val) = (vec![0], Vec::new(), Vec::new());
        for row in rows.chunks_exact(2 * n).take(n) {
            for (j, &a) in row.iter().enumerate() {
                if a != 0.0 {
                    col.push(j);
                    val.push(a);
                }
            }
            ptr.push(col.len());
        }
        Self { ptr, col, val }
    }

    #[inline(always)]
    fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let (a, b) = (self.ptr[i], self.ptr[i + 1]);
        let mut s = 0.0;
        for (c, v) in self.col[a..b].iter().zip(&self.val[a..b]) {
            s += v * x[*c];
        }
        s
    }
}

/// A run's plant for the slice loops: the model (with the run's ρ), its constants as vectors,
/// the velocity rows of A, and the absolute state and its derivative of the latest
/// [`SlicePlant::rhs`]. Every loop of a run, slice or fixed-size, starts from one.
#[derive(Clone)]
pub(crate) struct SlicePlant<'a> {
    pub(crate) n: usize,
    pub(crate) model: Cow<'a, TrainModel>,
    pub(crate) rho: Vec<f64>,
    pub(crate) masses: Vec<f64>,
    /// (i−1)·S.
    pub(crate) offset: Vec<f64>,
    /// The velocity rows of A, dense (n × 2n, row-major), for the fixed-size loops.
    pub(crate) a_v_dense: Vec<f64>,
    a_v: SparseRows,
    pub(crate) abs: Vec<f64>,
    pub(crate) ds: Vec<f64>,
}

impl<'a> SlicePlant<'a> {
    /// The plant of `model` in the closed loop whose linear error model has the matrix `A`.
    pub(crate) fn new(model: Cow<'a, TrainModel>, A: faer::MatRef<'_, f64>) -> Self {
        let n = model.n();
        let a_v_dense: Vec<f64> = (n..2 * n)
            .flat_map(|i| (0..2 * n).map(move |j| A[(i, j)]))
            .collect();
        Self {
            n,
            rho: model.rho().to_vec(),
            masses: model.masses().to_vec(),
            offset: (0..n).map(|i| i as f64 * model.spacing()).collect(),
            model,
            a_v: SparseRows::new(&a_v_dense, n),
            a_v_dense,
            abs: vec![0.0; 2 * n],
            ds: vec![0.0; 2 * n],
        }
    }

    /// dX/dt at the error state X under the force `f` and the external force `o`, with the
    /// reference `r` (docs/model.md#plant); leaves the absolute state [x, v] in `abs` and its
    /// derivative in `ds`.
    #[inline(always)]
    pub(crate) fn rhs(
        &mut self,
        t: f64,
        r: Reference,
        X: &[f64],
        f: &[f64],
        o: &[f64],
        dX: &mut [f64],
    ) {
        let n = self.n;
        let (X, dX, offset) = (&X[..2 * n], &mut dX[..2 * n], &self.offset[..n]);
        let (abs, ds) = (&mut self.abs[..2 * n], &mut self.ds[..2 * n]);
        for i in 0..n {
            abs[i] = X[i] + r.x - offset[i];
            abs[n + i] = X[n + i] + r.v;
        }
        self.model.derivative(t, abs, &f[..n], &o[..n], ds);
        for i in 0..n {
            dX[i] = ds[i] - r.v;
            dX[n + i] = ds[n + i] - r.a;
        }
    }

    /// The truth (docs/closed-loop.md#true-disturbance) after [`SlicePlant::rhs`]: d = M·(dṽ/dt
    /// − [A X]_v) − w_m and e = d̂ − d into `d` and `e`; returns the traction power
    /// Σ_i ρ_i f_i v_i (from 0.0, i increasing), v the absolute speeds of that evaluation.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn truth(
        &self,
        X: &[f64],
        dX: &[f64],
        f: &[f64],
        w_m: &[f64],
        d_hat: &[f64],
        d: &mut [f64],
        e: &mut [f64],
    ) -> f64 {
        let n = self.n;
        let (rho, m, f, w_m, d_hat) = (
            &self.rho[..n],
            &self.masses[..n],
            &f[..n],
            &w_m[..n],
            &d_hat[..n],
        );
        let (d, e, dv, v) = (&mut d[..n], &mut e[..n], &dX[n..2 * n], &self.abs[n..2 * n]);
        let mut power = 0.0;
        for i in 0..n {
            let ax = self.a_v.row_dot(i, X);
            d[i] = m[i] * (dv[i] - ax) - w_m[i];
            e[i] = d_hat[i] - d[i];
            power += rho[i] * f[i] * v[i];
        }
        power
    }
}

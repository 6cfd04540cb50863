//! The continuous-time observer of the paper's eq. 13 (see `docs/observer.md`).

use crate::sparse::Structured;
use crate::strategy::Gains;
use crate::terms;
use crate::{FixedMatrices, FixedObserver, ObserverError, Strategy, validate};
use faer::{Mat, MatRef};

/// Disturbance observer for `Ẋ = A X + B w + B d` (paper eq. 13, signs restored):
///
/// ```text
/// d̂ = P + L X
/// Ṗ = −LB·P − LB·L·X − L·(A X + B w_m) − c·sat(ê/δ)
/// ```
///
/// With the causal strategy the predictor `X̂̇ = A X + B(w_m + d̂) + ℓ(X − X̂)` runs beside
/// `P`, reduced to `ζ = B⁺X̂ ∈ ℝ^m` (exact, because `ê = −ℓ(B⁺X − ζ)` needs nothing else):
///
/// ```text
/// ζ̇ = B⁺A·X + (w_m + d̂) + ℓ(B⁺X − ζ),   ζ(0) = B⁺X(0)
/// ```
///
/// The observer state is `z = [P, ζ]` (`ζ` only for [`Strategy::IdobcCausal`] and
/// [`Strategy::IdobcRobust`]).
///
/// Immutable after construction; holds the structured products in row-sparse form, so
/// [`derivative`](Self::derivative) and [`d_hat`](Self::d_hat) cost one multiply-add per
/// structural non-zero and allocate nothing.
#[derive(Debug, Clone)]
pub struct Observer {
    nx: usize,
    m: usize,
    strategy: Strategy,
    /// `c` and `1/δ` (zero `c` for TDOBC), hoisted out of the hot path.
    c: f64,
    inv_delta: f64,
    ell: f64,
    /// `ℓ/δ`: `ê/δ = −(ℓ/δ)(B⁺X − ζ)`.
    ell_inv_delta: f64,
    LB_dense: Mat<f64>,
    L: Structured,
    /// Diagonal of `−L·B`, held densely so that the first pass over `Ṗ` writes it instead of
    /// zero-filling and accumulating (the fill was a `memset` call on a tiny slice).
    neg_LB_diag: Vec<f64>,
    /// `−L·B` without its diagonal (empty when `L·B` is diagonal, as for the train).
    neg_LB_off: Structured,
    /// `−(LB·L + L·A)`: `Ṗ = −LB(P + w_m) − (LB·L + L·A) X − c·sat(ê/δ)` is eq. 13 regrouped.
    neg_G: Structured,
    /// `B⁺A + L`: `ζ̇ = (B⁺A + L) X + (P + w_m) + ℓ(B⁺X − ζ)` is the reduced predictor with
    /// `d̂ = P + L X`.
    H: Structured,
    /// `B⁺ = (BᵀB)⁻¹Bᵀ`.
    Bplus: Structured,
}

impl Observer {
    /// Builds the observer for the plant `(A, B)` with gain `L` and a strategy.
    ///
    /// `A` is `nx×nx`, `B` is `nx×m`, `L` is `m×nx`. Checks: shapes, finite entries,
    /// `c ≥ 0`, `δ > 0`, `ℓ > 0` (all finite), `B` of full column rank, and `−L·B` Hurwitz
    /// (every eigenvalue of `L·B` with a positive real part).
    pub fn new(
        A: MatRef<'_, f64>,
        B: MatRef<'_, f64>,
        L: MatRef<'_, f64>,
        strategy: Strategy,
    ) -> Result<Self, ObserverError> {
        validate::non_empty("A", A)?;
        validate::non_empty("B", B)?;
        let nx = A.nrows();
        let m = B.ncols();
        validate::shape("A", A, nx, nx)?;
        validate::shape("B", B, nx, m)?;
        validate::shape("L", L, m, nx)?;
        validate::finite("A", A)?;
        validate::finite("B", B)?;
        validate::finite("L", L)?;
        let Gains {
            c,
            inv_delta,
            ell,
            ell_inv_delta,
            ..
        } = Gains::new(strategy)?;
        validate::full_column_rank(B)?;
        let LB = L * B;
        validate::hurwitz(LB.as_ref())?;
        let neg_G = -(&LB * L + L * A);
        let empty = || Structured::from_dense(Mat::<f64>::zeros(0, 0).as_ref());
        let (H, Bplus) = if strategy.has_predictor() {
            let Bplus = validate::left_inverse(B)?;
            (
                Structured::from_dense((&Bplus * A + L).as_ref()),
                Structured::from_dense(Bplus.as_ref()),
            )
        } else {
            (empty(), empty())
        };
        Ok(Self {
            nx,
            m,
            strategy,
            c,
            inv_delta,
            ell,
            ell_inv_delta,
            L: Structured::from_dense(L),
            neg_LB_diag: (0..m).map(|i| -LB[(i, i)]).collect(),
            neg_LB_off: Structured::from_dense(
                Mat::from_fn(m, m, |i, j| if i == j { 0.0 } else { -LB[(i, j)] }).as_ref(),
            ),
            neg_G: Structured::from_dense(neg_G.as_ref()),
            H,
            Bplus,
            LB_dense: LB,
        })
    }

    /// Number of plant states `nx`.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of disturbance/input channels `m` (length of `d`, `d̂`, `w_m`).
    pub fn m(&self) -> usize {
        self.m
    }

    /// Length of the observer state `z`: `m` for `P`, plus `m` for the causal predictor's
    /// `ζ = B⁺X̂`.
    pub fn state_len(&self) -> usize {
        if self.strategy.has_predictor() {
            2 * self.m
        } else {
            self.m
        }
    }

    /// The strategy the observer was built with.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// `L·B` (`m×m`), e.g. for [`iss_bound`](crate::iss_bound).
    pub fn lb(&self) -> MatRef<'_, f64> {
        self.LB_dense.as_ref()
    }

    /// Number of stored matrix values the hot path multiplies per
    /// [`derivative`](Self::derivative) and [`d_hat`](Self::d_hat) (a cost indicator).
    pub fn stored_values(&self) -> usize {
        [&self.L, &self.neg_LB_off, &self.neg_G, &self.H, &self.Bplus]
            .iter()
            .map(|s| s.stored())
            .sum::<usize>()
            + self.neg_LB_diag.len()
    }

    /// Initial observer state: `P(0) = −L X(0)` (so `d̂(0) = 0`) and
    /// `X̂(0) = X(0)`, i.e. `ζ(0) = B⁺X(0)`.
    ///
    /// # Panics
    /// If `X0.len() != nx` or `z.len() != state_len()`.
    pub fn init(&self, X0: &[f64], z: &mut [f64]) {
        assert_eq!(X0.len(), self.nx, "X0 must have length nx");
        assert_eq!(z.len(), self.state_len(), "z must have length state_len()");
        let (P, zeta) = z.split_at_mut(self.m);
        P.fill(0.0);
        self.L.add_mul(P, X0);
        for p in P.iter_mut() {
            *p = -*p;
        }
        zeta.fill(0.0);
        self.Bplus.add_mul(zeta, X0);
    }

    /// The estimate `d̂ = P + L X` for observer state `z` and plant state `X`.
    ///
    /// # Panics
    /// If a slice has the wrong length (`z`: `state_len()`, `X`: `nx`, `d_hat`: `m`).
    #[inline]
    pub fn d_hat(&self, z: &[f64], X: &[f64], d_hat: &mut [f64]) {
        assert!(
            z.len() == self.state_len() && X.len() == self.nx && d_hat.len() == self.m,
            "d_hat: slice lengths must be z: state_len(), X: nx, d_hat: m"
        );
        d_hat.copy_from_slice(&z[..self.m]);
        self.L.add_mul(d_hat, X);
    }

    /// Continuous form: `dz/dt` for the observer state `z`, plant state `X` and modeled input
    /// `w_m`; `e_true = d̂ − d` from the truth is used by [`Strategy::IdobcOracle`] only and
    /// ignored by the other strategies.
    ///
    /// If the oracle gets `e_true = None` the switching term is left out for this call (the
    /// observer behaves as TDOBC); use [`try_derivative`](Self::try_derivative) to get a
    /// typed error instead.
    ///
    /// # Panics
    /// If a slice has the wrong length (`z`, `dz`: `state_len()`, `X`: `nx`, `w_m`: `m`,
    /// `e_true`: `m`).
    #[inline]
    pub fn derivative(
        &self,
        z: &[f64],
        X: &[f64],
        w_m: &[f64],
        e_true: Option<&[f64]>,
        dz: &mut [f64],
    ) {
        let k = self.ell_inv_delta;
        self.derivative_with(z, X, w_m, e_true, |_| k, dz);
    }

    /// `dz/dt` of the causal IDOBC with a boundary layer per channel: `ell_inv_delta[i]` is
    /// `ℓ/δ_i` (the robust strategy's, from its noise measurement in
    /// [`DiscreteObserver::step`](crate::DiscreteObserver::step)). With every `δ_i = δ` this is
    /// [`derivative`](Self::derivative); strategies without the predictor ignore it.
    ///
    /// # Panics
    /// As [`derivative`](Self::derivative), and if `ell_inv_delta.len() != m`.
    #[inline]
    pub fn derivative_robust(
        &self,
        z: &[f64],
        X: &[f64],
        w_m: &[f64],
        ell_inv_delta: &[f64],
        dz: &mut [f64],
    ) {
        assert_eq!(
            ell_inv_delta.len(),
            self.m,
            "ell_inv_delta must have length m"
        );
        self.derivative_with(z, X, w_m, None, |i| ell_inv_delta[i], dz);
    }

    /// The predictor residual `r = B⁺X − ζ` (`ê = −ℓr`) into `r`; zeros without predictor.
    pub(crate) fn residual(&self, z: &[f64], X: &[f64], r: &mut [f64]) {
        if !self.strategy.has_predictor() {
            r.fill(0.0);
            return;
        }
        for (d, &q) in r.iter_mut().zip(&z[self.m..]) {
            *d = -q;
        }
        self.Bplus.add_mul(r, X);
    }

    #[inline(always)]
    fn derivative_with(
        &self,
        z: &[f64],
        X: &[f64],
        w_m: &[f64],
        e_true: Option<&[f64]>,
        ell_inv_delta: impl Fn(usize) -> f64,
        dz: &mut [f64],
    ) {
        let (m, nx) = (self.m, self.nx);
        assert!(
            z.len() == self.state_len()
                && dz.len() == self.state_len()
                && X.len() == nx
                && w_m.len() == m
                && e_true.is_none_or(|e| e.len() == m),
            "derivative: slice lengths must be z, dz: state_len(), X: nx, w_m, e_true: m"
        );
        let (P, zeta) = z.split_at(m);
        let (dP, dzeta) = dz.split_at_mut(m);
        let c = self.c;
        let diag = &self.neg_LB_diag[..m];
        // dP starts as the diagonal part of −LB(P + w_m) plus the switching term −c·sat(ê/δ);
        // the rest of the linear part is added after.
        match (self.strategy, e_true) {
            (Strategy::IdobcOracle { .. }, Some(e)) if c != 0.0 => {
                let k = self.inv_delta;
                for ((((d, &e), &g), &p), &w) in dP.iter_mut().zip(e).zip(diag).zip(P).zip(w_m) {
                    *d = terms::oracle(g, p, w, e, c, k);
                }
            }
            (Strategy::IdobcCausal { .. } | Strategy::IdobcRobust { .. }, _) => {
                // dζ holds r = B⁺X − ζ first (ê = −ℓr), then becomes ζ̇.
                for (d, &q) in dzeta.iter_mut().zip(zeta) {
                    *d = -q;
                }
                self.Bplus.add_mul(dzeta, X);
                let ell = self.ell;
                for (i, ((((d, r), &g), &p), &w)) in dP
                    .iter_mut()
                    .zip(dzeta.iter_mut())
                    .zip(diag)
                    .zip(P)
                    .zip(w_m)
                    .enumerate()
                {
                    (*d, *r) = terms::causal(g, p + w, *r, c, ell, ell_inv_delta(i));
                }
                self.H.add_mul(dzeta, X);
            }
            _ => {
                for (((d, &g), &p), &w) in dP.iter_mut().zip(diag).zip(P).zip(w_m) {
                    *d = terms::tdobc(g, p + w);
                }
            }
        }
        self.neg_LB_off.add_mul_sum(dP, P, w_m);
        self.neg_G.add_mul(dP, X);
    }

    /// Checked [`derivative`](Self::derivative): typed errors for wrong slice lengths and
    /// for [`Strategy::IdobcOracle`] without `e_true`.
    pub fn try_derivative(
        &self,
        z: &[f64],
        X: &[f64],
        w_m: &[f64],
        e_true: Option<&[f64]>,
        dz: &mut [f64],
    ) -> Result<(), ObserverError> {
        self.check_inputs(z.len(), X, w_m, e_true)?;
        check_len("dz", dz.len(), self.state_len())?;
        self.derivative(z, X, w_m, e_true, dz);
        Ok(())
    }

    pub(crate) fn check_inputs(
        &self,
        z_len: usize,
        X: &[f64],
        w_m: &[f64],
        e_true: Option<&[f64]>,
    ) -> Result<(), ObserverError> {
        check_len("z", z_len, self.state_len())?;
        check_len("X", X.len(), self.nx)?;
        check_len("w_m", w_m.len(), self.m)?;
        match (self.strategy, e_true) {
            (Strategy::IdobcOracle { .. }, None) => Err(ObserverError::MissingOracleError),
            (_, Some(e)) => check_len("e_true", e.len(), self.m),
            _ => Ok(()),
        }
    }
}

impl Observer {
    /// The same observer with fixed sizes `M = m()`, `NX = nx()` and dense rows, for hot loops
    /// whose sizes are known at compile time (every short loop unrolls, no bounds checks, no
    /// dispatch on the storage kind). None when the sizes differ, or when a matrix is stored
    /// by rows (large, unstructured), whose sums run in another order.
    ///
    /// Its products sum every row in increasing column order, as [`derivative`](Self::derivative)
    /// and [`d_hat`](Self::d_hat) do over the stored non-zeros, so the results agree bit for bit
    /// for finite inputs (the extra terms are exact zeros).
    ///
    /// ```
    /// use dobc::{Observer, Strategy};
    /// use faer::mat;
    /// let A = mat![[0.0, 1.0], [-2.0, -0.5]];
    /// let B = mat![[0.0], [1.0]];
    /// let L = mat![[0.0, 30.0]];
    /// let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), Strategy::Tdobc).unwrap();
    /// let fixed = obs.fixed::<1, 2>().unwrap();
    /// let (z, X, w) = ([0.3], [0.1, -0.2], [1.5]);
    /// let (mut d, mut dz) = ([0.0], [0.0]);
    /// obs.d_hat(&z, &X, &mut d);
    /// obs.derivative(&z, &X, &w, None, &mut dz);
    /// assert_eq!(fixed.d_hat(&z, &X), d);
    /// let mut dP = [0.0];
    /// fixed.derivative_tdobc(&z, &X, &w, &mut dP);
    /// assert_eq!(dP, dz);
    /// assert!(obs.fixed::<2, 4>().is_none());
    /// ```
    pub fn fixed<const M: usize, const NX: usize>(&self) -> Option<FixedObserver<M, NX>> {
        let all = [&self.L, &self.neg_LB_off, &self.neg_G, &self.H, &self.Bplus];
        if !all.iter().all(|s| s.sums_by_column()) {
            return None;
        }
        FixedObserver::new(self.strategy, &self.fixed_matrices()?).ok()
    }

    /// The matrices this observer multiplies, as arrays for a [`FixedObserver`] (for example
    /// to store them in a `no_std` controller's firmware): the exact values formed at
    /// construction, so a [`FixedObserver`] built from them computes what
    /// [`fixed`](Self::fixed) gives. `H` and `B⁺` are zeros unless the strategy is causal.
    /// None when the sizes differ from `M = m()`, `NX = nx()`.
    pub fn fixed_matrices<const M: usize, const NX: usize>(&self) -> Option<FixedMatrices<M, NX>> {
        if self.m != M || self.nx != NX {
            return None;
        }
        fn dense<const R: usize, const C: usize>(s: &Structured, sign: f64) -> [[f64; C]; R] {
            let mut out = [[0.0; C]; R];
            s.for_each(|i, j, v| out[i][j] = sign * v);
            out
        }
        let mut LB = dense::<M, M>(&self.neg_LB_off, -1.0);
        for i in 0..M {
            LB[i][i] = -self.neg_LB_diag[i];
        }
        Some(FixedMatrices {
            L: dense(&self.L, 1.0),
            LB,
            G: dense(&self.neg_G, -1.0),
            H: dense(&self.H, 1.0),
            Bplus: dense(&self.Bplus, 1.0),
        })
    }
}

pub(crate) fn check_len(
    name: &'static str,
    len: usize,
    expected: usize,
) -> Result<(), ObserverError> {
    if len == expected {
        Ok(())
    } else {
        Err(ObserverError::SliceLength {
            name,
            len,
            expected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-unit chain plant (tridiagonal position coupling, diagonal speed damping).
    fn chain() -> (Mat<f64>, Mat<f64>) {
        let m = 3;
        let A = Mat::from_fn(2 * m, 2 * m, |i, j| match (i, j) {
            (i, j) if i < m => f64::from(u8::from(j == i + m)),
            (i, j) if j < m && (i - m).abs_diff(j) <= 1 => {
                if i - m == j {
                    -1.7 - 0.1 * j as f64
                } else {
                    0.85
                }
            }
            (i, j) if j == i => -0.06,
            _ => 0.0,
        });
        let B = Mat::from_fn(2 * m, m, |i, j| if i == j + m { 1e-5 } else { 0.0 });
        (A, B)
    }

    /// Every strategy, with the chain-structured L of the train and a dense L: the fixed form
    /// gives the same bits as the sparse kernels.
    #[test]
    fn fixed_form_is_bit_identical() {
        let (A, B) = chain();
        let L_chain = Mat::from_fn(3, 6, |i, j| if j == i + 3 { 3e4 } else { 0.0 });
        let L_dense = Mat::from_fn(3, 6, |i, j| {
            if j == i + 3 {
                3e4
            } else {
                100.0 * (1.0 + i as f64 - 0.3 * j as f64)
            }
        });
        let strategies = [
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
        ];
        for L in [&L_chain, &L_dense] {
            for s in strategies {
                let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
                let f = obs.fixed::<3, 6>().unwrap();
                for k in 0..20 {
                    let g = |i: usize| ((k * 7 + i * 13) as f64 * 0.37).sin();
                    let X: [f64; 6] = std::array::from_fn(|i| 0.01 * g(i));
                    let z: [f64; 6] = std::array::from_fn(|i| 1e3 * g(i + 6));
                    let w: [f64; 3] = std::array::from_fn(|i| 5e3 * g(i + 12));
                    let e: [f64; 3] = std::array::from_fn(|i| 80.0 * g(i + 15));
                    let len = obs.state_len();
                    let (mut d, mut dz) = ([0.0; 3], [0.0; 6]);
                    obs.d_hat(&z[..len], &X, &mut d);
                    assert_eq!(f.d_hat(&z[..3].try_into().unwrap(), &X), d);
                    let e_true = matches!(s, Strategy::IdobcOracle { .. }).then_some(&e[..]);
                    obs.derivative(&z[..len], &X, &w, e_true, &mut dz[..len]);
                    let P: [f64; 3] = z[..3].try_into().unwrap();
                    let zeta: [f64; 3] = z[3..].try_into().unwrap();
                    let (mut dP, mut dzeta) = ([0.0; 3], [0.0; 3]);
                    match s {
                        Strategy::Tdobc => f.derivative_tdobc(&P, &X, &w, &mut dP),
                        Strategy::IdobcOracle { .. } => {
                            f.derivative_oracle(&P, &X, &w, &e, &mut dP)
                        }
                        Strategy::IdobcCausal { .. } | Strategy::IdobcRobust { .. } => {
                            f.derivative_causal(&P, &zeta, &X, &w, &mut dP, &mut dzeta)
                        }
                    }
                    assert_eq!(dP[..], dz[..3], "{s:?} dP");
                    if len == 6 {
                        assert_eq!(dzeta[..], dz[3..], "{s:?} dzeta");
                    }
                }
            }
        }
        let obs = Observer::new(A.as_ref(), B.as_ref(), L_chain.as_ref(), Strategy::Tdobc);
        assert!(obs.unwrap().fixed::<2, 4>().is_none());
    }
}

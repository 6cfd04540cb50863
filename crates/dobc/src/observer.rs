//! The continuous-time observer of the paper's eq. 13 (spec section 5).

use crate::sparse::Structured;
use crate::{ObserverError, Strategy, validate};
use faer::{Mat, MatRef};

/// Disturbance observer for `Ẋ = A X + B w + B d` (paper eq. 13, signs restored):
///
/// ```text
/// d̂ = P + L X
/// Ṗ = −LB·P − LB·L·X − L·(A X + B w_m) − c·sat(ê/δ)
/// ```
///
/// With the causal strategy a predictor `X̂̇ = A X + B(w_m + d̂) + ℓ(X − X̂)` runs beside `P`.
/// The observer state is `z = [P, X̂]` (`X̂` only for [`Strategy::IdobcCausal`]).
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
    LB_dense: Mat<f64>,
    L: Structured,
    /// `−L·B`.
    neg_LB: Structured,
    /// `−(LB·L + L·A)`: `Ṗ = −LB(P + w_m) − (LB·L + L·A) X − c·sat(ê/δ)` is eq. 13 regrouped.
    neg_G: Structured,
    /// `A + B·L`: `X̂̇ = (A + BL) X + B(P + w_m) + ℓ(X − X̂)` is the predictor with `d̂ = P + L X`.
    F: Structured,
    B: Structured,
    /// `−ℓ·B⁺`, so that `ê = (−ℓB⁺)(X − X̂)`.
    neg_ell_Bplus: Structured,
}

#[inline(always)]
fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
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
        let (c, inv_delta, ell) = match strategy {
            Strategy::Tdobc => (0.0, 0.0, 0.0),
            Strategy::IdobcOracle { c, delta } => {
                validate::param("c", c, false)?;
                validate::param("delta", delta, true)?;
                (c, 1.0 / delta, 0.0)
            }
            Strategy::IdobcCausal { c, delta, ell } => {
                validate::param("c", c, false)?;
                validate::param("delta", delta, true)?;
                validate::param("ell", ell, true)?;
                (c, 1.0 / delta, ell)
            }
        };
        validate::full_column_rank(B)?;
        let LB = L * B;
        validate::hurwitz(LB.as_ref())?;
        let neg_G = -(&LB * L + L * A);
        let empty = || Structured::from_dense(Mat::<f64>::zeros(0, 0).as_ref());
        let (F, Bs, neg_ell_Bplus) = if let Strategy::IdobcCausal { .. } = strategy {
            let Bplus = validate::left_inverse(B)?;
            (
                Structured::from_dense((A + B * L).as_ref()),
                Structured::from_dense(B),
                Structured::from_dense((Bplus * (-ell)).as_ref()),
            )
        } else {
            (empty(), empty(), empty())
        };
        Ok(Self {
            nx,
            m,
            strategy,
            c,
            inv_delta,
            ell,
            L: Structured::from_dense(L),
            neg_LB: Structured::from_dense((-&LB).as_ref()),
            neg_G: Structured::from_dense(neg_G.as_ref()),
            F,
            B: Bs,
            neg_ell_Bplus,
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

    /// Length of the observer state `z`: `m` for `P`, plus `nx` for the causal predictor `X̂`.
    pub fn state_len(&self) -> usize {
        match self.strategy {
            Strategy::IdobcCausal { .. } => self.m + self.nx,
            _ => self.m,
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
        [
            &self.L,
            &self.neg_LB,
            &self.neg_G,
            &self.F,
            &self.B,
            &self.neg_ell_Bplus,
        ]
        .iter()
        .map(|s| s.stored())
        .sum()
    }

    /// Initial observer state from spec section 5: `P(0) = −L X(0)` (so `d̂(0) = 0`) and
    /// `X̂(0) = X(0)`.
    ///
    /// # Panics
    /// If `X0.len() != nx` or `z.len() != state_len()`.
    pub fn init(&self, X0: &[f64], z: &mut [f64]) {
        assert_eq!(X0.len(), self.nx, "X0 must have length nx");
        assert_eq!(z.len(), self.state_len(), "z must have length state_len()");
        let (P, Xh) = z.split_at_mut(self.m);
        P.fill(0.0);
        self.L.add_mul(P, X0);
        for p in P.iter_mut() {
            *p = -*p;
        }
        Xh.copy_from_slice(&X0[..Xh.len()]);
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
        let (m, nx) = (self.m, self.nx);
        assert!(
            z.len() == self.state_len()
                && dz.len() == self.state_len()
                && X.len() == nx
                && w_m.len() == m
                && e_true.is_none_or(|e| e.len() == m),
            "derivative: slice lengths must be z, dz: state_len(), X: nx, w_m, e_true: m"
        );
        let (P, Xh) = z.split_at(m);
        let (dP, dXh) = dz.split_at_mut(m);
        let (c, k) = (self.c, self.inv_delta);
        // dP starts as the switching term −c·sat(ê/δ), then the linear part is added.
        match (self.strategy, e_true) {
            (Strategy::IdobcOracle { .. }, Some(e)) if c != 0.0 => {
                for (d, &e) in dP.iter_mut().zip(e) {
                    *d = -c * sat(e * k);
                }
            }
            (Strategy::IdobcCausal { .. }, _) if c != 0.0 => {
                dP.fill(0.0);
                self.neg_ell_Bplus.add_mul_diff(dP, X, Xh);
                for d in dP.iter_mut() {
                    *d = -c * sat(*d * k);
                }
            }
            _ => dP.fill(0.0),
        }
        self.neg_LB.add_mul_sum(dP, P, w_m);
        self.neg_G.add_mul(dP, X);
        if let Strategy::IdobcCausal { .. } = self.strategy {
            let ell = self.ell;
            for ((d, &x), &xh) in dXh.iter_mut().zip(X).zip(Xh) {
                *d = ell * (x - xh);
            }
            self.F.add_mul(dXh, X);
            self.B.add_mul_sum(dXh, P, w_m);
        }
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

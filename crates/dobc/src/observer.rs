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
/// With the causal strategy the predictor `X̂̇ = A X + B(w_m + d̂) + ℓ(X − X̂)` runs beside
/// `P`, reduced to `ζ = B⁺X̂ ∈ ℝ^m` (exact, because `ê = −ℓ(B⁺X − ζ)` needs nothing else):
///
/// ```text
/// ζ̇ = B⁺A·X + (w_m + d̂) + ℓ(B⁺X − ζ),   ζ(0) = B⁺X(0)
/// ```
///
/// The observer state is `z = [P, ζ]` (`ζ` only for [`Strategy::IdobcCausal`]).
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
        let (H, Bplus) = if let Strategy::IdobcCausal { .. } = strategy {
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
            ell_inv_delta: ell * inv_delta,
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
        match self.strategy {
            Strategy::IdobcCausal { .. } => 2 * self.m,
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
        [&self.L, &self.neg_LB_off, &self.neg_G, &self.H, &self.Bplus]
            .iter()
            .map(|s| s.stored())
            .sum::<usize>()
            + self.neg_LB_diag.len()
    }

    /// Initial observer state from spec section 5: `P(0) = −L X(0)` (so `d̂(0) = 0`) and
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
                    *d = g * (p + w) - c * sat(e * k);
                }
            }
            (Strategy::IdobcCausal { .. }, _) => {
                // dζ holds r = B⁺X − ζ first (ê = −ℓr), then becomes ζ̇.
                for (d, &q) in dzeta.iter_mut().zip(zeta) {
                    *d = -q;
                }
                self.Bplus.add_mul(dzeta, X);
                let k = self.ell_inv_delta;
                for ((((d, &r), &g), &p), &w) in
                    dP.iter_mut().zip(&*dzeta).zip(diag).zip(P).zip(w_m)
                {
                    *d = g * (p + w) - c * sat(-r * k);
                }
                let ell = self.ell;
                for ((d, &p), &w) in dzeta.iter_mut().zip(P).zip(w_m) {
                    *d = ell * *d + (p + w);
                }
                self.H.add_mul(dzeta, X);
            }
            _ => {
                for (((d, &g), &p), &w) in dP.iter_mut().zip(diag).zip(P).zip(w_m) {
                    *d = g * (p + w);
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
        if self.m != M || self.nx != NX || !all.iter().all(|s| s.sums_by_column()) {
            return None;
        }
        fn dense<const R: usize, const C: usize>(s: &Structured) -> [[f64; C]; R] {
            let mut out = [[0.0; C]; R];
            s.for_each(|i, j, v| out[i][j] = v);
            out
        }
        let mut neg_LB_diag = [0.0; M];
        neg_LB_diag.copy_from_slice(&self.neg_LB_diag);
        Some(FixedObserver {
            strategy: self.strategy,
            c: self.c,
            inv_delta: self.inv_delta,
            ell: self.ell,
            ell_inv_delta: self.ell_inv_delta,
            L: FixedRows::new(dense(&self.L)),
            neg_LB_diag,
            neg_LB_off: (self.neg_LB_off.stored() > 0).then(|| dense(&self.neg_LB_off)),
            neg_G: FixedRows::new(dense(&self.neg_G)),
            H: FixedRows::new(dense(&self.H)),
            Bplus: FixedRows::new(dense(&self.Bplus)),
        })
    }
}

/// An [`Observer`] with compile-time sizes (`M` channels, `NX` plant states) and dense rows,
/// from [`Observer::fixed`]. One method per strategy, so that a loop specialised on the
/// strategy carries no dispatch; each equals [`Observer::derivative`] for that strategy.
#[derive(Debug, Clone)]
pub struct FixedObserver<const M: usize, const NX: usize> {
    strategy: Strategy,
    c: f64,
    inv_delta: f64,
    ell: f64,
    ell_inv_delta: f64,
    L: FixedRows<M, NX>,
    neg_LB_diag: [f64; M],
    /// None when `L·B` is diagonal (the train): the loop is skipped, not run over zeros.
    neg_LB_off: Option<[[f64; M]; M]>,
    neg_G: FixedRows<M, NX>,
    H: FixedRows<M, NX>,
    Bplus: FixedRows<M, NX>,
}

/// One `M × NX` matrix of a [`FixedObserver`]. For chain plants (`NX = 2M`, X = [positions,
/// speeds], as the train) the observer's matrices are a tridiagonal position block beside a
/// diagonal speed block, or the speed diagonal alone; those are stored as such, so that the
/// product skips the zeros. Every form sums a row in increasing column order.
#[derive(Debug, Clone)]
enum FixedRows<const M: usize, const NX: usize> {
    Dense([[f64; NX]; M]),
    /// `[sub, diag, super]` of the position block per row, and the speed diagonal.
    Chain([[f64; 3]; M], [f64; M]),
    SpeedDiag([f64; M]),
}

impl<const M: usize, const NX: usize> FixedRows<M, NX> {
    fn new(a: [[f64; NX]; M]) -> Self {
        if NX != 2 * M {
            return Self::Dense(a);
        }
        let (mut band, mut diag, mut in_band, mut banded) = ([[0.0; 3]; M], [0.0; M], true, false);
        for (i, row) in a.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if j == M + i {
                    diag[i] = v;
                } else if j < M && j + 1 >= i && j <= i + 1 {
                    band[i][j + 1 - i] = v;
                    banded |= v != 0.0;
                } else if v != 0.0 {
                    in_band = false;
                }
            }
        }
        match (in_band, banded) {
            (false, _) => Self::Dense(a),
            (true, true) => Self::Chain(band, diag),
            (true, false) => Self::SpeedDiag(diag),
        }
    }

    /// `out[i] += Σ_j A[i][j]·x[j]`, j increasing (the order of the sparse kernels).
    #[inline(always)]
    fn add_mul(&self, out: &mut [f64; M], x: &[f64; NX]) {
        match self {
            Self::Dense(a) => add_rows(out, a, x),
            Self::Chain(band, diag) => {
                for i in 0..M {
                    let mut o = out[i];
                    if i > 0 {
                        o += band[i][0] * x[i - 1];
                    }
                    o += band[i][1] * x[i];
                    if i + 1 < M {
                        o += band[i][2] * x[i + 1];
                    }
                    out[i] = o + diag[i] * x[M + i];
                }
            }
            Self::SpeedDiag(diag) => {
                for i in 0..M {
                    out[i] += diag[i] * x[M + i];
                }
            }
        }
    }
}

/// `out[i] += Σ_j M[i][j]·x[j]`, j increasing (the order of the sparse kernels).
#[inline(always)]
fn add_rows<const R: usize, const C: usize>(out: &mut [f64; R], M: &[[f64; C]; R], x: &[f64; C]) {
    for i in 0..R {
        let mut o = out[i];
        for j in 0..C {
            o += M[i][j] * x[j];
        }
        out[i] = o;
    }
}

impl<const M: usize, const NX: usize> FixedObserver<M, NX> {
    /// The strategy of the observer it was made from.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// `d̂ = P + L X` ([`Observer::d_hat`]).
    #[inline(always)]
    pub fn d_hat(&self, P: &[f64; M], X: &[f64; NX]) -> [f64; M] {
        let mut d = *P;
        self.L.add_mul(&mut d, X);
        d
    }

    /// The part of `Ṗ` common to every strategy, after the diagonal term.
    #[inline(always)]
    fn linear_tail(&self, P: &[f64; M], X: &[f64; NX], w_m: &[f64; M], dP: &mut [f64; M]) {
        if let Some(off) = &self.neg_LB_off {
            let mut pw = [0.0; M];
            for i in 0..M {
                pw[i] = P[i] + w_m[i];
            }
            add_rows(dP, off, &pw);
        }
        self.neg_G.add_mul(dP, X);
    }

    /// `Ṗ` without the switching term (TDOBC, eq. 13 with `c = 0`).
    #[inline(always)]
    pub fn derivative_tdobc(&self, P: &[f64; M], X: &[f64; NX], w_m: &[f64; M], dP: &mut [f64; M]) {
        for i in 0..M {
            dP[i] = self.neg_LB_diag[i] * (P[i] + w_m[i]);
        }
        self.linear_tail(P, X, w_m, dP);
    }

    /// `Ṗ` of the oracle IDOBC, with `ê = e_true` from the truth.
    #[inline(always)]
    pub fn derivative_oracle(
        &self,
        P: &[f64; M],
        X: &[f64; NX],
        w_m: &[f64; M],
        e_true: &[f64; M],
        dP: &mut [f64; M],
    ) {
        if self.c == 0.0 {
            return self.derivative_tdobc(P, X, w_m, dP);
        }
        let (c, k) = (self.c, self.inv_delta);
        for i in 0..M {
            dP[i] = self.neg_LB_diag[i] * (P[i] + w_m[i]) - c * sat(e_true[i] * k);
        }
        self.linear_tail(P, X, w_m, dP);
    }

    /// `Ṗ` and `ζ̇` of the causal IDOBC (`z = [P, ζ]`).
    #[inline(always)]
    pub fn derivative_causal(
        &self,
        P: &[f64; M],
        zeta: &[f64; M],
        X: &[f64; NX],
        w_m: &[f64; M],
        dP: &mut [f64; M],
        dzeta: &mut [f64; M],
    ) {
        // dζ holds r = B⁺X − ζ first (ê = −ℓr), then becomes ζ̇.
        for i in 0..M {
            dzeta[i] = -zeta[i];
        }
        self.Bplus.add_mul(dzeta, X);
        let (c, k, ell) = (self.c, self.ell_inv_delta, self.ell);
        for i in 0..M {
            dP[i] = self.neg_LB_diag[i] * (P[i] + w_m[i]) - c * sat(-dzeta[i] * k);
        }
        for i in 0..M {
            dzeta[i] = ell * dzeta[i] + (P[i] + w_m[i]);
        }
        self.H.add_mul(dzeta, X);
        self.linear_tail(P, X, w_m, dP);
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
                        Strategy::IdobcCausal { .. } => {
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

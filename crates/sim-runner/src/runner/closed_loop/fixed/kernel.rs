//! The fixed-size kernel's data: the run's constants as arrays ([`Kernel`]), the per-time
//! inputs and the sample's signals, the strategy codes, and the products and truth that the
//! scalar and the AVX right-hand sides share.

use dobc::FixedObserver;
use train_model::Reference;
use train_model::model::FixedPlant;

use super::super::Loop;

/// Strategy codes for the `S` parameter.
pub(in crate::runner) const TDOBC: u8 = 0;
pub(in crate::runner) const ORACLE: u8 = 1;
pub(in crate::runner) const CAUSAL: u8 = 2;

/// Per-time inputs: reference, u_e, O.
#[derive(Clone, Copy)]
pub(super) struct AtTime<const N: usize> {
    pub(super) r: Reference,
    pub(super) u_e: [f64; N],
    pub(super) o: [f64; N],
}

/// Outputs of one evaluation that the sample needs.
#[derive(Clone, Copy)]
pub(super) struct Signals<const N: usize> {
    pub(super) d_hat: [f64; N],
    pub(super) u: [f64; N],
    pub(super) d: [f64; N],
    pub(super) e: [f64; N],
    pub(super) power: f64,
}

impl<const N: usize> Signals<N> {
    pub(super) const ZERO: Self = Self {
        d_hat: [0.0; N],
        u: [0.0; N],
        d: [0.0; N],
        e: [0.0; N],
        power: 0.0,
    };
}

/// The run's constants as arrays. `AVX`: built by [`rk4_avx`], after the CPU was checked.
pub(super) struct Kernel<'l, 'a, const N: usize, const NX: usize, const AVX: bool> {
    pub(super) lp: &'l Loop<'a>,
    pub(super) plant: FixedPlant<'l, N>,
    pub(super) obs: FixedObserver<N, NX>,
    pub(super) K: [[f64; NX]; N],
    pub(super) a_v: [[f64; NX]; N],
    /// K and the velocity rows of A column-major, for long trains (N >= [`COLUMNS_MIN_N`]).
    pub(super) KT: [[f64; N]; NX],
    pub(super) a_vT: [[f64; N]; NX],
    /// The velocity rows of A as a chain ([`VelocityChain`]), when they are one (the train's are).
    pub(super) a_v_chain: Option<VelocityChain<N>>,
    pub(super) inv_rho_hat: [f64; N],
    pub(super) rho_hat: [f64; N],
    pub(super) rho: [f64; N],
    pub(super) masses: [f64; N],
    pub(super) offset: [f64; N],
}

pub(super) fn arr<const N: usize>(v: &[f64]) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(&v[..N]);
    a
}

/// From this many units on, the dense products K X and [A X]_v go column by column: the inner
/// loop then runs over rows and vectorises, each row still summed over j in increasing order
/// from 0.0 (so the bits are those of the row-by-row sums).
pub(super) const COLUMNS_MIN_N: usize = 8;

/// `out[i] = Σ_j M[j][i]·x[j]` for a column-major M, each sum from 0.0 with j increasing.
///
/// Four columns per round: with one, LLVM keeps the column loop rolled, and its counter and
/// branch are a third of the product's instructions at n = 12.
#[inline(always)]
pub(super) fn mul_columns<const N: usize, const NX: usize>(
    M: &[[f64; N]; NX],
    x: &[f64; NX],
) -> [f64; N] {
    let mut out = [0.0; N];
    let mut j = 0;
    while j + 4 <= NX {
        for c in j..j + 4 {
            for i in 0..N {
                out[i] += M[c][i] * x[c];
            }
        }
        j += 4;
    }
    for c in j..NX {
        for i in 0..N {
            out[i] += M[c][i] * x[c];
        }
    }
    out
}

/// The velocity rows of A when their only non-zeros are a_{i,i−1}, a_ii, a_{i,i+1} (positions)
/// and a_{i,n+i} (speed), as they are for the train (couplers and Davis B term): [A X]_v then
/// costs four products per row instead of 2n.
///
/// The row sums start from 0.0 and take the four terms in increasing j, as the dense row sum
/// does, and they give its bits: the dense sum adds a term 0·X_j = ±0 for every other j, which
/// leaves its partial sum unchanged (a sum started from +0.0 is never −0.0 under rounding to
/// nearest, and x + (±0) = x for every other x) as long as X is finite. A non-finite X at a
/// stage makes that stage's Ẋ non-finite anyway (Ẋ reads every X_j), so the step ends with a
/// non-finite y and the divergence time is the same. The first row's x_{i−1} and the last
/// row's x_{i+1} terms do not exist: their coefficient is −0.0 on a +0.0, a −0.0 that leaves
/// every value as it is.
#[derive(Clone, Copy)]
pub(super) struct VelocityChain<const N: usize> {
    pub(super) sub: [f64; N],
    pub(super) diag: [f64; N],
    pub(super) sup: [f64; N],
    pub(super) speed: [f64; N],
}

impl<const N: usize> VelocityChain<N> {
    pub(super) fn new<const NX: usize>(a_v: &[[f64; NX]; N]) -> Option<Self> {
        let mut c = Self {
            sub: [0.0; N],
            diag: [0.0; N],
            sup: [0.0; N],
            speed: [0.0; N],
        };
        for (i, row) in a_v.iter().enumerate() {
            for (j, &a) in row.iter().enumerate() {
                match j {
                    _ if j + 1 == i => c.sub[i] = a,
                    _ if j == i => c.diag[i] = a,
                    _ if j == i + 1 && j < N => c.sup[i] = a,
                    _ if j == N + i => c.speed[i] = a,
                    _ if a != 0.0 => return None,
                    _ => {}
                }
            }
        }
        c.sub[0] = -0.0;
        c.sup[N - 1] = -0.0;
        Some(c)
    }

    /// `[A X]_v`, row i = ((((0.0 + sub·x_{i−1}) + diag·x_i) + sup·x_{i+1}) + speed·ṽ_i).
    #[inline(always)]
    pub(super) fn mul<const NX: usize>(&self, X: &[f64; NX]) -> [f64; N] {
        let mut prev = [0.0; N];
        prev[1..].copy_from_slice(&X[..N - 1]);
        let mut next = [0.0; N];
        next[..N - 1].copy_from_slice(&X[1..N]);
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = 0.0
                + self.sub[i] * prev[i]
                + self.diag[i] * X[i]
                + self.sup[i] * next[i]
                + self.speed[i] * X[N + i];
        }
        out
    }
}

pub(super) fn transpose<const N: usize, const NX: usize>(a: &[[f64; NX]; N]) -> [[f64; N]; NX] {
    let mut t = [[0.0; N]; NX];
    for i in 0..N {
        for j in 0..NX {
            t[j][i] = a[i][j];
        }
    }
    t
}

pub(super) fn rows<const N: usize, const NX: usize>(v: &[f64]) -> [[f64; NX]; N] {
    let mut a = [[0.0; NX]; N];
    for (i, r) in a.iter_mut().enumerate() {
        r.copy_from_slice(&v[i * NX..(i + 1) * NX]);
    }
    a
}

impl<'l, 'a, const N: usize, const NX: usize, const AVX: bool> Kernel<'l, 'a, N, NX, AVX> {
    #[inline(always)]
    pub(super) fn at(&self, t: f64) -> AtTime<N> {
        let lp = self.lp;
        let r = lp.profile.sample(t);
        let u_e = self.plant.feedforward(r.v, r.a, lp.accel);
        let mut o = [0.0; N];
        lp.dist.eval(t, &mut o);
        AtTime { r, u_e, o }
    }

    /// The true d, e = d̂ − d and the traction power, from X, its derivative and the signals
    /// of the evaluation.
    #[inline(always)]
    pub(super) fn truth(
        &self,
        X: &[f64; NX],
        dX: &[f64; NX],
        w_m: &[f64; N],
        d_hat: &[f64; N],
        u: &[f64; N],
        sv: &[f64; N],
    ) -> ([f64; N], [f64; N], f64) {
        let (mut d, mut e, mut power) = ([0.0; N], [0.0; N], 0.0);
        let ax_cols = match &self.a_v_chain {
            Some(c) => c.mul(X),
            None if N >= COLUMNS_MIN_N => mul_columns(&self.a_vT, X),
            None => [0.0; N],
        };
        for i in 0..N {
            let ax = if self.a_v_chain.is_some() || N >= COLUMNS_MIN_N {
                ax_cols[i]
            } else {
                let mut ax = 0.0;
                for j in 0..NX {
                    ax += self.a_v[i][j] * X[j];
                }
                ax
            };
            d[i] = self.masses[i] * (dX[N + i] - ax) - w_m[i];
            e[i] = d_hat[i] - d[i];
            power += self.rho[i] * u[i] * sv[i];
        }
        (d, e, power)
    }
}

//! The fixed-size observer: compile-time sizes, dense rows, no allocation and nothing beyond
//! arithmetic, so it is available without the `std` feature (`#![no_std]`, no allocator).
//!
//! It is built from precomputed matrices given as arrays ([`FixedMatrices`]), either exported
//! from a checked [`Observer`](crate::Observer) (`std`) or computed offline.
//!
//! It computes in `f64` (the default) or `f32` ([`Real`]): the `f32` observer is made from the
//! same `f64` matrices, each entry rounded once, and performs the same operations in the same
//! order in `f32` (`docs/embedding.md`, section "f32 or f64").

#[cfg(target_arch = "x86_64")]
mod avx;

use crate::strategy::Gains;
use crate::terms;
use crate::{Lane, ObserverError, Real, Strategy};

/// The matrices a [`FixedObserver`] is made of, for a plant `Ẋ = A X + B w + B d` with `M`
/// channels and `NX` states (paper eq. 13, `docs/observer.md`).
///
/// Rows are the outer index: `L[i][j]` is `L_ij`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedMatrices<const M: usize, const NX: usize> {
    /// The observer gain `L` (`M×NX`).
    pub L: [[f64; NX]; M],
    /// `L·B` (`M×M`); `−L·B` must be Hurwitz.
    pub LB: [[f64; M]; M],
    /// `G = LB·L + L·A` (`M×NX`): `Ṗ = −LB(P + w_m) − G X − c·sat(ê/δ)` is eq. 13 regrouped.
    pub G: [[f64; NX]; M],
    /// `H = B⁺A + L` (`M×NX`), used by the causal strategies' reduced predictor
    /// `ζ̇ = H X + (P + w_m) + ℓ(B⁺X − ζ)`; zeros for the others.
    pub H: [[f64; NX]; M],
    /// `B⁺ = (BᵀB)⁻¹Bᵀ` (`M×NX`), used by the causal strategies; zeros for the others.
    pub Bplus: [[f64; NX]; M],
}

impl<const M: usize, const NX: usize> FixedMatrices<M, NX> {
    /// Forms `L·B`, `G = LB·L + L·A` and `H = B⁺A + L` from the plant by plain row loops
    /// (sums in increasing index order). `B⁺` (any left inverse of `B` with `B⁺B = I`) is
    /// given by the caller: inverting `BᵀB` is left to the `std` construction or to an
    /// offline tool.
    ///
    /// The products may differ in the last bits from the ones a `std`
    /// [`Observer`](crate::Observer) forms with faer; use
    /// [`Observer::fixed_matrices`](crate::Observer::fixed_matrices) to get those exactly.
    ///
    /// A `const fn`: a firmware can form the matrices at compile time
    /// (`const MATS: FixedMatrices<1, 2> = FixedMatrices::from_plant(&A, &B, &L, &Bplus);`),
    /// with the same IEEE operations and so the same values, and carry no `f64` arithmetic for
    /// them (`docs/embedding.md`, section "Sizes, RAM and stack").
    pub const fn from_plant(
        A: &[[f64; NX]; NX],
        B: &[[f64; M]; NX],
        L: &[[f64; NX]; M],
        Bplus: &[[f64; NX]; M],
    ) -> Self {
        // `while` loops: `for` is not available in a `const fn`. The same sums, in the same
        // (increasing index) order.
        let mut LB = [[0.0; M]; M];
        let mut i = 0;
        while i < M {
            let mut j = 0;
            while j < M {
                let mut k = 0;
                while k < NX {
                    LB[i][j] += L[i][k] * B[k][j];
                    k += 1;
                }
                j += 1;
            }
            i += 1;
        }
        let (mut G, mut H) = ([[0.0; NX]; M], [[0.0; NX]; M]);
        let mut i = 0;
        while i < M {
            let mut j = 0;
            while j < NX {
                let mut g = 0.0;
                let mut k = 0;
                while k < M {
                    g += LB[i][k] * L[k][j];
                    k += 1;
                }
                let mut ba = 0.0;
                let mut k = 0;
                while k < NX {
                    g += L[i][k] * A[k][j];
                    ba += Bplus[i][k] * A[k][j];
                    k += 1;
                }
                G[i][j] = g;
                H[i][j] = ba + L[i][j];
                j += 1;
            }
            i += 1;
        }
        Self {
            L: *L,
            LB,
            G,
            H,
            Bplus: *Bplus,
        }
    }
}

/// An observer with compile-time sizes (`M` channels, `NX` plant states) and dense rows.
/// One method per strategy, so that a loop specialised on the strategy carries no dispatch;
/// each equals [`Observer::derivative`](crate::Observer::derivative) for that strategy bit for
/// bit when made by [`Observer::fixed`](crate::Observer::fixed).
///
/// Available without the `std` feature. For a sampled controller, wrap it in a
/// [`FixedDiscreteObserver`](crate::FixedDiscreteObserver).
///
/// `T` is the float type it computes in: `f64` (the default; [`new`](Self::new)) or `f32`
/// for a single-precision FPU ([`from_f64`](Self::from_f64)); see `docs/embedding.md`,
/// section "f32 or f64", for its error against `f64`. The AVX forms are `f64` only.
#[derive(Debug, Clone)]
pub struct FixedObserver<const M: usize, const NX: usize, T: Real = f64> {
    strategy: Strategy,
    pub(crate) g: Gains<T>,
    L: FixedRows<M, NX, T>,
    neg_LB_diag: [T; M],
    /// None when `L·B` is diagonal (the train): the loop is skipped, not run over zeros.
    neg_LB_off: Option<[[T; M]; M]>,
    neg_G: FixedRows<M, NX, T>,
    H: FixedRows<M, NX, T>,
    Bplus: FixedRows<M, NX, T>,
    /// The AVX methods apply (`avx::blockable`).
    #[cfg(target_arch = "x86_64")]
    blocked: bool,
}

impl<const M: usize, const NX: usize> FixedObserver<M, NX, f64> {
    /// Builds the observer from precomputed matrices, with the checks that need nothing but
    /// arithmetic: the strategy's parameters (as [`Observer::new`](crate::Observer::new)),
    /// finite entries, and `−L·B` Hurwitz when `L·B` is triangular (its eigenvalues are then
    /// its diagonal; the train's `L·B` is diagonal). For a general `L·B` the Hurwitz and rank
    /// checks need the `std` construction: build the matrices there
    /// ([`Observer::fixed_matrices`](crate::Observer::fixed_matrices)) and store them.
    ///
    /// ```
    /// use dobc::{FixedMatrices, FixedObserver, Strategy};
    /// // ẋ = v, v̇ = −2x − 0.5v + w + d;  L = [0, 30] so L·B = 30.
    /// let A = [[0.0, 1.0], [-2.0, -0.5]];
    /// let B = [[0.0], [1.0]];
    /// let L = [[0.0, 30.0]];
    /// let Bplus = [[0.0, 1.0]];
    /// let mats = FixedMatrices::from_plant(&A, &B, &L, &Bplus);
    /// let obs = FixedObserver::new(Strategy::Tdobc, &mats).unwrap();
    /// assert_eq!(obs.d_hat(&[0.5], &[0.0, 0.1]), [0.5 + 30.0 * 0.1]);
    /// // Parameters are checked as for the std construction.
    /// let bad = Strategy::IdobcCausal { c: 1.0, delta: 0.0, ell: 20.0 };
    /// assert!(FixedObserver::new(bad, &mats).is_err());
    /// ```
    pub fn new(strategy: Strategy, mats: &FixedMatrices<M, NX>) -> Result<Self, ObserverError> {
        Self::from_f64(strategy, mats)
    }

    /// Whether the `*_avx` methods (x86-64) run in AVX registers rather than call the
    /// portable methods: for a chain plant (`NX = 2M`, positions then speeds) with `M` a
    /// multiple of 4 up to 48, a diagonal `L·B`, and every matrix banded as the train's.
    /// Always false on other architectures.
    pub fn avx_applies(&self) -> bool {
        #[cfg(target_arch = "x86_64")]
        return self.blocked;
        #[cfg(not(target_arch = "x86_64"))]
        return false;
    }
}

impl<const M: usize, const NX: usize, T: Real> FixedObserver<M, NX, T> {
    /// The observer in the float type `T` from the `f64` matrices: each entry and each of
    /// the strategy's gains (`c`, `1/δ`, `ℓ`, `ℓ/δ`, …, formed in `f64` as by
    /// [`new`](FixedObserver::new)) is rounded once to `T`; the checks of `new` run on the
    /// `f64` matrices, then on the rounded ones (an entry or gain that overflows `T`, or a
    /// nonzero gain that rounds to zero, is refused). For `T = f64` this is `new`.
    ///
    /// ```
    /// use dobc::{FixedDiscreteObserver, FixedMatrices, FixedObserver, Strategy};
    /// let A = [[0.0, 1.0], [-2.0, -0.5]];
    /// let B = [[0.0], [1.0]];
    /// let L = [[0.0, 30.0]];
    /// let mats = FixedMatrices::from_plant(&A, &B, &L, &[[0.0, 1.0]]);
    /// let s = Strategy::IdobcCausal { c: 0.2, delta: 0.05, ell: 20.0 };
    /// let obs = FixedObserver::<1, 2, f32>::from_f64(s, &mats).unwrap();
    /// let mut ob = FixedDiscreteObserver::new(obs, &[0.0f32, 0.0]);
    /// let d_hat: [f32; 1] = ob.step(1e-3, &[0.0, 0.01], &[0.0], None);
    /// assert!(d_hat[0] > 0.0);
    /// // f32 cannot hold 1/δ here.
    /// let tiny = Strategy::IdobcCausal { c: 0.2, delta: 1e-50, ell: 20.0 };
    /// assert!(FixedObserver::<1, 2, f32>::from_f64(tiny, &mats).is_err());
    /// ```
    pub fn from_f64(
        strategy: Strategy,
        mats: &FixedMatrices<M, NX>,
    ) -> Result<Self, ObserverError> {
        let g = Gains::new(strategy)?;
        finite("L", &mats.L)?;
        finite("LB", &mats.LB)?;
        finite("G", &mats.G)?;
        finite("H", &mats.H)?;
        finite("Bplus", &mats.Bplus)?;
        let g = g.to::<T>(strategy)?;
        let L = rounded::<T, M, NX>("L", &mats.L)?;
        let LB = rounded::<T, M, M>("LB", &mats.LB)?;
        let G = rounded::<T, M, NX>("G", &mats.G)?;
        let H = rounded::<T, M, NX>("H", &mats.H)?;
        let Bplus = rounded::<T, M, NX>("Bplus", &mats.Bplus)?;
        hurwitz_if_triangular(&LB)?;
        let mut neg_LB_diag = [T::ZERO; M];
        let mut off = [[T::ZERO; M]; M];
        let mut has_off = false;
        for i in 0..M {
            for j in 0..M {
                if i == j {
                    neg_LB_diag[i] = -LB[i][i];
                } else if LB[i][j] != T::ZERO {
                    off[i][j] = -LB[i][j];
                    has_off = true;
                }
            }
        }
        let mut neg_G = G;
        for row in neg_G.iter_mut() {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
        #[allow(unused_mut)]
        let mut obs = Self {
            strategy,
            g,
            L: FixedRows::new(L),
            neg_LB_diag,
            neg_LB_off: has_off.then_some(off),
            neg_G: FixedRows::new(neg_G),
            H: FixedRows::new(H),
            Bplus: FixedRows::new(Bplus),
            #[cfg(target_arch = "x86_64")]
            blocked: false,
        };
        #[cfg(target_arch = "x86_64")]
        {
            obs.blocked = obs.blockable();
        }
        Ok(obs)
    }

    /// The strategy of the observer.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// `P(0) = −L X(0)` (so `d̂(0) = 0`) and `ζ(0) = B⁺X(0)` (`X̂(0) = X(0)`), as
    /// [`Observer::init`](crate::Observer::init).
    pub fn init(&self, X0: &[T; NX]) -> ([T; M], [T; M]) {
        let mut P = [T::ZERO; M];
        self.L.add_mul(&mut P, X0);
        for p in P.iter_mut() {
            *p = -*p;
        }
        let mut zeta = [T::ZERO; M];
        self.Bplus.add_mul(&mut zeta, X0);
        (P, zeta)
    }

    /// `d̂ = P + L X` ([`Observer::d_hat`](crate::Observer::d_hat)), for one run (`V = T`) or
    /// W runs side by side (any [`Lane`] of `T`, lane by lane the bits of one run).
    #[inline(always)]
    pub fn d_hat<V: Lane<Scalar = T>>(&self, P: &[V; M], X: &[V; NX]) -> [V; M] {
        let mut d = *P;
        self.L.add_mul(&mut d, X);
        d
    }

    /// The part of `Ṗ` common to every strategy, after the diagonal term.
    #[inline(always)]
    fn linear_tail<V: Lane<Scalar = T>>(
        &self,
        P: &[V; M],
        X: &[V; NX],
        w_m: &[V; M],
        dP: &mut [V; M],
    ) {
        self.off_diagonal(P, w_m, dP);
        self.neg_G.add_mul(dP, X);
    }

    /// The off-diagonal part of `−L·B (P + w_m)`, if any.
    #[inline(always)]
    fn off_diagonal<V: Lane<Scalar = T>>(&self, P: &[V; M], w_m: &[V; M], dP: &mut [V; M]) {
        if let Some(off) = &self.neg_LB_off {
            let mut pw = *P;
            for i in 0..M {
                pw[i] = P[i].add(w_m[i]);
            }
            add_rows(dP, off, &pw);
        }
    }

    /// `Ṗ` without the switching term (TDOBC, eq. 13 with `c = 0`); lanes as [`d_hat`](Self::d_hat).
    #[inline(always)]
    pub fn derivative_tdobc<V: Lane<Scalar = T>>(
        &self,
        P: &[V; M],
        X: &[V; NX],
        w_m: &[V; M],
        dP: &mut [V; M],
    ) {
        for i in 0..M {
            dP[i] = terms::tdobc(P[i].splat(self.neg_LB_diag[i]), P[i].add(w_m[i]));
        }
        self.linear_tail(P, X, w_m, dP);
    }

    /// `Ṗ` of the oracle IDOBC, with `ê = e_true` from the truth; lanes as
    /// [`d_hat`](Self::d_hat).
    #[inline(always)]
    pub fn derivative_oracle<V: Lane<Scalar = T>>(
        &self,
        P: &[V; M],
        X: &[V; NX],
        w_m: &[V; M],
        e_true: &[V; M],
        dP: &mut [V; M],
    ) {
        if self.g.c == T::ZERO {
            return self.derivative_tdobc(P, X, w_m, dP);
        }
        let (c, k) = (self.g.c, self.g.inv_delta);
        for i in 0..M {
            let s = |k| P[i].splat(k);
            dP[i] = terms::oracle(s(self.neg_LB_diag[i]), P[i], w_m[i], e_true[i], s(c), s(k));
        }
        self.linear_tail(P, X, w_m, dP);
    }

    /// `Ṗ` and `ζ̇` of the causal IDOBC (`z = [P, ζ]`); lanes as [`d_hat`](Self::d_hat).
    #[inline(always)]
    pub fn derivative_causal<V: Lane<Scalar = T>>(
        &self,
        P: &[V; M],
        zeta: &[V; M],
        X: &[V; NX],
        w_m: &[V; M],
        dP: &mut [V; M],
        dzeta: &mut [V; M],
    ) {
        let k = [self.g.ell_inv_delta; M];
        self.derivative_robust(P, zeta, X, w_m, &k, dP, dzeta);
    }

    /// `Ṗ` and `ζ̇` of the causal IDOBC with a boundary layer per channel: `ell_inv_delta[i]`
    /// is `ℓ/δ_i` (the robust strategy's, from its noise measurement; see
    /// [`FixedDiscreteObserver`](crate::FixedDiscreteObserver)). With every `δ_i = δ` this is
    /// [`derivative_causal`](Self::derivative_causal). Lanes as [`d_hat`](Self::d_hat).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn derivative_robust<V: Lane<Scalar = T>>(
        &self,
        P: &[V; M],
        zeta: &[V; M],
        X: &[V; NX],
        w_m: &[V; M],
        ell_inv_delta: &[T; M],
        dP: &mut [V; M],
        dzeta: &mut [V; M],
    ) {
        // r = B⁺X − ζ (ê = −ℓr). Ṗ and ζ̇ are formed in local arrays and stored once.
        let r = self.residual(zeta, X);
        let (c, ell) = (self.g.c, self.g.ell);
        // Loops rather than `core::array::from_fn`: its closures are not always inlined, and
        // out of line they lose a caller's target features (AVX intrinsics become calls).
        let mut pw = *P;
        for i in 0..M {
            pw[i] = P[i].add(w_m[i]);
        }
        let (mut p, mut z) = (pw, pw);
        for i in 0..M {
            let s = |k| r[i].splat(k);
            let (g, k) = (s(self.neg_LB_diag[i]), s(ell_inv_delta[i]));
            (p[i], z[i]) = terms::causal(g, pw[i], r[i], s(c), s(ell), k);
        }
        // linear_tail, with the product H X (into ζ̇, which linear_tail does not touch) taken
        // together with −G X: both read the same X.
        self.off_diagonal(P, w_m, &mut p);
        self.H.add_mul_pair(&mut z, &self.neg_G, &mut p, X);
        *dP = p;
        *dzeta = z;
    }

    /// The predictor residual `r = B⁺X − ζ` (`ê = −ℓr`); lanes as [`d_hat`](Self::d_hat).
    #[inline(always)]
    pub fn residual<V: Lane<Scalar = T>>(&self, zeta: &[V; M], X: &[V; NX]) -> [V; M] {
        let mut r: [V; M] = core::array::from_fn(|i| zeta[i].neg());
        self.Bplus.add_mul(&mut r, X);
        r
    }
}

fn finite<const R: usize, const C: usize>(
    name: &'static str,
    a: &[[f64; C]; R],
) -> Result<(), ObserverError> {
    for (row, r) in a.iter().enumerate() {
        for (col, &value) in r.iter().enumerate() {
            if !value.is_finite() {
                return Err(ObserverError::NonFiniteEntry {
                    name,
                    row,
                    col,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// `a` (finite) with each entry rounded to `T`; refused if one overflows.
fn rounded<T: Real, const R: usize, const C: usize>(
    name: &'static str,
    a: &[[f64; C]; R],
) -> Result<[[T; C]; R], ObserverError> {
    let mut out = [[T::ZERO; C]; R];
    for (row, (o, r)) in out.iter_mut().zip(a).enumerate() {
        for (col, (o, &value)) in o.iter_mut().zip(r).enumerate() {
            *o = T::from_f64(value);
            if !o.is_finite() {
                return Err(ObserverError::EntryNotRepresentable {
                    name,
                    row,
                    col,
                    value,
                    float: T::NAME,
                });
            }
        }
    }
    Ok(out)
}

/// A triangular `L·B` has its diagonal as eigenvalues: each must be `> 0`.
fn hurwitz_if_triangular<T: Real, const M: usize>(LB: &[[T; M]; M]) -> Result<(), ObserverError> {
    let lower = (0..M).all(|i| (i + 1..M).all(|j| LB[i][j] == T::ZERO));
    let upper = (0..M).all(|i| (0..i).all(|j| LB[i][j] == T::ZERO));
    if !(lower || upper) {
        return Ok(());
    }
    match (0..M)
        .map(|i| LB[i][i].to_f64())
        .find(|&d| d.is_nan() || d <= 0.0)
    {
        Some(re) => Err(ObserverError::NotHurwitz { re, im: 0.0 }),
        None => Ok(()),
    }
}

/// One `M × NX` matrix of a [`FixedObserver`]. For chain plants (`NX = 2M`, X = [positions,
/// speeds], as the train) the observer's matrices are a tridiagonal position block beside a
/// diagonal speed block, or the speed diagonal alone; those are stored as such, so that the
/// product skips the zeros. Every form sums a row in increasing column order.
#[derive(Debug, Clone)]
enum FixedRows<const M: usize, const NX: usize, T: Real = f64> {
    Dense([[T; NX]; M]),
    /// `[sub, diag, super]` of the position block per row, the speed diagonal, and the three
    /// bands as columns ([`ChainColumns`]).
    Chain([[T; 3]; M], [T; M], ChainColumns<M, T>),
    SpeedDiag([T; M]),
}

/// The bands of a [`FixedRows::Chain`] as three columns (`sub[i]` multiplies `x[i − 1]`,
/// `sup[i]` multiplies `x[i + 1]`), so that a product runs across rows in vector registers.
///
/// The first row has no `x[i − 1]` term and the last no `x[i + 1]` term: there the column
/// holds `−0.0` and multiplies `+0.0`, and adding that `−0.0` leaves every value as it is
/// (also `−0.0`, ±∞ and NaN), so each row sees exactly the operations of the row form.
#[derive(Debug, Clone)]
struct ChainColumns<const M: usize, T: Real = f64> {
    sub: [T; M],
    diag: [T; M],
    sup: [T; M],
}

impl<const M: usize, T: Real> ChainColumns<M, T> {
    fn new(band: &[[T; 3]; M]) -> Self {
        let mut c = Self {
            sub: core::array::from_fn(|i| band[i][0]),
            diag: core::array::from_fn(|i| band[i][1]),
            sup: core::array::from_fn(|i| band[i][2]),
        };
        c.sub[0] = -T::ZERO;
        c.sup[M - 1] = -T::ZERO;
        c
    }

    /// `out[i] += sub[i]·x[i − 1] + diag[i]·x[i] + sup[i]·x[i + 1] + speed[i]·x[M + i]`, left
    /// to right.
    #[inline(always)]
    fn add_mul<V: Lane<Scalar = T>, const NX: usize>(
        &self,
        speed: &[T; M],
        out: &mut [V; M],
        x: &[V; NX],
    ) {
        let (prev, next) = Self::shifted(x);
        self.add_mul_shifted(speed, out, x, &prev, &next);
    }

    /// `(x[i − 1], x[i + 1])` for each row, `+0.0` where the row has none.
    #[inline(always)]
    fn shifted<V: Lane<Scalar = T>, const NX: usize>(x: &[V; NX]) -> ([V; M], [V; M]) {
        let zero = x[0].splat(T::ZERO);
        let mut prev = [zero; M];
        prev[1..].copy_from_slice(&x[..M - 1]);
        let mut next = [zero; M];
        next[..M - 1].copy_from_slice(&x[1..M]);
        (prev, next)
    }

    /// [`add_mul`](Self::add_mul) given [`shifted`](Self::shifted)`(x)`.
    #[inline(always)]
    fn add_mul_shifted<V: Lane<Scalar = T>, const NX: usize>(
        &self,
        speed: &[T; M],
        out: &mut [V; M],
        x: &[V; NX],
        prev: &[V; M],
        next: &[V; M],
    ) {
        for i in 0..M {
            out[i] = out[i]
                .add(prev[i].scaled(self.sub[i]))
                .add(x[i].scaled(self.diag[i]))
                .add(next[i].scaled(self.sup[i]))
                .add(x[M + i].scaled(speed[i]));
        }
    }
}

impl<const M: usize, const NX: usize, T: Real> FixedRows<M, NX, T> {
    /// `out += self·x` and `out2 += other·x`, each as [`add_mul`](Self::add_mul); two chains
    /// share the shifted copies of x.
    #[inline(always)]
    fn add_mul_pair<V: Lane<Scalar = T>>(
        &self,
        out: &mut [V; M],
        other: &Self,
        out2: &mut [V; M],
        x: &[V; NX],
    ) {
        match (self, other) {
            (Self::Chain(_, d1, c1), Self::Chain(_, d2, c2)) if V::LANES == 1 => {
                let (prev, next) = ChainColumns::<M, T>::shifted(x);
                c1.add_mul_shifted(d1, out, x, &prev, &next);
                c2.add_mul_shifted(d2, out2, x, &prev, &next);
            }
            _ => {
                self.add_mul(out, x);
                other.add_mul(out2, x);
            }
        }
    }

    fn new(a: [[T; NX]; M]) -> Self {
        if NX != 2 * M {
            return Self::Dense(a);
        }
        let (mut band, mut diag, mut in_band, mut banded) =
            ([[T::ZERO; 3]; M], [T::ZERO; M], true, false);
        for (i, row) in a.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if j == M + i {
                    diag[i] = v;
                } else if j < M && j + 1 >= i && j <= i + 1 {
                    band[i][j + 1 - i] = v;
                    banded |= v != T::ZERO;
                } else if v != T::ZERO {
                    in_band = false;
                }
            }
        }
        match (in_band, banded) {
            (false, _) => Self::Dense(a),
            (true, true) => Self::Chain(band, diag, ChainColumns::new(&band)),
            (true, false) => Self::SpeedDiag(diag),
        }
    }

    /// `out[i] += Σ_j A[i][j]·x[j]`, j increasing (the order of the sparse kernels).
    #[inline(always)]
    fn add_mul<V: Lane<Scalar = T>>(&self, out: &mut [V; M], x: &[V; NX]) {
        match self {
            Self::Dense(a) => add_rows(out, a, x),
            Self::Chain(_, diag, cols) if V::LANES == 1 => cols.add_mul(diag, out, x),
            Self::Chain(band, diag, _) => add_band(band, diag, out, x),
            Self::SpeedDiag(diag) => {
                for i in 0..M {
                    out[i] = out[i].add(x[M + i].scaled(diag[i]));
                }
            }
        }
    }
}

/// A chain product row by row, each row with only its own terms (the bits of
/// [`ChainColumns::add_mul`]). For several lanes per value: a row then fills a vector by
/// itself, and the boundary rows' `−0.0` terms of the column form would be work.
#[inline(always)]
fn add_band<T: Real, V: Lane<Scalar = T>, const M: usize, const NX: usize>(
    band: &[[T; 3]; M],
    speed: &[T; M],
    out: &mut [V; M],
    x: &[V; NX],
) {
    for i in 0..M {
        let mut o = out[i];
        if i > 0 {
            o = o.add(x[i - 1].scaled(band[i][0]));
        }
        o = o.add(x[i].scaled(band[i][1]));
        if i + 1 < M {
            o = o.add(x[i + 1].scaled(band[i][2]));
        }
        out[i] = o.add(x[M + i].scaled(speed[i]));
    }
}

/// `out[i] += Σ_j M[i][j]·x[j]`, j increasing (the order of the sparse kernels).
#[inline(always)]
fn add_rows<T: Real, V: Lane<Scalar = T>, const R: usize, const C: usize>(
    out: &mut [V; R],
    M: &[[T; C]; R],
    x: &[V; C],
) {
    for i in 0..R {
        let mut o = out[i];
        for j in 0..C {
            o = o.add(x[j].scaled(M[i][j]));
        }
        out[i] = o;
    }
}

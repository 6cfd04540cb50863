//! The closed loop's building blocks written once for a compile-time unit count `N` and `W`
//! runs side by side (one per SIMD lane; W = 1 for a single run): the products K X and
//! [A X]_v, the control law (paper eq. 20), the observer's input w_m and the truth d, e.
//! The single run (W = 1) and the batched runs (W = 4) of `runner/batch/` are both instances,
//! and so are the sampled lanes loop's.
//!
//! Signals are component-major, `x[i][l]` = component `i` of lane `l`; [`as_lanes`] views one
//! run's `[f64; N]` as one lane and [`flat`] gives it back. Every lane performs the
//! operations of the scalar loops in their order: no fused multiply-add, no reassociation,
//! every sum from 0.0 over increasing index, within one lane (so the bits do not depend on W).

pub(crate) mod dim;
pub(crate) mod kx;
pub(crate) mod slice;

/// `f(l)` for each lane l in 0..W, in order: `for l in 0..W`, without a loop when W = 1. A
/// loop of one trip still went through LLVM's loop passes, in every single-run instance, before
/// they removed it: LLVM spent 22.0 CPU-s on the 24 portable single-run instances with the
/// loops, 19.8 s with this (`docs/performance.md#build-time-units`).
#[inline(always)]
pub(crate) fn each_lane<const W: usize>(mut f: impl FnMut(usize)) {
    if const { W == 1 } {
        f(0);
    } else {
        for l in 0..W {
            f(l);
        }
    }
}

/// The single lane of `x` as a run's `N` values (the inverse of [`as_lanes`]).
///
/// # Panics
/// If `W != 1` (a constant check).
#[inline(always)]
pub(crate) fn flat<const N: usize, const W: usize>(x: &[[f64; W]; N]) -> &[f64; N] {
    assert!(W == 1);
    // SAFETY: [f64; 1] has the size and alignment of f64, so with W = 1, [[f64; W]; N] is
    // laid out as [f64; N]; the lifetime and mutability are those of `x`.
    unsafe { &*(x as *const [[f64; W]; N]).cast::<[f64; N]>() }
}

/// A run's `N` values as the single lane of `[[f64; W]; N]` (for code generic over W).
///
/// # Panics
/// If `W != 1`.
#[inline(always)]
pub(crate) fn as_lanes<const N: usize, const W: usize>(x: &[f64; N]) -> &[[f64; W]; N] {
    assert!(W == 1);
    // SAFETY: as in flat.
    unsafe { &*(x as *const [f64; N]).cast::<[[f64; W]; N]>() }
}

/// [`flat`] for a mutable array.
///
/// # Panics
/// If `W != 1`.
#[inline(always)]
pub(crate) fn flat_mut<const N: usize, const W: usize>(x: &mut [[f64; W]; N]) -> &mut [f64; N] {
    assert!(W == 1);
    // SAFETY: as in flat; the borrow is x's.
    unsafe { &mut *(x as *mut [[f64; W]; N]).cast::<[f64; N]>() }
}

/// [`flat`] for a slice of rows.
///
/// # Panics
/// If `W != 1`.
#[inline(always)]
pub(crate) fn flat_rows<const W: usize>(x: &[[f64; W]]) -> &[f64] {
    assert!(W == 1);
    // SAFETY: as in flat, for x.len() elements.
    unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<f64>(), x.len()) }
}

/// [`flat_rows`] for a mutable slice.
///
/// # Panics
/// If `W != 1`.
#[inline(always)]
pub(crate) fn flat_rows_mut<const W: usize>(x: &mut [[f64; W]]) -> &mut [f64] {
    assert!(W == 1);
    // SAFETY: as in flat_rows; the borrow is x's.
    unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast::<f64>(), x.len()) }
}

/// From this many units on, the scalar loop's dense products K X and [A X]_v go column by
/// column ([`mul_columns`]): the inner loop then runs over rows and vectorises.
pub(crate) const COLUMNS_MIN_N: usize = 8;

/// `out[i] = Σ_j M[i][j]·x[j]` for a row-major M, each sum from 0.0 with j increasing.
#[inline(always)]
pub(crate) fn mul_rows<const N: usize, const NX: usize, const W: usize>(
    M: &[[f64; NX]; N],
    x: &[[f64; W]; NX],
) -> [[f64; W]; N] {
    let mut out = [[0.0; W]; N];
    for i in 0..N {
        for j in 0..NX {
            each_lane::<W>(|l| {
                out[i][l] += M[i][j] * x[j][l];
            });
        }
    }
    out
}

/// `out[i] = Σ_j M[j][i]·x[j]` for a column-major M, each sum from 0.0 with j increasing
/// (the bits of [`mul_rows`]).
///
/// Four columns per round: with one, LLVM keeps the column loop rolled, and its counter and
/// branch are a third of the product's instructions at n = 12.
#[inline(always)]
pub(crate) fn mul_columns<const N: usize, const NX: usize, const W: usize>(
    M: &[[f64; N]; NX],
    x: &[[f64; W]; NX],
) -> [[f64; W]; N] {
    let mut out = [[0.0; W]; N];
    let mut j = 0;
    while j + 4 <= NX {
        for c in j..j + 4 {
            for i in 0..N {
                each_lane::<W>(|l| {
                    out[i][l] += M[c][i] * x[c][l];
                });
            }
        }
        j += 4;
    }
    for c in j..NX {
        for i in 0..N {
            each_lane::<W>(|l| {
                out[i][l] += M[c][i] * x[c][l];
            });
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
pub(crate) struct VelocityChain<const N: usize> {
    pub(crate) sub: [f64; N],
    pub(crate) diag: [f64; N],
    pub(crate) sup: [f64; N],
    pub(crate) speed: [f64; N],
}

impl<const N: usize> VelocityChain<N> {
    /// The chain of the velocity rows `a_v` (n × 2n), or None when they are not one.
    pub(crate) fn new<const NX: usize>(a_v: &[[f64; NX]; N]) -> Option<Self> {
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
    pub(crate) fn mul<const NX: usize, const W: usize>(&self, X: &[[f64; W]; NX]) -> [[f64; W]; N] {
        let mut prev = [[0.0; W]; N];
        prev[1..].copy_from_slice(&X[..N - 1]);
        let mut next = [[0.0; W]; N];
        next[..N - 1].copy_from_slice(&X[1..N]);
        let mut out = [[0.0; W]; N];
        for i in 0..N {
            each_lane::<W>(|l| {
                out[i][l] = 0.0
                    + self.sub[i] * prev[i][l]
                    + self.diag[i] * X[i][l]
                    + self.sup[i] * next[i][l]
                    + self.speed[i] * X[N + i][l];
            });
        }
        out
    }
}

/// The transpose of an N × NX matrix.
pub(crate) fn transpose<const N: usize, const NX: usize>(a: &[[f64; NX]; N]) -> [[f64; N]; NX] {
    let mut t = [[0.0; N]; NX];
    for i in 0..N {
        for j in 0..NX {
            t[j][i] = a[i][j];
        }
    }
    t
}

/// The first N values of `v` as an array.
#[inline(always)]
pub(crate) fn arr<const N: usize>(v: &[f64]) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(&v[..N]);
    a
}

/// The N × NX matrix stored row-major in `v`.
pub(crate) fn rows<const N: usize, const NX: usize>(v: &[f64]) -> [[f64; NX]; N] {
    let mut a = [[0.0; NX]; N];
    for (i, r) in a.iter_mut().enumerate() {
        r.copy_from_slice(&v[i * NX..(i + 1) * NX]);
    }
    a
}

/// The control law (paper eq. 20, docs/closed-loop.md#control-law):
/// u_i = (u_e,i − d̂_i)·(1/ρ̂_i) + [K X]_i.
#[inline(always)]
pub(crate) fn law<const N: usize, const W: usize>(
    u_e: &[f64; N],
    d_hat: &[[f64; W]; N],
    inv_rho_hat: &[f64; N],
    kx: &[[f64; W]; N],
) -> [[f64; W]; N] {
    let mut u = [[0.0; W]; N];
    for i in 0..N {
        each_lane::<W>(|l| {
            u[i][l] = (u_e[i] - d_hat[i][l]) * inv_rho_hat[i] + kx[i][l];
        });
    }
    u
}

/// The observer's input w_m = ρ̂·u − u_e (docs/observer.md#observer-equation).
#[inline(always)]
pub(crate) fn modelled_input<const N: usize, const W: usize>(
    rho_hat: &[f64; N],
    u: &[[f64; W]; N],
    u_e: &[f64; N],
) -> [[f64; W]; N] {
    let mut w_m = [[0.0; W]; N];
    for i in 0..N {
        each_lane::<W>(|l| {
            w_m[i][l] = rho_hat[i] * u[i][l] - u_e[i];
        });
    }
    w_m
}

/// The truth (docs/closed-loop.md#true-disturbance): d = M·(dṽ/dt − [A X]_v) − w_m and
/// e = d̂ − d per unit, and the traction power Σ_i ρ_i f_i v_i (from 0.0, i increasing), from
/// `ax` = [A X]_v, the speed errors' derivatives `dv_err` (N rows), the forces `f` and the
/// absolute speeds `v`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn truth<const N: usize, const W: usize>(
    ax: &[[f64; W]; N],
    dv_err: &[[f64; W]],
    masses: &[f64; N],
    w_m: &[[f64; W]; N],
    d_hat: &[[f64; W]; N],
    rho: &[f64; N],
    f: &[[f64; W]; N],
    v: &[[f64; W]; N],
) -> ([[f64; W]; N], [[f64; W]; N], [f64; W]) {
    let dv_err = &dv_err[..N];
    let (mut d, mut e, mut power) = ([[0.0; W]; N], [[0.0; W]; N], [0.0; W]);
    for i in 0..N {
        each_lane::<W>(|l| {
            d[i][l] = masses[i] * (dv_err[i][l] - ax[i][l]) - w_m[i][l];
            e[i][l] = d_hat[i][l] - d[i][l];
            power[l] += rho[i] * f[i][l] * v[i][l];
        });
    }
    (d, e, power)
}

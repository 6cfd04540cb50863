//! Stage 2 of [`Objective::TwoStage`](crate::Objective::TwoStage): the gain from a
//! fixed H1 in closed form (Finsler's lemma), robust over all vertices.
//!
//! With H1 fixed and H2 = λ·LB, the full Ω_α (docs/synthesis.md#theorem-2 with the decay term 2αH1) at vertex v
//! is affine in H3. Finsler's choice H3 = −(σ/2)·B̂ᵀ, B̂ the mean of the vertices' Bρ, adds
//! −(σ/2)·Sym(Bρ,v B̂ᵀ) to the (1,1) block. For the train every Bρ,v = B·diag(ρ̂_v) with
//! ρ̂_v > 0, so Sym(Bρ,v B̂ᵀ) = 2B·diag(ρ̂_v ∘ ρ̄)·Bᵀ ⪰ 0 and Ω_α is non-increasing in σ: the
//! admissible σ form a half-line [σ_min, ∞) and bisection finds σ_min. When the eliminated
//! LMI of stage 1 holds at a vertex with Bρ,v = B̂ (one vertex), σ_min is finite by the
//! elimination lemma. A σ is tested by a Cholesky factorisation of −(Ω_α + εI) in f64 at
//! every vertex (6n×6n, cheap next to the SDP).

use crate::theorem2::Theorem2Data;
use crate::verify::omega;
use faer::{Mat, Side};

/// σ = `FINSLER_SAFETY`·σ_min: the factor by which the returned σ exceeds the smallest
/// admissible one, so that the certificate keeps a margin beyond ε against rounding and
/// small plant errors (docs/synthesis.md, section 2.1, for the figures behind the choice).
pub const FINSLER_SAFETY: f64 = 1.1;

/// Doublings tried before giving up on an upper bracket (σ up to 2^±`MAX_DOUBLINGS`).
const MAX_DOUBLINGS: i32 = 200;

/// Relative width at which the bisection stops.
const REL_TOL: f64 = 1e-6;

/// H3 = −(σ/2)·B̂ᵀ.
fn h3_of(bhat_t: &Mat<f64>, sigma: f64) -> Mat<f64> {
    bhat_t * faer::Scale(-0.5 * sigma)
}

/// Whether Ω_α(H1, λ·LB, −(σ/2)B̂ᵀ) ⪯ −(margin)·I strictly (Cholesky succeeds) at every vertex.
fn admissible(
    data: &Theorem2Data,
    H1: &Mat<f64>,
    H2: &Mat<f64>,
    bhat_t: &Mat<f64>,
    sigma: f64,
    margin: f64,
) -> bool {
    let H3 = h3_of(bhat_t, sigma);
    let nx = H1.nrows();
    data.vertices.iter().all(|v| {
        let mut neg = -omega(data, v, H1, H2, &H3);
        for i in 0..nx {
            for j in 0..nx {
                neg[(i, j)] -= 2.0 * data.decay_rate * H1[(i, j)];
            }
        }
        for i in 0..neg.nrows() {
            neg[(i, i)] -= margin;
        }
        neg.llt(Side::Lower).is_ok()
    })
}

/// The Finsler gain for a fixed H1: returns (σ, H3) with σ = [`FINSLER_SAFETY`]·σ_min, or
/// `None` when no σ ≤ 2^`MAX_DOUBLINGS` makes Ω_α ⪯ −εI at every vertex.
pub(crate) fn finsler_H3(
    data: &Theorem2Data,
    H1: &Mat<f64>,
    margin: f64,
) -> Option<(f64, Mat<f64>)> {
    let n = data.n();
    let nv = data.vertices.len() as f64;
    let mut bhat = Mat::<f64>::zeros(data.B.nrows(), n);
    for v in &data.vertices {
        bhat += &v.B_rho * faer::Scale(1.0 / nv);
    }
    let bhat_t = bhat.transpose().to_owned();
    let H2 = &data.LB * faer::Scale(data.lambda);
    let ok = |s: f64| admissible(data, H1, &H2, &bhat_t, s, margin);
    if ok(0.0) {
        // The open loop already meets Ω_α ≺ 0: the smallest gain is none.
        return Some((0.0, h3_of(&bhat_t, 0.0)));
    }
    // Bracket σ_min in (lo, hi] by powers of two from 1 (the scaled problem is O(1)).
    let (mut lo, mut hi);
    if ok(1.0) {
        hi = 1.0;
        let mut k = 0;
        loop {
            let s = hi * 0.5;
            if !ok(s) {
                lo = s;
                break;
            }
            hi = s;
            k += 1;
            if k > MAX_DOUBLINGS {
                lo = 0.0;
                break;
            }
        }
    } else {
        lo = 1.0;
        let mut k = 0;
        loop {
            let s = lo * 2.0;
            if ok(s) {
                hi = s;
                break;
            }
            lo = s;
            k += 1;
            if k > MAX_DOUBLINGS {
                return None;
            }
        }
    }
    while hi - lo > REL_TOL * hi {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // hi is admissible; the safety factor keeps it so when Ω_α is non-increasing in σ, and
    // the caller's verification re-checks the result anyway.
    let sigma = if ok(FINSLER_SAFETY * hi) {
        FINSLER_SAFETY * hi
    } else {
        // Only when Sym(Bρ,v B̂ᵀ) is indefinite at some vertex (not the train's case).
        hi
    };
    Some((sigma, h3_of(&bhat_t, sigma)))
}

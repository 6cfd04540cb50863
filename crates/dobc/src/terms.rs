//! Each strategy's terms of `Ṗ` and `ζ̇` for one channel (eq. 13 and the causal surrogate,
//! `docs/observer.md`, sections 1–3), written once for every form of the observer: the
//! slice [`Observer`](crate::Observer) (`f64`), the [`FixedObserver`](crate::FixedObserver)
//! (any [`Lane`]: one run in `f64` or `f32`, or runs side by side) and its blocked AVX form
//! (four channels of one run in an [`F64x4`](crate::F64x4)). A new per-channel term of a
//! strategy is one edit here.
//!
//! What the forms add around these terms is the products with the observer's matrices
//! (`−L·B` off its diagonal, `G`, `H`, `B⁺`), each in its own storage (sparse, fixed rows,
//! registers of channels), with the same operations in the same order.
//!
//! The coefficients are lanes like the values: the fixed-size forms splat a scalar
//! (`Lane::splat`), the blocked form loads four channels' coefficients. Every product has the
//! coefficient on the left and every form performs the same operations on the same operands,
//! so the forms agree bit for bit.

use crate::Lane;

/// TDOBC: the diagonal part of `−L·B (P + w_m)` in channel i, `g·(p + w)` with `g = (−L·B)_ii`
/// and `pw = p + w`.
#[inline(always)]
pub(crate) fn tdobc<V: Lane>(g: V, pw: V) -> V {
    g.mul(pw)
}

/// The oracle IDOBC: [`tdobc`] of `p + w` less the switching term `c·sat(e/δ)`, with
/// `e = d̂ − d` from the truth and `k = 1/δ`.
#[inline(always)]
pub(crate) fn oracle<V: Lane>(g: V, p: V, w: V, e: V, c: V, k: V) -> V {
    let switching = c.mul(e.mul(k).sat());
    tdobc(g, p.add(w)).sub(switching)
}

/// The causal IDOBC (and the robust one, whose `δ` is per channel), from the predictor's
/// residual `r = B⁺X − ζ` (`ê = −ℓr`) and `k = ℓ/δ`: `Ṗ`'s term [`tdobc`] `− c·sat(−r·k)` and
/// `ζ̇`'s term `ℓ·r + (p + w)`, before the products (`−L·B` off its diagonal and `−G X` into
/// `Ṗ`, `H X` into `ζ̇`).
#[inline(always)]
pub(crate) fn causal<V: Lane>(g: V, pw: V, r: V, c: V, ell: V, k: V) -> (V, V) {
    (
        tdobc(g, pw).sub(c.mul(r.neg().mul(k).sat())),
        ell.mul(r).add(pw),
    )
}

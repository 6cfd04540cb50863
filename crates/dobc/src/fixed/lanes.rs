//! W observers with the same matrices, evaluated together: one run per SIMD lane.
//!
//! Signals are component-major, `[[f64; W]; M]`: `P[i][l]` is channel `i` of lane `l`. Every
//! method performs, lane by lane, the operations of its scalar twin in the same order (no
//! fused multiply-add, no reassociation), so lane `l` of the result equals the scalar method
//! applied to lane `l` of the inputs bit for bit. The inner loops run over lanes, which the
//! compiler turns into vector instructions of width W.

use super::{FixedObserver, FixedRows, sat};

/// `f64` only.
impl<const M: usize, const NX: usize> FixedObserver<M, NX, f64> {
    /// [`d_hat`](Self::d_hat) of W lanes: `d̂ = P + L X`.
    #[inline(always)]
    pub fn d_hat_lanes<const W: usize>(
        &self,
        P: &[[f64; W]; M],
        X: &[[f64; W]; NX],
    ) -> [[f64; W]; M] {
        let mut d = *P;
        self.L.add_mul_lanes(&mut d, X);
        d
    }

    #[inline(always)]
    fn linear_tail_lanes<const W: usize>(
        &self,
        P: &[[f64; W]; M],
        X: &[[f64; W]; NX],
        w_m: &[[f64; W]; M],
        dP: &mut [[f64; W]; M],
    ) {
        if let Some(off) = &self.neg_LB_off {
            let mut pw = [[0.0; W]; M];
            for i in 0..M {
                for l in 0..W {
                    pw[i][l] = P[i][l] + w_m[i][l];
                }
            }
            add_rows_lanes(dP, off, &pw);
        }
        self.neg_G.add_mul_lanes(dP, X);
    }

    /// [`derivative_tdobc`](Self::derivative_tdobc) of W lanes.
    #[inline(always)]
    pub fn derivative_tdobc_lanes<const W: usize>(
        &self,
        P: &[[f64; W]; M],
        X: &[[f64; W]; NX],
        w_m: &[[f64; W]; M],
        dP: &mut [[f64; W]; M],
    ) {
        for i in 0..M {
            for l in 0..W {
                dP[i][l] = self.neg_LB_diag[i] * (P[i][l] + w_m[i][l]);
            }
        }
        self.linear_tail_lanes(P, X, w_m, dP);
    }

    /// [`derivative_oracle`](Self::derivative_oracle) of W lanes.
    #[inline(always)]
    pub fn derivative_oracle_lanes<const W: usize>(
        &self,
        P: &[[f64; W]; M],
        X: &[[f64; W]; NX],
        w_m: &[[f64; W]; M],
        e_true: &[[f64; W]; M],
        dP: &mut [[f64; W]; M],
    ) {
        if self.g.c == 0.0 {
            return self.derivative_tdobc_lanes(P, X, w_m, dP);
        }
        let (c, k) = (self.g.c, self.g.inv_delta);
        for i in 0..M {
            for l in 0..W {
                dP[i][l] = self.neg_LB_diag[i] * (P[i][l] + w_m[i][l]) - c * sat(e_true[i][l] * k);
            }
        }
        self.linear_tail_lanes(P, X, w_m, dP);
    }

    /// [`derivative_causal`](Self::derivative_causal) of W lanes (`z = [P, ζ]`).
    #[inline(always)]
    pub fn derivative_causal_lanes<const W: usize>(
        &self,
        P: &[[f64; W]; M],
        zeta: &[[f64; W]; M],
        X: &[[f64; W]; NX],
        w_m: &[[f64; W]; M],
        dP: &mut [[f64; W]; M],
        dzeta: &mut [[f64; W]; M],
    ) {
        let k = self.g.ell_inv_delta;
        // dζ holds r = B⁺X − ζ first (ê = −ℓr), then becomes ζ̇ (as derivative_robust).
        for i in 0..M {
            for l in 0..W {
                dzeta[i][l] = -zeta[i][l];
            }
        }
        self.Bplus.add_mul_lanes(dzeta, X);
        let (c, ell) = (self.g.c, self.g.ell);
        for i in 0..M {
            for l in 0..W {
                dP[i][l] = self.neg_LB_diag[i] * (P[i][l] + w_m[i][l]) - c * sat(-dzeta[i][l] * k);
            }
        }
        for i in 0..M {
            for l in 0..W {
                dzeta[i][l] = ell * dzeta[i][l] + (P[i][l] + w_m[i][l]);
            }
        }
        self.H.add_mul_lanes(dzeta, X);
        self.linear_tail_lanes(P, X, w_m, dP);
    }
}

impl<const M: usize, const NX: usize> FixedRows<M, NX, f64> {
    /// [`FixedRows::add_mul`] of W lanes.
    #[inline(always)]
    fn add_mul_lanes<const W: usize>(&self, out: &mut [[f64; W]; M], x: &[[f64; W]; NX]) {
        match self {
            Self::Dense(a) => add_rows_lanes(out, a, x),
            Self::Chain(band, diag, _) => {
                for i in 0..M {
                    let mut o = out[i];
                    if i > 0 {
                        for l in 0..W {
                            o[l] += band[i][0] * x[i - 1][l];
                        }
                    }
                    for l in 0..W {
                        o[l] += band[i][1] * x[i][l];
                    }
                    if i + 1 < M {
                        for l in 0..W {
                            o[l] += band[i][2] * x[i + 1][l];
                        }
                    }
                    for l in 0..W {
                        out[i][l] = o[l] + diag[i] * x[M + i][l];
                    }
                }
            }
            Self::SpeedDiag(diag) => {
                for i in 0..M {
                    for l in 0..W {
                        out[i][l] += diag[i] * x[M + i][l];
                    }
                }
            }
        }
    }
}

/// [`add_rows`](super::add_rows) of W lanes.
#[inline(always)]
fn add_rows_lanes<const R: usize, const C: usize, const W: usize>(
    out: &mut [[f64; W]; R],
    M: &[[f64; C]; R],
    x: &[[f64; W]; C],
) {
    for i in 0..R {
        let mut o = out[i];
        for j in 0..C {
            for l in 0..W {
                o[l] += M[i][j] * x[j][l];
            }
        }
        out[i] = o;
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use crate::{Observer, Strategy};
    use faer::Mat;

    /// Each lane of every lane method equals the scalar method on that lane, bit for bit, for
    /// every strategy, with the chain L of the train and with a dense L.
    #[test]
    fn lanes_equal_scalar_bits() {
        let A = Mat::from_fn(6, 6, |i, j| match (i, j) {
            (0, 3) | (1, 4) | (2, 5) => 1.0,
            (3, 0) => -0.8,
            (3, 1) | (4, 0) => 0.8,
            (4, 1) => -1.6,
            (4, 2) | (5, 1) => 0.8,
            (5, 2) => -0.8,
            (i, j) if i >= 3 && i == j => -0.06,
            _ => 0.0,
        });
        let B = Mat::from_fn(6, 3, |i, j| if i == j + 3 { 1.0e-5 } else { 0.0 });
        let chain = Mat::from_fn(3, 6, |i, j| if j == i + 3 { 3.0e4 } else { 0.0 });
        let dense = Mat::from_fn(3, 6, |i, j| {
            if j == i + 3 {
                3.0e4
            } else {
                ((i * 7 + j) as f64).sin()
            }
        });
        let strategies = [
            Strategy::Tdobc,
            Strategy::IdobcOracle {
                c: 2.0e4,
                delta: 50.0,
            },
            Strategy::IdobcCausal {
                c: 2.0e4,
                delta: 50.0,
                ell: 20.0,
            },
        ];
        const W: usize = 5;
        for L in [&chain, &dense] {
            for s in strategies {
                let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), s).unwrap();
                let f = obs.fixed::<3, 6>().unwrap();
                for k in 0..20 {
                    let g = |i: usize, l: usize| ((k * 13 + i * 5 + l * 17) as f64 * 0.37).sin();
                    let P: [[f64; W]; 3] =
                        core::array::from_fn(|i| core::array::from_fn(|l| 1e3 * g(i, l)));
                    let zeta: [[f64; W]; 3] =
                        core::array::from_fn(|i| core::array::from_fn(|l| 0.1 * g(i + 3, l)));
                    let X: [[f64; W]; 6] =
                        core::array::from_fn(|i| core::array::from_fn(|l| 0.05 * g(i + 6, l)));
                    let w: [[f64; W]; 3] =
                        core::array::from_fn(|i| core::array::from_fn(|l| 1e4 * g(i + 12, l)));
                    let e: [[f64; W]; 3] =
                        core::array::from_fn(|i| core::array::from_fn(|l| 80.0 * g(i + 15, l)));
                    let lane3 = |a: &[[f64; W]; 3], l: usize| -> [f64; 3] {
                        core::array::from_fn(|i| a[i][l])
                    };
                    let lane6 = |a: &[[f64; W]; 6], l: usize| -> [f64; 6] {
                        core::array::from_fn(|i| a[i][l])
                    };
                    let dh = f.d_hat_lanes(&P, &X);
                    let (mut dP, mut dz) = ([[0.0; W]; 3], [[0.0; W]; 3]);
                    match s {
                        Strategy::Tdobc => f.derivative_tdobc_lanes(&P, &X, &w, &mut dP),
                        Strategy::IdobcOracle { .. } => {
                            f.derivative_oracle_lanes(&P, &X, &w, &e, &mut dP)
                        }
                        _ => f.derivative_causal_lanes(&P, &zeta, &X, &w, &mut dP, &mut dz),
                    }
                    for l in 0..W {
                        let (p, x, wl) = (lane3(&P, l), lane6(&X, l), lane3(&w, l));
                        let bits = |a: [f64; 3]| a.map(f64::to_bits);
                        assert_eq!(bits(lane3(&dh, l)), bits(f.d_hat(&p, &x)));
                        let (mut sp, mut sz) = ([0.0; 3], [0.0; 3]);
                        match s {
                            Strategy::Tdobc => f.derivative_tdobc(&p, &x, &wl, &mut sp),
                            Strategy::IdobcOracle { .. } => {
                                f.derivative_oracle(&p, &x, &wl, &lane3(&e, l), &mut sp)
                            }
                            _ => {
                                f.derivative_causal(&p, &lane3(&zeta, l), &x, &wl, &mut sp, &mut sz)
                            }
                        }
                        assert_eq!(bits(lane3(&dP, l)), bits(sp));
                        assert_eq!(bits(lane3(&dz, l)), bits(sz));
                    }
                }
            }
        }
    }
}

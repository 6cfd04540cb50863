//! Diagonal scaling of states, inputs and the disturbance channel (a congruence of Ω).
//!
//! With X = T·X̄, u = S·ū, e = s_e·ē (and ḋ scaled like e), Ω becomes
//! diag(T⁻¹, s_e, s_e, I)·Ω·diag(T⁻¹, s_e, s_e, I) = Ω̄ with
//! Ā = T⁻¹AT, B̄ρ = T⁻¹BρS, B̄ = T⁻¹B·s_e, L̄B = LB, C̄1 = C1T, C̄2 = C2·s_e, λ̄ = λ·s_e²,
//! and H1 = T H̄1 T, H2 = H̄2 / s_e², H3 = S H̄3 T, K = S K̄ T⁻¹. So Ω̄ ≺ 0 ⇔ Ω ≺ 0 exactly.
//! Every factor is a power of two, so the scaling itself rounds nothing.

use crate::theorem2::{PlantVertex, Theorem2Data};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// The diagonal scalings (powers of two).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Scaling {
    /// State scaling T (X = T·X̄), 2n entries.
    pub t: Vec<f64>,
    /// Input scaling S (u = S·ū), n entries.
    pub s: Vec<f64>,
    /// Disturbance-channel scaling s_e (e = s_e·ē).
    pub e: f64,
}

fn pow2(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 {
        2f64.powi(x.log2().round() as i32)
    } else {
        1.0
    }
}

impl Scaling {
    /// No scaling.
    pub fn identity(n: usize) -> Self {
        Self {
            t: vec![1.0; 2 * n],
            s: vec![1.0; n],
            e: 1.0,
        }
    }

    /// Chooses T by balancing Σ|A_v| (Osborne's iteration: row and column norms of
    /// T⁻¹|A|T made equal), then S and s_e so that the columns of T⁻¹Bρ and T⁻¹B have
    /// unit size.
    pub fn choose(data: &Theorem2Data) -> Self {
        let nx = data.B.nrows();
        let n = data.B.ncols();
        let mut a = Mat::<f64>::zeros(nx, nx);
        for v in &data.vertices {
            a += Mat::from_fn(nx, nx, |i, j| v.A[(i, j)].abs());
        }
        let mut t = vec![1.0; nx];
        for _ in 0..20 {
            let mut changed = false;
            for i in 0..nx {
                // Entry (i, j) of T⁻¹|A|T is |A|ij·t_j/t_i.
                let (mut r, mut c) = (0.0, 0.0);
                for j in 0..nx {
                    if j != i {
                        r += a[(i, j)] * t[j] / t[i];
                        c += a[(j, i)] * t[i] / t[j];
                    }
                }
                if r > 0.0 && c > 0.0 {
                    let f = pow2((r / c).sqrt());
                    if f != 1.0 {
                        t[i] *= f;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let mut s = vec![1.0; n];
        for (j, sj) in s.iter_mut().enumerate() {
            let mut m: f64 = 0.0;
            for v in &data.vertices {
                let col: f64 = (0..nx)
                    .map(|i| (v.B_rho[(i, j)] / t[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                m = m.max(col);
            }
            *sj = pow2(1.0 / m);
        }
        let mut bmax: f64 = 0.0;
        for j in 0..n {
            let col: f64 = (0..nx)
                .map(|i| (data.B[(i, j)] / t[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            bmax = bmax.max(col);
        }
        Self {
            t,
            s,
            e: pow2(1.0 / bmax),
        }
    }

    /// The data in scaled coordinates.
    pub fn apply(&self, d: &Theorem2Data) -> Theorem2Data {
        let (t, s, e) = (&self.t, &self.s, self.e);
        let nx = t.len();
        let vertices = d
            .vertices
            .iter()
            .map(|v| PlantVertex {
                A: Mat::from_fn(nx, nx, |i, j| v.A[(i, j)] * t[j] / t[i]),
                B_rho: Mat::from_fn(nx, s.len(), |i, j| v.B_rho[(i, j)] * s[j] / t[i]),
            })
            .collect();
        Theorem2Data {
            vertices,
            B: Mat::from_fn(nx, d.B.ncols(), |i, j| d.B[(i, j)] * e / t[i]),
            LB: d.LB.clone(),
            C1: Mat::from_fn(d.C1.nrows(), nx, |i, j| d.C1[(i, j)] * t[j]),
            C2: &d.C2 * faer::Scale(e),
            lambda: d.lambda * e * e,
            decay_rate: d.decay_rate,
        }
    }

    /// H1 = T H̄1 T.
    pub fn unscale_H1(&self, h: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(h.nrows(), h.ncols(), |i, j| {
            self.t[i] * h[(i, j)] * self.t[j]
        })
    }

    /// H2 = H̄2 / s_e².
    pub fn unscale_H2(&self, h: &Mat<f64>) -> Mat<f64> {
        h * faer::Scale(1.0 / (self.e * self.e))
    }

    /// H3 = S H̄3 T.
    pub fn unscale_H3(&self, h: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(h.nrows(), h.ncols(), |i, j| {
            self.s[i] * h[(i, j)] * self.t[j]
        })
    }

    /// K = S K̄ T⁻¹.
    pub fn unscale_K(&self, k: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(k.nrows(), k.ncols(), |i, j| {
            self.s[i] * k[(i, j)] / self.t[j]
        })
    }
}

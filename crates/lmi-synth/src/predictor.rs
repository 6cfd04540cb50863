//! The discrete predictor over the dead time, the predictive law, and the sampled closed loop
//! of the drive-aware design (docs/synthesis.md#drive-aware).
//!
//! A sampled controller sends the feedback command ũ\[k\] (the command minus its feed-forward
//! part) at t_k; it reaches the lag after Δ = d·T_s + L̂ = Q·T_s + r (0 ≤ r < T_s). With the
//! augmented model ż = A_a z + B_a ũ(t − Δ) (module [`drive`](crate::drive)), the state that
//! ũ\[k\] meets is z(t_k + Δ). The commands that act on the lag over [t_k, t_k + Δ) are all
//! known at t_k: ũ\[k−Q−1\] over the first r, then ũ\[k−Q\], …, ũ\[k−1\] one period each, so
//!
//! ```text
//! z_pred[k] = Φ_Δ·z[k] + Σ_{j=1..Q+1} Ψ_j·ũ[k−j],
//! Φ_Δ = e^{A_a Δ},  Ψ_j = e^{A_a (j−1) T_s}·Γ(T_s) (j ≤ Q),  Ψ_{Q+1} = e^{A_a Q T_s}·Γ(r),
//! Γ(h) = ∫₀ʰ e^{A_a s} ds·B_a.
//! ```
//!
//! The law ũ\[k\] = K·z_pred\[k\] = (K Φ_Δ)·z\[k\] + Σ (K Ψ_j)·ũ\[k−j\] then gives, for an exact
//! model, z_pred\[k+1\] = (Φ(T_s) + Γ(T_s) K)·z_pred\[k\]: the delay-free sampled loop.

use crate::error::SynthError;
use crate::expm::zoh;
use crate::theorem2::PlantVertex;
use faer::{Mat, MatRef};

fn invalid(field: &str, reason: String) -> SynthError {
    SynthError::InvalidInput {
        field: field.into(),
        reason,
    }
}

/// Δ = d·T_s + L̂ split into (Q, r), with the rule of `dobc::DriveCoefficients::new`
/// (L̂ within 1e-9·T_s of a whole number of samples counts as on the grid), so that the
/// predictor and the observer's drive model agree on Q.
pub fn split_dead_time(
    period_s: f64,
    dead_time_s: f64,
    delay_samples: usize,
) -> Result<(usize, f64), SynthError> {
    if !(period_s.is_finite() && period_s > 0.0) {
        return Err(invalid("period_s", format!("{period_s}, expected > 0")));
    }
    if !(dead_time_s.is_finite() && dead_time_s >= 0.0) {
        return Err(invalid(
            "dead_time_s",
            format!("{dead_time_s}, expected ≥ 0"),
        ));
    }
    let mut whole = (dead_time_s / period_s).floor();
    let mut r = dead_time_s - whole * period_s;
    if r < 1e-9 * period_s {
        r = 0.0;
    } else if r > (1.0 - 1e-9) * period_s {
        (whole, r) = (whole + 1.0, 0.0);
    }
    if whole > 1e6 {
        return Err(invalid(
            "dead_time_s",
            format!("{dead_time_s} s is more than 10⁶ samples of {period_s} s"),
        ));
    }
    Ok((delay_samples + whole as usize, r))
}

/// The sampled drive-aware model over one period with a dead time Q·T_s + r in its input:
/// z\[k+1\] = Φ z\[k\] + G_new ũ\[k−Q\] + G_old ũ\[k−Q−1\].
#[derive(Clone, Debug)]
pub struct SampledDrive {
    /// T_s.
    pub period_s: f64,
    /// Q.
    pub delay_samples: usize,
    /// r.
    pub fraction_s: f64,
    /// Φ = e^{A_a T_s}.
    pub Phi: Mat<f64>,
    /// Γ(T_s): the delay-free input matrix.
    pub Gamma: Mat<f64>,
    /// G_new = Γ(T_s − r): ũ\[k−Q\], held over [t_k + r, t_{k+1}).
    pub G_new: Mat<f64>,
    /// G_old = e^{A_a (T_s − r)}·Γ(r): ũ\[k−Q−1\], held over [t_k, t_k + r) (0 for r = 0).
    pub G_old: Mat<f64>,
}

impl SampledDrive {
    /// The exact sampling of the augmented vertex `v` ((A_a, B_a), from
    /// [`drive::augment`](crate::drive::augment)) for a command held over each period.
    pub fn new(
        v: &PlantVertex,
        period_s: f64,
        dead_time_s: f64,
        delay_samples: usize,
    ) -> Result<Self, SynthError> {
        let (q, r) = split_dead_time(period_s, dead_time_s, delay_samples)?;
        let (Phi, Gamma) = zoh(&v.A, &v.B_rho, period_s);
        let (G_new, G_old) = if r == 0.0 {
            (Gamma.clone(), Mat::zeros(v.A.nrows(), v.B_rho.ncols()))
        } else {
            let (P_rest, G_rest) = zoh(&v.A, &v.B_rho, period_s - r);
            let (_, G_r) = zoh(&v.A, &v.B_rho, r);
            (G_rest, &P_rest * &G_r)
        };
        Ok(Self {
            period_s,
            delay_samples: q,
            fraction_s: r,
            Phi,
            Gamma,
            G_new,
            G_old,
        })
    }
}

/// The predictor of the module docs for one augmented design vertex (the nominal τ̂ and
/// design point): z_pred = Φ_Δ·z + Σ_{j=1..Q+1} Ψ_j·ũ\[k−j\].
///
/// ```
/// use faer::mat;
/// use lmi_synth::{PlantVertex, drive, predictor::DrivePredictor};
/// let v = PlantVertex { A: mat![[0.0, 1.0], [0.0, 0.0]], B_rho: mat![[0.0], [1.0]] };
/// let a = drive::augment(&v, &[0.3]).unwrap();
/// // 20 ms period, dead time 0.1 s, one sample of controller delay: Δ = 6 samples.
/// let p = DrivePredictor::new(&a, 0.02, 0.1, 1).unwrap();
/// assert_eq!((p.delay_samples(), p.Psi.len()), (6, 7));
/// // No command in transit and the lag at rest: the state coasts for Δ = 0.12 s.
/// let mut z = [0.0; 3];
/// p.predict(&[1.0, 2.0, 0.0], |_| &[0.0][..], &mut z);
/// assert!((z[0] - 1.24).abs() < 1e-12 && (z[1] - 2.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct DrivePredictor {
    /// The sampled model it is built on (T_s, Q, r, Φ, Γ, …).
    pub model: SampledDrive,
    /// Φ_Δ = e^{A_a Δ} (3n×3n).
    pub Phi_delta: Mat<f64>,
    /// Ψ_j at index j − 1, j = 1..=Q+1 (3n×n each): the weight of ũ\[k−j\].
    pub Psi: Vec<Mat<f64>>,
}

impl DrivePredictor {
    /// The predictor of the augmented vertex `v` over Δ = `delay_samples`·T_s + `dead_time_s`.
    pub fn new(
        v: &PlantVertex,
        period_s: f64,
        dead_time_s: f64,
        delay_samples: usize,
    ) -> Result<Self, SynthError> {
        let model = SampledDrive::new(v, period_s, dead_time_s, delay_samples)?;
        let (q, r) = (model.delay_samples, model.fraction_s);
        let nx = v.A.nrows();
        let (e_r, Gamma_r) = if r == 0.0 {
            (Mat::identity(nx, nx), Mat::zeros(nx, v.B_rho.ncols()))
        } else {
            zoh(&v.A, &v.B_rho, r)
        };
        let mut Psi = Vec::with_capacity(q + 1);
        let mut power = Mat::<f64>::identity(nx, nx); // e^{A_a (j−1) T_s}
        for _ in 0..q {
            Psi.push(&power * &model.Gamma);
            power = &model.Phi * &power;
        }
        Psi.push(&power * &Gamma_r);
        let Phi_delta = &power * &e_r;
        Ok(Self {
            model,
            Phi_delta,
            Psi,
        })
    }

    /// Q of Δ = Q·T_s + r.
    pub fn delay_samples(&self) -> usize {
        self.model.delay_samples
    }

    /// z_pred = Φ_Δ·z + Σ_j Ψ_j·`past(j)`, `past(j)` = ũ\[k−j\] for j = 1..=Q+1 (a reference
    /// implementation, allocation-free; a loop would rather use [`law`](Self::law)).
    ///
    /// # Panics
    /// If `z` or `out` is not 3n long, or `past(j)` not n long.
    pub fn predict<'a>(&self, z: &[f64], past: impl Fn(usize) -> &'a [f64], out: &mut [f64]) {
        let (nx, n) = (self.Phi_delta.nrows(), self.Psi[0].ncols());
        assert!(
            z.len() == nx && out.len() == nx,
            "z and out must be {nx} long"
        );
        for (i, o) in out.iter_mut().enumerate() {
            *o = (0..nx).map(|c| self.Phi_delta[(i, c)] * z[c]).sum();
        }
        for (j, P) in self.Psi.iter().enumerate() {
            let u = past(j + 1);
            assert_eq!(u.len(), n, "past({}) must be {n} long", j + 1);
            for (i, o) in out.iter_mut().enumerate() {
                *o += (0..n).map(|c| P[(i, c)] * u[c]).sum::<f64>();
            }
        }
    }

    /// The predictive law for the gain `K` (n×3n): ũ\[k\] = K_z·z\[k\] + Σ_j K_past[j−1]·ũ\[k−j\]
    /// with K_z = K·Φ_Δ and K_past[j−1] = K·Ψ_j: the prediction folded into the gain.
    ///
    /// # Panics
    /// If `K` is not n×3n.
    pub fn law(&self, K: MatRef<'_, f64>) -> PredictiveLaw {
        assert_eq!(K.ncols(), self.Phi_delta.nrows(), "K must be n×3n");
        PredictiveLaw {
            K_z: K * &self.Phi_delta,
            K_past: self.Psi.iter().map(|P| K * P).collect(),
        }
    }
}

/// ũ\[k\] = K_z·[X\[k\]; F̃\[k\]] + Σ_{j=1..Q+1} K_past[j−1]·ũ\[k−j\] (docs/synthesis.md#drive-aware).
#[derive(Clone, Debug)]
pub struct PredictiveLaw {
    /// K·Φ_Δ (n×3n).
    pub K_z: Mat<f64>,
    /// K·Ψ_j (n×n), j = 1..=Q+1.
    pub K_past: Vec<Mat<f64>>,
}

/// The sampled closed loop of a predictive law on a plant whose drive may differ from the
/// design: plant state [X; F] under `plant` (its own τ and dead time), the controller's
/// model F̃ under `model` (F rows of the design's sampled model), the law on [X; F̃] and the
/// command history. Without disturbance and observer (d̂ = d): the loop the gain closes.
#[derive(Clone, Debug)]
pub struct SampledLoop {
    /// The transition matrix of the state [X; F; F̃; ũ\[k−1\]; …; ũ\[k−D\]].
    pub matrix: Mat<f64>,
    /// Its spectral radius (< 1: stable).
    pub spectral_radius: f64,
}

/// Builds and checks the [`SampledLoop`] of `law` with the design `model` (its predictor's
/// `model`) on the sampled `plant` (from [`SampledDrive::new`] on the plant's augmented
/// vertex, with the plant's τ and dead time).
pub fn sampled_loop(
    plant: &SampledDrive,
    model: &SampledDrive,
    law: &PredictiveLaw,
) -> Result<SampledLoop, SynthError> {
    let n = law.K_z.nrows();
    let (nx, nz) = (2 * n, 3 * n);
    if plant.Phi.nrows() != nz || model.Phi.nrows() != nz || law.K_z.ncols() != nz {
        return Err(invalid(
            "plant",
            format!(
                "state sizes {}, {}, expected 3n = {nz}",
                plant.Phi.nrows(),
                model.Phi.nrows()
            ),
        ));
    }
    let (qp, qm) = (plant.delay_samples, model.delay_samples);
    if law.K_past.len() != qm + 1 {
        return Err(invalid(
            "law",
            format!(
                "{} history gains, the model has Q + 1 = {}",
                law.K_past.len(),
                qm + 1
            ),
        ));
    }
    let d = qp.max(qm) + 1;
    let dim = 4 * n + d * n;
    let (xf, fm, hist) = (0, nz, 4 * n);
    // ũ[k] as a row block over the state.
    let mut U = Mat::<f64>::zeros(n, dim);
    for i in 0..n {
        for c in 0..nx {
            U[(i, xf + c)] = law.K_z[(i, c)];
        }
        for c in 0..n {
            U[(i, fm + c)] = law.K_z[(i, nx + c)];
        }
        for (j, Kj) in law.K_past.iter().enumerate() {
            for c in 0..n {
                U[(i, hist + j * n + c)] += Kj[(i, c)];
            }
        }
    }
    // ũ[k−j] as a row block: U for j = 0, the history slot j otherwise.
    let input = |j: usize| -> Mat<f64> {
        if j == 0 {
            U.clone()
        } else {
            Mat::from_fn(n, dim, |i, c| {
                if c == hist + (j - 1) * n + i {
                    1.0
                } else {
                    0.0
                }
            })
        }
    };
    let mut T = Mat::<f64>::zeros(dim, dim);
    // Plant: [X; F]⁺ = Φ [X; F] + G_new ũ[k−Q] + G_old ũ[k−Q−1].
    let plant_rows = &plant.G_new * input(qp) + &plant.G_old * input(qp + 1);
    for i in 0..nz {
        for c in 0..nz {
            T[(xf + i, xf + c)] += plant.Phi[(i, c)];
        }
        for c in 0..dim {
            T[(xf + i, c)] += plant_rows[(i, c)];
        }
    }
    // Model: F̃⁺ = Φ_FF F̃ + (G_new)_F ũ[k−Q̂] + (G_old)_F ũ[k−Q̂−1] (Φ_FX = 0).
    let model_rows = &model.G_new * input(qm) + &model.G_old * input(qm + 1);
    for i in 0..n {
        for c in 0..n {
            T[(fm + i, fm + c)] += model.Phi[(nx + i, nx + c)];
        }
        for c in 0..dim {
            T[(fm + i, c)] += model_rows[(nx + i, c)];
        }
    }
    // History: ũ[k] moves into slot 1, slot j into j + 1.
    for i in 0..n {
        for c in 0..dim {
            T[(hist + i, c)] = U[(i, c)];
        }
    }
    for j in 1..d {
        for i in 0..n {
            T[(hist + j * n + i, hist + (j - 1) * n + i)] = 1.0;
        }
    }
    let ev = T
        .eigenvalues()
        .map_err(|_| SynthError::Verify(crate::VerifyError::Eigen("sampled loop".into())))?;
    let spectral_radius = ev.iter().map(|z| z.norm()).fold(0.0f64, f64::max);
    if !spectral_radius.is_finite() {
        return Err(SynthError::Verify(crate::VerifyError::Eigen(
            "sampled loop".into(),
        )));
    }
    Ok(SampledLoop {
        matrix: T,
        spectral_radius,
    })
}

/// Spectral radius of Φ(T_s) + Γ(T_s)·K: the delay-free sampled loop that the predictor
/// gives for an exact model.
pub fn delay_free_radius(model: &SampledDrive, K: MatRef<'_, f64>) -> Result<f64, SynthError> {
    let m = &model.Phi + &model.Gamma * K;
    let ev = m
        .eigenvalues()
        .map_err(|_| SynthError::Verify(crate::VerifyError::Eigen("Φ + ΓK".into())))?;
    Ok(ev.iter().map(|z| z.norm()).fold(0.0f64, f64::max))
}

//! The ISS guarantee of Theorem 1 with the `c√n` correction (`docs/observer.md`, section "Theorem 1").

use crate::{ObserverError, lyapunov, validate};
use faer::{Mat, MatRef, Side};

/// The certificate and the bounds of Theorem 1 for `ė = −LB e − ḋ − c·sat(ê/δ)` with
/// `‖ḋ‖ ≤ ε`: `V = eᵀΦe` satisfies
/// `V̇ ≤ −σ_min(Q)‖e‖² + 2(ε + c√n)σ_max(Φ)‖e‖ ≤ −(1−ϑ)σ_min(Q)‖e‖²` whenever `‖e‖ ≥ r`,
/// so `e` enters and stays in `‖e‖ ≤ r·√(σ_max(Φ)/σ_min(Φ))`.
#[derive(Debug, Clone)]
pub struct IssBound {
    /// `Φ ≻ 0` solving `(LB)ᵀΦ + Φ(LB) = Q` (symmetrized).
    pub Phi: Mat<f64>,
    /// Largest eigenvalue (= singular value) of `Φ`.
    pub sigma_max_phi: f64,
    /// Smallest eigenvalue (= singular value) of `Φ`.
    pub sigma_min_phi: f64,
    /// Smallest eigenvalue of `Q`.
    pub sigma_min_q: f64,
    /// `ε + c√n`: the bound on `‖ḋ + c·sat(·)‖`.
    pub input_bound: f64,
    /// The `ϑ ∈ (0, 1)` used.
    pub vartheta: f64,
    /// `r = 2(ε + c√n)σ_max(Φ)/(ϑ·σ_min(Q))`: outside this ball `V` decreases.
    pub r: f64,
    /// `r·√(σ_max(Φ)/σ_min(Φ))`: the ultimate bound on `‖e‖`.
    pub ultimate_bound: f64,
}

impl IssBound {
    /// `V(e) = eᵀΦe`.
    ///
    /// # Panics
    /// If `e.len() != n`.
    pub fn v(&self, e: &[f64]) -> f64 {
        let n = self.Phi.nrows();
        assert_eq!(e.len(), n, "e must have length n");
        let mut v = 0.0;
        for j in 0..n {
            for i in 0..n {
                v += e[i] * self.Phi[(i, j)] * e[j];
            }
        }
        v
    }

    /// Level `σ_max(Φ)·r²` of `V`: the sublevel set `{V ≤ σ_max(Φ) r²}` contains the ball of
    /// radius `r`, is invariant, and lies in the ball of radius `ultimate_bound`.
    pub fn v_level(&self) -> f64 {
        self.sigma_max_phi * self.r * self.r
    }

    /// Exponential rate `α = (1−ϑ)σ_min(Q)/σ_max(Φ)` at which `V` at least decays while
    /// `V > v_level()`.
    pub fn decay_rate(&self) -> f64 {
        (1.0 - self.vartheta) * self.sigma_min_q / self.sigma_max_phi
    }

    /// Upper bound on the time after which `‖e(t)‖ ≤ ultimate_bound` for ever, starting from
    /// `e0`: `0` if `V(e0) ≤ v_level()`, else `ln(V(e0)/v_level())/α`.
    pub fn time_to_enter(&self, e0: &[f64]) -> f64 {
        let v0 = self.v(e0);
        let level = self.v_level();
        if v0 <= level {
            0.0
        } else {
            (v0 / level).ln() / self.decay_rate()
        }
    }
}

/// Theorem 1 (`docs/observer.md`, section "Theorem 1"): `Φ` from [`lyapunov`], `r` and the ultimate bound on `‖e‖`
/// for `‖ḋ‖ ≤ eps`, switching gain `c` on `n = LB.nrows()` channels and `0 < vartheta < 1`.
///
/// `Q` must be symmetric positive definite (default `I`, docs/observer.md#theorem-1).
///
/// ```
/// use faer::mat;
/// // Scalar case: Φ = q/(2λ) and r = ultimate bound = (ε + c)/(ϑλ).
/// let b = dobc::iss_bound(mat![[2.0]].as_ref(), mat![[1.0]].as_ref(), 0.1, 0.3, 0.5).unwrap();
/// assert!((b.ultimate_bound - 0.4 / (0.5 * 2.0)).abs() < 1e-14);
/// ```
pub fn iss_bound(
    LB: MatRef<'_, f64>,
    Q: MatRef<'_, f64>,
    eps: f64,
    c: f64,
    vartheta: f64,
) -> Result<IssBound, ObserverError> {
    validate::param("eps", eps, false)?;
    validate::param("c", c, false)?;
    if !(vartheta > 0.0 && vartheta < 1.0) {
        return Err(ObserverError::InvalidParameter {
            name: "vartheta",
            value: vartheta,
            expected: "a number in the open interval (0, 1)",
        });
    }
    validate::non_empty("LB", LB)?;
    let n = LB.nrows();
    validate::shape("LB", LB, n, n)?;
    validate::shape("Q", Q, n, n)?;
    validate::finite("Q", Q)?;
    let sigma_min_q = spd_min_eig("Q", Q)?;
    let Phi = lyapunov(LB, Q)?;
    let Phi = Mat::from_fn(n, n, |i, j| 0.5 * (Phi[(i, j)] + Phi[(j, i)]));
    let eig =
        Phi.self_adjoint_eigenvalues(Side::Lower)
            .map_err(|_| ObserverError::Decomposition {
                what: "eigenvalue",
                name: "Phi",
            })?;
    let sigma_min_phi = eig[0];
    let sigma_max_phi = eig[n - 1];
    if sigma_min_phi.is_nan() || sigma_min_phi <= 0.0 {
        return Err(ObserverError::Lyapunov {
            reason: format!("Φ is not positive definite (smallest eigenvalue {sigma_min_phi:e})"),
        });
    }
    let input_bound = eps + c * (n as f64).sqrt();
    let r = 2.0 * input_bound * sigma_max_phi / (vartheta * sigma_min_q);
    Ok(IssBound {
        ultimate_bound: r * (sigma_max_phi / sigma_min_phi).sqrt(),
        Phi,
        sigma_max_phi,
        sigma_min_phi,
        sigma_min_q,
        input_bound,
        vartheta,
        r,
    })
}

fn spd_min_eig(name: &'static str, Q: MatRef<'_, f64>) -> Result<f64, ObserverError> {
    let n = Q.nrows();
    let scale = Q.norm_max();
    for j in 0..n {
        for i in 0..j {
            if (Q[(i, j)] - Q[(j, i)]).abs() > 1e-12 * scale {
                return Err(ObserverError::NotPositiveDefinite {
                    reason: format!(
                        "{name}[({i}, {j})] = {} differs from {name}[({j}, {i})] = {}",
                        Q[(i, j)],
                        Q[(j, i)]
                    ),
                });
            }
        }
    }
    let eig =
        Q.self_adjoint_eigenvalues(Side::Lower)
            .map_err(|_| ObserverError::Decomposition {
                what: "eigenvalue",
                name,
            })?;
    if eig[0].is_nan() || eig[0] <= 0.0 {
        return Err(ObserverError::NotPositiveDefinite {
            reason: format!("smallest eigenvalue of {name} is {:e}", eig[0]),
        });
    }
    Ok(eig[0])
}

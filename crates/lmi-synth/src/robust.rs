//! Vertices of the robust box ρ̂ ∈ Π[ρ_min,i, 1] × v* ∈ [v_lo, v_hi] (docs/synthesis.md#theorem-2).

use crate::error::SynthError;
use crate::theorem2::PlantVertex;
use faer::{Mat, MatRef};

/// Default cap on the number of vertices.
pub const DEFAULT_MAX_VERTICES: usize = 256;

/// Every vertex (A(v*), B·diag(ρ̂)) of the box. `B_u` is the input matrix for ρ̂ = 1
/// (2n×n), `a_of_v` builds A at a design speed. A range with equal ends (ρ_min,i = 1,
/// v_lo = v_hi) contributes one value, so the count is Π(distinct ends) ≤ 2^(n+1).
///
/// ```
/// use faer::{mat, Mat};
/// let B = mat![[0.0], [1.0]];
/// let v = lmi_synth::robust_vertices(B.as_ref(), &[0.5], [10.0, 20.0], |_v| Mat::zeros(2, 2), 16).unwrap();
/// assert_eq!(v.len(), 4);
/// ```
pub fn robust_vertices(
    B_u: MatRef<'_, f64>,
    rho_min: &[f64],
    v_range: [f64; 2],
    a_of_v: impl Fn(f64) -> Mat<f64>,
    max_vertices: usize,
) -> Result<Vec<PlantVertex>, SynthError> {
    let n = B_u.ncols();
    let bad = |field: &str, reason: String| SynthError::InvalidInput {
        field: field.into(),
        reason,
    };
    if rho_min.len() != n {
        return Err(bad(
            "rho_min",
            format!("{} entries, expected n = {n}", rho_min.len()),
        ));
    }
    for (i, r) in rho_min.iter().enumerate() {
        if !(r.is_finite() && *r > 0.0 && *r <= 1.0) {
            return Err(bad(
                &format!("rho_min[{i}]"),
                format!("{r}, expected a number in (0, 1]"),
            ));
        }
    }
    let [lo, hi] = v_range;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(bad(
            "v_range",
            format!("[{lo}, {hi}], expected finite v_lo ≤ v_hi"),
        ));
    }
    let rho_sets: Vec<Vec<f64>> = rho_min
        .iter()
        .map(|&r| if r < 1.0 { vec![1.0, r] } else { vec![1.0] })
        .collect();
    let speeds = if lo < hi { vec![lo, hi] } else { vec![lo] };
    let count: u128 =
        rho_sets.iter().map(|s| s.len() as u128).product::<u128>() * speeds.len() as u128;
    if count > max_vertices as u128 {
        return Err(SynthError::TooManyVertices {
            count,
            limit: max_vertices,
        });
    }
    let mut out = Vec::with_capacity(count as usize);
    for &v in &speeds {
        let A = a_of_v(v);
        let mut idx = vec![0usize; n];
        loop {
            let B_rho = Mat::from_fn(B_u.nrows(), n, |i, j| B_u[(i, j)] * rho_sets[j][idx[j]]);
            out.push(PlantVertex {
                A: A.clone(),
                B_rho,
            });
            // Odometer over the ρ̂ choices.
            let mut k = 0;
            while k < n {
                idx[k] += 1;
                if idx[k] < rho_sets[k].len() {
                    break;
                }
                idx[k] = 0;
                k += 1;
            }
            if k == n {
                break;
            }
        }
    }
    Ok(out)
}

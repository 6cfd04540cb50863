//! The paper's design model built by hand from docs/model.md#error-model (the example stays independent of train-model).
use faer::Mat;
use lmi_synth::PlantVertex;

/// (B, LB, vertex) for masses m, ρ, v*, κ = 8e4, b = 0.0622, c = 0.00187, l_b = 3e4.
pub fn plant(m: &[f64], rho: &[f64], v_star: f64) -> (Mat<f64>, Mat<f64>, PlantVertex) {
    let n = m.len();
    let (kappa, b, c, lb) = (8e4, 0.0622, 0.00187, 3e4);
    let mtot: f64 = m.iter().sum();
    let mut A = Mat::<f64>::zeros(2 * n, 2 * n);
    let mut B = Mat::<f64>::zeros(2 * n, n);
    for i in 0..n {
        A[(i, n + i)] = 1.0;
        let k = kappa / m[i];
        if i > 0 {
            A[(n + i, i - 1)] = k;
            A[(n + i, i)] -= k;
        }
        if i + 1 < n {
            A[(n + i, i + 1)] = k;
            A[(n + i, i)] -= k;
        }
        A[(n + i, n + i)] = -b;
        B[(n + i, i)] = 1.0 / m[i];
    }
    A[(n, n)] -= 2.0 * mtot * c * v_star / m[0];
    let LB = Mat::from_fn(n, n, |i, j| if i == j { lb / m[i] } else { 0.0 });
    let B_rho = Mat::from_fn(2 * n, n, |i, j| B[(i, j)] * rho[j]);
    (B, LB, PlantVertex { A, B_rho })
}

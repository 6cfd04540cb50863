//! The linear error model of docs/model.md#error-model (paper eqs. 10–12).

use faer::Mat;

/// Ẋ = A X + B w + B d at a design speed v* (docs/model.md#error-model).
///
/// `A = [[0, I], [A21, A22]]`, `B = [[0], [M⁻¹]]`, with A21 = −κ·M⁻¹·T (T the path-graph
/// Laplacian) and A22 = −diag(b_1 + 2·M·c_1·v*/m_1, b_2, …, b_n).
#[derive(Clone, Debug)]
pub struct ErrorModel {
    /// State matrix A (2n × 2n).
    pub A: Mat<f64>,
    /// Input matrix B (2n × n).
    pub B: Mat<f64>,
}

impl ErrorModel {
    /// Builds A and B; `drag` = M·c_1.
    pub(crate) fn new(masses: &[f64], kappa: f64, davis_b: &[f64], drag: f64, v_star: f64) -> Self {
        let n = masses.len();
        let mut A = Mat::<f64>::zeros(2 * n, 2 * n);
        let mut B = Mat::<f64>::zeros(2 * n, n);
        for i in 0..n {
            A[(i, n + i)] = 1.0;
            let k_m = kappa / masses[i];
            // Row i of the path-graph Laplacian: degree on the diagonal, −1 to each neighbour.
            if i > 0 {
                A[(n + i, i - 1)] = k_m;
                A[(n + i, i)] -= k_m;
            }
            if i + 1 < n {
                A[(n + i, i + 1)] = k_m;
                A[(n + i, i)] -= k_m;
            }
            A[(n + i, n + i)] = -davis_b[i];
            B[(n + i, i)] = 1.0 / masses[i];
        }
        A[(n, n)] -= 2.0 * drag * v_star / masses[0];
        Self { A, B }
    }

    /// Number of units n.
    pub fn n(&self) -> usize {
        self.B.ncols()
    }

    /// Bρ = B·diag(ρ̂) (docs/model.md#error-model), with ρ̂ what the controller believes about ρ.
    ///
    /// # Panics
    /// If `rho_hat.len() != n`; check user input first with [`crate::validate_rho`].
    pub fn B_rho(&self, rho_hat: &[f64]) -> Mat<f64> {
        assert_eq!(
            rho_hat.len(),
            self.n(),
            "B_rho: rho_hat has {} entries, expected n = {}",
            rho_hat.len(),
            self.n()
        );
        Mat::from_fn(self.B.nrows(), self.B.ncols(), |i, j| {
            self.B[(i, j)] * rho_hat[j]
        })
    }
}

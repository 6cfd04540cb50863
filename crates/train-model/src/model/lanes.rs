//! The plant acceleration of [`FixedPlant`] for W runs at once, one per SIMD lane
//! (component-major signals, `x[i][l]` = unit `i` of lane `l`), all lanes sharing the plant's
//! constants; [`FixedPlant::acceleration`] is its one-lane instance.
//!
//! Lane `l` performs [`TrainModel::derivative`](crate::TrainModel::derivative)'s operations on
//! lane `l` in their order (no fused multiply-add, no reassociation), so it equals the slice
//! method bit for bit, whatever W. A position-dependent track is looked up per lane through
//! the same scalar function.

use super::FixedPlant;

/// A run's `N` values as `N` rows of one lane (the same memory: `[[f64; 1]; N]` and
/// `[f64; N]` have one layout).
#[inline(always)]
pub(super) fn one<const N: usize>(x: &[f64; N]) -> &[[f64; 1]; N] {
    // SAFETY: [f64; 1] has the size and alignment of f64, so [[f64; 1]; N] is laid out as
    // [f64; N]; the lifetime and mutability are those of `x`.
    unsafe { &*(x as *const [f64; N]).cast::<[[f64; 1]; N]>() }
}

impl<const N: usize> FixedPlant<'_, N> {
    /// v̇ of W lanes for positions `x`, speeds `v`, commands `u` and disturbances `o`.
    ///
    /// Written as whole-array steps (coupler forces, then the force sum, then the division by
    /// the mass) so that they run across units (and lanes) in vector registers; each unit's
    /// force still sees [`TrainModel::derivative`](crate::TrainModel::derivative)'s operations
    /// in its order (the coupler force in front of the first unit, behind the last and the drag
    /// of every unit but the first are the same `0.0` terms there), so the bits are the same.
    #[inline(always)]
    pub fn acceleration_lanes<const W: usize>(
        &self,
        x: &[[f64; W]; N],
        v: &[[f64; W]; N],
        u: &[[f64; W]; N],
        o: &[[f64; W]; N],
    ) -> [[f64; W]; N] {
        let couplers = N.saturating_sub(1);
        // f[i]: the coupler force behind unit i (0 behind the last), f_front[i] = f[i − 1].
        // Computed for every unit (the last one on its own position, then overwritten with
        // 0.0), so that each register of units does the same operations.
        let mut next = *x;
        next[..couplers].copy_from_slice(&x[1..]);
        let mut f = [[0.0; W]; N];
        for i in 0..N {
            for l in 0..W {
                f[i][l] = self.kappa * (x[i][l] - next[i][l] - self.spacing);
            }
        }
        f[N - 1] = [0.0; W];
        let mut f_front = [[0.0; W]; N];
        f_front[1..].copy_from_slice(&f[..couplers]);
        let mut drag = [[0.0; W]; N];
        for l in 0..W {
            drag[0][l] = self.drag * v[0][l] * v[0][l];
        }
        let mut force = [[0.0; W]; N];
        for i in 0..N {
            for l in 0..W {
                force[i][l] = self.rho[i] * u[i][l] - f[i][l] + f_front[i][l]
                    - self.const_force[i]
                    - self.m_b[i] * v[i][l]
                    - o[i][l]
                    - drag[i][l];
            }
        }
        if let Some(track) = self.track {
            for i in 0..N {
                for l in 0..W {
                    force[i][l] -= self.masses[i] * track.per_kg(x[i][l]);
                }
            }
        }
        let mut dv = [[0.0; W]; N];
        for i in 0..N {
            for l in 0..W {
                dv[i][l] = force[i][l] * self.inv_m[i];
            }
        }
        dv
    }
}

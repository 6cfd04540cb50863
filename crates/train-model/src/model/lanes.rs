//! [`FixedPlant`] for W runs at once, one per SIMD lane (component-major signals,
//! `x[i][l]` = unit `i` of lane `l`), all lanes sharing the plant's constants.
//!
//! The operations of [`FixedPlant::acceleration`] in the same order, lane by lane (no fused
//! multiply-add, no reassociation): lane `l` of the result equals the scalar method on lane `l`
//! bit for bit. A position-dependent track is looked up per lane through the same scalar
//! function.

use super::FixedPlant;

impl<const N: usize> FixedPlant<'_, N> {
    /// [`FixedPlant::acceleration`] of W lanes.
    #[inline(always)]
    pub fn acceleration_lanes<const W: usize>(
        &self,
        x: &[[f64; W]; N],
        v: &[[f64; W]; N],
        u: &[[f64; W]; N],
        o: &[[f64; W]; N],
    ) -> [[f64; W]; N] {
        let mut dv = [[0.0; W]; N];
        let mut f_prev = [0.0; W];
        let mut drag = [0.0; W];
        for l in 0..W {
            drag[l] = self.drag * v[0][l] * v[0][l];
        }
        for i in 0..N {
            let mut f_i = [0.0; W];
            if i + 1 < N {
                for l in 0..W {
                    f_i[l] = self.kappa * (x[i][l] - x[i + 1][l] - self.spacing);
                }
            }
            let mut force = [0.0; W];
            for l in 0..W {
                force[l] = self.rho[i] * u[i][l] - f_i[l] + f_prev[l]
                    - self.const_force[i]
                    - self.m_b[i] * v[i][l]
                    - o[i][l]
                    - drag[l];
            }
            if let Some(track) = self.track {
                for l in 0..W {
                    force[l] -= self.masses[i] * track.per_kg(x[i][l]);
                }
            }
            for l in 0..W {
                dv[i][l] = force[l] * self.inv_m[i];
            }
            f_prev = f_i;
            drag = [0.0; W];
        }
        dv
    }
}

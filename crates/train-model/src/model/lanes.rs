//! The plant acceleration of [`FixedPlant`] over a [`Lane`] type: one run (`f64`), or W runs
//! at once, one per SIMD lane (component-major signals, `x[i][l]` = unit `i` of lane `l`),
//! all lanes sharing the plant's constants.
//!
//! Lane `l` performs [`TrainModel::derivative`](crate::TrainModel::derivative)'s operations on
//! lane `l` in their order (no fused multiply-add, no reassociation), so it equals the slice
//! method bit for bit, whatever W. A position-dependent track is looked up per lane through
//! the same scalar function.

use super::{FixedPlant, unit_force};
use dobc::Lane;

impl<const N: usize> FixedPlant<'_, N> {
    /// v̇ for positions `x`, speeds `v`, commands `u` and disturbances `o` (ẋ = v), as
    /// [`TrainModel::derivative`](crate::TrainModel::derivative), one [`Lane`] per unit: `f64`
    /// for one run, `[f64; W]` or `dobc::F64x4` for W runs side by side.
    ///
    /// Written as whole-array steps (coupler forces, then the force sum, then the division by
    /// the mass) so that they run across units (and lanes) in vector registers; each unit's
    /// force still sees [`TrainModel::derivative`](crate::TrainModel::derivative)'s operations
    /// in its order (the coupler force in front of the first unit, behind the last and the drag
    /// of every unit but the first are the same `0.0` terms there), so the bits are the same.
    #[inline(always)]
    pub fn acceleration<V: Lane<Scalar = f64>>(
        &self,
        x: &[V; N],
        v: &[V; N],
        u: &[V; N],
        o: &[V; N],
    ) -> [V; N] {
        let c = |a: f64| x[0].splat(a);
        let zero = c(0.0);
        let couplers = N.saturating_sub(1);
        // f[i]: the coupler force behind unit i (0 behind the last), f_front[i] = f[i − 1].
        // Computed for every unit (the last one on its own position, then overwritten with
        // 0.0), so that each register of units does the same operations.
        let mut next = *x;
        next[..couplers].copy_from_slice(&x[1..]);
        let (kappa, spacing) = (c(self.kappa), c(self.spacing));
        let mut f = [zero; N];
        for i in 0..N {
            f[i] = kappa.mul(x[i].sub(next[i]).sub(spacing));
        }
        f[N - 1] = zero;
        let mut f_front = [zero; N];
        f_front[1..].copy_from_slice(&f[..couplers]);
        let mut drag = [zero; N];
        drag[0] = c(self.drag).mul(v[0]).mul(v[0]);
        let mut force = [zero; N];
        for i in 0..N {
            force[i] = unit_force(
                c(self.rho[i]),
                u[i],
                f[i],
                f_front[i],
                c(self.const_force[i]),
                c(self.m_b[i]),
                v[i],
                o[i],
            )
            .sub(drag[i]);
        }
        if let Some(track) = self.track {
            for i in 0..N {
                let m = self.masses[i];
                force[i] = force[i].sub(x[i].map(|x| m * track.per_kg(x)));
            }
        }
        let mut dv = [zero; N];
        for i in 0..N {
            dv[i] = force[i].mul(c(self.inv_m[i]));
        }
        dv
    }
}

//! The accumulation of [`DeploymentAccumulator`](super::DeploymentAccumulator), written once
//! for any unit count `D` and W runs that sample together (one per SIMD lane; W = 1 for a
//! single run), component-major inputs (`x[i][l]` = unit `i` of lane `l`). The accumulator of
//! one run is the instance of n units and one lane, the batched sampled loop one of N units
//! and W lanes.
//!
//! Lane by lane, [`DeploymentLanes::push`] performs the same operations on every instance, and
//! `DeploymentLanes::lane` hands one lane back as the accumulator of one run, whose `finish`
//! then gives the metrics of one run fed the same samples, bit for bit. A run that stops
//! early takes its lane out with `lane` at that point.

use crate::kernel::dim::Dim;

/// One unit's running sums, per lane.
#[derive(Clone, Copy, Debug)]
pub(super) struct UnitLanes<const W: usize> {
    pub(super) stop: [f64; W],
    pub(super) sat_s: [f64; W],
    pub(super) a_prev: [f64; W],
    pub(super) j2: [f64; W],
    pub(super) j_max: [f64; W],
    pub(super) f2: [f64; W],
}

/// W accumulators of `D` units that receive their samples at the same times.
#[derive(Clone, Debug)]
pub(crate) struct DeploymentLanes<D: Dim, const W: usize> {
    pub(super) n: D,
    pub(super) units: D::Col<UnitLanes<W>>,
    pub(super) t_stop: f64,
    pub(super) dt: f64,
    pub(super) inv_dt: f64,
    pub(super) samples: u64,
    pub(super) any_sat_s: [f64; W],
    pub(super) stop_seen: bool,
    pub(super) t_last: f64,
}

impl<D: Dim, const W: usize> DeploymentLanes<D, W> {
    /// W empty accumulators of `n` units, for a target arrival time `t_stop` = T and the grid
    /// step `dt`.
    pub(crate) fn new(n: D, t_stop: f64, dt: f64) -> Self {
        let z = [0.0; W];
        Self {
            n,
            units: n.col(|_| UnitLanes {
                stop: z,
                sat_s: z,
                a_prev: z,
                j2: z,
                j_max: z,
                f2: z,
            }),
            t_stop,
            dt,
            inv_dt: 1.0 / dt,
            samples: 0,
            any_sat_s: z,
            stop_seen: false,
            t_last: f64::NAN,
        }
    }

    /// The sample at grid time `t` of every lane: position errors, accelerations v̇, applied
    /// forces, and whether each unit's command is saturated over [t, t + dt) (n rows each).
    #[inline(always)]
    pub(crate) fn push(
        &mut self,
        t: f64,
        x_err: &[[f64; W]],
        accel: &[[f64; W]],
        force: &[[f64; W]],
        saturated: &[[bool; W]],
    ) {
        let n = self.n.n();
        let units = &mut self.units.as_mut()[..n];
        let (x_err, accel, force, saturated) =
            (&x_err[..n], &accel[..n], &force[..n], &saturated[..n]);
        // The first sample has no jerk: its "previous" acceleration is itself.
        if self.samples == 0 {
            for (u, a) in units.iter_mut().zip(accel) {
                u.a_prev = *a;
            }
        }
        // Without branches, so that the lanes go through the vector unit together. `j_max`
        // and `sat_s` are never NaN nor −0.0 (they start at +0.0 and take only |j|, which is
        // never −0.0, or grow by dt), so `if |j| > j_max { |j| } else { j_max }` is
        // `j_max.max(|j|)` (also for a NaN j), and adding +0.0 for an unsaturated sample
        // leaves `sat_s` as it is.
        let mut any = [false; W];
        for i in 0..n {
            let u = &mut units[i];
            for l in 0..W {
                let j = (accel[i][l] - u.a_prev[l]) * self.inv_dt;
                u.j2[l] += j * j;
                let aj = j.abs();
                u.j_max[l] = if aj > u.j_max[l] { aj } else { u.j_max[l] };
                u.a_prev[l] = accel[i][l];
                u.f2[l] += force[i][l] * force[i][l];
                let sat = saturated[i][l];
                u.sat_s[l] += if sat { self.dt } else { 0.0 };
                any[l] |= sat;
            }
        }
        if !self.stop_seen && t >= self.t_stop - 0.5 * self.dt {
            for (u, x) in units.iter_mut().zip(x_err) {
                u.stop = *x;
            }
            self.stop_seen = true;
        }
        for l in 0..W {
            self.any_sat_s[l] += if any[l] { self.dt } else { 0.0 };
        }
        self.samples += 1;
        self.t_last = t;
    }
}

#[cfg(test)]
mod tests {
    use super::super::DeploymentAccumulator;
    use super::DeploymentLanes;
    use crate::kernel::dim::Fixed;

    /// Lanes fed different signals (saturation on and off, the stop sample, a run past T)
    /// finish with the metrics of scalar accumulators fed the same samples, bit for bit, also
    /// when one lane is taken out early.
    #[test]
    fn lanes_equal_scalar_bits() {
        const W: usize = 3;
        let (t_stop, dt) = (1.5, 0.01);
        let mut lanes = DeploymentLanes::<Fixed<2>, W>::new(Fixed, t_stop, dt);
        let mut scalar: Vec<DeploymentAccumulator> = (0..W)
            .map(|_| DeploymentAccumulator::new(2, t_stop, dt))
            .collect();
        let mut early = None;
        let g = |k: usize, i: usize, l: usize| ((k * 7 + i * 13 + l * 29) as f64 * 0.173).sin();
        for k in 0..200 {
            let t = k as f64 * dt;
            let x: [[f64; W]; 2] = std::array::from_fn(|i| std::array::from_fn(|l| g(k, i, l)));
            let a: [[f64; W]; 2] =
                std::array::from_fn(|i| std::array::from_fn(|l| 0.5 * g(k, i + 2, l)));
            let f: [[f64; W]; 2] =
                std::array::from_fn(|i| std::array::from_fn(|l| 1e5 * g(k, i + 4, l)));
            let sat: [[bool; W]; 2] =
                std::array::from_fn(|i| std::array::from_fn(|l| g(k, i + 6, l) > 0.3));
            if k == 120 {
                early = Some(lanes.lane(1));
            }
            lanes.push(t, &x, &a, &f, &sat);
            for (l, acc) in scalar.iter_mut().enumerate() {
                if !(l == 1 && k >= 120) {
                    acc.push(
                        t,
                        &[x[0][l], x[1][l]],
                        &[a[0][l], a[1][l]],
                        &[f[0][l], f[1][l]],
                        &[sat[0][l], sat[1][l]],
                    );
                }
            }
        }
        let last = [true, false];
        let x_end = [0.25, -0.5];
        for (l, acc) in scalar.iter().enumerate() {
            let got = if l == 1 {
                early.clone().unwrap()
            } else {
                lanes.lane(l)
            };
            let text = |d: &DeploymentAccumulator| format!("{:?}", d.finish(&last, &x_end));
            assert_eq!(text(&got), text(acc), "lane {l}");
        }
    }
}

//! [`DeploymentAccumulator`] for W runs that sample together (one per SIMD lane),
//! component-major inputs (`x[i][l]` = unit `i` of lane `l`).
//!
//! [`DeploymentLanes::push`] performs, lane by lane, the operations of
//! [`DeploymentAccumulator::push`] in the same order, and [`DeploymentLanes::lane`] hands one
//! lane back as a [`DeploymentAccumulator`], whose `finish` then gives the metrics of a scalar
//! accumulator fed the same samples, bit for bit. A run that stops early takes its lane out
//! with `lane` at that point.

use super::{DeploymentAccumulator, Unit};

/// One unit's running sums, per lane.
#[derive(Clone, Copy, Debug)]
struct UnitLanes<const W: usize> {
    stop: [f64; W],
    sat_s: [f64; W],
    a_prev: [f64; W],
    j2: [f64; W],
    j_max: [f64; W],
    f2: [f64; W],
}

/// W accumulators of `N` units that receive their samples at the same times.
#[derive(Clone, Debug)]
pub(crate) struct DeploymentLanes<const N: usize, const W: usize> {
    units: [UnitLanes<W>; N],
    t_stop: f64,
    dt: f64,
    inv_dt: f64,
    samples: u64,
    any_sat_s: [f64; W],
    stop_seen: bool,
    t_last: f64,
}

impl<const N: usize, const W: usize> DeploymentLanes<N, W> {
    /// W empty accumulators ([`DeploymentAccumulator::new`]).
    pub(crate) fn new(t_stop: f64, dt: f64) -> Self {
        let z = [0.0; W];
        Self {
            units: [UnitLanes {
                stop: z,
                sat_s: z,
                a_prev: z,
                j2: z,
                j_max: z,
                f2: z,
            }; N],
            t_stop,
            dt,
            inv_dt: 1.0 / dt,
            samples: 0,
            any_sat_s: z,
            stop_seen: false,
            t_last: f64::NAN,
        }
    }

    /// [`DeploymentAccumulator::push`] of every lane, all at time `t`; `x_err` has N rows.
    #[inline(always)]
    pub(crate) fn push(
        &mut self,
        t: f64,
        x_err: &[[f64; W]],
        accel: &[[f64; W]; N],
        force: &[[f64; W]; N],
        saturated: &[[bool; W]; N],
    ) {
        // The first sample has no jerk: its "previous" acceleration is itself.
        if self.samples == 0 {
            for (u, a) in self.units.iter_mut().zip(accel) {
                u.a_prev = *a;
            }
        }
        // Without branches, so that the lanes go through the vector unit together. Each form
        // below gives the scalar push's bits: `j_max` and `sat_s` are never NaN nor −0.0 (they
        // start at +0.0 and take only |j|, which is never −0.0, or grow by dt), so
        // `if |j| > j_max { |j| } else { j_max }` is `j_max.max(|j|)` (also for a NaN j), and
        // adding +0.0 instead of skipping the addition leaves them as they are.
        let mut any = [false; W];
        for i in 0..N {
            let u = &mut self.units[i];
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
            for (u, x) in self.units.iter_mut().zip(x_err) {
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

    /// Lane `l` as a scalar accumulator.
    pub(crate) fn lane(&self, l: usize) -> DeploymentAccumulator {
        DeploymentAccumulator {
            units: self
                .units
                .iter()
                .map(|u| Unit {
                    stop: u.stop[l],
                    sat_s: u.sat_s[l],
                    a_prev: u.a_prev[l],
                    j2: u.j2[l],
                    j_max: u.j_max[l],
                    f2: u.f2[l],
                })
                .collect(),
            t_stop: self.t_stop,
            dt: self.dt,
            inv_dt: self.inv_dt,
            samples: self.samples,
            any_sat_s: self.any_sat_s[l],
            stop_seen: self.stop_seen,
            t_last: self.t_last,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::DeploymentAccumulator;
    use super::DeploymentLanes;

    /// Lanes fed different signals (saturation on and off, the stop sample, a run past T)
    /// finish with the metrics of scalar accumulators fed the same samples, bit for bit, also
    /// when one lane is taken out early.
    #[test]
    fn lanes_equal_scalar_bits() {
        const W: usize = 3;
        let (t_stop, dt) = (1.5, 0.01);
        let mut lanes = DeploymentLanes::<2, W>::new(t_stop, dt);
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

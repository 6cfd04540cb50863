//! [`MetricsAccumulator`] for a compile-time unit count, laid out unit-major (one array per
//! running sum or extremum), for the fixed-size loops.
//!
//! [`MetricsAccumulator`] keeps one record per unit, so its update is a chain of scalar
//! operations per unit. Here every sum and extremum is an `[f64; N]`, so that one update runs
//! across units in vector registers. Each unit's running values see the same operations in the
//! same order as in [`MetricsAccumulator::push`] (the units are independent, only their order of
//! processing within a sample changes), so [`MetricsUnits::store`] leaves the accumulator in the
//! state the scalar pushes would have left it in, bit for bit.

use super::{MetricsAccumulator, RecAcc, RecoveryWindow, UnitAcc};

/// The running sums and extrema of `N` units, one array per quantity.
#[derive(Clone, Debug)]
pub(crate) struct MetricsUnits<const N: usize> {
    samples: u64,
    x_sum: [f64; N],
    x_max: [f64; N],
    x_min: [f64; N],
    v_sum: [f64; N],
    v_max: [f64; N],
    v_min: [f64; N],
    e_sum: [f64; N],
    e_max: [f64; N],
    /// Coupler behind unit i; entry N − 1 is computed on a dummy zero deformation and never
    /// read (`store` gives it back the accumulator's own value).
    c_min: [f64; N],
    c_max: [f64; N],
    energy_j: f64,
    last: Option<(f64, f64)>,
    recovery: Option<RecoveryWindow>,
    /// Per unit, then max_i |x̃_i|.
    rec: [RecAcc; N],
    worst: RecAcc,
    rec_seen: bool,
}

impl<const N: usize> MetricsUnits<N> {
    /// The state of `acc` (which must have N units).
    pub(crate) fn load(acc: &MetricsAccumulator) -> Self {
        assert_eq!(
            acc.n, N,
            "MetricsUnits::<N>::load of an accumulator of other size"
        );
        let u = &acc.units;
        let f = |g: fn(&UnitAcc) -> f64| -> [f64; N] { std::array::from_fn(|i| g(&u[i])) };
        Self {
            samples: acc.samples,
            x_sum: f(|u| u.x_sum),
            x_max: f(|u| u.x_max),
            x_min: f(|u| u.x_min),
            v_sum: f(|u| u.v_sum),
            v_max: f(|u| u.v_max),
            v_min: f(|u| u.v_min),
            e_sum: f(|u| u.e_sum),
            e_max: f(|u| u.e_max),
            c_min: f(|u| u.c_min),
            c_max: f(|u| u.c_max),
            energy_j: acc.energy_j,
            last: acc.last,
            recovery: acc.recovery,
            rec: std::array::from_fn(|i| acc.rec[i]),
            worst: acc.rec[N],
            rec_seen: acc.rec_seen,
        }
    }

    /// Writes the state back into `acc` (the one it was loaded from).
    pub(crate) fn store(&self, acc: &mut MetricsAccumulator) {
        assert_eq!(
            acc.n, N,
            "MetricsUnits::<N>::store into an accumulator of other size"
        );
        for (i, u) in acc.units.iter_mut().enumerate() {
            let last = i + 1 == N;
            *u = UnitAcc {
                x_sum: self.x_sum[i],
                x_max: self.x_max[i],
                x_min: self.x_min[i],
                v_sum: self.v_sum[i],
                v_max: self.v_max[i],
                v_min: self.v_min[i],
                e_sum: self.e_sum[i],
                e_max: self.e_max[i],
                c_min: if last { u.c_min } else { self.c_min[i] },
                c_max: if last { u.c_max } else { self.c_max[i] },
            };
        }
        acc.samples = self.samples;
        acc.energy_j = self.energy_j;
        acc.last = self.last;
        acc.rec[..N].copy_from_slice(&self.rec);
        acc.rec[N] = self.worst;
        acc.rec_seen = self.rec_seen;
    }

    /// [`MetricsAccumulator::push`].
    #[inline(always)]
    pub(crate) fn push(
        &mut self,
        t: f64,
        x_err: &[f64; N],
        v_err: &[f64; N],
        e: &[f64; N],
        power_w: f64,
    ) {
        for i in 0..N {
            let x = x_err[i];
            self.x_sum[i] += x.abs();
            self.x_max[i] = self.x_max[i].max(x);
            self.x_min[i] = self.x_min[i].min(x);
        }
        for i in 0..N {
            let v = v_err[i];
            self.v_sum[i] += v.abs();
            self.v_max[i] = self.v_max[i].max(v);
            self.v_min[i] = self.v_min[i].min(v);
        }
        for i in 0..N {
            let a = e[i].abs();
            self.e_sum[i] += a;
            self.e_max[i] = self.e_max[i].max(a);
        }
        for i in 0..N {
            let next = if i + 1 < N { x_err[i + 1] } else { x_err[i] };
            let c = x_err[i] - next;
            self.c_min[i] = self.c_min[i].min(c);
            self.c_max[i] = self.c_max[i].max(c);
        }
        let p = power_w.max(0.0);
        if let Some((t0, p0)) = self.last {
            self.energy_j += 0.5 * (t - t0) * (p0 + p);
        }
        self.last = Some((t, p));
        if let Some(w) = self.recovery
            && w.contains(t)
        {
            self.track_recovery(t, w.band, x_err);
        }
        self.samples += 1;
    }

    /// [`MetricsAccumulator::track_recovery`].
    #[cold]
    #[inline(never)]
    fn track_recovery(&mut self, t: f64, band: f64, x_err: &[f64; N]) {
        self.rec_seen = true;
        let mut worst: f64 = 0.0;
        let step = |r: &mut RecAcc, a: f64| {
            let out = a > band;
            if r.out && !out {
                r.from = t;
            }
            r.out = out;
        };
        for (r, x) in self.rec.iter_mut().zip(x_err) {
            worst = worst.max(x.abs());
            step(r, x.abs());
        }
        step(&mut self.worst, worst);
    }
}

#[cfg(test)]
mod tests {
    use super::super::{MetricsAccumulator, RecoveryWindow};
    use super::MetricsUnits;

    /// Fed the same samples (crossing the recovery band, signed zeros, negative power, a NaN
    /// and ±∞ in the errors), the unit-major form leaves the accumulator as the scalar pushes
    /// do, bit for bit, also when loaded from a non-empty accumulator.
    #[test]
    fn units_equal_scalar_bits() {
        let window = Some(RecoveryWindow {
            t_on: 0.5,
            t_end: 2.0,
            band: 0.01,
        });
        for n_split in [0, 1, 137] {
            let mut scalar = MetricsAccumulator::new(5, window);
            let mut fixed = MetricsAccumulator::new(5, window);
            let mut units = None;
            for k in 0..300 {
                let t = k as f64 * 0.01;
                let g = |i: usize| ((k * 7 + i * 13) as f64 * 0.173).sin();
                let mut x: [f64; 5] = std::array::from_fn(|i| 0.02 * g(i) / (1.0 + t));
                let mut v: [f64; 5] = std::array::from_fn(|i| 0.1 * g(i + 5));
                let e: [f64; 5] = std::array::from_fn(|i| 50.0 * g(i + 10));
                match k {
                    3 => x = [0.0, -0.0, 0.0, -0.0, 0.0],
                    4 => x = [-0.0; 5],
                    5 => v = [-0.0, 0.0, -0.0, f64::NAN, 0.0],
                    6 => v[2] = f64::INFINITY,
                    7 => x[4] = f64::NEG_INFINITY,
                    _ => {}
                }
                let p = 1e5 * g(20);
                if k == n_split {
                    units = Some(MetricsUnits::<5>::load(&fixed));
                }
                match units.as_mut() {
                    Some(u) => u.push(t, &x, &v, &e, p),
                    None => fixed.push(t, &x, &v, &e, p),
                }
                scalar.push(t, &x, &v, &e, p);
            }
            units.unwrap().store(&mut fixed);
            let bits = |m: &crate::Metrics| serde_json::to_string(m).unwrap();
            let (want, got) = (scalar.finish(), fixed.finish());
            assert_eq!(bits(&got), bits(&want), "split at {n_split}");
            assert_eq!(got.energy_kwh.to_bits(), want.energy_kwh.to_bits());
            assert_eq!(
                format!("{scalar:?}"),
                format!("{fixed:?}"),
                "split at {n_split}"
            );
        }
    }
}

//! [`MetricsAccumulator`] for W runs that sample together (one per SIMD lane), component-major
//! inputs (`x[i][l]` = unit `i` of lane `l`).
//!
//! [`MetricsLanes::push`] performs, lane by lane, the operations of
//! [`MetricsAccumulator::push`] in the same order, and [`MetricsLanes::lane`] hands one lane
//! back as a [`MetricsAccumulator`], whose [`finish`](MetricsAccumulator::finish) then gives
//! the metrics of a scalar run fed the same samples, bit for bit. A run that stops early (it
//! diverged) takes its lane out with `lane` at that point; what the batch pushes into that lane
//! afterwards is never read.

use super::{MetricsAccumulator, RecAcc, RecoveryWindow, UnitAcc};

/// Running sums and extrema of one unit, per lane.
#[derive(Clone, Copy, Debug)]
struct UnitLanes<const W: usize> {
    x_sum: [f64; W],
    x_max: [f64; W],
    x_min: [f64; W],
    v_sum: [f64; W],
    v_max: [f64; W],
    v_min: [f64; W],
    e_sum: [f64; W],
    e_max: [f64; W],
    c_min: [f64; W],
    c_max: [f64; W],
}

/// W accumulators of `N` units that receive their samples at the same times.
#[derive(Clone, Debug)]
pub(crate) struct MetricsLanes<const N: usize, const W: usize> {
    samples: u64,
    units: [UnitLanes<W>; N],
    energy_j: [f64; W],
    last: Option<(f64, [f64; W])>,
    recovery: Option<RecoveryWindow>,
    rec_from: [[f64; W]; N],
    rec_out: [[bool; W]; N],
    /// The recovery of max_i |x̃_i|.
    worst_from: [f64; W],
    worst_out: [bool; W],
    rec_seen: bool,
}

impl<const N: usize, const W: usize> MetricsLanes<N, W> {
    /// W empty accumulators ([`MetricsAccumulator::new`]).
    pub(crate) fn new(recovery: Option<RecoveryWindow>) -> Self {
        let u = UnitLanes {
            x_sum: [0.0; W],
            x_max: [f64::NEG_INFINITY; W],
            x_min: [f64::INFINITY; W],
            v_sum: [0.0; W],
            v_max: [f64::NEG_INFINITY; W],
            v_min: [f64::INFINITY; W],
            e_sum: [0.0; W],
            e_max: [0.0; W],
            c_min: [f64::INFINITY; W],
            c_max: [f64::NEG_INFINITY; W],
        };
        Self {
            samples: 0,
            units: [u; N],
            energy_j: [0.0; W],
            last: None,
            recovery,
            rec_from: [[f64::NAN; W]; N],
            rec_out: [[false; W]; N],
            worst_from: [f64::NAN; W],
            worst_out: [false; W],
            rec_seen: false,
        }
    }

    /// [`MetricsAccumulator::push`] of every lane: errors `x_err`, `v_err`, estimation error
    /// `e` (N rows each) and traction power `power_w`, all at time `t`.
    #[inline(always)]
    pub(crate) fn push(
        &mut self,
        t: f64,
        x_err: &[[f64; W]],
        v_err: &[[f64; W]],
        e: &[[f64; W]],
        power_w: &[f64; W],
    ) {
        let (x_err, v_err, e) = (&x_err[..N], &v_err[..N], &e[..N]);
        for i in 0..N {
            let u = &mut self.units[i];
            for l in 0..W {
                let x = x_err[i][l];
                u.x_sum[l] += x.abs();
                u.x_max[l] = u.x_max[l].max(x);
                u.x_min[l] = u.x_min[l].min(x);
                let v = v_err[i][l];
                u.v_sum[l] += v.abs();
                u.v_max[l] = u.v_max[l].max(v);
                u.v_min[l] = u.v_min[l].min(v);
                let a = e[i][l].abs();
                u.e_sum[l] += a;
                u.e_max[l] = u.e_max[l].max(a);
            }
            if i + 1 < N {
                for l in 0..W {
                    let c = x_err[i][l] - x_err[i + 1][l];
                    u.c_min[l] = u.c_min[l].min(c);
                    u.c_max[l] = u.c_max[l].max(c);
                }
            }
        }
        let mut p = [0.0; W];
        for l in 0..W {
            p[l] = power_w[l].max(0.0);
        }
        if let Some((t0, p0)) = self.last {
            for l in 0..W {
                self.energy_j[l] += 0.5 * (t - t0) * (p0[l] + p[l]);
            }
        }
        self.last = Some((t, p));
        if let Some(w) = self.recovery
            && w.contains(t)
        {
            self.track_recovery(t, w.band, x_err);
        }
        self.samples += 1;
    }

    #[inline(always)]
    fn track_recovery(&mut self, t: f64, band: f64, x_err: &[[f64; W]]) {
        self.rec_seen = true;
        let mut worst = [0.0f64; W];
        for i in 0..N {
            for l in 0..W {
                let a = x_err[i][l].abs();
                worst[l] = worst[l].max(a);
                let out = a > band;
                if self.rec_out[i][l] && !out {
                    self.rec_from[i][l] = t;
                }
                self.rec_out[i][l] = out;
            }
        }
        for l in 0..W {
            let out = worst[l] > band;
            if self.worst_out[l] && !out {
                self.worst_from[l] = t;
            }
            self.worst_out[l] = out;
        }
    }

    /// Lane `l` as a scalar accumulator (for [`MetricsAccumulator::finish`]).
    pub(crate) fn lane(&self, l: usize) -> MetricsAccumulator {
        let units = self
            .units
            .iter()
            .map(|u| UnitAcc {
                x_sum: u.x_sum[l],
                x_max: u.x_max[l],
                x_min: u.x_min[l],
                v_sum: u.v_sum[l],
                v_max: u.v_max[l],
                v_min: u.v_min[l],
                e_sum: u.e_sum[l],
                e_max: u.e_max[l],
                c_min: u.c_min[l],
                c_max: u.c_max[l],
            })
            .collect();
        let rec = (0..N)
            .map(|i| RecAcc {
                from: self.rec_from[i][l],
                out: self.rec_out[i][l],
            })
            .chain([RecAcc {
                from: self.worst_from[l],
                out: self.worst_out[l],
            }])
            .collect();
        MetricsAccumulator {
            n: N,
            samples: self.samples,
            units,
            energy_j: self.energy_j[l],
            last: self.last.map(|(t, p)| (t, p[l])),
            recovery: self.recovery,
            rec,
            rec_seen: self.rec_seen,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{MetricsAccumulator, RecoveryWindow};
    use super::MetricsLanes;

    /// Lanes fed different signals (crossing the recovery band, negative power) finish with the
    /// metrics of scalar accumulators fed the same samples, bit for bit, also when one lane is
    /// taken out halfway.
    #[test]
    fn lanes_equal_scalar_bits() {
        const W: usize = 3;
        let window = Some(RecoveryWindow {
            t_on: 0.5,
            t_end: 2.0,
            band: 0.01,
        });
        let mut lanes = MetricsLanes::<3, W>::new(window);
        let mut scalar: Vec<MetricsAccumulator> =
            (0..W).map(|_| MetricsAccumulator::new(3, window)).collect();
        let mut early = None;
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let g = |i: usize, l: usize| ((k * 7 + i * 13 + l * 29) as f64 * 0.173).sin();
            let x: [[f64; W]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|l| 0.02 * g(i, l) / (1.0 + t)));
            let v: [[f64; W]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|l| 0.1 * g(i + 3, l)));
            let e: [[f64; W]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|l| 50.0 * g(i + 6, l)));
            let p: [f64; W] = std::array::from_fn(|l| 1e5 * g(9, l));
            if k == 150 {
                early = Some(lanes.lane(1).finish());
            }
            lanes.push(t, &x, &v, &e, &p);
            for (l, acc) in scalar.iter_mut().enumerate() {
                let col = |a: &[[f64; W]; 3]| -> [f64; 3] { std::array::from_fn(|i| a[i][l]) };
                if !(l == 1 && k >= 150) {
                    acc.push(t, &col(&x), &col(&v), &col(&e), p[l]);
                }
            }
        }
        let bits = |m: &crate::Metrics| serde_json::to_string(m).unwrap();
        for (l, acc) in scalar.iter().enumerate() {
            let want = acc.finish();
            let got = if l == 1 {
                early.clone().unwrap()
            } else {
                lanes.lane(l).finish()
            };
            assert_eq!(bits(&got), bits(&want), "lane {l}");
            assert_eq!(got.energy_kwh.to_bits(), want.energy_kwh.to_bits());
            assert_eq!(got.position_m.mae.to_bits(), want.position_m.mae.to_bits());
        }
    }
}

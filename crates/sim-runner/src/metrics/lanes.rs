//! The accumulation of [`MetricsAccumulator`](super::MetricsAccumulator), written once for any
//! unit count `D` ([`Fixed`] N or [`Dyn`] n) and `W` runs that sample together (one per SIMD
//! lane; W = 1 for a single run). The accumulator of one run is the instance of n units and
//! one lane, every fixed-size loop one of N units and W lanes.
//!
//! Laid out unit-major: every running sum or extremum is a column over the units of lane
//! arrays (`x_sum[i][l]`, unit `i` of lane `l`), so that one update runs across units and lanes
//! in vector registers. Inputs are component-major (`x[i][l]`); [`as_lanes`] views a single
//! run's `[f64; N]` as one lane.
//!
//! Lane by lane and unit by unit, [`MetricsLanes::push`] performs the same operations on every
//! instance (the units are independent, only their order of processing within a sample is
//! not the sample order), so [`MetricsLanes::to`] hands back, for any lane, the accumulator of
//! one run fed that lane's samples, bit for bit. A run that stops early (it diverged) takes
//! its lane out with `to` at that point; what the batch pushes into that lane afterwards is
//! never read.

use crate::kernel::dim::Dim;
use crate::kernel::each_lane;
#[cfg(doc)]
use crate::kernel::{as_lanes, dim::Dyn, dim::Fixed};

/// Where and how the recovery time is measured.
///
/// The window is [t_on, t_end]: t_on is the disturbance onset and t_end the next breakpoint of
/// the disturbance after it (e.g. the paper sine's t_off) or the end of the run. The recovery
/// time is t_rec − t_on, where t_rec is the first sample time in the window from which the
/// error stays within ±`band` for every later sample of the window. It is 0 when the error
/// never leaves the band in the window, and None when it is still outside at the window's last
/// sample (or the run has no onset).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecoveryWindow {
    /// Disturbance onset \[s\].
    pub t_on: f64,
    /// End of the window \[s\].
    pub t_end: f64,
    /// Band half-width \[m\].
    pub band: f64,
}

impl RecoveryWindow {
    /// Whether the sample at `t` lies in the window [t_on, t_end].
    #[inline(always)]
    pub fn contains(&self, t: f64) -> bool {
        t >= self.t_on && t <= self.t_end
    }
}

/// Recovery tracking of one signal: the sample after its last exceedance in the window
/// (NaN: never exceeded) and whether the latest window sample was outside the band.
#[derive(Clone, Copy, Debug)]
pub(super) struct RecAcc {
    pub(super) from: f64,
    pub(super) out: bool,
}

/// W accumulators of `D` units that receive their samples at the same times.
#[derive(Clone, Debug)]
pub(crate) struct MetricsLanes<D: Dim, const W: usize> {
    pub(super) n: D,
    pub(super) samples: u64,
    pub(super) x_sum: D::Col<[f64; W]>,
    pub(super) x_max: D::Col<[f64; W]>,
    pub(super) x_min: D::Col<[f64; W]>,
    pub(super) v_sum: D::Col<[f64; W]>,
    pub(super) v_max: D::Col<[f64; W]>,
    pub(super) v_min: D::Col<[f64; W]>,
    pub(super) e_sum: D::Col<[f64; W]>,
    pub(super) e_max: D::Col<[f64; W]>,
    /// Coupler behind unit i; entry n − 1 is computed on a dummy zero deformation and never
    /// read.
    pub(super) c_min: D::Col<[f64; W]>,
    pub(super) c_max: D::Col<[f64; W]>,
    pub(super) energy_j: [f64; W],
    pub(super) last: Option<(f64, [f64; W])>,
    pub(super) recovery: Option<RecoveryWindow>,
    /// Per unit, then (`worst`) max_i |x̃_i|.
    pub(super) rec: D::Col<[RecAcc; W]>,
    pub(super) worst: [RecAcc; W],
    pub(super) rec_seen: bool,
}

impl<D: Dim, const W: usize> MetricsLanes<D, W> {
    /// W empty accumulators of `n` units.
    pub(crate) fn new(n: D, recovery: Option<RecoveryWindow>) -> Self {
        let fresh = RecAcc {
            from: f64::NAN,
            out: false,
        };
        let col = |v: f64| n.col(|_| [v; W]);
        Self {
            n,
            samples: 0,
            x_sum: col(0.0),
            x_max: col(f64::NEG_INFINITY),
            x_min: col(f64::INFINITY),
            v_sum: col(0.0),
            v_max: col(f64::NEG_INFINITY),
            v_min: col(f64::INFINITY),
            e_sum: col(0.0),
            e_max: col(0.0),
            c_min: col(f64::INFINITY),
            c_max: col(f64::NEG_INFINITY),
            energy_j: [0.0; W],
            last: None,
            recovery,
            rec: n.col(|_| [fresh; W]),
            worst: [fresh; W],
            rec_seen: false,
        }
    }

    /// Adds every lane's sample at time `t` (times must increase): errors `x_err` = x̃,
    /// `v_err` = ṽ, estimation error `e` = d̂ − d (n rows each) and traction power
    /// `power_w` = Σ ρ_i u_i v_i.
    #[inline(always)]
    pub(crate) fn push(
        &mut self,
        t: f64,
        x_err: &[[f64; W]],
        v_err: &[[f64; W]],
        e: &[[f64; W]],
        power_w: &[f64; W],
    ) {
        let n = self.n.n();
        let (x_err, v_err, e) = (&x_err[..n], &v_err[..n], &e[..n]);
        let (x_sum, x_max, x_min) = (
            &mut self.x_sum.as_mut()[..n],
            &mut self.x_max.as_mut()[..n],
            &mut self.x_min.as_mut()[..n],
        );
        for i in 0..n {
            each_lane::<W>(|l| {
                let x = x_err[i][l];
                x_sum[i][l] += x.abs();
                x_max[i][l] = x_max[i][l].max(x);
                x_min[i][l] = x_min[i][l].min(x);
            });
        }
        let (v_sum, v_max, v_min) = (
            &mut self.v_sum.as_mut()[..n],
            &mut self.v_max.as_mut()[..n],
            &mut self.v_min.as_mut()[..n],
        );
        for i in 0..n {
            each_lane::<W>(|l| {
                let v = v_err[i][l];
                v_sum[i][l] += v.abs();
                v_max[i][l] = v_max[i][l].max(v);
                v_min[i][l] = v_min[i][l].min(v);
            });
        }
        let (e_sum, e_max) = (&mut self.e_sum.as_mut()[..n], &mut self.e_max.as_mut()[..n]);
        for i in 0..n {
            each_lane::<W>(|l| {
                let a = e[i][l].abs();
                e_sum[i][l] += a;
                e_max[i][l] = e_max[i][l].max(a);
            });
        }
        let (c_min, c_max) = (&mut self.c_min.as_mut()[..n], &mut self.c_max.as_mut()[..n]);
        for i in 0..n {
            let next = if i + 1 < n { x_err[i + 1] } else { x_err[i] };
            each_lane::<W>(|l| {
                let c = x_err[i][l] - next[l];
                c_min[i][l] = c_min[i][l].min(c);
                c_max[i][l] = c_max[i][l].max(c);
            });
        }
        let mut p = [0.0; W];
        each_lane::<W>(|l| {
            p[l] = power_w[l].max(0.0);
        });
        if let Some((t0, p0)) = self.last {
            each_lane::<W>(|l| {
                self.energy_j[l] += 0.5 * (t - t0) * (p0[l] + p[l]);
            });
        }
        self.last = Some((t, p));
        if let Some(w) = self.recovery
            && w.contains(t)
        {
            self.track_recovery(t, w.band, x_err);
        }
        self.samples += 1;
    }

    #[cold]
    #[inline(never)]
    fn track_recovery(&mut self, t: f64, band: f64, x_err: &[[f64; W]]) {
        self.rec_seen = true;
        let step = |r: &mut RecAcc, a: f64| {
            let out = a > band;
            if r.out && !out {
                r.from = t;
            }
            r.out = out;
        };
        let mut worst = [0.0f64; W];
        for (rec, x) in self.rec.as_mut().iter_mut().zip(x_err) {
            each_lane::<W>(|l| {
                worst[l] = worst[l].max(x[l].abs());
                step(&mut rec[l], x[l].abs());
            });
        }
        each_lane::<W>(|l| {
            step(&mut self.worst[l], worst[l]);
        });
    }

    /// Lane `l` as the accumulator of one run, with its units stored as `to` says (which
    /// must be as many).
    pub(crate) fn to<E: Dim>(&self, l: usize, to: E) -> MetricsLanes<E, 1> {
        assert_eq!(to.n(), self.n.n(), "MetricsLanes::to another unit count");
        let col = |c: &D::Col<[f64; W]>| to.col(|i| [c.as_ref()[i][l]]);
        MetricsLanes {
            n: to,
            samples: self.samples,
            x_sum: col(&self.x_sum),
            x_max: col(&self.x_max),
            x_min: col(&self.x_min),
            v_sum: col(&self.v_sum),
            v_max: col(&self.v_max),
            v_min: col(&self.v_min),
            e_sum: col(&self.e_sum),
            e_max: col(&self.e_max),
            c_min: col(&self.c_min),
            c_max: col(&self.c_max),
            energy_j: [self.energy_j[l]],
            last: self.last.map(|(t, p)| (t, [p[l]])),
            recovery: self.recovery,
            rec: to.col(|i| [self.rec.as_ref()[i][l]]),
            worst: [self.worst[l]],
            rec_seen: self.rec_seen,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{MetricsAccumulator, RecoveryWindow};
    use super::MetricsLanes;
    use crate::kernel::as_lanes;
    use crate::kernel::dim::{Dyn, Fixed};

    const WINDOW: Option<RecoveryWindow> = Some(RecoveryWindow {
        t_on: 0.5,
        t_end: 2.0,
        band: 0.01,
    });

    /// One lane fed the same samples (crossing the recovery band, signed zeros, negative
    /// power, a NaN and ±∞ in the errors) leaves the accumulator as the scalar pushes do, bit
    /// for bit, also when loaded from a non-empty accumulator.
    #[test]
    fn one_lane_equals_scalar_bits() {
        for n_split in [0, 1, 137] {
            let mut scalar = MetricsAccumulator::new(5, WINDOW);
            let mut fixed = MetricsAccumulator::new(5, WINDOW);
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
                    units = Some(fixed.0.to(0, Fixed::<5>));
                }
                match units.as_mut() {
                    Some(u) => u.push(t, as_lanes(&x), as_lanes(&v), as_lanes(&e), &[p]),
                    None => fixed.push(t, &x, &v, &e, p),
                }
                scalar.push(t, &x, &v, &e, p);
            }
            fixed.0 = units.unwrap().to(0, Dyn(5));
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

    /// Lanes fed different signals (crossing the recovery band, negative power) finish with the
    /// metrics of scalar accumulators fed the same samples, bit for bit, also when one lane is
    /// taken out halfway; each lane's accumulator is the scalar one.
    #[test]
    fn lanes_equal_scalar_bits() {
        const W: usize = 3;
        let mut lanes = MetricsLanes::<Fixed<3>, W>::new(Fixed, WINDOW);
        let mut scalar: Vec<MetricsAccumulator> =
            (0..W).map(|_| MetricsAccumulator::new(3, WINDOW)).collect();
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
                early = Some(lanes.lane(1));
            }
            lanes.push(t, &x, &v, &e, &p);
            for (l, acc) in scalar.iter_mut().enumerate() {
                let col = |a: &[[f64; W]; 3]| -> [f64; 3] { std::array::from_fn(|i| a[i][l]) };
                if !(l == 1 && k >= 150) {
                    acc.push(t, &col(&x), &col(&v), &col(&e), p[l]);
                }
            }
        }
        for (l, want) in scalar.iter().enumerate() {
            let got = if l == 1 {
                early.clone().unwrap()
            } else {
                lanes.lane(l)
            };
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "lane {l}");
        }
    }
}

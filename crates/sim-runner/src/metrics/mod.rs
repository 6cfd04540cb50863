//! What a run records as it goes: the streaming metrics of docs/closed-loop.md#metrics,
//! overall and per unit, the deployment metrics ([`deployment`]) and the traces ([`trace`]).
//!
//! Every metric is computed on the samples pushed to a [`MetricsAccumulator`], which the
//! simulator feeds at the grid t_k = k·dt, k = 0..N (t_N = T). Nothing is stored per sample.
//!
//! Definitions (x̃, ṽ of docs/model.md#errors; e = d̂ − d with d the truth of docs/closed-loop.md#true-disturbance):
//! - `position_m` / `speed_mps`: MPE = max, MNE = min, MAE = mean |·| over all units and samples.
//! - `coupler_m`: min and max of the coupler deformation x_i − x_{i+1} − S = x̃_i − x̃_{i+1}
//!   over all couplers and samples (a single unit has no coupler: both are reported as 0).
//! - `estimation_n`: mean |e| and max |e| \[N\].
//! - `energy_kwh`: traction energy ∫ max(Σ ρ_i u_i v_i, 0) dt by the trapezoidal rule on the
//!   samples (p⁺ = max(p, 0) is sampled, then integrated), divided by 3.6·10⁶ J/kWh.
//! - `recovery_time_s`: see [`RecoveryWindow`].
//!
//! A run that diverges reports the metrics of the samples taken before the first non-finite
//! value (the divergence time itself is in `RunOutcome::diverged_at_s`).

pub mod deployment;
pub(crate) mod lanes;
pub mod trace;

use crate::kernel::dim::{Dim, Dyn};
use lanes::MetricsLanes;
use serde::{Deserialize, Serialize};

pub use deployment::{ATO_TOLERANCE_M, Deployment, DeploymentAccumulator, JerkStats};
pub use lanes::RecoveryWindow;

/// MPE, MNE and MAE of an error signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Maximum (most positive) error.
    pub mpe: f64,
    /// Minimum (most negative) error.
    pub mne: f64,
    /// Mean absolute error.
    pub mae: f64,
}

/// Minimum and maximum of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

/// Estimation-error statistics |e| = |d̂ − d| \[N\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimationStats {
    /// Mean |e|.
    pub mae: f64,
    /// Max |e|.
    pub max_abs: f64,
}

/// Metrics of one unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitMetrics {
    /// x̃_i statistics \[m\].
    pub position_m: ErrorStats,
    /// ṽ_i statistics \[m/s\].
    pub speed_mps: ErrorStats,
    /// e_i statistics \[N\].
    pub estimation_n: EstimationStats,
    /// Deformation of the coupler behind this unit (x_i − x_{i+1} − S) \[m\]; None for the last unit.
    pub coupler_m: Option<Range>,
    /// Recovery time of x̃_i alone (see [`RecoveryWindow`]) \[s\].
    pub recovery_time_s: Option<f64>,
    /// Stopping error, saturation, jerk and effort of this unit (runs with a controller,
    /// sensors or actuators block only; see [`deployment`]).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub deployment: Option<Deployment>,
}

/// Metrics of one run (the per-strategy object of report.json, docs/report.md#report-json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// x̃ statistics over all units \[m\].
    pub position_m: ErrorStats,
    /// ṽ statistics over all units \[m/s\].
    pub speed_mps: ErrorStats,
    /// Coupler deformation range over all couplers \[m\].
    pub coupler_m: Range,
    /// Estimation error statistics over all units \[N\].
    pub estimation_n: EstimationStats,
    /// Traction energy \[kWh\].
    pub energy_kwh: f64,
    /// Recovery time after the disturbance onset, on max_i |x̃_i| (see [`RecoveryWindow`]) \[s\].
    pub recovery_time_s: Option<f64>,
    /// Number of samples the metrics are computed on.
    pub samples: u64,
    /// Per-unit metrics, unit 1 first.
    pub per_unit: Vec<UnitMetrics>,
    /// Stopping error, saturation, jerk and effort (runs with a controller, sensors or
    /// actuators block only; see [`deployment`]).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub deployment: Option<Deployment>,
}

/// Streaming accumulator of [`Metrics`]: O(n) work per sample, no allocation after `new`.
///
/// The one-run, n-unit instance of the accumulation every loop shares (`lanes.rs`).
#[derive(Clone, Debug)]
pub struct MetricsAccumulator(pub(crate) MetricsLanes<Dyn, 1>);

impl MetricsAccumulator {
    /// An empty accumulator for `n` units.
    pub fn new(n: usize, recovery: Option<RecoveryWindow>) -> Self {
        Self(MetricsLanes::new(Dyn(n), recovery))
    }

    /// Adds the sample at time `t` (times must increase): errors `x_err` = x̃, `v_err` = ṽ,
    /// estimation error `e` = d̂ − d (each of length n) and traction power `power_w` = Σ ρ_i u_i v_i.
    #[inline]
    pub fn push(&mut self, t: f64, x_err: &[f64], v_err: &[f64], e: &[f64], power_w: f64) {
        let one = <[f64]>::as_chunks::<1>;
        self.0
            .push(t, one(x_err).0, one(v_err).0, one(e).0, &[power_w]);
    }

    /// Number of samples pushed so far.
    pub fn samples(&self) -> u64 {
        self.0.samples
    }

    /// Recovery time of unit `i`, or for `None` of max_i |x̃_i|.
    fn recovery_of(&self, i: Option<usize>) -> Option<f64> {
        let m = &self.0;
        let w = m.recovery?;
        let r = i.map_or(m.worst[0], |i| m.rec[i][0]);
        if !m.rec_seen || r.out {
            return None;
        }
        Some(if r.from.is_nan() {
            0.0
        } else {
            r.from - w.t_on
        })
    }

    /// The metrics of the samples pushed so far (NaN statistics when there are none).
    pub fn finish(&self) -> Metrics {
        let m = &self.0;
        let n = m.n.0;
        let s = m.samples as f64;
        let stats = |sum: f64, max: f64, min: f64, count: f64| ErrorStats {
            mpe: max,
            mne: min,
            mae: sum / count,
        };
        let per_unit: Vec<UnitMetrics> = (0..n)
            .map(|i| UnitMetrics {
                position_m: stats(m.x_sum[i][0], m.x_max[i][0], m.x_min[i][0], s),
                speed_mps: stats(m.v_sum[i][0], m.v_max[i][0], m.v_min[i][0], s),
                estimation_n: EstimationStats {
                    mae: m.e_sum[i][0] / s,
                    max_abs: m.e_max[i][0],
                },
                coupler_m: (i + 1 < n).then_some(Range {
                    min: m.c_min[i][0],
                    max: m.c_max[i][0],
                }),
                recovery_time_s: self.recovery_of(Some(i)),
                deployment: None,
            })
            .collect();
        let total = s * n as f64;
        let max = |c: &[[f64; 1]], init: f64| c.iter().map(|v| v[0]).fold(init, f64::max);
        let min = |c: &[[f64; 1]]| c.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min);
        let sum = |c: &[[f64; 1]]| c.iter().map(|v| v[0]).sum::<f64>();
        let couplers = ..n.saturating_sub(1);
        let coupler_m = if n > 1 {
            Range {
                min: min(&m.c_min[couplers]),
                max: max(&m.c_max[couplers], f64::NEG_INFINITY),
            }
        } else {
            Range { min: 0.0, max: 0.0 }
        };
        Metrics {
            position_m: stats(
                sum(&m.x_sum),
                max(&m.x_max, f64::NEG_INFINITY),
                min(&m.x_min),
                total,
            ),
            speed_mps: stats(
                sum(&m.v_sum),
                max(&m.v_max, f64::NEG_INFINITY),
                min(&m.v_min),
                total,
            ),
            coupler_m,
            estimation_n: EstimationStats {
                mae: sum(&m.e_sum) / total,
                max_abs: max(&m.e_max, 0.0),
            },
            energy_kwh: m.energy_j[0] / 3.6e6,
            recovery_time_s: self.recovery_of(None),
            samples: m.samples,
            per_unit,
            deployment: None,
        }
    }
}

impl<D: Dim, const W: usize> MetricsLanes<D, W> {
    /// Lane `l` as a [`MetricsAccumulator`] (for [`MetricsAccumulator::finish`]).
    pub(crate) fn lane(&self, l: usize) -> MetricsAccumulator {
        MetricsAccumulator(self.to(l, Dyn(self.n.n())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_two_units() {
        let mut m = MetricsAccumulator::new(2, None);
        // t, x̃, ṽ, e, power
        m.push(0.0, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0], 0.0);
        m.push(1.0, &[0.1, -0.2], &[0.01, 0.02], &[10.0, -30.0], 3.6e6);
        m.push(2.0, &[-0.3, 0.1], &[-0.04, 0.0], &[-20.0, 0.0], -1.0);
        let r = m.finish();
        assert_eq!(r.samples, 3);
        assert_eq!(r.position_m.mpe, 0.1);
        assert_eq!(r.position_m.mne, -0.3);
        assert!((r.position_m.mae - (0.1 + 0.2 + 0.3 + 0.1) / 6.0).abs() < 1e-15);
        assert_eq!(r.speed_mps.mpe, 0.02);
        assert_eq!(r.speed_mps.mne, -0.04);
        assert!((r.speed_mps.mae - 0.07 / 6.0).abs() < 1e-15);
        // Coupler x̃1 − x̃2: 0, 0.3, −0.4.
        assert!((r.coupler_m.max - 0.3).abs() < 1e-15);
        assert!((r.coupler_m.min + 0.4).abs() < 1e-15);
        assert_eq!(r.estimation_n.max_abs, 30.0);
        assert!((r.estimation_n.mae - 60.0 / 6.0).abs() < 1e-12);
        // Trapezoid of p⁺ = 0, 3.6e6, 0 over unit steps: 3.6e6 J = 1 kWh.
        assert!((r.energy_kwh - 1.0).abs() < 1e-15);
        assert_eq!(r.per_unit[0].position_m.mpe, 0.1);
        assert_eq!(r.per_unit[1].position_m.mne, -0.2);
        assert!((r.per_unit[1].estimation_n.mae - 10.0).abs() < 1e-12);
        assert!(r.per_unit[1].coupler_m.is_none());
        assert_eq!(r.recovery_time_s, None);
    }

    #[test]
    fn recovery_time_definition() {
        let w = RecoveryWindow {
            t_on: 1.0,
            t_end: 5.0,
            band: 0.5,
        };
        let mut m = MetricsAccumulator::new(1, Some(w));
        // Outside the band before the window does not count; inside the window the error
        // leaves the band at t = 2 and 3 and is back from t = 4 on.
        for (t, x) in [
            (0.0, 9.0),
            (1.0, 0.1),
            (2.0, 1.0),
            (3.0, -0.6),
            (4.0, 0.2),
            (5.0, 0.4),
            (6.0, 3.0),
        ] {
            m.push(t, &[x], &[0.0], &[0.0], 0.0);
        }
        let r = m.finish();
        assert_eq!(r.recovery_time_s, Some(3.0));
        assert_eq!(r.per_unit[0].recovery_time_s, Some(3.0));
        assert_eq!(r.coupler_m, Range { min: 0.0, max: 0.0 });

        // Never leaves the band → 0; still outside at the window's end → None.
        let mut a = MetricsAccumulator::new(1, Some(w));
        let mut b = MetricsAccumulator::new(1, Some(w));
        for t in 0..7 {
            a.push(t as f64, &[0.1], &[0.0], &[0.0], 0.0);
            b.push(
                t as f64,
                &[if t >= 4 { 1.0 } else { 0.0 }],
                &[0.0],
                &[0.0],
                0.0,
            );
        }
        assert_eq!(a.finish().recovery_time_s, Some(0.0));
        assert_eq!(b.finish().recovery_time_s, None);
    }

    #[test]
    fn recovery_uses_worst_unit_overall() {
        let w = RecoveryWindow {
            t_on: 0.0,
            t_end: 10.0,
            band: 1.0,
        };
        let mut m = MetricsAccumulator::new(2, Some(w));
        m.push(0.0, &[2.0, 0.0], &[0.0; 2], &[0.0; 2], 0.0);
        m.push(1.0, &[0.0, 2.0], &[0.0; 2], &[0.0; 2], 0.0);
        m.push(2.0, &[0.0, 0.0], &[0.0; 2], &[0.0; 2], 0.0);
        let r = m.finish();
        assert_eq!(r.per_unit[0].recovery_time_s, Some(1.0));
        assert_eq!(r.per_unit[1].recovery_time_s, Some(2.0));
        assert_eq!(r.recovery_time_s, Some(2.0));
    }

    #[test]
    fn serde_names_of_spec_10() {
        let mut m = MetricsAccumulator::new(2, None);
        m.push(0.0, &[0.0; 2], &[0.0; 2], &[0.0; 2], 0.0);
        let v = serde_json::to_value(m.finish()).unwrap();
        for k in [
            "position_m",
            "speed_mps",
            "coupler_m",
            "estimation_n",
            "energy_kwh",
            "per_unit",
        ] {
            assert!(v.get(k).is_some(), "{k}");
        }
        assert!(v["position_m"].get("mpe").is_some());
        assert!(v["estimation_n"].get("max_abs").is_some());
        let back: Metrics = serde_json::from_value(v).unwrap();
        assert_eq!(back.samples, 1);
    }
}

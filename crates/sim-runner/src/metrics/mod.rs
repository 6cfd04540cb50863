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

use serde::{Deserialize, Serialize};

pub use deployment::{ATO_TOLERANCE_M, Deployment, DeploymentAccumulator, JerkStats};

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

/// Per-unit running sums and extrema (array of structs: one bounds check per unit and sample).
#[derive(Clone, Copy, Debug)]
struct UnitAcc {
    x_sum: f64,
    x_max: f64,
    x_min: f64,
    v_sum: f64,
    v_max: f64,
    v_min: f64,
    e_sum: f64,
    e_max: f64,
    /// Coupler behind this unit (unused for the last unit).
    c_min: f64,
    c_max: f64,
}

/// Recovery tracking of one signal: the sample after its last exceedance in the window
/// (NaN: never exceeded) and whether the latest window sample was outside the band.
#[derive(Clone, Copy, Debug)]
struct RecAcc {
    from: f64,
    out: bool,
}

/// Streaming accumulator of [`Metrics`]: O(n) work per sample, no allocation after `new`.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    n: usize,
    samples: u64,
    units: Vec<UnitAcc>,
    energy_j: f64,
    last: Option<(f64, f64)>,
    recovery: Option<RecoveryWindow>,
    /// Per unit, then (index n) for max_i |x̃_i|.
    rec: Vec<RecAcc>,
    rec_seen: bool,
}

impl MetricsAccumulator {
    /// An empty accumulator for `n` units.
    pub fn new(n: usize, recovery: Option<RecoveryWindow>) -> Self {
        let u = UnitAcc {
            x_sum: 0.0,
            x_max: f64::NEG_INFINITY,
            x_min: f64::INFINITY,
            v_sum: 0.0,
            v_max: f64::NEG_INFINITY,
            v_min: f64::INFINITY,
            e_sum: 0.0,
            e_max: 0.0,
            c_min: f64::INFINITY,
            c_max: f64::NEG_INFINITY,
        };
        Self {
            n,
            samples: 0,
            units: vec![u; n],
            energy_j: 0.0,
            last: None,
            recovery,
            rec: vec![
                RecAcc {
                    from: f64::NAN,
                    out: false
                };
                n + 1
            ],
            rec_seen: false,
        }
    }

    /// Adds the sample at time `t` (times must increase): errors `x_err` = x̃, `v_err` = ṽ,
    /// estimation error `e` = d̂ − d (each of length n) and traction power `power_w` = Σ ρ_i u_i v_i.
    #[inline]
    pub fn push(&mut self, t: f64, x_err: &[f64], v_err: &[f64], e: &[f64], power_w: f64) {
        let n = self.n;
        let (x_err, v_err, e) = (&x_err[..n], &v_err[..n], &e[..n]);
        let units = &mut self.units[..n];
        for i in 0..n {
            let u = &mut units[i];
            let x = x_err[i];
            u.x_sum += x.abs();
            u.x_max = u.x_max.max(x);
            u.x_min = u.x_min.min(x);
            let v = v_err[i];
            u.v_sum += v.abs();
            u.v_max = u.v_max.max(v);
            u.v_min = u.v_min.min(v);
            let a = e[i].abs();
            u.e_sum += a;
            u.e_max = u.e_max.max(a);
            if i + 1 < n {
                let c = x - x_err[i + 1];
                u.c_min = u.c_min.min(c);
                u.c_max = u.c_max.max(c);
            }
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

    #[cold]
    #[inline(never)]
    fn track_recovery(&mut self, t: f64, band: f64, x_err: &[f64]) {
        self.rec_seen = true;
        let mut worst: f64 = 0.0;
        for (i, r) in self.rec.iter_mut().enumerate() {
            let a = match x_err.get(i) {
                Some(x) => {
                    worst = worst.max(x.abs());
                    x.abs()
                }
                None => worst,
            };
            let out = a > band;
            if r.out && !out {
                r.from = t;
            }
            r.out = out;
        }
    }

    /// Number of samples pushed so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    fn recovery_of(&self, i: usize) -> Option<f64> {
        let w = self.recovery?;
        let r = self.rec[i];
        if !self.rec_seen || r.out {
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
        let n = self.n;
        let s = self.samples as f64;
        let stats = |sum: f64, max: f64, min: f64, count: f64| ErrorStats {
            mpe: max,
            mne: min,
            mae: sum / count,
        };
        let per_unit: Vec<UnitMetrics> = self
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| UnitMetrics {
                position_m: stats(u.x_sum, u.x_max, u.x_min, s),
                speed_mps: stats(u.v_sum, u.v_max, u.v_min, s),
                estimation_n: EstimationStats {
                    mae: u.e_sum / s,
                    max_abs: u.e_max,
                },
                coupler_m: (i + 1 < n).then_some(Range {
                    min: u.c_min,
                    max: u.c_max,
                }),
                recovery_time_s: self.recovery_of(i),
                deployment: None,
            })
            .collect();
        let total = s * n as f64;
        let u = &self.units;
        let max = |f: fn(&UnitAcc) -> f64, init: f64| u.iter().map(f).fold(init, f64::max);
        let min = |f: fn(&UnitAcc) -> f64| u.iter().map(f).fold(f64::INFINITY, f64::min);
        let sum = |f: fn(&UnitAcc) -> f64| u.iter().map(f).sum::<f64>();
        let couplers = &u[..n.saturating_sub(1)];
        let coupler_m = if n > 1 {
            Range {
                min: couplers
                    .iter()
                    .map(|c| c.c_min)
                    .fold(f64::INFINITY, f64::min),
                max: couplers
                    .iter()
                    .map(|c| c.c_max)
                    .fold(f64::NEG_INFINITY, f64::max),
            }
        } else {
            Range { min: 0.0, max: 0.0 }
        };
        Metrics {
            position_m: stats(
                sum(|u| u.x_sum),
                max(|u| u.x_max, f64::NEG_INFINITY),
                min(|u| u.x_min),
                total,
            ),
            speed_mps: stats(
                sum(|u| u.v_sum),
                max(|u| u.v_max, f64::NEG_INFINITY),
                min(|u| u.v_min),
                total,
            ),
            coupler_m,
            estimation_n: EstimationStats {
                mae: sum(|u| u.e_sum) / total,
                max_abs: max(|u| u.e_max, 0.0),
            },
            energy_kwh: self.energy_j / 3.6e6,
            recovery_time_s: self.recovery_of(n),
            samples: self.samples,
            per_unit,
            deployment: None,
        }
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

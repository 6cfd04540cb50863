//! Metrics of a deployed controller (sampled controller, sensors, actuators): stopping error,
//! time in saturation, jerk and control effort, overall and per unit.
//!
//! Reported only by runs with a `controller`, `sensors` or `actuators` block (absent
//! otherwise, so the reports of the ideal loop keep their keys). On the grid t_k = k·dt:
//! - `stop_error_m`: x̃_i at t = T (the grid sample nearest to T); `stop_error_end_m` the same
//!   at the end of the run when the run lasts past T. Overall: unit 1's (the berth mark refers
//!   to the front). ATO's usual tolerance is ±0.30 m ([`ATO_TOLERANCE_M`]).
//! - `saturated_s`: total length of the grid intervals [t_k, t_{k+1}) over which the
//!   controller's limiter changed the command of the unit; overall, of any unit.
//! - `jerk_mps3`: RMS and max |·| of (a_i(t_k) − a_i(t_{k−1}))/dt, a_i = v̇_i the unit's
//!   acceleration right after t_k (so a zero-order-hold step of the command shows as one jerk
//!   spike unless an actuator lag smooths it); overall: unit 1's.
//! - `effort_rms_n`: RMS of the force command the drives apply (after limits, lag and dead
//!   time, before ρ) over the samples; overall, over all units and samples.

pub(crate) mod lanes;

use crate::kernel::dim::{Dim, Dyn};
use lanes::{DeploymentLanes, UnitLanes};
use serde::{Deserialize, Serialize};

/// ATO's usual stopping tolerance at the berth mark \[m\].
pub const ATO_TOLERANCE_M: f64 = 0.30;

/// RMS and maximum of |jerk| \[m/s³\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JerkStats {
    /// Root mean square.
    pub rms: f64,
    /// Maximum absolute value.
    pub max: f64,
}

/// The deployment metrics of one unit or (overall) of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deployment {
    /// Position error at T \[m\].
    pub stop_error_m: f64,
    /// Position error at the end of the run when it lasts past T \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_error_end_m: Option<f64>,
    /// Time the limiter was active \[s\].
    pub saturated_s: f64,
    /// Jerk statistics.
    pub jerk_mps3: JerkStats,
    /// RMS of the applied force command \[N\].
    pub effort_rms_n: f64,
}

/// Streaming accumulator of [`Deployment`] (no allocation after `new`): the one-run, n-unit
/// instance of the accumulation every sampled loop shares (`deployment/lanes.rs`).
#[derive(Clone, Debug)]
pub struct DeploymentAccumulator(DeploymentLanes<Dyn, 1>);

impl DeploymentAccumulator {
    /// For `n` units, a target arrival time `t_stop` = T and the grid step `dt`.
    pub fn new(n: usize, t_stop: f64, dt: f64) -> Self {
        Self(DeploymentLanes::new(Dyn(n), t_stop, dt))
    }

    /// The sample at grid time `t`: position errors, accelerations v̇, applied forces, and
    /// whether each unit's command is saturated over [t, t + dt).
    #[inline(always)]
    pub fn push(
        &mut self,
        t: f64,
        x_err: &[f64],
        accel: &[f64],
        force: &[f64],
        saturated: &[bool],
    ) {
        let one = <[f64]>::as_chunks::<1>;
        let sat = saturated.as_chunks::<1>().0;
        self.0
            .push(t, one(x_err).0, one(accel).0, one(force).0, sat);
    }

    /// The last sample's interval does not extend the run: its saturation is not counted.
    fn unit(&self, u: &UnitLanes<1>, last_sat: bool, x_end: f64) -> Deployment {
        let m = &self.0;
        let s = m.samples as f64;
        let past = m.t_last > m.t_stop + 0.5 * m.dt;
        Deployment {
            stop_error_m: if m.stop_seen { u.stop[0] } else { f64::NAN },
            stop_error_end_m: past.then_some(x_end),
            saturated_s: u.sat_s[0] - if last_sat { m.dt } else { 0.0 },
            jerk_mps3: JerkStats {
                rms: (u.j2[0] / (s - 1.0).max(1.0)).sqrt(),
                max: u.j_max[0],
            },
            effort_rms_n: (u.f2[0] / s).sqrt(),
        }
    }

    /// Overall and per-unit metrics. `last_saturated`: the saturation flags of the last sample
    /// pushed (its interval lies past the run's end and is taken back out); `x_end`: the
    /// position errors of the last sample.
    pub fn finish(&self, last_saturated: &[bool], x_end: &[f64]) -> (Deployment, Vec<Deployment>) {
        let m = &self.0;
        let per: Vec<Deployment> = m
            .units
            .iter()
            .zip(last_saturated)
            .zip(x_end)
            .map(|((u, &l), &x)| self.unit(u, l, x))
            .collect();
        let any_last = last_saturated.iter().any(|&b| b);
        let n = m.units.len() as f64;
        let s = m.samples as f64;
        let mut all = per[0].clone();
        all.saturated_s = m.any_sat_s[0] - if any_last { m.dt } else { 0.0 };
        all.effort_rms_n = (m.units.iter().map(|u| u.f2[0]).sum::<f64>() / (s * n)).sqrt();
        (all, per)
    }
}

impl<D: Dim, const W: usize> DeploymentLanes<D, W> {
    /// Lane `l` as the accumulator of one run.
    pub(crate) fn lane(&self, l: usize) -> DeploymentAccumulator {
        let one = |x: [f64; W]| [x[l]];
        let units = self.units.as_ref();
        DeploymentAccumulator(DeploymentLanes {
            n: Dyn(self.n.n()),
            units: Dyn(self.n.n()).col(|i| {
                let u = units[i];
                UnitLanes {
                    stop: one(u.stop),
                    sat_s: one(u.sat_s),
                    a_prev: one(u.a_prev),
                    j2: one(u.j2),
                    j_max: one(u.j_max),
                    f2: one(u.f2),
                }
            }),
            t_stop: self.t_stop,
            dt: self.dt,
            inv_dt: self.inv_dt,
            samples: self.samples,
            any_sat_s: [self.any_sat_s[l]],
            stop_seen: self.stop_seen,
            t_last: self.t_last,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed() {
        let mut a = DeploymentAccumulator::new(2, 2.0, 1.0);
        // t, x̃, a, F, saturated
        a.push(0.0, &[0.0, 0.0], &[0.0, 0.0], &[3.0, 0.0], &[true, false]);
        a.push(1.0, &[0.1, 0.2], &[2.0, 0.0], &[4.0, 0.0], &[false, true]);
        a.push(2.0, &[-0.2, 0.3], &[1.0, 0.0], &[0.0, 0.0], &[true, false]);
        let (all, per) = a.finish(&[true, false], &[-0.2, 0.3]);
        assert_eq!(all.stop_error_m, -0.2);
        assert_eq!(per[1].stop_error_m, 0.3);
        assert_eq!(all.stop_error_end_m, None);
        // Jerks of unit 1: 2, −1.
        assert!((all.jerk_mps3.rms - (2.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(all.jerk_mps3.max, 2.0);
        assert_eq!(per[0].saturated_s, 1.0);
        assert_eq!(per[1].saturated_s, 1.0);
        assert_eq!(all.saturated_s, 2.0);
        assert!((per[0].effort_rms_n - (25.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((all.effort_rms_n - (25.0f64 / 6.0).sqrt()).abs() < 1e-15);
    }
}

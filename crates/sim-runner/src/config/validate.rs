//! Validation of a parsed scenario (docs/scenario.md): every field checked before any work,
//! each error naming the field by its JSON path, the value and what was expected.

use train_model::{Profile, validate_rho};

use super::scenario::{Integrator, MAX_STEPS, Scenario};
use crate::base::error::ScenarioError;

fn positive(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(field, v, "a finite number > 0"))
    }
}

impl Scenario {
    /// Validates every field (called by [`Scenario::from_json_str`]).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.name.trim().is_empty() {
            return Err(ScenarioError::invalid("name", "\"\"", "a non-empty name"));
        }
        self.train.validate()?;
        self.track.validate()?;
        self.profile.validate()?;
        let profile = Profile::from_params(&self.profile)?;
        let n = self.train.n();
        if let Some(rho) = &self.faults.rho {
            validate_rho("faults.rho", rho, n)?;
        }
        let o = &self.observer;
        positive("observer.l_b", o.l_b)?;
        if !(o.c.is_finite() && o.c >= 0.0) {
            return Err(ScenarioError::invalid(
                "observer.c",
                o.c,
                "a finite number >= 0",
            ));
        }
        positive("observer.delta", o.delta)?;
        positive("observer.predictor_gain", o.predictor_gain)?;
        if let Some(g) = o.robust_noise_gain
            && !(g.is_finite() && g >= 0.0)
        {
            return Err(ScenarioError::invalid(
                "observer.robust_noise_gain",
                g,
                "a finite number >= 0",
            ));
        }
        if let Some(t) = o.robust_noise_tau_s {
            positive("observer.robust_noise_tau_s", t)?;
        }
        if let Some(l) = o.robust_predictor_gain {
            positive("observer.robust_predictor_gain", l)?;
        }
        self.disturbance.validate("disturbance", n)?;
        let sy = &self.synthesis;
        if let Some(m) = sy.margin
            && !(m.is_finite() && m >= 0.0)
        {
            return Err(ScenarioError::invalid(
                "synthesis.margin",
                m,
                "a finite number >= 0",
            ));
        }
        if let Some(l) = sy.lambda {
            positive("synthesis.lambda", l)?;
        }
        if let Some(v) = sy.v_star_mps
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(ScenarioError::invalid(
                "synthesis.v_star_mps",
                v,
                "a finite speed >= 0",
            ));
        }
        if let Some(K) = &sy.K {
            check_gain(K, n, self.gain_columns())?;
        }
        let s = &self.sim;
        let t = profile.duration();
        positive("sim.dt_s", s.dt_s)?;
        if s.dt_s > t {
            return Err(ScenarioError::invalid(
                "sim.dt_s",
                s.dt_s,
                format!("a step <= the profile duration {t} s"),
            ));
        }
        let q = t / s.dt_s;
        if q > MAX_STEPS {
            return Err(ScenarioError::invalid(
                "sim.dt_s",
                s.dt_s,
                format!(
                    "a step giving at most 1e8 steps over {t} s (this gives {q:.3e}); use dt_s >= {:e}",
                    t / MAX_STEPS
                ),
            ));
        }
        positive("sim.rtol", s.rtol)?;
        positive("sim.atol", s.atol)?;
        positive("sim.h_max_s", s.h_max_s)?;
        positive("sim.recovery_band_m", s.recovery_band_m)?;
        if s.trace_stride == 0 {
            return Err(ScenarioError::invalid(
                "sim.trace_stride",
                0,
                "an integer >= 1",
            ));
        }
        self.validate_deployment(n, t)
    }

    /// The `controller`, `sensors` and `actuators` blocks, for `n` units and a run of `t` s.
    fn validate_deployment(&self, n: usize, t: f64) -> Result<(), ScenarioError> {
        let dt = self.sim.dt_s;
        if let Some(c) = &self.controller {
            positive("controller.period_s", c.period_s)?;
            let q = c.period_s / dt;
            if q.round() < 1.0 || (q - q.round()).abs() > 1e-9 * q.max(1.0) {
                return Err(ScenarioError::invalid(
                    "controller.period_s",
                    c.period_s,
                    format!("a whole multiple of sim.dt_s = {dt} s"),
                ));
            }
            if c.period_s > t {
                return Err(ScenarioError::invalid(
                    "controller.period_s",
                    c.period_s,
                    format!("a period <= the run ({t} s)"),
                ));
            }
            let delay = c.delay_samples as f64 * c.period_s;
            if delay >= t {
                return Err(ScenarioError::invalid(
                    "controller.delay_samples",
                    c.delay_samples,
                    format!("a delay shorter than the run ({delay} s >= {t} s)"),
                ));
            }
            if let Some(d) = &c.drive_model {
                d.validate(n, dt, t)?;
            }
            if let Some(e) = &c.encoder_model {
                e.validate(c.period_s, t)?;
            }
        }
        if let Some(s) = &self.sensors {
            s.validate(n)?;
        }
        if let Some(a) = &self.actuators {
            a.validate(n, t)?;
        }
        if self.is_sampled() && self.sim.integrator != Integrator::Rk4 {
            return Err(ScenarioError::invalid(
                "sim.integrator",
                "dopri5",
                "rk4 with a controller, sensors or actuators block (the plant is integrated \
                 at sim.dt_s between controller samples)",
            ));
        }
        Ok(())
    }
}

/// Checks a user-given gain: n rows of 2n finite numbers (field `synthesis.K`).
pub fn check_gain(K: &[Vec<f64>], n: usize, cols: usize) -> Result<(), ScenarioError> {
    let shape = if cols == 3 * n {
        "n × 3n: the drive-aware gain on [X; F]"
    } else {
        "n × 2n"
    };
    if K.len() != n {
        return Err(ScenarioError::invalid(
            "synthesis.K",
            format!("{} rows", K.len()),
            format!("{n} rows of {cols} numbers ({shape})"),
        ));
    }
    for (i, row) in K.iter().enumerate() {
        if row.len() != cols {
            return Err(ScenarioError::invalid(
                format!("synthesis.K[{i}]"),
                format!("a row of {} numbers", row.len()),
                format!("{cols} numbers ({shape})"),
            ));
        }
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(ScenarioError::invalid(
                    format!("synthesis.K[{i}][{j}]"),
                    v,
                    "a finite number",
                ));
            }
        }
    }
    Ok(())
}

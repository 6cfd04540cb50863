//! The `actuators` block: traction and brake limits that the controller applies to its own
//! command, and the drive dynamics (first-order lag, dead time) of the plant (see
//! `docs/scenario.md#actuators`).
//!
//! Two parts with different owners:
//! - [`Limiter`], in the controller: at each sample the command u is rate-limited
//!   (|u_k − u_{k−1}| ≤ `rate_n_per_s`·T_s) and then clipped to the envelope
//!   −`max_brake_n` ≤ u ≤ min(`max_traction_n`, `max_power_w` / max(v̂, `min_speed_mps`)),
//!   v̂ the measured speed. The observer's w_m is built from the limited command, so a saturated
//!   drive is not learned as a disturbance (which would wind the estimate up).
//! - [`Drive`], in the plant: the limited command goes through the dead time `delay_s` and the
//!   lag τ·Ḟ = u(t − delay) − F. The controller and its observer know neither.

pub(crate) mod lanes;

use serde::{Deserialize, Serialize};

use crate::base::error::ScenarioError;
use crate::base::per_unit::PerUnit;

/// Default of `min_speed_mps`: below it the power limit is P / v_min.
pub const DEFAULT_MIN_SPEED_MPS: f64 = 1.0;

/// `actuators`: every field optional, each one number for every unit or an array of n.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ActuatorsParams {
    /// Largest traction command \[N\] (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_traction_n: Option<PerUnit<f64>>,
    /// Largest traction power \[W\] (> 0): traction ≤ P / max(v, `min_speed_mps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_power_w: Option<PerUnit<f64>>,
    /// Speed below which the power limit stops growing \[m/s\] (> 0, default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_speed_mps: Option<f64>,
    /// Largest braking command \[N\] (> 0): u ≥ −max_brake_n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_brake_n: Option<PerUnit<f64>>,
    /// Largest change of the command \[N/s\] (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_n_per_s: Option<PerUnit<f64>>,
    /// Time constant τ of the drive's first-order lag \[s\] (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant_s: Option<PerUnit<f64>>,
    /// Dead time of the drive \[s\] (≥ 0, shorter than the run; realised on the `sim.dt_s`
    /// grid, rounded to the nearest step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_s: Option<PerUnit<f64>>,
    /// true (default): the observer's w_m is built from the limited command. false: from the
    /// command before the limiter, as a controller that ignores its own limits would (the
    /// saturation is then learned as a disturbance: windup). For comparisons only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_knows_limits: Option<bool>,
}

impl ActuatorsParams {
    fn fields(&self) -> [(&'static str, &Option<PerUnit<f64>>); 6] {
        [
            ("actuators.max_traction_n", &self.max_traction_n),
            ("actuators.max_power_w", &self.max_power_w),
            ("actuators.max_brake_n", &self.max_brake_n),
            ("actuators.rate_n_per_s", &self.rate_n_per_s),
            ("actuators.time_constant_s", &self.time_constant_s),
            ("actuators.delay_s", &self.delay_s),
        ]
    }

    /// Checks every field for `n` units and a run of `duration_s`.
    pub fn validate(&self, n: usize, duration_s: f64) -> Result<(), ScenarioError> {
        for (name, f) in self.fields() {
            let Some(f) = f else { continue };
            f.check_len(name, n)?;
            for (path, &v) in f.entries(name) {
                if name == "actuators.delay_s" {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(ScenarioError::invalid(path, v, "a finite dead time >= 0"));
                    }
                    if v >= duration_s {
                        return Err(ScenarioError::invalid(
                            path,
                            v,
                            format!("a dead time shorter than the run ({duration_s} s)"),
                        ));
                    }
                } else if v.is_nan() || v <= 0.0 {
                    return Err(ScenarioError::invalid(
                        path,
                        v,
                        "a number > 0 (a limit or time constant)",
                    ));
                }
            }
        }
        if let Some(v) = self.min_speed_mps
            && !(v.is_finite() && v > 0.0)
        {
            return Err(ScenarioError::invalid(
                "actuators.min_speed_mps",
                v,
                "a finite speed > 0",
            ));
        }
        Ok(())
    }

    fn per_unit(f: &Option<PerUnit<f64>>, n: usize, default: f64) -> Vec<f64> {
        (0..n)
            .map(|i| f.as_ref().map_or(default, |p| *p.get(i)))
            .collect()
    }
}

/// The controller's own limiter (rate, then envelope).
#[derive(Clone, Debug)]
pub struct Limiter {
    traction: Vec<f64>,
    power: Vec<f64>,
    brake: Vec<f64>,
    rate: Vec<f64>,
    v_min: f64,
    prev: Vec<f64>,
    started: bool,
    /// No limit at all: commands pass through.
    open: bool,
}

impl Limiter {
    /// The limits of `p` for `n` units (absent limits are +∞).
    pub fn new(p: &ActuatorsParams, n: usize) -> Self {
        let inf = f64::INFINITY;
        Self {
            traction: ActuatorsParams::per_unit(&p.max_traction_n, n, inf),
            power: ActuatorsParams::per_unit(&p.max_power_w, n, inf),
            brake: ActuatorsParams::per_unit(&p.max_brake_n, n, inf),
            rate: ActuatorsParams::per_unit(&p.rate_n_per_s, n, inf),
            v_min: p.min_speed_mps.unwrap_or(DEFAULT_MIN_SPEED_MPS),
            prev: vec![0.0; n],
            started: false,
            open: p.max_traction_n.is_none()
                && p.max_power_w.is_none()
                && p.max_brake_n.is_none()
                && p.rate_n_per_s.is_none(),
        }
    }

    /// Limits the command `u` in place, given the measured speeds `v_m`, `period_s` after the
    /// previous sample; `saturated[i]` tells whether unit i's command was changed. The first
    /// command is not rate-limited (the drive is taken to be already there).
    pub fn apply(&mut self, u: &mut [f64], v_m: &[f64], period_s: f64, saturated: &mut [bool]) {
        let n = self.prev.len();
        if self.open {
            saturated[..n].fill(false);
            return;
        }
        for i in 0..n {
            let step = self.started.then(|| self.rate[i] * period_s);
            let envelope = (self.traction[i], self.power[i], self.brake[i], self.v_min);
            let y = limit(u[i], self.prev[i], step, envelope, v_m[i]);
            saturated[i] = y != u[i];
            u[i] = y;
            self.prev[i] = y;
        }
        self.started = true;
    }
}

/// One unit's limited command: the command `raw` moved at most `step` from the previous one
/// `prev` (no rate limit with None), then clipped to −brake ≤ u ≤ min(traction, power /
/// max(v_m, v_min)) for `envelope` = (traction, power, brake, v_min). The one formula of
/// [`Limiter::apply`] and of its lanes form. The rate limit is [`f64::clamp`]'s two
/// comparisons without its check that the bounds are ordered, which only a non-finite
/// previous command can fail (a run whose command is not finite has diverged).
#[inline(always)]
pub(crate) fn limit(
    raw: f64,
    prev: f64,
    step: Option<f64>,
    envelope: (f64, f64, f64, f64),
    v_m: f64,
) -> f64 {
    let (traction, power, brake, v_min) = envelope;
    let mut y = raw;
    if let Some(step) = step {
        let (lo, hi) = (prev - step, prev + step);
        if y < lo {
            y = lo;
        }
        if y > hi {
            y = hi;
        }
    }
    let top = traction.min(power / v_m.max(v_min));
    y.min(top).max(-brake)
}

/// The plant's drive: dead time on the `dt` grid, then the first-order lag, solved exactly
/// for an input held over a step, F(t + s) = c + (F(t) − c)·e^{−s/τ}.
#[derive(Clone, Debug)]
pub struct Drive {
    n: usize,
    /// Dead time of each unit in steps.
    delay: Vec<usize>,
    /// Ring of the last `max(delay) + 1` commands, step-major.
    ring: Vec<f64>,
    len: usize,
    head: usize,
    /// e^{−dt/(2τ)} and e^{−dt/τ} per unit (0 without a lag).
    e_half: Vec<f64>,
    e_full: Vec<f64>,
    /// Forces at the step's start, middle and end.
    f0: Vec<f64>,
    fh: Vec<f64>,
    f1: Vec<f64>,
    /// Neither lag nor dead time: forces are the commands.
    direct: bool,
}

impl Drive {
    /// The drive of `p` for `n` units on the grid `dt`.
    pub fn new(p: &ActuatorsParams, n: usize, dt: f64) -> Self {
        let delay: Vec<usize> = ActuatorsParams::per_unit(&p.delay_s, n, 0.0)
            .iter()
            .map(|d| (d / dt).round() as usize)
            .collect();
        let len = delay.iter().copied().max().unwrap_or(0) + 1;
        let tau = ActuatorsParams::per_unit(&p.time_constant_s, n, 0.0);
        let e = |h: f64| -> Vec<f64> {
            tau.iter()
                .map(|&t| if t > 0.0 { (-h / t).exp() } else { 0.0 })
                .collect()
        };
        Self {
            n,
            direct: len == 1 && p.time_constant_s.is_none(),
            delay,
            ring: vec![0.0; len * n],
            len,
            head: 0,
            e_half: e(0.5 * dt),
            e_full: e(dt),
            f0: vec![0.0; n],
            fh: vec![0.0; n],
            f1: vec![0.0; n],
        }
    }

    /// Starts in steady state at the first command (every buffered command and F = `u0`).
    pub fn start(&mut self, u0: &[f64]) {
        let n = self.n;
        for k in 0..self.len {
            self.ring[k * n..(k + 1) * n].copy_from_slice(&u0[..n]);
        }
        self.f1.copy_from_slice(&u0[..n]);
    }

    /// Neither lag nor dead time: the force is the command (then [`Drive::step`] and
    /// [`Drive::forces`] need not be called).
    pub fn is_direct(&self) -> bool {
        self.direct
    }

    /// Takes the command held over the next step and sets the forces at its start, middle and
    /// end ([`Drive::forces`]). Allocation-free.
    #[inline]
    pub fn step(&mut self, u: &[f64]) {
        let n = self.n;
        if self.direct {
            self.f0.copy_from_slice(&u[..n]);
            self.fh.copy_from_slice(&u[..n]);
            self.f1.copy_from_slice(&u[..n]);
            return;
        }
        // Ring indices by compare and subtract: a division per unit and step was a fifth of
        // a batched sampled run's instructions.
        let len = self.len;
        self.head = if self.head + 1 == len {
            0
        } else {
            self.head + 1
        };
        let h = self.head;
        self.ring[h * n..(h + 1) * n].copy_from_slice(&u[..n]);
        let (delay, e_half, e_full) = (&self.delay[..n], &self.e_half[..n], &self.e_full[..n]);
        let (f0, fh, f1) = (&mut self.f0[..n], &mut self.fh[..n], &mut self.f1[..n]);
        for i in 0..n {
            // delay[i] < len, so h + len − delay[i] ∈ [h + 1, h + len].
            let back = h + len - delay[i];
            let slot = if back >= len { back - len } else { back };
            let c = self.ring[slot * n + i];
            let f = f1[i];
            f0[i] = f;
            fh[i] = c + (f - c) * e_half[i];
            f1[i] = c + (f - c) * e_full[i];
        }
    }

    /// Forces at the start, middle and end of the current step.
    #[inline]
    pub fn forces(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.f0, &self.fh, &self.f1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(json: &str) -> ActuatorsParams {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn envelope_rate_and_power() {
        let p = params(
            r#"{"max_traction_n": [100, 50], "max_power_w": 200, "max_brake_n": 80, "rate_n_per_s": 1000}"#,
        );
        p.validate(2, 10.0).unwrap();
        let mut l = Limiter::new(&p, 2);
        let mut sat = [false; 2];
        let mut u = [500.0, -500.0];
        l.apply(&mut u, &[0.5, 0.5], 0.01, &mut sat);
        // Power limit 200 / max(0.5, 1) = 200 does not bind; traction and brake do.
        assert_eq!(u, [100.0, -80.0]);
        assert_eq!(sat, [true, true]);
        // Rate: 10 N per 10 ms; power at 4 m/s: 50 N.
        let mut u = [0.0, -75.0];
        l.apply(&mut u, &[4.0, 4.0], 0.01, &mut sat);
        assert_eq!(u, [50.0, -75.0]);
        assert_eq!(sat, [true, false]);
        let mut u = [60.0, 0.0];
        l.apply(&mut u, &[4.0, 4.0], 0.01, &mut sat);
        assert_eq!(u, [50.0, -65.0]);
    }

    #[test]
    fn lag_and_dead_time() {
        let p = params(r#"{"time_constant_s": 0.5, "delay_s": [0, 0.02]}"#);
        let dt = 0.01;
        let mut d = Drive::new(&p, 2, dt);
        d.start(&[0.0, 0.0]);
        let mut f = [0.0; 2];
        for k in 0..100 {
            d.step(&[1.0, 1.0]);
            let (f0, _, f1) = d.forces();
            if k == 0 {
                assert_eq!(f0, [0.0, 0.0]);
            }
            f.copy_from_slice(f1);
        }
        // After 1 s: 1 − e^{−2}; the second unit started 2 steps later.
        assert!((f[0] - (1.0 - (-2.0f64).exp())).abs() < 1e-12, "{f:?}");
        assert!((f[1] - (1.0 - (-1.96f64).exp())).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn bad_values_name_the_field() {
        for (json, field) in [
            (r#"{"max_traction_n": 0}"#, "actuators.max_traction_n"),
            (r#"{"max_brake_n": [1, -1]}"#, "actuators.max_brake_n[1]"),
            (r#"{"time_constant_s": -0.1}"#, "actuators.time_constant_s"),
            (r#"{"delay_s": 20}"#, "actuators.delay_s"),
            (r#"{"rate_n_per_s": [1, 2, 3]}"#, "actuators.rate_n_per_s"),
            (r#"{"min_speed_mps": 0}"#, "actuators.min_speed_mps"),
        ] {
            let e = params(json).validate(2, 10.0).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{field} = ")), "{json}: {e}");
        }
    }
}

//! The `sensors` block: what the sampled controller measures of each unit's speed and
//! position (see `docs/scenario.md#sensors`).
//!
//! Kinds, per quantity and per unit:
//! - `ideal`: the true value.
//! - `noisy`: `quantize(truth + bias + σ·N(0, 1), quantum)`, one independent normal per
//!   controller sample (drawn two at a time by [`Stream::normal_pair`]); `quantum` = 0 means no quantisation, otherwise the value is rounded to
//!   the nearest multiple of it.
//! - `tachometer`: an incremental encoder on a wheel of diameter D with p pulses per
//!   revolution, so one pulse is πD/p of travel. The count is the number of whole pulses since
//!   the start; the position is the start position plus count·πD/p, and the speed is the
//!   pulses counted over the last controller period times πD/p, divided by the period (the
//!   mean speed of that period, a lag of half a period and a quantum of πD/(p·T_s)).
//! - `edge_timed` (speed): the same encoder with its edges timed by a timer of resolution q,
//!   as an ATO measures speed (`docs/scenario.md#edge-timed`): the pulses of the period over
//!   the time between their edges, decaying as the bound πD/(p·τ) when edges go stale, 0 after
//!   a timeout.
//! - `odometry` (both quantities, `sensors.odometry`): the edge-timed encoder fused by a Kalman
//!   filter into the position and speed the controller uses (`docs/scenario.md#odometry`).
//!
//! Noise comes from the run's seed (or `sensors.seed` when the run has none) on the streams
//! [`crate::blocks::rng::STREAM_SENSOR`] + q·2¹⁶ + i (q = 0 speed, 1 position; i the unit), which the
//! disturbance never reads: adding sensors leaves every disturbance draw of a seed as it was.

mod edge;
mod odometry;

use serde::{Deserialize, Serialize};

pub use odometry::{EDGE_TIMEOUT_S, JERK_PSD, OdometryParams, POSITION_STD_M, SPEED_STD_MPS};

use crate::base::error::ScenarioError;
use crate::base::per_unit::PerUnit;
use crate::blocks::rng::{STREAM_SENSOR, Stream};

/// A speed sensor of one unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedSensor {
    /// The true speed.
    #[default]
    Ideal,
    /// White Gaussian noise per sample, a constant bias and a quantum.
    Noisy {
        /// σ of the noise per sample \[m/s\] (≥ 0).
        #[serde(default)]
        noise_std_mps: f64,
        /// Constant bias \[m/s\].
        #[serde(default)]
        bias_mps: f64,
        /// Resolution \[m/s\] (0: none).
        #[serde(default)]
        quantum_mps: f64,
    },
    /// Pulses counted over each controller period.
    Tachometer {
        /// Wheel diameter \[m\] (> 0).
        wheel_diameter_m: f64,
        /// Encoder pulses per wheel revolution (≥ 1).
        pulses_per_rev: u32,
    },
    /// The encoder's pulse edges timed (`docs/scenario.md#edge-timed`).
    EdgeTimed {
        /// Wheel diameter \[m\] (> 0).
        wheel_diameter_m: f64,
        /// Encoder pulses per wheel revolution (≥ 1).
        pulses_per_rev: u32,
        /// Resolution of the edge timer \[s\] (> 0).
        timer_resolution_s: f64,
        /// No edge for this long: speed 0 \[s\] (> 0; default [`EDGE_TIMEOUT_S`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        timeout_s: Option<f64>,
    },
}

/// A position (odometry) sensor of one unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PositionSensor {
    /// The true position.
    #[default]
    Ideal,
    /// White Gaussian noise per sample, a constant bias and a quantum.
    Noisy {
        /// σ of the noise per sample \[m\] (≥ 0).
        #[serde(default)]
        noise_std_m: f64,
        /// Constant bias \[m\].
        #[serde(default)]
        bias_m: f64,
        /// Resolution \[m\] (0: none).
        #[serde(default)]
        quantum_m: f64,
    },
    /// The cumulated pulse count.
    Tachometer {
        /// Wheel diameter \[m\] (> 0).
        wheel_diameter_m: f64,
        /// Encoder pulses per wheel revolution (≥ 1).
        pulses_per_rev: u32,
    },
}

/// `sensors`: speed and position sensors (each one for every unit or an array of n).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsParams {
    /// Speed sensors (default: ideal).
    #[serde(default = "ideal_speed")]
    pub speed: PerUnit<SpeedSensor>,
    /// Position sensors (default: ideal).
    #[serde(default = "ideal_position")]
    pub position: PerUnit<PositionSensor>,
    /// Noise seed of runs that have no seed of their own (default 0).
    #[serde(default)]
    pub seed: u64,
    /// The odometry estimator, which then gives both speed and position (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub odometry: Option<PerUnit<OdometryParams>>,
}

fn ideal_speed() -> PerUnit<SpeedSensor> {
    PerUnit::All(SpeedSensor::Ideal)
}

fn ideal_position() -> PerUnit<PositionSensor> {
    PerUnit::All(PositionSensor::Ideal)
}

impl Default for SensorsParams {
    fn default() -> Self {
        Self {
            speed: ideal_speed(),
            position: ideal_position(),
            seed: 0,
            odometry: None,
        }
    }
}

/// The common form of both quantities.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Ideal,
    Noisy {
        std: f64,
        bias: f64,
        quantum: f64,
    },
    Tachometer {
        diameter: f64,
        pulses: u32,
    },
    EdgeTimed {
        diameter: f64,
        pulses: u32,
        resolution: f64,
        timeout: f64,
    },
}

impl From<&SpeedSensor> for Kind {
    fn from(s: &SpeedSensor) -> Self {
        match *s {
            SpeedSensor::Ideal => Kind::Ideal,
            SpeedSensor::Noisy {
                noise_std_mps,
                bias_mps,
                quantum_mps,
            } => Kind::Noisy {
                std: noise_std_mps,
                bias: bias_mps,
                quantum: quantum_mps,
            },
            SpeedSensor::Tachometer {
                wheel_diameter_m,
                pulses_per_rev,
            } => Kind::Tachometer {
                diameter: wheel_diameter_m,
                pulses: pulses_per_rev,
            },
            SpeedSensor::EdgeTimed {
                wheel_diameter_m,
                pulses_per_rev,
                timer_resolution_s,
                timeout_s,
            } => Kind::EdgeTimed {
                diameter: wheel_diameter_m,
                pulses: pulses_per_rev,
                resolution: timer_resolution_s,
                timeout: timeout_s.unwrap_or(EDGE_TIMEOUT_S),
            },
        }
    }
}

impl From<&PositionSensor> for Kind {
    fn from(s: &PositionSensor) -> Self {
        match *s {
            PositionSensor::Ideal => Kind::Ideal,
            PositionSensor::Noisy {
                noise_std_m,
                bias_m,
                quantum_m,
            } => Kind::Noisy {
                std: noise_std_m,
                bias: bias_m,
                quantum: quantum_m,
            },
            PositionSensor::Tachometer {
                wheel_diameter_m,
                pulses_per_rev,
            } => Kind::Tachometer {
                diameter: wheel_diameter_m,
                pulses: pulses_per_rev,
            },
        }
    }
}

impl Kind {
    fn validate(&self, field: &str, unit: &str) -> Result<(), ScenarioError> {
        match *self {
            Kind::Ideal => Ok(()),
            Kind::Noisy { std, bias, quantum } => {
                if !(std.is_finite() && std >= 0.0) {
                    return Err(ScenarioError::invalid(
                        format!("{field}.noise_std_{unit}"),
                        std,
                        "a finite σ >= 0",
                    ));
                }
                if !bias.is_finite() {
                    return Err(ScenarioError::invalid(
                        format!("{field}.bias_{unit}"),
                        bias,
                        "a finite bias",
                    ));
                }
                if !(quantum.is_finite() && quantum >= 0.0) {
                    return Err(ScenarioError::invalid(
                        format!("{field}.quantum_{unit}"),
                        quantum,
                        "a finite quantum >= 0 (0: none)",
                    ));
                }
                Ok(())
            }
            Kind::Tachometer { diameter, pulses } => encoder(field, diameter, pulses),
            Kind::EdgeTimed {
                diameter,
                pulses,
                resolution,
                timeout,
            } => {
                encoder(field, diameter, pulses)?;
                timer(field, resolution, timeout)
            }
        }
    }
}

/// An encoder's wheel diameter and pulse count, under `field` (a sensor's, or the controller's
/// encoder model's).
pub(crate) fn encoder(field: &str, diameter: f64, pulses: u32) -> Result<(), ScenarioError> {
    if !(diameter.is_finite() && diameter > 0.0) {
        return Err(ScenarioError::invalid(
            format!("{field}.wheel_diameter_m"),
            diameter,
            "a finite diameter > 0 [m]",
        ));
    }
    if pulses == 0 {
        return Err(ScenarioError::invalid(
            format!("{field}.pulses_per_rev"),
            0,
            "an integer >= 1",
        ));
    }
    Ok(())
}

/// The travel of one encoder pulse, πD/p [m], for the sensor and the controller's encoder
/// model alike (the same expression, so the same bits).
pub(crate) fn pulse_m(diameter: f64, pulses: u32) -> f64 {
    std::f64::consts::PI * diameter / pulses as f64
}

/// An edge timer's resolution and timeout.
fn timer(field: &str, resolution: f64, timeout: f64) -> Result<(), ScenarioError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(ScenarioError::invalid(
            format!("{field}.timer_resolution_s"),
            resolution,
            "a finite timer resolution > 0 [s]",
        ));
    }
    if !(timeout.is_finite() && timeout > 0.0) {
        return Err(ScenarioError::invalid(
            format!("{field}.timeout_s"),
            timeout,
            "a finite timeout > 0 [s]",
        ));
    }
    Ok(())
}

/// A positive, finite optional setting of `sensors.odometry`.
fn positive_opt(field: &str, name: &str, v: Option<f64>) -> Result<(), ScenarioError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(ScenarioError::invalid(
            format!("{field}.{name}"),
            x,
            "a finite number > 0",
        )),
        _ => Ok(()),
    }
}

impl SensorsParams {
    /// Checks every sensor of `n` units; errors name the field (`sensors.speed[1].noise_std_mps`).
    pub fn validate(&self, n: usize) -> Result<(), ScenarioError> {
        self.speed.check_len("sensors.speed", n)?;
        self.position.check_len("sensors.position", n)?;
        for (f, s) in self.speed.entries("sensors.speed") {
            Kind::from(s).validate(&f, "mps")?;
        }
        for (f, s) in self.position.entries("sensors.position") {
            Kind::from(s).validate(&f, "m")?;
        }
        if let Some(odo) = &self.odometry {
            odo.check_len("sensors.odometry", n)?;
            for (f, o) in odo.entries("sensors.odometry") {
                encoder(&f, o.wheel_diameter_m, o.pulses_per_rev)?;
                timer(
                    &f,
                    o.timer_resolution_s,
                    o.timeout_s.unwrap_or(EDGE_TIMEOUT_S),
                )?;
                positive_opt(&f, "jerk_psd", o.jerk_psd)?;
                positive_opt(&f, "position_std_m", o.position_std_m)?;
                positive_opt(&f, "speed_std_mps", o.speed_std_mps)?;
            }
            for (f, ideal) in [
                ("sensors.speed", self.speed_is_ideal()),
                ("sensors.position", self.position_is_ideal()),
            ] {
                if !ideal {
                    return Err(ScenarioError::invalid(
                        f.to_string(),
                        "a sensor",
                        "no speed or position sensor with sensors.odometry (the estimator \
                         gives both)",
                    ));
                }
            }
        }
        Ok(())
    }

    fn speed_is_ideal(&self) -> bool {
        self.speed
            .entries("")
            .all(|(_, s)| *s == SpeedSensor::Ideal)
    }

    fn position_is_ideal(&self) -> bool {
        self.position
            .entries("")
            .all(|(_, s)| *s == PositionSensor::Ideal)
    }

    /// Whether every sensor is ideal (and there is no odometry estimator).
    pub fn is_ideal(&self) -> bool {
        self.speed_is_ideal() && self.position_is_ideal() && self.odometry.is_none()
    }
}

/// One sensor at run time.
#[derive(Clone, Debug)]
struct Channel {
    kind: Kind,
    rng: Stream,
    /// Tachometer: travel per pulse πD/p \[m\].
    pulse_m: f64,
    /// Tachometer: whole pulses counted at the previous sample.
    count: f64,
    /// The second normal of the last pair drawn, not used yet.
    spare: Option<f64>,
    /// Edge-timed speed: the encoder's edge timer.
    edge: Option<edge::EdgeTimer>,
}

impl Channel {
    fn new(kind: Kind, seed: u64, id: u64) -> Self {
        let pulse_m = match kind {
            Kind::Tachometer { diameter, pulses }
            | Kind::EdgeTimed {
                diameter, pulses, ..
            } => pulse_m(diameter, pulses),
            _ => 0.0,
        };
        let edge = match kind {
            Kind::EdgeTimed {
                resolution,
                timeout,
                ..
            } => Some(edge::EdgeTimer::new(pulse_m, resolution, timeout)),
            _ => None,
        };
        Self {
            kind,
            rng: Stream::new(seed, STREAM_SENSOR + id),
            pulse_m,
            count: 0.0,
            spare: None,
            edge,
        }
    }

    /// The next standard normal of this channel.
    #[inline]
    fn normal(&mut self) -> f64 {
        match self.spare.take() {
            Some(z) => z,
            None => {
                let (a, b) = self.rng.normal_pair();
                self.spare = Some(b);
                a
            }
        }
    }

    /// Whole pulses for a travel `s` since the start.
    #[inline]
    fn pulses(&self, s: f64) -> f64 {
        (s / self.pulse_m).floor()
    }
}

/// The sensors of a run: speed and position of every unit.
#[derive(Clone, Debug)]
pub struct Sensors {
    speed: Vec<Channel>,
    position: Vec<Channel>,
    /// One estimator per unit with `sensors.odometry` (else empty).
    odometry: Vec<odometry::Odometry>,
    /// Start positions x_i(0) (travel = x_i − x_i(0)).
    x0: Vec<f64>,
    ideal: bool,
    /// Index of the next sample (its time is k·T_s).
    k: u64,
}

impl Sensors {
    /// The sensors of `params` for `n` units starting at absolute positions `x0`, with the
    /// run's seed (`None`: `params.seed`).
    pub fn new(params: &SensorsParams, n: usize, x0: &[f64], seed: Option<u64>) -> Self {
        let seed = seed.unwrap_or(params.seed);
        Self {
            speed: (0..n)
                .map(|i| Channel::new(params.speed.get(i).into(), seed, i as u64))
                .collect(),
            position: (0..n)
                .map(|i| Channel::new(params.position.get(i).into(), seed, (1 << 16) + i as u64))
                .collect(),
            odometry: params.odometry.as_ref().map_or_else(Vec::new, |o| {
                (0..n).map(|i| odometry::Odometry::new(o.get(i))).collect()
            }),
            x0: x0.to_vec(),
            ideal: params.is_ideal(),
            k: 0,
        }
    }

    /// Measures absolute positions `x` and speeds `v` at a controller sample, `period_s` after
    /// the previous one, into `x_m` and `v_m`. Allocation-free.
    pub fn measure(
        &mut self,
        x: &[f64],
        v: &[f64],
        period_s: f64,
        x_m: &mut [f64],
        v_m: &mut [f64],
    ) {
        let n = self.x0.len();
        if self.ideal {
            x_m[..n].copy_from_slice(&x[..n]);
            v_m[..n].copy_from_slice(&v[..n]);
            return;
        }
        let t = self.k as f64 * period_s;
        self.k += 1;
        if !self.odometry.is_empty() {
            for (i, o) in self.odometry.iter_mut().enumerate() {
                let (s, v_hat) = o.sample(t, x[i] - self.x0[i], v[i]);
                x_m[i] = self.x0[i] + s;
                v_m[i] = v_hat;
            }
            return;
        }
        for i in 0..n {
            let travel = x[i] - self.x0[i];
            let c = &mut self.speed[i];
            v_m[i] = match c.kind {
                Kind::Ideal => v[i],
                Kind::Noisy { std, bias, quantum } => noisy(v[i], std, bias, quantum, c),
                Kind::Tachometer { .. } => {
                    let now = c.pulses(travel);
                    let speed = (now - c.count) * c.pulse_m / period_s;
                    c.count = now;
                    speed
                }
                Kind::EdgeTimed { .. } => {
                    let e = c
                        .edge
                        .as_mut()
                        .expect("an edge-timed channel has its timer");
                    e.sample(t, travel, v[i]);
                    e.speed_mps()
                }
            };
            let c = &mut self.position[i];
            x_m[i] = match c.kind {
                // No position sensor is edge-timed (`PositionSensor` has no such kind).
                Kind::Ideal | Kind::EdgeTimed { .. } => x[i],
                Kind::Noisy { std, bias, quantum } => noisy(x[i], std, bias, quantum, c),
                Kind::Tachometer { .. } => self.x0[i] + c.pulses(travel) * c.pulse_m,
            };
        }
    }
}

#[inline]
fn noisy(truth: f64, std: f64, bias: f64, quantum: f64, c: &mut Channel) -> f64 {
    let mut y = truth + bias;
    if std > 0.0 {
        y += std * c.normal();
    }
    if quantum > 0.0 {
        y = (y / quantum).round() * quantum;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(json: &str) -> SensorsParams {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn noisy_quantized_and_biased() {
        let p = params(
            r#"{"speed": {"kind": "noisy", "noise_std_mps": 0, "bias_mps": 0.1, "quantum_mps": 0.25}}"#,
        );
        p.validate(2).unwrap();
        let mut s = Sensors::new(&p, 2, &[0.0, -10.0], Some(1));
        let (mut xm, mut vm) = ([0.0; 2], [0.0; 2]);
        s.measure(&[5.0, -5.0], &[1.0, 2.3], 0.01, &mut xm, &mut vm);
        assert_eq!(xm, [5.0, -5.0]);
        assert_eq!(vm, [1.0, 2.5]);
    }

    #[test]
    fn noise_has_the_given_sigma_and_repeats_per_seed() {
        let p = params(r#"{"speed": {"kind": "noisy", "noise_std_mps": 0.01}}"#);
        let draw = |seed| {
            let mut s = Sensors::new(&p, 1, &[0.0], Some(seed));
            let (mut xm, mut vm) = ([0.0], [0.0]);
            (0..20_000)
                .map(|_| {
                    s.measure(&[0.0], &[3.0], 0.01, &mut xm, &mut vm);
                    vm[0] - 3.0
                })
                .collect::<Vec<f64>>()
        };
        let a = draw(4);
        assert_eq!(a, draw(4));
        assert_ne!(a, draw(5));
        let var = a.iter().map(|e| e * e).sum::<f64>() / a.len() as f64;
        assert!((var.sqrt() / 0.01 - 1.0).abs() < 0.03, "σ = {}", var.sqrt());
    }

    #[test]
    fn tachometer_counts_whole_pulses() {
        // πD/p = 0.1 m exactly with D = 1/π·10 m and p = 100.
        let d = 10.0 / std::f64::consts::PI;
        let p = params(&format!(
            r#"{{"speed": {{"kind": "tachometer", "wheel_diameter_m": {d}, "pulses_per_rev": 100}},
                "position": {{"kind": "tachometer", "wheel_diameter_m": {d}, "pulses_per_rev": 100}}}}"#
        ));
        let mut s = Sensors::new(&p, 1, &[-1.0], None);
        let (mut xm, mut vm) = ([0.0], [0.0]);
        s.measure(&[-0.74], &[9.0], 0.5, &mut xm, &mut vm);
        // 0.26 m of travel: 2 pulses; 0.2 m over 0.5 s.
        assert!((xm[0] - (-0.8)).abs() < 1e-12, "{xm:?}");
        assert!((vm[0] - 0.4).abs() < 1e-12, "{vm:?}");
        s.measure(&[-0.49], &[9.0], 0.5, &mut xm, &mut vm);
        assert!((xm[0] - (-0.5)).abs() < 1e-12, "{xm:?}");
        assert!((vm[0] - 0.6).abs() < 1e-12, "{vm:?}");
    }

    #[test]
    fn edge_timed_speed_and_odometry_through_the_sensors() {
        // 3 m/s from x0 = −39 m: the edge-timed speed is within a microsecond's worth of
        // the truth and the odometry within a millimetre and 1 cm/s, after the first second.
        let enc = r#""wheel_diameter_m": 0.84, "pulses_per_rev": 200, "timer_resolution_s": 1e-6"#;
        for json in [
            format!(r#"{{"speed": {{"kind": "edge_timed", {enc}}}}}"#),
            format!(r#"{{"odometry": {{{enc}}}}}"#),
        ] {
            let p = params(&json);
            p.validate(1).unwrap();
            assert!(!p.is_ideal());
            let mut s = Sensors::new(&p, 1, &[-39.0], None);
            let (mut xm, mut vm) = ([0.0], [0.0]);
            for k in 0..200 {
                let t = k as f64 * 0.02;
                let x = -39.0 + 3.0 * t;
                s.measure(&[x], &[3.0], 0.02, &mut xm, &mut vm);
                if t > 1.0 {
                    assert!((vm[0] - 3.0).abs() < 1e-2, "{json}, t = {t}: {}", vm[0]);
                    if p.odometry.is_some() {
                        assert!((xm[0] - x).abs() < 1e-3, "t = {t}: {} against {x}", xm[0]);
                    } else {
                        assert_eq!(xm[0], x);
                    }
                }
            }
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        let cases = [
            (
                r#"{"speed": {"kind": "noisy", "noise_std_mps": -1}}"#,
                "sensors.speed.noise_std_mps",
            ),
            (
                r#"{"position": [{"kind": "ideal"}, {"kind": "noisy", "noise_std_m": -0.1}]}"#,
                "sensors.position[1].noise_std_m",
            ),
            (
                r#"{"speed": {"kind": "tachometer", "wheel_diameter_m": 0, "pulses_per_rev": 1}}"#,
                "sensors.speed.wheel_diameter_m",
            ),
            (
                r#"{"position": {"kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 0}}"#,
                "sensors.position.pulses_per_rev",
            ),
            (r#"{"speed": [{"kind": "ideal"}]}"#, "sensors.speed"),
            (
                r#"{"speed": {"kind": "edge_timed", "wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                              "timer_resolution_s": 0}}"#,
                "sensors.speed.timer_resolution_s",
            ),
            (
                r#"{"speed": [{"kind": "ideal"}, {"kind": "edge_timed", "wheel_diameter_m": 0.84,
                              "pulses_per_rev": 200, "timer_resolution_s": -1e-6}]}"#,
                "sensors.speed[1].timer_resolution_s",
            ),
            (
                r#"{"speed": {"kind": "edge_timed", "wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                              "timer_resolution_s": 1e-6, "timeout_s": 0}}"#,
                "sensors.speed.timeout_s",
            ),
            (
                r#"{"odometry": {"wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                                 "timer_resolution_s": 0}}"#,
                "sensors.odometry.timer_resolution_s",
            ),
            (
                r#"{"odometry": [{"wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                                 "timer_resolution_s": 1e-6},
                                {"wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                                 "timer_resolution_s": 1e-6, "jerk_psd": -1}]}"#,
                "sensors.odometry[1].jerk_psd",
            ),
            (
                r#"{"odometry": {"wheel_diameter_m": 0.84, "pulses_per_rev": 200,
                                 "timer_resolution_s": 1e-6},
                    "speed": {"kind": "noisy", "noise_std_mps": 0.01}}"#,
                "sensors.speed",
            ),
        ];
        for (json, field) in cases {
            let e = params(json).validate(2).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{field} = ")), "{json}: {e}");
        }
    }
}

//! Scenario parameters (`train`, `track`, `profile` sections of docs/scenario.md) and their validation.
//!
//! Every struct rejects unknown fields; every number is checked by `validate`, whose errors name
//! the field by its JSON path.

use crate::error::{ModelError, finite, non_negative, positive};
use serde::{Deserialize, Deserializer, Serialize};
use std::f64::consts::FRAC_PI_2;

fn default_g() -> f64 {
    9.8
}

/// A per-unit coefficient: one number for every unit, or an array of exactly n numbers.
///
/// JSON: `2.031` or `[2.031, 2.0, 2.1]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerUnit {
    /// The same value for every unit.
    Scalar(f64),
    /// One value per unit, unit 1 first.
    Each(Vec<f64>),
}

impl PerUnit {
    /// The value for unit `i` (0-based). For [`PerUnit::Each`] `i` must be in range
    /// (guaranteed after [`TrainParams::validate`]).
    pub fn get(&self, i: usize) -> f64 {
        match self {
            PerUnit::Scalar(v) => *v,
            PerUnit::Each(v) => v[i],
        }
    }

    /// Checks the length against `n` and every value with `check`; `field` is the JSON path.
    fn validate(
        &self,
        field: &str,
        n: usize,
        check: fn(&dyn Fn() -> String, f64) -> Result<(), ModelError>,
    ) -> Result<(), ModelError> {
        match self {
            PerUnit::Scalar(v) => check(&|| field.to_string(), *v),
            PerUnit::Each(vs) => {
                if vs.len() != n {
                    return Err(ModelError::invalid(
                        field,
                        format!("an array of {} entries", vs.len()),
                        format!("a number or an array of {n} numbers (one per unit)"),
                    ));
                }
                for (i, v) in vs.iter().enumerate() {
                    check(&|| format!("{field}[{i}]"), *v)?;
                }
                Ok(())
            }
        }
    }
}

impl From<f64> for PerUnit {
    fn from(v: f64) -> Self {
        PerUnit::Scalar(v)
    }
}

// Hand-written rather than `#[serde(untagged)]` so that a wrong type gets a message saying what
// was expected instead of "data did not match any variant".
impl<'de> Deserialize<'de> for PerUnit {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = PerUnit;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an array of numbers (one per unit)")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerUnit, E> {
                Ok(PerUnit::Scalar(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerUnit, E> {
                Ok(PerUnit::Scalar(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerUnit, E> {
                Ok(PerUnit::Scalar(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<PerUnit, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(PerUnit::Each(out))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

fn check_non_negative(field: &dyn Fn() -> String, v: f64) -> Result<(), ModelError> {
    non_negative(field, v)
}

/// The train: docs/model.md#plant and the `train` section of docs/scenario.md#train.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainParams {
    /// Mass m_i of each power unit \[kg\], unit 1 (front) first; n is the length.
    pub masses_kg: Vec<f64>,
    /// Davis coefficient a_i \[N/kg\], literal paper units (docs/model.md#plant).
    pub davis_a: PerUnit,
    /// Davis coefficient b_i \[N·s/(m·kg)\], literal paper units (docs/model.md#plant).
    pub davis_b: PerUnit,
    /// Davis coefficient c_1 \[N·s²/(m²·kg)\] of the aerodynamic drag, which acts on unit 1 with
    /// the whole train's mass (docs/model.md#plant).
    pub davis_c: f64,
    /// Coupler stiffness κ \[N/m\].
    pub coupler_stiffness: f64,
    /// Relaxed spacing S between neighbouring units \[m\].
    pub spacing_m: f64,
    /// Gravitational acceleration g \[m/s²\]; default 9.8 as in the paper.
    #[serde(default = "default_g")]
    pub g: f64,
}

impl TrainParams {
    /// Number of power units n.
    pub fn n(&self) -> usize {
        self.masses_kg.len()
    }

    /// Whole-train mass M = Σ m_i \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.masses_kg.iter().sum()
    }

    /// Checks every field; errors name the JSON path (`train.…`).
    pub fn validate(&self) -> Result<(), ModelError> {
        let n = self.n();
        if n == 0 {
            return Err(ModelError::invalid(
                "train.masses_kg",
                "[]",
                "at least one power unit",
            ));
        }
        for (i, &m) in self.masses_kg.iter().enumerate() {
            positive(|| format!("train.masses_kg[{i}]"), m)?;
        }
        let total = self.total_mass();
        if !total.is_finite() {
            return Err(ModelError::invalid(
                "train.masses_kg",
                format!("a total mass of {total}"),
                "masses whose sum is finite",
            ));
        }
        self.davis_a
            .validate("train.davis_a", n, check_non_negative)?;
        self.davis_b
            .validate("train.davis_b", n, check_non_negative)?;
        non_negative(|| "train.davis_c".into(), self.davis_c)?;
        positive(|| "train.coupler_stiffness".into(), self.coupler_stiffness)?;
        positive(|| "train.spacing_m".into(), self.spacing_m)?;
        positive(|| "train.g".into(), self.g)?;
        Ok(())
    }
}

/// A stretch `[start_m, end_m)` of the line whose conditions differ from the base track.
///
/// Beyond the paper (which keeps the track constant). Positions are along the running direction
/// in the frame of the state: unit 1 starts at x = 0 in the paper case. Each unit feels the
/// segment that contains its own position. A field left out keeps the base track's value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSegment {
    /// Start of the segment \[m\] (inclusive).
    pub start_m: f64,
    /// End of the segment \[m\] (exclusive); must be > `start_m`.
    pub end_m: f64,
    /// Curve length l_r \[m\] on this stretch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve_length_m: Option<f64>,
    /// Curve centre angle α \[rad\] on this stretch (0: straight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve_angle_rad: Option<f64>,
    /// Slope angle θ \[rad\] on this stretch (> 0 uphill, < 0 downhill).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_rad: Option<f64>,
    /// Tunnel length l_s \[m\] on this stretch (0: open air).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tunnel_length_m: Option<f64>,
}

/// The line: docs/model.md#plant additional resistance and the `track` section of docs/scenario.md#track.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackParams {
    /// Curve length l_r \[m\].
    pub curve_length_m: f64,
    /// Curve centre angle α \[rad\].
    pub curve_angle_rad: f64,
    /// Slope angle θ \[rad\] (> 0 uphill).
    pub slope_rad: f64,
    /// Tunnel length l_s \[m\] (0: open air).
    pub tunnel_length_m: f64,
    /// Position-dependent stretches that override the values above; ordered, non-overlapping.
    /// Default: none (the paper's constant track).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<TrackSegment>,
}

fn check_conditions(
    prefix: &str,
    curve_length_m: Option<f64>,
    curve_angle_rad: Option<f64>,
    slope_rad: Option<f64>,
    tunnel_length_m: Option<f64>,
) -> Result<(), ModelError> {
    if let Some(l) = curve_length_m {
        positive(|| format!("{prefix}.curve_length_m"), l)?;
    }
    if let Some(a) = curve_angle_rad {
        non_negative(|| format!("{prefix}.curve_angle_rad"), a)?;
    }
    if let Some(s) = slope_rad {
        if !(s.is_finite() && s.abs() < FRAC_PI_2) {
            return Err(ModelError::invalid(
                format!("{prefix}.slope_rad"),
                s,
                "a finite angle in (-pi/2, pi/2)",
            ));
        }
    }
    if let Some(l) = tunnel_length_m {
        non_negative(|| format!("{prefix}.tunnel_length_m"), l)?;
    }
    Ok(())
}

impl TrackParams {
    /// Checks every field; errors name the JSON path (`track.…`).
    ///
    /// Lengths: `curve_length_m > 0` (it divides), `tunnel_length_m >= 0` (0 means open air);
    /// `curve_angle_rad >= 0`; `|slope_rad| < π/2`; segments have finite `start_m < end_m` and
    /// are sorted and non-overlapping.
    pub fn validate(&self) -> Result<(), ModelError> {
        check_conditions(
            "track",
            Some(self.curve_length_m),
            Some(self.curve_angle_rad),
            Some(self.slope_rad),
            Some(self.tunnel_length_m),
        )?;
        let mut prev_end = f64::NEG_INFINITY;
        for (k, s) in self.segments.iter().enumerate() {
            let p = format!("track.segments[{k}]");
            finite(|| format!("{p}.start_m"), s.start_m)?;
            finite(|| format!("{p}.end_m"), s.end_m)?;
            if s.end_m <= s.start_m {
                return Err(ModelError::invalid(
                    format!("{p}.end_m"),
                    s.end_m,
                    format!("a position > start_m = {}", s.start_m),
                ));
            }
            if s.start_m < prev_end {
                return Err(ModelError::invalid(
                    format!("{p}.start_m"),
                    s.start_m,
                    format!(
                        "a position >= end_m = {prev_end} of track.segments[{}] \
                         (segments sorted and non-overlapping)",
                        k - 1
                    ),
                ));
            }
            prev_end = s.end_m;
            check_conditions(
                &p,
                s.curve_length_m,
                s.curve_angle_rad,
                s.slope_rad,
                s.tunnel_length_m,
            )?;
        }
        Ok(())
    }
}

/// Target profile for unit 1 (docs/model.md#profiles): `{"kind": "trapezoid", …}` or `{"kind": "jerk_limited", …}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProfileParams {
    /// Symmetric trapezoid: accelerate at `accel_mps2`, cruise, brake at `accel_mps2`.
    Trapezoid {
        /// Distance D \[m\].
        distance_m: f64,
        /// Duration T \[s\].
        duration_s: f64,
        /// Acceleration and braking magnitude a \[m/s²\].
        accel_mps2: f64,
    },
    /// Symmetric S-curve with acceleration limit and jerk limit; continuous acceleration.
    JerkLimited {
        /// Distance D \[m\].
        distance_m: f64,
        /// Duration T \[s\].
        duration_s: f64,
        /// Acceleration and braking limit a \[m/s²\].
        accel_mps2: f64,
        /// Jerk limit j \[m/s³\].
        jerk_mps3: f64,
    },
}

impl ProfileParams {
    /// JSON `kind` of the profile.
    pub fn kind(&self) -> &'static str {
        match self {
            ProfileParams::Trapezoid { .. } => "trapezoid",
            ProfileParams::JerkLimited { .. } => "jerk_limited",
        }
    }

    /// Checks that every number is finite and > 0 (reachability is checked by
    /// [`crate::Profile::from_params`]).
    pub fn validate(&self) -> Result<(), ModelError> {
        match *self {
            ProfileParams::Trapezoid {
                distance_m,
                duration_s,
                accel_mps2,
            } => {
                positive(|| "profile.distance_m".into(), distance_m)?;
                positive(|| "profile.duration_s".into(), duration_s)?;
                positive(|| "profile.accel_mps2".into(), accel_mps2)?;
            }
            ProfileParams::JerkLimited {
                distance_m,
                duration_s,
                accel_mps2,
                jerk_mps3,
            } => {
                positive(|| "profile.distance_m".into(), distance_m)?;
                positive(|| "profile.duration_s".into(), duration_s)?;
                positive(|| "profile.accel_mps2".into(), accel_mps2)?;
                positive(|| "profile.jerk_mps3".into(), jerk_mps3)?;
            }
        }
        Ok(())
    }
}

/// Checks actuator health factors ρ (or the controller's belief ρ̂): n entries in (0, 1].
///
/// `field` is the JSON path used in messages, e.g. `faults.rho`.
pub fn validate_rho(field: &str, rho: &[f64], n: usize) -> Result<(), ModelError> {
    if rho.len() != n {
        return Err(ModelError::invalid(
            field,
            format!("an array of {} entries", rho.len()),
            format!("an array of {n} numbers (one per unit)"),
        ));
    }
    for (i, &r) in rho.iter().enumerate() {
        if !(r.is_finite() && r > 0.0 && r <= 1.0) {
            return Err(ModelError::invalid(
                format!("{field}[{i}]"),
                r,
                "a number in (0, 1]",
            ));
        }
    }
    Ok(())
}

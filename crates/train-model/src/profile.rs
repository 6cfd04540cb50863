//! Target profiles for unit 1 (docs/model.md#profiles): (x_r, v_r, a_r) as functions of time.
//!
//! Both profiles are symmetric: an acceleration pulse from 0 to the cruise speed v_c, a cruise,
//! and the mirror image of the pulse, so that x(t) = D − x_acc(T − t) in the braking phase.
//! Everything that does not depend on t is precomputed; [`Profile::sample`] is a few
//! comparisons and a polynomial.

use crate::error::ModelError;
use crate::params::ProfileParams;

/// Target position, speed and acceleration of unit 1 at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// x_r \[m\].
    pub x: f64,
    /// v_r \[m/s\].
    pub v: f64,
    /// a_r \[m/s²\].
    pub a: f64,
}

impl Reference {
    const REST: Reference = Reference {
        x: 0.0,
        v: 0.0,
        a: 0.0,
    };
}

/// Symmetric trapezoid (docs/model.md#profiles): accelerate at a to v_c, cruise, brake at a; D at T.
///
/// v_c = (aT − √((aT)² − 4aD))/2, the smaller root of v² − aTv + aD = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trapezoid {
    distance: f64,
    duration: f64,
    accel: f64,
    cruise: f64,
    t_accel: f64,
    x_accel: f64,
}

impl Trapezoid {
    /// Builds the profile, or [`ModelError::Unreachable`] when (aT)² < 4aD.
    pub fn new(distance_m: f64, duration_s: f64, accel_mps2: f64) -> Result<Self, ModelError> {
        ProfileParams::Trapezoid {
            distance_m,
            duration_s,
            accel_mps2,
        }
        .validate()?;
        let (d, t, a) = (distance_m, duration_s, accel_mps2);
        let disc = (a * t) * (a * t) - 4.0 * a * d;
        if disc < 0.0 {
            return Err(ModelError::Unreachable {
                kind: "trapezoid",
                distance_m: d,
                duration_s: t,
                limits: format!("accel_mps2 = {a}"),
                max_distance_m: a * t * t / 4.0,
                min_duration_s: 2.0 * (d / a).sqrt(),
                alternative: format!(", or accel_mps2 >= {:.6}", 4.0 * d / (t * t)),
            });
        }
        // 2aD/(aT + √disc) equals (aT − √disc)/2 without the cancellation.
        let cruise = 2.0 * a * d / (a * t + disc.sqrt());
        let t_accel = cruise / a;
        Ok(Self {
            distance: d,
            duration: t,
            accel: a,
            cruise,
            t_accel,
            x_accel: 0.5 * cruise * t_accel,
        })
    }

    /// Cruise speed v_c \[m/s\].
    pub fn cruise_speed(&self) -> f64 {
        self.cruise
    }

    /// Duration of the acceleration phase v_c/a \[s\].
    pub fn accel_time(&self) -> f64 {
        self.t_accel
    }

    /// Acceleration magnitude a \[m/s²\].
    pub fn accel(&self) -> f64 {
        self.accel
    }

    #[inline]
    fn pulse(&self, tau: f64) -> Reference {
        Reference {
            x: 0.5 * self.accel * tau * tau,
            v: self.accel * tau,
            a: self.accel,
        }
    }

    /// (x_r, v_r, a_r) at t; (0, 0, 0) for t < 0 and (D, 0, 0) for t ≥ T.
    #[inline]
    pub fn sample(&self, t: f64) -> Reference {
        symmetric_sample(
            t,
            self.distance,
            self.duration,
            self.cruise,
            self.t_accel,
            self.x_accel,
            |tau| self.pulse(tau),
        )
    }
}

/// Symmetric S-curve: jerk-limited acceleration pulse up to v_c (peak acceleration ≤ a), cruise,
/// mirrored braking; a_r is continuous and |ȧ_r| ≤ j.
///
/// With t_a(v) the pulse duration (v/a + a/j if v ≥ a²/j, else 2√(v/j)), the distance is
/// D = v·(T − t_a(v)), strictly increasing in v on the feasible range t_a(v) ≤ T/2, so v_c is
/// unique: closed form on the branch where the pulse reaches a, bisection otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JerkLimited {
    distance: f64,
    duration: f64,
    accel: f64,
    jerk: f64,
    cruise: f64,
    /// Duration of each jerk ramp.
    t_jerk: f64,
    /// Peak acceleration j·t_jerk.
    a_peak: f64,
    /// Duration of the whole pulse.
    t_accel: f64,
    /// Speed and position at the end of the first ramp.
    v_ramp: f64,
    x_ramp: f64,
    x_accel: f64,
}

/// Pulse duration from 0 to speed v with acceleration limit a and jerk limit j.
fn pulse_time(v: f64, a: f64, j: f64) -> f64 {
    if v >= a * a / j {
        v / a + a / j
    } else {
        2.0 * (v / j).sqrt()
    }
}

impl JerkLimited {
    /// Builds the profile, or [`ModelError::Unreachable`] when D > v_max·T/2 (v_max: the speed
    /// whose pulse takes T/2, i.e. no cruise at all).
    pub fn new(
        distance_m: f64,
        duration_s: f64,
        accel_mps2: f64,
        jerk_mps3: f64,
    ) -> Result<Self, ModelError> {
        ProfileParams::JerkLimited {
            distance_m,
            duration_s,
            accel_mps2,
            jerk_mps3,
        }
        .validate()?;
        let (d, t, a, j) = (distance_m, duration_s, accel_mps2, jerk_mps3);
        let v_knee = a * a / j; // slowest cruise speed whose pulse reaches the acceleration limit
        let v_max = if t / 2.0 >= 2.0 * a / j {
            a * (t / 2.0 - a / j)
        } else {
            j * t * t / 16.0
        };
        let d_max = v_max * t / 2.0;
        if d > d_max {
            // Shortest T: the pulse-only profile, D = v·t_a(v).
            let v_knee_dist = v_knee * pulse_time(v_knee, a, j);
            let v_min_t = if d >= v_knee_dist {
                0.5 * a * (-a / j + (a * a / (j * j) + 4.0 * d / a).sqrt())
            } else {
                (0.5 * d * j.sqrt()).powf(2.0 / 3.0)
            };
            return Err(ModelError::Unreachable {
                kind: "jerk_limited",
                distance_m: d,
                duration_s: t,
                limits: format!("accel_mps2 = {a}, jerk_mps3 = {j}"),
                max_distance_m: d_max,
                min_duration_s: 2.0 * pulse_time(v_min_t, a, j),
                alternative: String::new(),
            });
        }
        let dist = |v: f64| v * (t - pulse_time(v, a, j));
        let cruise = if v_knee <= v_max && d >= dist(v_knee) {
            // v²/a − v(T − a/j) + D = 0, smaller root, written without cancellation.
            let p = t - a / j;
            let disc = (p * p - 4.0 * d / a).max(0.0);
            2.0 * d / (p + disc.sqrt())
        } else {
            // Low branch: D = v·T − 2·v^{3/2}/√j is increasing in v on [0, min(v_knee, v_max)].
            let (mut lo, mut hi) = (0.0_f64, v_knee.min(v_max));
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if dist(mid) < d {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let t_accel = pulse_time(cruise, a, j).min(0.5 * t);
        let t_jerk = (a / j).min(0.5 * t_accel);
        let a_peak = j * t_jerk;
        Ok(Self {
            distance: d,
            duration: t,
            accel: a,
            jerk: j,
            cruise,
            t_jerk,
            a_peak,
            t_accel,
            v_ramp: 0.5 * j * t_jerk * t_jerk,
            x_ramp: j * t_jerk * t_jerk * t_jerk / 6.0,
            x_accel: 0.5 * cruise * t_accel,
        })
    }

    /// Cruise speed v_c \[m/s\].
    pub fn cruise_speed(&self) -> f64 {
        self.cruise
    }

    /// Duration of the whole acceleration pulse \[s\].
    pub fn accel_time(&self) -> f64 {
        self.t_accel
    }

    /// Duration of each jerk ramp within the pulse \[s\].
    pub fn jerk_time(&self) -> f64 {
        self.t_jerk
    }

    /// Peak acceleration reached (≤ the acceleration limit) \[m/s²\].
    pub fn peak_accel(&self) -> f64 {
        self.a_peak
    }

    /// Acceleration limit a \[m/s²\].
    pub fn accel(&self) -> f64 {
        self.accel
    }

    /// Jerk limit j \[m/s³\].
    pub fn jerk(&self) -> f64 {
        self.jerk
    }

    #[inline]
    fn pulse(&self, tau: f64) -> Reference {
        let j = self.jerk;
        if tau <= self.t_jerk {
            Reference {
                x: j * tau * tau * tau / 6.0,
                v: 0.5 * j * tau * tau,
                a: j * tau,
            }
        } else if tau <= self.t_accel - self.t_jerk {
            let s = tau - self.t_jerk;
            Reference {
                x: self.x_ramp + self.v_ramp * s + 0.5 * self.a_peak * s * s,
                v: self.v_ramp + self.a_peak * s,
                a: self.a_peak,
            }
        } else {
            // The last ramp is the first one mirrored about the end of the pulse.
            let s = (self.t_accel - tau).max(0.0);
            Reference {
                x: self.x_accel - self.cruise * s + j * s * s * s / 6.0,
                v: self.cruise - 0.5 * j * s * s,
                a: j * s,
            }
        }
    }

    /// (x_r, v_r, a_r) at t; (0, 0, 0) for t < 0 and (D, 0, 0) for t ≥ T.
    #[inline]
    pub fn sample(&self, t: f64) -> Reference {
        symmetric_sample(
            t,
            self.distance,
            self.duration,
            self.cruise,
            self.t_accel,
            self.x_accel,
            |tau| self.pulse(tau),
        )
    }
}

#[inline(always)]
fn symmetric_sample(
    t: f64,
    distance: f64,
    duration: f64,
    cruise: f64,
    t_accel: f64,
    x_accel: f64,
    pulse: impl Fn(f64) -> Reference,
) -> Reference {
    if t >= duration {
        Reference {
            x: distance,
            v: 0.0,
            a: 0.0,
        }
    } else if t < 0.0 || t.is_nan() {
        // Right-continuous at t = 0: the profile starts its first phase at t = 0, so
        // a_r(0) = a (trapezoid), the value the first RK4 stage must see for the feed-forward
        // m·a_r. Before the start (and for NaN) the train is at rest.
        Reference::REST
    } else if t < t_accel {
        pulse(t)
    } else if t <= duration - t_accel {
        Reference {
            x: x_accel + cruise * (t - t_accel),
            v: cruise,
            a: 0.0,
        }
    } else {
        let r = pulse(duration - t);
        Reference {
            x: distance - r.x,
            v: r.v,
            a: -r.a,
        }
    }
}

/// A target profile for unit 1 (docs/model.md#profiles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Profile {
    /// Symmetric trapezoid.
    Trapezoid(Trapezoid),
    /// Jerk-limited S-curve.
    JerkLimited(JerkLimited),
}

impl Profile {
    /// Validates the parameters (errors name `profile.…`) and solves for the cruise speed;
    /// [`ModelError::Unreachable`] when D cannot be reached in T under the limits.
    ///
    /// ```
    /// use train_model::{Profile, ProfileParams};
    /// let p = Profile::from_params(&ProfileParams::Trapezoid {
    ///     distance_m: 2265.3, duration_s: 150.0, accel_mps2: 0.8 }).unwrap();
    /// assert!((p.cruise_speed() - 17.7181).abs() < 1e-4);
    /// let end = p.sample(150.0);
    /// assert_eq!((end.x, end.v, end.a), (2265.3, 0.0, 0.0));
    /// ```
    pub fn from_params(p: &ProfileParams) -> Result<Self, ModelError> {
        match *p {
            ProfileParams::Trapezoid {
                distance_m,
                duration_s,
                accel_mps2,
            } => Trapezoid::new(distance_m, duration_s, accel_mps2).map(Profile::Trapezoid),
            ProfileParams::JerkLimited {
                distance_m,
                duration_s,
                accel_mps2,
                jerk_mps3,
            } => JerkLimited::new(distance_m, duration_s, accel_mps2, jerk_mps3)
                .map(Profile::JerkLimited),
        }
    }

    /// (x_r, v_r, a_r) at t; (0, 0, 0) for t < 0 and (D, 0, 0) for t ≥ T (docs/model.md#profiles).
    #[inline]
    pub fn sample(&self, t: f64) -> Reference {
        match self {
            Profile::Trapezoid(p) => p.sample(t),
            Profile::JerkLimited(p) => p.sample(t),
        }
    }

    /// Duration T \[s\].
    pub fn duration(&self) -> f64 {
        match self {
            Profile::Trapezoid(p) => p.duration,
            Profile::JerkLimited(p) => p.duration,
        }
    }

    /// Distance D \[m\].
    pub fn distance(&self) -> f64 {
        match self {
            Profile::Trapezoid(p) => p.distance,
            Profile::JerkLimited(p) => p.distance,
        }
    }

    /// Cruise speed v_c \[m/s\] (the paper case's design speed v*).
    pub fn cruise_speed(&self) -> f64 {
        match self {
            Profile::Trapezoid(p) => p.cruise,
            Profile::JerkLimited(p) => p.cruise,
        }
    }
}

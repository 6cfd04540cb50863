//! The odometry estimator: a Kalman filter that fuses an encoder's edges into the position and
//! speed the controller uses (`docs/scenario.md#odometry`, `docs/deployment.md#ato-speed`).
//!
//! State ξ = [s, v, a] (travel since the start, speed, acceleration), constant-acceleration
//! model driven by white jerk of spectral density q (`jerk_psd`), over a controller period h:
//!
//! ξ⁺ = F ξ, F = [[1, h, h²/2], [0, 1, h], [0, 0, 1]],
//! Q = q·[[h⁵/20, h⁴/8, h³/6], [h⁴/8, h³/3, h²/2], [h³/6, h²/2, h]].
//!
//! At every sample, after the prediction, from the [`EdgeTimer`]'s reading (τ = t − t_e, with
//! t_e the latched edge time plus half a timer tick, the middle of where the edge can be):
//! - **a new edge**: its level L is the travel at t_e, z = L with
//!   H = [1, −τ, τ²/2] (the state at t carried back to t_e under constant acceleration) and
//!   R = σ_s² + (v̂·q_t)²/12 (σ_s = `position_std_m`; the timer's tick q_t seen as a travel).
//!   When the timer also has a speed (the mean v̄ over the earlier edge t_r … t_e), z = v̄ with
//!   H = [0, 1, −(t − (t_r + t_e)/2)] (under constant acceleration the mean speed over an
//!   interval is the speed at its middle) and R = σ_v² + v̄²·q_t²/(6·(t_e − t_r)²)
//!   (σ_v = `speed_std_mps`; two latched ends).
//! - **no new edge**: the count c says s ∈ [c·p, (c+1)·p]; an estimate outside is projected
//!   onto the violated bound (a measurement of the bound with R = (10⁻³·p)²: the projection of a
//!   constrained Kalman filter). When the timer's reading is stale (no edge for longer than the
//!   last interval), the speed is likewise kept in [0, p/τ] in the direction of the last edge,
//!   the timer's upper bound; after the timer's timeout the train stands: v = 0 and a = 0 are
//!   measured with R = (10⁻⁶)².
//!
//! Every update is a scalar measurement in Joseph form, P ← (I − kH) P (I − kH)ᵀ + k R kᵀ, on
//! fixed-size arrays: deterministic and allocation-free. The start is known: ξ = 0 with
//! P = diag((10⁻³ m)², (10⁻³ m/s)², (10⁻² m/s²)²).

use serde::{Deserialize, Serialize};

use super::edge::{EdgeTimer, Reading};

/// Default `jerk_psd` \[m²/s⁵\] (a round figure, not tuned: `docs/deployment.md#ato-speed`).
pub const JERK_PSD: f64 = 1.0;
/// Default `position_std_m` \[m\].
pub const POSITION_STD_M: f64 = 1e-3;
/// Default `speed_std_mps` \[m/s\].
pub const SPEED_STD_MPS: f64 = 1e-2;
/// Default timeout of edge-timed speeds, `timeout_s` \[s\].
pub const EDGE_TIMEOUT_S: f64 = 1.0;

/// `sensors.odometry`: an encoder with an edge timer and the Kalman filter fusing them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OdometryParams {
    /// Wheel diameter \[m\] (> 0).
    pub wheel_diameter_m: f64,
    /// Encoder pulses per wheel revolution (≥ 1).
    pub pulses_per_rev: u32,
    /// Resolution of the edge timer \[s\] (> 0).
    pub timer_resolution_s: f64,
    /// No edge for this long: standing \[s\] (> 0; default [`EDGE_TIMEOUT_S`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout_s: Option<f64>,
    /// Spectral density q of the model's white jerk \[m²/s⁵\] (> 0; default [`JERK_PSD`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jerk_psd: Option<f64>,
    /// σ of an edge's position beyond the timer \[m\] (> 0; default [`POSITION_STD_M`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_std_m: Option<f64>,
    /// σ of an edge-timed speed beyond the timer \[m/s\] (> 0; default [`SPEED_STD_MPS`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_std_mps: Option<f64>,
}

impl OdometryParams {
    /// Travel per pulse πD/P \[m\].
    pub fn pulse_m(&self) -> f64 {
        std::f64::consts::PI * self.wheel_diameter_m / self.pulses_per_rev as f64
    }
}

/// Variance of the projections onto a bound, relative to the bound's scale.
const PROJECTION_REL: f64 = 1e-3;
/// σ of the standstill measurements after the timeout.
const STANDSTILL_STD: f64 = 1e-6;

/// The estimator of one unit.
#[derive(Clone, Debug)]
pub(crate) struct Odometry {
    timer: EdgeTimer,
    q: f64,
    r_s: f64,
    r_v: f64,
    /// [s, v, a].
    xi: [f64; 3],
    P: [[f64; 3]; 3],
    t_prev: Option<f64>,
}

impl Odometry {
    /// The estimator of `p` (validated) at rest at travel 0.
    pub fn new(p: &OdometryParams) -> Self {
        Self {
            timer: EdgeTimer::new(
                p.pulse_m(),
                p.timer_resolution_s,
                p.timeout_s.unwrap_or(EDGE_TIMEOUT_S),
            ),
            q: p.jerk_psd.unwrap_or(JERK_PSD),
            r_s: p.position_std_m.unwrap_or(POSITION_STD_M).powi(2),
            r_v: p.speed_std_mps.unwrap_or(SPEED_STD_MPS).powi(2),
            xi: [0.0; 3],
            P: [[1e-6, 0.0, 0.0], [0.0, 1e-6, 0.0], [0.0, 0.0, 1e-4]],
            t_prev: None,
        }
    }

    /// The sample at time `t` with the true travel `s` and speed `v`: the estimated travel and
    /// speed. Allocation-free.
    pub fn sample(&mut self, t: f64, s: f64, v: f64) -> (f64, f64) {
        let reading = self.timer.sample(t, s, v);
        if let Some(t0) = self.t_prev {
            self.predict(t - t0);
        }
        self.t_prev = Some(t);
        let p = self.timer.pulse_m();
        let q_t = self.timer.resolution_s();
        match reading {
            Reading::Fresh { edge, speed } => {
                let te = edge.t_s + 0.5 * q_t;
                let tau = t - te;
                let r = self.r_s + (self.xi[1] * q_t).powi(2) / 12.0;
                self.update([1.0, -tau, 0.5 * tau * tau], edge.level_m, r);
                if let Some((tr, vbar)) = speed {
                    let span = (edge.t_s - tr).max(q_t);
                    let mid = 0.5 * (tr + edge.t_s) + 0.5 * q_t;
                    let r = self.r_v + vbar * vbar * q_t * q_t / (6.0 * span * span);
                    self.update([0.0, 1.0, -(t - mid)], vbar, r);
                }
            }
            other => {
                let c = (s / p).floor();
                self.keep_within(0, c * p, (c + 1.0) * p, PROJECTION_REL * p);
                match other {
                    Reading::Stale { edge, bound } => {
                        let (lo, hi) = if edge.dir > 0.0 {
                            (0.0, bound)
                        } else {
                            (-bound, 0.0)
                        };
                        self.keep_within(1, lo, hi, PROJECTION_REL * bound);
                    }
                    Reading::TimedOut { .. } => {
                        let r = STANDSTILL_STD * STANDSTILL_STD;
                        self.update([0.0, 1.0, 0.0], 0.0, r);
                        self.update([0.0, 0.0, 1.0], 0.0, r);
                    }
                    _ => {}
                }
            }
        }
        (self.xi[0], self.xi[1])
    }

    /// ξ ← F ξ, P ← F P Fᵀ + Q over `h`.
    fn predict(&mut self, h: f64) {
        let (h2, h3) = (h * h, h * h * h);
        let F = [[1.0, h, 0.5 * h2], [0.0, 1.0, h], [0.0, 0.0, 1.0]];
        let q = self.q;
        let Q = [
            [q * h3 * h2 / 20.0, q * h2 * h2 / 8.0, q * h3 / 6.0],
            [q * h2 * h2 / 8.0, q * h3 / 3.0, q * h2 / 2.0],
            [q * h3 / 6.0, q * h2 / 2.0, q * h],
        ];
        self.xi = mat_vec(&F, &self.xi);
        let FP = mat_mul(&F, &self.P);
        let mut P = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let mut acc = 0.0;
                for k in 0..3 {
                    acc += FP[i][k] * F[j][k];
                }
                P[i][j] = acc + Q[i][j];
            }
        }
        self.P = P;
    }

    /// Projects component `c` of the estimate onto [lo, hi] when it is outside.
    fn keep_within(&mut self, c: usize, lo: f64, hi: f64, std: f64) {
        let mut H = [0.0; 3];
        H[c] = 1.0;
        let r = std * std;
        if self.xi[c] < lo {
            self.update(H, lo, r);
        } else if self.xi[c] > hi {
            self.update(H, hi, r);
        }
    }

    /// The scalar measurement z = H ξ + noise of variance r, in Joseph form.
    fn update(&mut self, H: [f64; 3], z: f64, r: f64) {
        let PH = mat_vec(&self.P, &H);
        let s = dot(&H, &PH) + r;
        if !(s.is_finite() && s > 0.0) {
            return;
        }
        let k = [PH[0] / s, PH[1] / s, PH[2] / s];
        let innov = z - dot(&H, &self.xi);
        for i in 0..3 {
            self.xi[i] += k[i] * innov;
        }
        // A = I − k Hᵀ; P ← A P Aᵀ + r k kᵀ.
        let mut A = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                A[i][j] = if i == j { 1.0 } else { 0.0 } - k[i] * H[j];
            }
        }
        let AP = mat_mul(&A, &self.P);
        let mut P = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let mut acc = 0.0;
                for m in 0..3 {
                    acc += AP[i][m] * A[j][m];
                }
                P[i][j] = acc + r * k[i] * k[j];
            }
        }
        self.P = P;
    }
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn mat_vec(M: &[[f64; 3]; 3], x: &[f64; 3]) -> [f64; 3] {
    [dot(&M[0], x), dot(&M[1], x), dot(&M[2], x)]
}

#[inline]
fn mat_mul(A: &[[f64; 3]; 3], B: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut C = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            C[i][j] = A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j];
        }
    }
    C
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(q_t: f64) -> OdometryParams {
        OdometryParams {
            wheel_diameter_m: 0.84,
            pulses_per_rev: 200,
            timer_resolution_s: q_t,
            timeout_s: None,
            jerk_psd: None,
            position_std_m: None,
            speed_std_mps: None,
        }
    }

    #[test]
    fn converges_on_a_ramp() {
        // Accelerate at 0.7 m/s² from rest for 20 s, 20 ms samples, 1 µs timer: after a few
        // seconds the estimate is within a millimetre and a few mm/s of the truth.
        let mut o = Odometry::new(&params(1e-6));
        let a = 0.7;
        let mut worst = (0.0f64, 0.0f64);
        for k in 0..=1000 {
            let t = k as f64 * 0.02;
            let (s, v) = (0.5 * a * t * t, a * t);
            let (s_hat, v_hat) = o.sample(t, s, v);
            if t >= 5.0 {
                worst.0 = worst.0.max((s_hat - s).abs());
                worst.1 = worst.1.max((v_hat - v).abs());
            }
        }
        assert!(worst.0 < 1e-3, "position error {:e}", worst.0);
        assert!(worst.1 < 5e-3, "speed error {:e}", worst.1);
        assert!((o.xi[2] - a).abs() < 0.05, "acceleration {}", o.xi[2]);
    }

    #[test]
    fn stands_still_after_a_stop() {
        // Brake at 1 m/s² from 2 m/s to a stop at t = 2 s, then stand 3 s.
        let mut o = Odometry::new(&params(1e-6));
        let p = params(1e-6).pulse_m();
        let mut last = (0.0, 0.0);
        for k in 0..=250 {
            let t = k as f64 * 0.02;
            let (s, v) = if t < 2.0 {
                (2.0 * t - 0.5 * t * t, 2.0 - t)
            } else {
                (2.0, 0.0)
            };
            last = o.sample(t, s, v);
            if t > 2.0 {
                assert!(
                    last.1.abs() <= p / (t - 2.0) + 1e-3,
                    "t = {t}: v̂ = {}",
                    last.1
                );
            }
        }
        assert!((last.0 - 2.0).abs() < p, "s = {}", last.0);
        assert!(last.1.abs() < 1e-5, "v = {}", last.1);
    }

    #[test]
    fn same_inputs_same_bits() {
        let run = || {
            let mut o = Odometry::new(&params(1e-5));
            (0..500)
                .map(|k| {
                    let t = k as f64 * 0.02;
                    let (s, v) =
                        o.sample(t, 3.0 * t + (t * 0.7).sin(), 3.0 + 0.7 * (t * 0.7).cos());
                    (s.to_bits(), v.to_bits())
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
    }
}

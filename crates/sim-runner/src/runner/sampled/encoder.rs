//! The controller's estimate from a counted position (`controller.encoder_model`,
//! `docs/deployment.md#encoder-model`).
//!
//! A count c of whole pulses p̂ says only that the travel s is in [c·p̂, (c+1)·p̂). The
//! controller keeps its own travel ŝ, dead-reckoned from the speeds it uses (trapezoidal over
//! the period) and projected onto that interval at every sample:
//!
//! ŝ_k = clamp(ŝ_{k−1} + T_s·(v̂_{k−1} + v̂_k)/2, c_k·p̂, (c_k + 1)·p̂), ŝ_0 = c_0·p̂
//!
//! (the start is at an edge, as the counts start there). Its error stays below one pulse
//! whatever the speeds' error, and every sample whose interval cuts the prediction pulls it
//! towards the truth: at speed the fraction of a pulse travelled changes from sample to
//! sample, so the error settles well below the p̂/2 the count lags on average.
//!
//! With a window of W samples the speed v̂ is the count's difference over the last h =
//! min(k, W) samples led by the reference's acceleration over half of them,
//! v̂_k = (c_k − c_{k−h})·p̂/(h·T_s) + a_r(t_k)·h·T_s/2 (the mean speed over an interval is the
//! speed at its middle under constant acceleration), instead of the measured speed; at k = 0
//! the measured speed.
//!
//! Buffers are allocated once; [`EncoderEstimate::apply`] allocates nothing.

use crate::blocks::encoder_model::EncoderModelParams;

/// The estimate of every unit, with its state.
#[derive(Clone, Debug)]
pub(super) struct EncoderEstimate {
    /// p̂ \[m\].
    pulse: f64,
    /// T_s \[s\].
    period: f64,
    /// W (0: the measured speed).
    window: usize,
    /// ŝ of the previous sample (travel since the start).
    s_hat: Vec<f64>,
    /// v̂ of the previous sample.
    v_prev: Vec<f64>,
    /// With a window: the counts of the last W + 1 samples (ring, sample-major).
    counts: Vec<f64>,
    /// Index of the next sample.
    k: usize,
    /// The estimate of the latest sample: absolute positions and speeds.
    x: Vec<f64>,
    v: Vec<f64>,
}

impl EncoderEstimate {
    /// The estimate of `n` units for a controller of period `period`.
    pub(super) fn new(p: &EncoderModelParams, n: usize, period: f64) -> Self {
        let window = p.window_samples(period);
        Self {
            pulse: p.pulse_m(),
            period,
            window,
            s_hat: vec![0.0; n],
            v_prev: vec![0.0; n],
            counts: if window > 0 {
                vec![0.0; (window + 1) * n]
            } else {
                Vec::new()
            },
            k: 0,
            x: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    /// The estimated absolute positions of the latest sample \[m\].
    #[inline(always)]
    pub(super) fn x(&self) -> &[f64] {
        &self.x
    }

    /// The speeds of the latest sample \[m/s\] (measured, or from the count's window).
    #[inline(always)]
    pub(super) fn v(&self) -> &[f64] {
        &self.v
    }

    /// The estimate ([`Self::x`], [`Self::v`]) from the measured absolute positions `x_m`
    /// (counts, x(0) + c·p̂) and speeds `v_m`; `offset` = (i−1)·S (so x_i(0) = −offset_i),
    /// `a_r` the reference's acceleration at the sample.
    #[inline(always)]
    pub(super) fn apply(&mut self, x_m: &[f64], v_m: &[f64], offset: &[f64], a_r: f64) {
        let n = self.s_hat.len();
        let (p, t_s, k, w) = (self.pulse, self.period, self.k, self.window);
        for i in 0..n {
            // The count itself (the measured travel is c·p̂ up to rounding).
            let c = ((x_m[i] + offset[i]) / p).round();
            let v = if w == 0 {
                v_m[i]
            } else {
                self.counts[(k % (w + 1)) * n + i] = c;
                if k == 0 {
                    v_m[i]
                } else {
                    let h = k.min(w);
                    let old = self.counts[((k - h) % (w + 1)) * n + i];
                    let span = h as f64 * t_s;
                    (c - old) * p / span + a_r * (0.5 * span)
                }
            };
            let (lo, hi) = (c * p, (c + 1.0) * p);
            let s = if k == 0 {
                lo
            } else {
                // Not f64::clamp: a diverging run's NaN must not panic here (the loops
                // report the divergence).
                let pred = self.s_hat[i] + 0.5 * t_s * (self.v_prev[i] + v);
                if pred < lo {
                    lo
                } else if pred > hi {
                    hi
                } else {
                    pred
                }
            };
            self.s_hat[i] = s;
            self.v_prev[i] = v;
            self.x[i] = s - offset[i];
            self.v[i] = v;
        }
        self.k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(window: Option<f64>) -> EncoderModelParams {
        // p̂ = 0.1 m exactly.
        EncoderModelParams {
            wheel_diameter_m: 10.0 / std::f64::consts::PI,
            pulses_per_rev: 100,
            speed_window_s: window,
        }
    }

    /// At a steady 3.03 m/s, with speeds biased by ±5 cm/s (1 mm of dead-reckoning drift per
    /// sample), the estimate of a 0.1 m count stays inside the count's interval and its mean
    /// error is under a quarter of the count's (which lags by 5 cm on average); with the true
    /// speed it is exact.
    #[test]
    fn dead_reckoning_inside_the_count_bounds_the_drift() {
        for bias in [0.0, 0.05, -0.05] {
            let mut e = EncoderEstimate::new(&params(None), 1, 0.02);
            let (v, off) = (3.03, 39.0);
            let (mut est, mut count) = (0.0, 0.0);
            for k in 0..300 {
                let s = v * k as f64 * 0.02;
                let c = (s / 0.1).floor();
                e.apply(&[c * 0.1 - off], &[v + bias], &[off], 0.0);
                let s_hat = e.x()[0] + off;
                assert!(s_hat >= c * 0.1 - 1e-9 && s_hat <= (c + 1.0) * 0.1 + 1e-9);
                if k >= 50 {
                    est += (s_hat - s).abs();
                    count += (c * 0.1 - s).abs();
                }
            }
            if bias == 0.0 {
                assert!(est < 1e-9, "{est}");
            }
            assert!(est < 0.25 * count, "bias {bias}: {est} against {count}");
        }
    }

    /// With a window, the speed is the count's difference led by the acceleration: under a
    /// constant acceleration it is within a pulse per window of the truth.
    #[test]
    fn windowed_count_speed_follows_the_acceleration() {
        let mut e = EncoderEstimate::new(&params(Some(0.2)), 1, 0.02);
        let a = 0.7;
        for k in 0..300 {
            let t = k as f64 * 0.02;
            let s = 0.5 * a * t * t;
            let c = (s / 0.1).floor();
            e.apply(&[c * 0.1], &[0.0], &[0.0], a);
            if k >= 10 {
                let v = e.v()[0];
                assert!((v - a * t).abs() <= 0.1 / 0.2 + 1e-9, "t = {t}: {v}");
            }
        }
    }
}

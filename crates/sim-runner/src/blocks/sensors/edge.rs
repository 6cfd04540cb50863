//! Pulse-edge timing of an incremental encoder: the speed an ATO measures
//! (`docs/scenario.md#edge-timed`, `docs/deployment.md#ato-speed`).
//!
//! The encoder gives one pulse per travel p = πD/P; the count is ⌊s/p⌋ of the travel s since
//! the start (signed, as the position tachometer counts). An **edge** is a change of the count:
//! upwards into count c where s reaches the level c·p, downwards into c where s falls below
//! (c + 1)·p. A free-running timer of resolution q latches the time of every edge as
//! ⌊t/q⌋·q; the controller reads the same timer at its samples.
//!
//! **Where the edges are.** The sensor sees the true travel s and speed v at the controller
//! samples t_{k−1}, t_k. Between them the trajectory is taken to be the cubic Hermite
//! interpolant of (s, v) at both ends (exact for any cubic; its error is at most
//! T⁴/384·max|s⁗|, below 10⁻⁸ m for a metro's jerks at T = 20 ms, far below a pulse). When
//! ⌊s/p⌋ differs at the two samples, the time of the last level crossed is found by 60 steps of
//! bisection on that cubic (deterministic; the only crossing when the cubic is monotone over the
//! period). A pulse entered and left again within one period is not seen.
//!
//! **The speed** at sample k, with t_e the latched time and L the level of the last edge up to
//! t_k, and t_r, L_r those of the last edge up to t_{k−1} (M/T method: all the edges of the
//! period, over the time they span):
//! - new edges in the period and an earlier edge: v = (L − L_r) / max(t_e − t_r, q), the mean
//!   speed between the two edges (one pulse interval at low speed, every pulse of the period at
//!   speed). The last interval is Δ = max(t_e − t_r, q) / (edges in the period).
//! - no edge yet, or only the first one: v = 0 (no interval has been timed).
//! - no new edge, τ = t_k − t_e (both latched): v is held while τ ≤ Δ; then it is the bound
//!   sign·min(|v_last|, p/τ) (no edge for τ means less than one pulse of travel); it is 0 once
//!   τ > `timeout_s`.

/// An edge: latched time \[s\], level \[m\] of travel and direction (±1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Edge {
    /// ⌊t/q⌋·q of the crossing.
    pub t_s: f64,
    /// The level crossed (a multiple of p).
    pub level_m: f64,
    /// +1 forwards, −1 backwards.
    pub dir: f64,
}

/// What the timer says at one controller sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Reading {
    /// No edge has been timed yet (speed 0).
    NoInterval,
    /// New edges in the period: the last edge and, when an earlier edge exists, the speed
    /// between the earlier and the last (`ref_t_s` is the earlier edge's latched time).
    Fresh {
        /// The last edge of the period.
        edge: Edge,
        /// (the earlier edge's latched time, the mean speed since it), if there was one.
        speed: Option<(f64, f64)>,
    },
    /// No new edge, within the last interval: the last speed is held.
    Held,
    /// No new edge for longer than the last interval: |v| below `bound` since the last edge.
    Stale {
        /// The last edge.
        edge: Edge,
        /// p/τ \[m/s\].
        bound: f64,
    },
    /// No new edge for longer than the timeout: standing.
    TimedOut {
        /// The last edge.
        edge: Edge,
        /// p/τ \[m/s\].
        bound: f64,
    },
}

/// Bisection steps on the Hermite cubic (2⁻⁶⁰ of a period).
const BISECTION_STEPS: usize = 60;

/// The edge timer of one encoder.
#[derive(Clone, Debug)]
pub(crate) struct EdgeTimer {
    /// p = πD/P \[m\].
    pulse_m: f64,
    /// q \[s\].
    resolution_s: f64,
    /// Speed 0 after this long without an edge \[s\].
    timeout_s: f64,
    /// (t, s, v) of the previous sample.
    prev: Option<(f64, f64, f64)>,
    /// The last edge timed.
    last: Option<Edge>,
    /// Whether a speed has been timed (two edges seen).
    timed: bool,
    /// The last per-pulse interval Δ \[s\] (∞ before two edges).
    interval_s: f64,
    /// The speed of the last fresh reading \[m/s\].
    timed_mps: f64,
    /// The current output \[m/s\].
    out_mps: f64,
}

impl EdgeTimer {
    /// A timer for pulses of `pulse_m` with resolution `resolution_s` and timeout `timeout_s`.
    pub fn new(pulse_m: f64, resolution_s: f64, timeout_s: f64) -> Self {
        Self {
            pulse_m,
            resolution_s,
            timeout_s,
            prev: None,
            last: None,
            timed: false,
            interval_s: f64::INFINITY,
            timed_mps: 0.0,
            out_mps: 0.0,
        }
    }

    /// p \[m\].
    pub fn pulse_m(&self) -> f64 {
        self.pulse_m
    }

    /// The timer's latched value of `t`.
    #[inline]
    pub fn latch(&self, t: f64) -> f64 {
        (t / self.resolution_s).floor() * self.resolution_s
    }

    /// The timer's resolution q \[s\].
    pub fn resolution_s(&self) -> f64 {
        self.resolution_s
    }

    /// The edge-timed speed after the last [`EdgeTimer::sample`] \[m/s\].
    pub fn speed_mps(&self) -> f64 {
        self.out_mps
    }

    /// The sample at time `t` with the true travel `s` and speed `v`. Allocation-free.
    pub fn sample(&mut self, t: f64, s: f64, v: f64) -> Reading {
        let p = self.pulse_m;
        let fresh = match self.prev {
            Some((t0, s0, v0)) => {
                let (c0, c1) = ((s0 / p).floor(), (s / p).floor());
                (c0 != c1).then(|| {
                    let up = c1 > c0;
                    let level = if up { c1 * p } else { (c1 + 1.0) * p };
                    let te = crossing(t0, s0, v0, t, s, v, level, up);
                    let edge = Edge {
                        t_s: self.latch(te),
                        level_m: level,
                        dir: if up { 1.0 } else { -1.0 },
                    };
                    (edge, (c1 - c0).abs())
                })
            }
            None => None,
        };
        self.prev = Some((t, s, v));
        let reading = match (fresh, self.last) {
            (Some((edge, count)), earlier) => {
                self.last = Some(edge);
                let speed = earlier.map(|r| {
                    let span = (edge.t_s - r.t_s).max(self.resolution_s);
                    self.interval_s = span / count;
                    self.timed = true;
                    self.timed_mps = (edge.level_m - r.level_m) / span;
                    self.out_mps = self.timed_mps;
                    (r.t_s, self.timed_mps)
                });
                Reading::Fresh { edge, speed }
            }
            (None, None) => Reading::NoInterval,
            (None, Some(edge)) => {
                let tau = self.latch(t) - edge.t_s;
                let bound = if tau > 0.0 { p / tau } else { f64::INFINITY };
                if tau > self.timeout_s {
                    self.out_mps = 0.0;
                    Reading::TimedOut { edge, bound }
                } else if !self.timed {
                    Reading::NoInterval
                } else if tau > self.interval_s {
                    self.out_mps = edge.dir * self.timed_mps.abs().min(bound);
                    Reading::Stale { edge, bound }
                } else {
                    Reading::Held
                }
            }
        };
        if !self.timed {
            self.out_mps = 0.0;
        }
        reading
    }
}

/// The time in [t0, t1] at which the cubic Hermite interpolant of (s0, v0), (s1, v1) passes
/// `level` (upwards: reaches it; downwards: falls below it), by bisection.
#[allow(clippy::too_many_arguments)]
#[inline]
fn crossing(t0: f64, s0: f64, v0: f64, t1: f64, s1: f64, v1: f64, level: f64, up: bool) -> f64 {
    let h = t1 - t0;
    let at = |th: f64| {
        let th2 = th * th;
        let th3 = th2 * th;
        let h00 = 2.0 * th3 - 3.0 * th2 + 1.0;
        let h10 = th3 - 2.0 * th2 + th;
        let h01 = -2.0 * th3 + 3.0 * th2;
        let h11 = th3 - th2;
        h00 * s0 + h10 * h * v0 + h01 * s1 + h11 * h * v1
    };
    let past = |th: f64| {
        let s = at(th);
        if up { s >= level } else { s < level }
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if past(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    t0 + hi * h
}

#[cfg(test)]
mod tests {
    use super::*;

    /// p = 0.1 m exactly.
    const P: f64 = 0.1;

    #[test]
    fn constant_speed_is_timed_within_the_timer_quantum() {
        // 1 µs timer; 20 ms samples; 7.3 m/s: about 1.46 pulses a period, so one or two edges.
        for &(v, q) in &[(7.3, 1e-6), (0.37, 1e-6), (15.0, 1e-5), (2.0, 1e-3)] {
            let mut e = EdgeTimer::new(P, q, 1.0);
            let mut seen = 0;
            for k in 0..500 {
                let t = k as f64 * 0.02;
                if let Reading::Fresh { speed: Some(_), .. } = e.sample(t, 0.013 + v * t, v) {
                    seen += 1;
                }
                if k > 100 {
                    // The span of the edges is latched at both ends: within one tick of the
                    // true span, so the speed is within v·q/(span − q) of v.
                    let span_min = P / v;
                    let tol = v * q / (span_min - q) + 1e-12;
                    assert!(
                        (e.speed_mps() - v).abs() <= tol,
                        "v = {v}, q = {q}, k = {k}: {} (tol {tol})",
                        e.speed_mps()
                    );
                }
            }
            assert!(seen > 10, "v = {v}: {seen} timed edges");
        }
    }

    #[test]
    fn the_timer_quantum_shows() {
        // With a coarse timer (1 ms) the speed at 4.7 m/s (21 ms a pulse) is not exact: the
        // latched spans are whole milliseconds.
        let v = 4.7;
        let mut e = EdgeTimer::new(P, 1e-3, 1.0);
        let mut errs = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 0.02;
            e.sample(t, v * t, v);
            if k > 10 {
                errs.push(e.speed_mps() - v);
            }
        }
        let max = errs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(max > 1e-4, "quantisation visible: {max}");
        assert!(max < v * 1e-3 / (P / v - 1e-3), "within the quantum: {max}");
    }

    #[test]
    fn stale_edges_at_standstill_decay_then_read_zero() {
        // Brake from 1.1 m/s at 1.1 m/s² to a stop at t = 1 s (s = 0.55 m), then stand.
        let mut e = EdgeTimer::new(P, 1e-6, 0.8);
        let traj = |t: f64| {
            if t < 1.0 {
                (1.1 * t - 0.55 * t * t, 1.1 - 1.1 * t)
            } else {
                (0.55, 0.0)
            }
        };
        let mut out = Vec::new();
        for k in 0..150 {
            let t = k as f64 * 0.02;
            let (s, v) = traj(t);
            let r = e.sample(t, s, v);
            out.push((t, e.speed_mps(), r));
        }
        // The last edge: the level 0.5 m, at t = 1 − √(1/11).
        let last = out
            .iter()
            .rev()
            .find_map(|(_, _, r)| match r {
                Reading::Fresh { edge, .. } => Some(*edge),
                _ => None,
            })
            .unwrap();
        assert!((last.level_m - 0.5).abs() < 1e-12, "{last:?}");
        let t_last = 1.0 - (1.0f64 / 11.0).sqrt();
        assert!(
            (last.t_s - t_last).abs() <= 1e-6,
            "{} against {t_last}",
            last.t_s
        );
        // While stale the reading is the bound p/τ, decreasing; after the timeout, 0.
        let mut prev = f64::INFINITY;
        let mut stale = 0;
        for &(t, v, r) in &out {
            match r {
                Reading::Stale { bound, edge } => {
                    stale += 1;
                    assert!(v <= prev && v > 0.0, "t = {t}: {v} after {prev}");
                    assert_eq!(v, bound, "t = {t}");
                    assert!(((e.latch(t) - edge.t_s) * v - P).abs() < 1e-12, "t = {t}");
                    prev = v;
                }
                Reading::TimedOut { .. } => assert_eq!(v, 0.0, "t = {t}"),
                _ => {}
            }
        }
        assert!(stale > 10, "{stale} stale samples");
        let (t_end, v_end, r_end) = *out.last().unwrap();
        assert_eq!(v_end, 0.0);
        assert!(
            matches!(r_end, Reading::TimedOut { .. }),
            "t = {t_end}: {r_end:?}"
        );
    }

    #[test]
    fn reversal_over_one_level_reads_zero_speed() {
        let mut e = EdgeTimer::new(P, 1e-6, 5.0);
        // Up through 0.1 m and 0.2 m, then back through 0.2 m.
        for (t, s, v) in [
            (0.0, 0.05, 0.5),
            (0.2, 0.15, 0.5),
            (0.4, 0.25, 0.0),
            (0.6, 0.19, -0.3),
        ] {
            e.sample(t, s, v);
        }
        assert_eq!(e.speed_mps(), 0.0);
    }

    #[test]
    fn hermite_crossing_is_exact_for_a_cubic() {
        // s(t) = t³ on [0, 1] (v = 3t²): 0.125 is reached at t = 0.5.
        let t = crossing(0.0, 0.0, 0.0, 1.0, 1.0, 3.0, 0.125, true);
        assert!((t - 0.5).abs() < 1e-15, "{t}");
        let t = crossing(2.0, 1.0, -3.0, 3.0, 0.0, 0.0, 0.125, false);
        // s = (3 − t)³: below 0.125 after t = 2.5.
        assert!((t - 2.5).abs() < 1e-15, "{t}");
    }
}

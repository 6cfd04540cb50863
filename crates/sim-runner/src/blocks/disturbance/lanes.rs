//! W compiled disturbances of one scenario (one per run, differing only in their seed's draws),
//! evaluated together into component-major lanes: `out[i][l]` = O_i(t) of lane `l`.
//!
//! Each lane is evaluated by the scalar code of [`Disturbance::eval`] (the same `sin`/`cos` and
//! Catmull–Rom calls, the same accumulation order), so lane `l` equals `lanes[l].eval(t)` bit
//! for bit.

use super::{Disturbance, Shape};

/// W disturbances compiled from the same parameters for the same n and horizon.
pub(crate) struct DisturbanceLanes<'a, const W: usize> {
    lanes: [&'a Disturbance; W],
    /// Every term is zero outside [from, to] (the union of their windows, which depend on the
    /// parameters only, not on the seed), so O = 0 there without looking at the terms.
    from: f64,
    to: f64,
}

impl<'a, const W: usize> DisturbanceLanes<'a, W> {
    /// The lanes; every disturbance must come from the same parameters, n and horizon (only the
    /// seed may differ).
    pub(crate) fn new(lanes: [&'a Disturbance; W]) -> Self {
        debug_assert!(lanes.iter().all(|d| d.terms.len() == lanes[0].terms.len()));
        let (mut from, mut to) = (f64::INFINITY, f64::NEG_INFINITY);
        for term in lanes.first().map_or(&[][..], |d| &d.terms[..]) {
            let (on, off) = match term.shape {
                Shape::Sine { on, off, .. }
                | Shape::Step { on, off, .. }
                | Shape::Ramp { on, off, .. }
                | Shape::Noise { on, off, .. } => (on, off),
                Shape::Gust { on, len, .. } => (on, on + len),
            };
            from = from.min(on);
            to = to.max(off);
        }
        Self { lanes, from, to }
    }

    /// O(t) of every lane ([`Disturbance::eval`] lane by lane).
    ///
    /// Inlined for the test of the window: most grid times lie outside it, and a call there
    /// cost more than the test (saving and restoring the registers the terms' loop needs).
    #[inline(always)]
    pub(crate) fn eval<const N: usize>(&self, t: f64, out: &mut [[f64; W]; N]) {
        *out = [[0.0; W]; N];
        // Each term's own test (t ≥ on, t ≤ off or t < off) fails outside [from, to].
        if t >= self.from && t <= self.to {
            self.add_terms(t, out);
        }
    }

    /// Adds every term's value at t (inside the window) to `out`.
    #[inline(never)]
    fn add_terms<const N: usize>(&self, t: f64, out: &mut [[f64; W]; N]) {
        let Some(first) = self.lanes.first() else {
            return;
        };
        for k in 0..first.terms.len() {
            for (l, d) in self.lanes.iter().enumerate() {
                d.terms[k].add(t, out.iter_mut().map(|o| &mut o[l]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Disturbance, DisturbanceParams};
    use super::DisturbanceLanes;

    /// Every kind (sine, step, ramp, gust, noise, restricted units) summed: each lane equals
    /// its scalar evaluation bit for bit, inside and outside the windows.
    #[test]
    fn lanes_equal_scalar_bits() {
        let p: DisturbanceParams = serde_json::from_str(
            r#"{"kind": "sum", "terms": [
                {"kind": "paper_sine", "amplitude_n": 5000, "phase_rad": 5, "freq_scale": 0.1,
                 "t_on_s": 1, "t_off_s": 7},
                {"kind": "step", "amplitude_n": 100, "t_on_s": 2, "t_off_s": 3, "units": [2]},
                {"kind": "ramp", "amplitude_n": 10, "t_on_s": 0, "rise_s": 4},
                {"kind": "gust", "amplitude_n": 8, "t_on_s": 3, "duration_s": 2, "units": [1, 3]},
                {"kind": "noise", "std_n": 50, "bandwidth_hz": 2, "t_on_s": 0.5, "t_off_s": 6}
            ]}"#,
        )
        .unwrap();
        let d: Vec<Disturbance> = (0..3)
            .map(|s| Disturbance::new(&p, 3, 8.0, Some(s * 7)))
            .collect();
        let lanes = DisturbanceLanes::new([&d[0], &d[1], &d[2]]);
        for k in 0..400 {
            let t = k as f64 * 0.0201;
            let mut out = [[0.0; 3]; 3];
            lanes.eval(t, &mut out);
            for (l, dl) in d.iter().enumerate() {
                let mut o = [0.0; 3];
                dl.eval(t, &mut o);
                for i in 0..3 {
                    assert_eq!(
                        out[i][l].to_bits(),
                        o[i].to_bits(),
                        "t = {t}, lane {l}, unit {i}"
                    );
                }
            }
        }
    }
}

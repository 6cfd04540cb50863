//! Adaptive Dormand–Prince 5(4) with Hairer's 4th-order dense output onto the metric grid
//! t_k = k·dt (`sim.integrator = "dopri5"`).
//!
//! Coefficients: Dormand & Prince (1980); dense output and error coefficients as in Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, §II.6 (`DOPRI5`). Step control: error norm
//! ‖·‖ = RMS of hₑ/(atol + rtol·max(|y|, |y₁|)), factor 0.9·err^(−1/5) limited to [0.2, 5],
//! h ≤ `sim.h_max_s`. The integration restarts (fresh first stage) at every breakpoint of the
//! disturbance and of a trapezoid profile's acceleration, where the right-hand side jumps.
//! Each grid sample costs one extra right-hand-side evaluation at the interpolated state.
//! A step size below 1e-12·max(1, t) s is a stall, reported like a divergence at t.

use super::Prepared;
use super::closed_loop::{Loop, all_finite};
use crate::metrics::MetricsAccumulator;
use crate::metrics::trace::TraceRecorder;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Integrates from y(0) to t_N, sampling every grid point; returns the divergence time.
pub(super) fn run(
    lp: &mut Loop<'_>,
    p: &Prepared,
    y: &mut [f64],
    acc: &mut MetricsAccumulator,
    rec: &mut Option<&mut TraceRecorder>,
) -> Option<f64> {
    let sim = &p.scenario.sim;
    let (dt, rtol, atol, h_max) = (sim.dt_s, sim.rtol, sim.atol, sim.h_max_s);
    let n_steps = p.steps;
    let t_end = n_steps as f64 * dt;
    let dim = y.len();
    let z = || vec![0.0; dim];
    let (mut k1, mut k2, mut k3, mut k4, mut k5, mut k6, mut k7) =
        (z(), z(), z(), z(), z(), z(), z());
    let (mut y1, mut yt, mut r5, mut scratch) = (z(), z(), z(), z());

    lp.rhs(0.0, y, &mut k1);
    if !lp.sample(0.0, acc, rec, n_steps == 0) {
        return Some(0.0);
    }
    let mut next_k: u64 = 1;
    let mut t = 0.0;
    let mut h = dt.min(h_max);
    let stops = p.breakpoints.iter().copied().chain(std::iter::once(t_end));
    for stop in stops {
        while t < stop {
            let last = t + h >= stop;
            let hh = if last { stop - t } else { h };
            if hh < 1e-12 * t.max(1.0) {
                return Some(t);
            }
            let stage = |yt: &mut [f64], coef: &[(f64, &[f64])]| {
                for j in 0..dim {
                    let mut s = 0.0;
                    for (c, k) in coef {
                        s += c * k[j];
                    }
                    yt[j] = y[j] + hh * s;
                }
            };
            stage(&mut yt, &[(A21, &k1)]);
            lp.rhs(t + C2 * hh, &yt, &mut k2);
            stage(&mut yt, &[(A31, &k1), (A32, &k2)]);
            lp.rhs(t + C3 * hh, &yt, &mut k3);
            stage(&mut yt, &[(A41, &k1), (A42, &k2), (A43, &k3)]);
            lp.rhs(t + C4 * hh, &yt, &mut k4);
            stage(&mut yt, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]);
            lp.rhs(t + C5 * hh, &yt, &mut k5);
            stage(
                &mut yt,
                &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
            );
            let t_new = if last { stop } else { t + hh };
            lp.rhs(t_new, &yt, &mut k6);
            stage(
                &mut y1,
                &[(A71, &k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
            );
            lp.rhs(t_new, &y1, &mut k7);
            let mut err2 = 0.0;
            for j in 0..dim {
                let e = hh
                    * (E1 * k1[j] + E3 * k3[j] + E4 * k4[j] + E5 * k5[j] + E6 * k6[j] + E7 * k7[j]);
                let sc = atol + rtol * y[j].abs().max(y1[j].abs());
                err2 += (e / sc) * (e / sc);
            }
            let err = (err2 / dim as f64).sqrt();
            if !err.is_finite() {
                // A non-finite trial: shrink hard; a stall ends the run above.
                h = 0.2 * hh;
                continue;
            }
            let fac = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err > 1.0 {
                h = hh * fac.min(1.0);
                continue;
            }
            // Accepted: dense output onto every grid point in (t, t_new].
            let mut dense_ready = false;
            while next_k <= n_steps {
                let tk = next_k as f64 * dt;
                if tk > t_new {
                    break;
                }
                if !dense_ready {
                    for j in 0..dim {
                        r5[j] = hh
                            * (D1 * k1[j]
                                + D3 * k3[j]
                                + D4 * k4[j]
                                + D5 * k5[j]
                                + D6 * k6[j]
                                + D7 * k7[j]);
                    }
                    dense_ready = true;
                }
                let th = ((tk - t) / hh).clamp(0.0, 1.0);
                let th1 = 1.0 - th;
                for j in 0..dim {
                    let ydiff = y1[j] - y[j];
                    let bspl = hh * k1[j] - ydiff;
                    let r4 = ydiff - hh * k7[j] - bspl;
                    yt[j] = y[j] + th * (ydiff + th1 * (bspl + th * (r4 + th1 * r5[j])));
                }
                lp.rhs(tk, &yt, &mut scratch);
                if !lp.sample(tk, acc, rec, next_k == n_steps) {
                    return Some(tk);
                }
                next_k += 1;
            }
            t = t_new;
            y.copy_from_slice(&y1);
            if !all_finite(y) {
                return Some(t);
            }
            std::mem::swap(&mut k1, &mut k7);
            if !last {
                h = (hh * fac).min(h_max);
            }
        }
        // The right-hand side may jump here: a fresh first stage for the next segment.
        lp.rhs(t, y, &mut k1);
    }
    None
}

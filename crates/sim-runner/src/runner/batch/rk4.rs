//! Classical RK4 over W lanes (W = 1: a single run, which may record traces): the loop of
//! the slice loop (`closed_loop.rs`, then its last sample), with a lane mask for divergence.
//!
//! A lane whose sample or state turns non-finite stops at the exact step where the scalar run
//! stops: its metrics are taken out of the batch's accumulator then ([`MetricsLanes::lane`])
//! with the divergence time, and its state is reset to y(0) so that it keeps computing
//! harmless numbers until the batch ends. The other lanes go on unaffected (lanes never mix).

use super::kernel::{Kernel, Signals};
use super::plant::AtTime;
use crate::kernel::dim::Fixed;
use crate::kernel::{each_lane, flat};
use crate::metrics::lanes::MetricsLanes;
use crate::metrics::trace::{TraceRecorder, TraceSample};
use crate::metrics::{MetricsAccumulator, RecoveryWindow};
use crate::runner::RunOutcome;

/// Below this magnitude, a sum of fewer than 10⁸ values cannot overflow, in any order.
const SMALL: f64 = 1e300;

/// Every |v_j| < [`SMALL`] (so finite, and so is any sum of them). A reduction of
/// comparisons, which LLVM may reorder. The single run's fast path: the sums of the checks
/// below are D dependent additions; with four lanes a row's sum is one vector addition, and
/// the comparisons cost more than that (+6.5 % instructions on a batched paper run).
#[inline(always)]
fn all_below<const W: usize>(v: &[[f64; W]]) -> bool {
    let mut small = true;
    for row in v {
        for x in row {
            small &= x.abs() < SMALL;
        }
    }
    small
}

/// Per lane: is the sample check of the scalar loops (`power + Σe + ΣX` finite) failed?
/// `x` is the error state X (its 2N rows).
#[inline(always)]
pub(in crate::runner) fn bad_sample<const N: usize, const W: usize>(
    e: &[[f64; W]; N],
    power: &[f64; W],
    x: &[[f64; W]],
) -> [bool; W] {
    // The scalar check sums in this order; only finiteness is read, so the sign of a zero
    // start does not matter.
    let (mut es, mut xs) = ([0.0; W], [0.0; W]);
    for row in e {
        each_lane::<W>(|l| {
            es[l] += row[l];
        });
    }
    for row in x {
        each_lane::<W>(|l| {
            xs[l] += row[l];
        });
    }
    std::array::from_fn(|l| !(power[l] + es[l] + xs[l]).is_finite())
}

/// [`bad_sample`], for a single run first through [`all_below`].
#[inline(always)]
fn bad_sample_of<const N: usize, const W: usize>(
    e: &[[f64; W]; N],
    power: &[f64; W],
    x: &[[f64; W]],
) -> [bool; W] {
    if const { W == 1 } && all_below(&[*power]) & all_below(e) & all_below(x) {
        return [false; W];
    }
    bad_sample(e, power, x)
}

/// Per lane: is the state not finite (the scalar `all_finite`: Σy finite)?
#[inline(always)]
fn bad_state<const W: usize, const D: usize>(y: &[[f64; W]; D]) -> [bool; W] {
    if const { W == 1 } && all_below(y) {
        return [false; W];
    }
    let mut sum = [0.0; W];
    for row in y {
        each_lane::<W>(|l| {
            sum[l] += row[l];
        });
    }
    std::array::from_fn(|l| !sum[l].is_finite())
}

/// What has become of each lane.
struct Lanes<const W: usize> {
    done: [Option<(MetricsAccumulator, Option<f64>)>; W],
    live: usize,
    /// Lanes that run and count (padding lanes of a partial batch are never live).
    used: usize,
}

impl<const W: usize> Lanes<W> {
    /// Retires the live lanes flagged in `bad` at time `t`: their metrics so far and t.
    /// Returns whether any lane was retired.
    #[inline(always)]
    fn retire<const N: usize>(
        &mut self,
        bad: [bool; W],
        t: f64,
        acc: &MetricsLanes<Fixed<N>, W>,
    ) -> bool {
        if !bad.contains(&true) {
            return false;
        }
        self.retire_some(bad, t, acc)
    }

    #[cold]
    #[inline(never)]
    fn retire_some<const N: usize>(
        &mut self,
        bad: [bool; W],
        t: f64,
        acc: &MetricsLanes<Fixed<N>, W>,
    ) -> bool {
        let mut any = false;
        for l in 0..self.used {
            if bad[l] && self.done[l].is_none() {
                self.done[l] = Some((acc.lane(l), Some(t)));
                self.live -= 1;
                any = true;
            }
        }
        any
    }
}

/// Resets the retired lanes (and padding) to y(0).
#[inline(never)]
#[cold]
fn reset<const W: usize, const D: usize>(
    y: &mut [[f64; W]; D],
    y0: &[f64; D],
    done: &[Option<(MetricsAccumulator, Option<f64>)>; W],
) {
    for (l, d) in done.iter().enumerate() {
        if d.is_some() {
            for j in 0..D {
                y[j][l] = y0[j];
            }
        }
    }
}

/// RK4 of `used` ≤ W lanes from y(0) = `y0` (every lane), `steps` steps of `dt`, then the last
/// sample at t_N = steps·dt; one outcome per used lane. `rec` (W = 1 only) records the
/// traces; it has been started. `AVX`: as for [`Kernel::rhs`].
///
/// # Safety
/// With `AVX = true`, the CPU must have AVX2 ([`Kernel::rhs`]'s contract). `AVX = false` is
/// always safe.
#[inline(always)]
pub(in crate::runner) unsafe fn rk4<
    const N: usize,
    const NX: usize,
    const D: usize,
    const S: u8,
    const W: usize,
    const AVX: bool,
>(
    k: &Kernel<'_, N, NX, W>,
    y0: &[f64; D],
    steps: u64,
    dt: f64,
    recovery: Option<RecoveryWindow>,
    used: usize,
    mut rec: Option<&mut TraceRecorder>,
) -> Vec<RunOutcome> {
    debug_assert!(rec.is_none() || W == 1);
    let mut y = [[0.0; W]; D];
    for j in 0..D {
        y[j] = [y0[j]; W];
    }
    let (mut k1, mut k2, mut k3, mut k4) =
        ([[0.0; W]; D], [[0.0; W]; D], [[0.0; W]; D], [[0.0; W]; D]);
    let mut tmp = [[0.0; W]; D];
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let mut acc = MetricsLanes::<Fixed<N>, W>::new(Fixed, recovery);
    let mut lanes = Lanes::<W> {
        done: std::array::from_fn(|_| None),
        live: used,
        used,
    };
    let mut s = Signals::ZERO;
    let mut at0 = k.plant.at(0.0);
    for step in 0..steps {
        let t = step as f64 * dt;
        // SAFETY (each `rhs` call below): as this function's.
        unsafe { k.rhs::<D, S, true, AVX>(&at0, &y, &mut k1, &mut s) };
        if lanes.retire(bad_sample_of(&s.e, &s.power, &y[..NX]), t, &acc) && lanes.live == 0 {
            break;
        }
        acc.push(t, &y[..N], &y[N..NX], &s.e, &s.power);
        if let Some(r) = rec.as_deref_mut() {
            offer(r, t, &at0, &y, &s, false);
        }
        let at_half = k.plant.at(t + h2);
        for j in 0..D {
            each_lane::<W>(|l| {
                tmp[j][l] = y[j][l] + h2 * k1[j][l];
            });
        }
        unsafe { k.rhs::<D, S, false, AVX>(&at_half, &tmp, &mut k2, &mut s) };
        for j in 0..D {
            each_lane::<W>(|l| {
                tmp[j][l] = y[j][l] + h2 * k2[j][l];
            });
        }
        unsafe { k.rhs::<D, S, false, AVX>(&at_half, &tmp, &mut k3, &mut s) };
        for j in 0..D {
            each_lane::<W>(|l| {
                tmp[j][l] = y[j][l] + dt * k3[j][l];
            });
        }
        let t1 = (step + 1) as f64 * dt;
        let at1 = k.plant.at(t1);
        unsafe { k.rhs::<D, S, false, AVX>(&at1, &tmp, &mut k4, &mut s) };
        for j in 0..D {
            each_lane::<W>(|l| {
                y[j][l] += h6 * (k1[j][l] + 2.0 * (k2[j][l] + k3[j][l]) + k4[j][l]);
            });
        }
        if lanes.retire(bad_state(&y), t1, &acc) && lanes.live == 0 {
            break;
        }
        if lanes.live < lanes.used {
            reset(&mut y, y0, &lanes.done);
        }
        at0 = at1;
    }
    if lanes.live > 0 {
        // The last sample, at t_N (the slice loop's `finish`).
        let t_n = steps as f64 * dt;
        let at = k.plant.at(t_n);
        // SAFETY: as this function's.
        unsafe { k.rhs::<D, S, true, AVX>(&at, &y, &mut k1, &mut s) };
        lanes.retire(bad_sample_of(&s.e, &s.power, &y[..NX]), t_n, &acc);
        acc.push(t_n, &y[..N], &y[N..NX], &s.e, &s.power);
        if let Some(r) = rec.filter(|_| lanes.done[0].is_none()) {
            offer(r, t_n, &at, &y, &s, true);
        }
    }
    (0..used)
        .map(|l| {
            let (m, diverged_at_s) = match lanes.done[l].take() {
                Some((m, t)) => (m, t),
                None => (acc.lane(l), None),
            };
            RunOutcome {
                metrics: m.finish(),
                diverged_at_s,
            }
        })
        .collect()
}

/// Offers a single run's sample at t to the trace recorder.
#[cold]
#[inline(never)]
fn offer<const N: usize, const D: usize, const W: usize>(
    rec: &mut TraceRecorder,
    t: f64,
    at: &AtTime<N, W>,
    y: &[[f64; W]; D],
    s: &Signals<N, W>,
    last: bool,
) {
    let X = flat(y);
    rec.offer(
        &TraceSample {
            t,
            x_r: at.r.x,
            v_r: at.r.v,
            x_err: &X[..N],
            v_err: &X[N..2 * N],
            d: flat(&s.d),
            d_hat: flat(&s.d_hat),
            u: flat(&s.u),
            o: flat(&at.o),
            command: &[],
            f_model: &[],
        },
        last,
    );
}

//! The plain command of W controllers at once: the part of [`Controller::control`] after the
//! estimate (the law u = (u_e − d̂)/ρ̂ + K X_m, paper eq. 20, the limiter, the delay line and
//! w_m), for controllers without a drive model of any use ([`Controller::plain`]). Lane `l`
//! performs the operations of lane `l`'s own controller in their order, so its command, flags
//! and w_m are that controller's, bit for bit (`tests/batch.rs`, `tests/fixed_instances.rs`).

use super::super::Controller;
use crate::blocks::actuators::lanes::LimiterLanes;
use crate::kernel::{arr, law, modelled_input, mul_rows, rows};

/// One signal of N units in W lanes, component-major.
type Rows<const N: usize, const W: usize> = [[f64; W]; N];

/// What a sample sends, for every lane.
pub(super) struct Command<const N: usize, const W: usize> {
    /// The limited command of this sample (the drive's first command at the first sample).
    pub(super) u: Rows<N, W>,
    /// The command the drive receives now, of sample k − d.
    pub(super) u_sent: Rows<N, W>,
    /// The observer's input over the period, w_m = ρ̂ ⊙ u_sent − u_e(t_k) (or from the
    /// command before the limiter, when the controller does not know its limits).
    pub(super) w_m: Rows<N, W>,
    /// Which units' commands the limiter changed.
    pub(super) sat: [[bool; W]; N],
}

/// The law, limiter and delay line of W plain controllers of one design.
pub(super) struct CommandLanes<const N: usize, const NX: usize, const W: usize> {
    K: [[f64; NX]; N],
    rho_hat: [f64; N],
    inv_rho_hat: [f64; N],
    limiter: LimiterLanes<N, W>,
    knows_limits: bool,
    /// Commands of the last d + 1 samples, after and before the limiter (ring, sample-major).
    sent: Vec<Rows<N, W>>,
    raw: Vec<Rows<N, W>>,
    /// Index of the next sample.
    k: usize,
}

impl<const N: usize, const NX: usize, const W: usize> CommandLanes<N, NX, W> {
    /// The command part of `ctl` (fresh, before its first sample) for W lanes; None when the
    /// controller is not plain.
    pub(super) fn new(ctl: &Controller<'_, N, NX>) -> Option<Self> {
        if !ctl.plain() {
            return None;
        }
        let ring = vec![[[0.0; W]; N]; ctl.delay + 1];
        Some(Self {
            K: rows(ctl.K),
            rho_hat: arr(&ctl.rho_hat),
            inv_rho_hat: arr(&ctl.inv_rho_hat),
            limiter: LimiterLanes::new(&ctl.limiter)?,
            knows_limits: ctl.knows_limits,
            sent: ring.clone(),
            raw: ring,
            k: 0,
        })
    }

    /// Whether the next sample is the first.
    pub(super) fn first(&self) -> bool {
        self.k == 0
    }

    /// The sample's command from the measured error states `X_m`, the estimates `d_hat` and
    /// the speeds `v_m` the controllers use, with the feed-forward `u_e` of the sample's time
    /// and the sample period.
    #[inline(always)]
    pub(super) fn command(
        &mut self,
        X_m: &Rows<NX, W>,
        d_hat: &Rows<N, W>,
        v_m: &Rows<N, W>,
        u_e: &[f64; N],
        period: f64,
    ) -> Command<N, W> {
        let mut u = law(u_e, d_hat, &self.inv_rho_hat, &mul_rows(&self.K, X_m));
        let u_raw = u;
        let mut sat = [[false; W]; N];
        self.limiter.apply(&mut u, v_m, period, &mut sat);
        let (k, len) = (self.k, self.sent.len());
        if k == 0 {
            self.sent.fill(u);
            self.raw.fill(u_raw);
        } else {
            self.sent[k % len] = u;
            self.raw[k % len] = u_raw;
        }
        // The command of sample k − d is the oldest in the ring, the slot after k's.
        let old = (k + 1) % len;
        let seen = if self.knows_limits {
            &self.sent[old]
        } else {
            &self.raw[old]
        };
        let w_m = modelled_input(&self.rho_hat, seen, u_e);
        self.k += 1;
        Command {
            u,
            u_sent: self.sent[old],
            w_m,
            sat,
        }
    }
}

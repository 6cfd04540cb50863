//! The controller's model of its drive: dead time, then a first-order lag, sampled exactly for
//! a command held over each controller period (docs/observer.md#drive-model).
//!
//! Per unit, with τ̂ the modelled time constant and Δ = d·T_s + L̂ the whole modelled dead time
//! (the controller's own `d` samples of delay plus the drive's dead time L̂), split as
//! Δ = Q·T_s + r with Q whole samples and 0 ≤ r < T_s: over [t_k, t_k + r) the lag sees the
//! command of sample k − Q − 1, over [t_k + r, t_{k+1}) that of sample k − Q, so
//!
//! ```text
//! F̂[k+1] = u[k−Q] + a·(F̂[k] − u[k−Q]) + b_old·(u[k−Q−1] − u[k−Q])
//! F̄[k]   = u[k−Q] + m_f·(F̂[k] − u[k−Q]) + m_old·(u[k−Q−1] − u[k−Q])
//! ```
//!
//! (F̄[k]: the mean of F̂ over [t_k, t_{k+1})) with a = e^{−T_s/τ̂}, e₂ = e^{−(T_s−r)/τ̂},
//! b_old = e₂ − a, m_f = τ̂(1 − a)/T_s, m_old = (r − τ̂(e₂ − a))/T_s. On the sample grid
//! (r = 0) b_old = m_old = 0 and F̂⁺ = u + a·(F̂ − u), i.e. F̂⁺ = a·F̂ + (1 − a)·u\[k−Q\]
//! written so that a steady state stays exactly steady.

use crate::ObserverError;

/// One unit's drive model over one controller period: the coefficients of the exact sampled
/// lag and the whole samples of its dead time (module docs; docs/observer.md#drive-model).
///
/// The fields are public so that a controller without `exp` can fill them from numbers
/// computed offline; [`from_decay`](Self::from_decay) does it for a dead time on the sample
/// grid from `a = e^{−T_s/τ̂}` alone, [`new`](Self::new) (`std`) from τ̂, L̂, T_s and `d`.
///
/// ```
/// use dobc::DriveCoefficients;
/// // τ̂ = 0.3 s, T_s = 20 ms, dead time 0.1 s + one sample of controller delay = 6 samples;
/// // a = e^{−0.02/0.3} computed offline.
/// let c = DriveCoefficients::from_decay(0.935_506_985_031_617_9, 0.3, 0.02, 6).unwrap();
/// assert_eq!((c.delay_samples, c.b_old, c.m_old), (6, 0.0, 0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveCoefficients {
    /// Q: whole samples of the modelled dead time, the controller's delay included.
    pub delay_samples: usize,
    /// a = e^{−T_s/τ̂}.
    pub a: f64,
    /// b_old = e^{−(T_s−r)/τ̂} − a: weight of u\[k−Q−1\] − u\[k−Q\] in F̂\[k+1\] (0 on the grid).
    pub b_old: f64,
    /// m_f = τ̂(1 − a)/T_s: weight of F̂\[k\] − u\[k−Q\] in the period's mean force.
    pub m_f: f64,
    /// m_old = (r − τ̂·b_old)/T_s: weight of u\[k−Q−1\] − u\[k−Q\] in the mean (0 on the grid).
    pub m_old: f64,
}

impl DriveCoefficients {
    /// A dead time of `delay_samples` whole samples (controller delay included) and a lag
    /// of time constant `tau_s` sampled at `period_s`, from `a = e^{−period_s/tau_s}`
    /// computed by the caller (no `exp` needed here): m_f = (τ̂/T_s)(1 − a),
    /// b_old = m_old = 0.
    ///
    /// Errors: `a` not in (0, 1), `tau_s` or `period_s` not finite and > 0.
    ///
    /// ```
    /// let c = dobc::DriveCoefficients::from_decay(0.5, 1.0, 0.5, 0).unwrap();
    /// assert_eq!(c.m_f, 1.0);
    /// ```
    pub fn from_decay(
        a: f64,
        tau_s: f64,
        period_s: f64,
        delay_samples: usize,
    ) -> Result<Self, ObserverError> {
        crate::validate::param("tau_s", tau_s, true)?;
        crate::validate::param("period_s", period_s, true)?;
        check_a(a)?;
        Ok(Self {
            delay_samples,
            a,
            b_old: 0.0,
            m_f: tau_s / period_s * (1.0 - a),
            m_old: 0.0,
        })
    }

    /// The drive model of one unit: lag `tau_s` (τ̂ > 0), dead time `dead_time_s` (L̂ ≥ 0, any
    /// value: a fraction of a sample is modelled exactly, see the module docs), on top of
    /// `delay_samples` whole samples of controller delay, sampled at `period_s` (T_s > 0).
    ///
    /// L̂ within 1e-9·T_s of a whole number of samples counts as on the grid (so that
    /// 0.1 s at 20 ms gives Q = 5 + d whatever the rounding of 0.1/0.02); then
    /// b_old = m_old = 0. 1 − e^{−x} is computed as −expm1(−x), exact also for T_s ≪ τ̂.
    ///
    /// ```
    /// use dobc::DriveCoefficients;
    /// let c = DriveCoefficients::new(0.3, 0.1, 0.02, 1).unwrap();
    /// assert_eq!(c.delay_samples, 6);
    /// assert_eq!(c.a, (-0.02f64 / 0.3).exp());
    /// // Half a sample of dead time: the period sees two commands.
    /// let h = DriveCoefficients::new(0.3, 0.01, 0.02, 0).unwrap();
    /// assert_eq!(h.delay_samples, 0);
    /// assert!(h.b_old > 0.0 && h.m_old > 0.0);
    /// ```
    #[cfg(feature = "std")]
    pub fn new(
        tau_s: f64,
        dead_time_s: f64,
        period_s: f64,
        delay_samples: usize,
    ) -> Result<Self, ObserverError> {
        crate::validate::param("tau_s", tau_s, true)?;
        crate::validate::param("dead_time_s", dead_time_s, false)?;
        crate::validate::param("period_s", period_s, true)?;
        let mut whole = (dead_time_s / period_s).floor();
        let mut r = dead_time_s - whole * period_s;
        if r < 1e-9 * period_s {
            r = 0.0;
        } else if r > (1.0 - 1e-9) * period_s {
            (whole, r) = (whole + 1.0, 0.0);
        }
        if whole > (usize::MAX / 4) as f64 {
            return Err(ObserverError::InvalidParameter {
                name: "dead_time_s",
                value: dead_time_s,
                expected: "a dead time of fewer than usize::MAX / 4 samples",
            });
        }
        let delay_samples = delay_samples + whole as usize;
        let a = (-period_s / tau_s).exp();
        let mut c = Self::from_decay(a, tau_s, period_s, delay_samples)?;
        c.m_f = -tau_s * (-period_s / tau_s).exp_m1() / period_s;
        if r > 0.0 {
            // e₂ − a = e₂·(1 − e^{−r/τ̂}).
            let e2 = (-(period_s - r) / tau_s).exp();
            c.b_old = -e2 * (-r / tau_s).exp_m1();
            c.m_old = (r - tau_s * c.b_old) / period_s;
        }
        Ok(c)
    }

    /// Checks the coefficients (finite, 0 < a < 1) and that a history of `capacity`
    /// commands holds u\[k−Q−1\].
    fn check(&self, capacity: usize) -> Result<(), ObserverError> {
        check_a(self.a)?;
        for (name, value) in [
            ("b_old", self.b_old),
            ("m_f", self.m_f),
            ("m_old", self.m_old),
        ] {
            if !value.is_finite() {
                return Err(ObserverError::InvalidParameter {
                    name,
                    value,
                    expected: "a finite number",
                });
            }
        }
        if self.delay_samples.saturating_add(2) > capacity {
            return Err(ObserverError::InvalidParameter {
                name: "delay_samples",
                value: self.delay_samples as f64,
                expected: "at most the history length H − 2 (raise H)",
            });
        }
        Ok(())
    }

    /// F̂\[k+1\] and the mean over [t_k, t_{k+1}) from F̂\[k\] and the two commands the lag sees
    /// (one place for the arithmetic, so that both forms give the same bits).
    #[inline(always)]
    fn advance(&self, f: f64, new: f64, old: f64) -> (f64, f64) {
        let (df, dold) = (f - new, old - new);
        (
            new + self.a * df + self.b_old * dold,
            new + self.m_f * df + self.m_old * dold,
        )
    }
}

fn check_a(a: f64) -> Result<(), ObserverError> {
    if a > 0.0 && a < 1.0 {
        Ok(())
    } else {
        Err(ObserverError::InvalidParameter {
            name: "a",
            value: a,
            expected: "e^(−T_s/τ̂), a number in (0, 1)",
        })
    }
}

/// The drive model of `M` units in fixed-size arrays (no allocation, `no_std`): the force the
/// drive is modelled to apply, F̂, for the observer's input `w_m = ρ̂ ⊙ F̄ − u_e`
/// (docs/observer.md#drive-model), and the history of commands a predictor
/// needs. `H` is the number of commands kept; it must be at least Q + 2 for every unit.
///
/// At every sample k: read [`force`](Self::force) (F̂ at t_k) if the law needs it, compute
/// the command u\[k\] (after the limiter), call [`start`](Self::start)`(u[k])` at k = 0 only,
/// then [`step`](Self::step)`(u[k])`, which returns the mean modelled force over the coming
/// period, and advances F̂ to t_{k+1}.
///
/// ```
/// use dobc::{DriveCoefficients, FixedDriveModel};
/// // Two units, 6 samples of dead time: keep 8 commands.
/// let c = DriveCoefficients::from_decay(0.935_506_985_031_617_9, 0.3, 0.02, 6)?;
/// let mut drive = FixedDriveModel::<2, 8>::new([c, c])?;
/// drive.start(&[1000.0, 1000.0]); // steady state at the first command
/// for k in 0..200 {
///     let u = [2000.0, 1000.0];
///     let mean = drive.step(&u); // w_m = ρ̂ ⊙ mean − u_e for the observer step
///     if k < 6 {
///         assert_eq!(mean, [1000.0, 1000.0]); // the dead time: nothing has arrived yet
///     }
/// }
/// // 194 samples of lag = 12.9 τ̂: e^{−12.9}·1000 N is left.
/// assert!((drive.force()[0] - 2000.0).abs() < 1e-2);
/// # Ok::<(), dobc::ObserverError>(())
/// ```
#[derive(Clone, Debug)]
pub struct FixedDriveModel<const M: usize, const H: usize> {
    c: [DriveCoefficients; M],
    /// The last `H` commands; `ring[head]` is the newest.
    ring: [[f64; M]; H],
    head: usize,
    force: [f64; M],
}

impl<const M: usize, const H: usize> FixedDriveModel<M, H> {
    /// A model at rest (F̂ = 0, no command seen) with one unit's coefficients per entry.
    ///
    /// Errors: a coefficient not finite, `a` not in (0, 1), or H < Q + 2 for some unit
    /// (`delay_samples` then names the error).
    pub fn new(c: [DriveCoefficients; M]) -> Result<Self, ObserverError> {
        for ci in &c {
            ci.check(H)?;
        }
        Ok(Self {
            c,
            ring: [[0.0; M]; H],
            head: 0,
            force: [0.0; M],
        })
    }

    /// Steady state at `u0`: every remembered command and F̂ equal `u0` (as a drive that has
    /// been receiving `u0` for ever). Call it at the first sample, before its
    /// [`step`](Self::step).
    pub fn start(&mut self, u0: &[f64; M]) {
        self.ring = [*u0; H];
        self.force = *u0;
    }

    /// Takes the command u\[k\] of this sample, returns the mean modelled force over
    /// [t_k, t_{k+1}) and advances F̂ to t_{k+1}.
    #[inline]
    pub fn step(&mut self, u: &[f64; M]) -> [f64; M] {
        self.head = if self.head + 1 == H { 0 } else { self.head + 1 };
        self.ring[self.head] = *u;
        let mut mean = [0.0; M];
        for i in 0..M {
            let q = self.c[i].delay_samples;
            let new = self.ring[self.slot(q)][i];
            let old = self.ring[self.slot(q + 1)][i];
            (self.force[i], mean[i]) = self.c[i].advance(self.force[i], new, old);
        }
        mean
    }

    /// F̂ at the current sample (after `k` steps: F̂\[k\]).
    pub fn force(&self) -> &[f64; M] {
        &self.force
    }

    /// The command `back` samples before the newest one passed to [`step`](Self::step)
    /// (`back = 0`: the newest; `back < H`). For a predictor over the dead time.
    ///
    /// # Panics
    /// If `back >= H`.
    pub fn command(&self, back: usize) -> &[f64; M] {
        assert!(back < H, "command({back}) of a history of {H}");
        &self.ring[self.slot(back)]
    }

    /// Each unit's coefficients.
    pub fn coefficients(&self) -> &[DriveCoefficients; M] {
        &self.c
    }

    #[inline(always)]
    fn slot(&self, back: usize) -> usize {
        // back < H, so head + H − back ∈ [head + 1, head + H].
        let s = self.head + H - back;
        if s >= H { s - H } else { s }
    }
}

/// The drive model of any number of units (`std`): the same model and arithmetic as
/// [`FixedDriveModel`], bit for bit, with the history sized to the longest dead time.
/// Allocation-free after construction.
///
/// ```
/// use dobc::{DriveCoefficients, DriveModel};
/// // τ̂ = 0.3 s, L̂ = 0.1 s, T_s = 20 ms, one sample of controller delay.
/// let c = DriveCoefficients::new(0.3, 0.1, 0.02, 1)?;
/// let mut drive = DriveModel::new(&[c; 3])?;
/// let u = [5e4, 4e4, 3e4];
/// drive.start(&u);
/// let mean = drive.step(&u);
/// assert_eq!(mean, &u[..]); // steady state stays put
/// assert_eq!(drive.force(), &u[..]);
/// # Ok::<(), dobc::ObserverError>(())
/// ```
#[cfg(feature = "std")]
#[derive(Clone, Debug)]
pub struct DriveModel {
    c: Vec<DriveCoefficients>,
    /// The last `len` commands, sample-major; slot `head` is the newest.
    ring: Vec<f64>,
    len: usize,
    head: usize,
    force: Vec<f64>,
    mean: Vec<f64>,
}

#[cfg(feature = "std")]
impl DriveModel {
    /// A model at rest (F̂ = 0, no command seen), one unit per entry of `c`; the history
    /// holds max Q + 2 commands.
    ///
    /// Errors: no unit, a coefficient not finite, or `a` not in (0, 1).
    pub fn new(c: &[DriveCoefficients]) -> Result<Self, ObserverError> {
        if c.is_empty() {
            return Err(ObserverError::SliceLength {
                name: "coefficients",
                len: 0,
                expected: 1,
            });
        }
        let len = c.iter().map(|c| c.delay_samples).max().unwrap_or(0) + 2;
        for ci in c {
            ci.check(len)?;
        }
        let m = c.len();
        Ok(Self {
            c: c.to_vec(),
            ring: vec![0.0; len * m],
            len,
            head: 0,
            force: vec![0.0; m],
            mean: vec![0.0; m],
        })
    }

    /// Number of units.
    pub fn m(&self) -> usize {
        self.c.len()
    }

    /// Number of commands kept (max Q + 2).
    pub fn history_len(&self) -> usize {
        self.len
    }

    /// Steady state at `u0` (see [`FixedDriveModel::start`]).
    ///
    /// # Panics
    /// If `u0.len() != m`.
    pub fn start(&mut self, u0: &[f64]) {
        let m = self.m();
        assert_eq!(u0.len(), m, "u0 has {} entries, expected m = {m}", u0.len());
        for s in self.ring.chunks_exact_mut(m) {
            s.copy_from_slice(u0);
        }
        self.force.copy_from_slice(u0);
    }

    /// Takes the command u\[k\] of this sample, returns the mean modelled force over
    /// [t_k, t_{k+1}) and advances F̂ to t_{k+1} (see [`FixedDriveModel::step`]).
    ///
    /// # Panics
    /// If `u.len() != m`.
    #[inline]
    pub fn step(&mut self, u: &[f64]) -> &[f64] {
        let m = self.m();
        assert_eq!(u.len(), m, "u has {} entries, expected m = {m}", u.len());
        self.head = if self.head + 1 == self.len {
            0
        } else {
            self.head + 1
        };
        let h = self.head;
        self.ring[h * m..(h + 1) * m].copy_from_slice(u);
        for i in 0..m {
            let q = self.c[i].delay_samples;
            let new = self.ring[self.slot(q) * m + i];
            let old = self.ring[self.slot(q + 1) * m + i];
            (self.force[i], self.mean[i]) = self.c[i].advance(self.force[i], new, old);
        }
        &self.mean
    }

    /// F̂ at the current sample.
    pub fn force(&self) -> &[f64] {
        &self.force
    }

    /// The mean modelled force over the last stepped period (what the last
    /// [`step`](Self::step) returned; zeros before the first).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The command `back` samples before the newest one passed to [`step`](Self::step).
    ///
    /// # Panics
    /// If `back >= history_len()`.
    pub fn command(&self, back: usize) -> &[f64] {
        assert!(
            back < self.len,
            "command({back}) of a history of {}",
            self.len
        );
        let (m, s) = (self.m(), self.slot(back));
        &self.ring[s * m..(s + 1) * m]
    }

    /// Each unit's coefficients.
    pub fn coefficients(&self) -> &[DriveCoefficients] {
        &self.c
    }

    #[inline(always)]
    fn slot(&self, back: usize) -> usize {
        let s = self.head + self.len - back;
        if s >= self.len { s - self.len } else { s }
    }
}

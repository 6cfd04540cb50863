//! [`Drive`] and [`Limiter`] for W runs at once, one per SIMD lane (component-major commands
//! and forces, `u[i][l]` = unit `i` of lane `l`), all lanes sharing the parameters.
//!
//! [`DriveLanes::step`] and [`LimiterLanes::apply`] perform, lane by lane, the operations of
//! [`Drive::step`] and [`Limiter::apply`] in the same order, so lane `l`'s forces and commands
//! equal those of a scalar drive or limiter fed lane `l`'s inputs, bit for bit.

use super::{Drive, Limiter, limit};

/// One signal of N units in W lanes, component-major.
type Rows<const N: usize, const W: usize> = [[f64; W]; N];

/// W drives of `N` units with the same dead times and lags.
#[derive(Clone, Debug)]
pub(crate) struct DriveLanes<const N: usize, const W: usize> {
    delay: [usize; N],
    /// The last `len` commands of every lane, step-major.
    ring: Vec<[[f64; W]; N]>,
    head: usize,
    e_half: [f64; N],
    e_full: [f64; N],
    f0: [[f64; W]; N],
    fh: [[f64; W]; N],
    f1: [[f64; W]; N],
}

impl<const N: usize, const W: usize> DriveLanes<N, W> {
    /// W copies of `drive` (as built by [`Drive::new`], before its start); None when it does
    /// not have N units.
    pub(crate) fn new(drive: &Drive) -> Option<Self> {
        if drive.n != N {
            return None;
        }
        let arr = |v: &[f64]| -> [f64; N] { std::array::from_fn(|i| v[i]) };
        Some(Self {
            delay: std::array::from_fn(|i| drive.delay[i]),
            ring: vec![[[0.0; W]; N]; drive.len],
            head: drive.head,
            e_half: arr(&drive.e_half),
            e_full: arr(&drive.e_full),
            f0: [[0.0; W]; N],
            fh: [[0.0; W]; N],
            f1: [[0.0; W]; N],
        })
    }

    /// [`Drive::start`] of lane `l` at its first command `u0`.
    pub(crate) fn start(&mut self, l: usize, u0: &[f64]) {
        for slot in &mut self.ring {
            for i in 0..N {
                slot[i][l] = u0[i];
            }
        }
        for i in 0..N {
            self.f1[i][l] = u0[i];
        }
    }

    /// [`Drive::step`] of every lane (the drive is not direct).
    #[inline(always)]
    pub(crate) fn step(&mut self, u: &[[f64; W]; N]) {
        let len = self.ring.len();
        self.head = if self.head + 1 == len {
            0
        } else {
            self.head + 1
        };
        let h = self.head;
        self.ring[h] = *u;
        for i in 0..N {
            let back = h + len - self.delay[i];
            let slot = if back >= len { back - len } else { back };
            let c = self.ring[slot][i];
            for l in 0..W {
                let f = self.f1[i][l];
                self.f0[i][l] = f;
                self.fh[i][l] = c[l] + (f - c[l]) * self.e_half[i];
                self.f1[i][l] = c[l] + (f - c[l]) * self.e_full[i];
            }
        }
    }

    /// Forces of every lane at the start, middle and end of the current step.
    #[inline(always)]
    pub(crate) fn forces(&self) -> (&Rows<N, W>, &Rows<N, W>, &Rows<N, W>) {
        (&self.f0, &self.fh, &self.f1)
    }
}

/// W limiters of `N` units with the same limits.
#[derive(Clone, Debug)]
pub(crate) struct LimiterLanes<const N: usize, const W: usize> {
    traction: [f64; N],
    power: [f64; N],
    brake: [f64; N],
    rate: [f64; N],
    v_min: f64,
    prev: Rows<N, W>,
    started: bool,
    open: bool,
}

impl<const N: usize, const W: usize> LimiterLanes<N, W> {
    /// W copies of `limiter` (as built by [`Limiter::new`], before its first command); None
    /// when it does not have N units.
    pub(crate) fn new(limiter: &Limiter) -> Option<Self> {
        if limiter.prev.len() != N {
            return None;
        }
        let arr = |v: &[f64]| -> [f64; N] { std::array::from_fn(|i| v[i]) };
        Some(Self {
            traction: arr(&limiter.traction),
            power: arr(&limiter.power),
            brake: arr(&limiter.brake),
            rate: arr(&limiter.rate),
            v_min: limiter.v_min,
            prev: [[0.0; W]; N],
            started: limiter.started,
            open: limiter.open,
        })
    }

    /// [`Limiter::apply`] of every lane (each unit through [`limit`]).
    #[inline(always)]
    pub(crate) fn apply(
        &mut self,
        u: &mut Rows<N, W>,
        v_m: &Rows<N, W>,
        period_s: f64,
        saturated: &mut [[bool; W]; N],
    ) {
        if self.open {
            *saturated = [[false; W]; N];
            return;
        }
        for i in 0..N {
            let step = self.started.then(|| self.rate[i] * period_s);
            let envelope = (self.traction[i], self.power[i], self.brake[i], self.v_min);
            for l in 0..W {
                let y = limit(u[i][l], self.prev[i][l], step, envelope, v_m[i][l]);
                saturated[i][l] = y != u[i][l];
                u[i][l] = y;
                self.prev[i][l] = y;
            }
        }
        self.started = true;
    }
}

#[cfg(test)]
mod tests {
    use super::super::{ActuatorsParams, Drive, Limiter};
    use super::{DriveLanes, LimiterLanes};

    /// Lanes with different commands and speeds give the scalar limiters' commands and flags
    /// bit for bit, with every limit binding at some point (rate, traction, power, brake).
    #[test]
    fn limiter_lanes_equal_scalar_bits() {
        const W: usize = 3;
        let p: ActuatorsParams = serde_json::from_str(
            r#"{"max_traction_n": [3e4, 2e4], "max_power_w": 2e5, "max_brake_n": 2.5e4,
                "rate_n_per_s": 2e5}"#,
        )
        .unwrap();
        let mut scalar: Vec<Limiter> = (0..W).map(|_| Limiter::new(&p, 2)).collect();
        let mut lanes = LimiterLanes::<2, W>::new(&scalar[0]).unwrap();
        assert!(LimiterLanes::<3, W>::new(&scalar[0]).is_none());
        let traction: [f64; 2] = [3e4, 2e4];
        let mut bound = [false; 4];
        for k in 0..300 {
            let g = |i: usize, l: usize| ((k * 3 + i * 5 + l * 7) as f64 * 0.37).sin();
            let mut u: [[f64; W]; 2] = std::array::from_fn(|i| {
                std::array::from_fn(|l| g(i, l) * 4e4 * (1.0 + (k % 7) as f64))
            });
            let v: [[f64; W]; 2] =
                std::array::from_fn(|i| std::array::from_fn(|l| (g(i + 2, l) + 1.0) * 12.0));
            let mut sat = [[false; W]; 2];
            let before = u;
            lanes.apply(&mut u, &v, 0.02, &mut sat);
            for (l, s) in scalar.iter_mut().enumerate() {
                let mut us = [before[0][l], before[1][l]];
                let mut ss = [false; 2];
                s.apply(&mut us, &[v[0][l], v[1][l]], 0.02, &mut ss);
                for i in 0..2 {
                    assert_eq!(u[i][l].to_bits(), us[i].to_bits(), "sample {k}, lane {l}");
                    assert_eq!(sat[i][l], ss[i], "sample {k}, lane {l}");
                    let y = us[i];
                    let power = 2e5 / v[i][l].max(1.0);
                    bound[0] |= ss[i] && y > -2.5e4 && y < traction[i].min(power);
                    bound[1] |= y == traction[i];
                    bound[2] |= y == power && y < traction[i];
                    bound[3] |= y == -2.5e4;
                }
            }
        }
        assert_eq!(
            bound, [true; 4],
            "rate, traction, power and brake limits each bound"
        );
    }

    /// Lanes with different commands and start values give the scalar drives' forces bit for
    /// bit (lag and per-unit dead times, so the ring wraps).
    #[test]
    fn lanes_equal_scalar_bits() {
        const W: usize = 3;
        let p: ActuatorsParams =
            serde_json::from_str(r#"{"time_constant_s": [0.05, 0.3], "delay_s": [0.003, 0.01]}"#)
                .unwrap();
        let dt = 1e-3;
        let mut scalar: Vec<Drive> = (0..W).map(|_| Drive::new(&p, 2, dt)).collect();
        let mut lanes = DriveLanes::<2, W>::new(&scalar[0]).unwrap();
        assert!(DriveLanes::<3, W>::new(&scalar[0]).is_none());
        for (l, d) in scalar.iter_mut().enumerate() {
            let u0 = [l as f64 * 10.0, -3.0 * l as f64];
            d.start(&u0);
            lanes.start(l, &u0);
        }
        for k in 0..200 {
            let u: [[f64; W]; 2] = std::array::from_fn(|i| {
                std::array::from_fn(|l| ((k * 3 + i * 5 + l * 7) as f64 * 0.37).sin() * 1e4)
            });
            lanes.step(&u);
            let (a0, ah, a1) = lanes.forces();
            for (l, d) in scalar.iter_mut().enumerate() {
                d.step(&[u[0][l], u[1][l]]);
                let (b0, bh, b1) = d.forces();
                for i in 0..2 {
                    for (a, b) in [(a0, b0), (ah, bh), (a1, b1)] {
                        assert_eq!(a[i][l].to_bits(), b[i].to_bits(), "step {k}, lane {l}");
                    }
                }
            }
        }
    }
}

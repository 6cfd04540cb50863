//! Theorem 1 with the `c√n` correction (`docs/observer.md`, section "Theorem 1"), checked by simulation.
//!
//! Property 1 integrates the error dynamics `ė = −LB e − ḋ − c·sat(ê/δ)` directly, with
//! `ê = e` (the oracle), `ê = −e` (adversarial) and `ê` an arbitrary signal. Property 2 runs
//! the actual [`Observer`] (all three strategies) on a generic plant and measures
//! `e = d̂ − d` against the truth. In both, `‖ḋ‖ ≤ ε` holds by construction (sums of
//! sinusoids and smoothed steps with the analytic bound on their derivative), and the
//! assertions are: `‖e(t)‖ ≤ ultimate_bound` for every `t ≥ time_to_enter(e(0))`, the
//! sublevel set `{V ≤ σ_max(Φ) r²}` is never left once entered, and `V = eᵀΦe` decreases
//! (pointwise `V̇ ≤ −(1−ϑ)σ_min(Q)‖e‖²`, and from sample to sample) whenever `‖e‖ > r`.
//! The only slack is `1e-6` relative, for the RK4 integration error of the simulated path.

use crate::common;

use common::{norm, rk4_step};
use dobc::{IssBound, Observer, Strategy as ObsStrategy, iss_bound};
use faer::Mat;
use proptest::prelude::*;

const SLACK: f64 = 1e-6;

/// `−LB` Hurwitz, in three readable shapes.
#[derive(Debug, Clone)]
enum LbShape {
    Diagonal(Vec<f64>),
    /// Positive diagonal plus a strictly upper triangle (non-normal).
    Triangular(Vec<f64>, Vec<f64>),
    /// A 2×2 rotation block `[[a, b], [−b, a]]` (complex eigenvalues) in front of a diagonal.
    Rotation {
        a: f64,
        b: f64,
        rest: Vec<f64>,
    },
}

impl LbShape {
    fn matrix(&self) -> Mat<f64> {
        match self {
            LbShape::Diagonal(l) => {
                Mat::from_fn(l.len(), l.len(), |i, j| if i == j { l[i] } else { 0.0 })
            }
            LbShape::Triangular(l, u) => {
                let n = l.len();
                Mat::from_fn(n, n, |i, j| {
                    if i == j {
                        l[i]
                    } else if j > i {
                        u[i * n + j]
                    } else {
                        0.0
                    }
                })
            }
            LbShape::Rotation { a, b, rest } => {
                let n = 2 + rest.len();
                Mat::from_fn(n, n, |i, j| match (i, j) {
                    (0, 0) | (1, 1) => *a,
                    (0, 1) => *b,
                    (1, 0) => -*b,
                    _ if i == j => rest[i - 2],
                    _ => 0.0,
                })
            }
        }
    }
}

fn lb_shape() -> impl Strategy<Value = LbShape> {
    prop_oneof![
        prop::collection::vec(0.5..3.0f64, 1..=3).prop_map(LbShape::Diagonal),
        (1usize..=3).prop_flat_map(|n| (
            prop::collection::vec(0.5..3.0f64, n),
            prop::collection::vec(-1.5..1.5f64, n * n)
        )
            .prop_map(|(l, u)| LbShape::Triangular(l, u))),
        (
            0.5..3.0f64,
            0.2..2.0f64,
            prop::collection::vec(0.5..3.0f64, 0..=1)
        )
            .prop_map(|(a, b, rest)| LbShape::Rotation { a, b, rest }),
    ]
}

/// Per channel: `d_i(t) = a sin(ω t + φ) + s·(1 + tanh((t − t0)/τ))/2`.
#[derive(Debug, Clone)]
struct Channel {
    a: f64,
    omega: f64,
    phi: f64,
    s: f64,
    t0: f64,
    tau: f64,
}

impl Channel {
    fn d(&self, t: f64) -> f64 {
        self.a * (self.omega * t + self.phi).sin()
            + self.s * 0.5 * (1.0 + ((t - self.t0) / self.tau).tanh())
    }
    fn d_dot(&self, t: f64) -> f64 {
        let th = ((t - self.t0) / self.tau).tanh();
        self.a * self.omega * (self.omega * t + self.phi).cos()
            + self.s * 0.5 * (1.0 - th * th) / self.tau
    }
    /// `sup |ḋ_i|`.
    fn d_dot_bound(&self) -> f64 {
        (self.a * self.omega).abs() + 0.5 * self.s.abs() / self.tau
    }
}

fn channel() -> impl Strategy<Value = Channel> {
    (
        0.0..2.0f64,
        0.2..3.0f64,
        0.0..6.3f64,
        -2.0..2.0f64,
        0.0..5.0f64,
        0.2..2.0f64,
    )
        .prop_map(|(a, omega, phi, s, t0, tau)| Channel {
            a,
            omega,
            phi,
            s,
            t0,
            tau,
        })
}

fn eps_of(ch: &[Channel]) -> f64 {
    norm(&ch.iter().map(Channel::d_dot_bound).collect::<Vec<_>>())
}

#[derive(Debug, Clone, Copy)]
enum EHat {
    /// `ê = e`: the oracle.
    Truth,
    /// `ê = −e`: the switching term pushes the wrong way.
    Adversarial,
    /// `ê_i = sin(ω t + i)`: unrelated to `e`.
    Signal { omega: f64 },
}

/// Checks the theorem's claims along a sampled trajectory `(t_k, e_k)`.
struct Checker<'a> {
    bound: &'a IssBound,
    t_enter: f64,
    entered_level: bool,
    prev: Option<(f64, f64)>, // (‖e‖, V)
}

impl<'a> Checker<'a> {
    fn new(bound: &'a IssBound, e0: &[f64]) -> Self {
        Self {
            bound,
            t_enter: bound.time_to_enter(e0),
            entered_level: false,
            prev: None,
        }
    }

    /// `forcing` = `ḋ + c·sat(ê/δ)` at this instant, for the pointwise `V̇` check.
    fn sample(
        &mut self,
        t: f64,
        e: &[f64],
        LB: &Mat<f64>,
        forcing: &[f64],
    ) -> Result<(), TestCaseError> {
        let b = self.bound;
        let n = e.len();
        let ne = norm(e);
        let v = b.v(e);
        if t >= self.t_enter {
            prop_assert!(
                ne <= b.ultimate_bound * (1.0 + SLACK),
                "t = {t} ≥ t_enter = {}: ‖e‖ = {ne} > bound {}",
                self.t_enter,
                b.ultimate_bound
            );
        }
        if self.entered_level {
            prop_assert!(
                v <= b.v_level() * (1.0 + SLACK),
                "t = {t}: left the invariant level set"
            );
        }
        if v <= b.v_level() {
            self.entered_level = true;
        }
        if ne > b.r {
            // V̇ = −eᵀ((LB)ᵀΦ + Φ LB)e − 2eᵀΦ(ḋ + c·sat) along ė = −LB e − forcing.
            let mut edot = vec![0.0; n];
            for i in 0..n {
                edot[i] = -forcing[i] - (0..n).map(|j| LB[(i, j)] * e[j]).sum::<f64>();
            }
            let vdot: f64 = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| 2.0 * e[i] * b.Phi[(i, j)] * edot[j])
                        .sum::<f64>()
                })
                .sum();
            let rate = -(1.0 - b.vartheta) * b.sigma_min_q * ne * ne;
            prop_assert!(
                vdot <= rate + SLACK * rate.abs(),
                "t = {t}: V̇ = {vdot} > {rate} at ‖e‖ = {ne} > r"
            );
            if let Some((pn, pv)) = self.prev {
                if pn > b.r {
                    prop_assert!(v < pv, "t = {t}: V rose from {pv} to {v} outside the ball");
                }
            }
        }
        self.prev = Some((ne, v));
        Ok(())
    }
}

fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

fn e_hat(mode: EHat, t: f64, e: &[f64], i: usize) -> f64 {
    match mode {
        EHat::Truth => e[i],
        EHat::Adversarial => -e[i],
        EHat::Signal { omega } => (omega * t + i as f64).sin(),
    }
}

fn e_hat_mode() -> impl Strategy<Value = EHat> {
    prop_oneof![
        Just(EHat::Truth),
        Just(EHat::Adversarial),
        (0.2..5.0f64).prop_map(|omega| EHat::Signal { omega }),
    ]
}

/// Step size: resolve LB, the saturation slope c/δ, the disturbance and the step width.
fn step_size(LB: &Mat<f64>, c: f64, delta: f64, ch: &[Channel], extra_rate: f64) -> f64 {
    let mut h: f64 = 0.02;
    h = h.min(0.2 / LB.norm_l2());
    if c > 0.0 {
        h = h.min(0.2 * delta / c);
    }
    h = h.min(0.2 / extra_rate.max(1e-9));
    for c in ch {
        h = h.min(0.1 / c.omega).min(0.1 * c.tau);
    }
    h
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn error_dynamics_enter_and_stay_in_the_iss_ball(
        shape in lb_shape(),
        raw in (0.0..3.0f64, 0.05..1.0f64, 0.2..0.8f64, 0.0..10.0f64, e_hat_mode()),
        dist in prop::collection::vec(channel(), 3),
        dir in prop::collection::vec(-1.0..1.0f64, 3),
    ) {
        let (c, delta, vartheta, e0_scale, mode) = raw;
        let LB = shape.matrix();
        let n = LB.nrows();
        let ch = &dist[..n];
        let eps = eps_of(ch);
        let bound = iss_bound(LB.as_ref(), Mat::<f64>::identity(n, n).as_ref(), eps, c, vartheta).unwrap();
        let dn = norm(&dir[..n]).max(1e-12);
        let e0: Vec<f64> = dir[..n].iter().map(|x| x / dn * e0_scale * bound.ultimate_bound).collect();
        let omega_hat = if let EHat::Signal { omega } = mode { omega } else { 0.0 };
        let h = step_size(&LB, c, delta, ch, omega_hat);
        let mut checker = Checker::new(&bound, &e0);
        let t_end = checker.t_enter + 5.0;
        let steps = (t_end / h).ceil() as usize;
        prop_assume!(steps <= 200_000);

        let forcing = |t: f64, e: &[f64], out: &mut [f64]| {
            for i in 0..e.len() {
                out[i] = ch[i].d_dot(t) + c * sat(e_hat(mode, t, e, i) / delta);
            }
        };
        let mut f = |t: f64, e: &[f64], de: &mut [f64]| {
            forcing(t, e, de);
            for i in 0..e.len() {
                de[i] = -de[i] - (0..e.len()).map(|j| LB[(i, j)] * e[j]).sum::<f64>();
            }
        };
        let mut e = e0.clone();
        let mut s = vec![0.0; 5 * n];
        let mut fo = vec![0.0; n];
        for k in 0..=steps {
            let t = k as f64 * h;
            forcing(t, &e, &mut fo);
            checker.sample(t, &e, &LB, &fo)?;
            rk4_step(&mut f, t, h, &mut e, &mut s);
        }
    }

    #[test]
    fn observer_error_enters_and_stays_in_the_iss_ball(
        shape in lb_shape(),
        raw in (0.0..3.0f64, 0.05..1.0f64, 0.2..0.8f64, 0.0..10.0f64, 0usize..3, 1.0..10.0f64),
        gains in prop::collection::vec(0.5..2.0f64, 3),
        dist in prop::collection::vec(channel(), 3),
        dir in prop::collection::vec(-1.0..1.0f64, 3),
    ) {
        // Plant Ẋ = A X + B w + B d with nx = m, B = diag(gains), A = −I + coupling,
        // L = LB·B⁻¹ so that L·B = LB; w = w_m = sin(t) on every channel.
        let (c, delta, vartheta, e0_scale, which, ell) = raw;
        let LB = shape.matrix();
        let n = LB.nrows();
        let ch = &dist[..n];
        let A = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.3 / (1 + i + j) as f64 });
        let B = Mat::from_fn(n, n, |i, j| if i == j { gains[i] } else { 0.0 });
        let L = Mat::from_fn(n, n, |i, j| LB[(i, j)] / gains[j]);
        let strategy = match which {
            0 => ObsStrategy::Tdobc,
            1 => ObsStrategy::IdobcOracle { c, delta },
            _ => ObsStrategy::IdobcCausal { c, delta, ell },
        };
        let c_eff = strategy.c();
        let obs = Observer::new(A.as_ref(), B.as_ref(), L.as_ref(), strategy).unwrap();
        let eps = eps_of(ch);
        let bound = iss_bound(obs.lb(), Mat::<f64>::identity(n, n).as_ref(), eps, c_eff, vartheta).unwrap();
        // d̂(0) = 0, so e(0) = −d(0); the random initial error goes into d(0) via an offset.
        let dn = norm(&dir[..n]).max(1e-12);
        let e0: Vec<f64> = dir[..n].iter().map(|x| x / dn * e0_scale * bound.ultimate_bound).collect();
        let d = |t: f64, i: usize| ch[i].d(t) - ch[i].d(0.0) - e0[i];
        let h = step_size(&LB, c_eff, delta, ch, if which == 2 { ell * (1.0 + c_eff / delta) } else { 1.0 });
        let mut checker = Checker::new(&bound, &e0);
        let t_end = checker.t_enter + 5.0;
        let steps = (t_end / h).ceil() as usize;
        prop_assume!(steps <= 200_000);

        let nz = obs.state_len();
        let mut y = vec![0.0; n + nz]; // [X, z], X(0) = 0
        obs.init(&vec![0.0; n], &mut y[n..]);
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
            let (X, z) = y.split_at(n);
            let (dX, dz) = dy.split_at_mut(n);
            let w = vec![t.sin(); n];
            let mut dh = vec![0.0; n];
            obs.d_hat(z, X, &mut dh);
            let e: Vec<f64> = (0..n).map(|i| dh[i] - d(t, i)).collect();
            obs.derivative(z, X, &w, Some(&e), dz);
            for i in 0..n {
                dX[i] = (0..n).map(|j| A[(i, j)] * X[j]).sum::<f64>() + gains[i] * (w[i] + d(t, i));
            }
        };
        let mut s = vec![0.0; 5 * (n + nz)];
        let mut dh = vec![0.0; n];
        let mut dy = vec![0.0; n + nz];
        for k in 0..=steps {
            let t = k as f64 * h;
            obs.d_hat(&y[n..], &y[..n], &mut dh);
            let e: Vec<f64> = (0..n).map(|i| dh[i] - d(t, i)).collect();
            // The forcing ḋ + c·sat(ê/δ) of the error dynamics, read off the observer itself:
            // ė = d̂̇ − ḋ = −LB e − forcing.
            f(t, &y, &mut dy);
            let mut dhdot = vec![0.0; n];
            for i in 0..n {
                dhdot[i] = dy[n + i] + (0..n).map(|j| L[(i, j)] * dy[j]).sum::<f64>();
            }
            let fo: Vec<f64> = (0..n)
                .map(|i| ch[i].d_dot(t) - dhdot[i] - (0..n).map(|j| LB[(i, j)] * e[j]).sum::<f64>())
                .collect();
            // The observer's error dynamics have the form the theorem assumes.
            prop_assert!(
                norm(&fo) <= bound.input_bound * (1.0 + SLACK) + 1e-9,
                "t = {t}: ‖ḋ + c·sat‖ = {} > ε + c√n = {}", norm(&fo), bound.input_bound
            );
            checker.sample(t, &e, &LB, &fo)?;
            rk4_step(&mut f, t, h, &mut y, &mut s);
        }
    }
}

/// Why `docs/observer.md` writes `c√n`: with the paper's `c` the claimed ball is too small.
/// `LB = I`, `Q = I` (`Φ = I/2`), `ε = 0`, `ϑ = 0.9`, `n = 3`, and a switching term that
/// pushes outward, `sat = −sign(e)`: at `e = ρ(1, 1, 1)/√3` with `ρ = 1.5c`, outside the
/// paper's `r = c/ϑ`, `V̇ = −ρ² + c√3 ρ > 0`, while the corrected `r` contains that point.
#[test]
fn paper_radius_without_sqrt_n_is_wrong() {
    let c = 1.0;
    let vartheta = 0.9;
    let b = iss_bound(
        Mat::<f64>::identity(3, 3).as_ref(),
        Mat::<f64>::identity(3, 3).as_ref(),
        0.0,
        c,
        vartheta,
    )
    .unwrap();
    let r_paper = 2.0 * c * b.sigma_max_phi / (vartheta * b.sigma_min_q);
    let rho = 1.5 * c;
    let e = [rho / 3f64.sqrt(); 3];
    // ė = −e − c·(−1, −1, −1)
    let edot: Vec<f64> = e.iter().map(|x| -x + c).collect();
    let vdot: f64 = (0..3).map(|i| 2.0 * e[i] * b.Phi[(i, i)] * edot[i]).sum();
    assert!(rho > r_paper);
    assert!(vdot > 0.0, "V̇ = {vdot}");
    assert!(rho < b.r, "corrected r = {}", b.r);
}

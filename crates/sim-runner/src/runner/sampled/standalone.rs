//! The sampled controller on its own, fed with measurements from outside: what the FMU
//! (`crates/fmu`, docs/fmu.md) runs at each communication point.
//!
//! It is the loops' own [`Controller`] (observer, eq. 20 with K, the controller's limiter, the
//! delay line and, with `controller.drive_model`, the modelled drive: the observer's w_m from
//! the modelled force F̂, the feed-forward asked of the drive ahead of time and the drive-aware
//! gain with its predictive law), the slice form with the slice observer. Its sensors are not
//! used: the measured positions and speeds come in. The reference and the feed-forward u_e
//! are computed at t_k = (k·m)·dt, with m grid steps per sample, exactly as the loops compute
//! them at that grid point, so that given a run's measurements the commands and estimates are
//! that run's, bit for bit (`tests/standalone.rs`).

use std::borrow::Cow;

use train_model::{Profile, TrainModel};

use super::{Controller, Setup};
use crate::blocks::actuators::ActuatorsParams;
use crate::config::scenario::Scenario;
use crate::runner::{Prepared, RunSpec, SimError, StrategyKind};

/// A prepared scenario's sampled controller, stepped sample by sample from outside.
///
/// At each sample: [`SampledController::sample`] with the measured x_m, v_m (absolute
/// positions and speeds of the n units), read [`command`](Self::command) and
/// [`d_hat`](Self::d_hat), then [`advance`](Self::advance) over the period. Cloning it
/// snapshots its whole state (an importer that sets the inputs of one sample twice goes back
/// to the snapshot).
#[derive(Clone)]
pub struct SampledController<'a> {
    ctl: Controller<'a, 0, 0>,
    model: Cow<'a, TrainModel>,
    profile: &'a Profile,
    accel: bool,
    /// (i−1)·S.
    offset: Vec<f64>,
    /// Grid steps per sample and the grid step.
    m: u64,
    dt: f64,
    u_e: Vec<f64>,
}

impl<'a> SampledController<'a> {
    /// Whether [`SampledController::new`] accepts `scenario` and `strategy`, before any
    /// preparation: it refuses a scenario without a `controller` block (nothing fixes the
    /// sample period) and the oracle strategy (it reads the simulator's truth, which a
    /// controller does not have).
    pub fn check(scenario: &Scenario, strategy: StrategyKind) -> Result<(), SimError> {
        if scenario.controller.is_none() {
            return Err(SimError::Invalid {
                field: "controller".into(),
                value: "absent".into(),
                expected: "a \"controller\" block with period_s (the sampled controller's period \
                           is the FMU's communication step)"
                    .into(),
            });
        }
        if strategy == StrategyKind::IdobcOracle {
            return Err(SimError::Invalid {
                field: "strategy".into(),
                value: strategy.as_str().into(),
                expected: "tdobc, idobc_causal or idobc_robust (the oracle reads the simulator's \
                           truth e, which no controller has)"
                    .into(),
            });
        }
        Ok(())
    }

    /// The controller of `p` with the observer `strategy`, before its first sample; the
    /// errors of [`SampledController::check`].
    pub fn new(p: &'a Prepared, strategy: StrategyKind) -> Result<Self, SimError> {
        let s = &p.scenario;
        Self::check(s, strategy)?;
        let spec = RunSpec::new(strategy);
        let setup = Setup::new(p, &spec);
        let default_actuators = ActuatorsParams::default();
        let act = s.actuators.as_ref().unwrap_or(&default_actuators);
        let ctl = Controller::<0, 0>::new(p, &spec, &setup, act);
        Ok(Self {
            ctl,
            u_e: vec![0.0; setup.n],
            offset: setup.plant.offset,
            m: setup.m,
            dt: setup.dt,
            model: setup.plant.model,
            profile: &p.profile,
            accel: s.sim.feedforward_accel,
        })
    }

    /// Number of units n (inputs and outputs per signal).
    pub fn n(&self) -> usize {
        self.ctl.n
    }

    /// The sample period T_s \[s\].
    pub fn period_s(&self) -> f64 {
        self.ctl.period
    }

    /// Index k of the next sample.
    pub fn next_sample(&self) -> usize {
        self.ctl.k
    }

    /// The time t_k = (k·m)·dt of sample k, as the loops compute it \[s\].
    pub fn time_of(&self, k: usize) -> f64 {
        (k as u64 * self.m) as f64 * self.dt
    }

    /// Sample k (the next one) with the measured absolute positions `x_m` \[m\] and speeds
    /// `v_m` \[m/s\] of the n units: reference and u_e at t_k, d̂_k, eq. 20, limiter, delay line.
    ///
    /// # Panics
    /// If `x_m` or `v_m` does not have n entries.
    pub fn sample(&mut self, x_m: &[f64], v_m: &[f64]) {
        let n = self.ctl.n;
        assert!(
            x_m.len() == n && v_m.len() == n,
            "SampledController::sample: {} positions and {} speeds for {n} units",
            x_m.len(),
            v_m.len()
        );
        let t = self.time_of(self.ctl.k);
        let r = self.profile.sample(t);
        self.model.feedforward(r.v, r.a, self.accel, &mut self.u_e);
        self.ctl.x_m.copy_from_slice(x_m);
        self.ctl.v_m.copy_from_slice(v_m);
        self.ctl.control(r, &self.u_e, &self.offset);
    }

    /// The command sent to the drive at the last sample (the limited command of sample k − d)
    /// \[N\].
    pub fn command(&self) -> &[f64] {
        &self.ctl.u_sent
    }

    /// The estimate d̂_k read at the last sample \[N\].
    pub fn d_hat(&self) -> &[f64] {
        &self.ctl.d_hat
    }

    /// Whether the limiter limited each unit's command at the last sample.
    pub fn saturated(&self) -> &[bool] {
        &self.ctl.sat
    }

    /// Steps the observer over the period with the last sample's X_m and w_m held, as the
    /// loops do after a sample.
    pub fn advance(&mut self) {
        let c = &mut self.ctl;
        c.obs.step(c.period, &c.X_m, &c.w_m, None);
    }
}

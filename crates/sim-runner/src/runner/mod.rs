//! The closed loop (docs/closed-loop.md): nonlinear plant, control law (paper eq. 20) and observer,
//! integrated together; one [`Prepared`] scenario, many runs.
//!
//! [`prepare`] does everything that does not depend on the run (validation is already done by
//! the scenario): the plant model, the target profile, the error model at v*, the gain K
//! (synthesized by Theorem 2 or `synthesis.K` as given) and the three observers. A run
//! ([`Prepared::run`]) then only allocates its work buffers and integrates.
//!
//! Control law (docs/closed-loop.md#control-law): u_i = (u_e,i − d̂_i)/ρ̂_i + [K X]_i, with ρ̂ = ρ when
//! `faults.controller_knows` (default) and ρ̂ = 1 otherwise.

mod batch;
mod closed_loop;
mod code;
mod dispatch;
mod dopri5;
mod drive_gain;
mod error;
mod gain;
mod instance;
mod sampled;

use serde::{Deserialize, Serialize};
use std::borrow::Cow;

use dobc::{FixedObserver, Observer};
use train_model::model::FixedPlant;
use train_model::{ErrorModel, Profile, TrainModel, validate_rho};

use crate::base::isa::{Isa, IsaError};
use crate::blocks::disturbance::Disturbance;
use crate::config::scenario::Scenario;
use crate::metrics::{Metrics, RecoveryWindow};

pub use dispatch::{BatchKernel, Unbatched};
pub use drive_gain::DriveGainReport;
pub use error::SimError;
pub use gain::{Recheck, SynthesisReport, certificate_data, recheck};
pub use sampled::standalone::SampledController;

/// The observer strategies (docs/observer.md#strategies).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StrategyKind {
    /// Traditional DOBC (c = 0).
    Tdobc,
    /// The paper's IDOBC with ê = e from the simulator's truth (not realizable).
    IdobcOracle,
    /// Realizable IDOBC with the velocity-predictor surrogate ê.
    IdobcCausal,
    /// Realizable IDOBC for noisy measurements: the causal surrogate with its boundary layer
    /// widened to the measured noise level (`dobc::Strategy::IdobcRobust`, see
    /// `docs/observer.md#robust`).
    IdobcRobust,
}

impl StrategyKind {
    /// All strategies, in report order.
    pub const ALL: [Self; 4] = [
        Self::Tdobc,
        Self::IdobcOracle,
        Self::IdobcCausal,
        Self::IdobcRobust,
    ];

    /// The three strategies of the paper's comparison (the default of `xtask sweep`, so that
    /// sweeps written before `idobc_robust` existed are unchanged).
    pub const PAPER: [Self; 3] = [Self::Tdobc, Self::IdobcOracle, Self::IdobcCausal];

    /// The report key: `tdobc`, `idobc_oracle`, `idobc_causal`, `idobc_robust`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Tdobc => "tdobc",
            Self::IdobcOracle => "idobc_oracle",
            Self::IdobcCausal => "idobc_causal",
            Self::IdobcRobust => "idobc_robust",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for StrategyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What varies between runs of one prepared scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// The observer.
    pub strategy: StrategyKind,
    /// Some(s): the disturbance draw r (and any noise) comes from seed s (docs/scenario.md#disturbance, via
    /// [`crate::blocks::rng`]); None: the scenario's explicit values.
    pub seed: Option<u64>,
    /// Overrides the physical ρ of `faults.rho`. The controller's ρ̂ follows it when the
    /// controller knows the faults, but K is the prepared one: use [`Prepared::with_rho`] to
    /// re-synthesize K for another fault vector.
    pub rho: Option<Vec<f64>>,
}

impl RunSpec {
    /// A run of `strategy` with the scenario's own disturbance and faults.
    pub fn new(strategy: StrategyKind) -> Self {
        Self {
            strategy,
            seed: None,
            rho: None,
        }
    }
}

/// Result of one run.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// Metrics over the samples taken (all of them unless the run diverged).
    pub metrics: Metrics,
    /// Some(t): the state became non-finite at t and the run stopped there; the metrics cover
    /// the samples before t.
    pub diverged_at_s: Option<f64>,
}

/// A scenario made ready to run: model, profile, K and observers.
#[derive(Clone, Debug)]
pub struct Prepared {
    scenario: Scenario,
    model: TrainModel,
    profile: Profile,
    error_model: ErrorModel,
    rho_hat: Vec<f64>,
    /// K row-major (n × 2n; n × 3n for the drive-aware gain).
    K: Vec<f64>,
    observers: [dobc::Observer; 4],
    synthesis: SynthesisReport,
    steps: u64,
    recovery: Option<RecoveryWindow>,
    breakpoints: Vec<f64>,
    /// The instruction set of every dispatch of this design's runs.
    isa: Isa,
    /// `controller.drive_model` with `"observer"`: the sampled drive model at rest, the
    /// controller's own delay included (the observer's w_m is then the modelled force);
    /// each run starts from a copy.
    drive_observer: Option<dobc::DriveModel>,
    /// `controller.drive_model` with `"gain"`: the predictive law of the drive-aware K.
    drive_law: Option<drive_gain::DriveLaw>,
}

/// Prepares a (validated) scenario: builds the model and profile, synthesizes K (or takes
/// `synthesis.K`) and builds the observers. Its runs take the process's instruction set
/// ([`Isa::current`], `URT_ISA`); an invalid `URT_ISA` is [`SimError::Isa`].
pub fn prepare(scenario: &Scenario) -> Result<Prepared, SimError> {
    scenario.validate()?;
    build(scenario.clone(), None, Isa::current()?)
}

/// Prepares a (validated) scenario with the gain K (and its synthesis report) of `gain_of`,
/// without solving an LMI: for sweeps whose points differ only in fields the synthesis does not
/// read. The caller answers for that; nothing here checks it.
pub fn prepare_with_gain(scenario: &Scenario, gain_of: &Prepared) -> Result<Prepared, SimError> {
    scenario.validate()?;
    build(
        scenario.clone(),
        Some((&gain_of.synthesis, &gain_of.K)),
        gain_of.isa,
    )
}

impl Prepared {
    /// The external force O(t) of a run seeded with `seed`, over the run's horizon
    /// (`steps`·dt). Shared by every loop, so that a seed draws the same disturbance in the
    /// continuous, sampled and batched runs.
    fn disturbance(&self, seed: Option<u64>) -> Disturbance {
        let s = &self.scenario;
        Disturbance::new(&s.disturbance, s.n(), self.steps as f64 * s.sim.dt_s, seed)
    }

    /// The plant model and the controller's ρ̂ of a run: the prepared ones, or, for a ρ
    /// override (validated by [`Prepared::check_spec`] before any loop starts), the model
    /// rebuilt with that ρ and the ρ̂ the controller then believes. Shared by every loop, so
    /// that a ρ override means the same in the continuous, sampled and batched runs.
    fn plant_for(&self, rho: Option<&[f64]>) -> (Cow<'_, TrainModel>, Vec<f64>) {
        let s = &self.scenario;
        match rho {
            Some(rho) => (
                Cow::Owned(TrainModel::new(&s.train, &s.track, rho).expect("validated rho")),
                rho_hat_of(s, rho),
            ),
            None => (Cow::Borrowed(&self.model), self.rho_hat.clone()),
        }
    }
}

fn rho_hat_of(scenario: &Scenario, rho: &[f64]) -> Vec<f64> {
    if scenario.faults.controller_knows {
        rho.to_vec()
    } else {
        vec![1.0; rho.len()]
    }
}

fn build(
    scenario: Scenario,
    reuse: Option<(&SynthesisReport, &[f64])>,
    isa: Isa,
) -> Result<Prepared, SimError> {
    let rho = scenario.rho();
    let n = scenario.n();
    let model = TrainModel::new(&scenario.train, &scenario.track, &rho)?;
    let profile = Profile::from_params(&scenario.profile)?;
    let v_star = scenario
        .synthesis
        .v_star_mps
        .unwrap_or(profile.cruise_speed());
    let error_model = model.error_model(v_star);
    let rho_hat = rho_hat_of(&scenario, &rho);
    let L = gain::observer_gain(n, scenario.observer.l_b);
    let (mut synthesis, K) = match reuse {
        Some((s, K)) => (s.clone(), K.to_vec()),
        None => gain::controller_gain(&scenario, &error_model, &L, &rho_hat, v_star)?,
    };
    let drive_law = match scenario.drive_gain() {
        Some(d) => {
            let (law, horizon, radius) = drive_gain::law(&scenario, d, &error_model, &rho_hat, &K)?;
            if let Some(r) = synthesis.drive.as_mut() {
                r.horizon_s = horizon;
                r.sampled_loop_spectral_radius = radius;
            }
            Some(law)
        }
        None => None,
    };
    let o = &scenario.observer;
    let strategies = [
        dobc::Strategy::Tdobc,
        dobc::Strategy::IdobcOracle {
            c: o.c,
            delta: o.delta,
        },
        dobc::Strategy::IdobcCausal {
            c: o.c,
            delta: o.delta,
            ell: o.predictor_gain,
        },
        o.robust_strategy(),
    ];
    let mk = |s| {
        dobc::Observer::new(
            error_model.A.as_ref(),
            error_model.B.as_ref(),
            L.as_ref(),
            s,
        )
    };
    let observers = [
        mk(strategies[0])?,
        mk(strategies[1])?,
        mk(strategies[2])?,
        mk(strategies[3])?,
    ];
    let steps = scenario.steps();
    let t_end = steps as f64 * scenario.sim.dt_s;
    let mut breakpoints = scenario.disturbance.breakpoints();
    let recovery = scenario.disturbance.onset().map(|t_on| RecoveryWindow {
        t_on,
        t_end: breakpoints
            .iter()
            .copied()
            .find(|&b| b > t_on)
            .unwrap_or(t_end)
            .min(t_end),
        band: scenario.sim.recovery_band_m,
    });
    if let train_model::ProfileParams::Trapezoid { accel_mps2, .. } = scenario.profile {
        // a_r jumps at the ends of the acceleration and braking phases.
        let t1 = profile.cruise_speed() / accel_mps2;
        breakpoints.extend([t1, profile.duration() - t1]);
    }
    breakpoints.push(profile.duration());
    breakpoints.retain(|&b| b > 0.0 && b < t_end);
    breakpoints.sort_by(f64::total_cmp);
    breakpoints.dedup();
    let drive_observer = match drive_coefficients(&scenario, |u| u.observer)? {
        Some(c) => Some(dobc::DriveModel::new(&c)?),
        None => None,
    };
    Ok(Prepared {
        scenario,
        model,
        profile,
        error_model,
        rho_hat,
        K,
        observers,
        synthesis,
        steps,
        recovery,
        breakpoints,
        isa,
        drive_observer,
        drive_law,
    })
}

/// Each unit's sampled drive model of `controller.drive_model` (period T_s, the controller's
/// `delay_samples` added to L̂) when `wanted` says that a part of the controller uses it.
fn drive_coefficients(
    scenario: &Scenario,
    wanted: impl Fn(crate::blocks::drive_model::DriveUses) -> bool,
) -> Result<Option<Vec<dobc::DriveCoefficients>>, SimError> {
    let Some(c) = &scenario.controller else {
        return Ok(None);
    };
    let Some(d) = c.drive_model.as_ref().filter(|d| wanted(d.uses())) else {
        return Ok(None);
    };
    (0..scenario.n())
        .map(|i| {
            dobc::DriveCoefficients::new(d.tau(i), d.delay(i), c.period_s, c.delay_samples as usize)
                .map_err(SimError::from)
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

impl Prepared {
    /// The scenario (with defaults filled in).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The gain and its certificate (report.json's `"synthesis"`).
    pub fn synthesis(&self) -> &SynthesisReport {
        &self.synthesis
    }

    /// The controller gain K, row-major n × 2n (n × 3n for the drive-aware gain).
    pub fn gain(&self) -> &[f64] {
        &self.K
    }

    /// The controller's belief ρ̂.
    pub fn rho_hat(&self) -> &[f64] {
        &self.rho_hat
    }

    /// Number of integration steps N (grid samples N + 1).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The target profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// The same scenario with physical fault vector `rho`. K is re-synthesized when the
    /// controller knows the faults (ρ̂ = ρ changes the LMI) and no `synthesis.K` is given;
    /// otherwise K is kept. No cache: every call solves the LMI again when it must.
    pub fn with_rho(&self, rho: &[f64]) -> Result<Prepared, SimError> {
        validate_rho("rho", rho, self.scenario.n())?;
        let mut s = self.scenario.clone();
        s.faults.rho = Some(rho.to_vec());
        let must_resynthesize = s.faults.controller_knows && s.synthesis.K.is_none();
        if must_resynthesize {
            build(s, None, self.isa)
        } else {
            build(s, Some((&self.synthesis, &self.K)), self.isa)
        }
    }

    /// The instruction set this design's runs dispatch to.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// The same design with its runs forced to instruction set `isa` (whatever `URT_ISA`
    /// says); an error when this CPU lacks it. Every instruction set gives the same bits.
    pub fn with_isa(mut self, isa: Isa) -> Result<Prepared, IsaError> {
        if let Some(missing) = isa.missing() {
            return Err(IsaError::Unsupported { isa, missing });
        }
        self.isa = isa;
        Ok(self)
    }

    /// Checks a run spec against the scenario (ρ override length and range).
    pub fn check_spec(&self, spec: &RunSpec) -> Result<(), SimError> {
        if let Some(rho) = &spec.rho {
            validate_rho("rho", rho, self.scenario.n())?;
        }
        Ok(())
    }
}

/// The fixed-size forms of a design's observer and plant for `N` units (`NX` = 2N), or None
/// when either has none (another unit count; an observer matrix not stored by columns). The
/// one condition under which a fixed-size continuous loop runs: the loops and the dispatch's
/// [`Prepared::fixed_instance`] ask it here, so that they cannot disagree.
#[inline(always)]
pub(crate) fn fixed_forms<'m, const N: usize, const NX: usize>(
    obs: &Observer,
    model: &'m TrainModel,
) -> Option<(FixedObserver<N, NX>, FixedPlant<'m, N>)> {
    Some((obs.fixed::<N, NX>()?, model.fixed::<N>()?))
}

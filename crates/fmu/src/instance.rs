//! One FMU instance: the FMI 3.0 co-simulation state machine around a
//! [`SampledController`], in safe Rust (the C functions in [`crate::fmi3`] only convert
//! arguments).
//!
//! Timing (docs/fmu.md#timing): communication point k is t = startTime + k·T_s, sample k of the
//! controller. The outputs at point k are computed from the inputs set at point k (direct
//! feedthrough, declared in the model structure), on a copy of the controller's state at the
//! start of the point, when they are first read after a change of the inputs, so inputs may be
//! set again and the outputs read again at the same point. `fmi3DoStep(t_k, T_s)` keeps that
//! sample (computing it if nobody read the outputs), steps the observer over the period and
//! moves to point k + 1.

use std::mem::ManuallyDrop;
use std::ptr::NonNull;

use sim_runner::drive_model::DriveModelParams;
use sim_runner::{Prepared, SampledController, StrategyKind};

use crate::layout::{Layout, Var};
use crate::resources::Loaded;

/// fmi3Status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    /// fmi3OK.
    Ok = 0,
    /// fmi3Error: the call was refused; the instance is unchanged.
    Error = 3,
    /// fmi3Fatal: a panic was caught; the instance must not be used any more.
    Fatal = 4,
}

/// The FMI states this FMU goes through (no Event Mode, no Configuration Mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
}

/// A refused call: the message for the log.
pub type Refusal = String;

/// The controller's state at the start of the current point and, once computed, that state
/// with the point's sample taken.
struct Controllers {
    committed: SampledController<'static>,
    pending: Option<SampledController<'static>>,
}

/// One instance.
pub struct Instance {
    layout: Layout,
    mode: Mode,
    strategy: StrategyKind,
    start_time: f64,
    /// x_m then v_m.
    inputs: Vec<f64>,
    start_inputs: Vec<f64>,
    /// Borrows `prepared`; dropped first (see Drop).
    ctl: ManuallyDrop<Controllers>,
    /// Owned (from Box::into_raw), freed in Drop after `ctl`.
    prepared: NonNull<Prepared>,
}

impl Instance {
    /// An instance of the loaded resources.
    pub fn new(loaded: Loaded) -> Result<Self, Refusal> {
        let strategy = loaded.controller.strategy;
        let prepared = NonNull::from(Box::leak(Box::new(loaded.prepared)));
        // SAFETY: `prepared` is a live heap allocation that this instance owns and frees only
        // in Drop, after every controller borrowing it has been dropped; it is never moved or
        // mutated while they live, so a shared 'static borrow of it is valid for their lives.
        let p: &'static Prepared = unsafe { prepared.as_ref() };
        let committed = match SampledController::new(p, strategy) {
            Ok(c) => c,
            Err(e) => {
                // SAFETY: nothing borrows `prepared` (the constructor failed); reclaim it.
                drop(unsafe { Box::from_raw(prepared.as_ptr()) });
                return Err(e.to_string());
            }
        };
        let s = p.scenario();
        let n = s.n();
        let drive = s.controller.as_ref().and_then(|c| c.drive_model.as_ref());
        let mut start_inputs: Vec<f64> = (0..n).map(|i| -(i as f64 * s.train.spacing_m)).collect();
        start_inputs.resize(2 * n, 0.0);
        Ok(Self {
            layout: Layout::new(n, s.gain_columns(), drive.is_some()),
            mode: Mode::Instantiated,
            strategy,
            start_time: 0.0,
            inputs: start_inputs.clone(),
            start_inputs,
            ctl: ManuallyDrop::new(Controllers {
                committed,
                pending: None,
            }),
            prepared,
        })
    }

    fn prepared(&self) -> &Prepared {
        // SAFETY: see `new`; valid until Drop.
        unsafe { self.prepared.as_ref() }
    }

    /// `controller.drive_model` (present exactly when the layout has the drive variables).
    fn drive_model(&self) -> Option<&DriveModelParams> {
        let c = self.prepared().scenario().controller.as_ref();
        c.and_then(|c| c.drive_model.as_ref())
    }

    /// The current point's sample, computed from the inputs if not yet.
    fn pending(&mut self) -> &SampledController<'static> {
        let n = self.layout.n();
        let Controllers { committed, pending } = &mut *self.ctl;
        pending.get_or_insert_with(|| {
            let mut c = committed.clone();
            c.sample(&self.inputs[..n], &self.inputs[n..]);
            c
        })
    }

    fn time(&self) -> f64 {
        let c = &self.ctl.committed;
        self.start_time + c.time_of(c.next_sample())
    }

    /// fmi3EnterInitializationMode.
    pub fn enter_initialization(&mut self, start_time: f64) -> Result<(), Refusal> {
        if self.mode != Mode::Instantiated {
            return Err(format!(
                "fmi3EnterInitializationMode in {:?} mode (expected Instantiated)",
                self.mode
            ));
        }
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time}: expected a finite time"));
        }
        self.start_time = start_time;
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// fmi3ExitInitializationMode: to Step Mode (the FMU has no Event Mode).
    pub fn exit_initialization(&mut self) -> Result<(), Refusal> {
        if self.mode != Mode::Initialization {
            return Err(format!(
                "fmi3ExitInitializationMode in {:?} mode (expected Initialization)",
                self.mode
            ));
        }
        self.mode = Mode::Step;
        Ok(())
    }

    /// The variables of `vrs` for `what` (fmi3GetFloat64 or fmi3SetFloat64), all checked
    /// before anything changes: as many values as references, every reference known, and
    /// `refuse` (why a variable may not be accessed now) None for each.
    fn variables(
        &self,
        what: &str,
        vrs: &[u32],
        n_values: usize,
        refuse: impl Fn(Var) -> Option<String>,
    ) -> Result<Vec<Var>, Refusal> {
        if vrs.len() != n_values {
            return Err(format!(
                "{what}: {} value references and {n_values} values (all variables are scalars)",
                vrs.len()
            ));
        }
        vrs.iter()
            .map(|&vr| {
                let v = self
                    .layout
                    .var(vr)
                    .ok_or_else(|| format!("{what}: unknown value reference {vr}"))?;
                match refuse(v) {
                    Some(why) => Err(format!(
                        "{what}: value reference {vr} ({}) {why}",
                        self.layout.name(v)
                    )),
                    None => Ok(v),
                }
            })
            .collect()
    }

    /// fmi3SetFloat64: inputs only (every other variable is an output, a constant or time).
    pub fn set(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Refusal> {
        if self.mode == Mode::Terminated {
            return Err("fmi3SetFloat64 after fmi3Terminate".into());
        }
        let n = self.layout.n();
        let slot = |v| match v {
            Var::PositionIn(i) => Some(i),
            Var::SpeedIn(i) => Some(n + i),
            _ => None,
        };
        let vars = self.variables("fmi3SetFloat64", vrs, values.len(), |v| {
            slot(v).is_none().then(|| "is not an input".into())
        })?;
        for (v, &x) in vars.into_iter().zip(values) {
            if let Some(s) = slot(v) {
                self.inputs[s] = x;
            }
        }
        self.ctl.pending = None;
        Ok(())
    }

    /// fmi3GetFloat64.
    pub fn get(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Refusal> {
        let n = self.layout.n();
        let mode = self.mode;
        let vars = self.variables("fmi3GetFloat64", vrs, values.len(), |v| {
            (matches!(v, Var::Command(_) | Var::Estimate(_))
                && matches!(mode, Mode::Instantiated | Mode::Terminated))
            .then(|| {
                format!("is an output, read in {mode:?} mode (from fmi3EnterInitializationMode on)")
            })
        })?;
        let time = self.time();
        for (v, out) in vars.into_iter().zip(values.iter_mut()) {
            *out = match v {
                Var::Time => time,
                Var::PositionIn(i) => self.inputs[i],
                Var::SpeedIn(i) => self.inputs[n + i],
                Var::Command(i) => self.pending().command()[i],
                Var::Estimate(i) => self.pending().d_hat()[i],
                Var::Period => self.ctl.committed.period_s(),
                Var::RhoHat(i) => self.prepared().rho_hat()[i],
                Var::Gain(i, j) => self.prepared().gain()[i * self.layout.gain_columns() + j],
                Var::DriveLag(i) => self.drive_model().map_or(f64::NAN, |d| d.tau(i)),
                Var::DriveDelay(i) => self.drive_model().map_or(f64::NAN, |d| d.delay(i)),
            };
        }
        Ok(())
    }

    /// fmi3DoStep from `t` over `h`: must be the current point and the controller period.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<f64, Refusal> {
        if self.mode != Mode::Step {
            return Err(format!(
                "fmi3DoStep in {:?} mode (expected Step)",
                self.mode
            ));
        }
        let period = self.ctl.committed.period_s();
        if !within(h, period, 1e-9 * period) {
            return Err(format!(
                "fmi3DoStep: communicationStepSize = {h}: expected the controller period {period} s \
                 (canHandleVariableCommunicationStepSize is false)"
            ));
        }
        let now = self.time();
        if !within(t, now, 1e-6 * period) {
            return Err(format!(
                "fmi3DoStep: currentCommunicationPoint = {t}: expected {now} (sample {} at \
                 startTime + k * {period} s)",
                self.ctl.committed.next_sample()
            ));
        }
        self.pending();
        let c = &mut *self.ctl;
        c.committed = c.pending.take().expect("computed just above");
        c.committed.advance();
        Ok(self.time())
    }

    /// fmi3Terminate.
    pub fn terminate(&mut self) -> Result<(), Refusal> {
        match self.mode {
            Mode::Initialization | Mode::Step => {
                self.mode = Mode::Terminated;
                Ok(())
            }
            m => Err(format!("fmi3Terminate in {m:?} mode")),
        }
    }

    /// fmi3Reset: back to Instantiated with the start values.
    pub fn reset(&mut self) -> Result<(), Refusal> {
        let p: &'static Prepared = {
            // SAFETY: see `new`.
            unsafe { self.prepared.as_ref() }
        };
        let fresh = SampledController::new(p, self.strategy).map_err(|e| e.to_string())?;
        *self.ctl = Controllers {
            committed: fresh,
            pending: None,
        };
        self.inputs.clone_from(&self.start_inputs);
        self.start_time = 0.0;
        self.mode = Mode::Instantiated;
        Ok(())
    }
}

/// |a − b| ≤ tol; false for NaN.
fn within(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the controllers are dropped exactly once, here, before `prepared`, which
        // they borrow; then `prepared` (from Box::leak in `new`) is reclaimed exactly once.
        unsafe {
            ManuallyDrop::drop(&mut self.ctl);
            drop(Box::from_raw(self.prepared.as_ptr()));
        }
    }
}

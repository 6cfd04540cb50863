//! Batched runs: W runs of one [`Prepared`] design integrated together, one per SIMD lane
//! (`docs/performance.md#batched-runs`).
//!
//! The runs of a sweep share every matrix (A, B, K, L), the plant and the time grid, and differ
//! only in their seed's draws (the disturbance's r, noise knots). A batch holds the state
//! component-major, `[[f64; W]; D]` (component j of every lane in one vector), applies each
//! shared matrix entry to all lanes at once, computes the reference and the feed-forward once
//! per time for all lanes, and evaluates each lane's own disturbance with the scalar code.
//!
//! Bit-identical to the scalar path: every lane performs the operations of the scalar
//! fixed-size loop in the same order (no fused multiply-add, no reassociation, no vector
//! min/max or transcendental functions; `sin` is called per lane through the same function),
//! feeds its own metrics, and stops at the exact step where the scalar run stops if it
//! diverges. The property tests in `tests/batch.rs` compare every metric's bits.
//!
//! What is batched: the continuous loop with RK4 ([`Integrator::Rk4`]) and the sampled
//! controller with its sensors and actuators (`runner/sampled/lanes.rs`: the plant's grid on
//! lanes, each lane's controller, drive and deployment metrics scalar), n ∈ {2, 3, 4, 6, 8,
//! 12}, every strategy, every disturbance kind, fault vectors (one ρ per batch), runs without
//! traces. What is not ([`Unbatched`]): the dopri5 integrator, other n, CPUs without AVX2;
//! such runs take the scalar path.
//!
//! Module layout: `plant` (the plant side of W lanes, shared with the sampled loop), `kernel`
//! (the continuous right-hand side of W lanes), `rk4` (its integrator with the divergence
//! mask), `dispatch` (CPU features, n and strategy).

mod dispatch;
mod kernel;
mod plant;
mod rk4;

use std::borrow::Cow;
use std::fmt;

use dobc::Observer;
use train_model::TrainModel;

pub use dispatch::BatchKernel;
pub(in crate::runner) use plant::PlantLanes;
pub(in crate::runner) use rk4::bad_sample;

use super::{Prepared, RunOutcome, RunSpec};
use crate::disturbance::Disturbance;
use crate::disturbance::lanes::DisturbanceLanes;
use crate::isa::Isa;
use crate::metrics::RecoveryWindow;
use crate::scenario::Integrator;
use kernel::Kernel;

/// Why the runs of a design are not batched (they then take the scalar path).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unbatched {
    /// The scenario integrates with dopri5.
    Dopri5,
    /// No batched kernel for this number of units.
    Units(usize),
    /// The CPU lacks the instruction set (AVX2) of every batched kernel, or of the one asked for.
    Cpu,
    /// The design's instruction set ([`Prepared::isa`], `URT_ISA`) is below every batched
    /// kernel's, or the one asked for.
    Isa(Isa),
    /// The observer has no fixed-size form.
    Observer,
}

impl fmt::Display for Unbatched {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dopri5 => f.write_str("the dopri5 integrator is not batched"),
            Self::Units(n) => write!(
                f,
                "n = {n} has no batched kernel (n ∈ {:?} have)",
                dispatch::UNITS
            ),
            Self::Cpu => f.write_str("this CPU has no AVX2"),
            Self::Isa(isa) => write!(f, "the instruction set is forced to {isa} (URT_ISA)"),
            Self::Observer => f.write_str("the observer has no fixed-size form"),
        }
    }
}

/// One batch: the shared design and each lane's own disturbance.
pub(super) struct Batch<'a> {
    p: &'a Prepared,
    obs: &'a Observer,
    model: Cow<'a, TrainModel>,
    rho_hat: Vec<f64>,
    /// The runs (1 ≤ len ≤ lanes).
    specs: &'a [RunSpec],
    /// One per lane (padding lanes repeat the first run).
    dists: Vec<Disturbance>,
}

fn arr<const N: usize>(v: &[f64]) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(&v[..N]);
    a
}

impl<'a> Batch<'a> {
    /// The runs `specs` (1 ≤ len ≤ lanes, one strategy and one ρ override) as a batch of
    /// `lanes` lanes.
    fn new(p: &'a Prepared, specs: &'a [RunSpec], lanes: usize) -> Self {
        let s = &p.scenario;
        let first = &specs[0];
        debug_assert!(
            specs
                .iter()
                .all(|r| r.strategy == first.strategy && r.rho == first.rho)
        );
        // As the scalar loop's setup (closed_loop::Loop::new).
        let (model, rho_hat) = p.plant_for(first.rho.as_deref());
        let horizon = p.steps as f64 * s.sim.dt_s;
        let dists = (0..lanes)
            .map(|l| {
                let seed = specs.get(l).unwrap_or(first).seed;
                Disturbance::new(&s.disturbance, s.n(), horizon, seed)
            })
            .collect();
        Self {
            p,
            obs: &p.observers[first.strategy.index()],
            model,
            rho_hat,
            specs,
            dists,
        }
    }

    fn n(&self) -> usize {
        self.p.scenario.n()
    }

    fn strategy(&self) -> dobc::Strategy {
        self.obs.strategy()
    }

    fn steps(&self) -> u64 {
        self.p.steps
    }

    fn dt(&self) -> f64 {
        self.p.scenario.sim.dt_s
    }

    fn recovery(&self) -> Option<RecoveryWindow> {
        self.p.recovery
    }

    fn used(&self) -> usize {
        self.specs.len()
    }

    /// y(0) as the scalar loop's: X(0) = 0 and the observer's initial state.
    fn initial(&self) -> Vec<f64> {
        let n = self.n();
        let mut y = vec![0.0; 2 * n + self.obs.state_len()];
        self.obs.init(&vec![0.0; 2 * n], &mut y[2 * n..]);
        y
    }

    /// The kernel's arrays; None when the observer or the plant has no fixed form of size N.
    fn kernel<const N: usize, const NX: usize, const W: usize>(
        &self,
    ) -> Option<Kernel<'_, N, NX, W>> {
        if self.dists.len() != W {
            return None;
        }
        let p = self.p;
        let n = N;
        let model = &*self.model;
        let rows = |v: &dyn Fn(usize, usize) -> f64| -> [[f64; NX]; N] {
            std::array::from_fn(|i| std::array::from_fn(|j| v(i, j)))
        };
        let offset: Vec<f64> = (0..n).map(|i| i as f64 * model.spacing()).collect();
        let inv_rho_hat: Vec<f64> = self.rho_hat.iter().map(|r| 1.0 / r).collect();
        Some(Kernel {
            plant: PlantLanes {
                profile: &p.profile,
                accel: p.scenario.sim.feedforward_accel,
                dist: DisturbanceLanes::new(std::array::from_fn(|l| &self.dists[l])),
                plant: model.fixed::<N>()?,
                offset: arr(&offset),
                a_v: rows(&|i, j| p.error_model.A[(n + i, j)]),
                rho: arr(model.rho()),
                masses: arr(model.masses()),
            },
            obs: self.obs.fixed::<N, NX>()?,
            K: rows(&|i, j| p.K[i * NX + j]),
            inv_rho_hat: arr(&inv_rho_hat),
            rho_hat: arr(&self.rho_hat),
        })
    }
}

impl Prepared {
    /// The batched kernel [`Prepared::run_batch`] uses for this design on this CPU and its
    /// instruction set ([`Prepared::isa`]), or why its runs are not batched.
    pub fn batch_kernel(&self) -> Result<BatchKernel, Unbatched> {
        self.batchable()?;
        let mut on_cpu = BatchKernel::ALL.into_iter().filter(|k| k.supported());
        let mut any = false;
        on_cpu
            .find(|k| {
                any = true;
                k.isa() <= self.isa
            })
            .ok_or(if any {
                Unbatched::Isa(self.isa)
            } else {
                Unbatched::Cpu
            })
    }

    fn batchable(&self) -> Result<(), Unbatched> {
        let s = &self.scenario;
        if s.sim.integrator != Integrator::Rk4 {
            return Err(Unbatched::Dopri5);
        }
        let n = s.n();
        if !dispatch::UNITS.contains(&n) {
            return Err(Unbatched::Units(n));
        }
        Ok(())
    }

    /// Runs `specs` (no traces), batched where the design allows ([`Prepared::batch_kernel`]),
    /// one by one on the scalar path otherwise. Outcome k equals `self.run(&specs[k], None)`
    /// bit for bit; consecutive specs with the same strategy and ρ override share batches.
    ///
    /// # Panics
    /// If a `spec.rho` is invalid, as [`Prepared::run`].
    pub fn run_batch(&self, specs: &[RunSpec]) -> Vec<RunOutcome> {
        match self.batch_kernel() {
            Ok(k) => self
                .run_batch_with(specs, k)
                .unwrap_or_else(|_| self.run_scalar(specs)),
            Err(_) => self.run_scalar(specs),
        }
    }

    fn run_scalar(&self, specs: &[RunSpec]) -> Vec<RunOutcome> {
        specs.iter().map(|s| self.run(s, None)).collect()
    }

    /// [`Prepared::run_batch`] on the given kernel (for comparing kernels): an error when the
    /// design is not batched, the CPU lacks the kernel's instruction set or the design's
    /// instruction set ([`Prepared::isa`]) is below it.
    ///
    /// # Panics
    /// If a `spec.rho` is invalid, as [`Prepared::run`].
    pub fn run_batch_with(
        &self,
        specs: &[RunSpec],
        kernel: BatchKernel,
    ) -> Result<Vec<RunOutcome>, Unbatched> {
        self.batchable()?;
        if !kernel.supported() {
            return Err(Unbatched::Cpu);
        }
        if kernel.isa() > self.isa {
            return Err(Unbatched::Isa(self.isa));
        }
        for spec in specs {
            if let Err(e) = self.check_spec(spec) {
                panic!("Prepared::run_batch: {e}");
            }
        }
        let lanes = kernel.lanes();
        let mut out = Vec::with_capacity(specs.len());
        let mut rest = specs;
        while let Some(first) = rest.first() {
            let len = rest
                .iter()
                .take(lanes)
                .take_while(|s| s.strategy == first.strategy && s.rho == first.rho)
                .count();
            let batch = Batch::new(self, &rest[..len], lanes);
            out.extend(dispatch::run(&batch, kernel)?);
            rest = &rest[len..];
        }
        Ok(out)
    }
}

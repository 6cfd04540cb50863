//! The continuous fixed-size loop: W runs of one [`Prepared`] design integrated together, one
//! per SIMD lane (`docs/performance.md#batched-runs`), and with W = 1 every single run whose
//! unit count has a compiled instance (`Prepared::run`, which may record traces).
//!
//! The runs of a sweep share every matrix (A, B, K, L), the plant and the time grid, and differ
//! only in their seed's draws (the disturbance's r, noise knots). A batch holds the state
//! component-major, `[[f64; W]; D]` (component j of every lane in one vector), applies each
//! shared matrix entry to all lanes at once, computes the reference and the feed-forward once
//! per time for all lanes, and evaluates each lane's own disturbance with the scalar code.
//!
//! Bit-identical to the slice loop (`runner/closed_loop.rs`): every lane performs its
//! operations in its order (no fused multiply-add, no reassociation, no vector min/max or
//! transcendental functions; `sin` is called per lane through the same function), feeds its
//! own metrics, and stops at the exact step where the slice loop stops if it diverges. The
//! property tests in `tests/batch.rs` compare every metric's bits, and
//! `tests/fixed_instances.rs` every single-run instance against the slice loop.
//!
//! What is batched (W = 4): the continuous loop with RK4 ([`Integrator::Rk4`]) and the sampled
//! controller with its sensors and actuators (`runner/sampled/lanes.rs`: the plant's grid on
//! lanes, each lane's controller, drive and deployment metrics scalar), n ∈ {2, 3, 4, 6, 8,
//! 12}, every strategy, every disturbance kind, fault vectors (one ρ per batch), runs without
//! traces. What is not ([`Unbatched`]): the dopri5 integrator, other n, CPUs without AVX2;
//! such runs take the single-run path. A single run (W = 1) has instances for n ∈ {2, 3, 4, 6,
//! 8, 12, 24, 48}, with the blocked AVX right-hand side of `avx` for n = 8, 12, 24, 48.
//!
//! Module layout: `plant` (the plant side of W lanes, shared with the sampled loop), `kernel`
//! (the continuous right-hand side of W lanes), `avx` (a single run's blocked right-hand side),
//! `rk4` (the integrator with the divergence mask and the single run's traces); the dispatch
//! (CPU features, n and strategy) and the grouping of runs into batches are
//! `runner/dispatch.rs`.

#[cfg(target_arch = "x86_64")]
mod avx;
mod kernel;
mod plant;
mod rk4;

use dobc::Observer;

pub(in crate::runner) use kernel::Kernel;
pub(in crate::runner) use plant::PlantLanes;
pub(in crate::runner) use rk4::{bad_sample, rk4};

use super::{Prepared, RunSpec};
use crate::blocks::disturbance::Disturbance;
use crate::kernel::slice::SlicePlant;
use crate::kernel::{arr, rows, transpose};
use crate::metrics::RecoveryWindow;

/// One batch: the shared design and each lane's own disturbance.
pub(in crate::runner) struct Batch<'a> {
    pub(in crate::runner) p: &'a Prepared,
    obs: &'a Observer,
    plant: SlicePlant<'a>,
    rho_hat: Vec<f64>,
    /// The runs (1 ≤ len ≤ lanes).
    pub(in crate::runner) specs: &'a [RunSpec],
    /// One per lane (padding lanes repeat the first run).
    pub(in crate::runner) dists: Vec<Disturbance>,
}

impl<'a> Batch<'a> {
    /// The runs `specs` (1 ≤ len ≤ lanes, one strategy and one ρ override) as a batch of
    /// `lanes` lanes.
    pub(in crate::runner) fn new(p: &'a Prepared, specs: &'a [RunSpec], lanes: usize) -> Self {
        let first = &specs[0];
        debug_assert!(
            specs
                .iter()
                .all(|r| r.strategy == first.strategy && r.rho == first.rho)
        );
        // As the scalar loop's setup (closed_loop::Loop::new).
        let (model, rho_hat) = p.plant_for(first.rho.as_deref());
        let dists = (0..lanes)
            .map(|l| p.disturbance(specs.get(l).unwrap_or(first).seed))
            .collect();
        Self {
            p,
            obs: &p.observers[first.strategy.index()],
            plant: SlicePlant::new(model, p.error_model.A.as_ref()),
            rho_hat,
            specs,
            dists,
        }
    }

    pub(in crate::runner) fn n(&self) -> usize {
        self.p.scenario.n()
    }

    pub(in crate::runner) fn strategy(&self) -> dobc::Strategy {
        self.obs.strategy()
    }

    pub(in crate::runner) fn steps(&self) -> u64 {
        self.p.steps
    }

    pub(in crate::runner) fn dt(&self) -> f64 {
        self.p.scenario.sim.dt_s
    }

    pub(in crate::runner) fn recovery(&self) -> Option<RecoveryWindow> {
        self.p.recovery
    }

    pub(in crate::runner) fn used(&self) -> usize {
        self.specs.len()
    }

    /// y(0) as the scalar loop's: X(0) = 0 and the observer's initial state.
    pub(in crate::runner) fn initial(&self) -> Vec<f64> {
        let n = self.n();
        let mut y = vec![0.0; 2 * n + self.obs.state_len()];
        self.obs.init(&vec![0.0; 2 * n], &mut y[2 * n..]);
        y
    }

    /// The kernel's arrays; None when the observer or the plant has no fixed form of size N.
    /// On the heap, built in a frame of its own: at n = 48 the kernel is about 260 kB, and the
    /// frame that builds it holds several temporaries of that size, which a caller holding
    /// them beside its loop made more than a sweep thread's 2 MiB of stack.
    #[inline(never)]
    pub(in crate::runner) fn kernel<const N: usize, const NX: usize, const W: usize>(
        &self,
    ) -> Option<Box<Kernel<'_, N, NX, W>>> {
        if self.dists.len() != W {
            return None;
        }
        let (obs, plant) = super::fixed_forms::<N, NX>(self.obs, &self.plant.model)?;
        let inv_rho_hat: Vec<f64> = self.rho_hat.iter().map(|r| 1.0 / r).collect();
        let K = rows(&self.p.K);
        Some(Box::new(Kernel {
            plant: PlantLanes::new(self.p, &self.plant, plant, &self.dists),
            obs,
            KT: transpose(&K),
            K,
            inv_rho_hat: arr(&inv_rho_hat),
            rho_hat: arr(&self.rho_hat),
        }))
    }
}

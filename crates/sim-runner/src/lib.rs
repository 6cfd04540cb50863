//! Closed-loop simulation of DOBC-based tracking control for urban rail trains:
//! scenarios, the simulator, streaming metrics, reports, plots and Monte Carlo sweeps.

pub mod disturbance;
pub mod metrics;
pub mod plot;
pub mod report;
pub mod rng;
pub mod runner;
pub mod scenario;
pub mod sweep;
pub mod trace;

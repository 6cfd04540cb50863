//! The compiled instances of the closed loop: one function per (unit count, strategy, lane
//! width, instruction set), each `#[inline(never)]`, which the dispatch table
//! (`runner/dispatch.rs`) picks for a run or a batch.
//!
//! They sit in modules of their own, apart from the dispatch, so that rustc places them in
//! several codegen units: in the dispatch's one unit, all of them were optimised one after
//! the other on one thread while the other core idled
//! (`docs/performance.md#build-time-units`).

pub(super) mod batched;
pub(super) mod sampled;
pub(super) mod single;

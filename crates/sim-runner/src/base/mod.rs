//! Foundations: the scenario error every block reports in, the instruction-set choice, and
//! per-unit values (one value for all units, or one each).

pub mod error;
pub mod isa;
pub mod per_unit;

//! TODO(rng)

//! TODO(runner)

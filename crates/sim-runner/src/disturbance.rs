//! TODO(disturbance)

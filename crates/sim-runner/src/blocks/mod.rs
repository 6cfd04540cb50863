//! The blocks around the plant and the observer, each with its parameters, validation and
//! lane form: the drive and the controller's limiter, the disturbance, the controller's drive
//! and encoder models, the sensors, and the seeded random streams they draw from.

pub mod actuators;
pub mod disturbance;
pub mod drive_model;
pub mod encoder_model;
pub mod rng;
pub mod sensors;

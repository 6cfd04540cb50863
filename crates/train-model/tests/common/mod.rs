//! Shared fixtures: the paper case of docs/reproduction.md#paper-case, docs/scenario.md.
#![allow(missing_docs)]
#![allow(dead_code)]

use train_model::{PerUnit, TrackParams, TrainParams};

pub const PAPER_MASSES: [f64; 3] = [95_800.0, 95_600.0, 95_800.0];

pub fn paper_train() -> TrainParams {
    TrainParams {
        masses_kg: PAPER_MASSES.to_vec(),
        davis_a: PerUnit::Scalar(2.031),
        davis_b: PerUnit::Scalar(0.0622),
        davis_c: 0.00187,
        coupler_stiffness: 80_000.0,
        spacing_m: 46.6,
        g: 9.8,
    }
}

pub fn paper_track() -> TrackParams {
    TrackParams {
        curve_length_m: 1000.0,
        curve_angle_rad: 2.0943951,
        slope_rad: 0.0087266,
        tunnel_length_m: 5000.0,
        segments: vec![],
    }
}

pub const PAPER_RHO: [f64; 3] = [1.0, 0.8, 0.6];

//! Additional resistance along the line, precomputed per kg so that the dynamics only multiply.

use crate::params::TrackParams;
use crate::resistance::additional_resistance;

/// Additional resistance per kg of unit mass \[N/kg\] as a function of position.
///
/// f_a,i = m_i·k(x_i), because every term of paper eq. (5) is proportional to m_i. Built once
/// from validated [`TrackParams`].
#[derive(Clone, Debug, PartialEq)]
pub struct TrackResistance {
    base: f64,
    /// Sorted, non-overlapping `[start, end)` with their per-kg resistance.
    starts: Vec<f64>,
    ends: Vec<f64>,
    values: Vec<f64>,
}

impl TrackResistance {
    /// Precomputes the per-kg resistance of the base track and of each segment.
    /// `track` must be valid ([`TrackParams::validate`]).
    pub fn new(track: &TrackParams, g: f64) -> Self {
        let base = additional_resistance(
            1.0,
            g,
            track.curve_angle_rad,
            track.curve_length_m,
            track.slope_rad,
            track.tunnel_length_m,
        );
        let mut starts = Vec::with_capacity(track.segments.len());
        let mut ends = Vec::with_capacity(track.segments.len());
        let mut values = Vec::with_capacity(track.segments.len());
        for s in &track.segments {
            starts.push(s.start_m);
            ends.push(s.end_m);
            values.push(additional_resistance(
                1.0,
                g,
                s.curve_angle_rad.unwrap_or(track.curve_angle_rad),
                s.curve_length_m.unwrap_or(track.curve_length_m),
                s.slope_rad.unwrap_or(track.slope_rad),
                s.tunnel_length_m.unwrap_or(track.tunnel_length_m),
            ));
        }
        Self {
            base,
            starts,
            ends,
            values,
        }
    }

    /// True when the resistance does not depend on position (no segments).
    pub fn is_constant(&self) -> bool {
        self.starts.is_empty()
    }

    /// Per-kg resistance of the base track \[N/kg\].
    pub fn base(&self) -> f64 {
        self.base
    }

    /// Per-kg additional resistance at position `x` \[N/kg\]. Binary search, no allocation.
    #[inline]
    pub fn per_kg(&self, x: f64) -> f64 {
        // Index of the last segment with start <= x.
        let k = self.starts.partition_point(|&s| s <= x);
        if k > 0 && x < self.ends[k - 1] {
            self.values[k - 1]
        } else {
            self.base
        }
    }
}

//! Deterministic random numbers for disturbance draws (docs/scenario.md#disturbance: "r ∈ [0, 1] … drawn from the
//! run's seed") and noise streams.
//!
//! The generator is SplitMix64 (Steele, Lea & Flood 2014, the seeding generator of
//! `java.util.SplittableRandom` and of the xoshiro family), written out here so that results
//! never depend on a crate version. Every random quantity of a run comes from its own *stream*,
//! `Stream::new(seed, id)`, so adding a new random quantity never shifts the others.
//!
//! Stream ids used by the simulator (fixed, part of the reproducibility contract):
//! - [`STREAM_R`] + j: the draw r of disturbance term j (`paper_sine`).
//! - [`STREAM_NOISE`] + j·2¹⁶ + i: the knots of the noise term j on unit i.
//! - [`STREAM_SENSOR`] + q·2¹⁶ + i: the measurement noise of quantity q (0 speed, 1 position)
//!   of unit i (see [`crate::blocks::sensors`]).
//!
//! ```
//! use sim_runner::rng::Stream;
//! let mut a = Stream::new(42, 0);
//! let mut b = Stream::new(42, 0);
//! assert_eq!(a.next_u64(), b.next_u64());
//! let r = Stream::new(42, 1).unit_f64();
//! assert!((0.0..1.0).contains(&r));
//! ```

/// Stream id base of the per-term draw r (docs/scenario.md#disturbance).
pub const STREAM_R: u64 = 0x0001_0000_0000;
/// Stream id base of the noise knots.
pub const STREAM_NOISE: u64 = 0x0002_0000_0000;
/// Stream id base of the sensor noise.
pub const STREAM_SENSOR: u64 = 0x0003_0000_0000;

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function (a bijective 64-bit finalizer).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A SplitMix64 generator: state advances by the golden-ratio increment, output is
/// [`mix64`] of the state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stream {
    state: u64,
}

impl Stream {
    /// Stream `id` of `seed`. The starting state is `mix64(seed) ^ mix64(id + φ)`, so streams
    /// of one seed and the same stream of different seeds are decorrelated.
    pub fn new(seed: u64, id: u64) -> Self {
        Self {
            state: mix64(seed) ^ mix64(id.wrapping_add(GOLDEN)),
        }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix64(self.state)
    }

    /// Uniform in [0, 1): the top 53 bits scaled by 2⁻⁵³ (every value is an exact multiple
    /// of 2⁻⁵³).
    #[inline]
    pub fn unit_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal by the Box–Muller transform (one normal per call; the second is
    /// dropped so the k-th value depends only on the k-th pair of uniforms).
    pub fn normal(&mut self) -> f64 {
        // 1 − u ∈ (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.unit_f64();
        let u2 = self.unit_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Two independent standard normals from one pair of uniforms (Box–Muller, both the cosine
    /// and the sine branch): the first equals what [`Stream::normal`] returns for that pair.
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let u1 = 1.0 - self.unit_f64();
        let u2 = self.unit_f64();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        (r * c, r * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // Reference: SplitMix64 seeded with state 0 yields these first outputs
        // (Vigna's splitmix64.c).
        let mut s = Stream { state: 0 };
        assert_eq!(s.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(s.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(s.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(Stream::new(7, 0), |s, _| Some(s.next_u64()))
            .collect();
        let b: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(Stream::new(7, 0), |s, _| Some(s.next_u64()))
            .collect();
        let c: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(Stream::new(7, 1), |s, _| Some(s.next_u64()))
            .collect();
        let d: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(Stream::new(8, 0), |s, _| Some(s.next_u64()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn normal_pair_extends_normal() {
        let (mut a, mut b) = (Stream::new(3, 9), Stream::new(3, 9));
        let mut s2 = 0.0;
        for _ in 0..50_000 {
            let (z1, z2) = b.normal_pair();
            assert_eq!(z1.to_bits(), a.normal().to_bits());
            s2 += z2 * z2;
        }
        assert!((s2 / 50_000.0 - 1.0).abs() < 0.03);
    }

    #[test]
    fn uniform_and_normal_moments() {
        let mut s = Stream::new(1, 2);
        let n = 200_000;
        let (mut su, mut sn, mut sn2) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = s.unit_f64();
            assert!((0.0..1.0).contains(&u));
            su += u;
            let z = s.normal();
            assert!(z.is_finite());
            sn += z;
            sn2 += z * z;
        }
        let nf = n as f64;
        assert!((su / nf - 0.5).abs() < 0.005);
        assert!((sn / nf).abs() < 0.01);
        assert!((sn2 / nf - 1.0).abs() < 0.02);
    }
}

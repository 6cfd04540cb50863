//! External disturbance forces O_i(t) \[N\] (docs/model.md#plant; positive values resist motion).
//!
//! [`DisturbanceParams`] is the scenario's `"disturbance"` object, tagged by `"kind"`:
//! - `none`: O ≡ 0.
//! - `paper_sine` (docs/scenario.md#disturbance): O(t) = A·sin(φ + s·r·t) for t_on ≤ t ≤ t_off, else 0, with r ∈ [0, 1]
//!   explicit (`r`, default 0.5) or drawn from the run's seed.
//! - `step`: O = A for t_on ≤ t < t_off (t_off optional: forever).
//! - `ramp`: O rises linearly from 0 at t_on to A at t_on + rise_s, holds A until t_off.
//! - `gust`: a raised-cosine pulse O = A·(1 − cos(2π(t − t_on)/duration_s))/2 on
//!   [t_on, t_on + duration_s].
//! - `noise`: band-limited Gaussian noise between t_on and t_off, a deterministic function of
//!   (seed, t): independent N(0, std_n²) knots every 1/(2·bandwidth_hz) s, joined by a C¹ cubic
//!   Hermite (Catmull–Rom) interpolant, so RK4 sub-steps see a smooth signal. Each unit gets its
//!   own knots.
//! - `sum`: the sum of `terms` (each one of the kinds above).
//!
//! Every kind but `sum` takes an optional `units` (1-based unit numbers; default every unit).
//!
//! A [`Disturbance`] is the compiled, per-run form: knots are generated once, evaluation
//! ([`Disturbance::eval`]) is O(terms·n) and allocation-free.

pub(crate) mod lanes;

use serde::{Deserialize, Serialize};

use crate::blocks::rng::{STREAM_NOISE, STREAM_R, Stream};

/// The scenario's `"disturbance"` object (docs/scenario.md#disturbance), tagged by `"kind"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DisturbanceParams {
    /// No external force.
    #[default]
    None,
    /// The paper's disturbance (docs/scenario.md#disturbance): A·sin(φ + s·r·t) on [t_on, t_off].
    PaperSine {
        /// A \[N\].
        amplitude_n: f64,
        /// φ \[rad\].
        phase_rad: f64,
        /// s \[1/s\] (the paper's 0.1).
        freq_scale: f64,
        /// Onset \[s\].
        t_on_s: f64,
        /// End \[s\] (inclusive).
        t_off_s: f64,
        /// r ∈ [0, 1]; used when the run has no seed. Default 0.5.
        #[serde(default = "default_r")]
        r: f64,
        /// 1-based units it acts on (default: all).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        units: Option<Vec<usize>>,
    },
    /// A constant force switched on at t_on (and off at t_off, if given).
    Step {
        /// A \[N\].
        amplitude_n: f64,
        /// Onset \[s\].
        t_on_s: f64,
        /// End \[s\] (exclusive); default never.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        t_off_s: Option<f64>,
        /// 1-based units it acts on (default: all).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        units: Option<Vec<usize>>,
    },
    /// A linear rise from 0 to A over `rise_s`, then held.
    Ramp {
        /// Final value A \[N\].
        amplitude_n: f64,
        /// Start of the rise \[s\].
        t_on_s: f64,
        /// Rise time \[s\] (> 0).
        rise_s: f64,
        /// End \[s\] (exclusive); default never.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        t_off_s: Option<f64>,
        /// 1-based units it acts on (default: all).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        units: Option<Vec<usize>>,
    },
    /// A raised-cosine gust pulse of peak A.
    Gust {
        /// Peak A \[N\].
        amplitude_n: f64,
        /// Start \[s\].
        t_on_s: f64,
        /// Pulse length \[s\] (> 0).
        duration_s: f64,
        /// 1-based units it acts on (default: all).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        units: Option<Vec<usize>>,
    },
    /// Band-limited Gaussian noise (see the module docs).
    Noise {
        /// Knot standard deviation \[N\].
        std_n: f64,
        /// Band limit \[Hz\] (> 0): knots every 1/(2·bandwidth_hz) s.
        bandwidth_hz: f64,
        /// Seed used when the run has no seed. Default 0.
        #[serde(default)]
        seed: u64,
        /// Start \[s\]; default 0.
        #[serde(default)]
        t_on_s: f64,
        /// End \[s\]; default the end of the run.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        t_off_s: Option<f64>,
        /// 1-based units it acts on (default: all).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        units: Option<Vec<usize>>,
    },
    /// The sum of several disturbances.
    Sum {
        /// The terms (no nested `sum`).
        terms: Vec<DisturbanceParams>,
    },
}

fn default_r() -> f64 {
    0.5
}

/// A disturbance field that failed validation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value}: expected {expected}")]
pub struct DisturbanceError {
    /// JSON path of the field, e.g. `disturbance.terms\[1\].rise_s`.
    pub field: String,
    /// The offending value as written.
    pub value: String,
    /// What was expected.
    pub expected: &'static str,
}

fn err(
    prefix: &str,
    name: &str,
    value: impl std::fmt::Display,
    expected: &'static str,
) -> DisturbanceError {
    DisturbanceError {
        field: format!("{prefix}.{name}"),
        value: value.to_string(),
        expected,
    }
}

fn finite(prefix: &str, name: &str, v: f64) -> Result<(), DisturbanceError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(prefix, name, v, "a finite number"))
    }
}

fn positive(prefix: &str, name: &str, v: f64) -> Result<(), DisturbanceError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(prefix, name, v, "a finite number > 0"))
    }
}

fn time_window(prefix: &str, on: f64, off: Option<f64>) -> Result<(), DisturbanceError> {
    if !(on.is_finite() && on >= 0.0) {
        return Err(err(prefix, "t_on_s", on, "a finite time >= 0"));
    }
    if let Some(off) = off
        && !(off.is_finite() && off >= on)
    {
        return Err(err(prefix, "t_off_s", off, "a finite time >= t_on_s"));
    }
    Ok(())
}

fn check_units(prefix: &str, units: &Option<Vec<usize>>, n: usize) -> Result<(), DisturbanceError> {
    if let Some(u) = units {
        if u.is_empty() {
            return Err(err(
                prefix,
                "units",
                "[]",
                "a non-empty list of unit numbers",
            ));
        }
        for (k, &i) in u.iter().enumerate() {
            if i == 0 || i > n {
                return Err(DisturbanceError {
                    field: format!("{prefix}.units[{k}]"),
                    value: i.to_string(),
                    expected: "a 1-based unit number <= the number of units",
                });
            }
        }
    }
    Ok(())
}

impl DisturbanceParams {
    /// Validates every field for a train of `n` units; `prefix` is the JSON path of this
    /// object (e.g. `"disturbance"`).
    pub fn validate(&self, prefix: &str, n: usize) -> Result<(), DisturbanceError> {
        match self {
            Self::None => Ok(()),
            Self::PaperSine {
                amplitude_n,
                phase_rad,
                freq_scale,
                t_on_s,
                t_off_s,
                r,
                units,
            } => {
                finite(prefix, "amplitude_n", *amplitude_n)?;
                finite(prefix, "phase_rad", *phase_rad)?;
                finite(prefix, "freq_scale", *freq_scale)?;
                time_window(prefix, *t_on_s, Some(*t_off_s))?;
                if !(0.0..=1.0).contains(r) {
                    return Err(err(prefix, "r", r, "a number in [0, 1]"));
                }
                check_units(prefix, units, n)
            }
            Self::Step {
                amplitude_n,
                t_on_s,
                t_off_s,
                units,
            } => {
                finite(prefix, "amplitude_n", *amplitude_n)?;
                time_window(prefix, *t_on_s, *t_off_s)?;
                check_units(prefix, units, n)
            }
            Self::Ramp {
                amplitude_n,
                t_on_s,
                rise_s,
                t_off_s,
                units,
            } => {
                finite(prefix, "amplitude_n", *amplitude_n)?;
                positive(prefix, "rise_s", *rise_s)?;
                time_window(prefix, *t_on_s, *t_off_s)?;
                check_units(prefix, units, n)
            }
            Self::Gust {
                amplitude_n,
                t_on_s,
                duration_s,
                units,
            } => {
                finite(prefix, "amplitude_n", *amplitude_n)?;
                positive(prefix, "duration_s", *duration_s)?;
                time_window(prefix, *t_on_s, None)?;
                check_units(prefix, units, n)
            }
            Self::Noise {
                std_n,
                bandwidth_hz,
                seed: _,
                t_on_s,
                t_off_s,
                units,
            } => {
                if !(std_n.is_finite() && *std_n >= 0.0) {
                    return Err(err(prefix, "std_n", std_n, "a finite number >= 0"));
                }
                positive(prefix, "bandwidth_hz", *bandwidth_hz)?;
                if *bandwidth_hz > 1e4 {
                    return Err(err(prefix, "bandwidth_hz", bandwidth_hz, "at most 1e4 Hz"));
                }
                time_window(prefix, *t_on_s, *t_off_s)?;
                check_units(prefix, units, n)
            }
            Self::Sum { terms } => {
                for (j, t) in terms.iter().enumerate() {
                    let p = format!("{prefix}.terms[{j}]");
                    if matches!(t, Self::Sum { .. }) {
                        return Err(DisturbanceError {
                            field: format!("{p}.kind"),
                            value: "sum".into(),
                            expected: "a non-sum kind (sums do not nest)",
                        });
                    }
                    t.validate(&p, n)?;
                }
                Ok(())
            }
        }
    }

    /// The flat list of terms (a `sum`'s terms, or `self`; empty for `none`).
    fn leaves(&self) -> Vec<&DisturbanceParams> {
        match self {
            Self::None => vec![],
            Self::Sum { terms } => terms.iter().flat_map(|t| t.leaves()).collect(),
            other => vec![other],
        }
    }

    /// Times at which the disturbance is discontinuous or switches shape (onsets, ends),
    /// sorted and deduplicated. Used for the recovery-time window and by the adaptive
    /// integrator, which restarts there.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b = Vec::new();
        for t in self.leaves() {
            match t {
                Self::PaperSine {
                    t_on_s, t_off_s, ..
                } => b.extend([*t_on_s, *t_off_s]),
                Self::Step {
                    t_on_s, t_off_s, ..
                } => {
                    b.push(*t_on_s);
                    b.extend(*t_off_s);
                }
                Self::Ramp {
                    t_on_s,
                    rise_s,
                    t_off_s,
                    ..
                } => {
                    b.extend([*t_on_s, t_on_s + rise_s]);
                    b.extend(*t_off_s);
                }
                Self::Gust {
                    t_on_s, duration_s, ..
                } => b.extend([*t_on_s, t_on_s + duration_s]),
                Self::Noise {
                    t_on_s, t_off_s, ..
                } => {
                    b.push(*t_on_s);
                    b.extend(*t_off_s);
                }
                Self::None | Self::Sum { .. } => {}
            }
        }
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }

    /// The onset used for the recovery time: the earliest onset of a term with a non-zero
    /// amplitude (None when there is none).
    pub fn onset(&self) -> Option<f64> {
        self.leaves()
            .into_iter()
            .filter_map(|t| match t {
                Self::PaperSine {
                    amplitude_n,
                    t_on_s,
                    ..
                }
                | Self::Step {
                    amplitude_n,
                    t_on_s,
                    ..
                }
                | Self::Ramp {
                    amplitude_n,
                    t_on_s,
                    ..
                }
                | Self::Gust {
                    amplitude_n,
                    t_on_s,
                    ..
                } => (*amplitude_n != 0.0).then_some(*t_on_s),
                Self::Noise { std_n, t_on_s, .. } => (*std_n != 0.0).then_some(*t_on_s),
                Self::None | Self::Sum { .. } => None,
            })
            .min_by(f64::total_cmp)
    }
}

/// One compiled term.
#[derive(Clone, Debug)]
enum Shape {
    Sine {
        a: f64,
        phase: f64,
        omega: f64,
        on: f64,
        off: f64,
    },
    Step {
        a: f64,
        on: f64,
        off: f64,
    },
    Ramp {
        a: f64,
        on: f64,
        rise: f64,
        off: f64,
    },
    Gust {
        a: f64,
        on: f64,
        len: f64,
    },
    /// Knots `knots[i * count + j]` at t_on + j·h for unit i.
    Noise {
        on: f64,
        off: f64,
        h: f64,
        count: usize,
        knots: Vec<f64>,
    },
}

#[derive(Clone, Debug)]
struct Term {
    shape: Shape,
    /// 1 for the units it acts on, 0 elsewhere (branch-free accumulation).
    weight: Vec<f64>,
}

/// The per-run, compiled disturbance: O_i(t) for every unit.
#[derive(Clone, Debug)]
pub struct Disturbance {
    terms: Vec<Term>,
    n: usize,
}

impl Disturbance {
    /// Compiles validated `params` for `n` units over [0, `horizon_s`]. With `seed` = Some(s),
    /// every `paper_sine` term j draws r = U[0,1) from stream [`STREAM_R`] + j of s and every
    /// noise term uses s instead of its own `seed`; with None the scenario's values are used.
    pub fn new(params: &DisturbanceParams, n: usize, horizon_s: f64, seed: Option<u64>) -> Self {
        let leaves = params.leaves();
        let mut terms = Vec::with_capacity(leaves.len());
        for (j, p) in leaves.into_iter().enumerate() {
            let units = match p {
                DisturbanceParams::PaperSine { units, .. }
                | DisturbanceParams::Step { units, .. }
                | DisturbanceParams::Ramp { units, .. }
                | DisturbanceParams::Gust { units, .. }
                | DisturbanceParams::Noise { units, .. } => units.as_ref(),
                _ => None,
            };
            let weight = match units {
                None => vec![1.0; n],
                Some(u) => {
                    let mut w = vec![0.0; n];
                    for &i in u {
                        w[i - 1] = 1.0;
                    }
                    w
                }
            };
            let shape = match *p {
                DisturbanceParams::PaperSine {
                    amplitude_n,
                    phase_rad,
                    freq_scale,
                    t_on_s,
                    t_off_s,
                    r,
                    ..
                } => {
                    let r = match seed {
                        Some(s) => Stream::new(s, STREAM_R + j as u64).unit_f64(),
                        None => r,
                    };
                    Shape::Sine {
                        a: amplitude_n,
                        phase: phase_rad,
                        omega: freq_scale * r,
                        on: t_on_s,
                        off: t_off_s,
                    }
                }
                DisturbanceParams::Step {
                    amplitude_n,
                    t_on_s,
                    t_off_s,
                    ..
                } => Shape::Step {
                    a: amplitude_n,
                    on: t_on_s,
                    off: t_off_s.unwrap_or(f64::INFINITY),
                },
                DisturbanceParams::Ramp {
                    amplitude_n,
                    t_on_s,
                    rise_s,
                    t_off_s,
                    ..
                } => Shape::Ramp {
                    a: amplitude_n,
                    on: t_on_s,
                    rise: rise_s,
                    off: t_off_s.unwrap_or(f64::INFINITY),
                },
                DisturbanceParams::Gust {
                    amplitude_n,
                    t_on_s,
                    duration_s,
                    ..
                } => Shape::Gust {
                    a: amplitude_n,
                    on: t_on_s,
                    len: duration_s,
                },
                DisturbanceParams::Noise {
                    std_n,
                    bandwidth_hz,
                    seed: own,
                    t_on_s,
                    t_off_s,
                    ..
                } => {
                    let s = seed.unwrap_or(own);
                    let off = t_off_s.unwrap_or(horizon_s).min(horizon_s.max(t_on_s));
                    let h = 0.5 / bandwidth_hz;
                    // Knots cover [t_on − h, off + 2h] so the Catmull–Rom stencil never runs out.
                    let count = (((off - t_on_s) / h).ceil() as usize) + 4;
                    let mut knots = vec![0.0; n * count];
                    for i in 0..n {
                        let mut st = Stream::new(s, STREAM_NOISE + ((j as u64) << 16) + i as u64);
                        for k in &mut knots[i * count..(i + 1) * count] {
                            *k = std_n * st.normal();
                        }
                    }
                    Shape::Noise {
                        on: t_on_s,
                        off,
                        h,
                        count,
                        knots,
                    }
                }
                DisturbanceParams::None | DisturbanceParams::Sum { .. } => continue,
            };
            terms.push(Term { shape, weight });
        }
        Self { terms, n }
    }

    /// Number of units.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Writes O_i(t) into `out` (length n). Allocation-free.
    #[inline]
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        for term in &self.terms {
            term.add(t, out.iter_mut());
        }
    }
}

impl Term {
    /// Adds this term's value at t to each unit's slot (`*slot_i += weight_i · shape(t)`,
    /// units in increasing order, nothing where the term is zero): one definition for the
    /// scalar form (the slots are O's entries) and the lane form (lane l of each unit's O).
    #[inline(always)]
    fn add<'o>(&self, t: f64, slots: impl Iterator<Item = &'o mut f64>) {
        match self.shape {
            Shape::Noise {
                on,
                off,
                h,
                count,
                ref knots,
            } => {
                if t < on || t > off {
                    return;
                }
                let (s, f) = noise_segment(t, on, h, count);
                for (i, (o, w)) in slots.zip(&self.weight).enumerate() {
                    *o += w * noise_at(knots, count, i, s, f);
                }
            }
            ref shape => {
                let v = scalar(shape, t);
                if v != 0.0 {
                    for (o, w) in slots.zip(&self.weight) {
                        *o += w * v;
                    }
                }
            }
        }
    }
}

#[inline]
fn scalar(shape: &Shape, t: f64) -> f64 {
    match *shape {
        Shape::Sine {
            a,
            phase,
            omega,
            on,
            off,
        } => {
            if t >= on && t <= off {
                a * (phase + omega * t).sin()
            } else {
                0.0
            }
        }
        Shape::Step { a, on, off } => {
            if t >= on && t < off {
                a
            } else {
                0.0
            }
        }
        Shape::Ramp { a, on, rise, off } => {
            if t >= on && t < off {
                a * ((t - on) / rise).min(1.0)
            } else {
                0.0
            }
        }
        Shape::Gust { a, on, len } => {
            if t >= on && t <= on + len {
                0.5 * a * (1.0 - (std::f64::consts::TAU * (t - on) / len).cos())
            } else {
                0.0
            }
        }
        Shape::Noise { .. } => 0.0,
    }
}

/// The knot segment s and the fraction f ∈ [0, 1] of band-limited noise at time t ≥ `on`:
/// knot j sits at on + (j − 1)·h, so segment s = [j, j+1] with j ≥ 1. Shared by the scalar and
/// the lane evaluation, which must give the same bits.
#[inline]
fn noise_segment(t: f64, on: f64, h: f64, count: usize) -> (usize, f64) {
    let q = (t - on) / h;
    let s = (q.floor() as usize).min(count - 4);
    (s, q - s as f64)
}

/// Unit i's noise on segment s at fraction f (its `count` knots stored unit after unit).
#[inline]
fn noise_at(knots: &[f64], count: usize, i: usize, s: usize, f: f64) -> f64 {
    let k = &knots[i * count + s..i * count + s + 4];
    catmull_rom(k[0], k[1], k[2], k[3], f)
}

/// Catmull–Rom cubic on [p1, p2] at fraction f ∈ [0, 1] (C¹, interpolating).
#[inline]
fn catmull_rom(p0: f64, p1: f64, p2: f64, p3: f64, f: f64) -> f64 {
    let f2 = f * f;
    let f3 = f2 * f;
    0.5 * (2.0 * p1
        + (p2 - p0) * f
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * f2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * f3)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> DisturbanceParams {
        DisturbanceParams::PaperSine {
            amplitude_n: 5e3,
            phase_rad: 5.0,
            freq_scale: 0.1,
            t_on_s: 60.0,
            t_off_s: 70.0,
            r: 0.5,
            units: None,
        }
    }

    #[test]
    fn paper_sine_values() {
        let d = Disturbance::new(&paper(), 3, 150.0, None);
        let mut o = [0.0; 3];
        d.eval(59.999, &mut o);
        assert_eq!(o, [0.0; 3]);
        d.eval(65.0, &mut o);
        let want = 5e3 * (5.0f64 + 0.05 * 65.0).sin();
        assert_eq!(o, [want; 3]);
        d.eval(70.0, &mut o);
        assert_eq!(o[0], 5e3 * (5.0f64 + 0.05 * 70.0).sin());
        d.eval(70.001, &mut o);
        assert_eq!(o, [0.0; 3]);
    }

    #[test]
    fn seeded_r_is_deterministic_and_in_range() {
        let a = Disturbance::new(&paper(), 3, 150.0, Some(9));
        let b = Disturbance::new(&paper(), 3, 150.0, Some(9));
        let c = Disturbance::new(&paper(), 3, 150.0, Some(10));
        let (mut oa, mut ob, mut oc) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        a.eval(66.0, &mut oa);
        b.eval(66.0, &mut ob);
        c.eval(66.0, &mut oc);
        assert_eq!(oa, ob);
        assert_ne!(oa, oc);
        assert!(oa[0].abs() <= 5e3);
    }

    #[test]
    fn step_ramp_gust_units() {
        let p = DisturbanceParams::Sum {
            terms: vec![
                DisturbanceParams::Step {
                    amplitude_n: 100.0,
                    t_on_s: 1.0,
                    t_off_s: Some(2.0),
                    units: Some(vec![2]),
                },
                DisturbanceParams::Ramp {
                    amplitude_n: 10.0,
                    t_on_s: 0.0,
                    rise_s: 4.0,
                    t_off_s: None,
                    units: None,
                },
                DisturbanceParams::Gust {
                    amplitude_n: 8.0,
                    t_on_s: 3.0,
                    duration_s: 2.0,
                    units: Some(vec![1]),
                },
            ],
        };
        p.validate("disturbance", 2).unwrap();
        let d = Disturbance::new(&p, 2, 10.0, None);
        let mut o = [0.0; 2];
        d.eval(1.5, &mut o);
        assert_eq!(o, [3.75, 103.75]);
        d.eval(4.0, &mut o);
        assert_eq!(o, [18.0, 10.0]);
        d.eval(2.0, &mut o);
        assert_eq!(o, [5.0, 5.0]);
        assert_eq!(p.breakpoints(), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(p.onset(), Some(0.0));
    }

    #[test]
    fn noise_is_smooth_deterministic_and_windowed() {
        let p = DisturbanceParams::Noise {
            std_n: 100.0,
            bandwidth_hz: 2.0,
            seed: 3,
            t_on_s: 1.0,
            t_off_s: Some(9.0),
            units: None,
        };
        p.validate("disturbance", 2).unwrap();
        let d = Disturbance::new(&p, 2, 10.0, None);
        let d2 = Disturbance::new(&p, 2, 10.0, None);
        let mut o = [0.0; 2];
        let mut o2 = [0.0; 2];
        d.eval(0.5, &mut o);
        assert_eq!(o, [0.0; 2]);
        let mut prev: Option<f64> = None;
        let mut max_jump: f64 = 0.0;
        let mut sum2 = 0.0;
        let mut count = 0.0;
        let mut t = 1.0;
        while t <= 9.0 {
            d.eval(t, &mut o);
            d2.eval(t, &mut o2);
            assert_eq!(o, o2);
            assert_ne!(o[0], o[1]);
            if let Some(p) = prev {
                max_jump = max_jump.max((o[0] - p).abs());
            }
            prev = Some(o[0]);
            sum2 += o[0] * o[0];
            count += 1.0;
            t += 1e-3;
        }
        // Smooth: a 1 ms step changes a 2 Hz signal of std 100 N by far less than its std.
        assert!(max_jump < 5.0, "max jump {max_jump}");
        let rms = (sum2 / count).sqrt();
        assert!(rms > 30.0 && rms < 200.0, "rms {rms}");
    }

    #[test]
    fn validation_names_fields() {
        let p = DisturbanceParams::Sum {
            terms: vec![DisturbanceParams::Ramp {
                amplitude_n: 1.0,
                t_on_s: 0.0,
                rise_s: 0.0,
                t_off_s: None,
                units: None,
            }],
        };
        let e = p.validate("disturbance", 3).unwrap_err();
        assert_eq!(e.field, "disturbance.terms[0].rise_s");
        let mut q = paper();
        if let DisturbanceParams::PaperSine { r, .. } = &mut q {
            *r = 1.5;
        }
        assert_eq!(
            q.validate("disturbance", 3).unwrap_err().field,
            "disturbance.r"
        );
        let s = DisturbanceParams::Step {
            amplitude_n: 1.0,
            t_on_s: 0.0,
            t_off_s: None,
            units: Some(vec![4]),
        };
        assert_eq!(
            s.validate("disturbance", 3).unwrap_err().field,
            "disturbance.units[0]"
        );
    }

    #[test]
    fn serde_kind_tag_and_unknown_fields() {
        let p: DisturbanceParams = serde_json::from_str(
            r#"{"kind":"paper_sine","amplitude_n":5000,"phase_rad":5,"freq_scale":0.1,"t_on_s":60,"t_off_s":70}"#,
        )
        .unwrap();
        assert_eq!(p, paper());
        let e = serde_json::from_str::<DisturbanceParams>(
            r#"{"kind":"step","amplitude_n":1,"t_on_s":0,"bogus":1}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
        let e = serde_json::from_str::<DisturbanceParams>(r#"{"kind":"wobble"}"#).unwrap_err();
        assert!(e.to_string().contains("wobble"), "{e}");
    }
}

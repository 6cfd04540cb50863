//! The nonlinear multiple point-mass plant (docs/model.md#plant, paper eq. 6) and its feed-forward (docs/model.md#feedforward).

#[cfg(target_arch = "x86_64")]
mod avx;
mod lanes;

use crate::error::ModelError;
use crate::linear::ErrorModel;
use crate::params::{TrackParams, TrainParams, validate_rho};
use crate::track::TrackResistance;

/// n power units coupled by springs, with Davis and additional resistance and actuator health ρ.
///
/// All constants are precomputed in [`TrainModel::new`]; [`TrainModel::derivative`] and
/// [`TrainModel::feedforward`] are allocation-free loops over slices.
///
/// ```
/// use train_model::{TrainModel, TrainParams, TrackParams};
/// let train: TrainParams = serde_json::from_str(r#"{"masses_kg": [95800, 95600, 95800],
///     "davis_a": 2.031, "davis_b": 0.0622, "davis_c": 0.00187,
///     "coupler_stiffness": 80000, "spacing_m": 46.6}"#).unwrap();
/// let track: TrackParams = serde_json::from_str(r#"{"curve_length_m": 1000,
///     "curve_angle_rad": 2.0943951, "slope_rad": 0.0087266, "tunnel_length_m": 5000}"#).unwrap();
/// let model = TrainModel::new(&train, &track, &[1.0, 0.8, 0.6]).unwrap();
///
/// // At the equilibrium of docs/model.md#feedforward (u = u_e/ρ, relaxed couplers, v_i = v_r) with the additional
/// // resistance cancelled by O_i = -f_a,i, every unit moves at constant speed.
/// let (v_r, n) = (15.0, model.n());
/// let mut u_e = vec![0.0; n];
/// model.feedforward(v_r, 0.0, true, &mut u_e);
/// let u: Vec<f64> = u_e.iter().zip(model.rho()).map(|(u, r)| u / r).collect();
/// let o: Vec<f64> = (0..n).map(|i| -model.additional_resistance(i, 0.0)).collect();
/// let mut state = model.initial_state();
/// state[n..].fill(v_r);
/// let mut ds = vec![0.0; 2 * n];
/// model.derivative(0.0, &state, &u, &o, &mut ds);
/// assert!(ds[n..].iter().all(|a| a.abs() < 1e-12));
///
/// let em = model.error_model(v_r);
/// assert_eq!(em.A.nrows(), 2 * n);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TrainModel {
    n: usize,
    masses: Vec<f64>,
    inv_m: Vec<f64>,
    total_mass: f64,
    davis_a: Vec<f64>,
    davis_b: Vec<f64>,
    davis_c: f64,
    kappa: f64,
    spacing: f64,
    g: f64,
    rho: Vec<f64>,
    /// m_i·b_i.
    m_b: Vec<f64>,
    /// m_i·a_i, plus f_a,i when the track is constant.
    const_force: Vec<f64>,
    /// M·c_1.
    drag: f64,
    track: TrackResistance,
}

impl TrainModel {
    /// Validates the parameters (errors name `train.…`, `track.…`, `faults.rho…`) and
    /// precomputes the constants. `rho` is the true actuator health ρ ∈ (0, 1], one per unit.
    pub fn new(train: &TrainParams, track: &TrackParams, rho: &[f64]) -> Result<Self, ModelError> {
        train.validate()?;
        track.validate()?;
        let n = train.n();
        validate_rho("faults.rho", rho, n)?;
        let masses = train.masses_kg.clone();
        let total_mass = train.total_mass();
        let davis_a: Vec<f64> = (0..n).map(|i| train.davis_a.get(i)).collect();
        let davis_b: Vec<f64> = (0..n).map(|i| train.davis_b.get(i)).collect();
        let track = TrackResistance::new(track, train.g);
        let per_kg = if track.is_constant() {
            track.base()
        } else {
            0.0
        };
        let const_force = (0..n).map(|i| masses[i] * (davis_a[i] + per_kg)).collect();
        Ok(Self {
            n,
            inv_m: masses.iter().map(|m| 1.0 / m).collect(),
            m_b: (0..n).map(|i| masses[i] * davis_b[i]).collect(),
            const_force,
            drag: total_mass * train.davis_c,
            masses,
            total_mass,
            davis_a,
            davis_b,
            davis_c: train.davis_c,
            kappa: train.coupler_stiffness,
            spacing: train.spacing_m,
            g: train.g,
            rho: rho.to_vec(),
            track,
        })
    }

    /// Number of power units n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Unit masses m_i \[kg\].
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Whole-train mass M \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Relaxed coupler spacing S \[m\].
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Coupler stiffness κ \[N/m\].
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// Gravitational acceleration g \[m/s²\].
    pub fn g(&self) -> f64 {
        self.g
    }

    /// Davis a_i per unit \[N/kg\].
    pub fn davis_a(&self) -> &[f64] {
        &self.davis_a
    }

    /// Davis b_i per unit \[N·s/(m·kg)\].
    pub fn davis_b(&self) -> &[f64] {
        &self.davis_b
    }

    /// Davis c_1 \[N·s²/(m²·kg)\].
    pub fn davis_c(&self) -> f64 {
        self.davis_c
    }

    /// True actuator health ρ_i.
    pub fn rho(&self) -> &[f64] {
        &self.rho
    }

    /// Additional resistance f_a,i \[N\] felt by unit `i` (0-based) at position `x_i` \[m\]
    /// (docs/model.md#plant; position-dependent only when the track has segments).
    #[inline]
    pub fn additional_resistance(&self, i: usize, x_i: f64) -> f64 {
        self.masses[i] * self.track.per_kg(x_i)
    }

    /// The paper's initial state: x_i = −(i−1)·S (unit 1 at 0), v_i = 0; layout as in
    /// [`TrainModel::derivative`].
    pub fn initial_state(&self) -> Vec<f64> {
        let mut s = vec![0.0; 2 * self.n];
        for i in 0..self.n {
            s[i] = -(i as f64) * self.spacing;
        }
        s
    }

    /// Plant dynamics, docs/model.md#plant (paper eq. 6 with ρ and O restored):
    ///
    /// m_i v̇_i = ρ_i u_i − F_i + F_{i−1} − m_i a_i − m_i b_i v_i − [i=1]·M c_1 v_1² − f_a,i(x_i) − O_i,
    /// ẋ_i = v_i, with F_i = κ (x_i − x_{i+1} − S), F_0 = F_n = 0.
    ///
    /// `state = [x_1..x_n, v_1..v_n]` (absolute positions, unit 1 in front), `command` = u
    /// (before ρ) \[N\], `disturbance` = O_i(t) \[N\]. Writes d(state)/dt into `dstate`. The model is
    /// time-invariant; `t` is accepted for the integrator's convenience.
    ///
    /// # Panics
    /// If the slices do not have lengths 2n, n, n, 2n (a programming error, not user input).
    #[inline]
    pub fn derivative(
        &self,
        t: f64,
        state: &[f64],
        command: &[f64],
        disturbance: &[f64],
        dstate: &mut [f64],
    ) {
        let _ = t;
        let n = self.n;
        let (x, v) = state[..2 * n].split_at(n);
        let (dx, dv) = dstate[..2 * n].split_at_mut(n);
        let (u, o) = (&command[..n], &disturbance[..n]);
        // A plain loop: for a handful of units a memcpy call costs more than the copy.
        for (d, &vi) in dx.iter_mut().zip(v) {
            *d = vi;
        }
        // Slices re-cut to n so that the optimizer drops the bounds checks in the loop.
        let (rho, c0, m_b, inv_m) = (
            &self.rho[..n],
            &self.const_force[..n],
            &self.m_b[..n],
            &self.inv_m[..n],
        );
        let varying = !self.track.is_constant();
        let mut f_prev = 0.0;
        // Aerodynamic drag acts on unit 1 only.
        let mut drag = self.drag * v[0] * v[0];
        for i in 0..n {
            let f_i = if i + 1 < n {
                self.kappa * (x[i] - x[i + 1] - self.spacing)
            } else {
                0.0
            };
            let mut force = unit_force(rho[i], u[i], f_i, f_prev, c0[i], m_b[i], v[i], o[i]) - drag;
            if varying {
                force -= self.masses[i] * self.track.per_kg(x[i]);
            }
            dv[i] = force * inv_m[i];
            f_prev = f_i;
            drag = 0.0;
        }
    }

    /// The model with a compile-time unit count `N`, its constants in arrays, for hot loops;
    /// None unless `N == n`.
    pub fn fixed<const N: usize>(&self) -> Option<FixedPlant<'_, N>> {
        if N != self.n {
            return None;
        }
        let arr = |v: &[f64]| -> [f64; N] {
            let mut a = [0.0; N];
            a.copy_from_slice(v);
            a
        };
        Some(FixedPlant {
            masses: arr(&self.masses),
            davis_a: arr(&self.davis_a),
            inv_m: arr(&self.inv_m),
            rho: arr(&self.rho),
            m_b: arr(&self.m_b),
            const_force: arr(&self.const_force),
            drag: self.drag,
            kappa: self.kappa,
            spacing: self.spacing,
            track: (!self.track.is_constant()).then_some(&self.track),
        })
    }

    /// Feed-forward (equilibrium) force of docs/model.md#feedforward (paper eq. 9):
    /// u_e,i = m_i a_i + m_i b_i v_r + [i=1]·M c_1 v_r² + m_i a_r,
    /// where the last term (ours) is included only when `include_accel` (scenarios: on).
    ///
    /// # Panics
    /// If `u_e.len() != n`.
    #[inline]
    pub fn feedforward(&self, v_r: f64, a_r: f64, include_accel: bool, u_e: &mut [f64]) {
        let u_e = &mut u_e[..self.n];
        let a_r = if include_accel { a_r } else { 0.0 };
        for i in 0..self.n {
            u_e[i] = self.masses[i] * (self.davis_a[i] + a_r) + self.m_b[i] * v_r;
        }
        u_e[0] += self.drag * v_r * v_r;
        debug_assert_eq!(u_e.len(), self.n);
    }

    /// Linear error model at design speed v* (docs/model.md#error-model, paper eqs. 10–12).
    pub fn error_model(&self, v_star: f64) -> ErrorModel {
        ErrorModel::new(&self.masses, self.kappa, &self.davis_b, self.drag, v_star)
    }

    /// Absolute state from the error state X of docs/model.md#errors (x_i = x̃_i + x_r − (i−1)S,
    /// v_i = ṽ_i + v_r). No allocation.
    #[inline]
    pub fn state_from_error(&self, x_r: f64, v_r: f64, error: &[f64], state: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            state[i] = error[i] + x_r - (i as f64) * self.spacing;
            state[n + i] = error[n + i] + v_r;
        }
    }

    /// Error state X of docs/model.md#errors from the absolute state: x̃_i = x_i − x_r + (i−1)S,
    /// ṽ_i = v_i − v_r. No allocation.
    #[inline]
    pub fn error_from_state(&self, x_r: f64, v_r: f64, state: &[f64], error: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            error[i] = state[i] - x_r + (i as f64) * self.spacing;
            error[n + i] = state[n + i] - v_r;
        }
    }
}

/// A [`TrainModel`] with `N` units known at compile time, from [`TrainModel::fixed`]: the same
/// operations in the same order as [`TrainModel::derivative`] and [`TrainModel::feedforward`]
/// (bit-identical results), without bounds checks or loads of the model's vectors.
#[derive(Clone, Debug)]
pub struct FixedPlant<'a, const N: usize> {
    masses: [f64; N],
    davis_a: [f64; N],
    inv_m: [f64; N],
    rho: [f64; N],
    m_b: [f64; N],
    const_force: [f64; N],
    drag: f64,
    kappa: f64,
    spacing: f64,
    /// Some when the additional resistance depends on position.
    track: Option<&'a TrackResistance>,
}

/// Unit i's force before the drag and the position-dependent track term
/// (docs/model.md#plant, paper eq. 6): `ρ_i u_i − F_i + F_{i−1} − c0_i − m_i b_i v_i − O_i`,
/// with c0_i the unit's constant resistance, in this order. The one formula of every form of
/// the plant (the slice [`TrainModel::derivative`], [`FixedPlant::acceleration`] on any
/// [`Lane`](dobc::Lane), and its AVX form): a new force term is written here once.
#[inline(always)]
pub(crate) fn unit_force<V: dobc::Lane<Scalar = f64>>(
    rho: V,
    u: V,
    f_behind: V,
    f_front: V,
    c0: V,
    m_b: V,
    v: V,
    o: V,
) -> V {
    rho.mul(u)
        .sub(f_behind)
        .add(f_front)
        .sub(c0)
        .sub(m_b.mul(v))
        .sub(o)
}

impl<const N: usize> FixedPlant<'_, N> {
    /// u_e as [`TrainModel::feedforward`].
    #[inline(always)]
    pub fn feedforward(&self, v_r: f64, a_r: f64, include_accel: bool) -> [f64; N] {
        let a_r = if include_accel { a_r } else { 0.0 };
        let mut u_e = [0.0; N];
        for i in 0..N {
            u_e[i] = self.masses[i] * (self.davis_a[i] + a_r) + self.m_b[i] * v_r;
        }
        u_e[0] += self.drag * v_r * v_r;
        u_e
    }
}

#[cfg(test)]
pub(super) mod tests {
    use crate::TrainModel;
    use crate::params::{TrackParams, TrackSegment, TrainParams};

    /// A train of `n` units (masses alternating 95.8 t and 95.6 t, the paper's three for
    /// n = 3; its Davis coefficients; ρ = (1, 0.8, 0.6) repeated) on a track with a curve, a
    /// slope and a tunnel, and with a steeper segment at 100–200 m when `segmented` (the
    /// additional resistance then depends on position). For the tests of `model` and
    /// `model::avx`.
    pub(crate) fn model(n: usize, segmented: bool) -> TrainModel {
        let masses: Vec<f64> = (0..n).map(|i| 95800.0 - 200.0 * (i % 2) as f64).collect();
        let train: TrainParams = serde_json::from_value(serde_json::json!({
            "masses_kg": masses, "davis_a": 2.031, "davis_b": 0.0622, "davis_c": 0.00187,
            "coupler_stiffness": 80000, "spacing_m": 46.6
        }))
        .unwrap();
        let mut track: TrackParams = serde_json::from_str(
            r#"{"curve_length_m": 1000, "curve_angle_rad": 2.0943951,
            "slope_rad": 0.0087266, "tunnel_length_m": 5000}"#,
        )
        .unwrap();
        if segmented {
            track.segments = vec![TrackSegment {
                start_m: 100.0,
                end_m: 200.0,
                curve_angle_rad: None,
                curve_length_m: None,
                slope_rad: Some(0.02),
                tunnel_length_m: None,
            }];
        }
        let rho: Vec<f64> = (0..n).map(|i| [1.0, 0.8, 0.6][i % 3]).collect();
        TrainModel::new(&train, &track, &rho).unwrap()
    }

    /// The fixed-size plant gives the same bits as the slice methods, with a constant and
    /// with a segmented track.
    #[test]
    fn fixed_plant_is_bit_identical() {
        for segmented in [false, true] {
            let model = model(3, segmented);
            let f = model.fixed::<3>().unwrap();
            assert!(model.fixed::<2>().is_none());
            for k in 0..30 {
                let g = |i: usize| ((k * 5 + i * 11) as f64 * 0.41).sin();
                let x: [f64; 3] = std::array::from_fn(|i| 150.0 + 60.0 * g(i) - 46.6 * i as f64);
                let v: [f64; 3] = std::array::from_fn(|i| 15.0 + g(i + 3));
                let u: [f64; 3] = std::array::from_fn(|i| 1e5 * g(i + 6));
                let o: [f64; 3] = std::array::from_fn(|i| 5e3 * g(i + 9));
                let state: Vec<f64> = x.iter().chain(&v).copied().collect();
                let mut ds = vec![0.0; 6];
                model.derivative(0.0, &state, &u, &o, &mut ds);
                assert_eq!(f.acceleration(&x, &v, &u, &o)[..], ds[3..]);
                // Lane 1 of a two-lane batch whose lane 0 is garbage.
                let two = |a: &[f64; 3], junk: f64| -> [[f64; 2]; 3] {
                    std::array::from_fn(|i| [junk * (i as f64 + 1.0), a[i]])
                };
                let dv =
                    f.acceleration(&two(&x, 7.0), &two(&v, -3.0), &two(&u, 1e6), &two(&o, 9.0));
                let lane1: Vec<u64> = dv.iter().map(|d| d[1].to_bits()).collect();
                let bits: Vec<u64> = ds[3..].iter().map(|d| d.to_bits()).collect();
                assert_eq!(lane1, bits);
                // Lane 2 of four in AVX registers (x86-64 with AVX).
                #[cfg(target_arch = "x86_64")]
                if let Some(avx) = dobc::Avx::detect() {
                    let four = |a: &[f64; 3], junk: f64| -> [dobc::F64x4; 3] {
                        std::array::from_fn(|i| avx.load(&[junk, -junk, a[i], 2.0 * junk]))
                    };
                    let dv = f.acceleration(
                        &four(&x, 7.0),
                        &four(&v, -3.0),
                        &four(&u, 1e6),
                        &four(&o, 9.0),
                    );
                    let lane2: Vec<u64> = dv.iter().map(|d| d.store()[2].to_bits()).collect();
                    assert_eq!(lane2, bits);
                } else {
                    assert!(std::env::var("CI").is_err(), "CI runs on AVX machines");
                    eprintln!("skipped the AVX lanes: this CPU has no AVX");
                }
                let mut u_e = [0.0; 3];
                model.feedforward(v[0], g(12), true, &mut u_e);
                assert_eq!(f.feedforward(v[0], g(12), true), u_e);
            }
        }
    }
}

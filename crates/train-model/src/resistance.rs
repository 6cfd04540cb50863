//! Running resistance of one power unit (paper eqs. 4–5, docs/model.md#plant), as separate formulas.
//!
//! All forces are in N and oppose the motion when positive. The Davis coefficients are used
//! literally in SI, as the paper prints them (see `docs/model.md` for what that implies).

/// Rolling (mechanical) Davis resistance of unit i: m_i·a_i + m_i·b_i·v_i \[N\].
///
/// Paper eq. (4) with the coefficients per kg: a_i \[N/kg\], b_i \[N·s/(m·kg)\].
#[inline]
pub fn rolling_resistance(m_i: f64, a_i: f64, b_i: f64, v_i: f64) -> f64 {
    m_i * (a_i + b_i * v_i)
}

/// Aerodynamic drag M·c_1·v_1² \[N\], carried by unit 1 alone with the whole train's mass M
/// (paper eq. 6; docs/model.md#plant). Literal v², as in the paper (the linearization uses 2·M·c_1·v).
#[inline]
pub fn aerodynamic_drag(total_mass: f64, c_1: f64, v_1: f64) -> f64 {
    total_mass * c_1 * v_1 * v_1
}

/// Davis resistance of unit `i` (0-based; 0 is the front): rolling resistance on every unit plus
/// aerodynamic drag on unit 1 only, with the whole-train mass M (docs/model.md#plant).
///
/// ```
/// use train_model::resistance::davis;
/// // front unit of the paper case at 10 m/s: 95800·(2.031 + 0.0622·10) + 287200·0.00187·100
/// let f = davis(0, 95_800.0, 287_200.0, 2.031, 0.0622, 0.00187, 10.0);
/// assert!((f - (95_800.0 * (2.031 + 0.622) + 287_200.0 * 0.187)).abs() < 1e-6);
/// ```
#[inline]
pub fn davis(i: usize, m_i: f64, total_mass: f64, a_i: f64, b_i: f64, c_1: f64, v_i: f64) -> f64 {
    let rolling = rolling_resistance(m_i, a_i, b_i, v_i);
    if i == 0 {
        rolling + aerodynamic_drag(total_mass, c_1, v_i)
    } else {
        rolling
    }
}

/// Curve resistance d_c = 10.5·α·m_i·g/(10³·l_r) \[N\] (paper eq. 5, ref. \[23\]);
/// α curve centre angle \[rad\], l_r curve length \[m\].
#[inline]
pub fn curve_resistance(m_i: f64, g: f64, curve_angle_rad: f64, curve_length_m: f64) -> f64 {
    10.5 * curve_angle_rad * m_i * g / (1e3 * curve_length_m)
}

/// Ramp resistance d_r = m_i·g·sin θ \[N\] (paper eq. 5); θ > 0 uphill, so downhill it is negative.
#[inline]
pub fn ramp_resistance(m_i: f64, g: f64, slope_rad: f64) -> f64 {
    m_i * g * slope_rad.sin()
}

/// Tunnel resistance d_t = 1.3·10⁻⁴·l_s·m_i·g/10³ \[N\] (paper eq. 5); l_s tunnel length \[m\].
#[inline]
pub fn tunnel_resistance(m_i: f64, g: f64, tunnel_length_m: f64) -> f64 {
    1.3e-4 * tunnel_length_m * m_i * g / 1e3
}

/// Additional resistance f_a,i = d_c + d_r + d_t \[N\] (paper eq. 5; docs/model.md#plant).
#[inline]
pub fn additional_resistance(
    m_i: f64,
    g: f64,
    curve_angle_rad: f64,
    curve_length_m: f64,
    slope_rad: f64,
    tunnel_length_m: f64,
) -> f64 {
    curve_resistance(m_i, g, curve_angle_rad, curve_length_m)
        + ramp_resistance(m_i, g, slope_rad)
        + tunnel_resistance(m_i, g, tunnel_length_m)
}

//! The FMU's variables and their value references, one definition shared by the model
//! description (what the importer reads) and the instance (what it answers).
//!
//! For n units, in value-reference order: `time`; inputs `x_m[i]`, `v_m[i]`; outputs `u[i]`,
//! `d_hat[i]`; constants `period_s`, `rho_hat[i]`, `K[i,j]` (i = 1..n, j = 1..2n, or 1..3n
//! with the drive-aware gain; 1-based as in the structured naming convention) and, when the scenario has `controller.drive_model`,
//! `drive_tau_hat[i]` and `drive_delay_hat[i]`. docs/fmu.md#variables lists them with their
//! units.

/// One variable of the FMU (indices 0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    /// The independent variable \[s\].
    Time,
    /// Measured absolute position of unit i \[m\] (input).
    PositionIn(usize),
    /// Measured speed of unit i \[m/s\] (input).
    SpeedIn(usize),
    /// Traction command sent to unit i's drive \[N\] (output).
    Command(usize),
    /// Disturbance estimate d̂_i \[N\] (output).
    Estimate(usize),
    /// The controller period T_s \[s\] (constant).
    Period,
    /// The controller's belief ρ̂_i of unit i's actuator health (constant, 1).
    RhoHat(usize),
    /// K\[i, j\] (constant): N/m for j < n (positions), N·s/m for n ≤ j < 2n (speeds), no unit
    /// for j ≥ 2n (the drive-aware gain's columns on the modelled force F̃, N per N).
    Gain(usize, usize),
    /// The controller's modelled drive lag τ̂_i of unit i \[s\] (constant).
    DriveLag(usize),
    /// The controller's modelled drive dead time L̂_i of unit i \[s\] (constant).
    DriveDelay(usize),
}

/// The variables of an FMU for n units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    n: usize,
    /// Columns of K: 2n, or 3n with the drive-aware gain.
    cols: usize,
    drive: bool,
}

impl Layout {
    /// The layout for `n` units, a K with `cols` columns (2n, or 3n with the drive-aware gain);
    /// `drive`: the controller has a drive model (τ̂, L̂ per unit).
    pub fn new(n: usize, cols: usize, drive: bool) -> Self {
        Self { n, cols, drive }
    }

    /// Columns of K.
    pub fn gain_columns(&self) -> usize {
        self.cols
    }

    /// Number of units.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of variables (value references 0..count).
    pub fn count(&self) -> usize {
        let n = self.n;
        self.gains_end() + if self.drive { 2 * n } else { 0 }
    }

    /// One past the last gain's value reference.
    fn gains_end(&self) -> usize {
        let n = self.n;
        2 + 5 * n + n * self.cols
    }

    /// The value reference of `v`.
    pub fn vr(&self, v: Var) -> u32 {
        let n = self.n;
        let r = match v {
            Var::Time => 0,
            Var::PositionIn(i) => 1 + i,
            Var::SpeedIn(i) => 1 + n + i,
            Var::Command(i) => 1 + 2 * n + i,
            Var::Estimate(i) => 1 + 3 * n + i,
            Var::Period => 1 + 4 * n,
            Var::RhoHat(i) => 2 + 4 * n + i,
            Var::Gain(i, j) => 2 + 5 * n + i * self.cols + j,
            Var::DriveLag(i) => self.gains_end() + i,
            Var::DriveDelay(i) => self.gains_end() + n + i,
        };
        r as u32
    }

    /// The variable of value reference `vr`, None when there is none.
    pub fn var(&self, vr: u32) -> Option<Var> {
        let n = self.n;
        let r = vr as usize;
        Some(match r {
            0 => Var::Time,
            _ if r < 1 + n => Var::PositionIn(r - 1),
            _ if r < 1 + 2 * n => Var::SpeedIn(r - 1 - n),
            _ if r < 1 + 3 * n => Var::Command(r - 1 - 2 * n),
            _ if r < 1 + 4 * n => Var::Estimate(r - 1 - 3 * n),
            _ if r == 1 + 4 * n => Var::Period,
            _ if r < 2 + 5 * n => Var::RhoHat(r - 2 - 4 * n),
            _ if r < self.gains_end() => {
                let g = r - 2 - 5 * n;
                Var::Gain(g / self.cols, g % self.cols)
            }
            _ if r >= self.count() => return None,
            _ if r < self.gains_end() + n => Var::DriveLag(r - self.gains_end()),
            _ => Var::DriveDelay(r - self.gains_end() - n),
        })
    }

    /// Every variable in value-reference order.
    pub fn all(&self) -> impl Iterator<Item = Var> + '_ {
        (0..self.count() as u32).map(|r| self.var(r).expect("in range"))
    }

    /// The FMI name of `v` (structured naming, 1-based indices).
    pub fn name(&self, v: Var) -> String {
        match v {
            Var::Time => "time".into(),
            Var::PositionIn(i) => format!("x_m[{}]", i + 1),
            Var::SpeedIn(i) => format!("v_m[{}]", i + 1),
            Var::Command(i) => format!("u[{}]", i + 1),
            Var::Estimate(i) => format!("d_hat[{}]", i + 1),
            Var::Period => "period_s".into(),
            Var::RhoHat(i) => format!("rho_hat[{}]", i + 1),
            Var::Gain(i, j) => format!("K[{},{}]", i + 1, j + 1),
            Var::DriveLag(i) => format!("drive_tau_hat[{}]", i + 1),
            Var::DriveDelay(i) => format!("drive_delay_hat[{}]", i + 1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_are_dense_and_invert() {
        for (n, c, drive) in [
            (1, 2, false),
            (3, 2, false),
            (12, 2, false),
            (1, 2, true),
            (3, 3, true),
        ] {
            let l = Layout::new(n, c * n, drive);
            let vars: Vec<Var> = l.all().collect();
            assert_eq!(vars.len(), l.count());
            for (r, v) in vars.iter().enumerate() {
                assert_eq!(l.vr(*v), r as u32, "n = {n}, {v:?}");
            }
            assert_eq!(l.var(l.count() as u32), None);
            assert_eq!(
                l.var(l.vr(Var::Gain(n - 1, c * n - 1))),
                Some(Var::Gain(n - 1, c * n - 1))
            );
            let last = if drive {
                Var::DriveDelay(n - 1)
            } else {
                Var::Gain(n - 1, c * n - 1)
            };
            assert_eq!(vars.last(), Some(&last), "n = {n}");
            assert_eq!(l.count(), 2 + 5 * n + c * n * n + 2 * n * drive as usize);
        }
    }
}

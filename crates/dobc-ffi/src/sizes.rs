//! Runtime sizes onto dobc's compile-time ones: each supported (m, nx) is one
//! `FixedDiscreteObserver<M, NX>`, behind the [`Core`] trait object of a handle.

use crate::status::{DobcStatus, Failure};
use dobc::{FixedMatrices, FixedObserver, Strategy};

/// dobc's sampled fixed-size observer, named once here.
type Sampled<const M: usize, const NX: usize> = dobc::FixedDiscreteObserver<M, NX>;

/// Where the observer's matrices come from (row-major arrays, lengths not yet checked).
pub(crate) enum Source<'a> {
    /// The plant `Ẋ = A X + B w + B d`, the gain `L` and a left inverse `B⁺` of `B`:
    /// `L·B`, `G` and `H` are formed by `FixedMatrices::from_plant`.
    Plant {
        A: &'a [f64],
        B: &'a [f64],
        L: &'a [f64],
        Bplus: &'a [f64],
    },
    /// The matrices the observer multiplies, as stored (`FixedMatrices`).
    Matrices {
        L: &'a [f64],
        LB: &'a [f64],
        G: &'a [f64],
        H: &'a [f64],
        Bplus: &'a [f64],
    },
}

/// What a handle does with its observer; the slices' lengths are checked by the caller
/// against `m()` and `nx()`.
pub(crate) trait Core {
    fn step(&mut self, dt: f64, x: &[f64], w_m: &[f64], e_true: Option<&[f64]>);
    fn estimate(&mut self, x: &[f64]);
    fn reset(&mut self, x0: &[f64]);
    fn d_hat(&self, out: &mut [f64]);
}

/// `s` as `&[T; N]`. Lengths are checked before any call reaches here, so a mismatch is a
/// bug of this crate: it panics, and the boundary turns that into `DOBC_STATUS_PANIC`.
fn arr<const N: usize>(s: &[f64]) -> &[f64; N] {
    s.try_into().expect("length checked at the boundary")
}

impl<const M: usize, const NX: usize> Core for Sampled<M, NX> {
    fn step(&mut self, dt: f64, x: &[f64], w_m: &[f64], e_true: Option<&[f64]>) {
        Sampled::step(self, dt, arr(x), arr(w_m), e_true.map(arr));
    }
    fn estimate(&mut self, x: &[f64]) {
        Sampled::estimate(self, arr(x));
    }
    fn reset(&mut self, x0: &[f64]) {
        Sampled::reset(self, arr(x0));
    }
    fn d_hat(&self, out: &mut [f64]) {
        out.copy_from_slice(&Sampled::d_hat(self));
    }
}

/// A row-major array of `R·C` values as `R` rows of `C`, without a copy.
fn rows<'a, const R: usize, const C: usize>(
    name: &str,
    s: &'a [f64],
) -> Result<&'a [[f64; C]; R], Failure> {
    if s.len() != R * C {
        return Err(Failure::length(name, s.len(), R * C));
    }
    // SAFETY: `[[f64; C]; R]` is laid out as `R·C` contiguous f64 (arrays have no padding)
    // with f64's alignment, and `s` holds exactly `R·C` of them.
    Ok(unsafe { &*s.as_ptr().cast::<[[f64; C]; R]>() })
}

fn finite<const R: usize, const C: usize>(name: &str, a: &[[f64; C]; R]) -> Result<(), Failure> {
    for (i, row) in a.iter().enumerate() {
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(Failure::new(
                DobcStatus::NonFiniteEntry,
                format_args!("{name}[{i}][{j}] = {} is not finite", row[j]),
            ));
        }
    }
    Ok(())
}

/// `‖B⁺B − I‖_max` must be small: the causal strategies' `ζ = B⁺X̂` and `H = B⁺A + L` need a
/// left inverse. The tolerance is relative to the sizes of `B⁺` and `B` so that the train's
/// scaling (`B ~ 1e-5`, `B⁺ ~ 1e5`) passes with the products' rounding.
fn left_inverse<const M: usize, const NX: usize>(
    B: &[[f64; M]; NX],
    Bplus: &[[f64; NX]; M],
) -> Result<(), Failure> {
    for i in 0..M {
        for j in 0..M {
            let (mut p, mut scale) = (0.0, 0.0);
            for k in 0..NX {
                p += Bplus[i][k] * B[k][j];
                scale += (Bplus[i][k] * B[k][j]).abs();
            }
            let want = if i == j { 1.0 } else { 0.0 };
            let err = (p - want).abs();
            if err.is_nan() || err > 1e-9 * scale.max(1.0) {
                return Err(Failure::new(
                    DobcStatus::NotLeftInverse,
                    format_args!(
                        "(Bplus·B)[{i}][{j}] = {p}, expected {want}: Bplus must be a left inverse of B (the causal and robust strategies use it)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn build_sized<const M: usize, const NX: usize>(
    strategy: Strategy,
    src: &Source<'_>,
    x0: &[f64],
) -> Result<Box<dyn Core>, Failure> {
    let x0: &[f64; NX] = x0
        .try_into()
        .map_err(|_| Failure::length("x0", x0.len(), NX))?;
    let mats: Box<FixedMatrices<M, NX>> = match *src {
        Source::Plant { A, B, L, Bplus } => {
            let (A, B) = (rows::<NX, NX>("A", A)?, rows::<NX, M>("B", B)?);
            let (L, Bplus) = (rows::<M, NX>("L", L)?, rows::<M, NX>("Bplus", Bplus)?);
            // Named here: from the products, a NaN would be reported in L·B or G.
            finite("A", A)?;
            finite("B", B)?;
            finite("L", L)?;
            finite("Bplus", Bplus)?;
            if strategy.has_predictor() {
                left_inverse(B, Bplus)?;
            }
            Box::new(FixedMatrices::from_plant(A, B, L, Bplus))
        }
        Source::Matrices { L, LB, G, H, Bplus } => Box::new(FixedMatrices {
            L: *rows::<M, NX>("L", L)?,
            LB: *rows::<M, M>("LB", LB)?,
            G: *rows::<M, NX>("G", G)?,
            H: *rows::<M, NX>("H", H)?,
            Bplus: *rows::<M, NX>("Bplus", Bplus)?,
        }),
    };
    let observer = FixedObserver::new(strategy, &mats)?;
    Ok(Box::new(Sampled::new(observer, x0)))
}

macro_rules! sizes {
    ($(($m:literal, $nx:literal)),* $(,)?) => {
        /// The compiled sizes (m, nx).
        pub const SUPPORTED: &[(usize, usize)] = &[$(($m, $nx)),*];

        /// The observer for runtime sizes, or `DOBC_STATUS_UNSUPPORTED_SIZE`.
        pub(crate) fn build(
            m: usize,
            nx: usize,
            strategy: Strategy,
            src: &Source<'_>,
            x0: &[f64],
        ) -> Result<Box<dyn Core>, Failure> {
            match (m, nx) {
                $(($m, $nx) => build_sized::<$m, $nx>(strategy, src, x0),)*
                _ => Err(unsupported(m, nx)),
            }
        }
    };
}

// One channel with up to four states (a servo, a single vehicle), and the chain plants
// nx = 2m (m units: positions, then speeds) of the trains the simulator runs.
sizes!(
    (1, 1),
    (1, 2),
    (1, 3),
    (1, 4),
    (2, 4),
    (3, 6),
    (4, 8),
    (5, 10),
    (6, 12),
    (7, 14),
    (8, 16),
    (9, 18),
    (10, 20),
    (11, 22),
    (12, 24),
    (16, 32),
    (24, 48),
    (48, 96),
);

fn unsupported(m: usize, nx: usize) -> Failure {
    let list: Vec<String> = SUPPORTED
        .iter()
        .map(|(m, nx)| format!("({m}, {nx})"))
        .collect();
    Failure::new(
        DobcStatus::UnsupportedSize,
        format_args!(
            "(m, nx) = ({m}, {nx}) is not a compiled size, expected one of {}",
            list.join(", ")
        ),
    )
}

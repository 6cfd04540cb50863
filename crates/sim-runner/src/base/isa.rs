//! The instruction set of every run-time dispatch, and the one CPU check
//! (docs/performance.md#instruction-sets).
//!
//! Every loop that has a vector form (the fixed-size RK4 loop compiled with AVX and its
//! blocked right-hand side, the vectorised K X of the slice loop, the sampled loops compiled with
//! AVX, the batched kernels on AVX2) asks the [`Isa`] of its [`crate::Prepared`] which form to
//! take, and nothing else in the crate asks the CPU: [`Isa::supported`] is the only place that
//! does.
//!
//! The process's instruction set is the environment variable `URT_ISA` (`scalar` or `avx2`),
//! read once; unset or empty, the best one this CPU runs. Every form gives the same bits (no
//! FMA, the same operation order), so the variable changes speed only; it exists so that one
//! machine can test both paths. An unknown value, or `avx2` on a CPU without it, is an
//! [`IsaError`], which [`crate::prepare`] returns as [`crate::SimError::Isa`].

use std::fmt;
use std::sync::OnceLock;

/// The environment variable that forces the instruction set.
pub const VAR: &str = "URT_ISA";

/// An instruction set the dispatch can be forced to, lowest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// The portable code (SSE2 on x86-64): every loop's plain Rust form.
    Scalar,
    /// AVX and AVX2: the AVX-compiled loops and the 4-lane batched kernels.
    Avx2,
}

/// Why `URT_ISA` cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum IsaError {
    /// Not a name of an instruction set.
    #[error("URT_ISA = {value:?}: expected one of scalar, avx2 (or unset: the best this CPU runs)")]
    Unknown {
        /// The value given.
        value: String,
    },
    /// This CPU cannot run it.
    #[error("URT_ISA = {isa}: this CPU lacks {missing} (expected scalar here, or unset)")]
    Unsupported {
        /// The instruction set asked for.
        isa: Isa,
        /// The CPU features it lacks, e.g. "AVX2".
        missing: &'static str,
    },
}

impl Isa {
    /// Every instruction set, lowest first.
    pub const ALL: [Self; 2] = [Self::Scalar, Self::Avx2];

    /// The name `URT_ISA` takes.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Avx2 => "avx2",
        }
    }

    /// The instruction set named `s` (as [`Isa::as_str`] spells it).
    pub fn parse(s: &str) -> Result<Self, IsaError> {
        Self::ALL
            .into_iter()
            .find(|i| i.as_str() == s)
            .ok_or_else(|| IsaError::Unknown {
                value: s.to_string(),
            })
    }

    /// The CPU features this instruction set needs and this CPU lacks, or None when it runs it.
    /// The one CPU check of the crate.
    pub fn missing(self) -> Option<&'static str> {
        match self {
            Self::Scalar => None,
            Self::Avx2 => {
                #[cfg(target_arch = "x86_64")]
                {
                    match (
                        std::arch::is_x86_feature_detected!("avx"),
                        std::arch::is_x86_feature_detected!("avx2"),
                    ) {
                        (true, true) => None,
                        (false, _) => Some("AVX and AVX2"),
                        (true, false) => Some("AVX2"),
                    }
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    Some("AVX and AVX2 (not an x86-64 CPU)")
                }
            }
        }
    }

    /// Whether this CPU runs this instruction set.
    pub fn supported(self) -> bool {
        self.missing().is_none()
    }

    /// The best instruction set this CPU runs.
    pub fn detect() -> Self {
        Self::ALL
            .into_iter()
            .rev()
            .find(|i| i.supported())
            .unwrap_or(Self::Scalar)
    }

    /// `value` of `URT_ISA` (None: unset) checked against this CPU.
    pub fn from_value(value: Option<&str>) -> Result<Self, IsaError> {
        match value {
            None | Some("") => Ok(Self::detect()),
            Some(v) => {
                let isa = Self::parse(v)?;
                match isa.missing() {
                    None => Ok(isa),
                    Some(missing) => Err(IsaError::Unsupported { isa, missing }),
                }
            }
        }
    }

    /// The process's instruction set: `URT_ISA`, read at the first call, checked against this
    /// CPU. A value that is not valid Unicode is [`IsaError::Unknown`].
    pub fn current() -> Result<Self, IsaError> {
        static CURRENT: OnceLock<Result<Isa, IsaError>> = OnceLock::new();
        CURRENT
            .get_or_init(|| match std::env::var_os(VAR) {
                None => Self::from_value(None),
                Some(v) => match v.to_str() {
                    Some(s) => Self::from_value(Some(s)),
                    None => Err(IsaError::Unknown {
                        value: v.to_string_lossy().into_owned(),
                    }),
                },
            })
            .clone()
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_and_unknown_ones_name_the_variable() {
        assert_eq!(Isa::from_value(Some("scalar")), Ok(Isa::Scalar));
        assert_eq!(Isa::from_value(None), Ok(Isa::detect()));
        assert_eq!(Isa::from_value(Some("")), Ok(Isa::detect()));
        let e = Isa::from_value(Some("avx512")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "URT_ISA = \"avx512\": expected one of scalar, avx2 (or unset: the best this CPU runs)"
        );
        assert!(
            Isa::from_value(Some("AVX2")).is_err(),
            "names are lower case"
        );
        match Isa::from_value(Some("avx2")) {
            Ok(i) => assert!(i == Isa::Avx2 && Isa::Avx2.supported()),
            Err(e) => {
                assert!(!Isa::Avx2.supported());
                assert!(
                    e.to_string()
                        .starts_with("URT_ISA = avx2: this CPU lacks AVX"),
                    "{e}"
                );
            }
        }
    }

    #[test]
    fn detection_is_the_best_supported() {
        assert!(Isa::Scalar.supported());
        assert_eq!(Isa::detect() == Isa::Avx2, Isa::Avx2.supported());
    }
}

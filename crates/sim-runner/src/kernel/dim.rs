//! The unit count of a loop, fixed at compile time ([`Fixed`]) or known at run time ([`Dyn`]),
//! so that a block is written once for both: its per-unit state is a [`Dim::Col`], an array
//! `[T; N]` or a `Vec<T>` of n entries, read and written as a slice of `n()` entries. For
//! [`Fixed`] the length is a constant after inlining, so loops over it unroll and lose their
//! bounds checks as on a plain array; [`Dyn`] allocates its columns once, when the block is
//! made, never in the loop.

use std::fmt::Debug;

/// A unit count, and the per-unit storage that goes with it.
pub(crate) trait Dim: Copy + Debug {
    /// One value per unit.
    type Col<T: Copy + Debug>: AsRef<[T]> + AsMut<[T]> + Clone + Debug;

    /// The number of units n.
    fn n(self) -> usize;

    /// The column of n entries `f(0) … f(n − 1)`.
    fn col<T: Copy + Debug>(self, f: impl FnMut(usize) -> T) -> Self::Col<T>;
}

/// `N` units, a compile-time constant.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Fixed<const N: usize>;

/// n units, known when the run is set up.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Dyn(pub(crate) usize);

impl<const N: usize> Dim for Fixed<N> {
    type Col<T: Copy + Debug> = [T; N];

    #[inline(always)]
    fn n(self) -> usize {
        N
    }

    fn col<T: Copy + Debug>(self, f: impl FnMut(usize) -> T) -> [T; N] {
        std::array::from_fn(f)
    }
}

impl Dim for Dyn {
    type Col<T: Copy + Debug> = Vec<T>;

    #[inline(always)]
    fn n(self) -> usize {
        self.0
    }

    fn col<T: Copy + Debug>(self, f: impl FnMut(usize) -> T) -> Vec<T> {
        (0..self.0).map(f).collect()
    }
}

//! The dense product [K X]_i = Σ_j K_ij X_j (n × 2n, paper eq. 20) of the slice loop,
//! vectorised across rows.
//!
//! Each row's sum is accumulated exactly as the scalar loop does it: starting from 0.0, adding
//! K_ij·X_j for j = 0, 1, …, 2n − 1 in that order, one rounded multiply and one rounded add
//! per term (no FMA, no reassociation). The vector forms compute several rows' sums at once,
//! one row per lane, from K stored column-major (`kt[j·n + i] = K_ij`), so every lane performs
//! the scalar row's operations in the scalar row's order and the results are bit-identical.
//! AVX (4 rows per register) is picked once per run from the run's instruction set
//! ([`crate::base::isa`]); the scalar form is the portable one. Up to 8 registers of rows are
//! accumulated together over j, so that the adds of different registers overlap. (AVX-512
//! would double the width, but its intrinsics need Rust 1.89, above the workspace's minimum
//! version.)

use crate::base::isa::Isa;

/// `out[i] = Σ_j kt[j·n + i]·x[j]` for i < n = `out.len()`, j < `x.len()`.
pub(crate) type KxFn = fn(kt: &[f64], x: &[f64], out: &mut [f64]);

/// The form of instruction set `isa` (one this CPU runs).
pub(crate) fn select(isa: Isa) -> KxFn {
    #[cfg(target_arch = "x86_64")]
    {
        if isa >= Isa::Avx2 {
            return x86::kx_avx_entry;
        }
    }
    let _ = isa;
    kx_scalar
}

/// The scalar form: row by row, as the loop did before.
pub(super) fn kx_scalar(kt: &[f64], x: &[f64], out: &mut [f64]) {
    let n = out.len();
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, xj) in x.iter().enumerate() {
            s += kt[j * n + i] * xj;
        }
        *o = s;
    }
}

/// K (n × 2n, row-major) to the column-major layout of [`KxFn`].
pub(crate) fn transpose(K: &[f64], n: usize) -> Vec<f64> {
    let nx = 2 * n;
    let mut kt = vec![0.0; n * nx];
    for i in 0..n {
        for j in 0..nx {
            kt[j * n + i] = K[i * nx + j];
        }
    }
    kt
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::kx_scalar;
    use crate::base::isa::Isa;

    /// Rows `i0 .. i0 + 4A` with AVX: A registers of 4 rows.
    #[target_feature(enable = "avx")]
    #[inline]
    fn block256<const A: usize>(kt: &[f64], x: &[f64], n: usize, i0: usize, out: &mut [f64]) {
        assert!(i0 + 4 * A <= n && kt.len() >= x.len() * n && out.len() >= i0 + 4 * A);
        let mut acc = [_mm256_setzero_pd(); A];
        for (j, &xj) in x.iter().enumerate() {
            let xb = _mm256_set1_pd(xj);
            let col = j * n + i0;
            for (a, acc) in acc.iter_mut().enumerate() {
                // SAFETY: col + 4a + 4 <= j·n + i0 + 4A <= j·n + n <= kt.len() (asserted).
                let k = unsafe { _mm256_loadu_pd(kt.as_ptr().add(col + 4 * a)) };
                *acc = _mm256_add_pd(*acc, _mm256_mul_pd(k, xb));
            }
        }
        for (a, acc) in acc.iter().enumerate() {
            // SAFETY: i0 + 4a + 4 <= out.len() (asserted).
            unsafe { _mm256_storeu_pd(out.as_mut_ptr().add(i0 + 4 * a), *acc) };
        }
    }

    /// The rows from `i` that do not fill a register, scalar.
    #[inline]
    fn tail(kt: &[f64], x: &[f64], n: usize, i: usize, out: &mut [f64]) {
        for r in i..n {
            let mut s = 0.0;
            for (j, xj) in x.iter().enumerate() {
                s += kt[j * n + r] * xj;
            }
            out[r] = s;
        }
    }

    #[target_feature(enable = "avx")]
    fn kx_avx(kt: &[f64], x: &[f64], out: &mut [f64]) {
        let n = out.len();
        let mut i = 0;
        while n - i >= 32 {
            block256::<8>(kt, x, n, i, out);
            i += 32;
        }
        match (n - i) / 4 {
            7 => block256::<7>(kt, x, n, i, out),
            6 => block256::<6>(kt, x, n, i, out),
            5 => block256::<5>(kt, x, n, i, out),
            4 => block256::<4>(kt, x, n, i, out),
            3 => block256::<3>(kt, x, n, i, out),
            2 => block256::<2>(kt, x, n, i, out),
            1 => block256::<1>(kt, x, n, i, out),
            _ => {}
        }
        i += (n - i) / 4 * 4;
        tail(kt, x, n, i, out);
    }

    /// [`super::KxFn`] with AVX; only handed out by [`super::select`] after detection.
    pub(super) fn kx_avx_entry(kt: &[f64], x: &[f64], out: &mut [f64]) {
        if !Isa::Avx2.supported() {
            return kx_scalar(kt, x, out);
        }
        // SAFETY: the CPU supports AVX (checked just above; the check is cached).
        unsafe { kx_avx(kt, x, out) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every form equals the row-by-row scalar sum bit for bit, for every n up to 70 (every
    /// block and tail shape), with signed zeros, subnormals and values of mixed magnitude.
    #[test]
    fn every_form_is_the_scalar_row_sum() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let m = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            match state % 17 {
                0 => 0.0,
                1 => -0.0,
                2 => 1e-310,
                3 => m * 1e12,
                _ => m * 1e3,
            }
        };
        for n in 1..=70 {
            let nx = 2 * n;
            let K: Vec<f64> = (0..n * nx).map(|_| next()).collect();
            let x: Vec<f64> = (0..nx).map(|_| next()).collect();
            let want: Vec<u64> = (0..n)
                .map(|i| {
                    let mut s = 0.0;
                    for j in 0..nx {
                        s += K[i * nx + j] * x[j];
                    }
                    s.to_bits()
                })
                .collect();
            let kt = transpose(&K, n);
            let mut forms: Vec<(&str, KxFn)> =
                vec![("scalar", kx_scalar), ("selected", select(Isa::detect()))];
            #[cfg(target_arch = "x86_64")]
            {
                if Isa::Avx2.supported() {
                    forms.push(("avx", x86::kx_avx_entry));
                }
            }
            for (name, f) in forms {
                let mut out = vec![f64::NAN; n];
                f(&kt, &x, &mut out);
                let got: Vec<u64> = out.iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "{name}, n = {n}");
            }
        }
    }
}

//! Shared test support: the Fortran prototypes exactly as `blas-sys` and
//! `lapack-sys` declare them (so these tests call the routines the way
//! Clarabel does), a deterministic RNG, padded column-major matrices with
//! sentinel-filled padding, and naive reference kernels.
#![allow(dead_code)]

use core::ffi::c_char;

unsafe extern "C" {
    pub fn dgemm_(
        transa: *const c_char,
        transb: *const c_char,
        m: *const i32,
        n: *const i32,
        k: *const i32,
        alpha: *const f64,
        a: *const f64,
        lda: *const i32,
        b: *const f64,
        ldb: *const i32,
        beta: *const f64,
        c: *mut f64,
        ldc: *const i32,
    );
    pub fn dsyrk_(
        uplo: *const c_char,
        trans: *const c_char,
        n: *const i32,
        k: *const i32,
        alpha: *const f64,
        a: *const f64,
        lda: *const i32,
        beta: *const f64,
        c: *mut f64,
        ldc: *const i32,
    );
    pub fn dsyr2k_(
        uplo: *const c_char,
        trans: *const c_char,
        n: *const i32,
        k: *const i32,
        alpha: *const f64,
        a: *const f64,
        lda: *const i32,
        b: *const f64,
        ldb: *const i32,
        beta: *const f64,
        c: *mut f64,
        ldc: *const i32,
    );
    pub fn dpotrf_(
        uplo: *const c_char,
        n: *const i32,
        a: *mut f64,
        lda: *const i32,
        info: *mut i32,
    );
    pub fn dpotrs_(
        uplo: *const c_char,
        n: *const i32,
        nrhs: *const i32,
        a: *const f64,
        lda: *const i32,
        b: *mut f64,
        ldb: *const i32,
        info: *mut i32,
    );
    pub fn dsyevr_(
        jobz: *const c_char,
        range: *const c_char,
        uplo: *const c_char,
        n: *const i32,
        a: *mut f64,
        lda: *const i32,
        vl: *const f64,
        vu: *const f64,
        il: *const i32,
        iu: *const i32,
        abstol: *const f64,
        m: *mut i32,
        w: *mut f64,
        z: *mut f64,
        ldz: *const i32,
        isuppz: *mut i32,
        work: *mut f64,
        lwork: *const i32,
        iwork: *mut i32,
        liwork: *const i32,
        info: *mut i32,
    );
    pub fn dgesdd_(
        jobz: *const c_char,
        m: *const i32,
        n: *const i32,
        a: *mut f64,
        lda: *const i32,
        s: *mut f64,
        u: *mut f64,
        ldu: *const i32,
        vt: *mut f64,
        ldvt: *const i32,
        work: *mut f64,
        lwork: *const i32,
        iwork: *mut i32,
        info: *mut i32,
    );
    pub fn dgesvd_(
        jobu: *const c_char,
        jobvt: *const c_char,
        m: *const i32,
        n: *const i32,
        a: *mut f64,
        lda: *const i32,
        s: *mut f64,
        u: *mut f64,
        ldu: *const i32,
        vt: *mut f64,
        ldvt: *const i32,
        work: *mut f64,
        lwork: *const i32,
        info: *mut i32,
    );
}

/// A flag as Fortran passes it.
pub fn ch(c: u8) -> c_char {
    c as c_char
}

/// Value stored in padding rows; checked bit for bit afterwards.
pub const SENTINEL: f64 = -1234.5678;

/// splitmix64: deterministic, dependency-free.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Column-major `rows x cols` matrix stored with leading dimension `ld`,
/// padding rows `rows..ld` filled with [`SENTINEL`].
#[derive(Clone)]
pub struct Padded {
    pub rows: usize,
    pub cols: usize,
    pub ld: usize,
    pub data: Vec<f64>,
}

impl Padded {
    pub fn new(rows: usize, cols: usize, pad: usize, fill: f64) -> Self {
        let ld = (rows + pad).max(1);
        let mut data = vec![SENTINEL; ld * cols.max(1)];
        for j in 0..cols {
            for i in 0..rows {
                data[j * ld + i] = fill;
            }
        }
        Padded {
            rows,
            cols,
            ld,
            data,
        }
    }
    pub fn random(rows: usize, cols: usize, pad: usize, rng: &mut Rng) -> Self {
        let mut m = Self::new(rows, cols, pad, 0.0);
        for j in 0..cols {
            for i in 0..rows {
                m.set(i, j, rng.uniform());
            }
        }
        m
    }
    pub fn from_fn(rows: usize, cols: usize, pad: usize, f: impl Fn(usize, usize) -> f64) -> Self {
        let mut m = Self::new(rows, cols, pad, 0.0);
        for j in 0..cols {
            for i in 0..rows {
                m.set(i, j, f(i, j));
            }
        }
        m
    }
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.ld + i]
    }
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        let ld = self.ld;
        self.data[j * ld + i] = v;
    }
    pub fn ld_i32(&self) -> i32 {
        self.ld as i32
    }
    pub fn ptr(&self) -> *const f64 {
        self.data.as_ptr()
    }
    pub fn ptr_mut(&mut self) -> *mut f64 {
        self.data.as_mut_ptr()
    }
    /// Panics if any padding entry changed.
    pub fn assert_padding(&self, what: &str) {
        for j in 0..self.cols.max(1) {
            for i in self.rows..self.ld {
                assert_eq!(
                    self.data[j * self.ld + i].to_bits(),
                    SENTINEL.to_bits(),
                    "{what}: padding ({i},{j}) overwritten"
                );
            }
        }
    }
    /// Max |entry|.
    pub fn max_abs(&self) -> f64 {
        let mut m = 0.0f64;
        for j in 0..self.cols {
            for i in 0..self.rows {
                m = m.max(self.get(i, j).abs());
            }
        }
        m
    }
}

/// Element (i, j) of op(X), with op the transpose when `t`.
pub fn op_get(x: &Padded, t: bool, i: usize, j: usize) -> f64 {
    if t { x.get(j, i) } else { x.get(i, j) }
}

/// Naive `op(A) op(B)` (m x n).
pub fn naive_matmul(
    a: &Padded,
    ta: bool,
    b: &Padded,
    tb: bool,
    m: usize,
    n: usize,
    k: usize,
) -> Vec<Vec<f64>> {
    let mut c = vec![vec![0.0; n]; m];
    for i in 0..m {
        for j in 0..n {
            let mut s = 0.0;
            for l in 0..k {
                s += op_get(a, ta, i, l) * op_get(b, tb, l, j);
            }
            c[i][j] = s;
        }
    }
    c
}

/// Symmetric positive-definite `n x n` matrix `M Mᵀ / n + I`.
pub fn spd(n: usize, pad: usize, rng: &mut Rng) -> Padded {
    let m = Padded::random(n, n, 0, rng);
    Padded::from_fn(n, n, pad, |i, j| {
        let mut s = if i == j { 1.0 } else { 0.0 };
        for l in 0..n {
            s += m.get(i, l) * m.get(j, l) / n as f64;
        }
        s
    })
}

/// Symmetric `n x n` matrix `Q diag(d) Qᵀ` with `Q` a Householder reflector
/// (exactly orthogonal up to rounding), so its eigenvalues are known.
pub fn with_eigenvalues(d: &[f64], pad: usize, rng: &mut Rng) -> Padded {
    let n = d.len();
    let v: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
    let vv: f64 = v.iter().map(|x| x * x).sum::<f64>().max(1e-300);
    let q = |i: usize, j: usize| (if i == j { 1.0 } else { 0.0 }) - 2.0 * v[i] * v[j] / vv;
    Padded::from_fn(n, n, pad, |i, j| {
        (0..n).map(|l| q(i, l) * d[l] * q(j, l)).sum()
    })
}

//! The LMI problem: variables, block constraints, linear objective; packed for Clarabel.

use super::assemble::for_each_coefficient;
use super::expr::{Expr, Var, VarKind};
use super::svec::svec_index;
use std::f64::consts::SQRT_2;

/// Errors found while forming an LMI.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum LmiError {
    /// A block of a block matrix has the wrong shape.
    #[error(
        "constraint \"{constraint}\": block ({i}, {j}) is {rows}×{cols}, expected {exp_rows}×{exp_cols}"
    )]
    BlockShape {
        /// Constraint name.
        constraint: String,
        /// Block row.
        i: usize,
        /// Block column.
        j: usize,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Rows expected.
        exp_rows: usize,
        /// Columns expected.
        exp_cols: usize,
    },
    /// A block index beyond the block structure.
    #[error("constraint \"{constraint}\": block ({i}, {j}) outside a {n}×{n} block structure")]
    BlockIndex {
        /// Constraint name.
        constraint: String,
        /// Block row.
        i: usize,
        /// Block column.
        j: usize,
        /// Number of block rows.
        n: usize,
    },
    /// A variable handle from another problem.
    #[error("constraint \"{constraint}\": variable {id} does not belong to this problem")]
    ForeignVariable {
        /// Constraint name.
        constraint: String,
        /// Variable id.
        id: usize,
    },
    /// Margins must be finite and nonnegative.
    #[error("constraint \"{constraint}\": margin {margin} must be finite and ≥ 0")]
    BadMargin {
        /// Constraint name.
        constraint: String,
        /// The margin given.
        margin: f64,
    },
    /// A coefficient is NaN or infinite.
    #[error("constraint \"{constraint}\": non-finite coefficient")]
    NonFinite {
        /// Constraint name.
        constraint: String,
    },
}

/// Which side of zero a symmetric block matrix `F(x)` must lie on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// `F(x) ⪰ margin·I`.
    Psd,
    /// `F(x) ⪯ −margin·I`.
    Nsd,
}

/// A symmetric block matrix of affine expressions, given by its lower block triangle.
///
/// Block (i, j) with i > j is placed below the diagonal and mirrored (its transpose goes to
/// (j, i)); setting (i, j) with i < j stores the transpose at (j, i). Diagonal blocks are
/// read through their symmetric part `(E + Eᵀ)/2`; write `Sym(X)` as [`Expr::sym`].
/// Unset blocks are zero.
#[derive(Clone, Debug)]
pub struct BlockMatrix {
    sizes: Vec<usize>,
    blocks: Vec<(usize, usize, Expr)>,
}

impl BlockMatrix {
    /// Empty (zero) block matrix with these block sizes.
    pub fn new(sizes: &[usize]) -> Self {
        Self {
            sizes: sizes.to_vec(),
            blocks: Vec::new(),
        }
    }

    /// A single symmetric expression.
    pub fn single(e: Expr) -> Self {
        let n = e.rows();
        let mut b = Self::new(&[n]);
        b.set(0, 0, e);
        b
    }

    /// Sets block (i, j) (see the type's doc for i < j and for diagonal blocks).
    pub fn set(&mut self, i: usize, j: usize, e: Expr) -> &mut Self {
        if i >= j {
            self.blocks.push((i, j, e));
        } else {
            self.blocks.push((j, i, e.t()));
        }
        self
    }

    /// Total dimension.
    pub fn dim(&self) -> usize {
        self.sizes.iter().sum()
    }
}

/// One packed cone constraint: `b − A·x ∈ PSD(dim)` in Clarabel's svec convention.
#[derive(Clone, Debug)]
pub(crate) struct PackedConstraint {
    pub name: String,
    pub dim: usize,
    pub b: Vec<f64>,
    /// (row within this cone, scalar index, value), merged and without zeros.
    pub a: Vec<(usize, usize, f64)>,
}

/// A semidefinite program in matrix variables: linear objective, LMI constraints.
///
/// ```
/// use faer::Mat;
/// use lmi_synth::lmi::{BlockMatrix, Expr, LmiProblem, Sense, SolverOptions};
/// // Lyapunov: find P ≻ 0 with AᵀP + PA ≺ 0, minimize trace P, P ⪰ I.
/// let A = Mat::from_fn(2, 2, |i, j| [[-1.0, 2.0], [0.0, -3.0]][i][j]);
/// let mut lmi = LmiProblem::new();
/// let P = lmi.symmetric(2);
/// lmi.add("lyapunov", &BlockMatrix::single(Expr::left_mul(&A.transpose().to_owned(), P).sym()), Sense::Nsd, 1e-6).unwrap();
/// lmi.add("normalise", &BlockMatrix::single(P.expr()), Sense::Psd, 1.0).unwrap();
/// lmi.minimize_trace(P, 1.0);
/// let sol = lmi.solve(&SolverOptions::default()).unwrap();
/// assert!(sol.is_solved());
/// let p = sol.value(P);
/// assert!(p[(0, 0)] >= 1.0 - 1e-6);
/// ```
#[derive(Clone, Debug, Default)]
pub struct LmiProblem {
    pub(crate) vars: Vec<Var>,
    pub(crate) n_scalars: usize,
    pub(crate) constraints: Vec<PackedConstraint>,
    pub(crate) q: Vec<f64>,
}

impl LmiProblem {
    /// An empty problem.
    pub fn new() -> Self {
        Self::default()
    }

    fn push_var(&mut self, rows: usize, cols: usize, kind: VarKind) -> Var {
        let v = Var {
            id: self.vars.len(),
            offset: self.n_scalars,
            rows,
            cols,
            kind,
        };
        self.n_scalars += v.n_scalars();
        self.q.resize(self.n_scalars, 0.0);
        self.vars.push(v);
        v
    }

    /// A new symmetric n×n variable.
    pub fn symmetric(&mut self, n: usize) -> Var {
        self.push_var(n, n, VarKind::Symmetric)
    }

    /// A new full rows×cols variable.
    pub fn full(&mut self, rows: usize, cols: usize) -> Var {
        self.push_var(rows, cols, VarKind::Full)
    }

    /// A new scalar (1×1) variable.
    pub fn scalar(&mut self) -> Var {
        self.push_var(1, 1, VarKind::Full)
    }

    /// Number of scalar unknowns.
    pub fn n_scalars(&self) -> usize {
        self.n_scalars
    }

    /// Names of the constraints, in order.
    pub fn constraint_names(&self) -> Vec<&str> {
        self.constraints.iter().map(|c| c.name.as_str()).collect()
    }

    /// Sizes of the semidefinite cones, in order.
    pub fn cone_dims(&self) -> Vec<usize> {
        self.constraints.iter().map(|c| c.dim).collect()
    }

    /// Adds `coef · x` to the objective (minimised) for a scalar variable.
    pub fn minimize_scalar(&mut self, x: Var, coef: f64) {
        assert_eq!(
            (x.rows, x.cols),
            (1, 1),
            "minimize_scalar needs a 1×1 variable"
        );
        self.q[x.offset] += coef;
    }

    /// Adds `weight · trace(X)` to the objective for a symmetric variable.
    pub fn minimize_trace(&mut self, X: Var, weight: f64) {
        assert_eq!(X.rows, X.cols, "trace of a non-square variable");
        for i in 0..X.rows {
            self.q[X.scalar_index(i, i)] += weight;
        }
    }

    /// Adds the constraint `F ⪰ margin·I` ([`Sense::Psd`]) or `F ⪯ −margin·I` ([`Sense::Nsd`]).
    pub fn add(
        &mut self,
        name: &str,
        F: &BlockMatrix,
        sense: Sense,
        margin: f64,
    ) -> Result<(), LmiError> {
        let err_name = || name.to_string();
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(LmiError::BadMargin {
                constraint: err_name(),
                margin,
            });
        }
        let nb = F.sizes.len();
        let mut offs = vec![0usize; nb + 1];
        for (i, s) in F.sizes.iter().enumerate() {
            offs[i + 1] = offs[i] + s;
        }
        let dim = offs[nb];
        let sign = match sense {
            Sense::Psd => 1.0,
            Sense::Nsd => -1.0,
        };
        let mut b = vec![0.0; dim * (dim + 1) / 2];
        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        for (bi, bj, e) in &F.blocks {
            let (bi, bj) = (*bi, *bj);
            if bi >= nb || bj >= nb {
                return Err(LmiError::BlockIndex {
                    constraint: err_name(),
                    i: bi,
                    j: bj,
                    n: nb,
                });
            }
            if (e.rows(), e.cols()) != (F.sizes[bi], F.sizes[bj]) {
                return Err(LmiError::BlockShape {
                    constraint: err_name(),
                    i: bi,
                    j: bj,
                    rows: e.rows(),
                    cols: e.cols(),
                    exp_rows: F.sizes[bi],
                    exp_cols: F.sizes[bj],
                });
            }
            for t in &e.terms {
                if self.vars.get(t.var.id) != Some(&t.var) {
                    return Err(LmiError::ForeignVariable {
                        constraint: err_name(),
                        id: t.var.id,
                    });
                }
            }
            let (oi, oj) = (offs[bi], offs[bj]);
            for_each_coefficient(e, |p, q, k, v| {
                let (r, c) = (oi + p, oj + q);
                // svec stores the upper triangle, off-diagonals times √2. A diagonal
                // block meets each off-diagonal pair twice (both orders), an off-diagonal
                // block once (its mirror image is implied).
                let w = if bi == bj {
                    if r == c {
                        1.0
                    } else {
                        std::f64::consts::FRAC_1_SQRT_2
                    }
                } else {
                    SQRT_2
                };
                let idx = svec_index(r.min(c), r.max(c));
                match k {
                    None => b[idx] += sign * w * v,
                    Some(k) => trip.push((idx, k, -sign * w * v)),
                }
            });
        }
        for i in 0..dim {
            b[svec_index(i, i)] -= margin;
        }
        trip.sort_unstable_by_key(|&(r, k, _)| (k, r));
        let mut a: Vec<(usize, usize, f64)> = Vec::with_capacity(trip.len());
        for (r, k, v) in trip {
            match a.last_mut() {
                Some(last) if last.0 == r && last.1 == k => last.2 += v,
                _ => a.push((r, k, v)),
            }
        }
        a.retain(|t| t.2 != 0.0);
        if b.iter().any(|x| !x.is_finite()) || a.iter().any(|t| !t.2.is_finite()) {
            return Err(LmiError::NonFinite {
                constraint: err_name(),
            });
        }
        self.constraints.push(PackedConstraint {
            name: name.to_string(),
            dim,
            b,
            a,
        });
        Ok(())
    }
}

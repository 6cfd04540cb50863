//! Matrix variables and affine matrix expressions in them.

use faer::Mat;

/// Shape class of a matrix variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarKind {
    /// Symmetric n×n: n(n+1)/2 scalars, the upper triangle (column-major).
    Symmetric,
    /// Full rows×cols: one scalar per entry (column-major).
    Full,
}

/// Handle of a matrix variable of an [`LmiProblem`](super::LmiProblem).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Var {
    pub(crate) id: usize,
    pub(crate) offset: usize,
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    pub(crate) kind: VarKind,
}

impl Var {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Symmetric or full.
    pub fn kind(&self) -> VarKind {
        self.kind
    }
    /// Number of scalar unknowns.
    pub fn n_scalars(&self) -> usize {
        match self.kind {
            VarKind::Symmetric => self.rows * (self.rows + 1) / 2,
            VarKind::Full => self.rows * self.cols,
        }
    }
    /// Index (into the problem's scalar vector) of the unknown behind entry (i, j).
    pub(crate) fn scalar_index(&self, i: usize, j: usize) -> usize {
        match self.kind {
            VarKind::Symmetric => {
                let (r, c) = if i <= j { (i, j) } else { (j, i) };
                self.offset + c * (c + 1) / 2 + r
            }
            VarKind::Full => self.offset + i + j * self.rows,
        }
    }
    /// The variable as an expression (`I·V·I`).
    pub fn expr(&self) -> Expr {
        Expr::product(1.0, None, *self, false, None)
    }
}

/// One term `coef · left · V · right` (or with `Vᵀ`); `None` stands for an identity.
#[derive(Clone, Debug)]
pub(crate) struct Term {
    pub coef: f64,
    pub left: Option<Mat<f64>>,
    pub var: Var,
    pub transpose: bool,
    pub right: Option<Mat<f64>>,
}

impl Term {
    fn shape(&self) -> (usize, usize) {
        let (vr, vc) = if self.transpose {
            (self.var.cols, self.var.rows)
        } else {
            (self.var.rows, self.var.cols)
        };
        (
            self.left.as_ref().map_or(vr, |l| l.nrows()),
            self.right.as_ref().map_or(vc, |r| r.ncols()),
        )
    }
}

/// An affine matrix expression `C + Σ coef · Lₖ · Vₖ(ᵀ) · Rₖ`.
///
/// Built from constants, variables and the methods below; shapes are checked when the
/// expression is formed (a mismatch is a programming error and panics with the shapes)
/// and again, with a typed error, when it is placed into a constraint.
#[derive(Clone, Debug)]
pub struct Expr {
    rows: usize,
    cols: usize,
    constant: Option<Mat<f64>>,
    pub(crate) terms: Vec<Term>,
}

impl Expr {
    /// The rows×cols zero expression.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            constant: None,
            terms: Vec::new(),
        }
    }

    /// A constant matrix.
    pub fn constant(m: Mat<f64>) -> Self {
        Self {
            rows: m.nrows(),
            cols: m.ncols(),
            constant: Some(m),
            terms: Vec::new(),
        }
    }

    /// `s · I` (n×n).
    pub fn identity(n: usize, s: f64) -> Self {
        Self::constant(Mat::from_fn(n, n, |i, j| if i == j { s } else { 0.0 }))
    }

    /// `coef · left · V · right` (`Vᵀ` when `transpose`); `None` means identity.
    pub fn product(
        coef: f64,
        left: Option<Mat<f64>>,
        var: Var,
        transpose: bool,
        right: Option<Mat<f64>>,
    ) -> Self {
        let t = Term {
            coef,
            left,
            var,
            transpose,
            right,
        };
        let (vr, vc) = if transpose {
            (var.cols, var.rows)
        } else {
            (var.rows, var.cols)
        };
        if let Some(l) = &t.left {
            assert_eq!(
                l.ncols(),
                vr,
                "left factor has {} columns, variable has {} rows",
                l.ncols(),
                vr
            );
        }
        if let Some(r) = &t.right {
            assert_eq!(
                r.nrows(),
                vc,
                "right factor has {} rows, variable has {} columns",
                r.nrows(),
                vc
            );
        }
        let (rows, cols) = t.shape();
        Self {
            rows,
            cols,
            constant: None,
            terms: vec![t],
        }
    }

    /// `left · V` for a variable.
    pub fn left_mul(left: &Mat<f64>, var: Var) -> Self {
        Self::product(1.0, Some(left.clone()), var, false, None)
    }

    /// `V · right` for a variable.
    pub fn right_mul(var: Var, right: &Mat<f64>) -> Self {
        Self::product(1.0, None, var, false, Some(right.clone()))
    }

    /// `x · M` for a 1×1 variable `x` and a constant matrix `M`.
    pub fn scalar_times(var: Var, m: &Mat<f64>) -> Self {
        assert!(
            var.rows == 1 && var.cols == 1,
            "scalar_times needs a 1×1 variable"
        );
        // x·M is not a product L·x·R unless M has rank one, so expand M by columns:
        // M = Σ_j M[:, j]·e_jᵀ = Σ_j (M[:, j])·x·(e_jᵀ).
        let mut e = Self::zeros(m.nrows(), m.ncols());
        for j in 0..m.ncols() {
            let col = Mat::from_fn(m.nrows(), 1, |i, _| m[(i, j)]);
            if col.norm_max() == 0.0 {
                continue;
            }
            let row = Mat::from_fn(1, m.ncols(), |_, k| if k == j { 1.0 } else { 0.0 });
            e = e + Self::product(1.0, Some(col), var, false, Some(row));
        }
        e
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The constant part (None when zero).
    pub(crate) fn constant_part(&self) -> Option<&Mat<f64>> {
        self.constant.as_ref()
    }

    /// Transpose.
    pub fn t(&self) -> Self {
        Self {
            rows: self.cols,
            cols: self.rows,
            constant: self.constant.as_ref().map(|c| c.transpose().to_owned()),
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    coef: t.coef,
                    left: t.right.as_ref().map(|r| r.transpose().to_owned()),
                    var: t.var,
                    transpose: !t.transpose,
                    right: t.left.as_ref().map(|l| l.transpose().to_owned()),
                })
                .collect(),
        }
    }

    /// `E + Eᵀ` (the paper's Sym), for a square expression.
    pub fn sym(&self) -> Self {
        assert_eq!(self.rows, self.cols, "Sym needs a square expression");
        self.clone() + self.t()
    }

    /// `M · E`.
    pub fn premul(&self, m: &Mat<f64>) -> Self {
        assert_eq!(
            m.ncols(),
            self.rows,
            "premul: {}×{} times {}×{}",
            m.nrows(),
            m.ncols(),
            self.rows,
            self.cols
        );
        Self {
            rows: m.nrows(),
            cols: self.cols,
            constant: self.constant.as_ref().map(|c| m * c),
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    left: Some(match &t.left {
                        Some(l) => m * l,
                        None => m.clone(),
                    }),
                    ..t.clone()
                })
                .collect(),
        }
    }

    /// `E · M`.
    pub fn postmul(&self, m: &Mat<f64>) -> Self {
        self.t().premul(&m.transpose().to_owned()).t()
    }

    /// `s · E`.
    pub fn scale(mut self, s: f64) -> Self {
        if let Some(c) = &mut self.constant {
            *c = &*c * faer::Scale(s);
        }
        for t in &mut self.terms {
            t.coef *= s;
        }
        self
    }
}

impl std::ops::Add for Expr {
    type Output = Expr;
    fn add(mut self, rhs: Expr) -> Expr {
        assert_eq!(
            (self.rows, self.cols),
            (rhs.rows, rhs.cols),
            "adding expressions of different shapes"
        );
        self.constant = match (self.constant, rhs.constant) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        };
        self.terms.extend(rhs.terms);
        self
    }
}

impl std::ops::Sub for Expr {
    type Output = Expr;
    fn sub(self, rhs: Expr) -> Expr {
        self + rhs.scale(-1.0)
    }
}

impl std::ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        self.scale(-1.0)
    }
}

impl std::ops::Mul<Expr> for f64 {
    type Output = Expr;
    fn mul(self, rhs: Expr) -> Expr {
        rhs.scale(self)
    }
}

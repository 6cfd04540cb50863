//! Expansion of an affine expression into coefficients of the scalar unknowns.

use super::expr::{Expr, Term, VarKind};
use faer::Mat;

/// Calls `f(p, q, k, v)` for every coefficient: entry (p, q) of the expression gains
/// `v · x[k]`, or `v` itself when `k` is `None` (the constant part).
pub(crate) fn for_each_coefficient(e: &Expr, mut f: impl FnMut(usize, usize, Option<usize>, f64)) {
    if let Some(c) = e.constant_part() {
        for q in 0..c.ncols() {
            for p in 0..c.nrows() {
                let v = c[(p, q)];
                if v != 0.0 {
                    f(p, q, None, v);
                }
            }
        }
    }
    for t in &e.terms {
        term_coefficients(t, &mut f);
    }
}

/// Nonzero entries of column `i` of `left` (identity when None) as (row, value).
fn column_nz(left: Option<&Mat<f64>>, i: usize, out: &mut Vec<(usize, f64)>) {
    out.clear();
    match left {
        None => out.push((i, 1.0)),
        Some(l) => out.extend((0..l.nrows()).filter_map(|p| {
            let v = l[(p, i)];
            (v != 0.0).then_some((p, v))
        })),
    }
}

/// Nonzero entries of row `j` of `right` (identity when None) as (col, value).
fn row_nz(right: Option<&Mat<f64>>, j: usize, out: &mut Vec<(usize, f64)>) {
    out.clear();
    match right {
        None => out.push((j, 1.0)),
        Some(r) => out.extend((0..r.ncols()).filter_map(|q| {
            let v = r[(j, q)];
            (v != 0.0).then_some((q, v))
        })),
    }
}

fn term_coefficients(t: &Term, f: &mut impl FnMut(usize, usize, Option<usize>, f64)) {
    let (mut lc, mut rr) = (Vec::new(), Vec::new());
    let v = t.var;
    // L·E_ab·R with E_ab = e_a e_bᵀ contributes L[:, a]·R[b, :].
    let mut outer =
        |a: usize, b: usize, k: usize, lc: &mut Vec<(usize, f64)>, rr: &mut Vec<(usize, f64)>| {
            column_nz(t.left.as_ref(), a, lc);
            row_nz(t.right.as_ref(), b, rr);
            for &(p, lv) in lc.iter() {
                for &(q, rv) in rr.iter() {
                    f(p, q, Some(k), t.coef * lv * rv);
                }
            }
        };
    match v.kind {
        VarKind::Symmetric => {
            for j in 0..v.rows {
                for i in 0..=j {
                    let k = v.scalar_index(i, j);
                    outer(i, j, k, &mut lc, &mut rr);
                    if i != j {
                        outer(j, i, k, &mut lc, &mut rr);
                    }
                }
            }
        }
        VarKind::Full => {
            for j in 0..v.cols {
                for i in 0..v.rows {
                    let k = v.scalar_index(i, j);
                    // Entry (i, j) of V is entry (j, i) of Vᵀ.
                    if t.transpose {
                        outer(j, i, k, &mut lc, &mut rr);
                    } else {
                        outer(i, j, k, &mut lc, &mut rr);
                    }
                }
            }
        }
    }
}

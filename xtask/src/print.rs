//! Plain-text printing of matrices and vectors.

use faer::MatRef;
use std::fmt::Write;

/// A matrix as aligned rows of `%.6e` numbers, each line indented by `indent`.
pub fn matrix(m: MatRef<'_, f64>, indent: &str) -> String {
    let mut s = String::new();
    for i in 0..m.nrows() {
        s.push_str(indent);
        for j in 0..m.ncols() {
            let _ = write!(s, "{:>14.6e}", m[(i, j)]);
        }
        s.push('\n');
    }
    s
}

/// Rows (`Vec<Vec<f64>>`) as [`matrix`] prints them.
pub fn rows(r: &[Vec<f64>], indent: &str) -> String {
    let n = r.len();
    let m = r.first().map_or(0, Vec::len);
    matrix(faer::Mat::from_fn(n, m, |i, j| r[i][j]).as_ref(), indent)
}

/// A vector as `[a, b, c]` with `%.6e` entries.
pub fn vector(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.6e}")).collect();
    format!("[{}]", items.join(", "))
}

/// A faer matrix as JSON rows.
pub fn json_rows(m: MatRef<'_, f64>) -> serde_json::Value {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>())
        .collect()
}

//! A serde-friendly dense matrix: JSON arrays of rows (docs/report.md#report-json).

use faer::{Mat, MatRef};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Row-major dense matrix that serialises as an array of rows (`[[a, b], [c, d]]`).
///
/// ```
/// let m = lmi_synth::Matrix::from_rows(vec![vec![1.0, 2.0], vec![3.0, 4.0]]).unwrap();
/// assert_eq!(serde_json::to_string(&m).unwrap(), "[[1.0,2.0],[3.0,4.0]]");
/// assert_eq!(m.to_faer()[(1, 0)], 3.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    nrows: usize,
    ncols: usize,
    /// Entries, row after row.
    data: Vec<f64>,
}

/// A ragged list of rows was given where a matrix was expected.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error(
    "row {row} has {found} entries, expected {expected} (all rows of a matrix must have the same length)"
)]
pub struct RaggedRows {
    /// Index of the first offending row.
    pub row: usize,
    /// Its length.
    pub found: usize,
    /// The length of row 0.
    pub expected: usize,
}

impl Matrix {
    /// Builds a matrix from its rows; every row must have the same length.
    pub fn from_rows(rows: Vec<Vec<f64>>) -> Result<Self, RaggedRows> {
        let nrows = rows.len();
        let ncols = rows.first().map_or(0, Vec::len);
        let mut data = Vec::with_capacity(nrows * ncols);
        for (row, r) in rows.into_iter().enumerate() {
            if r.len() != ncols {
                return Err(RaggedRows {
                    row,
                    found: r.len(),
                    expected: ncols,
                });
            }
            data.extend(r);
        }
        Ok(Self { nrows, ncols, data })
    }

    /// Copies a faer matrix.
    pub fn from_faer(m: MatRef<'_, f64>) -> Self {
        let (nrows, ncols) = m.shape();
        let mut data = Vec::with_capacity(nrows * ncols);
        for i in 0..nrows {
            for j in 0..ncols {
                data.push(m[(i, j)]);
            }
        }
        Self { nrows, ncols, data }
    }

    /// Copies into a faer matrix.
    pub fn to_faer(&self) -> Mat<f64> {
        Mat::from_fn(self.nrows, self.ncols, |i, j| self.data[i * self.ncols + j])
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }

    /// Entry (i, j); panics when out of range, like indexing.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(i < self.nrows && j < self.ncols, "index out of range");
        self.data[i * self.ncols + j]
    }

    /// The rows as vectors.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        if self.ncols == 0 {
            return vec![Vec::new(); self.nrows];
        }
        self.data.chunks(self.ncols).map(<[f64]>::to_vec).collect()
    }

    /// Largest absolute entry (0 for an empty matrix).
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, x| m.max(x.abs()))
    }
}

impl From<&Mat<f64>> for Matrix {
    fn from(m: &Mat<f64>) -> Self {
        Self::from_faer(m.as_ref())
    }
}

impl Serialize for Matrix {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.rows().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Matrix {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        Self::from_rows(rows).map_err(serde::de::Error::custom)
    }
}

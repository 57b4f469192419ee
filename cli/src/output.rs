//! JSON helpers: matrices as lists of rows.

use nalgebra::SMatrix;
use serde_json::{json, Value};

pub fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    json!((0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

pub fn vec<const N: usize>(v: &SMatrix<f64, N, 1>) -> Value {
    json!(v.iter().copied().collect::<Vec<_>>())
}

/// Fixed-width text of a matrix for the human-readable output.
pub fn text<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> String {
    (0..R)
        .map(|i| {
            let row: Vec<String> = (0..C).map(|j| format!("{:>12.6}", m[(i, j)])).collect();
            format!("  [{} ]", row.join(""))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

//! The symmetric 3×3 systems of the dynamics (M q̈ = τ − h), solved through the adjugate.

use nalgebra::{Matrix3, Vector3};

/// Inverse of a symmetric 3×3 matrix `M` through its adjugate, `M⁻¹ = adj(M) / det M`
/// (lower triangle read). `M⁻¹ b` is then one division, in parallel with the products
/// `adj(M) b`, and one multiplication per entry: the shortest dependency chain for the
/// rollout, where every node waits for the previous one (a factorisation chains its pivots
/// into the substitutions).
#[derive(Clone, Copy, Debug)]
pub struct SymInverse3 {
    /// Cofactors `[c00, c10, c20, c11, c21, c22]` (the adjugate's lower triangle).
    cof: [f64; 6],
    /// `1 / det M`.
    pub inv_det: f64,
}

impl SymInverse3 {
    /// Cofactors and `1 / det` of `m` (lower triangle read).
    #[inline(always)]
    pub fn new(m: &Matrix3<f64>) -> Self {
        let (a, b, c) = (m[(0, 0)], m[(1, 0)], m[(2, 0)]);
        let (d, e, f) = (m[(1, 1)], m[(2, 1)], m[(2, 2)]);
        let cof = [
            d * f - e * e,
            c * e - b * f,
            b * e - c * d,
            a * f - c * c,
            b * c - a * e,
            a * d - b * b,
        ];
        let det = a * cof[0] + b * cof[1] + c * cof[2];
        Self {
            cof,
            inv_det: 1.0 / det,
        }
    }

    /// `M⁻¹`.
    #[inline(always)]
    pub fn matrix(&self) -> Matrix3<f64> {
        let [c00, c10, c20, c11, c21, c22] = self.cof.map(|c| c * self.inv_det);
        Matrix3::new(c00, c10, c20, c10, c11, c21, c20, c21, c22)
    }

    /// `adj(M) b`.
    #[inline(always)]
    pub fn adj_times(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let [c00, c10, c20, c11, c21, c22] = self.cof;
        Vector3::new(
            c00 * b[0] + c10 * b[1] + c20 * b[2],
            c10 * b[0] + c11 * b[1] + c21 * b[2],
            c20 * b[0] + c21 * b[1] + c22 * b[2],
        )
    }

    /// `M⁻¹ b = adj(M) b / det M`.
    #[inline(always)]
    pub fn solve(&self, b: &Vector3<f64>) -> Vector3<f64> {
        self.adj_times(b) * self.inv_det
    }
}

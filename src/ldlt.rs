//! Fixed-size LDLᵀ factorisation of the 3×3 symmetric positive definite mass matrix.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// M = L D Lᵀ with unit lower-triangular L; no square roots, no heap.
#[derive(Debug, Clone, Copy)]
pub struct Ldlt3 {
    l10: f64,
    l20: f64,
    l21: f64,
    dinv: [f64; 3],
}

impl Ldlt3 {
    /// Factorises a symmetric matrix (only the lower triangle is read). Returns `None` when
    /// a pivot is not positive and finite, i.e. M is not positive definite.
    #[inline]
    pub fn new(m: &Matrix3<f64>) -> Option<Self> {
        let f = Self::new_unchecked(m);
        let ok = f.dinv.iter().all(|d| d.is_finite() && *d > 0.0);
        ok.then_some(f)
    }

    /// The pivots D of the factorisation.
    pub fn pivots(&self) -> [f64; 3] {
        self.dinv.map(|d| 1.0 / d)
    }

    /// Factorises without checking the pivots: for a matrix known to be positive definite
    /// (a non-finite input gives non-finite solutions).
    #[inline]
    pub fn new_unchecked(m: &Matrix3<f64>) -> Self {
        let i0 = 1.0 / m[(0, 0)];
        let l10 = m[(1, 0)] * i0;
        let l20 = m[(2, 0)] * i0;
        let d1 = m[(1, 1)] - l10 * m[(1, 0)];
        let i1 = 1.0 / d1;
        let l21 = (m[(2, 1)] - l20 * m[(1, 0)]) * i1;
        let d2 = m[(2, 2)] - l20 * m[(2, 0)] - l21 * l21 * d1;
        Self {
            l10,
            l20,
            l21,
            dinv: [i0, i1, 1.0 / d2],
        }
    }

    /// Solves M x = b.
    #[inline]
    pub fn solve(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let y0 = b[0];
        let y1 = b[1] - self.l10 * y0;
        let y2 = b[2] - self.l20 * y0 - self.l21 * y1;
        let x2 = y2 * self.dinv[2];
        let x1 = y1 * self.dinv[1] - self.l21 * x2;
        let x0 = y0 * self.dinv[0] - self.l10 * x1 - self.l20 * x2;
        Vector3::new(x0, x1, x2)
    }

    /// Solves M X = B column by column.
    #[inline]
    pub fn solve_matrix<const C: usize>(&self, b: &SMatrix<f64, 3, C>) -> SMatrix<f64, 3, C> {
        let mut x = SMatrix::<f64, 3, C>::zeros();
        for j in 0..C {
            x.set_column(j, &self.solve(&b.column(j).into_owned()));
        }
        x
    }
}

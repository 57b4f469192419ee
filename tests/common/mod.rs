//! An independent, hand-derived reference model of the three-link biped (no symbolic code):
//! every point is r = Σ_k a_k (sin q_k, cos q_k), so its Jacobian column k is
//! a_k (cos q_k, −sin q_k) and everything else follows numerically.
#![allow(dead_code)]

use biped_dynamics::Params;
use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};

pub struct Reference {
    pub p: Params,
}

impl Reference {
    pub fn new(p: Params) -> Self {
        Self { p }
    }

    /// Coefficients a_k of the points r1, r2, r3, hip, torso, swing foot.
    pub fn coeffs(&self) -> [[f64; 3]; 6] {
        let [l1, l2, l3] = self.p.lengths;
        [
            [l1 / 2.0, 0.0, 0.0],
            [l1, -l2 / 2.0, 0.0],
            [l1, 0.0, l3 / 2.0],
            [l1, 0.0, 0.0],
            [l1, 0.0, l3],
            [l1, -l2, 0.0],
        ]
    }

    pub fn point(&self, i: usize, q: &Vector3<f64>) -> Vector2<f64> {
        let a = self.coeffs()[i];
        (0..3).fold(Vector2::zeros(), |acc, k| {
            acc + a[k] * Vector2::new(q[k].sin(), q[k].cos())
        })
    }

    pub fn jacobian(&self, i: usize, q: &Vector3<f64>) -> Matrix2x3<f64> {
        let a = self.coeffs()[i];
        let mut j = Matrix2x3::zeros();
        for k in 0..3 {
            j[(0, k)] = a[k] * q[k].cos();
            j[(1, k)] = -a[k] * q[k].sin();
        }
        j
    }

    /// ∂J/∂q_k: only column k is non-zero.
    pub fn djacobian(&self, i: usize, k: usize, q: &Vector3<f64>) -> Matrix2x3<f64> {
        let a = self.coeffs()[i];
        let mut j = Matrix2x3::zeros();
        j[(0, k)] = -a[k] * q[k].sin();
        j[(1, k)] = -a[k] * q[k].cos();
        j
    }

    pub fn mass(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        (0..3).fold(Matrix3::zeros(), |acc, i| {
            let j = self.jacobian(i, q);
            acc + self.p.masses[i] * j.transpose() * j
        })
    }

    pub fn dmass(&self, k: usize, q: &Vector3<f64>) -> Matrix3<f64> {
        (0..3).fold(Matrix3::zeros(), |acc, i| {
            let (j, dj) = (self.jacobian(i, q), self.djacobian(i, k, q));
            acc + self.p.masses[i] * (dj.transpose() * j + j.transpose() * dj)
        })
    }

    /// Christoffel-symbol Coriolis matrix.
    pub fn coriolis(&self, q: &Vector3<f64>, dq: &Vector3<f64>) -> Matrix3<f64> {
        let dm = [self.dmass(0, q), self.dmass(1, q), self.dmass(2, q)];
        let mut c = Matrix3::zeros();
        for k in 0..3 {
            for j in 0..3 {
                for i in 0..3 {
                    c[(k, j)] += 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * dq[i];
                }
            }
        }
        c
    }

    pub fn gravity(&self, q: &Vector3<f64>) -> Vector3<f64> {
        (0..3).fold(Vector3::zeros(), |acc, i| {
            let j = self.jacobian(i, q);
            acc + self.p.gravity * self.p.masses[i] * j.row(1).transpose()
        })
    }

    pub fn ddq(&self, q: &Vector3<f64>, dq: &Vector3<f64>, u: &Vector2<f64>) -> Vector3<f64> {
        let tau = Vector3::new(u[0], u[1], -u[0] - u[1]);
        let rhs = tau - self.coriolis(q, dq) * dq - self.gravity(q);
        self.mass(q).lu().solve(&rhs).unwrap()
    }

    pub fn kinetic(&self, q: &Vector3<f64>, dq: &Vector3<f64>) -> f64 {
        0.5 * (dq.transpose() * self.mass(q) * dq)[0]
    }

    pub fn potential(&self, q: &Vector3<f64>) -> f64 {
        (0..3)
            .map(|i| self.p.masses[i] * self.p.gravity * self.point(i, q)[1])
            .sum()
    }

    fn momentum_row(&self, m: f64, r: Vector2<f64>, j: &Matrix2x3<f64>) -> [f64; 3] {
        [0, 1, 2].map(|k| m * (r[0] * j[(1, k)] - r[1] * j[(0, k)]))
    }

    /// A₋ (eqs 22–24) at q⁻ and A₊ (eqs 25–27) at q⁺.
    pub fn impact_matrices(&self, qm: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let m = self.p.masses;
        let qp = Vector3::new(qm[1], qm[0], qm[2]);
        let build = |q: &Vector3<f64>, before: bool| {
            let r: Vec<_> = (0..6).map(|i| self.point(i, q)).collect();
            let j: Vec<_> = (0..3).map(|i| self.jacobian(i, q)).collect();
            let o = if before { r[5] } else { Vector2::zeros() };
            let mut a = Matrix3::zeros();
            for i in 0..3 {
                let row = self.momentum_row(m[i], r[i] - o, &j[i]);
                for k in 0..3 {
                    a[(0, k)] += row[k];
                }
            }
            let hb = if before {
                self.momentum_row(m[0], r[0] - r[3], &j[0])
            } else {
                self.momentum_row(m[0], r[1] - r[3], &j[1])
            };
            let hc = self.momentum_row(m[2], r[2] - r[3], &j[2]);
            for k in 0..3 {
                a[(1, k)] = hb[k];
                a[(2, k)] = hc[k];
            }
            a
        };
        (build(qm, true), build(&qp, false))
    }
}

pub fn three_link() -> Reference {
    Reference::new(Params {
        masses: [7.0, 7.0, 17.0],
        lengths: [0.5, 0.5, 0.35],
        gravity: 9.81,
    })
}

/// Largest entry-wise difference relative to max(1, |reference|).
pub fn rel_err<const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
) -> f64 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

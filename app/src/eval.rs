//! `biped eval`: the dynamics terms of report eq 18 at one state, with the energies (eqs 14,
//! 15) and the hip's and swing foot's positions.

use crate::error::AppError;
use crate::field::Field;
use crate::walk::finite;
use biped_dynamics::dynamics::{actuation, forward_dynamics};
use biped_dynamics::model::point;
use biped_dynamics::{with_model, Model, Trig};
use nalgebra::{SMatrix, Vector2, Vector3};
use serde::Serialize;

/// The dynamics at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalRequest {
    /// Joint angles q1, q2, q3 (rad; stance leg, swing leg, torso, from the vertical).
    pub q: [f64; 3],
    /// Joint velocities (rad/s).
    pub dq: [f64; 3],
    /// Hip torques u1, u2 (N·m) [default: 0, 0].
    pub u: Option<[f64; 2]>,
    /// A generated model's name or a model file [default: `three_link`].
    pub model: Option<String>,
}

/// A request checked and its model resolved: what [`PreparedEval::run`] evaluates.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedEval {
    /// Joint angles (rad).
    pub q: Vector3<f64>,
    /// Joint velocities (rad/s).
    pub dq: Vector3<f64>,
    /// Hip torques (N·m).
    pub u: Vector2<f64>,
    /// The generated model.
    pub model: &'static str,
}

/// The terms of eq 18 at the state (`biped eval --json`; matrices as lists of rows).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalReport {
    /// The actuation matrix B.
    #[serde(rename = "B")]
    pub b: [[f64; 2]; 3],
    /// The Coriolis matrix C(q, q̇).
    #[serde(rename = "C")]
    pub c: [[f64; 3]; 3],
    /// The gravity vector G(q).
    #[serde(rename = "G")]
    pub g: [f64; 3],
    /// The mass matrix M(q).
    #[serde(rename = "M")]
    pub m: [[f64; 3]; 3],
    /// q̈ = M⁻¹(B u − C q̇ − G).
    pub ddq: [f64; 3],
    /// Kinetic energy T (J).
    pub kinetic: f64,
    /// The model's name.
    pub model: &'static str,
    /// Potential energy V (J).
    pub potential: f64,
    /// The hip's position (x, z) (m).
    pub r_hip: [f64; 2],
    /// The swing foot's position (x, z) (m).
    pub r_swf: [f64; 2],
    /// The model file the code was generated from.
    #[serde(skip)]
    pub source: &'static str,
}

/// The rows of `m`.
pub(crate) fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> [[f64; C]; R] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The entries of `v`.
pub(crate) fn entries<const N: usize>(v: &SMatrix<f64, N, 1>) -> [f64; N] {
    std::array::from_fn(|i| v[i])
}

/// The generated model `model` names, as the request's field [`Field::Model`].
pub(crate) fn model(model: Option<&str>) -> Result<&'static str, AppError> {
    crate::model::resolve(model).map_err(|error| AppError::Model {
        field: Field::Model,
        error,
    })
}

impl EvalRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[Field::Q, Field::Dq, Field::U, Field::Model];

    /// Checks the state and the torques (finite) and resolves the model.
    pub fn prepare(&self) -> Result<PreparedEval, AppError> {
        let q = finite(Field::Q, self.q)?;
        let dq = finite(Field::Dq, self.dq)?;
        let u = self.u.map(|u| finite(Field::U, u)).transpose()?;
        let u = u.unwrap_or([0.0; 2]);
        Ok(PreparedEval {
            q: Vector3::from(q),
            dq: Vector3::from(dq),
            u: Vector2::from(u),
            model: model(self.model.as_deref())?,
        })
    }

    /// Prepares and evaluates.
    pub fn run(&self) -> Result<EvalReport, AppError> {
        Ok(self.prepare()?.run())
    }
}

impl PreparedEval {
    /// The terms on the prepared model.
    pub fn run(&self) -> EvalReport {
        with_model!(self.model, M => self.run_on::<M>()).expect("resolved model")
    }

    /// The terms on model `M`.
    pub fn run_on<M: Model>(&self) -> EvalReport {
        let tr = Trig::new(&self.q);
        let pts = M::points(&tr);
        EvalReport {
            b: rows(&actuation()),
            c: rows(&M::coriolis(&tr, &self.dq)),
            g: entries(&M::gravity(&tr)),
            m: rows(&M::mass_matrix(&tr)),
            ddq: entries(&forward_dynamics::<M>(&self.q, &self.dq, &self.u)),
            kinetic: M::kinetic_energy(&tr, &self.dq),
            model: M::NAME,
            potential: M::potential_energy(&tr),
            r_hip: entries(&pts[point::HIP]),
            r_swf: entries(&pts[point::SWING_FOOT]),
            source: M::SOURCE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> EvalRequest {
        EvalRequest {
            q: [0.1, -0.2, 0.3],
            dq: [1.0, 0.5, -0.2],
            u: Some([1.5, -2.0]),
            model: None,
        }
    }

    #[test]
    fn the_terms_satisfy_eq_18() {
        let r = request().run().unwrap();
        // M q̈ + C q̇ + G = B u, row by row.
        let (dq, u) = ([1.0, 0.5, -0.2], [1.5, -2.0]);
        for i in 0..3 {
            let lhs: f64 = (0..3)
                .map(|j| r.m[i][j] * r.ddq[j] + r.c[i][j] * dq[j])
                .sum::<f64>()
                + r.g[i];
            let rhs: f64 = (0..2).map(|j| r.b[i][j] * u[j]).sum();
            assert!((lhs - rhs).abs() < 1e-9, "row {i}: {lhs} vs {rhs}");
        }
        // T = ½ q̇ᵀ M q̇.
        let t: f64 = (0..3)
            .map(|i| (0..3).map(|j| 0.5 * dq[i] * r.m[i][j] * dq[j]).sum::<f64>())
            .sum();
        assert!((t - r.kinetic).abs() < 1e-9, "{t} vs {}", r.kinetic);
    }

    #[test]
    fn bad_fields_are_named() {
        let cases: Vec<(&str, EvalRequest, &str)> = vec![
            (
                "q not finite",
                EvalRequest {
                    q: [0.0, f64::NAN, 0.0],
                    ..request()
                },
                "--q: value 2 is not finite",
            ),
            (
                "dq not finite",
                EvalRequest {
                    dq: [f64::INFINITY, 0.0, 0.0],
                    ..request()
                },
                "--dq: value 1 is not finite",
            ),
            (
                "u not finite",
                EvalRequest {
                    u: Some([0.0, f64::NEG_INFINITY]),
                    ..request()
                },
                "--u: value 2 is not finite",
            ),
            (
                "unknown model",
                EvalRequest {
                    model: Some("no-such-model".into()),
                    ..request()
                },
                "--model: `no-such-model` is neither a generated model",
            ),
        ];
        let mut failed = Vec::new();
        for (name, req, want) in cases {
            match req.run() {
                Err(e) if e.to_string().starts_with(want) => {}
                other => failed.push(format!("{name}: {other:?}, expected `{want}…`")),
            }
        }
        assert!(failed.is_empty(), "{}", failed.join("\n"));
    }
}

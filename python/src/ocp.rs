//! `biped.ocp`: the report's optimal-control problem (§3.3, Table 2) solved with box-FDDP
//! from the stated guess (all x = x0, all u = 0): the keywords are the fields of the
//! application layer's [`OcpRequest`], which `biped ocp` runs too.

use crate::error::app_error;
use crate::params::{path, to_py};
use crate::request::{choice, row_and_params, vector, whole};
use biped_app::ocp::{
    parse_convention, parse_reference, OcpRequest, OcpRun, OcpSource, OcpSummary,
};
use biped_app::Field;
use numpy::PyArray1;
use pyo3::prelude::*;

/// The solved problem: the plan (xs, us), the feedback gains and the solve's summary.
#[pyclass(name = "Ocp", module = "biped", frozen)]
pub struct PyOcp {
    run: OcpRun,
    summary: OcpSummary,
}

/// Solves the problem of a Table 2 row or an iLQR parameters file (see the stub): the
/// keywords are the fields of [`OcpRequest`], which checks and runs them.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, q0 = None, dq0 = None, alpha = None,
    step = None, horizon = None, dt = 1e-3, convention = "spec", reference = "intervals",
    crocoddyl_qp = false, max_iter = None))]
#[allow(clippy::too_many_arguments)]
pub fn ocp(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    q0: Option<&Bound<'_, PyAny>>,
    dq0: Option<&Bound<'_, PyAny>>,
    alpha: Option<f64>,
    step: Option<f64>,
    horizon: Option<f64>,
    dt: f64,
    convention: &str,
    reference: &str,
    crocoddyl_qp: bool,
    max_iter: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyOcp> {
    let source = match (row, params) {
        (Some(_), Some(_)) => return Err(row_and_params()),
        (_, Some(p)) => Some(OcpSource::File(path(p)?)),
        (r, None) => r.map(|r| OcpSource::Row(r.to_string())),
    };
    let d = OcpRequest::default();
    let request = OcpRequest {
        source,
        q0: vector::<3>(q0, Field::Q0)?,
        dq0: vector::<3>(dq0, Field::Dq0)?,
        alpha,
        step,
        horizon,
        dt,
        convention: choice(convention, parse_convention)?,
        reference: choice(reference, parse_reference)?,
        crocoddyl_qp,
        max_iter: max_iter
            .map(|m| whole(m, Field::MaxIter, 1))
            .transpose()?
            .unwrap_or(d.max_iter),
    };
    let prepared = request.prepare().map_err(app_error)?;
    let run = py.allow_threads(|| prepared.run());
    let summary = run.summary();
    Ok(PyOcp { run, summary })
}

fn rows<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    ms: impl Iterator<Item = nalgebra::SMatrix<f64, R, C>>,
    count: usize,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut v = Vec::with_capacity(count * R * C);
    for m in ms {
        for i in 0..R {
            for j in 0..C {
                v.push(m[(i, j)]);
            }
        }
    }
    crate::arrays::to_array(py, v, Some(count), shape)
}

#[pymethods]
impl PyOcp {
    /// The row's name or the parameters file.
    #[getter]
    fn row(&self) -> &str {
        &self.run.label
    }

    /// The states x₀ … x_N of the plan, `(N + 1, 6)`.
    #[getter]
    fn xs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let xs = self.run.ocp.xs();
        rows(py, xs.iter().copied(), xs.len(), &[6])
    }

    /// The controls u₀ … u_{N−1} of the plan, `(N, 2)`.
    #[getter]
    fn us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let us = self.run.ocp.us();
        rows(py, us.iter().copied(), us.len(), &[2])
    }

    /// The feedback gains of eq 40, u = u*ₜ + Kₜ(x − x*ₜ): `(N, 2, 6)`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let k = self.run.ocp.report_gains();
        rows(py, k.iter().copied(), k.len(), &[2, 6])
    }

    /// The swing foot (x, z) of every node of the plan, `(N + 1, 2)`.
    #[getter]
    fn foot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let ocp = &self.run.ocp;
        let n = ocp.xs().len();
        rows(py, (0..n).map(|t| ocp.foot(t)), n, &[2])
    }

    /// The swing-foot height reference z*ₜ of the running nodes, `(N,)`.
    #[getter]
    fn foot_reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let ocp = &self.run.ocp;
        let n = ocp.us().len();
        PyArray1::from_vec(py, (0..n).map(|t| ocp.foot_reference(t)).collect())
    }

    /// Iterations of the solve (as `biped ocp` counts them).
    #[getter]
    fn iterations(&self) -> usize {
        self.summary.iterations
    }

    /// The converged cost.
    #[getter]
    fn cost(&self) -> f64 {
        self.summary.cost
    }

    /// Whether the solver met its stopping criterion.
    #[getter]
    fn converged(&self) -> bool {
        self.summary.converged
    }

    /// The solver's status (`Converged`, `MaxIterations`, …).
    #[getter]
    fn status(&self) -> &str {
        &self.summary.status
    }

    /// The stopping criterion's value at the end.
    #[getter]
    fn stop(&self) -> f64 {
        self.summary.stop
    }

    /// The swing foot at T, (x, z) in m.
    #[getter]
    fn foot_landing(&self) -> (f64, f64) {
        (self.summary.foot_landing[0], self.summary.foot_landing[1])
    }

    /// The largest |u| of the plan (N·m).
    #[getter]
    fn max_torque(&self) -> f64 {
        self.summary.max_torque
    }

    /// Running nodes N = T/dt of the problem (xs has N + 1 states).
    #[getter]
    fn nodes(&self) -> usize {
        self.summary.nodes
    }

    /// Wall time of the solve (ms).
    #[getter]
    fn solve_ms(&self) -> f64 {
        self.summary.solve_ms
    }

    /// The cost's terms, as `biped ocp --json`'s `cost_terms`.
    #[getter]
    fn cost_terms(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.cost_terms)
    }

    /// The problem's parameters, as `biped ocp --json`'s `params`.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.params)
    }

    /// The iterations' records, as `biped ocp --json`'s `records`: `iter`, `cost`, `stop`,
    /// `d1`, `d2`, `steplength`, `preg`, `gap`, `feasible`, `accepted` and the timings
    /// `calc_diff_us`, `backward_us`, `forward_us`.
    #[getter]
    fn records(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.records())
    }

    fn __repr__(&self) -> String {
        format!(
            "<biped.Ocp {}: {} iterations, cost {:.6}>",
            self.run.label, self.summary.iterations, self.summary.cost
        )
    }
}

//! `biped.ocp`: the report's optimal-control problem (§3.3, Table 2) solved with box-FDDP
//! from the stated guess (all x = x0, all u = 0), as `biped ocp` solves it.

use crate::error::value_error;
use crate::params::{finite, ilqr_params, path};
use biped_control::limits::MAX_OCP_NODES;
use biped_control::ocp::{
    find_report_row, ocp_settings, BipedOcp, CostConvention, OcpReport, ReferenceInterpolation,
    REPORT_ROW,
};
use biped_dynamics::DefaultModel as M;
use box_fddp::FddpSettings;
use nalgebra::Vector3;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The solved problem: the plan (xs, us), the feedback gains and the solve's summary.
#[pyclass(name = "Ocp", module = "biped", frozen)]
pub struct PyOcp {
    ocp: BipedOcp<M>,
    report: OcpReport,
    label: String,
}

/// Solves the problem of a Table 2 row or an iLQR parameters file (see the stub).
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, q0 = None, dq0 = None, alpha = None,
    step = None, horizon = None, dt = 1e-3, convention = "spec", reference = "intervals",
    crocoddyl_qp = false, max_iter = 100))]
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
    max_iter: i64,
) -> PyResult<PyOcp> {
    let (mut p, label) = match (row, params) {
        (Some(_), Some(_)) => {
            return Err(value_error(
                "the argument '--row <NAME>' cannot be used with '--params <FILE>'",
            ))
        }
        (_, Some(f)) => {
            let path = path(f)?;
            let ip = ilqr_params("--params", "biped.ocp(params=…)", &path)?;
            (ip.ocp(), path.display().to_string())
        }
        (r, None) => {
            let r = r.unwrap_or(REPORT_ROW);
            let ip = find_report_row(r).map_err(|e| value_error(format!("--row: {e}")))?;
            (ip.ocp(), r.to_string())
        }
    };
    let invalid = |flag: &str, v: &str, values: &str| {
        value_error(format!(
            "invalid value '{v}' for '{flag}' [possible values: {values}]"
        ))
    };
    p.convention = match convention {
        "spec" => CostConvention::Spec,
        "half" => CostConvention::CrocoddylHalf,
        c => return Err(invalid("--convention <CONVENTION>", c, "spec, half")),
    };
    p.interpolation = match reference {
        "intervals" => ReferenceInterpolation::OverIntervals,
        "nodes" => ReferenceInterpolation::OverRunningNodes,
        r => return Err(invalid("--reference <REFERENCE>", r, "intervals, nodes")),
    };
    let mut settings = if crocoddyl_qp {
        FddpSettings::default()
    } else {
        ocp_settings()
    };
    if let Some(q) = q0 {
        p.q0 = Vector3::from(crate::arrays::fixed::<3>(q, "--q0")?);
    }
    if let Some(d) = dq0 {
        p.dq0 = Vector3::from(crate::arrays::fixed::<3>(d, "--dq0")?);
    }
    if let Some(v) = alpha {
        p.alpha = finite("--alpha", v)?;
    }
    if let Some(v) = step {
        p.step = finite("--step", v)?;
    }
    if let Some(v) = horizon {
        if !(v.is_finite() && v > 0.0) {
            return Err(value_error(format!("--horizon: T = {v} must be positive")));
        }
        p.horizon = v;
    }
    if !(dt.is_finite() && dt > 0.0 && dt <= p.horizon) {
        return Err(value_error(format!(
            "--dt: {dt} must be positive and at most the horizon T = {} (--horizon)",
            p.horizon
        )));
    }
    p.dt = dt;
    if p.nodes() > MAX_OCP_NODES {
        return Err(value_error(format!(
            "--dt: T/dt = {} nodes, more than {MAX_OCP_NODES} (the solver holds about 4 KiB per \
             node); raise --dt or shorten --horizon",
            p.nodes()
        )));
    }
    if max_iter < 1 || max_iter > u32::MAX as i64 {
        return Err(value_error(format!(
            "invalid value '{max_iter}' for '--max-iter <MAX_ITER>': must be a whole number from 1 to {}, got {max_iter}",
            u32::MAX
        )));
    }
    settings.max_iter = max_iter as usize;
    let mut ocp =
        BipedOcp::<M>::with_settings(p, settings).map_err(|e| value_error(e.to_string()))?;
    let report = py.allow_threads(|| ocp.solve());
    Ok(PyOcp { ocp, report, label })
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
        &self.label
    }

    /// The states x₀ … x_N of the plan, `(N + 1, 6)`.
    #[getter]
    fn xs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let xs = self.ocp.xs();
        rows(py, xs.iter().copied(), xs.len(), &[6])
    }

    /// The controls u₀ … u_{N−1} of the plan, `(N, 2)`.
    #[getter]
    fn us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let us = self.ocp.us();
        rows(py, us.iter().copied(), us.len(), &[2])
    }

    /// The feedback gains of eq 40, u = u*ₜ + Kₜ(x − x*ₜ): `(N, 2, 6)`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let k = self.ocp.report_gains();
        rows(py, k.iter().copied(), k.len(), &[2, 6])
    }

    /// The swing foot (x, z) of every node of the plan, `(N + 1, 2)`.
    #[getter]
    fn foot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.ocp.xs().len();
        rows(py, (0..n).map(|t| self.ocp.foot(t)), n, &[2])
    }

    /// The swing-foot height reference z*ₜ of the running nodes, `(N,)`.
    #[getter]
    fn foot_reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.ocp.us().len();
        PyArray1::from_vec(py, (0..n).map(|t| self.ocp.foot_reference(t)).collect())
    }

    /// Iterations of the solve (as `biped ocp` counts them).
    #[getter]
    fn iterations(&self) -> usize {
        self.report.summary.iterations
    }

    /// The converged cost.
    #[getter]
    fn cost(&self) -> f64 {
        self.report.summary.cost
    }

    /// Whether the solver met its stopping criterion.
    #[getter]
    fn converged(&self) -> bool {
        self.report.summary.converged
    }

    /// The solver's status (`Converged`, `MaxIterations`, …).
    #[getter]
    fn status(&self) -> String {
        format!("{:?}", self.report.summary.status)
    }

    /// The stopping criterion's value at the end.
    #[getter]
    fn stop(&self) -> f64 {
        self.report.summary.stop
    }

    /// The swing foot at T, (x, z) in m.
    #[getter]
    fn foot_landing(&self) -> (f64, f64) {
        (self.report.foot_landing[0], self.report.foot_landing[1])
    }

    /// The largest |u| of the plan (N·m).
    #[getter]
    fn max_torque(&self) -> f64 {
        self.report.max_torque
    }

    /// Running nodes N = T/dt of the problem (xs has N + 1 states).
    #[getter]
    fn nodes(&self) -> usize {
        self.ocp.nodes()
    }

    /// Wall time of the solve (ms).
    #[getter]
    fn solve_ms(&self) -> f64 {
        self.report.solve_time.as_secs_f64() * 1e3
    }

    /// The cost's terms, as `biped ocp --json`'s `cost_terms`.
    #[getter]
    fn cost_terms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = self.ocp.cost_breakdown();
        let d = PyDict::new(py);
        d.set_item("foot_height", b.foot_height)?;
        d.set_item("torso", b.torso)?;
        d.set_item("control", b.control)?;
        d.set_item("terminal_step", b.terminal_step)?;
        d.set_item("terminal_height", b.terminal_height)?;
        d.set_item("terminal_torso", b.terminal_torso)?;
        Ok(d)
    }

    /// The problem's parameters, as `biped ocp --json`'s `params`.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.ocp.params();
        let d = PyDict::new(py);
        d.set_item("q0", p.q0.as_slice().to_vec())?;
        d.set_item("dq0", p.dq0.as_slice().to_vec())?;
        d.set_item("alpha", p.alpha)?;
        d.set_item("step", p.step)?;
        d.set_item("ground", p.ground)?;
        d.set_item("horizon", p.horizon)?;
        d.set_item("dt", p.dt)?;
        d.set_item("u_max", p.u_max)?;
        d.set_item("convention", p.convention.name())?;
        d.set_item("reference", p.interpolation.name())?;
        d.set_item("qp_th_grad", self.ocp.solver().settings().qp.th_grad)?;
        Ok(d)
    }

    /// The iterations' records, as `biped ocp --json`'s `records` without the timings:
    /// `iter`, `cost`, `stop`, `d1`, `d2`, `steplength`, `preg`, `gap`, `feasible`,
    /// `accepted`.
    #[getter]
    fn records<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for r in self.ocp.solver().records() {
            let d = PyDict::new(py);
            d.set_item("iter", r.iter)?;
            d.set_item("cost", r.cost)?;
            d.set_item("stop", r.stop)?;
            d.set_item("d1", r.d1)?;
            d.set_item("d2", r.d2)?;
            d.set_item("steplength", r.steplength)?;
            d.set_item("preg", r.preg)?;
            d.set_item("gap", r.gap_norm)?;
            d.set_item("feasible", r.was_feasible)?;
            d.set_item("accepted", r.accepted)?;
            l.append(d)?;
        }
        Ok(l)
    }

    fn __repr__(&self) -> String {
        format!(
            "<biped.Ocp {}: {} iterations, cost {:.6}>",
            self.label, self.report.summary.iterations, self.report.summary.cost
        )
    }
}

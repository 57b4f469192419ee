//! `biped.ilqr_walk`: the report's iLQR walking controller (§3.2–3.4, eq 40 on the plan of
//! §3.3) on the hybrid simulator, as `biped ilqr-walk` runs it, returning the walk, the plan
//! and the controller's counters; and the iLQR parameters (Table 2's rows, `robust-0.8`, the
//! limit-cycle presets, files) that `biped.mpc_walk` and `biped.cycle(ilqr=…)` share.

use crate::arrays::to_array;
use crate::error::{from_error, value_error};
use crate::params::{choice, ilqr_params, path, to_py};
use crate::walk::{PyWalk, Walked};
use biped_control::ocp::{OcpReport, ROBUST_ROW_NAME};
use biped_control::walking::{
    IlqrController, IlqrParams, IlqrStats, ImpactPolicy, KeptPlan, PlanInterpolation,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::State;
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use biped_sim::{Walk, WalkConfig, Walker};
use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::time::Instant;

/// The limit cycles of `biped ilqr-tune` that the tool ships (`--row` name, file, text), as
/// `biped ilqr-walk` knows them.
pub const CYCLE_PRESETS: [(&str, &str, &str); 2] = [
    (
        "vel-0.877-cycle",
        "presets/ilqr-vel-0.877-cycle.toml",
        include_str!("../../presets/ilqr-vel-0.877-cycle.toml"),
    ),
    (
        "freq-1.7-cycle",
        "presets/ilqr-freq-1.7-cycle.toml",
        include_str!("../../presets/ilqr-freq-1.7-cycle.toml"),
    ),
];

/// The default row of `ilqr_walk` and `mpc_walk`.
pub const CYCLE_ROW: &str = "vel-0.877-cycle";

/// A report row (Table 2's or `robust-0.8`) or a limit-cycle preset given to `flag`.
pub fn row_params(flag: &str, name: &str) -> PyResult<IlqrParams> {
    if let Some((_, file, text)) = CYCLE_PRESETS.iter().find(|p| p.0 == name) {
        return IlqrParams::from_toml(text, std::path::Path::new(file))
            .map_err(|e| from_error(Some(flag), &e));
    }
    IlqrParams::row(name).map_err(|e| {
        value_error(format!(
            "{flag}: {e}, or a limit-cycle preset: {}",
            CYCLE_PRESETS.map(|p| p.0).join(", ")
        ))
    })
}

/// The iLQR parameters of `row` or `params` (a file) of `command` (`ilqr-walk`,
/// `mpc-walk`): the parameters, their label (row name or file stem) and whether it is a row.
pub fn source(
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    command: &str,
) -> PyResult<(IlqrParams, String, bool)> {
    match (row, params) {
        (Some(_), Some(_)) => Err(value_error(
            "the argument '--row <NAME>' cannot be used with '--params <FILE>'",
        )),
        (_, Some(f)) => {
            let path = path(f)?;
            let p = ilqr_params("--params", &format!("biped {command} --params"), &path)?;
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "params".into());
            Ok((p, stem, false))
        }
        (r, None) => {
            let name = r.unwrap_or(CYCLE_ROW);
            Ok((row_params("--row", name)?, name.to_string(), true))
        }
    }
}

/// What the label of an iLQR walk names: `preset`, `report §3.5.1 row`, `Table 2 row` or
/// `parameters file`.
pub fn kind(label: &str, is_row: bool) -> &'static str {
    if !is_row {
        "parameters file"
    } else if CYCLE_PRESETS.iter().any(|p| p.0 == label) {
        "preset"
    } else if label == ROBUST_ROW_NAME {
        "report §3.5.1 row"
    } else {
        "Table 2 row"
    }
}

/// The plan's summary, as the tool's `--json` `plan`.
pub fn plan_json(plan: &OcpReport, horizon: f64) -> Value {
    json!({
        "iterations": plan.summary.iterations, "converged": plan.summary.converged,
        "cost": plan.summary.cost, "solve_ms": plan.solve_time.as_secs_f64() * 1e3,
        "foot_landing": [plan.foot_landing[0], plan.foot_landing[1]],
        "horizon": horizon,
    })
}

/// Impact times against the plan's `T`: mean, earliest and latest `duration − T` (s), and
/// the early steps (the tool's `impact_timing`).
pub fn impact_timing(walk: &Walk, horizon: f64) -> Value {
    let d: Vec<f64> = walk.steps.iter().map(|s| s.duration - horizon).collect();
    if d.is_empty() {
        return Value::Null;
    }
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let min = d.iter().copied().fold(f64::INFINITY, f64::min);
    let max = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    json!({"mean_s": mean, "earliest_s": min, "latest_s": max,
           "early_steps": d.iter().filter(|v| **v < 0.0).count()})
}

/// `‖x0 − x⁺ₖ‖₂` after every completed step (eq 45 per step).
pub fn residuals(p: &IlqrParams, walk: &Walk) -> Vec<f64> {
    let x0 = p.x0();
    walk.steps
        .iter()
        .map(|s| {
            (0..6)
                .map(|i| (x0[i] - s.x_plus[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

/// The iLQR controller's summary of a walk, shared by `IlqrWalk` and `MpcWalk`: the label,
/// the plan's summary, the impact timing and the cycle residuals.
pub struct Summary {
    /// The row's name or the file's stem.
    pub label: String,
    /// Whether `label` is a row (or preset).
    pub is_row: bool,
    /// The tool's `plan`.
    pub plan: Value,
    /// The tool's `impact_timing`.
    pub impact_timing: Value,
    /// The tool's `cycle_residuals`.
    pub residuals: Vec<f64>,
}

impl Summary {
    /// The summary of `walk` of `params` planned as `plan` says.
    pub fn of(
        label: String,
        is_row: bool,
        params: &IlqrParams,
        plan: &OcpReport,
        walk: &Walk,
    ) -> Self {
        Summary {
            label,
            is_row,
            plan: plan_json(plan, params.horizon),
            impact_timing: impact_timing(walk, params.horizon),
            residuals: residuals(params, walk),
        }
    }
}

/// Rows of `R × C` matrices as a `(count, shape…)` array.
pub fn rows<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    ms: &[nalgebra::SMatrix<f64, R, C>],
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut v = Vec::with_capacity(ms.len() * R * C);
    for m in ms {
        for i in 0..R {
            for j in 0..C {
                v.push(m[(i, j)]);
            }
        }
    }
    to_array(py, v, Some(ms.len()), shape)
}

/// The result of `biped.ilqr_walk`: the walk (a `Walk`), the plan and its gains, the impact
/// policy and the controller's counters.
#[pyclass(name = "IlqrWalk", module = "biped", extends = PyWalk, frozen)]
pub struct PyIlqrWalk {
    summary: Summary,
    policy: ImpactPolicy,
    interpolation: PlanInterpolation,
    xs: Vec<biped_control::ocp::State>,
    us: Vec<biped_control::ocp::Control>,
    gains: Vec<biped_control::ocp::Gain>,
    plan_gains: Vec<biped_control::ocp::Gain>,
    periodic: Option<Value>,
    stats: IlqrStats,
    x_start: Option<[f64; 6]>,
}

/// The impact policy of `impact` (`--impact`) over the file's, else periodic.
fn policy(impact: Option<&str>, from_file: Option<ImpactPolicy>) -> PyResult<ImpactPolicy> {
    match impact {
        Some(s) => Ok(choice("--impact <IMPACT>", s, &ImpactPolicy::NAMES)?
            .parse()
            .expect("checked name")),
        None => Ok(from_file.unwrap_or_default()),
    }
}

/// The periodic gains' summary (`sweeps`, `predicted_spectral_radius`), or why there are none
/// (`error`); None unless the policy is periodic.
pub fn periodic_json(ctrl: &IlqrController<M>) -> Option<Value> {
    ctrl.periodic().map(|p| match p {
        Ok(g) => json!({
            "sweeps": g.sweeps,
            "predicted_spectral_radius": biped_control::poincare::spectral_radius(&g.monodromy),
        }),
        Err(e) => json!({"error": e.to_string()}),
    })
}

/// Walks with the report's iLQR controller (§3.2–3.4, eq 40) as `biped ilqr-walk` does.
///
/// `row`: a Table 2 row, `robust-0.8` or a preset of `ILQR_PRESETS` (default
/// `vel-0.877-cycle`), or `params`: an iLQR parameters file. `impact`: `periodic`, `hold` or
/// `replan` (default: the file's, else periodic); `interpolation`: `phase`, `linear` or `zoh`;
/// `steps`, `integrator`, `dt`, `rtol`, `atol`, `hip_force`, `hip_force_ramp`, `sample_dt` as
/// for `walk`;
/// `x_start` starts there with the plan solved from x0. Returns an `IlqrWalk`.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, steps = None, impact = None,
    interpolation = None, integrator = None, dt = None, rtol = None, atol = None,
    x_start = None, hip_force = 0.0, hip_force_ramp = 0.0, sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn ilqr_walk(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    impact: Option<&str>,
    interpolation: Option<&str>,
    integrator: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    x_start: Option<&Bound<'_, PyAny>>,
    hip_force: f64,
    hip_force_ramp: f64,
    sample_dt: Option<f64>,
) -> PyResult<Py<PyIlqrWalk>> {
    if let Some(i) = interpolation {
        choice(
            "--interpolation <INTERPOLATION>",
            i,
            &PlanInterpolation::NAMES,
        )?;
    }
    if let Some(s) = impact {
        choice("--impact <IMPACT>", s, &ImpactPolicy::NAMES)?;
    }
    let x_start = x_start
        .map(|x| crate::arrays::fixed::<6>(x, "--x-start"))
        .transpose()?;
    let (mut p, label, is_row) = source(row, params, "ilqr-walk")?;
    if let Some(i) = interpolation {
        p.interpolation = Some(
            i.parse()
                .map_err(|e| value_error(format!("--interpolation: {e}")))?,
        );
    }
    let steps = crate::params::steps(steps, p.steps)?;
    let integrator = crate::params::integrator(integrator, dt, rtol, atol, None)?;
    let mut cfg = WalkConfig {
        steps,
        integrator,
        ..WalkConfig::default()
    };
    crate::walk::output(&mut cfg, hip_force, hip_force_ramp, sample_dt)?;
    let policy = policy(impact, p.impact)?;
    let mut ctrl = IlqrController::<M>::new(&p, policy)
        .map_err(|e| value_error(format!("iLQR parameters: {e}")))?;
    let plan = *ctrl.plan_report();
    let ocp = ctrl.ocp();
    let (xs, us, plan_gains) = (ocp.xs().to_vec(), ocp.us().to_vec(), ocp.report_gains());
    let gains = match ctrl.periodic() {
        Some(Ok(g)) => g.gains.iter().map(|k| -k).collect(),
        _ => plan_gains.clone(),
    };
    let periodic = periodic_json(&ctrl);
    let walker = Walker::<M>::new(cfg).map_err(|e| from_error(None, &e))?;
    let x0 = p.x0();
    let (walk, wall) = py.allow_threads(|| {
        let start = Instant::now();
        let walk = match &x_start {
            Some(x) => walker.run(
                &State::from_column_slice(x),
                &mut KeptPlan {
                    inner: &mut ctrl,
                    x0,
                },
            ),
            None => walker.run(&x0, &mut ctrl),
        };
        (walk, start.elapsed().as_secs_f64())
    });
    let stats = *ctrl.stats();
    let summary = Summary::of(label, is_row, &p, &plan, &walk);
    let mut saved = p.clone();
    saved.steps = Some(steps);
    saved.impact = Some(policy);
    saved.interpolation = Some(p.interpolation.unwrap_or_default());
    let base = PyWalk::new(walk, cfg, Walked::Ilqr(saved), wall);
    let result = PyIlqrWalk {
        summary,
        policy,
        interpolation: p.interpolation.unwrap_or_default(),
        xs,
        us,
        gains,
        plan_gains,
        periodic,
        stats,
        x_start,
    };
    Py::new(py, PyClassInitializer::from(base).add_subclass(result))
}

#[pymethods]
impl PyIlqrWalk {
    /// The row's (or preset's) name, None for a parameters file.
    #[getter]
    fn row(&self) -> Option<&str> {
        self.summary.is_row.then_some(self.summary.label.as_str())
    }

    /// The parameters file's stem, None for a row.
    #[getter]
    fn params_file(&self) -> Option<&str> {
        (!self.summary.is_row).then_some(self.summary.label.as_str())
    }

    /// What happened at the impacts: `periodic`, `hold` or `replan`.
    #[getter]
    fn impact_policy(&self) -> &'static str {
        self.policy.name()
    }

    /// How the plan was read: `phase`, `linear` or `zoh`.
    #[getter]
    fn interpolation(&self) -> &'static str {
        self.interpolation.name()
    }

    /// The plan's solve, as `biped ilqr-walk --json`'s `plan`: `iterations`, `converged`,
    /// `cost`, `solve_ms`, `foot_landing`, `horizon`.
    #[getter]
    fn plan(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.plan)
    }

    /// The states x*₀ … x*_N of the plan solved from x0, `(N + 1, 6)`.
    #[getter]
    fn xs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.xs, &[6])
    }

    /// The controls u*₀ … u*_{N−1} of the plan, `(N, 2)`.
    #[getter]
    fn us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.us, &[2])
    }

    /// The gains the controller played in eq 40, u = u*ₜ + Kₜ(x − x*ₜ), `(N, 2, 6)`: the
    /// periodic ones with `impact="periodic"` (when their Riccati recursion settled), else
    /// the plan's.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.gains, &[2, 6])
    }

    /// The plan's own (finite-horizon) gains Kₜ of eq 40, `(N, 2, 6)`, as `biped.ocp`'s.
    #[getter]
    fn plan_gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.plan_gains, &[2, 6])
    }

    /// With `impact="periodic"`: `sweeps` of the periodic Riccati recursion and the
    /// `predicted_spectral_radius` of the plan's discrete model, or the `error` that made the
    /// controller play the plan's gains; None for the other policies.
    #[getter]
    fn periodic_gains(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.periodic)
    }

    /// The controller's counters, as `biped ilqr-walk --json`'s `ilqr`: `replans`,
    /// `replans_not_converged`, `replans_failed`, `replan_iterations`, `replan_seconds`.
    #[getter]
    fn ilqr(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.stats)
    }

    /// Impact times against the plan's T (`mean_s`, `earliest_s`, `latest_s`,
    /// `early_steps`); None without a step.
    #[getter]
    fn impact_timing(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.impact_timing)
    }

    /// ‖x0 − x⁺ₖ‖ after every step (eq 45 per step), `(steps,)`.
    #[getter]
    fn cycle_residuals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.summary.residuals)
    }

    /// The start state given as `x_start`, or None (the parameters' x0).
    #[getter]
    fn x_start<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.x_start.map(|x| PyArray1::from_slice(py, &x))
    }

    fn __repr__(slf: &Bound<'_, Self>) -> String {
        let me = slf.get();
        format!(
            "<biped.IlqrWalk {} {} ({} impacts): {}>",
            kind(&me.summary.label, me.summary.is_row),
            me.summary.label,
            me.policy,
            slf.as_super().get().outcome_text()
        )
    }
}

//! `biped.cycle`: a standard-controller gait as a periodic orbit on the Poincaré section just
//! after impact (`biped cycle --row|--params`): the fixed point of the step map, its Floquet
//! multipliers, the gait sensitivity norm and a basin estimate (`biped_control::poincare`).

use crate::error::{from_error, value_error};
use crate::params::{choice, ilqr_params, path, standard_params, to_py};
use biped_app::Field;
use biped_control::poincare::{
    analyse_after_warmup, basin, basin_directions, Basin, BasinSettings, Cycle, CycleSettings,
    NewtonSettings, StepMap, WalkerMap, WarmAnalysis, ANALYSIS_ATOL, ANALYSIS_RTOL,
};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan};
use biped_dynamics::{with_model, DefaultModel, Model};
use biped_sim::{Integrator, WalkConfig, WalkParams};
use nalgebra::Vector6;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;

/// The analysis of a gait's step map.
#[pyclass(name = "Cycle", module = "biped", frozen)]
pub struct PyCycle {
    start: Vector6<f64>,
    cycle: Option<Cycle>,
    failure: Option<String>,
    basin: Option<(Basin, BasinSettings)>,
    seconds: f64,
    ilqr: Option<IlqrCycle>,
}

/// What the analysis of the iLQR controller adds.
struct IlqrCycle {
    policy: ImpactPolicy,
    plan: Value,
    periodic: Option<Value>,
    params: IlqrParams,
}

/// `whole_in(min, max)` of a flag, with clap's message.
fn whole_in(flag: &str, v: i64, min: i64, max: i64) -> PyResult<usize> {
    if v < min || v > max {
        return Err(value_error(format!(
            "invalid value '{v}' for '{flag} <N>': must be a whole number from {min} to {max}, got {v}"
        )));
    }
    Ok(v as usize)
}

/// What is analysed: a standard-controller gait or the iLQR controller's.
enum Source {
    Standard(WalkParams, &'static str),
    Ilqr(IlqrParams),
}

/// The standard controller of `row` or `params`.
fn standard(row: Option<&str>, params: Option<&Bound<'_, PyAny>>) -> PyResult<Source> {
    if let Some(f) = params {
        let path = path(f)?;
        let p = standard_params("--params", "biped cycle --params", &path)?;
        let model = match &p.model {
            None => DefaultModel::NAME,
            Some(name) => match biped_dynamics::MODELS.iter().find(|m| *m == name) {
                Some(m) => *m,
                None => {
                    return Err(value_error(format!(
                        "--params: parameters file {}: key `model`: `{name}` is not a \
                         generated model ({})",
                        path.display(),
                        biped_dynamics::MODELS.join(", ")
                    )))
                }
            },
        };
        return Ok(Source::Standard(p, model));
    }
    let name = row.unwrap_or(biped_sim::params::DEFAULT_ROW);
    let Some(r) = biped_sim::row(name) else {
        return Err(value_error(format!(
            "--row: unknown row `{name}`; the rows of Table 1 are {} (iLQR rows and \
             presets: --ilqr)",
            biped_sim::params::row_names().join(", ")
        )));
    };
    Ok(Source::Standard(r.params(), DefaultModel::NAME))
}

/// The iLQR controller of `--ilqr`: a parameters file (a path, or a string naming an
/// existing file or ending in `.toml`), else a row or preset.
fn ilqr(arg: &Bound<'_, PyAny>) -> PyResult<Source> {
    let text = arg.extract::<String>().ok();
    let p = match text {
        Some(name) if !(Path::new(&name).exists() || name.ends_with(".toml")) => {
            biped_app::catalogue::ilqr_row(Field::Row, &name).map_err(|e| {
                value_error(e.render(|f| if f == Field::Row { "--ilqr" } else { f.flag() }))
            })?
        }
        _ => ilqr_params("--ilqr", "biped cycle --ilqr", &path(arg)?)?,
    };
    Ok(Source::Ilqr(p))
}

/// Analyses a gait as `biped cycle` does: the fixed point of the step map, its Floquet
/// multipliers (finite differences and analytic), the gait sensitivity norm and a basin
/// estimate.
///
/// The standard controller of `row` (Table 1) or `params` (a file), or the iLQR controller of
/// `ilqr` (a file, a Table 2 row, `robust-0.8` or a preset) with the gains `impact`
/// (`periodic` or `hold`) along its kept plan.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, ilqr = None, impact = None, warmup = 0,
    newton_iterations = 30, basin_iterations = 12, basin_random = 8, basin_steps = 30,
    seed = 1, rtol = None, atol = None))]
pub fn cycle(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    ilqr: Option<&Bound<'_, PyAny>>,
    impact: Option<&str>,
    warmup: i64,
    newton_iterations: i64,
    basin_iterations: i64,
    basin_random: i64,
    basin_steps: i64,
    seed: i64,
    rtol: Option<f64>,
    atol: Option<f64>,
) -> PyResult<PyCycle> {
    let conflict =
        |a: &str, b: &str| value_error(format!("the argument '{a}' cannot be used with '{b}'"));
    match (row.is_some(), params.is_some(), ilqr.is_some()) {
        (true, true, _) => return Err(conflict("--row <NAME>", "--params <FILE>")),
        (true, _, true) => return Err(conflict("--row <NAME>", "--ilqr <FILE|NAME>")),
        (_, true, true) => return Err(conflict("--params <FILE>", "--ilqr <FILE|NAME>")),
        _ => {}
    }
    if let Some(i) = impact {
        choice("--impact <IMPACT>", i, &["periodic", "hold"])?;
        if ilqr.is_none() {
            return Err(value_error(
                "the following required arguments were not provided:\n  --ilqr <FILE|NAME>",
            ));
        }
    }
    let src = match ilqr {
        Some(arg) => self::ilqr(arg)?,
        None => standard(row, params)?,
    };
    let rtol = rtol.unwrap_or(ANALYSIS_RTOL);
    let atol = atol.unwrap_or(ANALYSIS_ATOL);
    if !(rtol.is_finite() && rtol > 0.0) {
        return Err(value_error(format!(
            "--rtol: must be a finite number > 0, got {rtol}"
        )));
    }
    if !(atol.is_finite() && atol >= 0.0) {
        return Err(value_error(format!(
            "--atol: must be a finite number >= 0, got {atol}"
        )));
    }
    let integrator = Integrator::Dopri { rtol, atol };
    integrator.validate().map_err(|e| from_error(None, &e))?;
    let warmup = whole_in("--warmup", warmup, 0, 1000)?;
    let settings = CycleSettings {
        newton: NewtonSettings {
            max_iterations: whole_in("--newton-iterations", newton_iterations, 1, 1000)?,
            ..NewtonSettings::default()
        },
        ..CycleSettings::default()
    };
    let iterations = whole_in("--basin-iterations", basin_iterations, 0, 60)?;
    let random = whole_in("--basin-random", basin_random, 0, 1000)?;
    let steps = whole_in("--basin-steps", basin_steps, 1, 10000)?;
    if seed < 0 {
        return Err(value_error(format!(
            "invalid value '{seed}' for '--seed <S>': must be a whole number >= 0, got {seed}"
        )));
    }
    let basin_settings = (iterations > 0).then(|| BasinSettings {
        steps,
        iterations,
        random_directions: random,
        seed: seed as u64,
        ..BasinSettings::default()
    });
    let cfg = WalkConfig {
        integrator,
        ..WalkConfig::default()
    };
    let (x0, ilqr) = match src {
        Source::Standard(p, model) => {
            let x0 = p.x0();
            let controller = p.controller;
            let c = with_model!(model, M => {
                let map = WalkerMap::<M, _>::new(cfg, controller.build())
                    .map_err(|e| from_error(None, &e))?;
                py.allow_threads(|| run(map, &x0, warmup, &settings, basin_settings))
            })
            .expect("resolved model");
            return Ok(c);
        }
        Source::Ilqr(p) => (p.x0(), p),
    };
    let policy = match (impact, ilqr.impact) {
        (Some(name), _) => name.parse().expect("checked name"),
        (None, Some(ImpactPolicy::Hold)) => ImpactPolicy::Hold,
        _ => ImpactPolicy::Periodic,
    };
    let ctrl = IlqrController::<DefaultModel>::new(&ilqr, policy)
        .map_err(|e| value_error(format!("--ilqr: iLQR parameters: {e}")))?;
    let periodic = crate::ilqr::periodic_json(&ctrl);
    let plan = ctrl.plan_report();
    let plan = json!({
        "iterations": plan.summary.iterations, "converged": plan.summary.converged,
        "cost": plan.summary.cost,
    });
    let map = WalkerMap::<DefaultModel, _>::new(cfg, KeptPlan { inner: ctrl, x0 })
        .map_err(|e| from_error(None, &e))?;
    let c = py.allow_threads(|| run(map, &x0, warmup, &settings, basin_settings));
    Ok(PyCycle {
        ilqr: Some(IlqrCycle {
            policy,
            plan,
            periodic,
            params: ilqr,
        }),
        ..c
    })
}

/// `analyse_map` of `biped cycle`: warm-up, Newton, linearisation, basin.
fn run<S: StepMap>(
    mut map: S,
    x0: &Vector6<f64>,
    warmup: usize,
    settings: &CycleSettings,
    basin_settings: Option<BasinSettings>,
) -> PyCycle {
    let t0 = Instant::now();
    let WarmAnalysis {
        start,
        cycle,
        failure,
    } = analyse_after_warmup(&mut map, x0, warmup, settings);
    let analysed = cycle.as_ref().filter(|c| c.failure.is_none());
    let basin = match (analysed, basin_settings) {
        (Some(c), Some(b)) => {
            let a = &c.linearisation.as_ref().expect("analysed").a;
            let directions = basin_directions(a, &b);
            Some((basin(&mut map, &c.newton.x, directions, &b, |_| {}), b))
        }
        _ => None,
    };
    PyCycle {
        start,
        cycle,
        failure,
        basin,
        seconds: t0.elapsed().as_secs_f64(),
        ilqr: None,
    }
}

fn matrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut v = Vec::with_capacity(R * C);
    for i in 0..R {
        for j in 0..C {
            v.push(m[(i, j)]);
        }
    }
    crate::arrays::to_array(py, v, None, &[R, C])
}

/// Multipliers as a complex array.
fn complex(py: Python<'_>, ms: &[biped_control::poincare::Multiplier]) -> PyObject {
    let v: Vec<numpy::Complex64> = ms
        .iter()
        .map(|m| numpy::Complex64::new(m.re, m.im))
        .collect();
    PyArray1::from_vec(py, v).into_any().unbind()
}

impl PyCycle {
    fn analysed(&self) -> Option<&Cycle> {
        self.cycle.as_ref().filter(|c| c.failure.is_none())
    }
}

#[pymethods]
impl PyCycle {
    /// Whether Newton's method converged and the fixed point was analysed.
    #[getter]
    fn converged(&self) -> bool {
        self.analysed().is_some()
    }

    /// Why the analysis stopped short, or None.
    #[getter]
    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }

    /// Where Newton's method started (x0, or the state after the warm-up), `(6,)`.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.start.as_slice())
    }

    /// The fixed point x* = P(x*), `(6,)`; None without convergence.
    #[getter]
    fn fixed_point<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.analysed()
            .map(|c| PyArray1::from_slice(py, c.newton.x.as_slice()))
    }

    /// Newton's last (best) iterate, `(6,)`; None when the first step failed.
    #[getter]
    fn best_iterate<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.cycle
            .as_ref()
            .map(|c| PyArray1::from_slice(py, c.newton.x.as_slice()))
    }

    /// ‖P(x) − x‖ at the best iterate.
    #[getter]
    fn residual(&self) -> Option<f64> {
        self.cycle.as_ref().map(|c| c.newton.residual)
    }

    /// ‖P(x) − x‖ at the start.
    #[getter]
    fn start_residual(&self) -> Option<f64> {
        self.cycle.as_ref().map(|c| c.newton.start_residual)
    }

    /// Newton steps taken.
    #[getter]
    fn newton_iterations(&self) -> Option<usize> {
        self.cycle.as_ref().map(|c| c.newton.iterations)
    }

    /// Why Newton's method stopped.
    #[getter]
    fn newton_stop(&self) -> Option<String> {
        self.cycle.as_ref().map(|c| c.newton.stop.to_string())
    }

    /// The gait at x*: `velocity`, `step_length`, `step_time`, `frequency`.
    #[getter]
    fn gait(&self, py: Python<'_>) -> PyResult<PyObject> {
        match self.analysed().and_then(|c| c.gait) {
            Some(g) => to_py(py, &g),
            None => Ok(py.None()),
        }
    }

    /// The Floquet multipliers (eigenvalues of the finite-difference ∂P/∂x at x*), largest
    /// modulus first, as a complex array `(6,)`.
    #[getter]
    fn multipliers(&self, py: Python<'_>) -> PyResult<PyObject> {
        let Some(c) = self.analysed() else {
            return Ok(py.None());
        };
        Ok(complex(py, &c.multipliers))
    }

    /// Their largest modulus (finite differences).
    #[getter]
    fn spectral_radius_fd(&self) -> Option<f64> {
        self.analysed().and_then(|c| c.spectral_radius_fd)
    }

    /// The eigenvalues of the analytic ∂P/∂x at x* (variational equations and saltation
    /// matrix), largest modulus first, as a complex array `(6,)`; None without it.
    #[getter]
    fn multipliers_analytic(&self, py: Python<'_>) -> PyResult<PyObject> {
        match self.analysed() {
            Some(c) if c.linearisation_analytic.is_some() => {
                Ok(complex(py, &c.multipliers_analytic))
            }
            _ => Ok(py.None()),
        }
    }

    /// Their largest modulus: the spectral radius ρ from the analytic Jacobian.
    #[getter]
    fn spectral_radius(&self) -> Option<f64> {
        self.analysed().and_then(|c| c.spectral_radius)
    }

    /// The analytic ∂P/∂x at x*, `(6, 6)`.
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.analysed()
            .and_then(|c| c.linearisation_analytic.as_ref())
            .map(|l| matrix(py, &l.a))
            .transpose()
    }

    /// The analytic ∂(step length, step time)/∂x⁺ at x*, `(2, 6)`.
    #[getter]
    fn indicator_jacobian<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.analysed()
            .and_then(|c| c.linearisation_analytic.as_ref())
            .map(|l| matrix(py, &l.c))
            .transpose()
    }

    /// The controller analysed: `standard` or `ilqr`.
    #[getter]
    fn controller(&self) -> &'static str {
        if self.ilqr.is_some() {
            "ilqr"
        } else {
            "standard"
        }
    }

    /// With `ilqr`, the gains played along the kept plan: `periodic` or `hold`; else None.
    #[getter]
    fn impact_policy(&self) -> Option<&'static str> {
        self.ilqr.as_ref().map(|i| i.policy.name())
    }

    /// With `ilqr`, the plan's solve (`iterations`, `converged`, `cost`); else None.
    #[getter]
    fn plan(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.ilqr.as_ref().map(|i| &i.plan))
    }

    /// With `ilqr` and `impact="periodic"`: `sweeps` of the periodic Riccati recursion and
    /// the `predicted_spectral_radius` of the plan's discrete model, or the `error` that made
    /// the controller play the plan's own gains; else None.
    #[getter]
    fn periodic_gains(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.ilqr.as_ref().and_then(|i| i.periodic.as_ref()))
    }

    /// With `ilqr`, its parameters (q0, dq0, alpha, step, horizon, …) as a dict; else None.
    #[getter]
    fn ilqr_params(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.ilqr.as_ref().map(|i| &i.params))
    }

    /// ρ < 1 (of the finite-difference multipliers).
    #[getter]
    fn stable(&self) -> Option<bool> {
        self.spectral_radius_fd().map(|r| r < 1.0)
    }

    /// ∂P/∂x at x* by central differences, `(6, 6)`.
    #[getter]
    fn jacobian_fd<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.analysed()
            .and_then(|c| c.linearisation.as_ref())
            .map(|l| matrix(py, &l.a))
            .transpose()
    }

    /// ∂(step length, step time)/∂x⁺ at x*, `(2, 6)`.
    #[getter]
    fn indicator_jacobian_fd<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.analysed()
            .and_then(|c| c.linearisation.as_ref())
            .map(|l| matrix(py, &l.c))
            .transpose()
    }

    /// The gait sensitivity norm (None when the cycle is unstable).
    #[getter]
    fn gait_sensitivity_norm(&self) -> Option<f64> {
        self.analysed()
            .and_then(|c| c.gait_sensitivity)
            .map(|g| g.norm)
    }

    /// The basin estimate, as `biped cycle --json`'s `basin`.
    #[getter]
    fn basin(&self, py: Python<'_>) -> PyResult<PyObject> {
        let Some((b, s)) = &self.basin else {
            return Ok(py.None());
        };
        let d = PyDict::new(py);
        d.set_item("steps", s.steps)?;
        d.set_item("tolerance", s.tolerance)?;
        d.set_item("range", (s.min_size, s.max_size))?;
        d.set_item("bisection_iterations", s.iterations)?;
        d.set_item("random_directions", s.random_directions)?;
        d.set_item("seed", s.seed)?;
        d.set_item("smallest", b.smallest)?;
        d.set_item("walks", b.walks)?;
        d.set_item("directions", to_py(py, &b.directions)?)?;
        Ok(d.into_any().unbind())
    }

    /// Wall time of the analysis (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    fn __repr__(&self) -> String {
        match self.analysed() {
            Some(c) => format!(
                "<biped.Cycle fixed point, spectral radius {:.4}>",
                c.spectral_radius_fd.unwrap_or(f64::NAN)
            ),
            None => format!(
                "<biped.Cycle no fixed point: {}>",
                self.failure.as_deref().unwrap_or("unknown")
            ),
        }
    }
}

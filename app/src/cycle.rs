//! `biped cycle`: a gait as a periodic orbit on the Poincaré section just after impact — the
//! fixed point of the step map by Newton's method, the Floquet multipliers and spectral
//! radius of its finite-difference Jacobian and of its analytic one (variational equations
//! and saltation matrix), the gait sensitivity norm and a basin estimate, for the standard
//! controller (Table 1 rows, parameters files) and the iLQR controller (plan solved once from
//! the parameters' x0 and kept).

use crate::catalogue::{ilqr_row, IlqrSource};
use crate::error::{AppError, RequestError};
use crate::field::Field;
use crate::plant::PlantRequest;
use crate::walk::{stem, table_1_row, Source};
use biped_control::ocp::OcpReport;
use biped_control::poincare::{
    analyse_after_warmup, basin, basin_directions, basin_walks_bound, spectral_radius, Basin,
    BasinSettings, Cycle, CycleSettings, Gait, Multiplier, NewtonSettings, StepMap, WalkerMap,
    WarmAnalysis, ANALYSIS_ATOL, ANALYSIS_RTOL,
};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan};
use biped_dynamics::{with_model, DefaultModel, Model};
use biped_sim::params::DEFAULT_ROW;
use biped_sim::{Integrator, WalkConfig, WalkParams};
use nalgebra::{SMatrix, Vector6};
use serde::{Serialize, Serializer};
use std::path::Path;
use std::time::Instant;

/// What a cycle analysis analyses.
#[derive(Debug, Clone, PartialEq)]
pub enum CycleSource {
    /// The standard controller: a Table 1 row, a parameters file, or parameters in hand.
    Standard(Source),
    /// The iLQR controller: a report row or preset, a parameters file, or parameters in
    /// hand; its plan is solved once from the parameters' x0 and kept at every step.
    Ilqr(IlqrSource),
}

/// Default of [`CycleRequest::warmup`].
pub const DEFAULT_WARMUP: u64 = 0;
/// Default of [`CycleRequest::newton_iterations`].
pub const DEFAULT_NEWTON_ITERATIONS: u64 = 30;
/// Default of [`CycleRequest::basin_iterations`].
pub const DEFAULT_BASIN_ITERATIONS: u64 = 12;
/// Default of [`CycleRequest::basin_random`].
pub const DEFAULT_BASIN_RANDOM: u64 = 8;
/// Default of [`CycleRequest::basin_steps`].
pub const DEFAULT_BASIN_STEPS: u64 = 30;
/// Default of [`CycleRequest::seed`].
pub const DEFAULT_SEED: u64 = 1;

/// The whole-number fields and their ranges (inclusive).
pub const RANGES: [(Field, u64, u64); 5] = [
    (Field::Warmup, 0, 1000),
    (Field::NewtonIterations, 1, 1000),
    (Field::BasinIterations, 0, 60),
    (Field::BasinRandom, 0, 1000),
    (Field::BasinSteps, 1, 10000),
];

/// The range of the whole-number field `field` ([`RANGES`]).
pub fn range(field: Field) -> (u64, u64) {
    RANGES
        .iter()
        .find(|r| r.0 == field)
        .map(|r| (r.1, r.2))
        .expect("a whole-number field of the cycle request")
}

/// A cycle analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRequest {
    /// The controller and its parameters [default: Table 1's `velocity-0.9`].
    pub source: Option<CycleSource>,
    /// With the iLQR controller, the gains played along the kept plan: periodic or hold
    /// [default: the file's policy; periodic for replan, which is not a fixed controller].
    pub impact: Option<ImpactPolicy>,
    /// Steps walked from x0 before Newton's method starts at the post-impact state.
    pub warmup: i64,
    /// Newton iterations at most.
    pub newton_iterations: i64,
    /// Bisection iterations per direction of the basin estimate (0: no basin estimate).
    pub basin_iterations: i64,
    /// Random directions of the basin estimate, besides the real eigenvectors.
    pub basin_random: i64,
    /// Steps within which a perturbed walk has to return.
    pub basin_steps: i64,
    /// Seed of the random directions.
    pub seed: u64,
    /// dopri's relative tolerance [default: [`ANALYSIS_RTOL`]].
    pub rtol: Option<f64>,
    /// dopri's absolute tolerance [default: [`ANALYSIS_ATOL`]].
    pub atol: Option<f64>,
}

impl Default for CycleRequest {
    fn default() -> Self {
        CycleRequest {
            source: None,
            impact: None,
            warmup: DEFAULT_WARMUP as i64,
            newton_iterations: DEFAULT_NEWTON_ITERATIONS as i64,
            basin_iterations: DEFAULT_BASIN_ITERATIONS as i64,
            basin_random: DEFAULT_BASIN_RANDOM as i64,
            basin_steps: DEFAULT_BASIN_STEPS as i64,
            seed: DEFAULT_SEED,
            rtol: None,
            atol: None,
        }
    }
}

/// The controller of a prepared analysis.
#[derive(Debug, Clone)]
pub enum CycleController {
    /// The standard controller.
    Standard {
        /// Its parameters.
        params: WalkParams,
        /// Whether they are a Table 1 row (not a file).
        is_row: bool,
        /// The generated model they walk on.
        model: &'static str,
    },
    /// The iLQR controller along its kept plan.
    Ilqr {
        /// Its parameters.
        params: IlqrParams,
        /// Whether they are a report row or preset (not a file).
        is_row: bool,
        /// The gains played along the plan.
        policy: ImpactPolicy,
    },
}

/// A cycle analysis's request, resolved and checked: what [`PreparedCycle::run`] analyses.
#[derive(Debug, Clone)]
pub struct PreparedCycle {
    /// The controller.
    pub controller: CycleController,
    /// The row's name or the file's stem.
    pub label: String,
    /// The step map's configuration (dopri).
    pub cfg: WalkConfig,
    /// Newton's method and the gait sensitivity norm.
    pub settings: CycleSettings,
    /// The basin estimate's settings; none without one.
    pub basin: Option<BasinSettings>,
    /// Warm-up steps.
    pub warmup: usize,
}

/// The periodic gains of the iLQR controller (`periodic_gains`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeriodicSummary {
    /// The spectral radius of the closed-loop transverse map as the plan's discrete model
    /// predicts it.
    pub predicted_spectral_radius: f64,
    /// Riccati sweeps until the value matrix settled.
    pub sweeps: usize,
}

/// What the analysis of the iLQR controller adds: its plan and gains.
#[derive(Debug, Clone)]
pub struct IlqrCycle {
    /// The plan's solve from x0.
    pub plan: OcpReport,
    /// With the periodic policy, its gains' summary, or why there are none (then the plan's
    /// own gains are played); `None` with hold.
    pub periodic: Option<Result<PeriodicSummary, String>>,
}

/// A cycle analysis that ran.
#[derive(Debug, Clone)]
pub struct CycleRun {
    /// What was analysed.
    pub prepared: PreparedCycle,
    /// The generated model of the step map.
    pub model: &'static str,
    /// The iLQR controller's plan and gains.
    pub ilqr: Option<IlqrCycle>,
    /// Where Newton's method started: x0, or the post-impact state after the warm-up.
    pub start: Vector6<f64>,
    /// Newton's method and the analysis at its result (`None` when a warm-up step or the
    /// step from the start failed).
    pub cycle: Option<Cycle>,
    /// The first failure: of a warm-up step, of the step from the start, or the analysis's.
    pub failure: Option<String>,
    /// The basin estimate.
    pub basin: Option<Basin>,
    /// Wall time of the analysis (s).
    pub seconds: f64,
}

/// A whole number of `field` within its [`range`].
fn whole(field: Field, v: i64) -> Result<usize, RequestError> {
    let (min, max) = range(field);
    if v < min as i64 || v > max as i64 {
        return Err(RequestError::new(
            field,
            format!("must be a whole number from {min} to {max}, got {v}"),
        ));
    }
    Ok(v as usize)
}

/// The generated model `name` of a standard controller's parameters (`file`, when they are
/// a file's, for the message).
fn params_model(name: Option<&str>, file: Option<&Path>) -> Result<&'static str, RequestError> {
    let Some(name) = name else {
        return Ok(DefaultModel::NAME);
    };
    match biped_dynamics::MODELS.iter().find(|m| **m == name) {
        Some(m) => Ok(m),
        None => Err(RequestError::new(
            Field::Params,
            format!(
                "{}key `model`: `{name}` is not a generated model ({})",
                file.map_or(String::new(), |f| format!(
                    "parameters file {}: ",
                    f.display()
                )),
                biped_dynamics::MODELS.join(", ")
            ),
        )),
    }
}

impl CycleRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Row,
        Field::Params,
        Field::Ilqr,
        Field::Impact,
        Field::Warmup,
        Field::NewtonIterations,
        Field::BasinIterations,
        Field::BasinRandom,
        Field::BasinSteps,
        Field::Seed,
        Field::Rtol,
        Field::Atol,
    ];

    /// Resolves the parameters and checks every field, in the order the tool always has.
    pub fn prepare(&self) -> Result<PreparedCycle, AppError> {
        let (controller, label) = match &self.source {
            Some(CycleSource::Ilqr(src)) => {
                let (params, label, is_row) = match src {
                    IlqrSource::File(path) => {
                        let params = biped_control::files::read_ilqr(path).map_err(|error| {
                            AppError::ParamsFile {
                                field: Field::Ilqr,
                                command: "biped cycle --ilqr",
                                error,
                            }
                        })?;
                        (params, stem(path), false)
                    }
                    IlqrSource::Row(name) => (ilqr_row(Field::Ilqr, name)?, name.clone(), true),
                    IlqrSource::Given(p, label) => ((**p).clone(), label.clone(), false),
                };
                let policy = match (self.impact, params.impact) {
                    (Some(ImpactPolicy::Replan), _) => {
                        return Err(replan_is_not_fixed().into());
                    }
                    (Some(i), _) => i,
                    (None, Some(ImpactPolicy::Hold)) => ImpactPolicy::Hold,
                    _ => ImpactPolicy::Periodic,
                };
                let controller = CycleController::Ilqr {
                    params,
                    is_row,
                    policy,
                };
                (controller, label)
            }
            standard => {
                if self.impact.is_some() {
                    return Err(RequestError::new(
                        Field::Impact,
                        "needs {ilqr}: the standard controller has no impact policy",
                    )
                    .into());
                }
                let (params, label, is_row, model) = match standard {
                    Some(CycleSource::Standard(Source::File(path))) => {
                        let params =
                            biped_control::files::read_standard(path).map_err(|error| {
                                AppError::ParamsFile {
                                    field: Field::Params,
                                    command: "biped cycle --params",
                                    error,
                                }
                            })?;
                        let model = params_model(params.model.as_deref(), Some(path))?;
                        (params, stem(path), false, model)
                    }
                    Some(CycleSource::Standard(Source::Given(p, label))) => {
                        let model = params_model(p.model.as_deref(), None)?;
                        ((**p).clone(), label.clone(), false, model)
                    }
                    Some(CycleSource::Standard(Source::Row(name))) => {
                        let r = standard_row(name)?;
                        (r.params(), r.name.to_string(), true, DefaultModel::NAME)
                    }
                    _ => {
                        let r = standard_row(DEFAULT_ROW)?;
                        (r.params(), r.name.to_string(), true, DefaultModel::NAME)
                    }
                };
                let controller = CycleController::Standard {
                    params,
                    is_row,
                    model,
                };
                (controller, label)
            }
        };
        let plant = PlantRequest {
            rtol: self.rtol,
            atol: self.atol,
            ..PlantRequest::default()
        };
        let integrator = plant.resolve(Some(Integrator::Dopri {
            rtol: ANALYSIS_RTOL,
            atol: ANALYSIS_ATOL,
        }))?;
        let warmup = whole(Field::Warmup, self.warmup)?;
        let settings = CycleSettings {
            newton: NewtonSettings {
                max_iterations: whole(Field::NewtonIterations, self.newton_iterations)?,
                ..NewtonSettings::default()
            },
            ..CycleSettings::default()
        };
        let iterations = whole(Field::BasinIterations, self.basin_iterations)?;
        let random_directions = whole(Field::BasinRandom, self.basin_random)?;
        let steps = whole(Field::BasinSteps, self.basin_steps)?;
        let basin = (iterations > 0).then(|| BasinSettings {
            steps,
            iterations,
            random_directions,
            seed: self.seed,
            ..BasinSettings::default()
        });
        let cfg = WalkConfig {
            integrator,
            ..WalkConfig::default()
        };
        cfg.validate()?;
        Ok(PreparedCycle {
            controller,
            label,
            cfg,
            settings,
            basin,
            warmup,
        })
    }

    /// Prepares and analyses.
    pub fn run(&self) -> Result<CycleRun, AppError> {
        self.prepare()?.run(&mut |_, _| {})
    }
}

/// The Table 1 row `name` of the standard controller, else an error naming the rows and where
/// the iLQR ones go.
fn standard_row(name: &str) -> Result<&'static biped_sim::params::Row, RequestError> {
    table_1_row(name).map_err(|mut e| {
        e.message.push_str(" (iLQR rows and presets: {ilqr})");
        e
    })
}

fn replan_is_not_fixed() -> RequestError {
    RequestError::new(
        Field::Impact,
        "`replan` is not a fixed controller: the step map needs the gains periodic or hold",
    )
}

/// The impact policy `name` of the cycle analysis: `periodic` or `hold`.
pub fn fixed_impact(name: &str) -> Result<ImpactPolicy, RequestError> {
    match name {
        "periodic" => Ok(ImpactPolicy::Periodic),
        "hold" => Ok(ImpactPolicy::Hold),
        "replan" => Err(replan_is_not_fixed()),
        _ => Err(RequestError::new(
            Field::Impact,
            format!("`{name}` is not a fixed controller's impact policy (periodic, hold)"),
        )),
    }
}

impl PreparedCycle {
    /// Solves the iLQR controller's plan (if any) and analyses the step map; `on_basin(walks,
    /// bound)` before the basin estimate's first walk and after every walk (`bound`: the
    /// walks it takes at most).
    pub fn run(self, on_basin: &mut dyn FnMut(usize, usize)) -> Result<CycleRun, AppError> {
        match &self.controller {
            CycleController::Standard { params, model, .. } => {
                let (x0, controller) = (params.x0(), params.controller.build());
                with_model!(*model, M => {
                    let map = WalkerMap::<M, _>::new(self.cfg, controller)?;
                    Ok(analyse(map, &x0, self, M::NAME, None, on_basin))
                })
                .expect("resolved model")
            }
            CycleController::Ilqr { params, policy, .. } => {
                let ctrl = IlqrController::<DefaultModel>::new(params, *policy)
                    .map_err(|e| RequestError::new(Field::Ilqr, format!("iLQR parameters: {e}")))?;
                let periodic = ctrl.periodic().map(|p| match p {
                    Ok(g) => Ok(PeriodicSummary {
                        predicted_spectral_radius: spectral_radius(&g.monodromy),
                        sweeps: g.sweeps,
                    }),
                    Err(e) => Err(e.to_string()),
                });
                let ilqr = IlqrCycle {
                    plan: *ctrl.plan_report(),
                    periodic,
                };
                let x0 = params.x0();
                let map =
                    WalkerMap::<DefaultModel, _>::new(self.cfg, KeptPlan { inner: ctrl, x0 })?;
                Ok(analyse(
                    map,
                    &x0,
                    self,
                    DefaultModel::NAME,
                    Some(ilqr),
                    on_basin,
                ))
            }
        }
    }
}

/// The analysis proper: warm-up, Newton, linearisation, basin.
fn analyse<S: StepMap>(
    mut map: S,
    x0: &Vector6<f64>,
    prepared: PreparedCycle,
    model: &'static str,
    ilqr: Option<IlqrCycle>,
    on_basin: &mut dyn FnMut(usize, usize),
) -> CycleRun {
    let start_time = Instant::now();
    let WarmAnalysis {
        start,
        cycle,
        failure,
    } = analyse_after_warmup(&mut map, x0, prepared.warmup, &prepared.settings);
    let analysed = cycle.as_ref().filter(|c| c.failure.is_none());
    let basin = match (analysed, &prepared.basin) {
        (Some(c), Some(b)) => {
            let a = &c.linearisation.as_ref().expect("analysed").a;
            let directions = basin_directions(a, b);
            let bound = basin_walks_bound(directions.len(), b);
            on_basin(0, bound);
            Some(basin(&mut map, &c.newton.x, directions, b, |n| {
                on_basin(n, bound)
            }))
        }
        _ => None,
    };
    CycleRun {
        prepared,
        model,
        ilqr,
        start,
        cycle,
        failure,
        basin,
        seconds: start_time.elapsed().as_secs_f64(),
    }
}

/// The basin estimate's settings and result (`basin`).
#[derive(Debug, Clone, Serialize)]
pub struct BasinReport {
    /// Bisection iterations per direction.
    pub bisection_iterations: usize,
    /// Per direction: its label, multiplier and unit vector, the size found and where it
    /// failed.
    #[serde(serialize_with = "sorted")]
    pub directions: Vec<biped_control::poincare::BasinSize>,
    /// Random directions besides the eigenvectors.
    pub random_directions: usize,
    /// Smallest and largest perturbation tried.
    pub range: [f64; 2],
    /// Seed of the random directions.
    pub seed: u64,
    /// The smallest size over the directions.
    pub smallest: f64,
    /// Steps within which a perturbed walk has to return.
    pub steps: usize,
    /// Returned: `‖x⁺ − x*‖₂` below this after `steps` steps.
    pub tolerance: f64,
    /// Walks run.
    pub walks: usize,
}

/// The definition and settings of the gait sensitivity norm (`gait_sensitivity`).
#[derive(Debug, Clone, Serialize)]
pub struct GaitSensitivityReport {
    /// What is summed.
    pub definition: &'static str,
    /// The indicators and their units.
    pub indicators: [&'static str; 2],
    /// The disturbance's standard deviations `σ` (rad, rad/s).
    pub sigma: [f64; 6],
    /// Terms summed (none when the cycle is not stable).
    pub terms: Option<usize>,
}

/// The iLQR plan's solve (`plan`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CyclePlan {
    /// Whether the solve converged.
    pub converged: bool,
    /// The plan's cost.
    pub cost: f64,
    /// Solver iterations.
    pub iterations: usize,
}

/// The parameters analysed (`params`), as their parameters file has them.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum CycleParams {
    /// The standard controller's.
    Standard(WalkParams),
    /// The iLQR controller's.
    Ilqr(IlqrParams),
}

/// The analysis as `biped cycle --json` prints it and writes `cycle.json`. Its keys are in
/// sorted order, as the tool has always printed them (the test
/// `report_keys_are_sorted` keeps them so).
#[derive(Debug, Clone, Serialize)]
pub struct CycleReport {
    /// The basin estimate; none without one (or without a fixed point).
    pub basin: Option<BasinReport>,
    /// Newton's last (best) iterate.
    pub best_iterate: Option<[f64; 6]>,
    /// `standard` or `ilqr`.
    pub controller: &'static str,
    /// Whether Newton's method converged and the fixed point was analysed.
    pub converged: bool,
    /// Why the analysis stopped short.
    pub failure: Option<String>,
    /// Relative finite-difference step of the Jacobians.
    pub fd_relative_step: f64,
    /// The fixed point `x* = P(x*)`.
    pub fixed_point: Option<[f64; 6]>,
    /// The gait's frequency at x* (Hz).
    pub frequency: Option<f64>,
    /// The gait sensitivity norm's definition and settings.
    pub gait_sensitivity: GaitSensitivityReport,
    /// The gait sensitivity norm (none when the cycle is not stable).
    pub gait_sensitivity_norm: Option<f64>,
    /// With the iLQR controller, the gains along the kept plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impact_policy: Option<ImpactPolicy>,
    /// The analytic `∂(step length, step time)/∂x⁺` at x*, by rows.
    pub indicator_jacobian: Option<Vec<Vec<f64>>>,
    /// The same by central differences.
    pub indicator_jacobian_fd: Option<Vec<Vec<f64>>>,
    /// The step map's integrator.
    #[serde(serialize_with = "sorted")]
    pub integrator: Integrator,
    /// The analytic `∂P/∂x` at x*, by rows.
    pub jacobian: Option<Vec<Vec<f64>>>,
    /// The same by central differences.
    pub jacobian_fd: Option<Vec<Vec<f64>>>,
    /// The generated model.
    pub model: &'static str,
    /// The Floquet multipliers (finite differences), largest modulus first.
    #[serde(serialize_with = "sorted")]
    pub multipliers: Option<Vec<Multiplier>>,
    /// The analytic Jacobian's eigenvalues, largest modulus first.
    #[serde(serialize_with = "sorted")]
    pub multipliers_analytic: Option<Vec<Multiplier>>,
    /// Newton steps taken.
    pub newton_iterations: Option<usize>,
    /// Why Newton's method stopped.
    pub newton_stop: Option<String>,
    /// The parameters analysed.
    #[serde(serialize_with = "sorted")]
    pub params: CycleParams,
    /// The file's stem, when the parameters are a file's.
    pub params_file: Option<String>,
    /// With the iLQR controller's periodic gains, their summary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub periodic_gains: Option<PeriodicSummary>,
    /// With the iLQR controller, the plan's solve.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<CyclePlan>,
    /// `‖P(x) − x‖` at the best iterate.
    pub residual: Option<f64>,
    /// The row's name, when the parameters are a row's.
    pub row: Option<String>,
    /// Wall time of the analysis (s).
    pub seconds: f64,
    /// The spectral radius from the analytic Jacobian.
    pub spectral_radius: Option<f64>,
    /// The spectral radius from the finite-difference Jacobian.
    pub spectral_radius_fd: Option<f64>,
    /// `spectral_radius_fd < 1`.
    pub stable: Option<bool>,
    /// Where Newton's method started.
    pub start: [f64; 6],
    /// `‖P(x) − x‖` at the start.
    pub start_residual: Option<f64>,
    /// The gait's step length at x* (m).
    pub step_length: Option<f64>,
    /// The gait's step time at x* (s).
    pub step_time: Option<f64>,
    /// The gait's velocity at x* (m/s).
    pub velocity: Option<f64>,
    /// Warm-up steps.
    pub warmup_steps: usize,
}

/// Serialises `v` through a JSON value: the objects of the libraries' types with their keys
/// in sorted order, as the rest of the report.
fn sorted<T: Serialize, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    serde_json::to_value(v)
        .map_err(serde::ser::Error::custom)?
        .serialize(s)
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

fn array(x: &Vector6<f64>) -> [f64; 6] {
    [x[0], x[1], x[2], x[3], x[4], x[5]]
}

/// What the gait sensitivity norm sums.
pub const GAIT_SENSITIVITY_DEFINITION: &str = "sqrt(sum_k ||C A^k B||_F^2), A = dP/dx at x*, B = diag(sigma), C = d(step length m, step time s)/dx+";

impl CycleRun {
    /// The analysis when Newton's method converged and the fixed point was analysed.
    pub fn analysed(&self) -> Option<&Cycle> {
        self.cycle.as_ref().filter(|c| c.failure.is_none())
    }

    /// The gait at the fixed point.
    pub fn gait(&self) -> Option<Gait> {
        self.analysed().and_then(|c| c.gait)
    }

    /// Whether Newton's method converged and the fixed point was analysed.
    pub fn converged(&self) -> bool {
        self.analysed().is_some()
    }

    /// The report of `biped cycle --json`.
    pub fn report(&self) -> CycleReport {
        let p = &self.prepared;
        let cycle = self.cycle.as_ref();
        let analysed = self.analysed();
        let lin = analysed.and_then(|c| c.linearisation.as_ref());
        let lin_an = analysed.and_then(|c| c.linearisation_analytic.as_ref());
        let gait = self.gait();
        let gsn = analysed.and_then(|c| c.gait_sensitivity);
        let (controller, params, is_row) = match &p.controller {
            CycleController::Standard { params, is_row, .. } => {
                ("standard", CycleParams::Standard(params.clone()), *is_row)
            }
            CycleController::Ilqr { params, is_row, .. } => {
                ("ilqr", CycleParams::Ilqr(params.clone()), *is_row)
            }
        };
        let impact_policy = match &p.controller {
            CycleController::Ilqr { policy, .. } => Some(*policy),
            CycleController::Standard { .. } => None,
        };
        let basin = self
            .basin
            .as_ref()
            .zip(p.basin.as_ref())
            .map(|(b, s)| BasinReport {
                bisection_iterations: s.iterations,
                directions: b.directions.clone(),
                random_directions: s.random_directions,
                range: [s.min_size, s.max_size],
                seed: s.seed,
                smallest: b.smallest,
                steps: s.steps,
                tolerance: s.tolerance,
                walks: b.walks,
            });
        CycleReport {
            basin,
            best_iterate: cycle.map(|c| array(&c.newton.x)),
            controller,
            converged: analysed.is_some(),
            failure: self.failure.clone(),
            fd_relative_step: p.settings.newton.rel_step,
            fixed_point: analysed.map(|c| array(&c.newton.x)),
            frequency: gait.map(|g| g.frequency),
            gait_sensitivity: GaitSensitivityReport {
                definition: GAIT_SENSITIVITY_DEFINITION,
                indicators: ["step_length_m", "step_time_s"],
                sigma: array(&p.settings.sigma),
                terms: gsn.map(|g| g.terms),
            },
            gait_sensitivity_norm: gsn.map(|g| g.norm),
            impact_policy,
            indicator_jacobian: lin_an.map(|l| rows(&l.c)),
            indicator_jacobian_fd: lin.map(|l| rows(&l.c)),
            integrator: p.cfg.integrator,
            jacobian: lin_an.map(|l| rows(&l.a)),
            jacobian_fd: lin.map(|l| rows(&l.a)),
            model: self.model,
            multipliers: analysed.map(|c| c.multipliers.clone()),
            multipliers_analytic: analysed.map(|c| c.multipliers_analytic.clone()),
            newton_iterations: cycle.map(|c| c.newton.iterations),
            newton_stop: cycle.map(|c| c.newton.stop.to_string()),
            params,
            params_file: (!is_row).then(|| p.label.clone()),
            periodic_gains: self
                .ilqr
                .as_ref()
                .and_then(|i| i.periodic.clone())
                .and_then(Result::ok),
            plan: self.ilqr.as_ref().map(|i| CyclePlan {
                converged: i.plan.summary.converged,
                cost: i.plan.summary.cost,
                iterations: i.plan.summary.iterations,
            }),
            residual: cycle.map(|c| c.newton.residual),
            row: is_row.then(|| p.label.clone()),
            seconds: self.seconds,
            spectral_radius: analysed.and_then(|c| c.spectral_radius),
            spectral_radius_fd: analysed.and_then(|c| c.spectral_radius_fd),
            stable: analysed.and_then(|c| c.spectral_radius_fd).map(|r| r < 1.0),
            start: array(&self.start),
            start_residual: cycle.map(|c| c.newton.start_residual),
            step_length: gait.map(|g| g.step_length),
            step_time: gait.map(|g| g.step_time),
            velocity: gait.map(|g| g.velocity),
            warmup_steps: p.warmup,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick() -> CycleRequest {
        CycleRequest {
            basin_iterations: 0,
            ..CycleRequest::default()
        }
    }

    #[test]
    fn report_keys_are_sorted() {
        // The tool's JSON has always had its keys in sorted order (serde_json's maps): the
        // report's own order is that order, at every level.
        for request in [
            quick(),
            CycleRequest {
                source: Some(CycleSource::Ilqr(IlqrSource::Row("freq-1.7-cycle".into()))),
                basin_iterations: 1,
                basin_random: 0,
                basin_steps: 2,
                ..CycleRequest::default()
            },
        ] {
            let report = request.run().unwrap().report();
            let direct = serde_json::to_string(&report).unwrap();
            let through_map =
                serde_json::to_string(&serde_json::to_value(&report).unwrap()).unwrap();
            assert_eq!(direct, through_map);
        }
    }

    #[test]
    fn bad_fields_are_named() {
        let cases: Vec<(CycleRequest, &str)> = vec![
            (
                CycleRequest {
                    source: Some(CycleSource::Standard(Source::Row("nope".into()))),
                    ..quick()
                },
                "--row: unknown row `nope`; the rows of Table 1 are",
            ),
            (
                CycleRequest {
                    source: Some(CycleSource::Ilqr(IlqrSource::Row("nope".into()))),
                    ..quick()
                },
                "--ilqr: ",
            ),
            (
                CycleRequest {
                    impact: Some(ImpactPolicy::Hold),
                    ..quick()
                },
                "--impact: needs --ilqr",
            ),
            (
                CycleRequest {
                    source: Some(CycleSource::Ilqr(IlqrSource::Row("vel-0.877".into()))),
                    impact: Some(ImpactPolicy::Replan),
                    ..quick()
                },
                "--impact: `replan` is not a fixed controller",
            ),
            (
                CycleRequest {
                    warmup: -1,
                    ..quick()
                },
                "--warmup: must be a whole number from 0 to 1000, got -1",
            ),
            (
                CycleRequest {
                    newton_iterations: 0,
                    ..quick()
                },
                "--newton-iterations: must be a whole number from 1 to 1000, got 0",
            ),
            (
                CycleRequest {
                    basin_iterations: 61,
                    ..quick()
                },
                "--basin-iterations: must be a whole number from 0 to 60, got 61",
            ),
            (
                CycleRequest {
                    basin_random: 1001,
                    ..quick()
                },
                "--basin-random: must be a whole number from 0 to 1000, got 1001",
            ),
            (
                CycleRequest {
                    basin_steps: 0,
                    ..quick()
                },
                "--basin-steps: must be a whole number from 1 to 10000, got 0",
            ),
            (
                CycleRequest {
                    rtol: Some(0.0),
                    ..quick()
                },
                "--rtol: must be a finite number > 0, got 0",
            ),
            (
                CycleRequest {
                    atol: Some(f64::NAN),
                    ..quick()
                },
                "--atol: must be a finite number >= 0, got NaN",
            ),
        ];
        for (request, message) in cases {
            let e = request.prepare().unwrap_err().to_string();
            assert!(
                e.starts_with(message),
                "{e}\n  does not start with\n{message}"
            );
        }
    }
}

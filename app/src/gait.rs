//! `biped gait`: the periodic free-time optimal-control problem of one step
//! ([`biped_control::gait`]) for a velocity, a frequency or a step length, solved by box-FDDP
//! under an augmented-Lagrangian loop from the nearest catalogue gait, then the fixed point of
//! its iLQR controller (periodic gains) on the hybrid simulator, written as an iLQR
//! parameters file.

use crate::catalogue::{ilqr_row, IlqrResolved, IlqrSource, CYCLE_PRESETS};
use crate::error::{AppError, RequestError};
use crate::field::Field;
use biped_control::gait::{
    self, analysis_config, ClosedLoop, GaitObjective, GaitOptimum, GaitSettings, GaitSpec,
    GaitTarget, OuterUpdate,
};
use biped_control::ocp::REPORT_ROW_NAMES;
use biped_control::walking::IlqrParams;
use biped_dynamics::DefaultModel as M;
use serde::Serialize;
use std::path::PathBuf;

/// A periodic gait for a target.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GaitRequest {
    /// The warm start [default: the catalogue gait nearest the target].
    pub source: Option<IlqrSource>,
    /// A step velocity to reach, m/s.
    pub velocity: Option<f64>,
    /// A step frequency to reach, Hz.
    pub frequency: Option<f64>,
    /// A step length to reach, m.
    pub step_length: Option<f64>,
    /// What to minimise: `effort` or `report` [default: report].
    pub minimize: Option<String>,
}

/// A request, checked: the problem to solve and where it starts.
#[derive(Debug, Clone)]
pub struct PreparedGait {
    /// The warm start, its label and whether it is a named gait.
    pub start: IlqrResolved,
    /// The problem.
    pub spec: GaitSpec,
}

/// A solved gait.
#[derive(Debug, Clone)]
pub struct GaitRun {
    /// What was solved.
    pub prepared: PreparedGait,
    /// The optimum of the periodic problem.
    pub optimum: GaitOptimum,
    /// Its controller's closed loop on the simulator, or why there is none.
    pub closed: Result<ClosedLoop, String>,
    /// Wall time of the whole run (s).
    pub seconds: f64,
}

/// The target of `biped gait --json`.
#[derive(Debug, Clone, Serialize)]
pub struct TargetReport {
    /// `velocity`, `frequency` or `step_length`.
    pub criterion: &'static str,
    /// Its value (m/s, Hz, m).
    pub value: f64,
}

/// The closed loop of `biped gait --json`.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedLoopReport {
    /// `‖P(x0) − x0‖₂` at the optimum's `x0`.
    pub start_residual: f64,
    /// `‖P(x0) − x0‖₂` at the fixed point.
    pub residual: f64,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Why Newton's method stopped.
    pub stop: String,
    /// The step's velocity on the simulator (m/s).
    pub velocity: f64,
    /// Its frequency (Hz).
    pub frequency: f64,
    /// Its length (m).
    pub step_length: f64,
}

/// `biped gait --json`.
#[derive(Debug, Clone, Serialize)]
pub struct GaitReport {
    /// The target.
    pub target: TargetReport,
    /// The target's criterion at the optimum.
    pub achieved: f64,
    /// Whether the problem converged (constraints within 1e-9) and the closed loop's fixed
    /// point was found (residual ≤ 1e-8).
    pub converged: bool,
    /// What was minimised.
    pub minimize: &'static str,
    /// The warm start.
    pub start: String,
    /// The objective at the optimum.
    pub cost: f64,
    /// Cost of transport of the closed loop's step on the simulator (J/m; null without one).
    pub cot: Option<f64>,
    /// The step duration `T` (s).
    pub horizon: f64,
    /// Nodes `N` and the time step `h = T/N` (s).
    pub nodes: usize,
    /// See `nodes`.
    pub dt: f64,
    /// The step length at the optimum (m).
    pub step_length: f64,
    /// The initial state of the written parameters: the closed loop's fixed point (the
    /// optimum's `x0` without one).
    pub x0: [f64; 6],
    /// The optimum's own `x0`.
    pub x0_optimum: [f64; 6],
    /// Spectral radius of the closed loop's step map at its fixed point (null without one).
    pub spectral_radius: Option<f64>,
    /// Outer (multiplier) iterations, and inner box-FDDP ones over all of them.
    pub iterations: usize,
    /// See `iterations`.
    pub inner_iterations: usize,
    /// Largest constraint violation at the optimum.
    pub violation: f64,
    /// Largest torque (N·m).
    pub max_torque: f64,
    /// Smallest swing-foot clearance before touchdown (m).
    pub min_clearance: f64,
    /// Wall time of the solve (s).
    pub solve_seconds: f64,
    /// Wall time of the whole run, closed loop included (s).
    pub seconds: f64,
    /// The closed loop, or null.
    pub closed_loop: Option<ClosedLoopReport>,
    /// Why there is no closed loop, or null.
    pub closed_loop_failure: Option<String>,
    /// Where the parameters were written (null: not written).
    pub params_file: Option<PathBuf>,
}

fn positive(field: Field, v: f64) -> Result<f64, RequestError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(RequestError::new(
            field,
            format!("must be a finite number > 0, got {v}"),
        ));
    }
    Ok(v)
}

/// The catalogue's gaits (Table 2's rows, `robust-0.8`, the limit-cycle presets).
fn catalogue() -> Result<Vec<(String, IlqrParams)>, AppError> {
    let mut names: Vec<&str> = REPORT_ROW_NAMES.to_vec();
    names.extend(CYCLE_PRESETS.iter().map(|p| p.0));
    names
        .into_iter()
        .map(|n| Ok((n.to_string(), ilqr_row(Field::Row, n)?)))
        .collect()
}

/// The catalogue gait whose plan (`step / horizon`, `1 / horizon`, `step`) is nearest the
/// target, relatively.
pub fn nearest(target: &GaitTarget) -> Result<(String, IlqrParams), AppError> {
    let v = target.value();
    catalogue()?
        .into_iter()
        .min_by(|a, b| {
            let d = |p: &IlqrParams| (target.achieved(p.step, p.horizon) / v).ln().abs();
            d(&a.1).total_cmp(&d(&b.1))
        })
        .ok_or_else(|| RequestError::new(Field::Row, "the catalogue is empty").into())
}

impl GaitRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Row,
        Field::Params,
        Field::Velocity,
        Field::Frequency,
        Field::StepLength,
        Field::Minimize,
    ];

    /// Checks the target and the objective and resolves the warm start.
    pub fn prepare(&self) -> Result<PreparedGait, AppError> {
        let given: Vec<(Field, f64)> = [
            (Field::Velocity, self.velocity),
            (Field::Frequency, self.frequency),
            (Field::StepLength, self.step_length),
        ]
        .into_iter()
        .filter_map(|(f, v)| v.map(|v| (f, v)))
        .collect();
        let target = match given.as_slice() {
            [] => {
                return Err(RequestError::new(
                    Field::Velocity,
                    "a target is needed: {velocity}, {frequency} or {step_length}",
                )
                .into())
            }
            [(f, v)] => {
                let v = positive(*f, *v)?;
                match f {
                    Field::Velocity => GaitTarget::Velocity(v),
                    Field::Frequency => GaitTarget::Frequency(v),
                    _ => GaitTarget::StepLength(v),
                }
            }
            [(a, _), (b, _), ..] => {
                return Err(RequestError::pair(*a, *b, "give one target, not both").into())
            }
        };
        let objective = match self.minimize.as_deref() {
            None | Some("report") => GaitObjective::Report,
            Some("effort") => GaitObjective::Effort,
            Some(other) => {
                return Err(RequestError::new(
                    Field::Minimize,
                    format!(
                        "`{other}` is not an objective: {}",
                        GaitObjective::NAMES.join(", ")
                    ),
                )
                .into())
            }
        };
        let start = match &self.source {
            Some(s) => IlqrSource::resolve(Some(s), "biped gait --params")?,
            None => {
                let (label, params) = nearest(&target)?;
                IlqrResolved {
                    params,
                    label,
                    is_row: true,
                }
            }
        };
        Ok(PreparedGait {
            spec: GaitSpec {
                start: start.params.clone(),
                target,
                objective,
            },
            start,
        })
    }

    /// Prepares and runs, calling `on_update` after every outer iteration.
    pub fn run(&self, on_update: &mut dyn FnMut(OuterUpdate)) -> Result<GaitRun, AppError> {
        self.prepare()?.run(on_update)
    }
}

impl PreparedGait {
    /// Solves the periodic problem, then finds its controller's fixed point on the simulator.
    pub fn run(self, on_update: &mut dyn FnMut(OuterUpdate)) -> Result<GaitRun, AppError> {
        let t0 = std::time::Instant::now();
        let optimum =
            gait::solve::<M>(&self.spec, &GaitSettings::default(), on_update).map_err(|e| {
                AppError::Unfit {
                    field: if self.start.is_row {
                        Field::Row
                    } else {
                        Field::Params
                    },
                    message: format!("{}: {e}", self.start.label),
                }
            })?;
        let closed = if optimum.converged {
            let mut p = optimum.params();
            p.description = Some(
                format!(
                    "periodic gait by `biped gait` from {}: {} {} ({}), cost {:.6e}",
                    self.start.label,
                    self.spec.target.name(),
                    self.spec.target.value(),
                    self.spec.objective.name(),
                    optimum.cost
                )
                .into(),
            );
            gait::close_loop::<M>(&p, &analysis_config(), &Default::default())
                .map_err(|e| e.to_string())
                .and_then(|c| {
                    if c.residual <= 1e-8 {
                        Ok(c)
                    } else {
                        Err(format!(
                            "Newton's method on the closed loop stopped at |P(x0) - x0| = {:.1e} ({})",
                            c.residual, c.stop
                        ))
                    }
                })
        } else {
            Err(format!(
                "the periodic problem did not converge (violation {:.1e})",
                optimum.violation
            ))
        };
        Ok(GaitRun {
            prepared: self,
            optimum,
            closed,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}

impl GaitRun {
    /// The parameters to write: the closed loop's, when there is one.
    pub fn params(&self) -> Option<&IlqrParams> {
        self.closed.as_ref().ok().map(|c| &c.params)
    }

    /// The report, the parameters written to `params_file`.
    pub fn report(&self, params_file: Option<PathBuf>) -> GaitReport {
        let g = &self.optimum;
        let t = &self.prepared.spec.target;
        let cl = self.closed.as_ref().ok();
        let x0 = cl.map_or(g.xs[0].into(), |c| c.params.x0().into());
        GaitReport {
            target: TargetReport {
                criterion: t.name(),
                value: t.value(),
            },
            achieved: g.achieved,
            converged: g.converged && cl.is_some(),
            minimize: self.prepared.spec.objective.name(),
            start: self.prepared.start.label.clone(),
            cost: g.cost,
            cot: cl.map(|c| c.cot),
            horizon: g.duration,
            nodes: g.us.len(),
            dt: g.dt,
            step_length: g.step_length,
            x0,
            x0_optimum: g.xs[0].into(),
            spectral_radius: cl.map(|c| c.spectral_radius),
            iterations: g.outer_iterations,
            inner_iterations: g.inner_iterations,
            violation: g.violation,
            max_torque: g.max_torque,
            min_clearance: g.min_clearance,
            solve_seconds: g.seconds,
            seconds: self.seconds,
            closed_loop: cl.map(|c| ClosedLoopReport {
                start_residual: c.start_residual,
                residual: c.residual,
                newton_iterations: c.iterations,
                stop: c.stop.clone(),
                velocity: c.step.length / c.step.duration,
                frequency: 1.0 / c.step.duration,
                step_length: c.step.length,
            }),
            closed_loop_failure: self.closed.as_ref().err().cloned(),
            params_file,
        }
    }
}

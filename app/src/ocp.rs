//! `biped ocp`: the report's optimal-control problem (§3.3, Table 2) solved with box-FDDP
//! from the stated infeasible guess (all x = x0, all u = 0), with the request's overrides of
//! the row's or file's parameters.

use crate::error::{AppError, RequestError};
use crate::field::Field;
use biped_control::limits::MAX_OCP_NODES;
use biped_control::ocp::{
    find_report_row, ocp_settings, BipedOcp, CostConvention, OcpParams, OcpReport,
    ReferenceInterpolation, REPORT_ROW,
};
use biped_dynamics::{DefaultModel as M, Model};
use box_fddp::{FddpSettings, IterationRecord};
use nalgebra::Vector3;
use serde::Serialize;
use std::path::PathBuf;

/// Crocoddyl 3.2.1 on the "Vel 0.877" row, measured on this project's machines: iterations
/// and cost.
pub const CROCODDYL: (usize, f64) = (26, 3.1299);

/// Crocoddyl 3.2.1's swing foot at T on the "Vel 0.877" row (m).
pub const CROCODDYL_FOOT: [f64; 2] = [0.363, -0.011];

/// Where the problem's parameters come from.
#[derive(Debug, Clone, PartialEq)]
pub enum OcpSource {
    /// A row of Table 2, or `robust-0.8`, by name.
    Row(String),
    /// An iLQR controller parameters file (q0, dq0, alpha, step, horizon).
    File(PathBuf),
}

/// An optimal-control problem to solve.
#[derive(Debug, Clone, PartialEq)]
pub struct OcpRequest {
    /// The parameters [default: the row `vel-0.877`].
    pub source: Option<OcpSource>,
    /// Initial joint angles instead of the parameters' (rad).
    pub q0: Option<[f64; 3]>,
    /// Initial joint velocities instead of the parameters' (rad/s).
    pub dq0: Option<[f64; 3]>,
    /// The desired torso angle α instead of the parameters' (rad).
    pub alpha: Option<f64>,
    /// The step target x*_swf,T instead of the parameters' (m).
    pub step: Option<f64>,
    /// The horizon T instead of the parameters' (s).
    pub horizon: Option<f64>,
    /// The time step (s).
    pub dt: f64,
    /// The cost convention: the report's `w·r²` or Crocoddyl's `½·w·r²`.
    pub convention: CostConvention,
    /// How the swing-foot height reference runs over the nodes.
    pub reference: ReferenceInterpolation,
    /// Crocoddyl's box-QP tolerance (1e-5) instead of 1e-9.
    pub crocoddyl_qp: bool,
    /// The solver's iteration limit (1 to `u32::MAX`).
    pub max_iter: u64,
}

impl Default for OcpRequest {
    fn default() -> Self {
        OcpRequest {
            source: None,
            q0: None,
            dq0: None,
            alpha: None,
            step: None,
            horizon: None,
            dt: 1e-3,
            convention: CostConvention::Spec,
            reference: ReferenceInterpolation::OverIntervals,
            crocoddyl_qp: false,
            max_iter: 100,
        }
    }
}

/// The names of the cost conventions, as a request's front end gives them.
pub const CONVENTIONS: [(&str, CostConvention); 2] = [
    ("spec", CostConvention::Spec),
    ("half", CostConvention::CrocoddylHalf),
];

/// The names of the reference's interpolations, as a request's front end gives them.
pub const REFERENCES: [(&str, ReferenceInterpolation); 2] = [
    ("intervals", ReferenceInterpolation::OverIntervals),
    ("nodes", ReferenceInterpolation::OverRunningNodes),
];

/// The value named `name` of `field`'s `names`, else an error naming the field and the names.
fn named<T: Copy>(
    field: Field,
    what: &str,
    names: &[(&str, T)],
    name: &str,
) -> Result<T, RequestError> {
    names
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            RequestError::new(
                field,
                format!(
                    "unknown {what} `{name}`; the {what}s are {}",
                    names.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                ),
            )
        })
}

/// The cost convention of `name` (`spec`, `half`).
pub fn parse_convention(name: &str) -> Result<CostConvention, RequestError> {
    named(Field::Convention, "convention", &CONVENTIONS, name)
}

/// The reference's interpolation of `name` (`intervals`, `nodes`).
pub fn parse_reference(name: &str) -> Result<ReferenceInterpolation, RequestError> {
    named(Field::Reference, "reference", &REFERENCES, name)
}

/// The problem of the report row `row` under `convention` and `reference`, and the solver's
/// settings (Crocoddyl's box-QP tolerance with `crocoddyl_qp`).
pub fn problem(
    row: &str,
    convention: CostConvention,
    reference: ReferenceInterpolation,
    crocoddyl_qp: bool,
) -> Result<(OcpParams, FddpSettings), RequestError> {
    let r = find_report_row(row).map_err(|e| RequestError::new(Field::Row, e.to_string()))?;
    let mut p = r.ocp();
    p.convention = convention;
    p.interpolation = reference;
    Ok((p, settings(crocoddyl_qp)))
}

/// The solver's settings: the tool's box-QP tolerance, or Crocoddyl's with `crocoddyl_qp`.
fn settings(crocoddyl_qp: bool) -> FddpSettings {
    if crocoddyl_qp {
        FddpSettings::default()
    } else {
        ocp_settings()
    }
}

/// `v` of `field` if it is finite.
fn finite(field: Field, v: f64) -> Result<f64, RequestError> {
    if !v.is_finite() {
        return Err(RequestError::new(
            field,
            format!("must be a finite number, got {v}"),
        ));
    }
    Ok(v)
}

/// A problem ready to solve: what [`PreparedOcp::run`] solves.
pub struct PreparedOcp {
    /// The problem and its solver.
    pub ocp: BipedOcp<M>,
    /// The row's name or the parameters file, as the outputs name the problem.
    pub label: String,
}

/// A solved problem.
pub struct OcpRun {
    /// The problem and its solver, after the solve (the plan, its gains, the records).
    pub ocp: BipedOcp<M>,
    /// The solve's summary.
    pub report: OcpReport,
    /// The row's name or the parameters file.
    pub label: String,
}

impl OcpRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Row,
        Field::Params,
        Field::Q0,
        Field::Dq0,
        Field::Alpha,
        Field::Step,
        Field::Horizon,
        Field::Dt,
        Field::Convention,
        Field::Reference,
        Field::CrocoddylQp,
        Field::MaxIter,
    ];

    /// Reads the parameters, applies the overrides and checks every field, in the order the
    /// tool always has; builds the problem.
    pub fn prepare(&self) -> Result<PreparedOcp, AppError> {
        let (mut p, label) = match &self.source {
            Some(OcpSource::File(path)) => {
                let ip = biped_control::files::read_ilqr(path).map_err(|error| {
                    AppError::ParamsFile {
                        field: Field::Params,
                        command: "biped ocp --params",
                        error,
                    }
                })?;
                (ip.ocp(), path.display().to_string())
            }
            Some(OcpSource::Row(row)) => (
                problem(row, self.convention, self.reference, false)?.0,
                row.clone(),
            ),
            None => (
                problem(REPORT_ROW, self.convention, self.reference, false)?.0,
                REPORT_ROW.to_string(),
            ),
        };
        p.convention = self.convention;
        p.interpolation = self.reference;
        use crate::perturbations::{within, within_each};
        use biped_sim::limits;
        if let Some(q) = self.q0 {
            let q = crate::walk::finite(Field::Q0, q)?;
            within_each(Field::Q0, &limits::ANGLE, &q)?;
            p.q0 = Vector3::from(q);
        }
        if let Some(q) = self.dq0 {
            let q = crate::walk::finite(Field::Dq0, q)?;
            within_each(Field::Dq0, &limits::ANGULAR_VELOCITY, &q)?;
            p.dq0 = Vector3::from(q);
        }
        if let Some(v) = self.alpha {
            p.alpha = within(Field::Alpha, &limits::ANGLE, finite(Field::Alpha, v)?)?;
        }
        if let Some(v) = self.step {
            p.step = within(Field::Step, &limits::STEP_LENGTH, finite(Field::Step, v)?)?;
        }
        if let Some(v) = self.horizon {
            if !(v.is_finite() && v > 0.0) {
                return Err(
                    RequestError::new(Field::Horizon, format!("T = {v} must be positive")).into(),
                );
            }
            p.horizon = v;
        }
        let dt = self.dt;
        if !(dt.is_finite() && dt > 0.0 && dt <= p.horizon) {
            return Err(RequestError::new(
                Field::Dt,
                format!(
                    "{dt} must be positive and at most the horizon T = {} ({{horizon}})",
                    p.horizon
                ),
            )
            .into());
        }
        p.dt = dt;
        if p.nodes() > MAX_OCP_NODES {
            return Err(RequestError::new(
                Field::Dt,
                format!(
                    "T/dt = {} nodes, more than {MAX_OCP_NODES} (the solver holds about 4 KiB \
                     per node); raise {{dt}} or shorten {{horizon}}",
                    p.nodes()
                ),
            )
            .into());
        }
        if !(1..=u64::from(u32::MAX)).contains(&self.max_iter) {
            return Err(RequestError::new(
                Field::MaxIter,
                format!(
                    "must be a whole number from 1 to {}, got {}",
                    u32::MAX,
                    self.max_iter
                ),
            )
            .into());
        }
        let mut settings = settings(self.crocoddyl_qp);
        settings.max_iter = self.max_iter as usize;
        let ocp = BipedOcp::<M>::with_settings(p, settings).map_err(|e| AppError::Solver {
            context: None,
            message: e.to_string(),
        })?;
        Ok(PreparedOcp { ocp, label })
    }
}

impl PreparedOcp {
    /// Solves the problem from the stated guess.
    pub fn run(mut self) -> OcpRun {
        let report = self.ocp.solve();
        OcpRun {
            ocp: self.ocp,
            report,
            label: self.label,
        }
    }
}

/// The cost's terms at the solution.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CostTerms {
    /// Running: the swing foot's height against its reference.
    pub foot_height: f64,
    /// Running: the torso against α.
    pub torso: f64,
    /// Running: the controls.
    pub control: f64,
    /// Terminal: the step against its target.
    pub terminal_step: f64,
    /// Terminal: the swing foot's height against the ground.
    pub terminal_height: f64,
    /// Terminal: the torso against α.
    pub terminal_torso: f64,
}

/// The problem's parameters as the report gives them.
#[derive(Debug, Clone, Serialize)]
pub struct ProblemParams {
    /// Initial joint angles (rad).
    pub q0: [f64; 3],
    /// Initial joint velocities (rad/s).
    pub dq0: [f64; 3],
    /// Desired torso angle (rad).
    pub alpha: f64,
    /// Step target (m).
    pub step: f64,
    /// The ground's height (m).
    pub ground: f64,
    /// Horizon T (s).
    pub horizon: f64,
    /// Time step (s).
    pub dt: f64,
    /// Torque limit (N·m).
    pub u_max: f64,
    /// The cost convention's name (`w*r^2`, `0.5*w*r^2`).
    pub convention: &'static str,
    /// The reference's interpolation (`t/N`, `t/(N-1)`).
    pub reference: &'static str,
    /// The box-QP's tolerance.
    pub qp_th_grad: f64,
}

/// Crocoddyl's solve of the same row, for comparison.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CrocoddylSolve {
    /// Its iterations.
    pub iterations: usize,
    /// Its cost.
    pub cost: f64,
    /// Its swing foot at T (m).
    pub foot_landing: [f64; 2],
}

/// The summary of a solve, as `biped ocp --json` and the report give it.
#[derive(Debug, Clone, Serialize)]
pub struct OcpSummary {
    /// The row's name or the parameters file.
    pub row: String,
    /// The generated model.
    pub model: &'static str,
    /// Iterations (as the tool counts them).
    pub iterations: usize,
    /// Crocoddyl's `solver.iter` for the same solve (one fewer).
    pub crocoddyl_iter: usize,
    /// The cost at the solution.
    pub cost: f64,
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
    /// `solve_ms` per iteration.
    pub ms_per_iteration: f64,
    /// The swing foot at T (m).
    pub foot_landing: [f64; 2],
    /// Whether the solver met its stopping criterion.
    pub converged: bool,
    /// The solver's status (`Converged`, `MaxIterations`, …).
    pub status: String,
    /// The stopping criterion's value at the end.
    pub stop: f64,
    /// The largest |u| of the plan (N·m).
    pub max_torque: f64,
    /// Running nodes N.
    pub nodes: usize,
    /// The cost's terms.
    pub cost_terms: CostTerms,
    /// The problem's parameters.
    pub params: ProblemParams,
    /// Crocoddyl's solve, on the row it was measured on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crocoddyl: Option<CrocoddylSolve>,
}

impl OcpSummary {
    /// The summary of the solve `r` of `ocp`, named `label` (Crocoddyl's solve given when
    /// it is the row it was measured on).
    pub fn of(label: &str, ocp: &BipedOcp<M>, r: &OcpReport) -> Self {
        let p = ocp.params();
        let s = &r.summary;
        let ms = r.solve_time.as_secs_f64() * 1e3;
        let b = ocp.cost_breakdown();
        OcpSummary {
            row: label.to_string(),
            model: M::NAME,
            iterations: s.iterations,
            crocoddyl_iter: s.iterations.saturating_sub(1),
            cost: s.cost,
            solve_ms: ms,
            ms_per_iteration: ms / s.iterations.max(1) as f64,
            foot_landing: [r.foot_landing[0], r.foot_landing[1]],
            converged: s.converged,
            status: format!("{:?}", s.status),
            stop: s.stop,
            max_torque: r.max_torque,
            nodes: ocp.nodes(),
            cost_terms: CostTerms {
                foot_height: b.foot_height,
                torso: b.torso,
                control: b.control,
                terminal_step: b.terminal_step,
                terminal_height: b.terminal_height,
                terminal_torso: b.terminal_torso,
            },
            params: ProblemParams {
                q0: p.q0.into(),
                dq0: p.dq0.into(),
                alpha: p.alpha,
                step: p.step,
                ground: p.ground,
                horizon: p.horizon,
                dt: p.dt,
                u_max: p.u_max,
                convention: p.convention.name(),
                reference: p.interpolation.name(),
                qp_th_grad: ocp.solver().settings().qp.th_grad,
            },
            crocoddyl: (label == REPORT_ROW).then_some(CrocoddylSolve {
                iterations: CROCODDYL.0,
                cost: CROCODDYL.1,
                foot_landing: CROCODDYL_FOOT,
            }),
        }
    }
}

/// One iteration of the solver, as `biped ocp --json`'s `records` give it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct IterationSummary {
    /// The iteration.
    pub iter: usize,
    /// The cost after it.
    pub cost: f64,
    /// The stopping criterion.
    pub stop: f64,
    /// The expected decrease's first-order term.
    pub d1: f64,
    /// Its second-order term.
    pub d2: f64,
    /// The accepted step length.
    pub steplength: f64,
    /// The regularisation.
    pub preg: f64,
    /// The gaps' norm.
    pub gap: f64,
    /// Whether the iterate was feasible.
    pub feasible: bool,
    /// Whether a step was accepted.
    pub accepted: bool,
    /// Time of the derivatives (µs).
    pub calc_diff_us: f64,
    /// Time of the backward pass (µs).
    pub backward_us: f64,
    /// Time of the forward passes (µs).
    pub forward_us: f64,
}

impl From<&IterationRecord> for IterationSummary {
    fn from(r: &IterationRecord) -> Self {
        IterationSummary {
            iter: r.iter,
            cost: r.cost,
            stop: r.stop,
            d1: r.d1,
            d2: r.d2,
            steplength: r.steplength,
            preg: r.preg,
            gap: r.gap_norm,
            feasible: r.was_feasible,
            accepted: r.accepted,
            calc_diff_us: r.t_calc_diff.as_secs_f64() * 1e6,
            backward_us: r.t_backward.as_secs_f64() * 1e6,
            forward_us: r.t_forward.as_secs_f64() * 1e6,
        }
    }
}

/// `biped ocp --json`: the summary, the plots written and every iteration.
#[derive(Debug, Clone, Serialize)]
pub struct OcpJson {
    /// The summary.
    #[serde(flatten)]
    pub summary: OcpSummary,
    /// The plots the front end wrote.
    pub plots: Vec<String>,
    /// The solver's iterations.
    pub records: Vec<IterationSummary>,
}

impl OcpRun {
    /// The solve's summary.
    pub fn summary(&self) -> OcpSummary {
        OcpSummary::of(&self.label, &self.ocp, &self.report)
    }

    /// The solver's iterations.
    pub fn records(&self) -> Vec<IterationSummary> {
        self.ocp.solver().records().iter().map(Into::into).collect()
    }

    /// The report of `biped ocp --json`, with the plots the front end wrote.
    pub fn json(&self, plots: Vec<String>) -> OcpJson {
        OcpJson {
            summary: self.summary(),
            plots,
            records: self.records(),
        }
    }
}

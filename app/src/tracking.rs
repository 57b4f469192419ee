//! How a walk follows its plan: the impacts' timing against the plan's `T`, the distance of
//! every post-impact state from the plan's `x0` (the limit-cycle residual), and the plan's
//! solve (report §3.3–3.4).

use biped_control::ocp::OcpReport;
use biped_control::walking::IlqrParams;
use biped_sim::Walk;
use serde::Serialize;

/// The impacts against the plan's `T` (`impact_timing`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImpactTiming {
    /// Mean of `duration − T` over the steps (s).
    pub mean_s: f64,
    /// The earliest impact against `T` (s).
    pub earliest_s: f64,
    /// The latest impact against `T` (s).
    pub latest_s: f64,
    /// Steps that ended before `T`.
    pub early_steps: usize,
}

/// The impacts of `walk` against the plan's duration `horizon` (none without a step).
pub fn impact_timing(walk: &Walk, horizon: f64) -> Option<ImpactTiming> {
    let d: Vec<f64> = walk.steps.iter().map(|s| s.duration - horizon).collect();
    if d.is_empty() {
        return None;
    }
    Some(ImpactTiming {
        mean_s: d.iter().sum::<f64>() / d.len() as f64,
        earliest_s: d.iter().copied().fold(f64::INFINITY, f64::min),
        latest_s: d.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        early_steps: d.iter().filter(|v| **v < 0.0).count(),
    })
}

/// `‖x0 − x⁺‖` after every step of `walk`: how far each post-impact state is from the
/// plan's start (zero on a limit cycle, eq 45's periodicity).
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

/// The plan's solve (`plan`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanSummary {
    /// Solver iterations.
    pub iterations: usize,
    /// Whether the solve converged.
    pub converged: bool,
    /// The plan's cost.
    pub cost: f64,
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
    /// The swing foot's `(x, z)` at `T` (m).
    pub foot_landing: [f64; 2],
    /// The plan's duration `T` (s).
    pub horizon: f64,
}

impl PlanSummary {
    /// The summary of the solve `plan` of duration `horizon`.
    pub fn of(plan: &OcpReport, horizon: f64) -> Self {
        PlanSummary {
            iterations: plan.summary.iterations,
            converged: plan.summary.converged,
            cost: plan.summary.cost,
            solve_ms: plan.solve_time.as_secs_f64() * 1e3,
            foot_landing: [plan.foot_landing[0], plan.foot_landing[1]],
            horizon,
        }
    }
}

//! Model-predictive control of the walk: the report's optimal-control problem (§3.3) re-solved
//! at every control tick from the measured state, over a receding horizon that crosses the
//! impact, by the unchanged box-FDDP solver — the controller the report names but could not
//! run in real time (§3.5.1, §4).
//!
//! Files: [`nodes`] (the hybrid horizon's action models: running nodes, the impact node with
//! the impact map's Jacobian, the value-function terminal cost), [`plan`] (the solved
//! one-step plan as a cycle of positions), [`controller`] (the [`MpcController`] and its
//! [`MpcSettings`]), [`stats`] (per-tick solve times and iterations).

pub mod controller;
pub mod nodes;
pub mod plan;
pub mod stats;

pub use controller::{
    crossing_horizon, MpcController, MpcCost, MpcError, MpcSettings, PlanIndex, DEFAULT_HORIZON,
    DEFAULT_HORIZON_MARGIN, DEFAULT_ITERATIONS, DEFAULT_RATE, DEFAULT_SUBSTEPS,
    DEFAULT_TIME_BUDGET, MAX_ITERATIONS, MAX_SUBSTEPS, PLAN_TH_STOP,
};
pub use nodes::{ImpactNode, MpcNode, MpcProblem, MpcSolver, TrackNode, ValueTerminal};
pub use plan::CyclePlan;
pub use stats::{TickStats, TickSummary};

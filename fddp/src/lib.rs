//! Box-FDDP optimal-control solver over fixed-size linear algebra, generic over the model.
//!
//! This crate reproduces the algorithm of Crocoddyl's `SolverBoxFDDP` (Crocoddyl 3.x):
//!
//! * FDDP — C. Mastalli et al., "Crocoddyl: An Efficient and Versatile Framework for
//!   Multi-Contact Optimal Control", ICRA 2020: a multiple-shooting DDP whose backward pass
//!   accepts dynamically infeasible guesses (gaps `f_t`) and whose nonlinear forward pass
//!   closes the gaps by a factor `(1 - α)` per accepted step.
//! * Box-FDDP — C. Mastalli et al., "A Feasibility-Driven Approach to Control-Limited DDP",
//!   Autonomous Robots 2022: controls are clamped in the forward pass and, once the guess is
//!   feasible, the feedback is computed from a box QP on the free subspace.
//! * Box QP — Y. Tassa, N. Mansard, E. Todorov, "Control-Limited Differential Dynamic
//!   Programming", ICRA 2014: projected-Newton QP.
//!
//! Nothing here knows a robot: a problem is a sequence of [`RunningModel`]s and a
//! [`TerminalModel`] (the immutable models), each with its per-node scratch data, as in
//! Crocoddyl's `core`. Everything is generic over the state and control dimensions `NX`,
//! `NU` (const generics, nalgebra `SVector`/`SMatrix`), and all per-node storage is allocated
//! when the solver is built: an iteration performs no heap allocation.
//!
//! Modules:
//! * [`action`] — running/terminal action-model traits and their per-node data;
//! * [`problem`] — the shooting problem (x0, running models, terminal model, data);
//! * [`boxqp`] — the projected-Newton box QP;
//! * [`fddp`] — the [`BoxFddp`] solver;
//! * [`numdiff`] — finite-difference checks of a model's derivatives.

pub mod action;
pub mod boxqp;
pub mod fddp;
pub mod numdiff;
pub mod problem;
mod riccati;

/// Column vector of dimension `N` (`f64`).
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;
/// Matrix with `R` rows and `C` columns (`f64`).
pub type Matrix<const R: usize, const C: usize> = nalgebra::SMatrix<f64, R, C>;

pub use action::{RunningData, RunningModel, TerminalData, TerminalModel};
pub use boxqp::{BoxQp, BoxQpError, BoxQpSettings, BoxQpSolution};
pub use fddp::{BoxFddp, FddpSettings, IterationRecord, Solution, SolveStatus, SolveSummary};
pub use numdiff::{
    check_running_model, check_terminal_model, BlockError, RunningDerivativeCheck,
    TerminalDerivativeCheck,
};
pub use problem::ShootingProblem;

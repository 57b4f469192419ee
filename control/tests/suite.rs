//! The integration tests of biped-control that need no allocation counting, in one binary: one
//! link and one set of the walker's and solver's instantiations instead of one per file.

mod bounds;
mod continuation;
mod gait;
mod newton_tune;
mod params_fuzz;
mod periodic;
mod poincare;
mod robustness_suite;
mod schedule_library;
mod step_jacobian;
mod transition;
mod tune;
mod walking;

//! The report's figures whose analysis the library does not have yet, one function each: a
//! cell shows "not available" while it returns `None`. When the library gains the feature,
//! the function calls it and the page shows its figures with no other change.
//!
//! * the analytic Poincaré Jacobian (variational equations along the flow and the saltation
//!   matrix of the impact), whose spectral radius `biped cycle --json` keeps the key
//!   `spectral_radius` for.

use biped_control::poincare::Cycle;

/// The spectral radius of the analytic Jacobian of the step map at the cycle's fixed point,
/// when the library computes it (`None`: only the finite-difference figure exists).
pub fn analytic_spectral_radius(_cycle: &Cycle) -> Option<f64> {
    None
}

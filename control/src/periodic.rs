//! Orbit-stabilising gains for the iLQR controller: the Riccati recursion closed around the
//! step cycle, on the coordinates transverse to the orbit.
//!
//! A one-step plan `(x*_k, u*_k)`, `k = 0 … N`, played every step is a periodic orbit of the
//! hybrid system when the impact map takes its end to its start, `Δ(x*_N) ≈ x*_0`. The gains
//! of the finite-horizon solve are shaped by its terminal cost and jump at every impact; a
//! periodic controller instead needs the value function at the end of a step to be the
//! impact-mapped value function at the start of the next:
//!
//! * **Phase, not time.** The controller reads the plan at the node whose stance-leg angle
//!   `q1*` equals the measured `q1` ([`PlanInterpolation::Phase`](crate::walking::PlanInterpolation)),
//!   so its error `e = x − x*(s)` has `e_q1 = 0`: it lives on the plane transverse to the
//!   orbit, and a deviation *along* the orbit is no error at all (Manchester et al., 2011:
//!   time-indexed LQR projected onto a periodic orbit can destabilise it). With the node
//!   tangent `d_k = x*_{k+1} − x*_k`, the oblique projection onto that plane along the orbit
//!   is `Π_k = I − d_k e₁ᵀ / d_{k,1}`, and the linearised transverse dynamics are
//!   `e_{k+1} = Π_{k+1} (A_k e_k + B_k δu_k)` with `A_k = F_x`, `B_k = F_u` of the plan's
//!   discrete model (the semi-implicit Euler step of [`crate::ocp`]).
//! * **Through the impact.** A transverse error at the end of a step becomes
//!   `e⁺ = Π_0 Ξ e_N` after it, with `Ξ` the saltation matrix of the guard
//!   `z_swf + 0.01 = 0` ([`biped_sim::impact::saltation`]): the Jacobian of the impact map corrected for the
//!   change of the event time.
//! * **Periodic Riccati.** `P_N = Ξ̄ᵀ P_0 Ξ̄` (`Ξ̄ = Π_0 Ξ`), and for `k = N−1 … 0`
//!   `K_k = (R + B̄ᵀ P_{k+1} B̄)⁻¹ B̄ᵀ P_{k+1} Ā`, `P_k = Q + Āᵀ P_{k+1} (Ā − B̄ K_k)`, iterated
//!   from `P_0 = Q` until `P_0` is periodic ([`periodic_gains`]). The stored gains are
//!   `K_k Π_k`, so `u = u*(s) − K(s) (x − x*(s))` needs no projection at run time.
//!
//! [`PeriodicGains::monodromy`] is the product of the closed-loop transverse maps over one
//! step: the Poincaré map's linearisation as the plan's discrete model predicts it (its
//! spectral radius is checked against the simulated map by `biped cycle`).

use biped_dynamics::Model;
use biped_sim::impact::saltation;
use nalgebra::{Matrix2, Matrix6, SMatrix, Vector6};

use crate::ocp::{build_problem, Control, Gain, OcpParams, State, NU, NX};

/// `NX × NU` matrix (`F_u`).
pub type InputMatrix = SMatrix<f64, NX, NU>;

/// The state and control weights of the periodic Riccati recursion, per second (the
/// recursion multiplies them by `dt`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicWeights {
    /// Diagonal of `Q` for `(q1, q2, q3, q̇1, q̇2, q̇3)` (per s).
    pub q: [f64; NX],
    /// `R = r·I` (per s, per (N·m)²).
    pub r: f64,
}

impl Default for PeriodicWeights {
    /// Angles weighted 300 : 1 against velocities, torques at 1e-2. On the 0.88 and 0.63 m/s
    /// cycles this gives spectral radii 0.41 and 0.48 and the largest noise and hip-force
    /// margins of the weights tried (`biped robustness`); tighter weights shrink the
    /// multipliers further (1e-3 on the torques: 0.35) but meet the ±30 N·m box sooner under
    /// noise.
    fn default() -> Self {
        PeriodicWeights {
            q: [300.0, 300.0, 300.0, 1.0, 1.0, 1.0],
            r: 1e-2,
        }
    }
}

/// Why the periodic gains could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum PeriodicError {
    /// The plan's stance-leg angle does not increase at this node, so it cannot index the
    /// gains.
    PhaseNotMonotone(usize),
    /// The impact map or the saltation matrix is undefined at the plan's end (singular
    /// `A₊`, a tangential touchdown or a non-finite plan).
    Impact,
    /// The recursion diverged or did not settle in its sweep budget.
    NotConverged {
        /// Sweeps done.
        sweeps: usize,
        /// Relative change of `P_0` in the last sweep.
        change: f64,
    },
}

impl std::fmt::Display for PeriodicError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PeriodicError::PhaseNotMonotone(k) => write!(
                f,
                "the plan's stance-leg angle q1 does not increase at node {k}, so it cannot index \
                 periodic gains"
            ),
            PeriodicError::Impact => f.write_str(
                "the impact map or its saltation matrix is undefined at the end of the plan",
            ),
            PeriodicError::NotConverged { sweeps, change } => write!(
                f,
                "the periodic Riccati recursion did not settle in {sweeps} sweeps (last relative \
                 change {change:.1e})"
            ),
        }
    }
}

impl std::error::Error for PeriodicError {}

/// The periodic gains of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicGains {
    /// `K_k Π_k`, `k = 0 … N−1`, in Crocoddyl's sign: `u = u*_k − K_k (x − x*_k)`.
    pub gains: Vec<Gain>,
    /// The periodic value matrix `P_0` at the start of a step.
    pub value: Matrix6<f64>,
    /// The value function at every node `k = 0 … N` in the state's coordinates,
    /// `V_k(x) = (x − x*_k)ᵀ Π_kᵀ P_k Π_k (x − x*_k)` (node `N`: before the impact).
    pub values: Vec<Matrix6<f64>>,
    /// The projections `Π_k`, `k = 0 … N`, onto the plane transverse to the orbit.
    pub projections: Vec<Matrix6<f64>>,
    /// The closed-loop transverse map over one step and the impact (module docs).
    pub monodromy: Matrix6<f64>,
    /// Riccati sweeps until `P_0` settled.
    pub sweeps: usize,
}

/// Most sweeps of [`periodic_gains`].
pub const MAX_SWEEPS: usize = 2000;
/// `P_0` is periodic when one sweep changes it by less than this, relative.
pub const SWEEP_TOL: f64 = 1e-10;

/// `Π = I − d e₁ᵀ / d₁`: the projection along the orbit tangent `d` onto `δq1 = 0`.
fn projection(d: &State) -> Matrix6<f64> {
    let mut p = Matrix6::identity();
    for r in 0..NX {
        p[(r, 0)] -= d[r] / d[0];
    }
    p
}

/// The periodic gains of the plan `xs` (`N + 1` states) with the discrete model's `F_x`,
/// `F_u` at each of its `N` nodes and the impact's saltation matrix `xi` (module docs).
///
/// # Panics
/// When the lengths do not match (`N ≥ 1`, `N + 1` states, `N` of each derivative).
pub fn periodic_gains_from(
    xs: &[State],
    fx: &[Matrix6<f64>],
    fu: &[InputMatrix],
    xi: &Matrix6<f64>,
    weights: &PeriodicWeights,
    dt: f64,
) -> Result<PeriodicGains, PeriodicError> {
    let n = fx.len();
    assert!(n >= 1 && xs.len() == n + 1 && fu.len() == n, "plan lengths");
    let tangent = |k: usize| {
        if k < n {
            xs[k + 1] - xs[k]
        } else {
            xs[n] - xs[n - 1]
        }
    };
    let mut proj = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let d = tangent(k);
        // Also catches a NaN tangent.
        if d[0].is_nan() || d[0] <= 1e-12 {
            return Err(PeriodicError::PhaseNotMonotone(k));
        }
        proj.push(projection(&d));
    }
    let a: Vec<Matrix6<f64>> = (0..n).map(|k| proj[k + 1] * fx[k]).collect();
    let b: Vec<InputMatrix> = (0..n).map(|k| proj[k + 1] * fu[k]).collect();
    let xi_t = proj[0] * xi;
    let q = Matrix6::from_diagonal(&Vector6::from(weights.q)) * dt;
    let r = Matrix2::identity() * (weights.r * dt);

    let mut gains = vec![Gain::zeros(); n];
    let mut values = vec![Matrix6::zeros(); n + 1];
    let mut p0 = q;
    let mut sweeps = 0;
    let mut change = f64::INFINITY;
    while sweeps < MAX_SWEEPS {
        sweeps += 1;
        let mut p = xi_t.transpose() * p0 * xi_t;
        values[n] = p;
        for k in (0..n).rev() {
            let pb = p * b[k];
            let quu = r + b[k].transpose() * pb;
            let qux = pb.transpose() * a[k];
            let inv = quu
                .try_inverse()
                .ok_or(PeriodicError::NotConverged { sweeps, change })?;
            let kk = inv * qux;
            let closed = a[k] - b[k] * kk;
            p = q + a[k].transpose() * p * closed;
            p = (p + p.transpose()) * 0.5;
            gains[k] = kk;
            values[k] = p;
        }
        change = (p - p0).norm() / p.norm().max(f64::MIN_POSITIVE);
        if !change.is_finite() {
            return Err(PeriodicError::NotConverged { sweeps, change });
        }
        p0 = p;
        if change < SWEEP_TOL {
            let mut monodromy = Matrix6::identity();
            for k in 0..n {
                monodromy = (a[k] - b[k] * gains[k]) * monodromy;
            }
            monodromy = xi_t * monodromy;
            let gains = gains.iter().zip(&proj).map(|(k, p)| k * p).collect();
            let values = values
                .iter()
                .zip(&proj)
                .map(|(v, p)| p.transpose() * v * p)
                .collect();
            return Ok(PeriodicGains {
                gains,
                value: p0,
                values,
                projections: proj,
                monodromy,
                sweeps,
            });
        }
    }
    Err(PeriodicError::NotConverged { sweeps, change })
}

/// The periodic gains of a plan of the problem `p` (its discrete model's derivatives at the
/// plan, and the saltation matrix at the plan's end with the last and first controls).
pub fn periodic_gains<M: Model>(
    p: &OcpParams,
    xs: &[State],
    us: &[Control],
    weights: &PeriodicWeights,
) -> Result<PeriodicGains, PeriodicError> {
    let n = us.len();
    if n == 0
        || xs.len() != n + 1
        || !xs.iter().all(|v| v.iter().all(|c| c.is_finite()))
        || !us.iter().all(|v| v.iter().all(|c| c.is_finite()))
    {
        return Err(PeriodicError::Impact);
    }
    let mut problem = build_problem::<M>(p).map_err(|_| PeriodicError::Impact)?;
    problem.calc(xs, us);
    problem.calc_diff(xs, us);
    let fx: Vec<Matrix6<f64>> = problem.running_datas().iter().map(|d| d.fx).collect();
    let fu: Vec<InputMatrix> = problem.running_datas().iter().map(|d| d.fu).collect();
    let xi = saltation::<M>(&xs[n], &us[n - 1], &us[0], p.hip_force)
        .ok_or(PeriodicError::Impact)?
        .saltation;
    periodic_gains_from(xs, &fx, &fu, &xi, weights, p.dt)
}

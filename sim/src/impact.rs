//! The impact as a differentiable map: the guard's gradient, the impact map's Jacobian DΔ
//! (eqs 19–28 differentiated, [`impact_jacobian`]) and the saltation matrix at the guard.
//!
//! A swing phase `ẋ = f⁻(x)` ends where the guard `g(x) = z_swf(q) − ground` crosses zero
//! downwards (`ground = −0.01` m by default, [`WalkConfig::ground`](crate::WalkConfig::ground)),
//! and the next starts from `Δ(x⁻)` under `ẋ = f⁺(x)`. A perturbation `δx⁻` of the state at
//! the nominal event time reaches the guard `δt = −∂g·δx⁻ / (∂g·f⁻)` later (or earlier), so to
//! first order the post-impact states at a common time differ by `Ξ δx⁻` with the
//! **saltation matrix**
//!
//! `Ξ = DΔ + (f⁺ − DΔ f⁻) ∂g / (∂g · f⁻)`.
//!
//! The Jacobian of the map from `x⁻` to the post-impact state itself, with the event time
//! free (the step map's section), drops the term along the post-impact flow:
//! `DΔ (I − f⁻ ∂g / (∂g · f⁻))` ([`section_jacobian`]).
//!
//! The formulas are generic over the dimension (const generics); [`saltation`] is the biped's.

use biped_dynamics::dynamics::{impact_jacobian, split_state, ImpactJacobian};
use biped_dynamics::{Model, State, Trig};
use nalgebra::{Matrix6, RowVector6, SMatrix, SVector, Vector2, Vector3};

use crate::variational::swing_field;

/// The saltation matrix `Ξ = DΔ + (f⁺ − DΔ f⁻) ∂g / (∂g · f⁻)` of a reset `Δ` at the guard
/// `g = 0`, from `DΔ` at `x⁻`, the guard's gradient `∂g/∂x` at `x⁻`, the vector field `f⁻`
/// just before the event (at `x⁻`) and `f⁺` just after (at `Δ(x⁻)`). Not finite when the
/// flow is tangent to the guard (`∂g · f⁻ = 0`).
pub fn saltation_matrix<const N: usize>(
    d_delta: &SMatrix<f64, N, N>,
    guard_gradient: &SMatrix<f64, 1, N>,
    f_minus: &SVector<f64, N>,
    f_plus: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let rate = (guard_gradient * f_minus)[0];
    d_delta + (f_plus - d_delta * f_minus) * guard_gradient / rate
}

/// `DΔ (I − f⁻ ∂g / (∂g · f⁻))`: the Jacobian of `x ↦ Δ(φ(τ(x), x))` at the guard, with the
/// event time `τ` free — the impact's part of the Jacobian of a step map on the section just
/// after impact (the saltation matrix without its term along `f⁺`).
pub fn section_jacobian<const N: usize>(
    d_delta: &SMatrix<f64, N, N>,
    guard_gradient: &SMatrix<f64, 1, N>,
    f_minus: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let rate = (guard_gradient * f_minus)[0];
    d_delta * (SMatrix::<f64, N, N>::identity() - f_minus * guard_gradient / rate)
}

/// The gradient `∂g/∂x = (∂z_swf/∂q, 0)` of the guard `g(x) = z_swf(q) − ground` (eqs 9–10;
/// the ground height drops out).
pub fn guard_gradient<M: Model>(x: &State) -> RowVector6<f64> {
    let q = Vector3::new(x[0], x[1], x[2]);
    let j = M::swing_foot_jacobian(&Trig::new(&q));
    RowVector6::new(j[(1, 0)], j[(1, 1)], j[(1, 2)], 0.0, 0.0, 0.0)
}

/// Everything about the impact at a pre-impact state, linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactLinearisation {
    /// The impact map and DΔ at `x⁻`.
    pub impact: ImpactJacobian,
    /// `x⁺ = Δ(x⁻)`.
    pub x_plus: State,
    /// `∂g/∂x` at `x⁻`.
    pub guard_gradient: RowVector6<f64>,
    /// The closed-loop vector field just before the impact, at `x⁻`.
    pub f_minus: State,
    /// The closed-loop vector field just after the impact, at `x⁺`.
    pub f_plus: State,
    /// The saltation matrix Ξ.
    pub saltation: Matrix6<f64>,
}

/// The saltation matrix of the biped's impact at the pre-impact state `x_minus`, with `u_minus`
/// the hip torques applied just before the impact (at `x⁻`) and `u_plus` those applied just
/// after it (at `x⁺ = Δ(x⁻)`, by the next step's law), both as the walker applies them
/// (saturated), and the constant horizontal hip force `hip_force` (N) of
/// [`WalkConfig::hip_force`](crate::WalkConfig::hip_force). `None` when the impact map is
/// singular or the result is not finite (the flow tangent to the guard).
pub fn saltation<M: Model>(
    x_minus: &State,
    u_minus: &Vector2<f64>,
    u_plus: &Vector2<f64>,
    hip_force: f64,
) -> Option<ImpactLinearisation> {
    let (q, dq) = split_state(x_minus);
    let impact = impact_jacobian::<M>(&q, &dq)?;
    let i = &impact.impact;
    let x_plus = State::new(
        i.q_plus[0],
        i.q_plus[1],
        i.q_plus[2],
        i.dq_plus[0],
        i.dq_plus[1],
        i.dq_plus[2],
    );
    let grad = guard_gradient::<M>(x_minus);
    let f_minus = swing_field::<M>(x_minus, u_minus, hip_force);
    let f_plus = swing_field::<M>(&x_plus, u_plus, hip_force);
    let saltation = saltation_matrix(&impact.jacobian, &grad, &f_minus, &f_plus);
    saltation
        .iter()
        .all(|v| v.is_finite())
        .then_some(ImpactLinearisation {
            impact,
            x_plus,
            guard_gradient: grad,
            f_minus,
            f_plus,
            saltation,
        })
}

//! Hand-written runtime around the generated terms: forward dynamics and its Jacobians,
//! the impact map and the energies (report §2.2–2.3).

use crate::ldlt::Ldlt3;
use crate::model::Model;
use crate::sym3::SymInverse3;
use crate::trig::Trig;
use nalgebra::{Matrix3, Matrix3x2, Matrix6, SMatrix, Vector2, Vector3, Vector6};

/// The state `x = (q1, q2, q3, q̇1, q̇2, q̇3)` of the swing phase.
pub type State = Vector6<f64>;

/// The hip torques `u = (u1, u2)`.
pub type Control = Vector2<f64>;

/// `x = (q, q̇)`.
#[inline(always)]
pub fn state(q: &Vector3<f64>, dq: &Vector3<f64>) -> State {
    State::new(q[0], q[1], q[2], dq[0], dq[1], dq[2])
}

/// `(q, q̇)` of `x`.
#[inline(always)]
pub fn split_state(x: &State) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
    )
}

/// Actuation matrix B of the two hip motors: τ = B u, u1 between torso and stance leg, u2 between
/// torso and swing leg.
pub fn actuation() -> Matrix3x2<f64> {
    Matrix3x2::new(1.0, 0.0, 0.0, 1.0, -1.0, -1.0)
}

/// τ = B u without the matrix product.
#[inline]
pub fn torque(u: &Vector2<f64>) -> Vector3<f64> {
    Vector3::new(u[0], u[1], -u[0] - u[1])
}

/// Forward dynamics q̈ = M⁻¹(B u − C q̇ − G) (eq 18). A non-finite state gives a non-finite
/// result, never a panic.
#[inline]
pub fn forward_dynamics<M: Model>(
    q: &Vector3<f64>,
    dq: &Vector3<f64>,
    u: &Vector2<f64>,
) -> Vector3<f64> {
    let tr = Trig::new(q);
    let (m, h) = M::mass_and_bias(&tr, dq);
    Ldlt3::new_unchecked(&m).solve(&(torque(u) - h))
}

/// The same q̈ as [`forward_dynamics`] (to round-off) with the 3×3 system solved by the
/// adjugate of the symmetric M: one division instead of the three sequential ones of LDLᵀ.
/// Inside an integrator every stage waits for the previous one, so the latency of one
/// evaluation sets the speed of a walk; the simulator uses this form.
#[inline(always)]
pub fn forward_dynamics_low_latency<M: Model>(
    q: &Vector3<f64>,
    dq: &Vector3<f64>,
    u: &Vector2<f64>,
) -> Vector3<f64> {
    let (m, h) = M::mass_and_bias(&Trig::new(q), dq);
    solve_symmetric_adjugate(&m, &(torque(u) - h))
}

/// Solves M x = r for a symmetric 3×3 M (lower triangle read) through its adjugate.
#[inline(always)]
pub fn solve_symmetric_adjugate(m: &Matrix3<f64>, r: &Vector3<f64>) -> Vector3<f64> {
    SymInverse3::new(m).solve(r)
}

/// q̈ and its Jacobians with respect to x = (q, q̇) and u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardDynamicsJacobian {
    /// q̈ = M⁻¹(B u − C q̇ − G) of eq 18, rad/s².
    pub ddq: Vector3<f64>,
    /// ∂q̈/∂x = −M⁻¹ [∂ID/∂q, ∂ID/∂q̇], a 3×6 matrix.
    pub ddq_dx: SMatrix<f64, 3, 6>,
    /// ∂q̈/∂u = M⁻¹ B.
    pub ddq_du: SMatrix<f64, 3, 2>,
}

/// q̈ with its analytic Jacobians, from the generated partials of the inverse dynamics
/// ID(q, q̇, q̈) = M q̈ + C q̇ + G evaluated at the q̈ of the forward dynamics.
#[inline]
pub fn forward_dynamics_jacobian<M: Model>(
    q: &Vector3<f64>,
    dq: &Vector3<f64>,
    u: &Vector2<f64>,
) -> ForwardDynamicsJacobian {
    let tr = Trig::new(q);
    let (m, h) = M::mass_and_bias(&tr, dq);
    let f = Ldlt3::new_unchecked(&m);
    let ddq = f.solve(&(torque(u) - h));
    let (id_q, id_dq) = M::inverse_dynamics_partials(&tr, dq, &ddq);
    let mut rhs = SMatrix::<f64, 3, 8>::zeros();
    rhs.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-id_q));
    rhs.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-id_dq));
    rhs.fixed_view_mut::<3, 2>(0, 6).copy_from(&actuation());
    let x = f.solve_matrix(&rhs);
    ForwardDynamicsJacobian {
        ddq,
        ddq_dx: x.fixed_view::<3, 6>(0, 0).into_owned(),
        ddq_du: x.fixed_view::<3, 2>(0, 6).into_owned(),
    }
}

/// Relabelling of eqs 19–21: the swing leg becomes the stance leg.
#[inline]
pub fn relabel(q: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(q[1], q[0], q[2])
}

/// The impact map of eqs 19–28.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// q⁺ = relabel(q⁻) (eqs 19–21), rad.
    pub q_plus: Vector3<f64>,
    /// q̇⁺ = A₊⁻¹ A₋ q̇⁻ (eq 28), rad/s.
    pub dq_plus: Vector3<f64>,
    /// A₋(q⁻): H⁻ = A₋ q̇⁻.
    pub a_minus: Matrix3<f64>,
    /// A₊(q⁺): H⁺ = A₊ q̇⁺.
    pub a_plus: Matrix3<f64>,
}

/// q⁺ = relabel(q⁻), q̇⁺ = A₊⁻¹ A₋ q̇⁻ (eq 28). `None` when A₊ is singular or the state is
/// not finite.
pub fn impact<M: Model>(q_minus: &Vector3<f64>, dq_minus: &Vector3<f64>) -> Option<Impact> {
    let tr = Trig::new(q_minus);
    let a_minus = M::impact_minus(&tr);
    let a_plus = M::impact_plus(&tr.relabelled());
    let dq_plus = a_plus.lu().solve(&(a_minus * dq_minus))?;
    dq_plus.iter().all(|x| x.is_finite()).then_some(Impact {
        q_plus: relabel(q_minus),
        dq_plus,
        a_minus,
        a_plus,
    })
}

/// The impact map with its Jacobian with respect to the pre-impact state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactJacobian {
    /// The impact itself.
    pub impact: Impact,
    /// DΔ = ∂x⁺/∂x⁻ of Δ(x⁻) = (relabel(q⁻), A₊⁻¹ A₋ q̇⁻), 6×6.
    pub jacobian: Matrix6<f64>,
}

/// The impact map (eqs 19–28) and its exact Jacobian DΔ. Differentiating
/// A₊(q⁺) q̇⁺ = A₋(q⁻) q̇⁻ with q⁺ = R q⁻ (R the relabelling) gives
///
/// `∂q̇⁺/∂q⁻ = A₊⁻¹ (∂(A₋ q̇⁻)/∂q⁻ − ∂(A₊ q̇⁺)/∂q⁺ · R)`, `∂q̇⁺/∂q̇⁻ = A₊⁻¹ A₋`,
///
/// with the momentum partials generated ([`Model::impact_minus_partial`],
/// [`Model::impact_plus_partial`]). `None` where [`impact`] is `None`.
pub fn impact_jacobian<M: Model>(
    q_minus: &Vector3<f64>,
    dq_minus: &Vector3<f64>,
) -> Option<ImpactJacobian> {
    let tr = Trig::new(q_minus);
    let a_minus = M::impact_minus(&tr);
    let tr_plus = tr.relabelled();
    let a_plus = M::impact_plus(&tr_plus);
    let lu = a_plus.lu();
    let dq_plus = lu.solve(&(a_minus * dq_minus))?;
    let d_minus = M::impact_minus_partial(&tr, dq_minus);
    let mut d_plus = M::impact_plus_partial(&tr_plus, &dq_plus);
    d_plus.swap_columns(0, 1); // · R: ∂q⁺/∂q⁻ swaps q1 and q2.
    let dv_dq = lu.solve(&(d_minus - d_plus))?;
    let dv_ddq = lu.solve(&a_minus)?;
    let mut jacobian = Matrix6::zeros();
    jacobian[(0, 1)] = 1.0;
    jacobian[(1, 0)] = 1.0;
    jacobian[(2, 2)] = 1.0;
    jacobian.fixed_view_mut::<3, 3>(3, 0).copy_from(&dv_dq);
    jacobian.fixed_view_mut::<3, 3>(3, 3).copy_from(&dv_ddq);
    let finite = dq_plus.iter().chain(jacobian.iter()).all(|x| x.is_finite());
    finite.then_some(ImpactJacobian {
        impact: Impact {
            q_plus: relabel(q_minus),
            dq_plus,
            a_minus,
            a_plus,
        },
        jacobian,
    })
}

/// Kinetic energy T (eq 14).
#[inline]
pub fn kinetic_energy<M: Model>(q: &Vector3<f64>, dq: &Vector3<f64>) -> f64 {
    M::kinetic_energy(&Trig::new(q), dq)
}

/// Potential energy V (eq 15), zero at the stance foot's height.
#[inline]
pub fn potential_energy<M: Model>(q: &Vector3<f64>) -> f64 {
    M::potential_energy(&Trig::new(q))
}

/// Swing-foot position (x_swf, z_swf) (eqs 9–10).
#[inline]
pub fn swing_foot<M: Model>(q: &Vector3<f64>) -> Vector2<f64> {
    M::swing_foot(&Trig::new(q))
}

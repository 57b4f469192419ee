//! The closed-loop swing dynamics linearised, and the variational equations along a swing
//! phase: `Φ̇ = J(t) Φ`, `Φ(0) = I`, with `J = ∂f/∂x + ∂f/∂u · ∂u/∂x` the Jacobian of the
//! closed-loop vector field, integrated together with the state up to the guard.
//!
//! * [`swing_field`], [`swing_field_jacobian`]: `f(x, u) = (q̇, q̈)` of eq 18 with the hip
//!   torques and the constant hip force of the walker, and its partials;
//! * [`flow_to_guard`]: generic over the dimension — the flow of any `ẋ = f(t, x)` with its
//!   Jacobian to the first crossing of a guard, on the adaptive Dormand–Prince method;
//! * [`swing_flow`]: the biped's swing phase under a [`Controller`], as the walker runs it;
//! * [`standard_swing_flow`]: the same under the standard controller, with the sensitivity
//!   to its gains and α too (the state augmented with them, held constant).

use biped_dynamics::dynamics::{actuation, split_state, torque};
use biped_dynamics::ldlt::Ldlt3;
use biped_dynamics::model::point;
use biped_dynamics::{Model, State, Trig};
use nalgebra::{Matrix3, Matrix6, Matrix6x2, SMatrix, SVector, Vector2, Vector3};

use crate::control::{saturate, Controller, StandardController};
use crate::integrate::{event, Direction, Dopri5, Hooks, Outcome, Stats};
use crate::walk::WalkConfig;

/// The hip torques and the hip force as generalised forces, `τ = B u + J_hip,xᵀ F`, and their
/// derivative in `q` (only the hip force's depends on q: `J_hip,x = (l1 cos q1, 0, 0)` by
/// eq 3, so `∂τ₁/∂q1 = −l1 sin q1 F = −x_hip F`).
fn generalised_forces<M: Model>(tr: &Trig, u: &Vector2<f64>, f: f64) -> (Vector3<f64>, f64) {
    if f == 0.0 {
        return (torque(u), 0.0);
    }
    let j = M::point_jacobians(tr)[point::HIP];
    let hip_x = M::points(tr)[point::HIP][0];
    (torque(u) + j.row(0).transpose() * f, -hip_x * f)
}

/// The swing-phase vector field `f(x, u) = (q̇, M⁻¹(B u + J_hip,xᵀ F − C q̇ − G))` (eq 18 with
/// the walker's hip force `F`), for applied (saturated) torques `u`.
pub fn swing_field<M: Model>(x: &State, u: &Vector2<f64>, hip_force: f64) -> State {
    let (q, dq) = split_state(x);
    let tr = Trig::new(&q);
    let (m, h) = M::mass_and_bias(&tr, &dq);
    let (tau, _) = generalised_forces::<M>(&tr, u, hip_force);
    let ddq = Ldlt3::new_unchecked(&m).solve(&(tau - h));
    State::new(dq[0], dq[1], dq[2], ddq[0], ddq[1], ddq[2])
}

/// `f(x, u)` of [`swing_field`] with `∂f/∂x` (6×6) and `∂f/∂u` (6×2), from the generated
/// partials of the inverse dynamics: `∂q̈/∂x = M⁻¹(∂τ/∂x − ∂ID/∂x)`, `∂q̈/∂u = M⁻¹ B`.
pub fn swing_field_jacobian<M: Model>(
    x: &State,
    u: &Vector2<f64>,
    hip_force: f64,
) -> (State, Matrix6<f64>, Matrix6x2<f64>) {
    let (q, dq) = split_state(x);
    let tr = Trig::new(&q);
    let (m, h) = M::mass_and_bias(&tr, &dq);
    let (tau, dtau1_dq1) = generalised_forces::<M>(&tr, u, hip_force);
    let lm = Ldlt3::new_unchecked(&m);
    let ddq = lm.solve(&(tau - h));
    let (id_q, id_dq) = M::inverse_dynamics_partials(&tr, &dq, &ddq);
    let mut dtau = Matrix3::zeros();
    dtau[(0, 0)] = dtau1_dq1;
    let mut rhs = SMatrix::<f64, 3, 8>::zeros();
    rhs.fixed_view_mut::<3, 3>(0, 0).copy_from(&(dtau - id_q));
    rhs.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-id_dq));
    rhs.fixed_view_mut::<3, 2>(0, 6).copy_from(&actuation());
    let sol = lm.solve_matrix(&rhs);
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    a.fixed_view_mut::<3, 6>(3, 0)
        .copy_from(&sol.fixed_view::<3, 6>(0, 0));
    let mut b = Matrix6x2::zeros();
    b.fixed_view_mut::<3, 2>(3, 0)
        .copy_from(&sol.fixed_view::<3, 2>(0, 6));
    let f = State::new(dq[0], dq[1], dq[2], ddq[0], ddq[1], ddq[2]);
    (f, a, b)
}

/// The closed-loop field and its Jacobian `J = ∂f/∂x + ∂f/∂u · S ∂u/∂x` at `(t, x)` of step
/// `step` under `ctrl`, with the walker's saturation at `u_max` (`S` zeroes the rows of
/// saturated torques).
pub fn closed_loop_jacobian<M: Model, C: Controller + ?Sized>(
    ctrl: &mut C,
    t: f64,
    x: &State,
    step: usize,
    u_max: f64,
    hip_force: f64,
) -> (State, Matrix6<f64>) {
    let raw = ctrl.control(t, x, step);
    let u = saturate(raw, u_max);
    let (f, a, b) = swing_field_jacobian::<M>(x, &u, hip_force);
    let mut du = ctrl.control_jacobian(t, x, step);
    for i in 0..2 {
        if raw[i].abs() > u_max {
            du.row_mut(i).fill(0.0);
        }
    }
    (f, a + b * du)
}

/// The end of a flow at a guard with its sensitivity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedFlow<const N: usize> {
    /// Time of the guard crossing (from 0).
    pub t: f64,
    /// The state there.
    pub x: SVector<f64, N>,
    /// `Φ = ∂x(t)/∂x(0)` at that (fixed) time: the variational equations' solution.
    pub phi: SMatrix<f64, N, N>,
    /// Work of the integration.
    pub stats: Stats,
}

/// Why a flow did not reach its guard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FlowError {
    /// No crossing before the end time.
    #[error("the guard was not reached in time")]
    Timeout,
    /// The integration failed (non-finite state, step too small or the evaluation budget).
    #[error("the integration of the variational equations failed")]
    Integration,
}

/// Integrates `ẋ = f(t, x)` together with its variational equation `Φ̇ = J(t, x) Φ`, `Φ(0) =
/// I`, from `x0` at `t = 0` to the first crossing of `guard(x) = 0` in `direction` (before
/// `t_max`), with `field(t, x) = (f, J)`. `K` must be `N + N²` (the stacked state: `x`, then
/// `Φ` column by column). With `control_phi` the error control covers `Φ` too; without, `Φ`
/// is integrated by the same stages as quadrature states (see
/// [`Dopri5::with_quadratures`]): the steps taken, the event and so `x` are exactly those of
/// the flow alone, and `Φ` gets the accuracy of those steps — as good where `J` is smooth,
/// and several times cheaper where `J` jumps (a controller read piecewise in phase), though
/// less accurate there. Quadratures declared on `solver` are replaced.
pub fn flow_to_guard<const N: usize, const K: usize, F, G>(
    solver: &Dopri5,
    mut field: F,
    guard: G,
    direction: Direction,
    x0: &SVector<f64, N>,
    t_max: f64,
    control_phi: bool,
) -> Result<GuardedFlow<N>, FlowError>
where
    F: FnMut(f64, &SVector<f64, N>) -> (SVector<f64, N>, SMatrix<f64, N, N>),
    G: Fn(&SVector<f64, N>) -> f64,
{
    assert_eq!(K, N + N * N, "the stacked state holds x and Φ");
    let head = |y: &SVector<f64, K>| -> SVector<f64, N> { y.fixed_rows::<N>(0).into_owned() };
    let phi_of = |y: &SVector<f64, K>| -> SMatrix<f64, N, N> {
        SMatrix::<f64, N, N>::from_column_slice(&y.as_slice()[N..])
    };
    let rhs = |t: f64, y: &SVector<f64, K>| -> SVector<f64, K> {
        let (f, j) = field(t, &head(y));
        let dphi = j * phi_of(y);
        let mut out = SVector::<f64, K>::zeros();
        out.fixed_rows_mut::<N>(0).copy_from(&f);
        out.as_mut_slice()[N..].copy_from_slice(dphi.as_slice());
        out
    };
    let mut y0 = SVector::<f64, K>::zeros();
    y0.fixed_rows_mut::<N>(0).copy_from(x0);
    y0.as_mut_slice()[N..].copy_from_slice(SMatrix::<f64, N, N>::identity().as_slice());
    let events = event(
        move |_t, y: &SVector<f64, K>| guard(&head(y)),
        direction,
        true,
    );
    let n_quad = if control_phi { 0 } else { N * N };
    let sol = solver
        .with_quadratures(n_quad)
        .solve(rhs, 0.0, y0, t_max, Hooks::new().events(events))
        .map_err(|_| FlowError::Integration)?;
    match sol.outcome {
        Outcome::Event { .. } => Ok(GuardedFlow {
            t: sol.t,
            x: head(&sol.x),
            phi: phi_of(&sol.x),
            stats: sol.stats,
        }),
        Outcome::Completed => Err(FlowError::Timeout),
        _ => Err(FlowError::Integration),
    }
}

/// The biped's swing phase of step `step` (0-based, as [`Controller::control`] counts) from
/// `x0` under `ctrl`, as the walker of `cfg` runs it (saturation, hip force, ground, step
/// timeout, evaluation budget), to the impact, with `Φ = ∂x⁻/∂x0` at fixed time, integrated
/// by the adaptive method at `rtol`, `atol` on the 42 states of `(x, Φ)` (`control_phi`: see
/// [`flow_to_guard`]).
pub fn swing_flow<M: Model, C: Controller + ?Sized>(
    cfg: &WalkConfig,
    x0: &State,
    ctrl: &mut C,
    step: usize,
    rtol: f64,
    atol: f64,
    control_phi: bool,
) -> Result<GuardedFlow<6>, FlowError> {
    let solver = Dopri5::new(rtol, atol)
        .map_err(|_| FlowError::Integration)?
        .with_max_evaluations(cfg.phase_evaluations);
    let (u_max, hip_force, ground) = (cfg.u_max, cfg.hip_force, cfg.ground);
    let field =
        |t: f64, x: &State| closed_loop_jacobian::<M, C>(ctrl, t, x, step, u_max, hip_force);
    let guard = move |x: &State| {
        let q = Vector3::new(x[0], x[1], x[2]);
        M::swing_foot(&Trig::new(&q))[1] - ground
    };
    flow_to_guard::<6, 42, _, _>(
        &solver,
        field,
        guard,
        Direction::Falling,
        x0,
        cfg.step_timeout,
        control_phi,
    )
}

/// The swing phase of [`swing_flow`] under the standard controller `ctrl`, with the
/// sensitivity to its `θ = (k1P, k2P, k1D, k2D, α)`: the state is augmented to `z = (x, θ)`
/// with `θ̇ = 0`, so that the variational equations of the 11 states give
/// `Φ = ∂z(t)/∂z(0)` whose first six rows are `(∂x/∂x0, ∂x/∂θ)` at fixed time. The field's
/// Jacobian is `[[A + B S ∂u/∂x, B S ∂u/∂θ], [0, 0]]` (`S` zeroing saturated torques).
pub fn standard_swing_flow<M: Model>(
    cfg: &WalkConfig,
    x0: &State,
    ctrl: &StandardController,
    rtol: f64,
    atol: f64,
) -> Result<GuardedFlow<11>, FlowError> {
    let solver = Dopri5::new(rtol, atol)
        .map_err(|_| FlowError::Integration)?
        .with_max_evaluations(cfg.phase_evaluations);
    let (u_max, hip_force, ground) = (cfg.u_max, cfg.hip_force, cfg.ground);
    let c = *ctrl;
    // The field of [`closed_loop_jacobian`] (the controller's saturation, then the walker's),
    // with its partials in x and θ from one evaluation of the dynamics.
    let field = move |_t: f64, z: &SVector<f64, 11>| {
        let x = State::from_fn(|i, _| z[i]);
        let raw = c.pd(&x);
        let u = saturate(saturate(raw, c.u_max), u_max);
        let (f, a, b) = swing_field_jacobian::<M>(&x, &u, hip_force);
        let (mut du_x, mut du_theta) = (c.pd_jacobian(&x), c.gain_jacobian(&x));
        for i in 0..2 {
            if raw[i].abs() > u_max {
                du_x.row_mut(i).fill(0.0);
                du_theta.row_mut(i).fill(0.0);
            }
        }
        let mut fz = SVector::<f64, 11>::zeros();
        fz.fixed_rows_mut::<6>(0).copy_from(&f);
        let mut j = SMatrix::<f64, 11, 11>::zeros();
        j.fixed_view_mut::<6, 6>(0, 0).copy_from(&(a + b * du_x));
        j.fixed_view_mut::<6, 5>(0, 6).copy_from(&(b * du_theta));
        (fz, j)
    };
    let guard = move |z: &SVector<f64, 11>| {
        let q = Vector3::new(z[0], z[1], z[2]);
        M::swing_foot(&Trig::new(&q))[1] - ground
    };
    let g = ctrl.gains.to_table();
    let mut z0 = SVector::<f64, 11>::zeros();
    z0.fixed_rows_mut::<6>(0).copy_from(x0);
    for i in 0..5 {
        z0[6 + i] = g[i];
    }
    flow_to_guard::<11, 132, _, _>(
        &solver,
        field,
        guard,
        Direction::Falling,
        &z0,
        cfg.step_timeout,
        true,
    )
}

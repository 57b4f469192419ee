//! The linearised hybrid walk against finite differences of the simulation: the closed-loop
//! vector field's Jacobian, the saltation matrix across the event (event time included), the
//! swing phase's variational equations, and a bouncing ball whose multipliers are known in
//! closed form.

use biped_dynamics::generated::{HeavyTorso, ThreeLink};
use biped_dynamics::{Model, State};
use biped_sim::control::{saturate, Controller, StandardController};
use biped_sim::impact::{saltation, saltation_matrix, section_jacobian};
use biped_sim::integrate::{Direction, Dopri5, Hooks};
use biped_sim::variational::{
    closed_loop_jacobian, flow_to_guard, swing_field, swing_field_jacobian, swing_flow,
};
use biped_sim::{row, Integrator, WalkConfig, Walker};
use nalgebra::{Matrix2, Matrix6, RowVector2, SMatrix, Vector2};

const RTOL: f64 = 1e-12;
const ATOL: f64 = 1e-14;

/// Central differences of `f` at `x`, step `h`.
fn central<const N: usize, const R: usize>(
    x: &SMatrix<f64, N, 1>,
    h: f64,
    mut f: impl FnMut(&SMatrix<f64, N, 1>) -> SMatrix<f64, R, 1>,
) -> SMatrix<f64, R, N> {
    let mut j = SMatrix::<f64, R, N>::zeros();
    for k in 0..N {
        let (mut a, mut b) = (*x, *x);
        a[k] += h;
        b[k] -= h;
        j.set_column(k, &((f(&a) - f(&b)) / (2.0 * h)));
    }
    j
}

fn rel(a: &Matrix6<f64>, b: &Matrix6<f64>) -> f64 {
    (a - b).abs().max() / b.abs().max()
}

/// A fresh copy to hand out as `&mut`.
fn copy(c: &StandardController) -> StandardController {
    *c
}

fn controller() -> StandardController {
    row("velocity-0.9").unwrap().params().controller.build()
}

fn check_field<M: Model>() {
    let x = State::from([0.2, -0.3, 0.15, 1.1, -0.7, 0.4]);
    let u = Vector2::new(7.0, -4.0);
    for hip_force in [0.0, 25.0] {
        let (f, a, b) = swing_field_jacobian::<M>(&x, &u, hip_force);
        assert_eq!(f, swing_field::<M>(&x, &u, hip_force));
        let na = central(&x, 1e-6, |y| swing_field::<M>(y, &u, hip_force));
        let nb = central(&u, 1e-6, |v| swing_field::<M>(&x, v, hip_force));
        assert!(
            rel(&a, &na) < 1e-8,
            "{} F={hip_force}: {a} vs {na}",
            M::NAME
        );
        assert!((b - nb).abs().max() < 1e-8 * nb.abs().max());
    }
    // Without hip force the field is the walker's forward dynamics.
    let ddq = biped_sim::walk::swing_dynamics::<M>(
        &x.fixed_rows::<3>(0).into_owned(),
        &x.fixed_rows::<3>(3).into_owned(),
        &u,
    );
    let f = swing_field::<M>(&x, &u, 0.0);
    assert!((f.fixed_rows::<3>(3) - ddq).abs().max() < 1e-12);
}

#[test]
fn swing_field_jacobian_matches_finite_differences() {
    check_field::<ThreeLink>();
    check_field::<HeavyTorso>();
}

/// The closed-loop field of the standard controller with the walker's saturation.
fn closed_loop(c: &StandardController, x: &State) -> State {
    let u = saturate(copy(c).control(0.0, x, 0), 30.0);
    swing_field::<ThreeLink>(x, &u, 0.0)
}

/// The flow of the closed loop for `t` seconds (no events).
fn flow(c: &StandardController, x: &State, t: f64) -> State {
    let s = Dopri5::new(RTOL, ATOL).unwrap();
    let rhs = |_t: f64, y: &State| closed_loop(c, y);
    s.solve(rhs, 0.0, *x, t, Hooks::new()).unwrap().x
}

fn config() -> WalkConfig {
    WalkConfig {
        steps: 1,
        integrator: Integrator::Dopri {
            rtol: RTOL,
            atol: ATOL,
        },
        ..WalkConfig::default()
    }
}

#[test]
fn saltation_matrix_matches_the_simulated_impact_with_its_event_time() {
    let c = controller();
    let walker = Walker::<ThreeLink>::new(config()).unwrap();
    let x0 = row("velocity-0.9").unwrap().params().x0();
    let nominal = walker.run(&x0, &mut copy(&c));
    let t_e = nominal.steps[0].duration;
    // A state 5 ms before the guard, and the post-impact state 5 ms after it.
    let (before, after) = (0.005, 0.005);
    let x_b = flow(&c, &x0, t_e - before);
    // x_b ↦ the state `before + after` later, across the impact located by the simulator.
    let across = |y: &State| -> State {
        let w = walker.run(y, &mut copy(&c));
        let s = &w.steps[0];
        flow(&c, &State::from(s.x_plus), before + after - s.duration)
    };
    let fd = central(&x_b, 1e-6, across);
    // Prediction: Φ⁺(after) Ξ Φ⁻(before), the smooth flows' Jacobians by finite differences.
    let x_minus = State::from(nominal.steps[0].x_minus);
    let u_minus = saturate(copy(&c).control(0.0, &x_minus, 0), 30.0);
    let x_plus = State::from(nominal.steps[0].x_plus);
    let u_plus = saturate(copy(&c).control(0.0, &x_plus, 1), 30.0);
    let lin = saltation::<ThreeLink>(&x_minus, &u_minus, &u_plus, 0.0).unwrap();
    assert!((lin.x_plus - x_plus).abs().max() < 1e-12);
    let phi_minus = central(&x_b, 1e-6, |y| flow(&c, y, before));
    let phi_plus = central(&x_plus, 1e-6, |y| flow(&c, y, after));
    let predicted = phi_plus * lin.saltation * phi_minus;
    let err = rel(&predicted, &fd);
    assert!(err < 1e-5, "relative error {err:e}\n{predicted}\n{fd}");
    // The event-time term matters: DΔ alone is far off.
    let without = phi_plus * lin.impact.jacobian * phi_minus;
    assert!(rel(&without, &fd) > 1e-2);
}

#[test]
fn variational_equations_match_finite_differences_of_the_swing_phase() {
    let c = controller();
    let cfg = config();
    let walker = Walker::<ThreeLink>::new(cfg).unwrap();
    let x0 = row("velocity-0.9").unwrap().params().x0();
    let fl = swing_flow::<ThreeLink, _>(&cfg, &x0, &mut copy(&c), 0, RTOL, ATOL, true).unwrap();
    // Φ as quadratures (steps of x alone) is as accurate for this smooth field.
    let quad = swing_flow::<ThreeLink, _>(&cfg, &x0, &mut copy(&c), 0, RTOL, ATOL, false).unwrap();
    assert!((quad.x - fl.x).abs().max() < 1e-9);
    assert!(
        rel(&quad.phi, &fl.phi) < 1e-7,
        "{:e}",
        rel(&quad.phi, &fl.phi)
    );
    let nominal = walker.run(&x0, &mut copy(&c));
    assert!((fl.t - nominal.steps[0].duration).abs() < 1e-9);
    assert!((fl.x - State::from(nominal.steps[0].x_minus)).abs().max() < 1e-8);
    // Φ is the Jacobian of the flow at the fixed time t_e.
    // Its entries reach 1e4 (the start is far from the cycle): a small step.
    let fd = central(&x0, 1e-7, |y| flow(&c, y, fl.t));
    let err = rel(&fl.phi, &fd);
    assert!(err < 1e-6, "relative error {err:e}");
    // The closed-loop Jacobian's default (finite differences of the controller) agrees with
    // the standard controller's closed form.
    struct Fd(StandardController);
    impl Controller for Fd {
        fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
            self.0.control(t, x, step)
        }
    }
    let (_, exact) = closed_loop_jacobian::<ThreeLink, _>(&mut copy(&c), 0.0, &x0, 0, 30.0, 0.0);
    let (_, by_fd) = closed_loop_jacobian::<ThreeLink, _>(&mut Fd(c), 0.0, &x0, 0, 30.0, 0.0);
    assert!(rel(&by_fd, &exact) < 1e-6);
}

/// A ball under gravity bouncing on the floor z = 0 with restitution `e` and a kick `k`:
/// `v⁺ = −e v⁻ + k`. On the section just after a bounce the step map is `v ↦ e v + k` (the
/// flight returns the ball at the speed it left), fixed point `v* = k / (1 − e)`; with the
/// height as second coordinate (the section's image is `z = 0`) the multipliers are `e` and 0.
/// The monodromy matrix `Ξ Φ(T)` has `e` and the trivial multiplier 1 instead.
#[test]
fn bouncing_ball_multipliers_are_known_in_closed_form() {
    let (g, e, k) = (9.81, 0.6, 2.0);
    let v_star = k / (1.0 - e);
    let field = |_t: f64, x: &SMatrix<f64, 2, 1>| {
        (
            SMatrix::<f64, 2, 1>::new(x[1], -g),
            Matrix2::new(0.0, 1.0, 0.0, 0.0),
        )
    };
    let solver = Dopri5::new(RTOL, ATOL).unwrap();
    // Start just after a bounce: the guard z = 0 holds at t = 0 but is left upwards.
    let x0 = SMatrix::<f64, 2, 1>::new(0.0, v_star);
    let fl = flow_to_guard::<2, 6, _, _>(
        &solver,
        field,
        |x| x[0],
        Direction::Falling,
        &x0,
        10.0,
        true,
    )
    .unwrap();
    assert!((fl.t - 2.0 * v_star / g).abs() < 1e-9);
    assert!((fl.x[1] + v_star).abs() < 1e-9);
    let d_delta = Matrix2::new(1.0, 0.0, 0.0, -e);
    let grad = RowVector2::new(1.0, 0.0);
    let f_minus = field(0.0, &fl.x).0;
    let x_plus = d_delta * fl.x + SMatrix::<f64, 2, 1>::new(0.0, k);
    assert!((x_plus[1] - v_star).abs() < 1e-9);
    let f_plus = field(0.0, &x_plus).0;
    let p = section_jacobian(&d_delta, &grad, &f_minus) * fl.phi;
    // Closed form: v⁺ = e sqrt(v0² + 2 g z0) + k, so ∂v⁺/∂z0 = e g / v0, ∂v⁺/∂v0 = e.
    let exact = Matrix2::new(0.0, 0.0, e * g / v_star, e);
    assert!((p - exact).abs().max() < 1e-8, "{p}");
    let mut m: Vec<f64> = p.complex_eigenvalues().iter().map(|l| l.re).collect();
    m.sort_by(f64::total_cmp);
    assert!(m[0].abs() < 1e-8 && (m[1] - e).abs() < 1e-8, "{m:?}");
    let monodromy = saltation_matrix(&d_delta, &grad, &f_minus, &f_plus) * fl.phi;
    let mut m: Vec<f64> = monodromy
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .collect();
    m.sort_by(f64::total_cmp);
    assert!(
        (m[0] - e).abs() < 1e-8 && (m[1] - 1.0).abs() < 1e-8,
        "{m:?}"
    );
}

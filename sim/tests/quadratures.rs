//! Quadrature states: integrated with the motion, excluded from the adaptive error control.

use biped_sim::integrate::{
    event, Direction, Dopri5, FixedMethod, FixedStep, Hooks, IntegrateError, Outcome,
};
use nalgebra::SVector;

type X2 = SVector<f64, 2>;
type X3 = SVector<f64, 3>;

/// Oscillator q̈ = −q with the quadrature w = ∫ v² dt (exactly t/2 − sin 2t / 4 from q = 1).
fn f3(_t: f64, x: &X3) -> X3 {
    X3::new(x[1], -x[0], x[1] * x[1])
}

fn f2(_t: f64, x: &X2) -> X2 {
    X2::new(x[1], -x[0])
}

fn exact_w(t: f64) -> f64 {
    t / 2.0 - (2.0 * t).sin() / 4.0
}

#[test]
fn dopri_takes_the_steps_of_the_problem_without_the_quadrature() {
    let s = Dopri5::new(1e-8, 1e-10).unwrap();
    let a = s
        .solve(f2, 0.0, X2::new(1.0, 0.0), 7.0, Hooks::new())
        .unwrap();
    let b = s
        .with_quadratures(1)
        .solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 7.0, Hooks::new())
        .unwrap();
    assert_eq!(a.stats.n_accepted, b.stats.n_accepted);
    assert_eq!(a.stats.n_rejected, b.stats.n_rejected);
    assert_eq!(a.x[0], b.x[0]);
    assert_eq!(a.x[1], b.x[1]);
    // As accurate as the states themselves.
    let state_err = (b.x[0] - 7f64.cos()).abs().max((b.x[1] + 7f64.sin()).abs());
    let w_err = (b.x[2] - exact_w(7.0)).abs();
    assert!(
        w_err < 1e-7 && w_err < 5.0 * state_err,
        "w error {w_err:e}, state error {state_err:e}"
    );
    // Without the declaration, the quadrature takes part in the error control.
    let c = s
        .solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 7.0, Hooks::new())
        .unwrap();
    assert_ne!(
        c.stats.n_accepted + c.stats.n_rejected,
        b.stats.n_accepted + b.stats.n_rejected
    );
}

#[test]
fn dopri_quadrature_at_an_event() {
    // q reaches 0 at π/2: w = π/4 there.
    let s = Dopri5::new(1e-10, 1e-12).unwrap().with_quadratures(1);
    let hooks = Hooks::new().events(event(|_t, x: &X3| x[0], Direction::Falling, true));
    let sol = s
        .solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 10.0, hooks)
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Event { index: 0 });
    assert!((sol.x[2] - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
}

#[test]
fn semi_implicit_with_a_quadrature() {
    // N = 3: (q, v) plus one quadrature, advanced by explicit Euler.
    let dt = 1e-4;
    let s = FixedStep::new(FixedMethod::SemiImplicitEuler, dt).unwrap();
    assert_eq!(
        s.solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 1.0, Hooks::new())
            .unwrap_err(),
        IntegrateError::OddDimension(3)
    );
    let s = s.with_quadratures(1);
    let b = s
        .solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 3.0, Hooks::new())
        .unwrap();
    let a = FixedStep::new(FixedMethod::SemiImplicitEuler, dt)
        .unwrap()
        .solve(f2, 0.0, X2::new(1.0, 0.0), 3.0, Hooks::new())
        .unwrap();
    assert_eq!((a.x[0], a.x[1]), (b.x[0], b.x[1]));
    assert!((b.x[2] - exact_w(3.0)).abs() < 1e-3, "{}", b.x[2]);
    // One step by hand: w₁ = w₀ + h·v₀².
    let one = s
        .solve(f3, 0.0, X3::new(1.0, 0.5, 2.0), dt, Hooks::new())
        .unwrap();
    assert_eq!(one.x[2], 2.0 + dt * 0.25);
    assert_eq!(one.x[1], 0.5 - dt);
    assert_eq!(one.x[0], 1.0 + dt * one.x[1]);
}

#[test]
fn rk4_integrates_the_quadrature_like_any_state() {
    let s = FixedStep::new(FixedMethod::Rk4, 1e-3).unwrap();
    let a = s
        .solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 2.0, Hooks::new())
        .unwrap();
    let b = s
        .with_quadratures(1)
        .solve(f3, 0.0, X3::new(1.0, 0.0, 0.0), 2.0, Hooks::new())
        .unwrap();
    assert_eq!(a.x, b.x);
    assert!((b.x[2] - exact_w(2.0)).abs() < 1e-10);
}

#[test]
fn too_many_quadratures() {
    let r = Dopri5::new(1e-6, 1e-9).unwrap().with_quadratures(4).solve(
        f3,
        0.0,
        X3::zeros(),
        1.0,
        Hooks::new(),
    );
    assert_eq!(
        r.unwrap_err(),
        IntegrateError::TooManyQuadratures { n_quad: 4, n: 3 }
    );
    let r = FixedStep::new(FixedMethod::Rk4, 1e-3)
        .unwrap()
        .with_quadratures(4)
        .solve(f3, 0.0, X3::zeros(), 1.0, Hooks::new());
    assert!(r.is_err());
}

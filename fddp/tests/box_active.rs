//! Active control bounds: clamped controls sit exactly on the bound, the feedback gains
//! vanish in the clamped directions, and the result satisfies the KKT conditions of the
//! control-bounded problem.

mod common;

use box_fddp::{BoxFddp, ShootingProblem, Vector};
use common::{double_integrator, riccati};

const N: usize = 60;
const UMAX: f64 = 0.6;

fn solve(infeasible: bool, tight: bool) -> BoxFddp<4, 2, common::Lq<4, 2>, common::LqTerminal<4>> {
    let (models, term, x0) = double_integrator(N, UMAX);
    let mut solver = BoxFddp::new(ShootingProblem::new(x0, models, term));
    if tight {
        // Crocoddyl's th_stop = 5e-5 bounds the expected improvement (absolute), and its QP
        // stops at ‖g‖∞ ≤ 1e-5 (returning the sign-flipped warm start k_t when the
        // gradient is already small): tighten both so that the KKT residual is small.
        solver.settings_mut().th_stop = 1e-12;
        solver.settings_mut().qp.th_grad = 1e-12;
    }
    let us0 = vec![Vector::<2>::zeros(); N];
    let xs0 = if infeasible {
        vec![x0; N + 1]
    } else {
        solver.problem_mut().rollout(&us0)
    };
    let s = solver.solve(&xs0, &us0, !infeasible);
    assert!(s.converged, "{s:?}");
    solver
}

/// Gradient of the single-shooting cost `J(u)` by the adjoint recursion.
fn control_gradient(
    solver: &BoxFddp<4, 2, common::Lq<4, 2>, common::LqTerminal<4>>,
) -> Vec<Vector<2>> {
    let p = solver.problem();
    let (xs, us) = (solver.xs(), solver.us());
    let term = p.terminal_model();
    let mut lam = term.qf * xs[N] + term.qfv;
    let mut g = vec![Vector::<2>::zeros(); N];
    for t in (0..N).rev() {
        let m = &p.running_models()[t];
        let lu = m.r * us[t] + m.n.tr_mul(&xs[t]) + m.rv;
        let lx = m.q * xs[t] + m.n * us[t] + m.qv;
        g[t] = lu + m.b.tr_mul(&lam);
        lam = lx + m.a.tr_mul(&lam);
    }
    g
}

fn check(solver: &BoxFddp<4, 2, common::Lq<4, 2>, common::LqTerminal<4>>, kkt_tol: f64) {
    let us = solver.us();
    let gains = solver.feedback_gains();
    let clamped = solver.clamped();

    // The bounds are really active: the unconstrained optimum violates them.
    let (models, term, x0) = double_integrator(N, f64::INFINITY);
    let (_, us_free, _) = riccati(&models, &term, &x0);
    assert!(us_free.iter().any(|u| u.amax() > UMAX * 1.5));

    let mut n_clamped = 0;
    for t in 0..N {
        for i in 0..2 {
            assert!(
                us[t][i].abs() <= UMAX,
                "u[{t}][{i}] = {} out of bounds",
                us[t][i]
            );
            if clamped[t][i] {
                n_clamped += 1;
                assert!(
                    us[t][i] == UMAX || us[t][i] == -UMAX,
                    "clamped u[{t}][{i}] = {:.17} is not on the bound",
                    us[t][i]
                );
                assert!(
                    gains[t].row(i).iter().all(|&v| v == 0.0),
                    "K[{t}] row {i} = {} should vanish",
                    gains[t].row(i)
                );
            } else {
                assert!(
                    gains[t].row(i).amax() > 0.0,
                    "free row {i} of K[{t}] is zero"
                );
            }
        }
    }
    assert!(n_clamped >= 5, "only {n_clamped} clamped controls");

    // KKT: ∂J/∂u_i = 0 on free controls, ≤ 0 at the upper bound, ≥ 0 at the lower bound.
    let g = control_gradient(solver);
    for t in 0..N {
        for i in 0..2 {
            let (u, gi) = (us[t][i], g[t][i]);
            if u == UMAX {
                assert!(
                    gi <= kkt_tol,
                    "t={t} i={i}: at upper bound with gradient {gi:e}"
                );
            } else if u == -UMAX {
                assert!(
                    gi >= -kkt_tol,
                    "t={t} i={i}: at lower bound with gradient {gi:e}"
                );
            } else {
                assert!(
                    gi.abs() < kkt_tol,
                    "t={t} i={i}: free control with gradient {gi:e}"
                );
            }
        }
    }
}

#[test]
fn active_box_from_feasible_guess() {
    check(&solve(false, true), 1e-8);
}

#[test]
fn active_box_from_infeasible_guess() {
    let solver = solve(true, true);
    check(&solver, 1e-8);
    let other = solve(false, true);
    let d = common::max_diff(solver.us(), other.us());
    assert!(d < 1e-8, "controls differ by {d:e}");
    assert!((solver.cost() - other.cost()).abs() < 1e-10 * (1.0 + other.cost().abs()));
}

#[test]
fn active_box_with_crocoddyl_tolerances() {
    // Default (Crocoddyl) settings: converged to th_stop = 5e-5 on the expected improvement.
    for infeasible in [false, true] {
        let solver = solve(infeasible, false);
        check(&solver, 2e-2);
        assert!(
            solver.records().len() < 60,
            "{} iterations",
            solver.records().len()
        );
    }
}

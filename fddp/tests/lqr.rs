//! Linear-quadratic problems: Box-FDDP must return the discrete Riccati (LQR) solution in
//! one iteration, from a feasible and from an infeasible guess.

mod common;

use box_fddp::{BoxFddp, FddpSettings, ShootingProblem, SolveStatus, Vector};
use common::{double_integrator, max_diff, riccati, Rng};

const N: usize = 60;

/// Solver without regularisation (reg 0), so that the Newton step is exactly Riccati's;
/// with Crocoddyl's default 1e-9 the controls differ by O(1e-9 / Quu) ≈ 1e-7 here.
fn unbounded_solver() -> (
    BoxFddp<4, 2, common::Lq<4, 2>, common::LqTerminal<4>>,
    Vector<4>,
) {
    let (models, term, x0) = double_integrator(N, f64::INFINITY);
    let problem = ShootingProblem::new(x0, models, term);
    let settings = FddpSettings {
        reg_init: 0.0,
        reg_min: 0.0,
        ..FddpSettings::default()
    };
    (BoxFddp::with_settings(problem, settings), x0)
}

fn reference() -> (Vec<Vector<4>>, Vec<Vector<2>>, Vec<box_fddp::Matrix<2, 4>>) {
    let (models, term, x0) = double_integrator(N, f64::INFINITY);
    riccati(&models, &term, &x0)
}

#[test]
fn unbounded_models_report_no_limits() {
    use box_fddp::RunningModel;
    let (models, _, _) = double_integrator(3, f64::INFINITY);
    assert!(!models[0].has_control_limits());
    let (models, _, _) = double_integrator(3, 1.0);
    assert!(models[0].has_control_limits());
}

#[test]
fn lqr_from_feasible_guess_in_one_iteration() {
    let (xs_ref, us_ref, k_ref) = reference();
    let (mut solver, _) = unbounded_solver();
    let us0 = vec![Vector::<2>::zeros(); N];
    let xs0 = solver.problem_mut().rollout(&us0);

    // Exactly one iteration: the full Newton step is the LQR solution.
    solver.settings_mut().max_iter = 1;
    let s = solver.solve(&xs0, &us0, true);
    assert_eq!(s.status, SolveStatus::MaxIterations);
    let r = solver.records()[0];
    assert!(r.accepted && r.steplength == 1.0, "{r:?}");
    let ex = max_diff(solver.xs(), &xs_ref);
    let eu = max_diff(solver.us(), &us_ref);
    assert!(
        ex < 1e-10 && eu < 1e-10,
        "state error {ex:e}, control error {eu:e}"
    );
    let ek = solver
        .feedback_gains()
        .iter()
        .zip(&k_ref)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    assert!(ek < 1e-9, "gain error {ek:e}");

    // A full solve converges at the next iteration (zero step) to the same point.
    solver.settings_mut().max_iter = 100;
    let s = solver.solve(&xs0, &us0, true);
    assert!(s.converged && s.iterations <= 2, "{s:?}");
    assert!(max_diff(solver.xs(), &xs_ref) < 1e-10);
    assert!(max_diff(solver.us(), &us_ref) < 1e-10);
}

#[test]
fn lqr_from_infeasible_guess_in_one_iteration() {
    let (xs_ref, us_ref, _) = reference();
    let (mut solver, x0) = unbounded_solver();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    // Random states (x_0 ≠ x0 too) and controls: large gaps everywhere.
    let xs0: Vec<Vector<4>> = (0..=N).map(|_| rng.vector::<4>(3.0)).collect();
    let us0: Vec<Vector<2>> = (0..N).map(|_| rng.vector::<2>(5.0)).collect();
    assert!((xs0[0] - x0).amax() > 0.1);

    solver.settings_mut().max_iter = 1;
    solver.solve(&xs0, &us0, false);
    let r = solver.records()[0];
    assert!(
        r.accepted && r.steplength == 1.0 && r.gap_norm > 1.0,
        "{r:?}"
    );
    assert!(solver.is_feasible(), "a full step closes all gaps");
    let ex = max_diff(solver.xs(), &xs_ref);
    let eu = max_diff(solver.us(), &us_ref);
    assert!(
        ex < 1e-10 && eu < 1e-10,
        "state error {ex:e}, control error {eu:e}"
    );
    let gap = {
        let (xs, us) = (solver.xs().to_vec(), solver.us().to_vec());
        solver.problem_mut().gap_norm(&xs, &us)
    };
    assert!(gap < 1e-12, "gap {gap:e}");

    solver.settings_mut().max_iter = 100;
    let s = solver.solve(&xs0, &us0, false);
    assert!(s.converged && s.iterations <= 2, "{s:?}");
    assert!(max_diff(solver.us(), &us_ref) < 1e-10);
    let cost_ref = {
        let (models, term, x0) = double_integrator(N, f64::INFINITY);
        let mut p = ShootingProblem::new(x0, models, term);
        p.calc(&xs_ref, &us_ref)
    };
    assert!((s.cost - cost_ref).abs() < 1e-9 * (1.0 + cost_ref.abs()));
}

#[test]
fn settings_defaults_match_crocoddyl_box_fddp() {
    let s = FddpSettings::default();
    assert_eq!(s.max_iter, 100);
    assert_eq!(s.th_stop, 5e-5);
    assert_eq!(s.th_acceptstep, 0.1);
    assert_eq!(s.th_acceptnegstep, 2.0);
    assert_eq!(s.th_grad, 1e-12);
    assert_eq!((s.th_stepdec, s.th_stepinc), (0.5, 0.01));
    assert_eq!((s.reg_init, s.reg_min, s.reg_max), (1e-9, 1e-9, 1e9));
    assert_eq!((s.reg_incfactor, s.reg_decfactor), (10.0, 10.0));
    assert_eq!(s.alphas.len(), 10);
    assert_eq!(s.alphas[9], 1.0 / 512.0);
    assert_eq!(
        (s.qp.max_iter, s.qp.th_acceptstep, s.qp.th_grad, s.qp.reg),
        (100, 0.1, 1e-5, 0.0)
    );
}

#[test]
fn lqr_with_default_regularisation_is_close() {
    let (xs_ref, us_ref, _) = reference();
    let (models, term, x0) = double_integrator(N, f64::INFINITY);
    let mut solver = BoxFddp::new(ShootingProblem::new(x0, models, term));
    let xs0 = vec![x0; N + 1];
    let us0 = vec![Vector::<2>::zeros(); N];
    let s = solver.solve(&xs0, &us0, false);
    assert!(s.converged && s.iterations <= 2, "{s:?}");
    assert!(max_diff(solver.xs(), &xs_ref) < 1e-6);
    assert!(max_diff(solver.us(), &us_ref) < 1e-6);
}

#[test]
fn expected_improvement_of_the_full_step_is_exact_on_lq_problems() {
    // On an LQ problem the full FDDP step (α = 1) from an infeasible guess is the exact
    // Newton step, and Crocoddyl's expected improvement d₁ + ½d₂ (with its gap terms
    // −Σ Vxᵀf and Σ fᵀVxx f) equals the actual cost change.
    // (For α < 1 Crocoddyl 3.2's legacy formula is not exact: its gap term dv is itself
    // proportional to α, making α(d₁ + ½αd₂) cubic in α.)
    let (mut solver, _) = unbounded_solver();
    solver.settings_mut().max_iter = 1;
    let mut rng = Rng(7);
    let xs0: Vec<Vector<4>> = (0..=N).map(|_| rng.vector::<4>(3.0)).collect();
    let us0: Vec<Vector<2>> = (0..N).map(|_| rng.vector::<2>(5.0)).collect();
    solver.solve(&xs0, &us0, false);
    let r = solver.records()[0];
    assert!(r.steplength == 1.0 && r.accepted && !r.was_feasible);
    let (a, e) = (r.actual_improvement, r.expected_improvement);
    assert!(
        (a - e).abs() < 1e-9 * (1.0 + e.abs()),
        "actual {a:e} vs expected {e:e}"
    );
    assert!(a.abs() > 1.0, "non-trivial improvement expected, got {a:e}");
}

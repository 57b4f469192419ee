//! Nonlinear problem: torque-limited pendulum swing-up. Derivative check of the model, and
//! an infeasible initial guess (x_t = x0, u_t = 0) converging to the same optimum as a
//! feasible rollout guess.

mod common;

use box_fddp::{
    check_running_model, check_terminal_model, BoxFddp, RunningData, RunningModel, ShootingProblem,
    SolveSummary, Vector,
};
use common::{max_diff, Pendulum, PendulumTerminal, Rng};

const N: usize = 100;
const DT: f64 = 0.05;
const UMAX: f64 = 4.0;

type Solver = BoxFddp<2, 1, Pendulum, PendulumTerminal>;

fn solver(x0: Vector<2>) -> Solver {
    let models = vec![Pendulum::new(DT, UMAX); N];
    let term = PendulumTerminal {
        w_theta: 100.0,
        w_omega: 10.0,
    };
    BoxFddp::new(ShootingProblem::new(x0, models, term))
}

fn print(label: &str, s: &Solver, sum: &SolveSummary) {
    eprintln!("{label}: {sum:?}");
    for r in s.records() {
        eprintln!(
            "  {:3} cost {:.10e} stop {:.3e} d1 {:.3e} step {:.4} reg {:.1e} gap {:.2e} feas {} ok {}",
            r.iter, r.cost, r.stop, r.d1, r.steplength, r.preg, r.gap_norm, r.was_feasible, r.accepted
        );
    }
}

#[test]
fn pendulum_derivatives_match_finite_differences() {
    let model = Pendulum::new(DT, UMAX);
    let term = PendulumTerminal {
        w_theta: 100.0,
        w_omega: 10.0,
    };
    let mut rng = Rng(42);
    for _ in 0..20 {
        let x = rng.vector::<2>(4.0);
        let u = rng.vector::<1>(3.0);
        let c = check_running_model(&model, &x, &u, 1e-6);
        c.assert_within(1e-8, 1e-6);
        check_terminal_model(&term, &x, 1e-6).assert_within(1e-6, 1e-6);
    }
}

/// A pendulum with a sign error in `Fx` must be caught by the checker.
struct Broken(Pendulum);

impl RunningModel<2, 1> for Broken {
    type Extra = ();
    fn create_extra(&self) {}
    fn calc(&self, d: &mut RunningData<2, 1, ()>, x: &Vector<2>, u: &Vector<1>) {
        self.0.calc(d, x, u)
    }
    fn calc_diff(&self, d: &mut RunningData<2, 1, ()>, x: &Vector<2>, u: &Vector<1>) {
        self.0.calc_diff(d, x, u);
        d.fx[(1, 0)] = -d.fx[(1, 0)];
    }
}

#[test]
fn derivative_check_detects_errors() {
    let x = Vector::<2>::new(0.4, -0.3);
    let u = Vector::<1>::new(0.5);
    let c = check_running_model(&Broken(Pendulum::new(DT, UMAX)), &x, &u, 1e-6);
    assert!(c.fx.rel() > 1e-3, "{c}");
    assert!(c.max_first_order() > 1e-3);
    assert!(c.max_second_order() < 1e-6, "{c}");
}

#[test]
#[should_panic(expected = "derivative check failed")]
fn derivative_check_assert_panics_on_errors() {
    let x = Vector::<2>::new(0.4, -0.3);
    let u = Vector::<1>::new(0.5);
    check_running_model(&Broken(Pendulum::new(DT, UMAX)), &x, &u, 1e-6).assert_within(1e-6, 1e-6);
}

fn swing_up_pair(tight: bool) -> (Solver, SolveSummary, Solver, SolveSummary) {
    // Tilted start, so that the guess x_t = x0, u_t = 0 violates the dynamics.
    let x0 = Vector::<2>::new(0.3, 0.0);
    let tighten = |s: &mut Solver| {
        if tight {
            s.settings_mut().th_stop = 1e-12;
            s.settings_mut().qp.th_grad = 1e-12;
        }
    };
    let mut a = solver(x0);
    tighten(&mut a);
    let xs0 = vec![x0; N + 1];
    let us0 = vec![Vector::<1>::zeros(); N];
    let sa = a.solve(&xs0, &us0, false);
    print("infeasible", &a, &sa);

    let mut b = solver(x0);
    tighten(&mut b);
    let xs_roll = b.problem_mut().rollout(&us0);
    let sb = b.solve(&xs_roll, &us0, true);
    print("feasible", &b, &sb);
    assert!(sa.converged && sb.converged, "{sa:?} {sb:?}");
    assert!(
        a.records()[0].gap_norm > 1e-3,
        "the first guess must be infeasible"
    );
    (a, sa, b, sb)
}

#[test]
fn swing_up_infeasible_and_feasible_guesses_agree() {
    let (a, sa, b, sb) = swing_up_pair(true);
    let du = max_diff(a.us(), b.us());
    let dx = max_diff(a.xs(), b.xs());
    eprintln!("tight: du {du:e} dx {dx:e} dcost {:e}", sa.cost - sb.cost);
    assert!(du < 1e-5 && dx < 1e-6, "du {du:e} dx {dx:e}");
    assert!((sa.cost - sb.cost).abs() < 1e-12 * sb.cost.abs());
    // The bound is active somewhere, and respected everywhere.
    assert!(a.us().iter().filter(|u| u[0].abs() == UMAX).count() >= 5);
    assert!(a.us().iter().all(|u| u[0].abs() <= UMAX));
    // Swung up.
    let xf = a.xs()[N];
    assert!(
        (xf[0] - std::f64::consts::PI).abs() < 0.05 && xf[1].abs() < 0.2,
        "{xf}"
    );
}

#[test]
fn swing_up_with_crocoddyl_tolerances() {
    let (a, sa, b, sb) = swing_up_pair(false);
    let du = max_diff(a.us(), b.us());
    eprintln!(
        "default: du {du:e} dcost {:e} iters {} {}",
        sa.cost - sb.cost,
        sa.iterations,
        sb.iterations
    );
    assert!(du < 5e-2, "du {du:e}");
    assert!((sa.cost - sb.cost).abs() < 1e-6 * sb.cost.abs());
    assert!(sa.iterations < 100 && sb.iterations < 100);
}

#[test]
fn partial_steps_close_the_gaps_geometrically() {
    let x0 = Vector::<2>::new(0.3, 0.0);
    let mut s = solver(x0);
    // Forbid the full step so that the guess stays infeasible.
    s.settings_mut().alphas = (1..10).map(|n| 1.0 / 2f64.powi(n)).collect();
    s.settings_mut().max_iter = 8;
    let xs0 = vec![x0; N + 1];
    let us0 = vec![Vector::<1>::zeros(); N];
    let sum = s.solve(&xs0, &us0, false);
    assert!(!sum.converged && !sum.is_feasible);
    print("partial", &s, &sum);
    let rec = s.records();
    assert!(rec.iter().filter(|r| r.accepted).count() >= 2);
    for w in rec.windows(2) {
        assert!(!w[0].was_feasible);
        // An accepted step of length α scales the gaps by (1 − α); a rejected one keeps them.
        let factor = if w[0].accepted {
            1.0 - w[0].steplength
        } else {
            1.0
        };
        let expected = factor * w[0].gap_norm;
        assert!(
            (w[1].gap_norm - expected).abs() <= 1e-12 * w[0].gap_norm,
            "gap {} after a step {} from gap {}",
            w[1].gap_norm,
            w[0].steplength,
            w[0].gap_norm
        );
    }
    // Continue from this infeasible point with the default settings.
    let (xs, us) = (s.xs().to_vec(), s.us().to_vec());
    let mut c = solver(x0);
    let sc = c.solve(&xs, &us, false);
    let (_, sa, _, _) = swing_up_pair(false);
    assert!(sc.converged, "{sc:?}");
    assert!(
        (sc.cost - sa.cost).abs() < 1e-5 * sa.cost,
        "{} vs {}",
        sc.cost,
        sa.cost
    );
}

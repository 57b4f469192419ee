//! `solve` performs no heap allocation once the solver is built (per-iteration records
//! are pushed into capacity reserved at construction).

mod common;

use box_fddp::{BoxFddp, ShootingProblem, Vector};
use common::{double_integrator, Pendulum, PendulumTerminal};
use test_support::count_allocations;

#[global_allocator]
static GLOBAL: test_support::CountingAllocator = test_support::CountingAllocator;

#[test]
fn solve_does_not_allocate() {
    // The counter works.
    assert_eq!(
        count_allocations(|| drop(std::hint::black_box(vec![1u8; 8]))),
        1
    );

    // Nonlinear, bounded, infeasible start: exercises every branch (unconstrained and box
    // gains, partial and full steps, regularisation changes).
    let n = 100;
    let x0 = Vector::<2>::new(0.3, 0.0);
    let models = vec![Pendulum::new(0.05, 4.0); n];
    let term = PendulumTerminal {
        w_theta: 100.0,
        w_omega: 10.0,
    };
    let mut solver = BoxFddp::new(ShootingProblem::new(x0, models, term));
    let xs0 = vec![x0; n + 1];
    let us0 = vec![Vector::<1>::zeros(); n];
    let mut summary = None;
    let allocs = count_allocations(|| summary = Some(solver.solve(&xs0, &us0, false)));
    let summary = summary.unwrap();
    assert!(summary.converged && summary.iterations > 10, "{summary:?}");
    assert_eq!(allocs, 0, "solve allocated {allocs} times");

    // LQ problem with active bounds.
    let (models, term, x0) = double_integrator(60, 0.6);
    let mut solver = BoxFddp::new(ShootingProblem::new(x0, models, term));
    let xs0 = vec![x0; 61];
    let us0 = vec![Vector::<2>::zeros(); 60];
    let allocs = count_allocations(|| {
        solver.solve(&xs0, &us0, false);
    });
    assert_eq!(allocs, 0, "solve allocated {allocs} times");
}

//! `solve` performs no heap allocation once the solver is built (per-iteration records
//! are pushed into capacity reserved at construction).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use biped_solver::{BoxFddp, ShootingProblem, Vector};
use common::{double_integrator, Pendulum, PendulumTerminal};

struct Counting;

thread_local! {
    static ENABLED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ENABLED.with(|e| e.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ENABLED.with(|e| e.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count_allocations<F: FnOnce()>(f: F) -> usize {
    COUNT.with(|c| c.set(0));
    ENABLED.with(|e| e.set(true));
    f();
    ENABLED.with(|e| e.set(false));
    COUNT.with(|c| c.get())
}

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

//! Rough timing of the adaptive integrator's own overhead: 30 "swing phases" of a cheap
//! 6-state system (three uncoupled linear oscillators) at rtol 1e-8, each ended by a terminal
//! event, so the time is nearly all integrator overhead.
//!
//! `cargo run -p biped-sim --release --example dopri5_overhead`

use std::hint::black_box;
use std::time::Instant;

use biped_sim::integrate::{event, Direction, Dopri5, Hooks};
use nalgebra::SVector;

type X = SVector<f64, 6>;

fn main() {
    let rhs = |_t: f64, x: &X| {
        X::from_column_slice(&[x[3], x[4], x[5], -9.81 * x[0], -4.0 * x[1], -x[2]])
    };
    let solver = Dopri5::new(1e-8, 1e-8).unwrap();
    let x0 = X::from_column_slice(&[0.3, 0.2, 0.1, 0.0, 0.0, 0.0]);
    let run = || {
        let mut steps = 0;
        let mut nfev = 0;
        for _ in 0..30 {
            // Event: the first oscillator swings through zero (a quarter period, 0.5 s).
            let hooks = Hooks::new()
                .events(event(|_t, x: &X| x[0], Direction::Falling, true))
                .abort(|_t: f64, x: &X| x[0].abs() > 3.0);
            let sol = solver.solve(rhs, 0.0, black_box(x0), 2.0, hooks).unwrap();
            steps += sol.stats.n_accepted;
            nfev += sol.stats.n_rhs;
            black_box(sol.x);
        }
        (steps, nfev)
    };
    let (steps, nfev) = run();
    let reps = 2000;
    let start = Instant::now();
    for _ in 0..reps {
        black_box(run());
    }
    let per = start.elapsed().as_secs_f64() / reps as f64;
    println!(
        "30 phases: {steps} steps, {nfev} rhs evaluations, {:.1} µs ({:.1} ns per rhs evaluation incl. overhead)",
        per * 1e6,
        per * 1e9 / nfev as f64
    );
}

//! Tests of the integrators of `biped_sim::integrate` (report §2.5) on problems with exact
//! solutions: convergence orders, energy behaviour, event location, dense output, argument
//! checks and non-finite outcomes.

use std::f64::consts::{FRAC_PI_2, PI};

use biped_sim::integrate::{
    dopri5_step, event, Direction, Dopri5, EventHit, Events, FixedMethod, FixedStep, Hooks,
    IntegrateError, Outcome,
};
use nalgebra::SVector;

type V2 = SVector<f64, 2>;

/// Undamped oscillator q̈ = −q.
fn osc(_t: f64, x: &V2) -> V2 {
    V2::new(x[1], -x[0])
}

fn osc_exact(t: f64) -> V2 {
    V2::new(t.cos(), -t.sin())
}

/// Least-squares slope of ln(y) against ln(x).
fn loglog_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let lx: Vec<f64> = xs.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn fixed_final_error(method: FixedMethod, dt: f64, t_end: f64) -> f64 {
    let sol = FixedStep::new(method, dt)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), t_end, Hooks::new())
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Completed);
    assert!((sol.t - t_end).abs() < 1e-12);
    assert_eq!(sol.stats.n_accepted, (t_end / dt).round() as usize);
    assert_eq!(
        sol.stats.n_rhs,
        sol.stats.n_accepted * method.rhs_per_step()
    );
    (sol.x - osc_exact(t_end)).norm()
}

fn assert_order(method: FixedMethod, dts: &[f64], t_end: f64, lo: f64, hi: f64) {
    let errs: Vec<f64> = dts
        .iter()
        .map(|&dt| fixed_final_error(method, dt, t_end))
        .collect();
    let p = loglog_slope(dts, &errs);
    assert!(
        (lo..=hi).contains(&p),
        "{method:?}: slope {p}, errors {errs:?}"
    );
    // Each halving must reduce the error (no saturation at round-off).
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "{method:?}: errors not decreasing {errs:?}");
    }
}

#[test]
fn explicit_euler_is_first_order() {
    assert_order(
        FixedMethod::ExplicitEuler,
        &[0.01, 0.005, 0.0025, 0.00125],
        2.0,
        0.95,
        1.05,
    );
}

#[test]
fn semi_implicit_euler_is_first_order() {
    assert_order(
        FixedMethod::SemiImplicitEuler,
        &[0.01, 0.005, 0.0025, 0.00125],
        2.0,
        0.95,
        1.05,
    );
}

#[test]
fn rk4_is_fourth_order() {
    assert_order(FixedMethod::Rk4, &[0.1, 0.05, 0.025, 0.0125], 2.0, 3.9, 4.1);
}

#[test]
fn dormand_prince_fifth_order_at_fixed_steps() {
    // The propagated solution of the pair, run at fixed steps: global error O(h^5).
    let t_end: f64 = 2.0;
    let hs = [0.2, 0.1, 0.05, 0.025];
    let mut errs = Vec::new();
    for &h in &hs {
        let mut f = osc;
        let mut x = V2::new(1.0, 0.0);
        let n = (t_end / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            let fx = f(t, &x);
            x = dopri5_step(&mut f, t, &x, &fx, h).x_new;
        }
        errs.push((x - osc_exact(t_end)).norm());
    }
    let p = loglog_slope(&hs, &errs);
    assert!((4.8..=5.3).contains(&p), "slope {p}, errors {errs:?}");
}

#[test]
fn dormand_prince_local_error_estimate_and_dense_output_orders() {
    // From the exact state, one step of size h: the embedded error estimate (difference to the
    // 4th-order solution) and the dense output at mid-step (4th-order interpolant) both have
    // local errors O(h^5); the 5th-order solution's local error is O(h^6).
    let hs = [0.4, 0.2, 0.1, 0.05];
    let (mut est, mut mid, mut end) = (Vec::new(), Vec::new(), Vec::new());
    let t0 = 0.3;
    for &h in &hs {
        let mut f = osc;
        let x = osc_exact(t0);
        let st = dopri5_step(&mut f, t0, &x, &osc(t0, &x), h);
        est.push(st.err.norm());
        mid.push((st.dense().eval(t0 + 0.5 * h) - osc_exact(t0 + 0.5 * h)).norm());
        end.push((st.x_new - osc_exact(t0 + h)).norm());
    }
    let (pe, pm, pn) = (
        loglog_slope(&hs, &est),
        loglog_slope(&hs, &mid),
        loglog_slope(&hs, &end),
    );
    assert!(
        (4.7..=5.3).contains(&pe),
        "error estimate slope {pe}: {est:?}"
    );
    assert!(
        (4.7..=5.3).contains(&pm),
        "dense output slope {pm}: {mid:?}"
    );
    assert!((5.7..=6.3).contains(&pn), "local error slope {pn}: {end:?}");
}

#[test]
fn adaptive_work_precision_is_fifth_order() {
    // Tightening rtol: global error against the number of steps falls like n^-5.
    let mut steps = Vec::new();
    let mut errs = Vec::new();
    for rtol in [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let sol = Dopri5::new(rtol, rtol * 1e-3)
            .unwrap()
            .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, Hooks::new())
            .unwrap();
        assert_eq!(sol.outcome, Outcome::Completed);
        assert_eq!(sol.t, 10.0);
        // FSAL: f(t0), one for the initial step, then 6 per attempted step.
        assert_eq!(
            sol.stats.n_rhs,
            2 + 6 * (sol.stats.n_accepted + sol.stats.n_rejected)
        );
        steps.push(sol.stats.n_accepted as f64);
        errs.push((sol.x - osc_exact(10.0)).norm());
    }
    let p = loglog_slope(&steps, &errs);
    assert!(
        (-6.0..=-4.2).contains(&p),
        "slope {p}: steps {steps:?}, errors {errs:?}"
    );
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "errors not decreasing: {errs:?}");
    }
}

#[test]
fn explicit_euler_gains_energy() {
    // On q̈ = −q every explicit Euler step multiplies the energy by exactly 1 + h².
    let h = 0.1;
    let mut energies = Vec::new();
    let obs = |_t: f64, x: &V2| energies.push(0.5 * x.norm_squared());
    let sol = FixedStep::new(FixedMethod::ExplicitEuler, h)
        .unwrap()
        .solve(
            osc,
            0.0,
            V2::new(1.0, 0.0),
            10.0,
            Hooks::new().observe(h, obs),
        )
        .unwrap();
    assert_eq!(energies.len(), 101);
    for w in energies.windows(2) {
        assert!(w[1] > w[0]);
        assert!((w[1] / w[0] - (1.0 + h * h)).abs() < 1e-12);
    }
    let gain = 0.5 * sol.x.norm_squared() / 0.5;
    assert!((gain - (1.0 + h * h).powi(100)).abs() < 1e-10, "{gain}");
    assert!(gain > 2.7);
}

#[test]
fn semi_implicit_euler_energy_stays_bounded() {
    // 1000 periods at dt = 0.1: the modified energy q² + v² − h·q·v is conserved exactly (the
    // method is symplectic), so E = (q² + v²)/2 oscillates within a band of relative width
    // ~h/2 and does not drift.
    let h = 0.1;
    let t_end = 2000.0 * PI;
    let mut max_dev: f64 = 0.0;
    let mut max_inv_err: f64 = 0.0;
    let mut first_half_max: f64 = 0.0;
    let obs = |t: f64, x: &V2| {
        let dev = (0.5 * x.norm_squared() / 0.5 - 1.0).abs();
        max_dev = max_dev.max(dev);
        if t < t_end / 2.0 {
            first_half_max = first_half_max.max(dev);
        }
        max_inv_err = max_inv_err.max((x[0] * x[0] + x[1] * x[1] - h * x[0] * x[1] - 1.0).abs());
    };
    let sol = FixedStep::new(FixedMethod::SemiImplicitEuler, h)
        .unwrap()
        .solve(
            osc,
            0.0,
            V2::new(1.0, 0.0),
            t_end,
            Hooks::new().observe(h, obs),
        )
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Completed);
    assert!(sol.stats.n_accepted > 60_000);
    assert!(max_inv_err < 1e-10, "modified energy error {max_inv_err}");
    assert!(
        max_dev <= h / (2.0 - h) + 1e-9,
        "energy deviation {max_dev}"
    );
    assert!(
        max_dev - first_half_max < 1e-6,
        "energy band grows: {first_half_max} -> {max_dev}"
    );
    // Contrast: explicit Euler over the same horizon gains energy without bound.
    let euler = FixedStep::new(FixedMethod::ExplicitEuler, h)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 20.0 * PI, Hooks::new())
        .unwrap();
    assert!(euler.x.norm_squared() > 100.0);
}

#[test]
fn adaptive_event_oscillator_zero_crossing() {
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Falling, true));
    let sol = Dopri5::new(1e-12, 1e-12)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Event { index: 0 });
    assert!(sol.hit_event());
    assert!(
        (sol.t - FRAC_PI_2).abs() < 1e-10,
        "event at {}, error {:e}",
        sol.t,
        sol.t - FRAC_PI_2
    );
    assert!((sol.x - V2::new(0.0, -1.0)).norm() < 1e-10, "{}", sol.x);
    assert_eq!(sol.n_events, 1);
    let hit = sol.last_event.unwrap();
    assert_eq!((hit.index, hit.t, hit.x), (0, sol.t, sol.x));

    // Rising direction: the first upward crossing is at 3π/2.
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Rising, true));
    let sol = Dopri5::new(1e-12, 1e-12)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert!((sol.t - 1.5 * PI).abs() < 1e-10, "{}", sol.t);
}

#[test]
fn adaptive_event_falling_ball_is_exact() {
    // z̈ = −g from z = 10 at rest: the ground is reached at √(2·10/g). The solution is a
    // quadratic, reproduced exactly by the method and its dense output, so only the root
    // finder's tolerance remains.
    let g = 9.81;
    let f = move |_t: f64, x: &V2| V2::new(x[1], -g);
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Falling, true));
    let sol = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .solve(f, 0.0, V2::new(10.0, 0.0), 5.0, hooks)
        .unwrap();
    let t_exact = (2.0 * 10.0 / g).sqrt();
    assert_eq!(sol.outcome, Outcome::Event { index: 0 });
    assert!(
        (sol.t - t_exact).abs() < 1e-12,
        "error {:e}",
        sol.t - t_exact
    );
    assert!((sol.x[1] + g * t_exact).abs() < 1e-10);
}

#[test]
fn fixed_step_events_by_restepping() {
    // RK4 reproduces the falling ball exactly, so re-stepping locates the time exactly.
    let g = 9.81;
    let ball = move |_t: f64, x: &V2| V2::new(x[1], -g);
    let t_exact = (2.0 * 10.0 / g).sqrt();
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Falling, true));
    let sol = FixedStep::new(FixedMethod::Rk4, 0.1)
        .unwrap()
        .solve(ball, 0.0, V2::new(10.0, 0.0), 5.0, hooks)
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Event { index: 0 });
    assert!(
        (sol.t - t_exact).abs() < 1e-12,
        "error {:e}",
        sol.t - t_exact
    );
    assert!(sol.x[0].abs() < 1e-11);

    // Oscillator with RK4 at dt = 0.01: the event time is as accurate as the method.
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Falling, true));
    let sol = FixedStep::new(FixedMethod::Rk4, 0.01)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert!(
        (sol.t - FRAC_PI_2).abs() < 1e-9,
        "error {:e}",
        sol.t - FRAC_PI_2
    );

    // Explicit Euler: the event state is the method's own state after a shortened step, so
    // g vanishes there to the root tolerance (g is linear in the step for Euler).
    for method in [FixedMethod::ExplicitEuler, FixedMethod::SemiImplicitEuler] {
        let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Falling, true));
        let sol = FixedStep::new(method, 0.05)
            .unwrap()
            .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
            .unwrap();
        assert_eq!(sol.outcome, Outcome::Event { index: 0 });
        assert!(sol.x[0].abs() < 1e-11, "{method:?}: g = {}", sol.x[0]);
        assert!((sol.t - FRAC_PI_2).abs() < 0.05, "{method:?}: {}", sol.t);
    }
}

#[test]
fn non_terminal_and_multiple_events() {
    // q = cos t crosses zero at π/2, 3π/2, 5π/2 in [0, 10]: three non-terminal events.
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Either, false));
    let sol = Dopri5::new(1e-10, 1e-12)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Completed);
    assert_eq!(sol.n_events, 3);
    assert!((sol.last_event.unwrap().t - 2.5 * PI).abs() < 1e-9);

    // Two functions: [q (non-terminal), v + 1/2 (terminal, falling)]. v = −sin t falls through
    // −1/2 at π/6, before q's first zero, so the run stops there and q's crossing never counts.
    let ev = Events::new(
        |_t: f64, x: &V2| [x[0], x[1] + 0.5],
        [Direction::Either, Direction::Falling],
        [false, true],
    );
    let sol = Dopri5::new(1e-10, 1e-12)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, Hooks::new().events(ev))
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Event { index: 1 });
    assert!((sol.t - PI / 6.0).abs() < 1e-9);
    assert_eq!(sol.n_events, 1);

    // Same with a fixed-step method.
    let ev = Events::new(
        |_t: f64, x: &V2| [x[0], x[1] + 0.5],
        [Direction::Either, Direction::Falling],
        [false, true],
    );
    let sol = FixedStep::new(FixedMethod::Rk4, 0.01)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, Hooks::new().events(ev))
        .unwrap();
    assert!(matches!(sol.last_event, Some(EventHit { index: 1, .. })));
    assert!((sol.t - PI / 6.0).abs() < 1e-9);

    // Starting on the event surface does not fire: g = q − 1 starts at 0 and stays ≤ 0.
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0] - 1.0, Direction::Falling, true));
    let sol = Dopri5::new(1e-8, 1e-10)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert_eq!((sol.outcome, sol.n_events), (Outcome::Completed, 0));
}

#[test]
fn dense_output_observer_accuracy_and_times() {
    let mut samples: Vec<(f64, V2)> = Vec::new();
    let obs = |t: f64, x: &V2| samples.push((t, *x));
    let sol = Dopri5::new(1e-10, 1e-12)
        .unwrap()
        .solve(
            osc,
            0.0,
            V2::new(1.0, 0.0),
            10.0,
            Hooks::new().observe(0.01, obs),
        )
        .unwrap();
    assert_eq!(samples.len(), 1001);
    // Far fewer steps than outputs: the samples come from the dense output.
    assert!(sol.stats.n_accepted < 400, "{} steps", sol.stats.n_accepted);
    let mut max_err: f64 = 0.0;
    for (k, (t, x)) in samples.iter().enumerate() {
        assert!((t - k as f64 * 0.01).abs() < 1e-12, "sample {k} at {t}");
        max_err = max_err.max((x - osc_exact(*t)).norm());
    }
    assert_eq!(samples.last().unwrap().0, 10.0);
    assert_eq!(samples.last().unwrap().1, sol.x);
    assert!(max_err < 1e-8, "dense output error {max_err:e}");

    // The observer does not change the steps taken.
    let plain = Dopri5::new(1e-10, 1e-12)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, Hooks::new())
        .unwrap();
    assert_eq!(plain.x, sol.x);
    assert_eq!(plain.stats, sol.stats);

    // Outputs stop at a terminal event.
    let mut last_t = 0.0;
    let hooks = Hooks::new()
        .events(event(|_t, x: &V2| x[0], Direction::Falling, true))
        .observe(0.1, |t: f64, _x: &V2| last_t = t);
    let sol = Dopri5::new(1e-10, 1e-12)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert!((last_t - 1.5).abs() < 1e-12 && last_t <= sol.t, "{last_t}");
}

#[test]
fn abort_check_stops_the_run() {
    let hooks = Hooks::new().abort(|_t: f64, x: &V2| x[0] < 0.0);
    let sol = Dopri5::new(1e-8, 1e-10)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Aborted);
    assert!(
        sol.x[0] < 0.0 && sol.t > FRAC_PI_2 && sol.t < FRAC_PI_2 + 0.5,
        "{}",
        sol.t
    );
    let hooks = Hooks::new().abort(|t: f64, _x: &V2| t >= 1.0);
    let sol = FixedStep::new(FixedMethod::Rk4, 0.1)
        .unwrap()
        .solve(osc, 0.0, V2::new(1.0, 0.0), 10.0, hooks)
        .unwrap();
    assert_eq!(sol.outcome, Outcome::Aborted);
    assert!((sol.t - 1.0).abs() < 1e-12);
}

#[test]
fn non_finite_states_are_outcomes() {
    // A right-hand side that turns NaN after t = 1.
    let bad = |t: f64, x: &V2| {
        if t > 1.0 {
            V2::new(f64::NAN, f64::NAN)
        } else {
            V2::new(x[1], -x[0])
        }
    };
    let sol = Dopri5::new(1e-8, 1e-10)
        .unwrap()
        .solve(bad, 0.0, V2::new(1.0, 0.0), 10.0, Hooks::new())
        .unwrap();
    assert!(
        matches!(sol.outcome, Outcome::NonFinite { .. }),
        "{:?}",
        sol.outcome
    );
    assert!(
        sol.t <= 1.0 + 1e-9 && sol.x.iter().all(|v| v.is_finite()),
        "{} {}",
        sol.t,
        sol.x
    );
    for method in [
        FixedMethod::ExplicitEuler,
        FixedMethod::SemiImplicitEuler,
        FixedMethod::Rk4,
    ] {
        let sol = FixedStep::new(method, 0.1)
            .unwrap()
            .solve(bad, 0.0, V2::new(1.0, 0.0), 10.0, Hooks::new())
            .unwrap();
        // Euler evaluates f only at step starts, so its last finite state may be at 1.1.
        assert!(
            matches!(sol.outcome, Outcome::NonFinite { .. }),
            "{method:?}"
        );
        assert!(
            sol.t >= 1.0 - 1e-9 && sol.t <= 1.1 + 1e-9,
            "{method:?}: {}",
            sol.t
        );
        assert!(sol.x.iter().all(|v| v.is_finite()));
    }
    // Finite-time blow-up ẋ = x², x(0) = 1 (singular at t = 1): ends early, no panic.
    let blow = |_t: f64, x: &SVector<f64, 1>| SVector::<f64, 1>::new(x[0] * x[0]);
    let sol = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .solve(blow, 0.0, SVector::<f64, 1>::new(1.0), 2.0, Hooks::new())
        .unwrap();
    // Like scipy, it steps just past the singularity before the step collapses (see
    // `matches_scipy_rk45`).
    assert_eq!(sol.outcome, Outcome::StepTooSmall);
    assert!(
        (sol.t - 1.0).abs() < 1e-6 && sol.x[0].is_finite(),
        "{}",
        sol.t
    );
    let sol = FixedStep::new(FixedMethod::ExplicitEuler, 0.5)
        .unwrap()
        .solve(blow, 0.0, SVector::<f64, 1>::new(1.0), 1e6, Hooks::new())
        .unwrap();
    assert!(matches!(sol.outcome, Outcome::NonFinite { .. }));
    // A non-finite initial state.
    let sol = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .solve(osc, 0.0, V2::new(f64::NAN, 0.0), 1.0, Hooks::new())
        .unwrap();
    assert_eq!(sol.outcome, Outcome::NonFinite { t_fail: 0.0 });
    assert_eq!(sol.stats.n_rhs, 0);
}

#[test]
fn bad_arguments_are_errors() {
    fn bad_arg<T: std::fmt::Debug>(r: Result<T, IntegrateError>, name: &str) {
        match r {
            Err(IntegrateError::InvalidArgument { name: n, .. }) => assert_eq!(n, name),
            other => panic!("expected invalid `{name}`, got {other:?}"),
        }
    }
    for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        bad_arg(FixedStep::new(FixedMethod::Rk4, dt), "dt");
    }
    for rtol in [0.0, -1e-6, f64::NAN, f64::INFINITY] {
        bad_arg(Dopri5::new(rtol, 1e-9), "rtol");
    }
    for atol in [-1e-9, f64::NAN, f64::INFINITY] {
        bad_arg(Dopri5::new(1e-6, atol), "atol");
    }
    let d = Dopri5::new(1e-6, 0.0).unwrap();
    bad_arg(d.with_max_step(0.0), "max_step");
    bad_arg(d.with_max_step(f64::NAN), "max_step");
    bad_arg(d.with_first_step(-1.0), "first_step");
    bad_arg(d.with_event_tol(0.0), "event_tol");
    bad_arg(
        FixedStep::new(FixedMethod::Rk4, 0.1)
            .unwrap()
            .with_event_tol(f64::NAN),
        "event_tol",
    );
    assert!(Dopri5::new(1e-20, 0.0).unwrap().rtol() >= 100.0 * f64::EPSILON);

    let x0 = V2::new(1.0, 0.0);
    bad_arg(d.solve(osc, 1.0, x0, 0.0, Hooks::new()), "t_end");
    bad_arg(d.solve(osc, f64::NAN, x0, 1.0, Hooks::new()), "t0");
    bad_arg(d.solve(osc, 0.0, x0, f64::INFINITY, Hooks::new()), "t_end");
    bad_arg(
        d.solve(
            osc,
            0.0,
            x0,
            1.0,
            Hooks::new().observe(0.0, |_t: f64, _x: &V2| {}),
        ),
        "output_period",
    );
    let rk4 = FixedStep::new(FixedMethod::Rk4, 0.1).unwrap();
    bad_arg(
        rk4.solve(
            osc,
            0.0,
            x0,
            1.0,
            Hooks::new().observe(0.15, |_t: f64, _x: &V2| {}),
        ),
        "output_period",
    );
    bad_arg(rk4.solve(osc, 0.0, x0, -1.0, Hooks::new()), "t_end");
    bad_arg(
        FixedStep::new(FixedMethod::Rk4, 1e-15)
            .unwrap()
            .solve(osc, 0.0, x0, 1e3, Hooks::new()),
        "dt",
    );

    // Semi-implicit Euler needs x = (q, v).
    let f3 = |_t: f64, x: &SVector<f64, 3>| *x;
    let r = FixedStep::new(FixedMethod::SemiImplicitEuler, 0.1)
        .unwrap()
        .solve(f3, 0.0, SVector::<f64, 3>::zeros(), 1.0, Hooks::new());
    assert_eq!(r.unwrap_err(), IntegrateError::OddDimension(3));
    // Empty interval: nothing to do.
    let sol = d.solve(osc, 1.0, x0, 1.0, Hooks::new()).unwrap();
    assert_eq!(
        (sol.outcome, sol.t, sol.x, sol.stats.n_rhs),
        (Outcome::Completed, 1.0, x0, 0)
    );
}

#[test]
fn max_step_and_first_step_are_honoured() {
    let d = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .with_max_step(0.05)
        .unwrap();
    let sol = d
        .solve(osc, 0.0, V2::new(1.0, 0.0), 1.0, Hooks::new())
        .unwrap();
    assert!(sol.stats.n_accepted >= 20);
    let d = Dopri5::new(1e-3, 1e-6)
        .unwrap()
        .with_first_step(1e-4)
        .unwrap();
    let sol = d
        .solve(osc, 0.0, V2::new(1.0, 0.0), 1.0, Hooks::new())
        .unwrap();
    // No initial-step evaluation: 1 + 6 per attempt.
    assert_eq!(
        sol.stats.n_rhs,
        1 + 6 * (sol.stats.n_accepted + sol.stats.n_rejected)
    );
}

/// Reference runs of scipy 1.17.1 `solve_ivp(method="RK45")` (script in the test's comments):
/// the same accepted steps, evaluation counts and results to round-off.
///
/// ```python
/// osc = lambda t, y: [y[1], -y[0]]
/// s = solve_ivp(osc, (0, 10), [1.0, 0.0], method="RK45", rtol=rtol, atol=atol)
/// print(s.nfev, len(s.t) - 1, s.y[:, -1])
/// ev = lambda t, y: y[0]; ev.terminal = True; ev.direction = -1
/// s = solve_ivp(osc, (0, 10), [1.0, 0.0], method="RK45", rtol=1e-6, atol=1e-9, events=ev)
/// vdp = lambda t, y: [y[1], 5 * (1 - y[0]**2) * y[1] - y[0]]   # (0, 20), [2, 0], 1e-6, 1e-9
/// blow = lambda t, y: [y[0]**2]                                # (0, 2), [1], 1e-6, 1e-9
/// ```
#[test]
fn matches_scipy_rk45() {
    let x0 = V2::new(1.0, 0.0);
    let cases = [
        (1e-6, 1e-9, 368, 52, -0.8390702711327028, 0.5440208634405764),
        (1e-3, 1e-6, 86, 14, -0.837545242421361, 0.5461464784873781),
        (
            1e-10,
            1e-12,
            1934,
            318,
            -0.8390715289732081,
            0.5440211108308806,
        ),
    ];
    for (rtol, atol, nfev, steps, q, v) in cases {
        let sol = Dopri5::new(rtol, atol)
            .unwrap()
            .solve(osc, 0.0, x0, 10.0, Hooks::new())
            .unwrap();
        assert_eq!(
            (sol.stats.n_rhs, sol.stats.n_accepted),
            (nfev, steps),
            "rtol {rtol}"
        );
        assert!(
            (sol.x - V2::new(q, v)).norm() < 1e-13,
            "rtol {rtol}: {} vs ({q}, {v})",
            sol.x
        );
    }
    let hooks = Hooks::new().events(event(|_t, x: &V2| x[0], Direction::Falling, true));
    let sol = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .solve(osc, 0.0, x0, 10.0, hooks)
        .unwrap();
    assert_eq!(sol.stats.n_rhs, 68);
    assert!(
        (sol.t - 1.5707962485387823).abs() < 1e-11,
        "{:e}",
        sol.t - 1.5707962485387823
    );
    assert!((sol.x[1] - -0.9999998073034962).abs() < 1e-11);

    let vdp = |_t: f64, x: &V2| V2::new(x[1], 5.0 * (1.0 - x[0] * x[0]) * x[1] - x[0]);
    let sol = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .solve(vdp, 0.0, V2::new(2.0, 0.0), 20.0, Hooks::new())
        .unwrap();
    assert_eq!((sol.stats.n_rhs, sol.stats.n_accepted), (2102, 312));
    assert!(
        (sol.x - V2::new(-1.6012957307373856, 0.19832702665878968)).norm() < 1e-9,
        "{}",
        sol.x
    );

    let blow = |_t: f64, x: &SVector<f64, 1>| SVector::<f64, 1>::new(x[0] * x[0]);
    let sol = Dopri5::new(1e-6, 1e-9)
        .unwrap()
        .solve(blow, 0.0, SVector::<f64, 1>::new(1.0), 2.0, Hooks::new())
        .unwrap();
    assert_eq!(sol.outcome, Outcome::StepTooSmall);
    assert_eq!((sol.stats.n_rhs, sol.stats.n_accepted), (2552, 213));
    assert!((sol.t - 1.0000002858952541).abs() < 1e-14, "{}", sol.t);
}

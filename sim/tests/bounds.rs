//! The bounds of `biped_sim::limits`: the evaluation budget of a swing phase (a stiff walk
//! ends as "too stiff" with its step, after bounded work, and no Table 1 walk is touched by
//! it), the smallest and largest integrator steps, the most steps, and the bound on the
//! trajectory's memory, in the library and in parameters files alike.

use std::path::Path;
use std::time::Instant;

use biped_dynamics::DefaultModel as M;
use biped_sim::control::Controller;
use biped_sim::integrate::{Dopri5, FixedMethod, FixedStep, Hooks, Outcome as IntOutcome};
use biped_sim::limits::{
    MAX_DT, MAX_FILE_BYTES, MAX_SAMPLE_BYTES, MAX_STEPS, MIN_DT, PHASE_EVALUATIONS,
};
use biped_sim::params::read_file;
use biped_sim::{
    row, ControllerParams, Integrator, Outcome, Sample, StandardController, StandardGains, State,
    WalkConfig, WalkParams, Walker, TABLE_1,
};
use nalgebra::{SVector, Vector2};

/// `velocity-0.9` with both derivative gains set to `kd`.
fn stiff_params(kd: f64) -> WalkParams {
    let mut p = row("velocity-0.9").unwrap().params();
    let ControllerParams::Standard {
        kp1, kp2, alpha, ..
    } = p.controller;
    p.controller = ControllerParams::standard([kp1, kp2, kd, kd, alpha]);
    p
}

fn walker(cfg: WalkConfig) -> Walker<M> {
    Walker::<M>::new(cfg).expect("valid configuration")
}

#[test]
fn huge_gains_end_the_walk_as_too_stiff_in_bounded_work() {
    // kd = 1e9: without the budget the first step alone takes about 6.6e10 evaluations.
    let p = stiff_params(1e9);
    let start = Instant::now();
    let w = walker(WalkConfig::default()).run(&p.x0(), &mut p.controller.build());
    let seconds = start.elapsed().as_secs_f64();
    let Outcome::TooStiff {
        step,
        t,
        evaluations,
    } = w.outcome
    else {
        panic!("expected too stiff, got {}", w.outcome);
    };
    assert_eq!(step, 1);
    assert!(evaluations <= PHASE_EVALUATIONS, "{evaluations}");
    assert!(evaluations + 6 > PHASE_EVALUATIONS, "{evaluations}");
    assert_eq!(w.stats.n_rhs, evaluations);
    // The integrator got only a few milliseconds into the swing phase (its steps are
    // ~1e-10 s), from the initial state of the file.
    assert!(t > 0.0 && t < 0.05, "t = {t}");
    assert!(w.steps.is_empty());
    assert_eq!(w.outcome.kind(), "too_stiff");
    let text = w.outcome.to_string();
    assert!(text.contains("too stiff in step 1"), "{text}");
    // A million evaluations take well under a second optimised; allow for an unoptimised,
    // loaded machine.
    assert!(seconds < 20.0, "{seconds} s");
}

#[test]
fn evaluations_grow_linearly_with_the_gain() {
    // The explicit method's stable step is ~1/λ with λ ∝ k_D: doubling the derivative gains
    // doubles the work of a swing phase (within the budget), which is why a budget and not a
    // gain limit bounds it.
    let one = WalkConfig {
        steps: 1,
        ..WalkConfig::default()
    };
    let n_rhs = |kd: f64| {
        let p = stiff_params(kd);
        let w = walker(one).run(&p.x0(), &mut p.controller.build());
        assert!(
            !matches!(w.outcome, Outcome::TooStiff { .. }),
            "{}",
            w.outcome
        );
        w.stats.n_rhs as f64
    };
    let (a, b) = (n_rhs(2000.0), n_rhs(4000.0));
    assert!((1.6..2.4).contains(&(b / a)), "{a} -> {b}");
    // About 66 evaluations per unit of gain (the figure of `biped_sim::limits`).
    assert!((40.0..100.0).contains(&(b / 4000.0)), "{b}");
}

/// The standard controller of `velocity-0.9`, whose derivative gains jump to `kd` from
/// step `from` (0-based).
struct StiffFrom {
    normal: StandardController,
    stiff: StandardController,
    from: usize,
}

impl Controller for StiffFrom {
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        if step >= self.from {
            self.stiff.control(t, x, step)
        } else {
            self.normal.control(t, x, step)
        }
    }
}

#[test]
fn the_outcome_names_the_step_that_was_too_stiff() {
    let p = row("velocity-0.9").unwrap().params();
    let g = p.controller.standard_gains();
    let stiff = StandardGains {
        kd1: 1e8,
        kd2: 1e8,
        ..g
    };
    let mut c = StiffFrom {
        normal: StandardController::new(g),
        stiff: StandardController::new(stiff),
        from: 3,
    };
    let w = walker(WalkConfig::default()).run(&p.x0(), &mut c);
    assert!(
        matches!(w.outcome, Outcome::TooStiff { step: 4, .. }),
        "{}",
        w.outcome
    );
    assert_eq!(w.outcome.failed_step(), Some(4));
    // The three steps before are those of the ordinary walk.
    let normal = walker(WalkConfig::default()).run(&p.x0(), &mut p.controller.build());
    assert_eq!(w.steps.as_slice(), &normal.steps[..3]);
    let Outcome::TooStiff { t, .. } = w.outcome else {
        unreachable!()
    };
    let start = normal.steps[3].t_start;
    assert!(t > start && t < start + 0.05, "{t} vs {start}");
}

#[test]
fn the_budget_leaves_every_table_1_walk_as_it_was() {
    // Same outcome, steps, states and work counters with the default budget as without one,
    // for every row, with the adaptive method and with RK4.
    for r in &TABLE_1 {
        for integrator in [Integrator::default(), Integrator::Rk4 { dt: 1e-3 }] {
            let p = r.params();
            let cfg = WalkConfig {
                integrator,
                ..WalkConfig::default()
            };
            let unbounded = WalkConfig {
                phase_evaluations: usize::MAX,
                ..cfg
            };
            let a = walker(cfg).run(&p.x0(), &mut p.controller.build());
            let b = walker(unbounded).run(&p.x0(), &mut p.controller.build());
            assert_eq!(a, b, "{} {}", r.name, integrator.describe());
            assert!(!matches!(a.outcome, Outcome::TooStiff { .. }));
            // And far from it: the busiest phase takes under a fiftieth of the budget.
            let busiest = a
                .steps
                .iter()
                .map(|s| s.integrator_steps)
                .max()
                .unwrap_or(0);
            assert!(
                busiest * 6 < PHASE_EVALUATIONS / 50,
                "{}: {busiest}",
                r.name
            );
        }
    }
}

#[test]
fn a_small_budget_ends_an_ordinary_walk() {
    // The budget is what ends the walk: velocity-0.9's first phase needs ~1,000 evaluations.
    let p = row("velocity-0.9").unwrap().params();
    for budget in [1, 100, 500] {
        let cfg = WalkConfig {
            phase_evaluations: budget,
            ..WalkConfig::default()
        };
        let w = walker(cfg).run(&p.x0(), &mut p.controller.build());
        let Outcome::TooStiff {
            step, evaluations, ..
        } = w.outcome
        else {
            panic!("budget {budget}: {}", w.outcome);
        };
        assert_eq!(step, 1);
        // The start's 2 evaluations are always made; no step attempt passes the budget.
        assert!(evaluations <= budget.max(2), "{budget}: {evaluations}");
    }
    let zero = WalkConfig {
        phase_evaluations: 0,
        ..WalkConfig::default()
    };
    assert!(Walker::<M>::new(zero).is_err());
}

#[test]
fn the_integrators_stop_at_their_budget() {
    // The harmonic oscillator over 100 s needs thousands of steps.
    let f = |_t: f64, x: &SVector<f64, 2>| SVector::<f64, 2>::new(x[1], -x[0]);
    let x0 = SVector::<f64, 2>::new(1.0, 0.0);
    let dopri = Dopri5::new(1e-10, 1e-12).unwrap();
    let full = dopri.solve(f, 0.0, x0, 100.0, Hooks::new()).unwrap();
    assert_eq!(full.outcome, IntOutcome::Completed);
    // Energy of the oscillator is conserved to the tolerance.
    assert!((full.x.norm_squared() - 1.0).abs() < 1e-7);
    let budget = full.stats.n_rhs / 2;
    let cut = dopri
        .with_max_evaluations(budget)
        .solve(f, 0.0, x0, 100.0, Hooks::new())
        .unwrap();
    assert_eq!(cut.outcome, IntOutcome::BudgetExhausted);
    assert!(cut.stats.n_rhs <= budget && cut.stats.n_rhs + 6 > budget);
    assert!(cut.t > 0.0 && cut.t < 100.0);
    // The state reached is on the exact solution (cos t, −sin t).
    assert!((cut.x[0] - cut.t.cos()).abs() < 1e-7 && (cut.x[1] + cut.t.sin()).abs() < 1e-7);
    // Enough budget: the same run as without one.
    let enough = dopri
        .with_max_evaluations(full.stats.n_rhs)
        .solve(f, 0.0, x0, 100.0, Hooks::new())
        .unwrap();
    assert_eq!(enough, full);

    let rk4 = FixedStep::new(FixedMethod::Rk4, 0.01).unwrap();
    let cut = rk4
        .with_max_evaluations(4 * 250 + 3)
        .solve(f, 0.0, x0, 100.0, Hooks::new())
        .unwrap();
    assert_eq!(cut.outcome, IntOutcome::BudgetExhausted);
    assert_eq!(cut.stats.n_accepted, 250);
    assert!((cut.t - 2.5).abs() < 1e-12, "{}", cut.t);
    assert!((cut.x[0] - 2.5f64.cos()).abs() < 1e-8);
    let all = rk4
        .with_max_evaluations(4 * 10_000)
        .solve(f, 0.0, x0, 100.0, Hooks::new())
        .unwrap();
    assert_eq!(all.outcome, IntOutcome::Completed);
}

#[test]
fn fixed_steps_are_bounded_on_both_sides() {
    let ok = |i: Integrator| i.validate().is_ok();
    for dt in [MIN_DT, 1e-4, 1e-3, MAX_DT] {
        assert!(ok(Integrator::Rk4 { dt }), "{dt}");
        assert!(ok(Integrator::Euler { dt }), "{dt}");
    }
    for dt in [1e-12, MIN_DT * 0.999, MAX_DT * 1.001, 0.0, -1e-3, f64::NAN] {
        assert!(!ok(Integrator::Rk4 { dt }), "{dt}");
        assert!(!ok(Integrator::SemiImplicit { dt }), "{dt}");
    }
    // The messages say the constants' values.
    let e = Integrator::Rk4 { dt: 1e-12 }.validate().unwrap_err();
    assert!(e.to_string().contains(&format!("{MIN_DT:e} s")), "{e}");
    let e = Integrator::Rk4 { dt: 1.0 }.validate().unwrap_err();
    assert!(e.to_string().contains(&format!("{MAX_DT} s")), "{e}");
    // At the smallest step a swing phase as long as the step timeout fits the budget; a
    // longer timeout or a smaller budget is refused rather than reported as too stiff.
    let rk4_min = WalkConfig {
        integrator: Integrator::Rk4 { dt: MIN_DT },
        ..WalkConfig::default()
    };
    assert!(rk4_min.validate().is_ok());
    let long = WalkConfig {
        step_timeout: 20.0,
        ..rk4_min
    };
    assert!(long.validate().unwrap_err().to_string().contains("`dt`"));
}

#[test]
fn steps_are_bounded_in_the_library_and_in_files() {
    let cfg = |steps| WalkConfig {
        steps,
        ..WalkConfig::default()
    };
    assert!(cfg(MAX_STEPS).validate().is_ok());
    for steps in [0, MAX_STEPS + 1, usize::MAX] {
        assert!(Walker::<M>::new(cfg(steps)).is_err(), "{steps}");
    }
    let e = cfg(MAX_STEPS + 1).validate().unwrap_err().to_string();
    assert!(e.contains(&format!("at most {MAX_STEPS}")), "{e}");
    let file = row("velocity-0.9").unwrap().params().to_toml();
    let path = Path::new("p.toml");
    for (steps, ok) in [
        ("1", true),
        ("1000000", true),
        ("0", false),
        ("1000001", false),
        ("100000000", false),
        ("1000000000", false),
        ("9223372036854775807", false),
    ] {
        let text = file.replace(
            "\n[controller]",
            &format!("steps = {steps}\n\n[controller]"),
        );
        let r = WalkParams::from_toml(&text, path);
        assert_eq!(r.is_ok(), ok, "steps = {steps}: {r:?}");
        if let Err(e) = r {
            let s = e.to_string();
            assert!(s.contains("p.toml") && s.contains("key `steps`"), "{s}");
        }
    }
    // A file's dt obeys the bounds of `--dt`.
    for (dt, ok) in [
        ("1e-5", true),
        ("0.1", true),
        ("1e-12", false),
        ("0.2", false),
    ] {
        let text = format!("{file}\n[integrator]\nkind = \"rk4\"\ndt = {dt}\n");
        let r = WalkParams::from_toml(&text, path);
        assert_eq!(r.is_ok(), ok, "dt = {dt}: {r:?}");
        if let Err(e) = r {
            assert!(e.to_string().contains("key `integrator.dt`"), "{e}");
        }
    }
}

#[test]
fn the_sample_memory_bound_holds_and_is_enforced() {
    let p = row("velocity-0.9").unwrap().params();
    let cfg = WalkConfig {
        output_period: Some(1e-3),
        ..WalkConfig::default()
    };
    let w = walker(cfg).run(&p.x0(), &mut p.controller.build());
    assert!(w.outcome.is_completed());
    let used = (w.samples.len() * std::mem::size_of::<Sample>()) as f64;
    let bound = cfg.sample_bytes_bound();
    // An upper bound, and not a loose one: the walk's steps last about a quarter of the
    // timeout that the bound assumes.
    assert!(used <= bound && used > bound / 20.0, "{used} vs {bound}");
    assert_eq!(
        WalkConfig::default().sample_bytes_bound(),
        0.0,
        "no samples without an output period"
    );
    let tiny = WalkConfig {
        output_period: Some(1e-9),
        ..WalkConfig::default()
    };
    assert!(tiny.sample_bytes_bound() > MAX_SAMPLE_BYTES as f64);
    let e = Walker::<M>::new(tiny).unwrap_err().to_string();
    assert!(e.contains("output_period"), "{e}");
}

#[test]
fn oversized_files_are_refused_before_they_are_read_whole() {
    let zero = Path::new("/dev/zero");
    if zero.exists() {
        let e = read_file(zero).unwrap_err().to_string();
        assert!(
            e.contains(&format!("larger than {MAX_FILE_BYTES} bytes")),
            "{e}"
        );
    }
}

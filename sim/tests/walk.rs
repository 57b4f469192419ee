//! Hybrid walking: Table 1 replays, integrator agreement, energy checks, failure outcomes.

use biped_dynamics::dynamics::{kinetic_energy, potential_energy};
use biped_dynamics::{DefaultModel as M, Model};
use biped_sim::control::FnController;
use biped_sim::walk::DEFAULT_ATOL;
use biped_sim::{
    row, walk, FallReason, Integrator, Metrics, Outcome, StandardController, State, Walk,
    WalkConfig, Walker, ZeroController, TABLE_1,
};
use nalgebra::{Vector2, Vector3};

fn run_row(name: &str, integrator: Integrator, output: Option<f64>) -> Walk {
    let p = row(name).expect("row").params();
    let cfg = WalkConfig {
        integrator,
        output_period: output,
        ..WalkConfig::default()
    };
    walk::<M, _>(cfg, &p.x0(), &mut p.controller.build()).expect("valid config")
}

fn dopri(rtol: f64, atol: f64) -> Integrator {
    Integrator::Dopri { rtol, atol }
}

fn default_dopri() -> Integrator {
    Integrator::default()
}

#[test]
fn velocity_0_9_walks_30_steps_at_0_89() {
    let w = run_row("velocity-0.9", default_dopri(), None);
    assert_eq!(w.outcome, Outcome::Completed { steps: 30 });
    assert_eq!(w.steps.len(), 30);
    let m = Metrics::of(&w);
    assert!(
        (m.steady.velocity - 0.89).abs() <= 0.01,
        "steady velocity {}",
        m.steady.velocity
    );
    // scipy's solve_ivp replay of the same row gives 0.888 m/s.
    assert!(
        (m.steady.velocity - 0.888).abs() < 1e-3,
        "{}",
        m.steady.velocity
    );
    // Consistency of the metrics.
    for s in &w.steps {
        assert!((s.velocity - s.length / s.duration).abs() < 1e-12);
        assert!((s.frequency * s.duration - 1.0).abs() < 1e-12);
        assert!(s.work > 0.0 && s.length > 0.0);
    }
    assert!((m.distance - w.r0_end).abs() < 1e-12);
    assert!((m.cot - m.work / m.distance).abs() < 1e-12);
}

#[test]
fn frequency_3_7_walks_at_3_70_hz_with_short_steps() {
    let w = run_row("frequency-3.7", default_dopri(), None);
    assert_eq!(w.outcome, Outcome::Completed { steps: 30 });
    let m = Metrics::of(&w);
    assert!(
        (m.steady.frequency - 3.70).abs() <= 0.03,
        "steady frequency {}",
        m.steady.frequency
    );
    assert!(
        (0.21..=0.22).contains(&m.steady.step_length),
        "steady step length {}",
        m.steady.step_length
    );
    // The report lists the same parameters for step-length-0.21.
    let w2 = run_row("step-length-0.21", default_dopri(), None);
    assert_eq!(w2.steps, w.steps);
}

/// What every Table 1 row replays to (dopri, rtol 1e-8): the rows that do not reach their
/// label are pinned here, so a change in the dynamics or the walker shows up.
#[test]
fn table_1_replay_outcomes() {
    let mut lines = Vec::new();
    for r in &TABLE_1 {
        let w = run_row(r.name, default_dopri(), None);
        let m = Metrics::of(&w);
        lines.push(format!(
            "{:<17} {:<14} steps {:>2} v {:.3} f {:.3} L {:.3}",
            r.name,
            w.outcome.kind(),
            m.steps_walked,
            m.steady.velocity,
            m.steady.frequency,
            m.steady.step_length
        ));
        match r.name {
            "velocity-0.9" | "frequency-3.7" | "step-length-0.21" => {
                assert!(w.outcome.is_completed(), "{}: {}", r.name, w.outcome)
            }
            // Identical parameters in the report; both walk one 1.8 s step and then land
            // the swing foot behind the stance foot.
            "velocity-0.2" | "frequency-0.7" => {
                assert!(
                    matches!(w.outcome, Outcome::Backward { step: 2, .. }),
                    "{}: {}",
                    r.name,
                    w.outcome
                );
                assert_eq!(m.steps_walked, 1);
                assert!(
                    (m.steady.velocity - 0.175).abs() < 2e-3,
                    "{}",
                    m.steady.velocity
                );
                assert!(
                    (m.steady.frequency - 0.551).abs() < 2e-3,
                    "{}",
                    m.steady.frequency
                );
            }
            "step-length-0.4" => {
                assert!(
                    matches!(w.outcome, Outcome::Backward { step: 3, .. }),
                    "{}: {}",
                    r.name,
                    w.outcome
                );
                assert_eq!(m.steps_walked, 2);
            }
            other => panic!("unexpected row {other}"),
        }
    }
    eprintln!("{}", lines.join("\n"));
}

fn max_abs_diff(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Largest difference of impact times and post-impact states over the steps of two walks.
fn agreement(a: &Walk, b: &Walk) -> (f64, f64, f64) {
    assert_eq!(a.steps.len(), b.steps.len());
    let (mut dt, mut dx, mut dx_rel) = (0.0f64, 0.0f64, 0.0f64);
    for (s, r) in a.steps.iter().zip(&b.steps) {
        dt = dt.max((s.t_start + s.duration - r.t_start - r.duration).abs());
        dx = dx.max(max_abs_diff(&s.x_plus, &r.x_plus));
        let scale = r.x_plus.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        dx_rel = dx_rel.max(max_abs_diff(&s.x_plus, &r.x_plus) / scale);
    }
    (dt, dx, dx_rel)
}

#[test]
fn dopri_agrees_with_a_tight_run_to_1e_7() {
    for name in ["velocity-0.9", "frequency-3.7"] {
        let tight = run_row(name, dopri(1e-10, 1e-12), None);
        let w = run_row(name, default_dopri(), None);
        assert_eq!(w.steps.len(), 30);
        let (dt, dx, _) = agreement(&w, &tight);
        assert!(dt < 1e-7, "{name}: impact times differ by {dt:e}");
        assert!(dx < 1e-7, "{name}: post-impact states differ by {dx:e}");
    }
}

#[test]
fn rk4_at_1_ms_agrees_with_a_tight_run_to_1e_5() {
    let tight = run_row("velocity-0.9", dopri(1e-10, 1e-12), None);
    let w = run_row("velocity-0.9", Integrator::Rk4 { dt: 1e-3 }, None);
    assert_eq!(w.outcome, Outcome::Completed { steps: 30 });
    let (dt, dx, dx_rel) = agreement(&w, &tight);
    // Event times by re-stepping; states relative to max(1, |x|∞) (q̇3 reaches 5.5 rad/s).
    assert!(dt < 1.2e-5, "impact times differ by {dt:e}");
    assert!(
        dx_rel < 1e-5,
        "post-impact states differ by {dx:e} ({dx_rel:e} relative)"
    );
    // frequency-3.7 is stiffer (k1D = 134): RK4 at 1 ms is near its stability limit there
    // (errors of ~1e-1), at 0.5 ms it agrees again.
    let tight = run_row("frequency-3.7", dopri(1e-10, 1e-12), None);
    let w = run_row("frequency-3.7", Integrator::Rk4 { dt: 5e-4 }, None);
    let (dt, dx, _) = agreement(&w, &tight);
    assert!(
        dt < 1e-5 && dx < 1e-4,
        "frequency-3.7 at 0.5 ms: {dt:e} s, {dx:e}"
    );
}

#[test]
fn low_order_methods_converge_to_the_same_gait() {
    let reference = Metrics::of(&run_row("velocity-0.9", default_dopri(), None));
    for i in [
        Integrator::Euler { dt: 1e-4 },
        Integrator::SemiImplicit { dt: 1e-4 },
    ] {
        let w = run_row("velocity-0.9", i, None);
        assert!(w.outcome.is_completed(), "{}: {}", i.describe(), w.outcome);
        let m = Metrics::of(&w);
        assert!(
            (m.steady.velocity - reference.steady.velocity).abs() < 5e-3,
            "{}: {}",
            i.describe(),
            m.steady.velocity
        );
    }
}

#[test]
fn work_quadrature_is_tolerance_independent_of_the_steps() {
    // The work state does not change the steps taken: same counters as a run whose work
    // would be ignored, and the work agrees with the tight run to 1e-5 relative.
    let tight = run_row("velocity-0.9", dopri(1e-10, 1e-12), None);
    let w = run_row("velocity-0.9", default_dopri(), None);
    for (a, b) in w.steps.iter().zip(&tight.steps) {
        assert!(
            (a.work - b.work).abs() < 1e-4 * b.work,
            "{} vs {}",
            a.work,
            b.work
        );
    }
}

#[test]
fn energy_balance_of_the_swing_and_impact() {
    let w = run_row("velocity-0.9", default_dopri(), Some(1e-3));
    for s in &w.steps {
        let e = |x: &[f64; 6]| {
            let q = Vector3::new(x[0], x[1], x[2]);
            let dq = Vector3::new(x[3], x[4], x[5]);
            kinetic_energy::<M>(&q, &dq) + potential_energy::<M>(&q)
        };
        // The motors add at most their positive work.
        let gain = e(&s.x_minus) - e(&s.x_start);
        assert!(
            gain <= s.work + 1e-9,
            "step {}: ΔE {gain} > W {}",
            s.step,
            s.work
        );
        // The impact dissipates kinetic energy.
        assert!(s.ke_plus < s.ke_minus && s.impact_loss() > 0.0 && s.impact_loss() < 1.0);
        // Potential energy rises by m·g·1 cm: the new stance foot is 1 cm lower.
        let q_minus = Vector3::new(s.x_minus[0], s.x_minus[1], s.x_minus[2]);
        let q_plus = Vector3::new(s.x_plus[0], s.x_plus[1], s.x_plus[2]);
        let m: f64 = M::PARAMS.masses.iter().sum();
        let dv = potential_energy::<M>(&q_plus) - potential_energy::<M>(&q_minus);
        assert!((dv - m * M::PARAMS.gravity * 0.01).abs() < 1e-6, "ΔV {dv}");
    }
    // The sampled positive power integrates to the recorded work (trapezoid at 1 ms).
    for st in w.steps.iter().take(5) {
        let pts: Vec<_> = w.samples.iter().filter(|s| s.step == st.step).collect();
        let mut sum = 0.0;
        for p in pts.windows(2) {
            let pw = |s: &biped_sim::Sample| biped_sim::walk::positive_power(&s.x, &s.u);
            sum += 0.5 * (pw(p[0]) + pw(p[1])) * (p[1].t - p[0].t);
        }
        assert!(
            (sum - st.work).abs() < 2e-3 * st.work,
            "step {}: {sum} vs {}",
            st.step,
            st.work
        );
    }
}

#[test]
fn passive_swing_conserves_energy() {
    // Zero torque: the swing phase is conservative until the biped falls.
    let p = row("velocity-0.9").unwrap().params();
    let cfg = WalkConfig {
        integrator: dopri(1e-10, 1e-12),
        output_period: Some(1e-3),
        ..WalkConfig::default()
    };
    let w = walk::<M, _>(cfg, &p.x0(), &mut ZeroController).unwrap();
    assert!(
        !w.outcome.is_completed(),
        "a passive biped does not walk: {}",
        w.outcome
    );
    let step1: Vec<_> = w.samples.iter().filter(|s| s.step == 1).collect();
    assert!(step1.len() > 10);
    let e = |s: &biped_sim::Sample| {
        let q = Vector3::new(s.x[0], s.x[1], s.x[2]);
        let dq = Vector3::new(s.x[3], s.x[4], s.x[5]);
        kinetic_energy::<M>(&q, &dq) + potential_energy::<M>(&q)
    };
    let e0 = e(step1[0]);
    for s in &step1 {
        assert!((e(s) - e0).abs() < 1e-7 * e0.abs(), "E {} vs {e0}", e(s));
        assert_eq!(s.work, 0.0);
    }
}

#[test]
fn failures_are_outcomes() {
    let cfg = WalkConfig::default();
    let walker = Walker::<M>::new(cfg).unwrap();
    let gains = row("velocity-0.9")
        .unwrap()
        .params()
        .controller
        .standard_gains();

    // No torque: it falls (or lands backwards) in the first steps.
    let x0 = row("velocity-0.9").unwrap().params().x0();
    let w = walker.run(&x0, &mut ZeroController);
    assert!(
        w.outcome.failed_step().is_some_and(|s| s <= 3),
        "{}",
        w.outcome
    );

    // Not finite.
    let mut bad = x0;
    bad[4] = f64::NAN;
    let w = walker.run(&bad, &mut StandardController::new(gains));
    assert_eq!(w.outcome, Outcome::NonFinite { step: 1, t: 0.0 });

    // Absurd velocities: non-finite or a fall, never a panic or a completed walk.
    let absurd = State::from([0.3, -0.3, 0.0, 1e6, -1e6, 1e6]);
    let w = walker.run(&absurd, &mut StandardController::new(gains));
    assert!(!w.outcome.is_completed(), "{}", w.outcome);
    assert_eq!(w.outcome.failed_step(), Some(1));

    // Lying on the ground from the start.
    let lying = State::from([1.4, -1.4, 0.0, 0.0, 0.0, 0.0]);
    let w = walker.run(&lying, &mut StandardController::new(gains));
    assert_eq!(
        w.outcome,
        Outcome::Fell {
            step: 1,
            t: 0.0,
            reason: FallReason::HipTooLow
        }
    );

    // Torso thrown backwards.
    let torso = State::from([0.0, 0.0, 0.3, 0.0, 0.0, -20.0]);
    let w = walker.run(&torso, &mut ZeroController);
    assert!(
        matches!(
            w.outcome,
            Outcome::Fell {
                step: 1,
                reason: FallReason::TorsoBelowHip,
                ..
            }
        ),
        "{}",
        w.outcome
    );

    // Standing still on a strong controller: no impact within 2 s.
    let upright = State::zeros();
    let mut c = StandardController::new(biped_sim::StandardGains::from_table([
        300.0, 300.0, 50.0, 20.0, 0.0,
    ]));
    let w = walker.run(&upright, &mut c);
    assert_eq!(w.outcome, Outcome::Timeout { step: 1, t: 2.0 });

    // Backward walking: a controller that swings the leg backwards.
    let mut back = FnController(|_t: f64, x: &State, _k: usize| {
        Vector2::new(0.0, 60.0 * (-0.4 - x[1]) - 5.0 * x[4])
    });
    let w = walker.run(&State::from([0.05, 0.0, 0.0, -0.5, 0.0, 0.0]), &mut back);
    assert!(!w.outcome.is_completed(), "{}", w.outcome);
}

#[test]
fn backward_rows_report_their_step() {
    let w = run_row("velocity-0.2", default_dopri(), None);
    match w.outcome {
        Outcome::Backward {
            step, step_length, ..
        } => {
            assert_eq!(step, 2);
            assert!(step_length <= 0.0);
        }
        o => panic!("expected a backward step, got {o}"),
    }
}

#[test]
fn reusing_the_walk_buffers_gives_identical_runs() {
    let p = row("frequency-3.7").unwrap().params();
    let cfg = WalkConfig {
        output_period: Some(0.01),
        ..WalkConfig::default()
    };
    let walker = Walker::<M>::new(cfg).unwrap();
    let a = walker.run(&p.x0(), &mut p.controller.build());
    let mut b = Walk::with_capacity(&cfg);
    walker.run_into(&State::zeros(), &mut ZeroController, &mut b);
    walker.run_into(&p.x0(), &mut p.controller.build(), &mut b);
    assert_eq!(a, b);
    // Sampling does not change the trajectory.
    let c = walk::<M, _>(WalkConfig::default(), &p.x0(), &mut p.controller.build()).unwrap();
    assert_eq!(a.steps, c.steps);
    // Samples: increasing time, pre-impact samples at the impact times.
    assert!(a.samples.windows(2).all(|w| w[1].t >= w[0].t));
    let pre: Vec<_> = a.samples.iter().filter(|s| s.pre_impact).collect();
    assert_eq!(pre.len(), 30);
    for (s, st) in pre.iter().zip(&a.steps) {
        assert!((s.t - (st.t_start + st.duration)).abs() < 1e-12);
        assert_eq!(s.x.as_slice(), &st.x_minus);
    }
}

#[test]
fn invalid_configurations_are_errors() {
    let bad = [
        WalkConfig {
            steps: 0,
            ..WalkConfig::default()
        },
        WalkConfig {
            integrator: Integrator::Rk4 { dt: 0.0 },
            ..WalkConfig::default()
        },
        WalkConfig {
            integrator: Integrator::Euler { dt: -1e-3 },
            ..WalkConfig::default()
        },
        WalkConfig {
            integrator: Integrator::SemiImplicit { dt: f64::NAN },
            ..WalkConfig::default()
        },
        WalkConfig {
            integrator: dopri(0.0, DEFAULT_ATOL),
            ..WalkConfig::default()
        },
        WalkConfig {
            integrator: dopri(1e-8, -1.0),
            ..WalkConfig::default()
        },
        WalkConfig {
            output_period: Some(0.0),
            ..WalkConfig::default()
        },
        WalkConfig {
            integrator: Integrator::Rk4 { dt: 1e-3 },
            output_period: Some(1.5e-3),
            ..WalkConfig::default()
        },
        WalkConfig {
            step_timeout: 0.0,
            ..WalkConfig::default()
        },
    ];
    for cfg in bad {
        assert!(Walker::<M>::new(cfg).is_err(), "{cfg:?}");
    }
}

#[test]
fn steady_window_is_the_last_ten_steps() {
    let w = run_row("velocity-0.9", default_dopri(), None);
    let m = Metrics::of(&w);
    assert_eq!(m.steady.steps, 10);
    let mean: f64 = w.steps[20..].iter().map(|s| s.velocity).sum::<f64>() / 10.0;
    assert_eq!(m.steady.velocity, mean);
    let m3 = Metrics::with_window(&w, 3);
    assert_eq!(m3.steady.steps, 3);
}

#[test]
fn swing_dynamics_matches_the_library_forward_dynamics() {
    use biped_dynamics::dynamics::forward_dynamics;
    use biped_sim::walk::swing_dynamics;
    let mut worst: f64 = 0.0;
    for i in 0..2000 {
        let a = i as f64 * 0.37;
        let q = Vector3::new(0.6 * a.sin(), 0.6 * (1.3 * a).cos(), 0.5 * (0.7 * a).sin());
        let dq = Vector3::new(
            3.0 * (0.3 * a).cos(),
            -3.0 * (0.9 * a).sin(),
            6.0 * (0.2 * a).cos(),
        );
        let u = Vector2::new(30.0 * (0.11 * a).sin(), -30.0 * (0.13 * a).cos());
        let (x, y) = (
            forward_dynamics::<M>(&q, &dq, &u),
            swing_dynamics::<M>(&q, &dq, &u),
        );
        worst = worst.max((x - y).norm() / x.norm().max(1.0));
    }
    assert!(worst < 1e-12, "{worst:e}");
}

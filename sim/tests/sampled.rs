//! Sampled-data control: a controller with a period is called once per tick, at the tick, and
//! its torque is held in between, on every integrator.

use biped_dynamics::DefaultModel as M;
use biped_sim::control::{saturate, Controller, State, U_MAX};
use biped_sim::{row, walk, Integrator, Outcome, StandardController, Walk, WalkConfig};
use nalgebra::Vector2;

/// The standard controller sampled every `h` seconds, with a log of its calls.
struct Sampled {
    inner: StandardController,
    h: f64,
    calls: Vec<(usize, f64)>,
}

impl Controller for Sampled {
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        self.calls.push((step, t));
        self.inner.control(t, x, step)
    }
    fn period(&self, _step: usize) -> Option<f64> {
        Some(self.h)
    }
}

fn sampled_walk(integrator: Integrator, h: f64, output: Option<f64>) -> (Walk, Sampled) {
    let p = row("velocity-0.9").expect("row").params();
    let cfg = WalkConfig {
        steps: 10,
        integrator,
        output_period: output,
        ..WalkConfig::default()
    };
    let mut c = Sampled {
        inner: p.controller.build(),
        h,
        calls: Vec::new(),
    };
    let w = walk::<M, _>(cfg, &p.x0(), &mut c).expect("valid config");
    (w, c)
}

fn integrators() -> [(&'static str, Integrator); 3] {
    [
        ("dopri", Integrator::default()),
        ("rk4", Integrator::Rk4 { dt: 1e-4 }),
        ("semi-implicit", Integrator::SemiImplicit { dt: 1e-4 }),
    ]
}

#[test]
fn called_once_per_tick_at_the_tick_on_every_integrator() {
    let h = 1e-3;
    for (name, integrator) in integrators() {
        let (w, c) = sampled_walk(integrator, h, None);
        assert_eq!(w.outcome, Outcome::Completed { steps: 10 }, "{name}");
        for (k, s) in w.steps.iter().enumerate() {
            let times: Vec<f64> = c
                .calls
                .iter()
                .filter(|(step, _)| *step == k)
                .map(|&(_, t)| t)
                .collect();
            // Ticks 0, h, 2h, … up to the touchdown, each once.
            let expected = (s.duration / h).floor() as usize + 1;
            assert_eq!(times.len(), expected, "{name}: step {}", k + 1);
            for (j, t) in times.iter().enumerate() {
                assert!(
                    (t - j as f64 * h).abs() < 1e-12,
                    "{name}: step {} call {j} at {t}",
                    k + 1
                );
            }
        }
        // Nothing after the last impact (the run records no trajectory).
        assert_eq!(c.calls.last().map(|c| c.0), Some(9), "{name}");
    }
}

#[test]
fn samples_carry_the_held_torque_of_their_tick() {
    // Ticks every 1 ms, samples every 0.5 ms: a sample at a tick shows the torque computed from
    // its own state, and the sample 0.5 ms later, inside the tick, the same torque.
    let p = row("velocity-0.9").expect("row").params();
    let (w, _) = sampled_walk(Integrator::SemiImplicit { dt: 1e-4 }, 1e-3, Some(5e-4));
    assert_eq!(w.outcome, Outcome::Completed { steps: 10 });
    let samples: Vec<_> = w
        .samples
        .iter()
        .filter(|s| !s.pre_impact && s.step <= w.steps.len())
        .collect();
    let (mut at_tick, mut mid_tick) = (0, 0);
    for (i, s) in samples.iter().enumerate() {
        let ticks = s.t_step / 1e-3;
        if (ticks - ticks.round()).abs() < 1e-6 {
            let u = saturate(
                p.controller.build().control(s.t_step, &s.x, s.step - 1),
                U_MAX,
            );
            assert_eq!(s.u, u, "step {} at {} s", s.step, s.t_step);
            at_tick += 1;
        } else {
            let before = samples[i - 1];
            assert_eq!(before.step, s.step);
            assert_eq!(s.u, before.u, "step {} at {} s", s.step, s.t_step);
            mid_tick += 1;
        }
    }
    assert!(
        at_tick > 100 && mid_tick > 100,
        "{at_tick} at ticks, {mid_tick} inside"
    );
}

#[test]
fn the_held_torque_is_integrated_to_each_integrators_accuracy() {
    // The zero-order-hold closed loop is an ODE with piecewise-constant input: dopri at a
    // tight tolerance, RK4 and semi-implicit Euler at a small step all integrate the same
    // system, and agree to their orders of accuracy.
    let h = 1e-3;
    let reference = sampled_walk(
        Integrator::Dopri {
            rtol: 1e-11,
            atol: 1e-13,
        },
        h,
        None,
    )
    .0;
    let cases = [
        ("dopri 1e-8", Integrator::default(), 1e-8),
        ("rk4 1e-4", Integrator::Rk4 { dt: 1e-4 }, 1e-9),
        (
            "semi-implicit 1e-5",
            Integrator::SemiImplicit { dt: 1e-5 },
            3e-3,
        ),
    ];
    for (name, integrator, tol) in cases {
        let w = sampled_walk(integrator, h, None).0;
        assert_eq!(w.steps.len(), reference.steps.len(), "{name}");
        let err = w
            .steps
            .iter()
            .zip(&reference.steps)
            .flat_map(|(a, b)| a.x_plus.iter().zip(&b.x_plus).map(|(p, q)| (p - q).abs()))
            .fold(0.0, f64::max);
        assert!(err < tol, "{name}: post-impact states differ by {err:e}");
    }
}

//! The hip force of report §3.5.1 (at once or rising) against the work–energy theorem, the push against the
//! impulse–momentum theorem, uneven terrain against the footfall heights, and the noise
//! generator's statistics and its effect on a walk.

use biped_dynamics::model::point;
use biped_dynamics::{DefaultModel as M, Model, Trig};
use biped_sim::control::{Controller, FnController, State};
use biped_sim::disturbance::{NoisyController, Push, StateNoise, Terrain};
use biped_sim::{row, Integrator, WalkConfig, Walker, ZeroController};
use nalgebra::{Vector2, Vector3};

/// T + V and the hip's x at a sample.
fn energy_and_hip(x: &biped_sim::State) -> (f64, f64) {
    let q = Vector3::new(x[0], x[1], x[2]);
    let dq = Vector3::new(x[3], x[4], x[5]);
    let tr = Trig::new(&q);
    (
        M::kinetic_energy(&tr, &dq) + M::potential_energy(&tr),
        M::points(&tr)[point::HIP][0],
    )
}

#[test]
fn a_constant_hip_force_does_work_f_times_the_hip_displacement() {
    // Unactuated, so the only work on the robot is the force's: ΔE = F·Δx_hip.
    let x0 = row("velocity-0.9").unwrap().params().x0();
    for force in [0.0, 25.0, -40.0] {
        let cfg = WalkConfig {
            steps: 1,
            hip_force: force,
            integrator: Integrator::Dopri {
                rtol: 1e-11,
                atol: 1e-12,
            },
            output_period: Some(0.002),
            ..WalkConfig::default()
        };
        let w = Walker::<M>::new(cfg).unwrap().run(&x0, &mut ZeroController);
        // The swing phase until the foot touches down (~38 ms here), before any impact.
        let s: Vec<_> = w.samples.iter().filter(|s| s.step == 1).collect();
        assert!(s.len() > 10, "{}", w.outcome);
        let (e0, h0) = energy_and_hip(&s[0].x);
        for smp in &s[1..] {
            let (e, h) = energy_and_hip(&smp.x);
            let (de, work) = (e - e0, force * (h - h0));
            assert!(
                (de - work).abs() < 1e-7,
                "F = {force}: ΔE {de} vs F·Δx {work}"
            );
            if force != 0.0 {
                assert!(work.abs() > 1e-3, "the force must do work: {work}");
            }
        }
    }
}

#[test]
fn a_rising_hip_force_does_the_work_of_its_ramp() {
    // ΔE = ∫ (P_motor dt + F(t) dx_hip) with F(t) = F·min(1, t/R), t from the walk's start,
    // P_motor = u₁(q̇₁ − q̇₃) + u₂(q̇₂ − q̇₃): summed by the trapezoidal rule over 0.1 ms samples
    // of each swing phase of the standard controller's walk. R = 1.2 s ends in the second
    // step (the first lasts ~1 s), so the rise across an impact and the full force both count.
    let p = row("velocity-0.9").unwrap().params();
    let x0 = p.x0();
    let (force, ramp) = (10.0, 1.2);
    let walk = |ramp: f64| {
        let cfg = WalkConfig {
            steps: 2,
            hip_force: force,
            hip_force_ramp: ramp,
            integrator: Integrator::Dopri {
                rtol: 1e-11,
                atol: 1e-12,
            },
            output_period: Some(0.0001),
            ..WalkConfig::default()
        };
        Walker::<M>::new(cfg)
            .unwrap()
            .run(&x0, &mut p.controller.build())
    };
    let power =
        |x: &biped_sim::State, u: &Vector2<f64>| u[0] * (x[3] - x[5]) + u[1] * (x[4] - x[5]);
    // The largest |ΔE − ∫(P dt + f dx)| over both steps' samples, for the force history `f`
    // of (time since the walk's start, time since the step's start).
    let imbalance = |w: &biped_sim::Walk, f: &dyn Fn(f64, f64) -> f64| {
        let mut worst = 0.0f64;
        for step in [1, 2] {
            let s: Vec<_> = w.samples.iter().filter(|s| s.step == step).collect();
            assert!(s.len() > 1000, "step {step}: {}", w.outcome);
            let (e0, _) = energy_and_hip(&s[0].x);
            let mut work = 0.0;
            for w in s.windows(2) {
                let (_, h0) = energy_and_hip(&w[0].x);
                let (e1, h1) = energy_and_hip(&w[1].x);
                work += 0.5 * (f(w[0].t, w[0].t_step) + f(w[1].t, w[1].t_step)) * (h1 - h0)
                    + 0.5 * (power(&w[0].x, &w[0].u) + power(&w[1].x, &w[1].u)) * (w[1].t - w[0].t);
                worst = worst.max((e1 - e0 - work).abs());
            }
        }
        worst
    };
    let rising = |t: f64, _: f64| force * (t / ramp).min(1.0);
    let (ramped, onset) = (walk(ramp), walk(0.0));
    // The force is still rising when step 2 starts and at full strength before it ends.
    let step2 = |t: &dyn Fn(f64) -> bool| ramped.samples.iter().any(|s| s.step == 2 && t(s.t));
    assert!(step2(&|t| t < ramp) && step2(&|t| t > ramp));
    let at_once = |_: f64, _: f64| force;
    let e = imbalance(&ramped, &rising);
    assert!(e < 1e-4, "ramped walk: {e} J");
    let e = imbalance(&onset, &at_once);
    assert!(e < 1e-4, "step onset: {e} J");
    // The balance tells the histories apart: neither the force at once nor a ramp restarted
    // at every step accounts for the ramped walk.
    let per_step = |_: f64, t_step: f64| force * (t_step / ramp).min(1.0);
    for (name, f) in [
        ("at once", &at_once as &dyn Fn(f64, f64) -> f64),
        ("restarted every step", &per_step),
    ] {
        let e = imbalance(&ramped, f);
        assert!(e > 1e-2, "{name}: {e} J");
    }
    // A negative ramp is refused.
    let cfg = WalkConfig {
        hip_force_ramp: -1.0,
        ..WalkConfig::default()
    };
    assert!(Walker::<M>::new(cfg).is_err());
}

#[test]
fn noise_changes_the_walk_reproducibly_and_zero_noise_does_not() {
    let p = row("velocity-0.9").unwrap().params();
    let walker = Walker::<M>::new(WalkConfig {
        steps: 5,
        ..WalkConfig::default()
    })
    .unwrap();
    let clean = walker.run(&p.x0(), &mut p.controller.build());
    let noisy = |scale: f64, seed: u64| {
        let noise = StateNoise::new([0.01, 0.01, 0.01], [0.1, 0.1, 0.1], seed).scaled(scale);
        walker.run(
            &p.x0(),
            &mut NoisyController::new(p.controller.build(), noise),
        )
    };
    assert_eq!(noisy(0.0, 1).steps, clean.steps);
    let (a, b, c) = (noisy(1.0, 1), noisy(1.0, 1), noisy(1.0, 2));
    assert_eq!(a.steps, b.steps);
    assert_ne!(a.steps, clean.steps);
    assert_ne!(a.steps, c.steps);
}

/// The state at `t` of step 1 of an unactuated walk from `x0` under `cfg` (samples every 1 ms).
fn state_at(cfg: WalkConfig, x0: &State, t: f64) -> State {
    let cfg = WalkConfig {
        steps: 1,
        output_period: Some(0.001),
        integrator: Integrator::Dopri {
            rtol: 1e-12,
            atol: 1e-13,
        },
        ..cfg
    };
    let w = Walker::<M>::new(cfg).unwrap().run(x0, &mut ZeroController);
    let s = w
        .samples
        .iter()
        .find(|s| s.step == 1 && (s.t_step - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at {t}: {}", w.outcome));
    s.x
}

#[test]
fn a_push_changes_the_generalised_momentum_by_the_hip_jacobian_times_the_impulse() {
    // Over a pulse of length d, M(q)Δq̇ = J_hip,xᵀ·I + O(d): the other generalised forces act
    // for d only. Halving d halves the error.
    let x0 = row("velocity-0.9").unwrap().params().x0();
    let (t0, impulse) = (0.010, 2.0);
    let error = |d: f64| {
        let cfg = WalkConfig {
            push: Some(Push {
                impulse,
                step: 1,
                t: t0,
                duration: d,
            }),
            ..WalkConfig::default()
        };
        let (before, after) = (state_at(cfg, &x0, t0), state_at(cfg, &x0, t0 + d));
        let plain = state_at(WalkConfig::default(), &x0, t0 + d);
        let q = Vector3::new(before[0], before[1], before[2]);
        let tr = Trig::new(&q);
        let (m, _) = M::mass_and_bias(&tr, &Vector3::zeros());
        let dq = |x: &State| Vector3::new(x[3], x[4], x[5]);
        let change = m * (dq(&after) - dq(&plain));
        let expected = M::point_jacobians(&tr)[point::HIP].row(0).transpose() * impulse;
        assert!(expected.norm() > 0.5, "{expected}");
        (change - expected).norm() / expected.norm()
    };
    let (e1, e2) = (error(0.004), error(0.002));
    assert!(e2 < 0.08, "relative error {e2}");
    assert!(
        e2 < 0.7 * e1,
        "the error must shrink with the pulse: {e1} then {e2}"
    );
    // Outside its step the push does nothing.
    let elsewhere = WalkConfig {
        push: Some(Push::new(impulse, 2, t0)),
        ..WalkConfig::default()
    };
    assert_eq!(
        state_at(elsewhere, &x0, 0.02),
        state_at(WalkConfig::default(), &x0, 0.02)
    );
}

#[test]
fn terrain_moves_each_touchdown_to_its_footfall_height() {
    let p = row("velocity-0.9").unwrap().params();
    let m = 0.003;
    let terrain = Terrain {
        amplitude: m,
        seed: 3,
    };
    let heights: Vec<f64> = (0..=200).map(|k| terrain.height(k)).collect();
    assert_eq!(heights[0], 0.0);
    assert!(heights.iter().all(|h| h.abs() <= m));
    assert!(heights.iter().any(|h| *h > 0.75 * m) && heights.iter().any(|h| *h < -0.75 * m));
    let mean = heights.iter().sum::<f64>() / heights.len() as f64;
    assert!(mean.abs() < 0.15 * m, "uniform in ±M has mean 0: {mean}");
    assert_ne!(
        heights[5],
        Terrain { seed: 4, ..terrain }.height(5),
        "seeds differ"
    );
    let run = |terrain: Option<Terrain>| {
        let cfg = WalkConfig {
            steps: 6,
            terrain,
            ..WalkConfig::default()
        };
        Walker::<M>::new(cfg)
            .unwrap()
            .run(&p.x0(), &mut p.controller.build())
    };
    // Amplitude 0 is the flat walk, to the bit.
    let flat = run(None);
    assert_eq!(
        run(Some(Terrain {
            amplitude: 0.0,
            ..terrain
        }))
        .steps,
        flat.steps
    );
    // Each touchdown happens at its footfall's rise over the stance foot (ground −0.01 m).
    let uneven = run(Some(terrain));
    assert!(uneven.outcome.is_completed(), "{}", uneven.outcome);
    for s in &uneven.steps {
        let x = s.x_minus;
        let q = Vector3::new(x[0], x[1], x[2]);
        let z = M::swing_foot(&Trig::new(&q))[1];
        let rise = terrain.height(s.step) - terrain.height(s.step - 1);
        assert!(
            (z - (-0.01 + rise)).abs() < 1e-9,
            "step {}: swing foot at {z}, ground at {}",
            s.step,
            -0.01 + rise
        );
    }
    assert_ne!(uneven.steps[1].duration, flat.steps[1].duration);
}

#[test]
fn bad_pushes_and_terrains_are_configuration_errors() {
    for (push, terrain) in [
        (Some(Push::new(f64::NAN, 1, 0.1)), None),
        (Some(Push::new(1.0, 0, 0.1)), None),
        (Some(Push::new(1.0, 1, -0.1)), None),
        (
            Some(Push {
                duration: 0.0,
                ..Push::new(1.0, 1, 0.1)
            }),
            None,
        ),
        (
            None,
            Some(Terrain {
                amplitude: -0.01,
                seed: 0,
            }),
        ),
        (
            None,
            Some(Terrain {
                amplitude: f64::INFINITY,
                seed: 0,
            }),
        ),
    ] {
        let cfg = WalkConfig {
            push,
            terrain,
            ..WalkConfig::default()
        };
        let Err(e) = Walker::<M>::new(cfg) else {
            panic!("{push:?} {terrain:?} must be invalid");
        };
        let text = e.to_string();
        assert!(text.contains("push") || text.contains("terrain"), "{text}");
    }
}

#[test]
fn the_noise_has_zero_mean_the_clipped_normal_sigma_and_stays_within_the_clip() {
    // 200 000 samples per component at 1 kHz (the samples themselves: t on the sample grid).
    let sigma_q = [0.1, 0.15, 0.1];
    let sigma_dq = [3.0, 2.0, 1.2];
    let noise = StateNoise::new(sigma_q, sigma_dq, 11);
    let sigma = [sigma_q, sigma_dq].concat();
    let mut seen = Vec::new();
    let inner = FnController(|_t: f64, x: &State, _s: usize| {
        seen.push(*x);
        Vector2::zeros()
    });
    let mut c = NoisyController::new(inner, noise);
    c.reset(0, &State::zeros());
    for step in 0..100 {
        for i in 0..2000 {
            c.control(i as f64 * 1e-3, &State::zeros(), step);
        }
    }
    drop(c);
    let n = seen.len() as f64;
    // A standard normal clamped at ±3: E[min(z², 9)] = 1 − 2(3φ(3) − 8Q(3)) = 0.99501, so
    // σ = 0.99750; P(|z| = 3) = 2Q(3) = 0.0027.
    let clipped_sd = 0.99750;
    for j in 0..6 {
        let mean = seen.iter().map(|x| x[j]).sum::<f64>() / n;
        let sd = (seen.iter().map(|x| (x[j] - mean).powi(2)).sum::<f64>() / n).sqrt();
        let at_clip = seen
            .iter()
            .filter(|x| (x[j].abs() - 3.0 * sigma[j]).abs() < 1e-9 * sigma[j])
            .count() as f64
            / n;
        let max = seen.iter().map(|x| x[j].abs()).fold(0.0, f64::max);
        // Standard errors: mean σ/√n = 0.0022σ, sd 0.0016σ, clip fraction 1.2e-4.
        assert!(mean.abs() < 0.01 * sigma[j], "{j}: mean {mean}");
        assert!(
            (sd / sigma[j] - clipped_sd).abs() < 0.005,
            "{j}: σ {sd} vs {}",
            sigma[j]
        );
        assert!(
            (at_clip - 0.0027).abs() < 0.0006,
            "{j}: {at_clip} at the clip"
        );
        assert!(max <= 3.0 * sigma[j] * (1.0 + 1e-9), "{j}: {max}");
    }
    // Successive samples are independent (white at the sample rate): lag-1 correlation ≈ 0.
    let j = 3;
    let lag: f64 = seen.windows(2).map(|w| w[0][j] * w[1][j]).sum::<f64>() / (n - 1.0);
    assert!(
        (lag / (sigma[j] * sigma[j] * clipped_sd * clipped_sd)).abs() < 0.01,
        "{lag}"
    );
}

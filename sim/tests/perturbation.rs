//! The hip force of report §3.5.1 against the work–energy theorem, and the noisy controller
//! on a walk.

use biped_dynamics::model::point;
use biped_dynamics::{DefaultModel as M, Model, Trig};
use biped_sim::disturbance::{NoisyController, StateNoise};
use biped_sim::{row, Integrator, WalkConfig, Walker, ZeroController};
use nalgebra::Vector3;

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

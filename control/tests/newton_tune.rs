//! Tuning the standard controller as a fixed-point problem (`biped_control::tune::newton`):
//! from Table 1's rows that walk as seeds, every run ends at a stable fixed point of the step map at the
//! target, and a walk of the tuned parameters on the ordinary walker (another tolerance, no
//! analytic derivative) confirms the gait.

use biped_control::poincare::{linearise, spectral_radius, WalkerMap};
use biped_control::tune::newton::analysis_config;
use biped_control::tune::{tune_fixed_point, NewtonTuneSettings};
use biped_dynamics::DefaultModel as M;
use biped_sim::params::{row, Criterion};
use biped_sim::{Metrics, WalkConfig, WalkParams, Walker};

/// A seed: the row's gains from the post-impact state its walk reaches after 10 steps.
fn seed(name: &str) -> WalkParams {
    let p = row(name).unwrap().params();
    let walker = Walker::<M>::new(WalkConfig {
        steps: 10,
        ..WalkConfig::default()
    })
    .unwrap();
    let walk = walker.run(&p.x0(), &mut p.controller.build());
    assert!(walk.outcome.is_completed(), "{name}: {}", walk.outcome);
    let x = walk.steps.last().unwrap().x_plus;
    WalkParams::new([x[0], x[1], x[2]], [x[3], x[4], x[5]], p.controller)
}

fn check(criterion: Criterion, target: f64, seed_row: &str) {
    let s = NewtonTuneSettings {
        cot_iterations: 3,
        ..NewtonTuneSettings::default()
    };
    let t = tune_fixed_point::<M>(criterion, target, &seed(seed_row), analysis_config(0.0), &s)
        .expect("the seed's step walks");
    assert!(
        t.reached && t.stable,
        "{seed_row} → {criterion:?} {target}: {t:?}"
    );
    assert!(t.relative_error.abs() <= 1e-6, "{t:?}");
    assert!(t.spectral_radius <= 0.9, "{t:?}");
    // The walker at its default tolerance, 30 steps from x*: every step at the target.
    let walker = Walker::<M>::new(WalkConfig {
        steps: 30,
        ..WalkConfig::default()
    })
    .unwrap();
    let walk = walker.run(&t.params.x0(), &mut t.params.controller.build());
    assert!(walk.outcome.is_completed(), "{}", walk.outcome);
    let m = Metrics::of(&walk);
    let achieved = criterion.measure(&m);
    assert!(
        ((achieved - target) / target).abs() < 1e-5,
        "{seed_row}: walked {achieved} for {target}"
    );
    // Stability from central differences of the simulated map, not the analytic Jacobian.
    let mut map =
        WalkerMap::<M, _>::new(analysis_config(0.0), t.params.controller.build()).unwrap();
    let lin = linearise(&mut map, &t.params.x0(), 1e-6).unwrap();
    let rho_fd = spectral_radius(&lin.a);
    assert!(
        (rho_fd - t.spectral_radius).abs() < 1e-3 && rho_fd < 0.9 + 1e-3,
        "ρ analytic {} against differences {rho_fd}",
        t.spectral_radius
    );
}

#[test]
fn frequency_targets_from_velocity_0_9() {
    for target in [1.5, 1.8] {
        check(Criterion::Frequency, target, "velocity-0.9");
    }
}

#[test]
fn velocity_and_step_length_targets() {
    check(Criterion::Velocity, 0.6, "velocity-0.9");
    check(Criterion::StepLength, 0.3, "velocity-0.9");
    check(Criterion::StepLength, 0.3, "step-length-0.21");
    check(Criterion::Frequency, 1.5, "frequency-3.7");
}

#[test]
fn a_target_out_of_reach_is_an_outcome_with_the_nearest_fixed_point() {
    let s = NewtonTuneSettings {
        cot_iterations: 0,
        rho_iterations: 10,
        ..NewtonTuneSettings::default()
    };
    let t = tune_fixed_point::<M>(
        Criterion::Frequency,
        0.3,
        &seed("velocity-0.9"),
        analysis_config(0.0),
        &s,
    )
    .expect("the seed's step walks");
    assert!(!t.reached, "{t:?}");
    assert!(t.relative_error.abs() > 1e-6 && !t.stop.is_empty(), "{t:?}");
    // What it returns is a gait: a fixed point of the step map, short of the target.
    assert!(t.fixed_point_residual <= 1e-9, "{t:?}");
    assert!(t.achieved > 0.3 && t.achieved.is_finite(), "{t:?}");
}

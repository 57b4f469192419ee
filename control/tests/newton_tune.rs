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

/// One step of the analysis's walker from `x` with the standard controller of `theta`:
/// `(P(x), L, τ)` as one 8-vector.
fn step_of(x: &nalgebra::Vector6<f64>, theta: [f64; 5]) -> nalgebra::SVector<f64, 8> {
    let cfg = WalkConfig {
        steps: 1,
        ..analysis_config(0.0)
    };
    let walker = Walker::<M>::new(cfg).unwrap();
    let mut c = biped_sim::ControllerParams::standard(theta).build();
    let walk = walker.run(x, &mut c);
    assert!(walk.outcome.is_completed(), "{}", walk.outcome);
    let s = &walk.steps[0];
    let mut v = nalgebra::SVector::<f64, 8>::zeros();
    for i in 0..6 {
        v[i] = s.x_plus[i];
    }
    v[6] = s.length;
    v[7] = s.duration;
    v
}

#[test]
fn the_gain_sensitivity_of_the_step_map_matches_central_differences() {
    // ∂P/∂(x, θ) and ∂(L, τ)/∂(x, θ) from the variational equations of the augmented state
    // against central differences of the simulated step, on two gaits (one whose hip torque
    // saturates during the swing, one that does not).
    for name in ["velocity-0.9", "frequency-3.7"] {
        let p = seed(name);
        let x = p.x0();
        let theta = p.controller.standard_gains().to_table();
        let ctrl = p.controller.build();
        let (a, c) =
            biped_control::poincare::standard_linearisation::<M>(&analysis_config(0.0), &ctrl, &x)
                .unwrap();
        for col in 0..11 {
            let h = 1e-6
                * if col < 6 {
                    1.0
                } else {
                    theta[col - 6].abs().max(1.0)
                };
            let (mut xp, mut xm, mut tp, mut tm) = (x, x, theta, theta);
            if col < 6 {
                xp[col] += h;
                xm[col] -= h;
            } else {
                tp[col - 6] += h;
                tm[col - 6] -= h;
            }
            let d = (step_of(&xp, tp) - step_of(&xm, tm)) / (2.0 * h);
            for row in 0..8 {
                let analytic = if row < 6 {
                    a[(row, col)]
                } else {
                    c[(row - 6, col)]
                };
                let tol = 1e-5 * (1.0 + d[row].abs());
                assert!(
                    (analytic - d[row]).abs() <= tol,
                    "{name}: row {row} col {col}: analytic {analytic} against differences {}",
                    d[row]
                );
            }
        }
    }
}

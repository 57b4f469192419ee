//! Pseudo-arclength continuation of the standard controller's gaits
//! (`biped_control::continuation`): every point of a branch is a fixed point of the step map
//! (checked by Newton's method at its λ, independently), and each event's multiplier sits on
//! the unit circle where its kind says.

use biped_control::continuation::{continue_branch, ContinuationSettings, EventKind, Parameter};
use biped_control::poincare::{fixed_point, NewtonSettings, WalkerMap};
use biped_control::tune::newton::analysis_config;
use biped_dynamics::DefaultModel as M;
use biped_sim::params::row;
use biped_sim::{WalkConfig, WalkParams, Walker};

/// velocity-0.9 from the post-impact state after 10 steps.
fn gait() -> WalkParams {
    let p = row("velocity-0.9").unwrap().params();
    let walker = Walker::<M>::new(WalkConfig {
        steps: 10,
        ..WalkConfig::default()
    })
    .unwrap();
    let walk = walker.run(&p.x0(), &mut p.controller.build());
    let x = walk.steps.last().unwrap().x_plus;
    WalkParams::new([x[0], x[1], x[2]], [x[3], x[4], x[5]], p.controller)
}

#[test]
fn a_branch_in_the_hip_force_is_a_family_of_fixed_points_with_its_events_on_the_circle() {
    let b = continue_branch::<M>(
        &gait(),
        analysis_config(0.0),
        Parameter::HipForce,
        60.0,
        &ContinuationSettings::default(),
    )
    .unwrap();
    assert!(b.points.len() > 3, "{b:?}");
    // The finding: velocity-0.9's gait folds under a forward hip force of 3.733 N (a real
    // multiplier through +1), where the branch turns back, unstable, to 0 N.
    let folds: Vec<_> = b
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Fold)
        .collect();
    assert_eq!(folds.len(), 1, "{:?}", b.events);
    let fold = folds[0];
    assert!((3.70..3.76).contains(&fold.point.lambda), "{fold:?}");
    let top = b.points.iter().map(|p| p.lambda).fold(f64::MIN, f64::max);
    assert!(
        top <= fold.bracket[1] + 1e-6 && top > fold.bracket[0] - 0.1,
        "{top} {fold:?}"
    );
    assert!(b.end.contains("turned back"), "{}", b.end);
    let last = b.points.last().unwrap();
    assert!(last.spectral_radius > 1.0 && b.points[0].spectral_radius < 1.0);
    // Every fifth point: Newton at its λ from a nearby state finds the same x*.
    for p in b.points.iter().step_by(5) {
        let cfg = WalkConfig {
            hip_force: p.lambda,
            ..analysis_config(0.0)
        };
        let mut map = WalkerMap::<M, _>::new(cfg, gait().controller.build()).unwrap();
        let x = nalgebra::Vector6::from(p.x);
        let fp = fixed_point(&mut map, &(x * 1.001), &NewtonSettings::default()).unwrap();
        assert!(
            fp.converged && (fp.x - x).norm() < 1e-7,
            "{} {:?}",
            p.lambda,
            fp
        );
    }
    for e in &b.events {
        assert!(e.bracket[1] - e.bracket[0] <= 1e-6, "{e:?}");
        let m = &e.point.multipliers;
        let near = match e.kind {
            EventKind::Fold => m.iter().any(|l| l.is_real() && (l.re - 1.0).abs() < 1e-3),
            EventKind::PeriodDoubling => m.iter().any(|l| l.is_real() && (l.re + 1.0).abs() < 1e-3),
            EventKind::NeimarkSacker => m
                .iter()
                .any(|l| !l.is_real() && (l.norm() - 1.0).abs() < 1e-3),
        };
        assert!(near, "{e:?}");
    }
}

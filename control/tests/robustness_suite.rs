//! The perturbation suite's limits are thresholds: the level it reports passes for every seed,
//! and the level one bisection interval above it fails for at least one.

use biped_control::robustness::{push_of, suite, SuiteSettings};
use biped_dynamics::DefaultModel as M;
use biped_sim::disturbance::{NoisyController, StateNoise, Terrain};
use biped_sim::{row, WalkConfig, Walker};

#[test]
fn each_suite_limit_passes_and_one_interval_more_fails() {
    let p = row("velocity-0.9").unwrap().params();
    let s = SuiteSettings {
        steps: 8,
        seeds: vec![1, 2],
        iterations: 5,
        max_scale: 0.2,
        max_force: 100.0,
        max_push: 20.0,
        max_terrain: 0.02,
        walk: WalkConfig::default(),
    };
    let l = suite::<M, _, _>(|| p.controller.build(), &p.x0(), &s, |_| {}).unwrap();
    assert!(l.nominal);
    let cfg = WalkConfig {
        steps: s.steps,
        ..WalkConfig::default()
    };
    let completes = |cfg: WalkConfig, noise: Option<StateNoise>| {
        let w = Walker::<M>::new(cfg).unwrap();
        let mut c = p.controller.build();
        let walk = match noise {
            Some(n) => w.run(&p.x0(), &mut NoisyController::new(&mut c, n)),
            None => w.run(&p.x0(), &mut c),
        };
        walk.outcome.is_completed()
    };
    let noise = |scale: f64, seed| {
        let n = StateNoise::new([0.1, 0.15, 0.1], [3.0, 2.0, 1.2], seed).scaled(scale);
        Some(n)
    };
    let all = |f: &dyn Fn(u64) -> bool| s.seeds.iter().all(|&seed| f(seed));
    let step = |max: f64| max / 32.0;
    // Each limit: (name, value, its interval, whether a level passes).
    type Check<'a> = (&'a str, f64, f64, &'a dyn Fn(f64) -> bool);
    let checks: [Check; 5] = [
        ("noise", l.noise_scale, step(s.max_scale), &|v| {
            all(&|seed| completes(cfg, noise(v, seed)))
        }),
        ("forward force", l.hip_force_max, step(s.max_force), &|v| {
            completes(
                WalkConfig {
                    hip_force: v,
                    ..cfg
                },
                None,
            )
        }),
        (
            "backward force",
            -l.hip_force_min,
            step(s.max_force),
            &|v| {
                completes(
                    WalkConfig {
                        hip_force: -v,
                        ..cfg
                    },
                    None,
                )
            },
        ),
        ("push", l.push_max, step(s.max_push), &|v| {
            all(&|seed| {
                let push = Some(push_of(seed, v, s.steps, l.step_duration));
                completes(WalkConfig { push, ..cfg }, None)
            })
        }),
        ("terrain", l.terrain_max, step(s.max_terrain), &|v| {
            all(&|seed| {
                let terrain = Some(Terrain { amplitude: v, seed });
                completes(WalkConfig { terrain, ..cfg }, None)
            })
        }),
    ];
    for (name, value, interval, passes) in checks {
        assert!(value >= 0.0, "{name}: {value}");
        assert!(passes(value), "{name}: the reported {value} must pass");
        if (value - 32.0 * interval).abs() < 1e-12 {
            continue; // the upper end of the range passed: there is no level above it
        }
        assert!(
            !passes(value + interval),
            "{name}: {} must fail (else the limit is too low)",
            value + interval
        );
    }
    // Some perturbation of each kind is survived at all by the standard controller.
    assert!(l.hip_force_max > 0.0 && l.push_max > 0.0, "{l:?}");
}

#[test]
fn pushes_are_reproducible_and_spread_over_steps_phases_and_directions() {
    let pushes: Vec<_> = (0..200).map(|seed| push_of(seed, 3.0, 30, 0.4)).collect();
    assert_eq!(push_of(7, 3.0, 30, 0.4), pushes[7]);
    assert!(pushes.iter().all(|p| (3..=10).contains(&p.step)));
    assert!(pushes.iter().all(|p| p.t >= 0.0 && p.t < 0.32));
    assert!(pushes.iter().all(|p| p.impulse.abs() == 3.0));
    let forwards = pushes.iter().filter(|p| p.impulse > 0.0).count();
    assert!((70..=130).contains(&forwards), "{forwards} of 200 forwards");
    for k in 3..=10 {
        assert!(pushes.iter().any(|p| p.step == k), "no push in step {k}");
    }
    // A walk shorter than 3 steps is pushed within it.
    assert!((0..50).all(|seed| push_of(seed, 1.0, 2, 0.4).step <= 2));
}

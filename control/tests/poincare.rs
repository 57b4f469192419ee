//! Poincaré analysis of the step map: a toy affine map with known multipliers, and Table 1's
//! velocity-0.9 gait on the hybrid simulator.

use biped_control::poincare::{
    analyse, basin, basin_directions, fixed_point, gait_sensitivity_norm, BasinSettings,
    CycleSettings, Multiplier, NewtonSettings, NewtonStop, Step, StepFailure, StepMap, WalkerMap,
    ANALYSIS_ATOL, ANALYSIS_RTOL,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::{Integrator, WalkConfig, Walker};
use nalgebra::{Matrix2x6, Matrix6, Vector6};

/// `T · blockdiag(0.9, [[0.2, 0.4], [−0.4, 0.2]], −0.5, 0.3, 0) · T⁻¹`: multipliers 0.9,
/// 0.2 ± 0.4i, −0.5, 0.3 and 0.
fn toy_matrix() -> Matrix6<f64> {
    let mut d = Matrix6::zeros();
    d[(0, 0)] = 0.9;
    d[(1, 1)] = 0.2;
    d[(1, 2)] = 0.4;
    d[(2, 1)] = -0.4;
    d[(2, 2)] = 0.2;
    d[(3, 3)] = -0.5;
    d[(4, 4)] = 0.3;
    let t = Matrix6::from_fn(|i, j| {
        if i == j {
            2.0
        } else {
            0.1 * (i + 2 * j) as f64 - 0.4
        }
    });
    t * d * t.try_inverse().unwrap()
}

fn toy_offset() -> Vector6<f64> {
    Vector6::new(0.3, -0.2, 0.1, 1.0, -0.5, 2.0)
}

/// `P(x) = A x + b`, step length `0.3 + 0.01 x₁`, step time `0.4 − 0.02 x₄`.
fn toy(x: &Vector6<f64>) -> Result<Step, StepFailure> {
    Ok(Step {
        x_plus: toy_matrix() * x + toy_offset(),
        length: 0.3 + 0.01 * x[0],
        duration: 0.4 - 0.02 * x[3],
    })
}

fn close(a: &Multiplier, re: f64, im: f64) -> bool {
    (a.re - re).abs() < 1e-7 && (a.im - im).abs() < 1e-7
}

#[test]
fn an_affine_map_has_its_fixed_point_and_its_eigenvalues_as_multipliers() {
    let x_star = (Matrix6::identity() - toy_matrix()).try_inverse().unwrap() * toy_offset();
    let mut map = toy;
    let c = analyse(&mut map, &Vector6::zeros(), &CycleSettings::default()).unwrap();
    assert!(c.failure.is_none(), "{:?}", c.failure);
    assert!(c.newton.converged);
    // An affine map: one exact Newton step (then at most one at the rounding floor).
    assert!(c.newton.iterations <= 2, "{:?}", c.newton);
    assert!(
        (c.newton.x - x_star).norm() < 1e-9,
        "{} vs {x_star}",
        c.newton.x
    );
    assert!(c.newton.residual < 1e-11);
    let m = &c.multipliers;
    assert_eq!(m.len(), 6);
    let want = [
        (0.9, 0.0),
        (-0.5, 0.0),
        (0.2, 0.4),
        (0.2, -0.4),
        (0.3, 0.0),
        (0.0, 0.0),
    ];
    for (k, (re, im)) in want.iter().enumerate() {
        assert!(
            close(&m[k], *re, *im),
            "multiplier {k}: {:?}, want {re} + {im}i",
            m[k]
        );
    }
    assert!((c.spectral_radius_fd.unwrap() - 0.9).abs() < 1e-7);
    let lin = c.linearisation.unwrap();
    assert!((lin.a - toy_matrix()).amax() < 1e-8);
    let mut want_c = Matrix2x6::zeros();
    want_c[(0, 0)] = 0.01;
    want_c[(1, 3)] = -0.02;
    assert!((lin.c - want_c).amax() < 1e-9, "{}", lin.c);
    let g = c.gait.unwrap();
    assert!((g.step_length - (0.3 + 0.01 * x_star[0])).abs() < 1e-12);
    assert!((g.velocity - g.step_length / g.step_time).abs() < 1e-12);
}

#[test]
fn the_gait_sensitivity_norm_of_a_diagonal_map_is_its_geometric_sum() {
    // A = diag(λ), B = diag(σ), C = e₁ᵀ: Σₖ (σ₁ λ₁ᵏ)² = σ₁² / (1 − λ₁²).
    let lambda = [0.6, -0.3, 0.1, 0.0, 0.5, 0.2];
    let a = Matrix6::from_diagonal(&Vector6::from(lambda));
    let sigma = Vector6::new(0.1, 0.15, 0.1, 3.0, 2.0, 1.2);
    let b = Matrix6::from_diagonal(&sigma);
    let mut c = Matrix2x6::zeros();
    c[(0, 0)] = 1.0;
    c[(1, 4)] = 2.0;
    let g = gait_sensitivity_norm(&a, &b, &c, 100_000).unwrap();
    let want = (0.1f64.powi(2) / (1.0 - 0.36) + (2.0f64 * 2.0).powi(2) / (1.0 - 0.25)).sqrt();
    assert!((g.norm - want).abs() < 1e-12 * want, "{} vs {want}", g.norm);
    // An unstable map has none.
    let unstable = Matrix6::from_diagonal(&Vector6::new(1.05, 0.0, 0.0, 0.0, 0.0, 0.0));
    assert!(gait_sensitivity_norm(&unstable, &b, &c, 100_000).is_none());
}

#[test]
fn the_basin_of_a_map_that_fails_far_from_its_fixed_point_is_that_distance() {
    // A contraction in the Euclidean norm (diagonal), failing further than 0.1 from x*: every
    // direction returns from sizes up to 0.1 and from none beyond.
    let x_star = toy_offset();
    let d = Matrix6::from_diagonal(&Vector6::new(0.9, -0.5, 0.3, 0.3, 0.0, 0.2));
    let step = move |x: &Vector6<f64>| Step {
        x_plus: x_star + d * (x - x_star),
        length: 0.3,
        duration: 0.4,
    };
    let mut map = |x: &Vector6<f64>| {
        if (x - x_star).norm() > 0.1 {
            return Err(StepFailure::Other("too far".into()));
        }
        Ok(step(x))
    };
    let settings = BasinSettings {
        steps: 200,
        iterations: 30,
        random_directions: 3,
        ..BasinSettings::default()
    };
    let dirs = basin_directions(&d, &settings);
    // Five distinct real multipliers (0.9, −0.5, 0.3, 0.2, 0), both signs; three random.
    assert_eq!(dirs.len(), 5 * 2 + 3);
    let b = basin(&mut map, &x_star, dirs, &settings, |_| ());
    assert_eq!(b.directions.len(), 13);
    for s in &b.directions {
        assert!(
            (s.size - 0.1).abs() < 1e-6 && s.fails_at.unwrap() > 0.1,
            "{}: {} .. {:?}",
            s.direction.label,
            s.size,
            s.fails_at
        );
        let v = Vector6::from(s.direction.direction);
        assert!((v.norm() - 1.0).abs() < 1e-12);
        if let Some(l) = s.direction.multiplier {
            assert!((d * v - v * l).norm() < 1e-10, "{l}: {v}");
        }
    }
    assert!((b.smallest - 0.1).abs() < 1e-6);
    // Without the failure every direction returns from the largest size.
    let mut plain = |x: &Vector6<f64>| Ok::<Step, StepFailure>(step(x));
    let b = basin(
        &mut plain,
        &x_star,
        basin_directions(&d, &settings),
        &settings,
        |_| (),
    );
    assert!(b
        .directions
        .iter()
        .all(|d| d.size == 1.0 && d.fails_at.is_none()));
}

#[test]
fn a_map_that_fails_is_an_outcome() {
    let mut map = |_: &Vector6<f64>| Err::<Step, _>(StepFailure::Other("fell".into()));
    let e = fixed_point(&mut map, &Vector6::zeros(), &NewtonSettings::default()).unwrap_err();
    assert_eq!(e, StepFailure::Other("fell".into()));
    // The step from the start works, every perturbed one fails.
    let mut map = |x: &Vector6<f64>| {
        if x.norm() > 0.0 {
            return Err(StepFailure::Other("fell".into()));
        }
        toy(x)
    };
    let f = fixed_point(&mut map, &Vector6::zeros(), &NewtonSettings::default()).unwrap();
    assert!(!f.converged);
    assert_eq!(
        f.stop,
        NewtonStop::StepFailed {
            reason: "fell".into()
        }
    );
}

/// A one-step walk that does not end in an impact ahead fails with the walk's outcome, named
/// without its step number (every step of the map is the walk's first).
#[test]
fn a_walker_step_that_falls_is_the_walks_outcome() {
    let row = biped_sim::row("velocity-0.9").unwrap().params();
    let mut map = WalkerMap::<M, _>::new(WalkConfig::default(), row.controller.build()).unwrap();
    // Thrown backwards: no step forwards.
    let x = Vector6::new(0.2, -0.2, 0.1, -4.0, 0.0, -4.0);
    match map.step(&x) {
        Err(e @ StepFailure::Walk(outcome)) => {
            assert!(!outcome.is_completed(), "{outcome:?}");
            let (walk, step) = (outcome.to_string(), e.to_string());
            assert!(walk.contains("in step 1 "), "{walk}");
            assert!(!step.contains("step 1") && !step.is_empty(), "{step}");
        }
        other => panic!("expected the walk's outcome, got {other:?}"),
    }
}

/// Table 1's velocity-0.9 row: the fixed point of its step map, stable, with ρ near the
/// project's measurement of 0.52 and one multiplier at 0.
#[test]
fn the_velocity_0_9_gait_has_a_stable_fixed_point() {
    let row = biped_sim::row("velocity-0.9").unwrap().params();
    let cfg = WalkConfig {
        integrator: Integrator::Dopri {
            rtol: ANALYSIS_RTOL,
            atol: ANALYSIS_ATOL,
        },
        ..WalkConfig::default()
    };
    let mut map = WalkerMap::<M, _>::new(cfg, row.controller.build()).unwrap();
    let c = analyse(&mut map, &row.x0(), &CycleSettings::default()).unwrap();
    assert!(c.failure.is_none(), "{:?} {:?}", c.failure, c.newton);
    let x = c.newton.x;
    // P(x*) again, by a separate one-step walk of a fresh walker.
    let walker = Walker::<M>::new(WalkConfig { steps: 1, ..cfg }).unwrap();
    let w = walker.run(&x, &mut row.controller.build());
    assert!(w.outcome.is_completed());
    let residual = (Vector6::from(w.steps[0].x_plus) - x).norm();
    assert!(residual < 1e-8, "||P(x*) - x*|| = {residual:e}");
    let rho = c.spectral_radius_fd.unwrap();
    assert!(rho < 1.0 && (rho - 0.52).abs() < 0.05, "rho = {rho}");
    let m = &c.multipliers;
    // The section's multiplier at 0 (post-impact states lie on the 5-dimensional image of
    // the guard). This gait has a second one that the differences do not tell from 0 (a
    // pair of modulus ~7e-8); the next is 6e-3.
    assert!(m[5].norm() < 1e-6, "the smallest multiplier {:?}", m[5]);
    assert!(m[3].norm() > 1e-3, "two multipliers at 0 at most: {m:?}");
    let g = c.gait.unwrap();
    assert!((g.velocity - 0.888).abs() < 0.01, "{g:?}");
    let gsn = c.gait_sensitivity.unwrap();
    assert!(gsn.norm.is_finite() && gsn.norm > 0.0);
    // The Jacobian is the derivative of the walked map: it predicts a perturbed step.
    let a = c.linearisation.unwrap().a;
    let d = Vector6::new(1.0, -0.5, 0.3, 2.0, -1.0, 0.5) * 1e-4;
    let s = map.step(&(x + d)).unwrap();
    let err = (s.x_plus - x - a * d).norm();
    assert!(
        err < 1e-2 * (a * d).norm(),
        "{err:e} vs {:e}",
        (a * d).norm()
    );
}

//! The orbit-stabilising iLQR controller (periodic Riccati through the impact) against the
//! simulated step map: its closed-loop multipliers, what its discrete model predicts, and a
//! perturbed start.

use biped_control::poincare::{
    analyse, spectral_radius, CycleSettings, WalkerMap, ANALYSIS_ATOL, ANALYSIS_RTOL,
};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan};
use biped_dynamics::DefaultModel as M;
use biped_sim::{Integrator, WalkConfig, Walker};
use nalgebra::Vector6;

/// The 0.88 m/s limit cycle found by `biped ilqr-tune` (the preset of `ilqr-walk`).
fn cycle_088() -> IlqrParams {
    IlqrParams::from_toml(
        include_str!("../../presets/ilqr-vel-0.877-cycle.toml"),
        std::path::Path::new("ilqr-vel-0.877-cycle.toml"),
    )
    .unwrap()
}

fn analysis_config() -> WalkConfig {
    WalkConfig {
        integrator: Integrator::Dopri {
            rtol: ANALYSIS_RTOL,
            atol: ANALYSIS_ATOL,
        },
        ..WalkConfig::default()
    }
}

/// Fixed point and finite-difference spectral radius of the kept plan under `policy`.
fn closed_loop(p: &IlqrParams, policy: ImpactPolicy) -> (Vector6<f64>, f64, IlqrController<M>) {
    let ctrl = IlqrController::<M>::new(p, policy).unwrap();
    let x0 = p.x0();
    let mut map = WalkerMap::<M, _>::new(analysis_config(), KeptPlan { inner: ctrl, x0 }).unwrap();
    let c = analyse(&mut map, &x0, &CycleSettings::default()).unwrap();
    assert!(c.failure.is_none(), "{policy}: {:?}", c.failure);
    assert!(c.newton.residual < 1e-8, "{policy}: {:?}", c.newton);
    let rho = c.spectral_radius_fd.unwrap();
    let x = c.newton.x;
    // A fresh controller (the map owns the analysed one).
    (x, rho, IlqrController::<M>::new(p, policy).unwrap())
}

/// At 0.88 m/s the plan's own gains give an unstable cycle (the finite-horizon gains are
/// shaped by the terminal cost); the periodic gains make it stable with ρ ≤ 0.5, and the
/// transverse linearisation of the plan predicts the simulated ρ.
#[test]
fn periodic_gains_stabilise_the_088_cycle_that_hold_leaves_unstable() {
    let p = cycle_088();
    let (_, rho_hold, _) = closed_loop(&p, ImpactPolicy::Hold);
    let (_, rho, ctrl) = closed_loop(&p, ImpactPolicy::Periodic);
    assert!(rho_hold > 1.0, "hold: ρ = {rho_hold}");
    assert!(rho <= 0.5, "periodic: ρ = {rho}");
    let gains = ctrl.periodic().unwrap().as_ref().unwrap();
    let predicted = spectral_radius(&gains.monodromy);
    assert!(
        (predicted - rho).abs() < 0.05,
        "predicted ρ {predicted} against the simulated {rho}"
    );
    assert_eq!(gains.gains.len(), ctrl.ocp().nodes());
}

/// A start 1e-2 off the fixed point in every component walks 100 steps and converges back
/// onto the cycle (both signs).
#[test]
fn a_start_off_the_fixed_point_returns_to_the_cycle() {
    let p = cycle_088();
    let (x_star, _, _) = closed_loop(&p, ImpactPolicy::Periodic);
    let walker = Walker::<M>::new(WalkConfig {
        steps: 100,
        ..WalkConfig::default()
    })
    .unwrap();
    for sign in [1.0, -1.0] {
        let start = x_star + Vector6::repeat(sign * 1e-2);
        let mut ctrl = KeptPlan {
            inner: IlqrController::<M>::new(&p, ImpactPolicy::Periodic).unwrap(),
            x0: p.x0(),
        };
        let w = walker.run(&start, &mut ctrl);
        assert!(w.outcome.is_completed(), "{sign}: {:?}", w.outcome);
        let first = (Vector6::from(w.steps[0].x_plus) - x_star).norm();
        let last = (Vector6::from(w.steps[99].x_plus) - x_star).norm();
        // The walk integrates at rtol 1e-8, the fixed point was found at 1e-11.
        assert!(
            last < 1e-5 && last < 1e-3 * first,
            "{sign}: {first:e} -> {last:e}"
        );
    }
}

/// The periodic recursion fails as a value on a plan that cannot index it (a stance angle
/// that does not increase), and the controller then plays the plan's own gains.
#[test]
fn a_plan_without_a_monotone_phase_is_an_error_not_a_panic() {
    use biped_control::periodic::{periodic_gains_from, PeriodicError, PeriodicWeights};
    use nalgebra::{Matrix6, SMatrix};
    let xs = vec![Vector6::zeros(); 4];
    let fx = vec![Matrix6::identity(); 3];
    let fu = vec![SMatrix::<f64, 6, 2>::zeros(); 3];
    let e = periodic_gains_from(
        &xs,
        &fx,
        &fu,
        &Matrix6::identity(),
        &PeriodicWeights::default(),
        1e-3,
    )
    .unwrap_err();
    assert_eq!(e, PeriodicError::PhaseNotMonotone(0));
}

/// The iLQR controller's closed-form `∂u/∂x` (the phase reading's `∂s/∂q1` term included)
/// against central differences of its `control`, for each gain set and plan reading.
#[test]
fn the_controller_jacobian_matches_finite_differences() {
    use biped_control::walking::PlanInterpolation;
    use biped_sim::control::{fd_control_jacobian, Controller};
    let mut p = cycle_088();
    for policy in [ImpactPolicy::Periodic, ImpactPolicy::Hold] {
        for reading in [PlanInterpolation::Phase, PlanInterpolation::Linear] {
            p.interpolation = Some(reading);
            let mut c = IlqrController::<M>::new(&p, policy).unwrap();
            let xs: Vec<Vector6<f64>> = c.ocp().xs().to_vec();
            c.reset(0, &p.x0());
            for (k, t) in [(40usize, 0.0405), (200, 0.2003), (350, 0.3507)] {
                // Between nodes, a little off the plan.
                let x =
                    (xs[k] + xs[k + 1]) * 0.5 + Vector6::new(2e-3, -1e-3, 3e-3, 0.02, -0.01, 0.03);
                let a = c.control_jacobian(t, &x, 0);
                let f = fd_control_jacobian(&mut c, t, &x, 0);
                let err = (a - f).amax();
                assert!(
                    err < 1e-5 * f.amax().max(1.0),
                    "{policy} {reading} node {k}: {err:e}\n{a}\n{f}"
                );
            }
        }
    }
}

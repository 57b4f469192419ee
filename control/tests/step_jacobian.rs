//! The analytic step-map Jacobian (variational equations along the swing flow and the
//! impact's Jacobian with its event-time term) against central differences of the simulated
//! step map.

use biped_control::poincare::spectral_radius;
use biped_control::poincare::{
    analyse, linearise, CycleSettings, StepMap, WalkerMap, ANALYSIS_ATOL, ANALYSIS_RTOL, REL_STEP,
};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::{Controller, StandardController};
use biped_sim::{row, Integrator, State, WalkConfig};
use nalgebra::{Matrix6, Vector2};

fn config() -> WalkConfig {
    WalkConfig {
        integrator: Integrator::Dopri {
            rtol: ANALYSIS_RTOL,
            atol: ANALYSIS_ATOL,
        },
        ..WalkConfig::default()
    }
}

fn rel(a: &Matrix6<f64>, b: &Matrix6<f64>) -> f64 {
    (a - b).abs().max() / b.abs().max()
}

/// The standard controller without its closed-form `∂u/∂x`: the trait's default (central
/// differences of `control`) is used.
struct ByDifferences(StandardController);

impl Controller for ByDifferences {
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        self.0.control(t, x, step)
    }
}

#[test]
fn analytic_jacobian_matches_finite_differences_of_the_walked_map() {
    let p = row("velocity-0.9").unwrap().params();
    let mut map = WalkerMap::<M, _>::new(config(), p.controller.build()).unwrap();
    assert!(map.analytic());
    // Away from the fixed point: the row's x0, a transient step.
    let x0 = p.x0();
    let an = map.jacobian(&x0, REL_STEP).unwrap();
    // Entries reach 1e4 there: a smaller difference step than the analysis default.
    let fd = linearise(&mut map, &x0, 1e-7).unwrap();
    assert_eq!(an.step, fd.step);
    let err = rel(&an.a, &fd.a);
    assert!(err < 1e-6, "A: relative error {err:e}\n{}\n{}", an.a, fd.a);
    let err_c = (an.c - fd.c).abs().max() / fd.c.abs().max();
    assert!(err_c < 1e-6, "C: relative error {err_c:e}");
    // The finite-difference default of ∂u/∂x gives the same Jacobian.
    let mut by_fd = WalkerMap::<M, _>::new(config(), ByDifferences(p.controller.build())).unwrap();
    let an_fd = by_fd.jacobian(&x0, REL_STEP).unwrap();
    assert!(rel(&an_fd.a, &an.a) < 1e-6);
}

/// With the constant horizontal hip force of §3.5.1 (its generalised force depends on q).
#[test]
fn analytic_jacobian_with_a_hip_force_matches_finite_differences() {
    let p = row("velocity-0.9").unwrap().params();
    let cfg = WalkConfig {
        hip_force: 10.0,
        ..config()
    };
    let mut map = WalkerMap::<M, _>::new(cfg, p.controller.build()).unwrap();
    let x0 = p.x0();
    let an = map.jacobian(&x0, REL_STEP).unwrap();
    let fd = linearise(&mut map, &x0, 1e-7).unwrap();
    let err = rel(&an.a, &fd.a);
    assert!(err < 1e-6, "relative error {err:e}");
    // The force changes the map: the Jacobian without it is different.
    let mut free = WalkerMap::<M, _>::new(config(), p.controller.build()).unwrap();
    assert!(rel(&free.jacobian(&x0, REL_STEP).unwrap().a, &an.a) > 1e-3);
}

#[test]
fn analytic_and_finite_difference_spectral_radii_agree_at_the_fixed_point() {
    let p = row("velocity-0.9").unwrap().params();
    let mut map = WalkerMap::<M, _>::new(config(), p.controller.build()).unwrap();
    let c = analyse(&mut map, &p.x0(), &CycleSettings::default()).unwrap();
    assert!(c.failure.is_none(), "{:?}", c.failure);
    assert!(c.newton.residual < 1e-9, "{:?}", c.newton);
    let (an, fd) = (c.linearisation_analytic.unwrap(), c.linearisation.unwrap());
    let err = rel(&an.a, &fd.a);
    assert!(err < 1e-5, "relative error {err:e}");
    let (rho, rho_fd) = (c.spectral_radius.unwrap(), c.spectral_radius_fd.unwrap());
    assert!((rho - rho_fd).abs() < 1e-5, "{rho} vs {rho_fd}");
    assert!(rho < 1.0);
    // The section's multiplier 0 is exactly there.
    assert!(c.multipliers_analytic[5].norm() < 1e-6);
}

/// The iLQR controller read in phase (its `∂u/∂x`, with the ∂/∂q1 term of the phase, by the
/// trait's finite-difference default) on the limit-cycle preset, holding its plan: the
/// analytic Jacobian (at the analysis tolerances) against tight finite differences (rtol
/// 1e-13, relative step 1e-5).
#[test]
fn analytic_jacobian_of_the_ilqr_controller_matches_finite_differences() {
    let text = include_str!("../../presets/ilqr-vel-0.877-cycle.toml");
    let p = IlqrParams::from_toml(text, std::path::Path::new("ilqr-vel-0.877-cycle.toml")).unwrap();
    let x0 = p.x0();
    let map_with = |rtol: f64| {
        let inner = IlqrController::<M>::new(&p, ImpactPolicy::Hold).unwrap();
        let cfg = WalkConfig {
            integrator: Integrator::Dopri {
                rtol,
                atol: rtol * 1e-2,
            },
            ..WalkConfig::default()
        };
        WalkerMap::<M, _>::new(cfg, KeptPlan { inner, x0 }).unwrap()
    };
    let an = map_with(ANALYSIS_RTOL).jacobian(&x0, REL_STEP).unwrap();
    let fd = linearise(&mut map_with(1e-13), &x0, 1e-5).unwrap();
    let err = rel(&an.a, &fd.a);
    assert!(err < 1e-5, "relative error {err:e}");
    let (rho, rho_fd) = (spectral_radius(&an.a), spectral_radius(&fd.a));
    // The gait the issue measures as unstable under its plan's own gains (ρ ≈ 1.07).
    assert!(
        (rho - rho_fd).abs() < 1e-6 && rho > 1.0,
        "{rho} vs {rho_fd}"
    );
}

//! The iLQR walking controller (eq 40) against its plan, and the limit-cycle search (§3.4).

use biped_control::limit_cycle::{polish_fixed_point, CycleObjective, CycleSpec};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy, PlanInterpolation};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::Controller;
use biped_sim::{WalkConfig, Walker};
use nalgebra::Vector6;

fn controller(interp: PlanInterpolation, policy: ImpactPolicy) -> IlqrController<M> {
    let mut p = IlqrParams::row("vel-0.877").unwrap();
    p.interpolation = Some(interp);
    IlqrController::new(&p, policy).unwrap()
}

#[test]
fn on_the_plan_the_controller_plays_u_star_and_off_it_eq_40() {
    for interp in [
        PlanInterpolation::Zoh,
        PlanInterpolation::Linear,
        PlanInterpolation::Phase,
    ] {
        let mut c = controller(interp, ImpactPolicy::Hold);
        let (xs, us) = (c.ocp().xs().to_vec(), c.ocp().us().to_vec());
        let gains = c.ocp().report_gains();
        let dt = c.ocp().params().dt;
        let mut checked = 0;
        for k in (5..400).step_by(37) {
            let u = c.control(k as f64 * dt, &xs[k], 0);
            assert!(
                (u - us[k]).amax() < 1e-9,
                "{interp:?} node {k}: {u} vs {}",
                us[k]
            );
            // Off the plan, u = u* + K δ where no torque saturates (δq1 = 0: the phase
            // reading indexes the plan by q1).
            if us[k].amax() < 25.0 {
                let d = Vector6::new(0.0, -2e-4, 1e-4, 1e-3, 2e-3, -1e-3);
                let u = c.control(k as f64 * dt, &(xs[k] + d), 0);
                let want = us[k] + gains[k] * d;
                assert!((u - want).amax() < 1e-9, "{interp:?} {k}: {u} vs {want}");
                assert!((gains[k] * d).amax() > 1e-3, "the feedback acts");
                checked += 1;
            }
        }
        assert!(checked > 3);
    }
}

#[test]
fn replan_starts_the_new_plan_at_the_post_impact_state() {
    let mut c = controller(PlanInterpolation::Phase, ImpactPolicy::Replan);
    let x0 = c.ocp().xs()[0];
    let walker = Walker::<M>::new(WalkConfig {
        steps: 2,
        ..WalkConfig::default()
    })
    .unwrap();
    let w = walker.run(&x0, &mut c);
    assert!(!w.steps.is_empty(), "{}", w.outcome);
    let last = w.steps.last().unwrap();
    assert!(c.stats().replans >= 1);
    let plan_start = c.ocp().xs()[0];
    let x_plus = Vector6::from(last.x_plus);
    assert!(
        (plan_start - x_plus).amax() < 1e-12,
        "{plan_start} vs {x_plus}"
    );
}

#[test]
fn polishing_solves_the_fixed_point_of_one_step() {
    let one = CycleObjective::<M>::new(CycleSpec::new(1)).unwrap();
    let p = IlqrParams::row("vel-0.877").unwrap();
    let start = one.evaluate(&p).first_residual;
    let (phi, r) = polish_fixed_point(&one, &p, &p.phi(), 4).expect("Newton lowers ||g||");
    // Four FD-Newton iterations on a map with integration noise: a clear reduction, not a
    // rate (0.48 → 0.02–0.09 depending on the build's rounding).
    assert!(r < 0.3 * start, "||x+ - x0||: {start} -> {r}");
    // The residual it reports is the one a fresh evaluation finds.
    let again = one.evaluate(&p.with_phi(&phi)).first_residual;
    assert!((again - r).abs() < 1e-9 * start.max(1.0), "{again} vs {r}");
}

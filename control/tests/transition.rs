//! Entering a forced gait with the force known from t = 0 (`biped_control::transition`): the
//! clearance penalty's derivatives, what it does to a plan, and a transition that walks.

use biped_control::mpc::MpcNode;
use biped_control::ocp::{running_models, Control, DynamicsCache, State};
use biped_control::schedule::library::{Library, FORCED};
use biped_control::transition::{search, target_gait, ClearanceNode, FollowUp, TransitionSettings};
use biped_control::walking::IlqrParams;
use biped_dynamics::dynamics::swing_foot;
use biped_dynamics::DefaultModel as M;
use box_fddp::action::{RunningData, RunningModel};

fn foot_height(x: &State) -> f64 {
    swing_foot::<M>(&x.fixed_rows::<3>(0).into())[1]
}

#[test]
fn the_clearance_penalty_adds_its_exact_gradient_to_the_running_node() {
    let p = IlqrParams::row("robust-0.8").unwrap().ocp();
    let run = running_models::<M>(&p)[40];
    let x = State::from_column_slice(&[-0.2, 0.25, 0.3, 0.9, -0.5, 2.0]);
    let u = Control::new(3.0, -7.0);
    // The penalty is active: the foot is below z_min.
    let z_min = foot_height(&x) + 0.02;
    let node = ClearanceNode::<M> {
        node: MpcNode::Run(run),
        z_min,
        weight: 1e4,
    };
    let cost = |x: &State| {
        let mut d = RunningData::new(DynamicsCache::empty());
        node.calc(&mut d, x, &u);
        d.cost
    };
    let mut d = RunningData::new(DynamicsCache::empty());
    node.calc(&mut d, &x, &u);
    node.calc_diff(&mut d, &x, &u);
    let mut plain = RunningData::new(DynamicsCache::empty());
    MpcNode::<M>::Run(run).calc(&mut plain, &x, &u);
    assert!((d.cost - plain.cost - 1e4 * 0.02f64.powi(2)).abs() < 1e-9 * d.cost);
    for j in 0..6 {
        let h = 1e-6;
        let (mut a, mut b) = (x, x);
        a[j] += h;
        b[j] -= h;
        let fd = (cost(&a) - cost(&b)) / (2.0 * h);
        assert!(
            (d.lx[j] - fd).abs() <= 1e-5 * fd.abs().max(1.0),
            "lx[{j}] = {} against {fd}",
            d.lx[j]
        );
    }
    // Above z_min it charges nothing.
    let high = ClearanceNode::<M> {
        z_min: z_min - 0.04,
        ..node
    };
    let mut e = RunningData::new(DynamicsCache::empty());
    high.calc(&mut e, &x, &u);
    assert_eq!(e.cost, plain.cost);
}

/// One candidate first step from robust-0.8's x0 into the library gait whose band holds
/// `force`.
fn one(force: f64, alpha: f64, step: f64, horizon: f64, weight: f64) -> (f64, bool, usize) {
    let lib = Library::load(FORCED).unwrap();
    let gait = target_gait(&lib, None, force).unwrap();
    let s = TransitionSettings {
        alphas: vec![alpha],
        step_lengths: vec![step],
        horizons: vec![horizon],
        weight,
        ..TransitionSettings::default()
    };
    let start = lib.gaits[lib.start].params.x0();
    let then = FollowUp::Ilqr(gait.impact);
    let r = search::<M>(&start, force, &gait.params, then, &s, &|| {}).unwrap();
    assert_eq!(r.len(), 1);
    assert!(r[0].feasible && r[0].cost.is_finite());
    (r[0].z_lowest, r[0].plan_walks, r[0].steps_walked)
}

#[test]
fn without_the_clearance_penalty_the_reports_costs_put_the_foot_through_the_ground() {
    let s = TransitionSettings::default();
    let (without, _, _) = one(-51.0, 0.6, 0.1, 0.5, 0.0);
    let (with, _, _) = one(-51.0, 0.6, 0.1, 0.5, s.weight);
    assert!(without < -0.01, "lowest swing foot {without} m");
    assert!(with >= s.z_min - 5e-4, "lowest swing foot {with} m");
}

#[test]
fn a_planned_first_step_walks_robust_0_8_into_the_minus_30_newton_gait() {
    let (z, plan_walks, steps) = one(-30.0, 0.4, 0.15, 0.5, TransitionSettings::default().weight);
    assert!(plan_walks, "lowest swing foot {z}");
    assert_eq!(steps, 30);
}

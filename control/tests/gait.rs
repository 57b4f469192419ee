//! The periodic free-time problem (`biped gait`): one solve from Table 2's vel-0.877 row and
//! one from the limit cycle `ilqr-tune` found, each checked on its own terms and against the
//! hybrid simulator.

use biped_control::gait::{self, GaitObjective, GaitOptimum, GaitSettings, GaitSpec, GaitTarget};
use biped_control::walking::{IlqrParams, CYCLE_PRESETS};
use biped_dynamics::DefaultModel as M;
use std::path::Path;

fn solved(start: IlqrParams, target: GaitTarget, objective: GaitObjective) -> GaitOptimum {
    let spec = GaitSpec {
        start,
        target,
        objective,
    };
    gait::solve::<M>(&spec, &GaitSettings::default(), &mut |_| {}).unwrap()
}

/// Target met, torque box and clearance held, and the optimum periodic through the impact.
fn check_optimum(g: &GaitOptimum) {
    let v = g.spec.target.value();
    assert!(g.converged, "not converged: violation {}", g.violation);
    assert!(
        ((g.achieved - v) / v).abs() <= 1e-6,
        "target {v}, achieved {}",
        g.achieved
    );
    assert!(g.max_torque <= 30.0 + 1e-9, "torque {}", g.max_torque);
    assert!(g.min_clearance >= -1e-9, "clearance {}", g.min_clearance);
    let n = g.us.len();
    let xn = g.xs[n];
    let imp = biped_dynamics::dynamics::impact_jacobian::<M>(
        &nalgebra::Vector3::new(xn[0], xn[1], xn[2]),
        &nalgebra::Vector3::new(xn[3], xn[4], xn[5]),
    )
    .unwrap()
    .impact;
    let x0 = g.xs[0];
    for i in 0..3 {
        assert!((imp.q_plus[i] - x0[i]).abs() <= 1e-8, "q+ {i}");
        assert!((imp.dq_plus[i] - x0[3 + i]).abs() <= 1e-8, "dq+ {i}");
    }
    assert!((n as f64 * g.dt - g.duration).abs() <= 1e-12);
}

#[test]
fn the_gait_is_periodic_on_target_and_a_fixed_point_of_its_controller_on_the_simulator() {
    let g = solved(
        IlqrParams::row("vel-0.877").unwrap(),
        GaitTarget::Velocity(0.877),
        GaitObjective::Report,
    );
    check_optimum(&g);
    // Written and read back, the controller's plan is the gait: its cost is the optimum's.
    let p = g.params();
    let dir = tempfile_dir();
    let file = dir.join("gait.toml");
    p.write(&file).unwrap();
    let read = IlqrParams::read(&file).unwrap();
    assert_eq!(read, p);
    let plan = gait::plan_cost::<M>(&read).unwrap();
    assert!(
        ((plan - g.cost) / g.cost).abs() <= 1e-5,
        "plan {plan}, gait {}",
        g.cost
    );
    // On the hybrid simulator the closed loop's fixed point is found and stable; the file with
    // it walks one step back onto its own x0 with a freshly built controller.
    let cfg = gait::analysis_config();
    let cl = gait::close_loop::<M>(&read, &cfg, &Default::default()).unwrap();
    assert!(cl.residual <= 1e-8, "residual {}", cl.residual);
    assert!(cl.spectral_radius < 1.0, "rho {}", cl.spectral_radius);
    let x0 = nalgebra::Vector6::from(cl.params.x0());
    let c = biped_control::walking::IlqrController::<M>::new(
        &cl.params,
        biped_control::walking::ImpactPolicy::Periodic,
    )
    .unwrap();
    let walker = biped_sim::Walker::<M>::new(cfg).unwrap();
    let mut ctrl = c;
    let walk = walker.run(&cl.params.x0(), &mut ctrl);
    let s = walk.steps.first().expect("one step");
    let back = nalgebra::Vector6::from(s.x_plus);
    assert!(
        (back - x0).norm() <= 1e-6,
        "|P(x0) - x0| = {}",
        (back - x0).norm()
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn from_ilqr_tunes_cycle_the_gait_costs_no_more_than_the_cycle_plan() {
    let (_, file, text) = CYCLE_PRESETS[0];
    let cycle = IlqrParams::from_toml(text, Path::new(file)).unwrap();
    let tuned = gait::plan_cost::<M>(&cycle).unwrap();
    let v = cycle.step / cycle.horizon;
    let g = solved(cycle, GaitTarget::Velocity(v), GaitObjective::Report);
    check_optimum(&g);
    assert!(
        g.cost <= tuned,
        "gait {}, ilqr-tune's cycle {tuned}",
        g.cost
    );
}

#[test]
fn frequency_and_step_length_targets_are_met_with_effort() {
    let start = IlqrParams::row("vel-0.877").unwrap();
    for target in [GaitTarget::Frequency(2.4), GaitTarget::StepLength(0.3)] {
        let g = solved(start.clone(), target, GaitObjective::Effort);
        check_optimum(&g);
    }
}

fn tempfile_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("biped-gait-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

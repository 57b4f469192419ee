//! The MPC: the hybrid horizon's derivatives against finite differences across the impact
//! node, the unperturbed MPC walk against the open-loop optimum, no allocation per tick,
//! and the checks of its settings; the tracking cost's nodes, its unperturbed walk, and its
//! walk through the report's sensor noise behind the filter.

use biped_control::estimator::{Ekf, EkfSettings};
use biped_control::mpc::{
    CyclePlan, MpcController, MpcCost, MpcError, MpcNode, MpcProblem, MpcSettings, PlanIndex,
    ValueTerminal,
};
use biped_control::ocp::{BipedOcp, Control, State};
use biped_control::periodic::{periodic_gains, PeriodicWeights};
use biped_control::robustness::{REPORT_SIGMA_DQ, REPORT_SIGMA_Q};
use biped_control::walking::IlqrParams;
use biped_dynamics::DefaultModel as M;
use biped_sim::control::Controller;
use biped_sim::disturbance::{NoisyController, StateNoise};
use biped_sim::{Integrator, WalkConfig, Walker};
use box_fddp::{check_running_model, check_terminal_model};
use test_support::count_allocations;

#[global_allocator]
static GLOBAL: test_support::CountingAllocator = test_support::CountingAllocator;

const ROW: &str = "vel-0.877";

/// The limit cycle `biped ilqr-walk` walks by default (`Δ(x*_N) = x0` to 7e-7).
fn cycle() -> IlqrParams {
    let file = "presets/ilqr-vel-0.877-cycle.toml";
    let text = include_str!("../../presets/ilqr-vel-0.877-cycle.toml");
    IlqrParams::from_toml(text, std::path::Path::new(file)).unwrap()
}

fn plan() -> CyclePlan<M> {
    let mut ocp = BipedOcp::<M>::from_row(ROW).unwrap();
    ocp.solve();
    CyclePlan::from_ocp(&ocp)
}

/// The plan of the limit cycle with the tracking costs.
fn tracked_plan() -> CyclePlan<M> {
    let p = cycle();
    let mut ocp = BipedOcp::<M>::new(p.ocp()).unwrap();
    ocp.solve();
    let w = PeriodicWeights::default();
    let g = periodic_gains::<M>(&p.ocp(), ocp.xs(), ocp.us(), &w).unwrap();
    CyclePlan::from_ocp(&ocp).with_tracking(&g, &w)
}

/// The tracking MPC of `biped robustness`'s `mpc-track`: read by phase, a 0.1 s horizon.
fn track_settings() -> MpcSettings {
    MpcSettings {
        horizon: 0.1,
        index: PlanIndex::Phase,
        cost: MpcCost::Track,
        ..settings()
    }
}

#[test]
fn tracking_nodes_are_zero_on_the_plan_and_match_finite_differences() {
    let plan = tracked_plan();
    assert!(plan.is_tracking());
    let n = plan.nodes();
    for p in [0, 90, n - 1, n] {
        let node = plan.node(p);
        assert!(
            matches!(
                (p < n, &node),
                (true, MpcNode::Track(_)) | (false, MpcNode::Impact(_))
            ),
            "{p}: {node:?}"
        );
        let (x, u) = (plan.state(p), plan.control(p));
        let mut d =
            box_fddp::action::RunningData::new(box_fddp::action::RunningModel::create_extra(&node));
        box_fddp::action::RunningModel::calc(&node, &mut d, &x, &u);
        box_fddp::action::RunningModel::calc_diff(&node, &mut d, &x, &u);
        assert_eq!(d.cost, 0.0, "{p}: the plan costs nothing");
        if p < n {
            assert!(d.lx.amax() == 0.0 && d.lu.amax() == 0.0, "{p}");
        }
        for (k, dx) in [0.02, -0.05].into_iter().enumerate() {
            let x = x + State::from_fn(|i, _| dx * (1.0 + i as f64 * 0.3));
            let u = u + Control::new(1.5 - k as f64, -2.0 + k as f64);
            let c = check_running_model(&node, &x, &u, 1e-6);
            assert!(c.fx.rel() < 1e-6 && c.max_first_order() < 1e-6, "{p}:\n{c}");
            // The tracking cost is quadratic: its Hessians are exact.
            assert!(c.lxx.rel() < 1e-6 && c.luu.rel() < 1e-9, "{p}:\n{c}");
        }
        // The terminal is the periodic value function: zero and flat on the plan.
        let v = plan.value(p);
        assert_eq!(v.vx, State::zeros());
        assert!(v.vxx.symmetric_eigenvalues().min() > -1e-9, "{p}: not PSD");
        let x = plan.state(p) + State::from_fn(|i, _| 0.01 * (i as f64 - 2.0));
        check_terminal_model(&v, &x, 1e-6).assert_within(1e-6, 1e-5);
    }
}

#[test]
fn unperturbed_tracking_mpc_stays_on_the_plan() {
    // On the problem's own discretisation the plan costs nothing, so every tick's solution
    // is close to the plan's tail and the walk to the plan.
    let p = cycle();
    let (walk, dev, _) = first_step_off_the_plan(&p, track_settings(), 1);
    // Within the task MPC's tolerance on this plant: the phase reading takes the node whose
    // q1* is the last not above the measured q1, up to one node behind the plan's own.
    assert!(dev < 5e-4, "angles off the plan by {dev}");
    assert!((walk.steps[0].duration - p.horizon).abs() < 1e-3);
}

#[test]
fn behind_the_filter_the_tracking_mpc_walks_the_reports_noise_the_task_mpc_does_not() {
    // Report §3.5.1's gait and sensor noise (σ_q, σ_q̇ at 1 kHz, ±3σ), 10 steps.
    let p = IlqrParams::row("robust-0.8").unwrap();
    let noisy_walk = |s: MpcSettings, seed: u64| {
        let c = MpcController::<M>::new(&p, s).unwrap();
        let ekf = Ekf::<_, M>::new(
            c,
            &p.ocp(),
            EkfSettings::for_sensors(REPORT_SIGMA_Q, REPORT_SIGMA_DQ, 30.0),
        );
        let noise = StateNoise::new(REPORT_SIGMA_Q, REPORT_SIGMA_DQ, seed);
        let cfg = WalkConfig {
            steps: 10,
            integrator: s.plant_integrator(10),
            ..WalkConfig::default()
        };
        let walk = Walker::<M>::new(cfg)
            .unwrap()
            .run(&p.x0(), &mut NoisyController::new(ekf, noise));
        walk.outcome
    };
    for seed in [1, 2] {
        let o = noisy_walk(track_settings(), seed);
        assert!(o.is_completed(), "tracking, seed {seed}: {o}");
    }
    let task = MpcSettings {
        horizon: p.horizon + 0.03,
        ..settings()
    };
    let o = noisy_walk(task, 1);
    assert!(!o.is_completed(), "the task cost was expected to fall: {o}");
}

#[test]
fn impact_node_derivatives_match_finite_differences() {
    let plan = plan();
    let n = plan.nodes();
    let node = plan.node(n);
    assert!(matches!(node, MpcNode::Impact(_)));
    // Around the planned pre-impact state, and away from it.
    for (k, dx) in [0.0, 0.05, -0.08].into_iter().enumerate() {
        let x = plan.state(n) + State::from_fn(|i, _| dx * (1.0 + i as f64 * 0.3));
        let u = Control::new(1.5 - k as f64, -2.0 + k as f64);
        let c = check_running_model(&node, &x, &u, 1e-6);
        // Fx is the exact impact Jacobian DΔ; the costs' first derivatives are exact and
        // their Hessians Gauss–Newton (exact in u).
        assert!(c.fx.rel() < 1e-7, "fx:\n{c}");
        assert!(c.max_first_order() < 1e-6, "{c}");
        assert!(c.luu.rel() < 1e-9 && c.lxu.max_abs < 1e-9, "{c}");
    }
}

#[test]
fn value_terminal_is_its_quadratic() {
    let plan = plan();
    for p in [0, 17, plan.nodes()] {
        let v: ValueTerminal = plan.value(p);
        let x = plan.state(p) + State::from_fn(|i, _| 0.01 * (i as f64 - 2.0));
        check_terminal_model(&v, &x, 1e-6).assert_within(1e-6, 1e-5);
    }
}

/// The state at the end of a horizon that crosses the impact, differentiated with respect
/// to the initial state: the product of the nodes' `Fx` (running, impact, running) against
/// central differences of the rollout.
#[test]
fn horizon_sensitivity_across_the_impact_matches_finite_differences() {
    let plan = plan();
    let n = plan.nodes();
    let (p0, h) = (n - 6, 12);
    let models: Vec<MpcNode<M>> = (0..h).map(|i| plan.node(plan.advance(p0, i))).collect();
    assert!(matches!(models[6], MpcNode::Impact(_)));
    let us: Vec<Control> = (0..h).map(|i| plan.control(plan.advance(p0, i))).collect();
    let x0 = plan.state(p0);
    let mut pb = MpcProblem::<M>::new(x0, models, plan.value(plan.advance(p0, h)));
    let mut xs = vec![x0; h + 1];
    pb.rollout_into(&us, &mut xs);
    // The impact really happens in the rollout: q1 and q2 swap.
    assert!((xs[7][0] - xs[6][1]).abs() < 1e-12 && (xs[7][1] - xs[6][0]).abs() < 1e-12);
    pb.calc_diff(&xs, &us);
    let mut chain = nalgebra::SMatrix::<f64, 6, 6>::identity();
    for d in pb.running_datas() {
        chain = d.fx * chain;
    }
    let eps = 1e-6;
    let mut err: f64 = 0.0;
    for j in 0..6 {
        let mut end = |s: f64| {
            let mut x = x0;
            x[j] += s;
            pb.set_x0(x);
            let mut ys = vec![x; h + 1];
            pb.rollout_into(&us, &mut ys);
            ys[h]
        };
        let fd = (end(eps) - end(-eps)) / (2.0 * eps);
        for i in 0..6 {
            err = err.max((fd[i] - chain[(i, j)]).abs() / (1.0 + chain[(i, j)].abs()));
        }
    }
    assert!(err < 1e-5, "relative error {err:e}");
}

/// One step of the MPC of `s` from `p`'s x0 on the plant of `substeps` steps per tick: the
/// walk, the largest deviation of its angles from the plan at the ticks, and the controller.
fn first_step_off_the_plan(
    p: &IlqrParams,
    s: MpcSettings,
    substeps: usize,
) -> (biped_sim::Walk, f64, MpcController<M>) {
    let mut c = MpcController::<M>::new(p, s).unwrap();
    let cfg = WalkConfig {
        steps: 1,
        integrator: s.plant_integrator(substeps),
        output_period: Some(s.tick()),
        ..WalkConfig::default()
    };
    let walk = Walker::<M>::new(cfg).unwrap().run(&p.x0(), &mut c);
    assert!(walk.outcome.is_completed(), "{substeps}: {}", walk.outcome);
    let plan = c.plan();
    let mut dev: f64 = 0.0;
    for smp in walk.samples.iter().filter(|s| !s.pre_impact && s.step == 1) {
        let k = (smp.t_step / plan.dt()).round() as usize;
        if k <= plan.nodes() {
            let d = smp.x - plan.state(k);
            dev = dev.max(d.fixed_rows::<3>(0).amax());
        }
    }
    (walk, dev, c)
}

fn settings() -> MpcSettings {
    MpcSettings {
        iterations: 2,
        time_budget: f64::INFINITY,
        ..MpcSettings::default()
    }
}

/// Unperturbed, on a plant that is the problem's own discretisation (semi-implicit Euler at
/// the 1 ms node step), the MPC walks the open-loop optimum's first step, with a horizon that
/// stops before the impact (until the last 100 ms) and with one that always crosses it; on
/// the finer plant (10 steps per tick) it stays close to it.
#[test]
fn unperturbed_mpc_reproduces_the_open_loop_optimum() {
    let p = cycle();
    for (substeps, horizon, tol_q, tol_t) in [
        (1, 0.1, 5e-4, 1e-3),
        (1, 0.45, 2e-3, 1e-3),
        (10, 0.1, 1.5e-2, 1e-3),
    ] {
        let s = MpcSettings {
            horizon,
            ..settings()
        };
        let (walk, dev, c) = first_step_off_the_plan(&p, s, substeps);
        assert!(
            dev < tol_q,
            "{substeps} steps per tick, horizon {horizon} s: angles off the plan by {dev}"
        );
        let duration = walk.steps[0].duration;
        let t_plan = p.horizon;
        assert!(
            (duration - t_plan).abs() < tol_t,
            "{substeps}: step of {duration} s against T = {t_plan} s"
        );
        assert_eq!(c.failures(), 0);
        let st = c.stats().summary();
        assert!(st.ticks as f64 >= duration * s.rate - 1.0, "{st:?}");
        assert!(st.iterations_mean >= 1.0 && st.iterations_mean <= 2.0);
    }
}

/// No tick allocates: with the short horizon and with one that crosses the impact (whose
/// touchdown re-aligns the warm start to the part after the impact node).
#[test]
fn a_tick_does_not_allocate() {
    let row = IlqrParams::row(ROW).unwrap();
    // The tracking cost on the limit cycle (whose plan has periodic gains), its horizon
    // crossing the impact.
    let tracking = MpcSettings {
        horizon: 0.45,
        ..track_settings()
    };
    for (p, s) in [
        (&row, settings()),
        (&row, MpcSettings::crossing(row.horizon)),
        (&cycle(), tracking),
    ] {
        let mut c = MpcController::<M>::new(p, s).unwrap();
        let mut x = p.x0();
        c.reset(0, &x);
        let _ = c.control(0.0, &x, 0);
        let n = count_allocations(|| {
            for k in 1..40 {
                x[0] += 1e-3;
                let u = c.control(k as f64 * 1e-3, &x, 0);
                assert!(u.iter().all(|v| v.is_finite()));
            }
            // A touchdown and the next step's first ticks (the re-alignment).
            c.on_impact(1, &x);
            for k in 0..5 {
                let _ = c.control(k as f64 * 1e-3, &x, 1);
            }
        });
        assert_eq!(n, 0, "{n} allocations with {} nodes", c.horizon_nodes());
        assert_eq!(c.stats().ticks(), 45);
    }
}

#[test]
fn settings_are_checked() {
    let p = IlqrParams::row(ROW).unwrap();
    let bad = |s: MpcSettings| match MpcController::<M>::new(&p, s) {
        Err(MpcError::Setting(k, m)) => format!("{k}: {m}"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted {s:?}"),
    };
    let d = MpcSettings::default();
    assert!(bad(MpcSettings { rate: 300.0, ..d }).starts_with("rate: 300 Hz"));
    assert!(bad(MpcSettings { rate: 2000.0, ..d }).starts_with("rate:"));
    assert!(bad(MpcSettings { iterations: 0, ..d }).starts_with("iterations:"));
    assert!(bad(MpcSettings { horizon: -1.0, ..d }).starts_with("horizon:"));
    assert!(bad(MpcSettings {
        horizon: f64::NAN,
        ..d
    })
    .starts_with("horizon:"));
    assert!(bad(MpcSettings {
        time_budget: 0.0,
        ..d
    })
    .starts_with("time_budget:"));
    assert!(MpcController::<M>::new(&p, MpcSettings { rate: 250.0, ..d }).is_ok());
}

/// The MPC is a sampled-data controller: the walker stops at its ticks whatever the plant, so
/// on the adaptive dopri plant it walks the same closed loop as on semi-implicit Euler, to
/// the latter's first-order accuracy (the difference shrinks with its step).
#[test]
fn mpc_on_dopri_equals_mpc_on_the_semi_implicit_plant_to_its_accuracy() {
    let p = cycle();
    let s = settings();
    let walk = |integrator: Integrator| {
        let mut c = MpcController::<M>::new(&p, s).unwrap();
        let cfg = WalkConfig {
            steps: 4,
            integrator,
            ..WalkConfig::default()
        };
        let w = Walker::<M>::new(cfg).unwrap().run(&p.x0(), &mut c);
        assert!(w.outcome.is_completed(), "{integrator:?}: {}", w.outcome);
        // One solve per tick of every step.
        let ticks: usize = w
            .steps
            .iter()
            .map(|st| (st.duration * s.rate + 1e-6).floor() as usize + 1)
            .sum();
        assert_eq!(c.stats().summary().ticks, ticks, "{integrator:?}");
        w
    };
    let dopri = walk(Integrator::Dopri {
        rtol: 1e-10,
        atol: 1e-12,
    });
    let gap = |dt: f64| {
        let w = walk(Integrator::SemiImplicit { dt });
        w.steps
            .iter()
            .zip(&dopri.steps)
            .flat_map(|(a, b)| a.x_plus.iter().zip(&b.x_plus).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max)
    };
    let (coarse, fine) = (gap(s.tick() / 10.0), gap(s.tick() / 100.0));
    assert!(coarse < 2.5e-3, "0.1 ms plant off dopri's by {coarse:e}");
    assert!(
        fine < coarse / 5.0,
        "first order: 0.01 ms plant off by {fine:e}, 0.1 ms by {coarse:e}"
    );
}

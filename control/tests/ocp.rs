//! The biped's optimal-control problem (report §3.3): derivatives of the action
//! models against finite differences, and the "Vel 0.877" solve against Crocoddyl 3.2.1's
//! figures (26 iterations, cost 3.1299, swing foot at T ≈ (0.363, −0.011) m).

use biped_control::ocp::{
    running_models, BipedOcp, BipedRunning, BipedTerminal, Control, CostConvention, OcpParams,
    ReferenceInterpolation, State, TABLE2,
};
use biped_dynamics::dynamics::{forward_dynamics, swing_foot};
use biped_dynamics::DefaultModel as M;
use box_fddp::{check_running_model, check_terminal_model, RunningModel, TerminalModel};
use nalgebra::{Vector2, Vector3};
use test_support::count_allocations;

/// Crocoddyl 3.2.1's cost on the report's problem (26 iterations of its box-FDDP).
const CROCODDYL_COST: f64 = 3.1299;
/// Swing-foot landing point of the report's problem.
const LANDING: [f64; 2] = [0.363, -0.011];

#[global_allocator]
static GLOBAL: test_support::CountingAllocator = test_support::CountingAllocator;

/// SplitMix64 in [lo, hi).
fn uniform(seed: &mut u64, lo: f64, hi: f64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
}

fn random_point(seed: &mut u64) -> (State, Control) {
    let mut r = |lo, hi| uniform(seed, lo, hi);
    (
        State::new(
            r(-0.6, 0.6),
            r(-0.6, 0.6),
            r(-0.3, 0.9),
            r(-3.0, 3.0),
            r(-3.0, 3.0),
            r(-6.0, 6.0),
        ),
        Control::new(r(-30.0, 30.0), r(-30.0, 30.0)),
    )
}

fn foot(x: &State) -> Vector2<f64> {
    swing_foot::<M>(&Vector3::new(x[0], x[1], x[2]))
}

#[test]
fn running_model_matches_semi_implicit_euler_and_the_stated_cost() {
    let p = OcpParams::report();
    let models = running_models::<M>(&p);
    let mut seed = 1;
    for t in [0, 100, 420] {
        let m = &models[t];
        let (x, u) = random_point(&mut seed);
        let mut d = m.create_data();
        m.calc(&mut d, &x, &u);
        let (q, dq) = (x.fixed_rows::<3>(0), x.fixed_rows::<3>(3));
        let ddq = forward_dynamics::<M>(&q.into_owned(), &dq.into_owned(), &u);
        let dq1 = dq + p.dt * ddq;
        let q1 = q + p.dt * dq1;
        assert!((d.xnext.fixed_rows::<3>(0) - q1).amax() < 1e-14);
        assert!((d.xnext.fixed_rows::<3>(3) - dq1).amax() < 1e-12);
        let z_ref = m.z_ref;
        let cost = p.dt
            * (1e4 * (foot(&x)[1] - z_ref).powi(2)
                + 100.0 * (x[2] - p.alpha).powi(2)
                + 1e-2 * u.norm_squared());
        assert!(
            (d.cost - cost).abs() <= 1e-12 * cost.max(1.0),
            "{} vs {cost}",
            d.cost
        );
    }
    // z*_t is linear from the initial swing-foot height to −0.01 over t/N.
    let z0 = foot(&p.x0())[1];
    assert_eq!(models[0].z_ref, z0);
    let n = p.nodes() as f64;
    assert_eq!(p.nodes(), 421);
    for (t, m) in models.iter().enumerate() {
        let expect = z0 + (-0.01 - z0) * t as f64 / n;
        assert!((m.z_ref - expect).abs() < 1e-15);
    }
    let mut q = p;
    q.interpolation = ReferenceInterpolation::OverRunningNodes;
    let last = running_models::<M>(&q)[420].z_ref;
    assert!((last + 0.01).abs() < 1e-15);
}

#[test]
fn running_model_derivatives_match_finite_differences() {
    let p = OcpParams::report();
    let z0 = p.initial_foot_height::<M>();
    let mut seed = 7;
    for i in 0..40 {
        let (x, u) = random_point(&mut seed);
        // A reference off the foot height: first-order blocks exact, Lxx Gauss–Newton.
        let m = BipedRunning::<M>::from_params(&p, z0, 3 * i);
        let c = check_running_model(&m, &x, &u, 1e-6);
        assert!(c.max_first_order() < 1e-6, "node {}:\n{c}", 3 * i);
        assert!(c.luu.rel() < 1e-9 && c.lxu.rel() < 1e-9, "{c}");
        // With the reference at the foot height the residual vanishes and the Gauss–Newton
        // Hessian is the exact one.
        let mut m0 = m;
        m0.z_ref = foot(&x)[1];
        check_running_model(&m0, &x, &u, 1e-6).assert_within(1e-6, 1e-6);
    }
}

/// With a hip force in the dynamics (the planner's model of report §3.5.1's perturbation):
/// the step is the semi-implicit Euler step of the simulator's vector field under the same
/// force, and its derivatives match finite differences.
#[test]
fn running_model_with_a_hip_force_steps_the_simulators_field_and_its_derivatives_match() {
    let mut seed = 11;
    for force in [-51.0, 18.0] {
        let p = OcpParams {
            hip_force: force,
            ..OcpParams::report()
        };
        let m = BipedRunning::<M>::from_params(&p, p.initial_foot_height::<M>(), 10);
        let plain = BipedRunning::<M>::from_params(&OcpParams::report(), 0.0, 10);
        for _ in 0..10 {
            let (x, u) = random_point(&mut seed);
            let mut d = m.create_data();
            m.calc(&mut d, &x, &u);
            let f = biped_sim::variational::swing_field::<M>(&x, &u, force);
            let dq1 = x.fixed_rows::<3>(3) + p.dt * f.fixed_rows::<3>(3);
            let q1 = x.fixed_rows::<3>(0) + p.dt * dq1;
            assert!(
                (d.xnext.fixed_rows::<3>(3) - dq1).amax() < 1e-11,
                "F = {force}"
            );
            assert!((d.xnext.fixed_rows::<3>(0) - q1).amax() < 1e-13);
            // The force changes the step.
            let mut d0 = plain.create_data();
            plain.calc(&mut d0, &x, &u);
            assert!((d.xnext - d0.xnext).amax() > 1e-4);
            let c = check_running_model(&m, &x, &u, 1e-6);
            assert!(c.max_first_order() < 1e-6, "F = {force}:\n{c}");
        }
    }
}

#[test]
fn terminal_model_derivatives_match_finite_differences() {
    let p = OcpParams::report();
    let mut seed = 11;
    for _ in 0..40 {
        let (x, _) = random_point(&mut seed);
        let m = BipedTerminal::<M>::from_params(&p);
        let c = check_terminal_model(&m, &x, 1e-6);
        assert!(c.lx.rel() < 1e-6, "{c}");
        let f = foot(&x);
        let mut m0 = m;
        m0.step = f[0];
        m0.ground = f[1];
        check_terminal_model(&m0, &x, 1e-6).assert_within(1e-6, 1e-6);
        // The terminal cost is not multiplied by dt.
        let mut d = m.create_data();
        m.calc(&mut d, &x);
        let expect = 1e4 * (f[0] - 0.36).powi(2)
            + 1e5 * (f[1] + 0.01).powi(2)
            + 100.0 * (x[2] - 0.34).powi(2);
        assert!((d.cost - expect).abs() <= 1e-12 * expect.max(1.0));
    }
}

#[test]
fn report_problem_reaches_crocoddyls_solution_from_the_infeasible_guess() {
    let mut ocp: BipedOcp = BipedOcp::new(OcpParams::report()).unwrap();
    let r = ocp.solve();
    let s = r.summary;
    eprintln!(
        "vel-0.877: {:?}, {} iterations, cost {:.6}, foot ({:.5}, {:.5}), {:.2} ms",
        s.status,
        s.iterations,
        s.cost,
        r.foot_landing[0],
        r.foot_landing[1],
        r.solve_time.as_secs_f64() * 1e3
    );
    // Converged from the infeasible start (x_t = x0, u_t = 0).
    let rec = ocp.solver().records();
    assert!(
        !rec[0].was_feasible && rec[0].gap_norm > 1e-3,
        "{:?}",
        rec[0]
    );
    assert!(s.converged && s.is_feasible, "{s:?}");
    assert!(s.stop < 5e-5);
    // Crocoddyl: 26 iterations. The iterates are sensitive to rounding (line-search steps
    // down to 2⁻⁷), so only the order of magnitude is comparable.
    assert!(
        (15..=40).contains(&s.iterations),
        "{} iterations",
        s.iterations
    );
    // Cost within 0.5 % of Crocoddyl's.
    assert!(
        (s.cost - CROCODDYL_COST).abs() < 5e-3 * CROCODDYL_COST,
        "cost {}",
        s.cost
    );
    // Swing foot at T within 5 mm of (0.363, −0.011).
    let f = r.foot_landing;
    let dist = ((f[0] - LANDING[0]).powi(2) + (f[1] - LANDING[1]).powi(2)).sqrt();
    assert!(dist < 5e-3, "foot ({}, {}) is {dist} m away", f[0], f[1]);
    assert_eq!(foot(&ocp.xs()[421]), f);
    // Controls within the box, and the box is active (the solution saturates).
    assert!(
        r.max_torque <= 30.0 && r.max_torque > 29.99,
        "{}",
        r.max_torque
    );
    assert!(ocp.us().iter().all(|u| u.amax() <= 30.0));
    // Dynamically feasible: the states are the rollout of the controls.
    let xs = ocp.xs().to_vec();
    let us = ocp.us().to_vec();
    let mut pb = biped_control::ocp::build_problem::<M>(ocp.params()).unwrap();
    let roll = pb.rollout(&us);
    assert!(
        roll.iter().zip(&xs).all(|(a, b)| (a - b).amax() < 1e-12),
        "not a rollout"
    );
    // The reported cost is the trajectory's, term by term.
    let b = ocp.cost_breakdown();
    assert!((b.total() - s.cost).abs() < 1e-9 * s.cost);
    // Feedback: eq 40's gain is −K (Crocoddyl's u = u_t − K (x − x_t)).
    let x = xs[200] + State::from_element(1e-3);
    let k = ocp.report_gain(200);
    let expect = (us[200] + k * (x - xs[200])).map(|v| v.clamp(-30.0, 30.0));
    assert!((ocp.policy(200, &x) - expect).amax() < 1e-12);
}

#[test]
fn cost_convention_and_reference_interpolation() {
    // The report's `w r²` with z*_t over t/N gives Crocoddyl's 3.1299, t/(N−1) gives 3.1311.
    let solve = |interp| {
        let mut p = OcpParams::report();
        p.interpolation = interp;
        let mut ocp: BipedOcp = BipedOcp::new(p).unwrap();
        let s = ocp.solve().summary;
        assert!(s.converged, "{interp:?}: {s:?}");
        (s.cost, ocp.us().to_vec())
    };
    let (spec, us) = solve(ReferenceInterpolation::OverIntervals);
    let (spec_n1, _) = solve(ReferenceInterpolation::OverRunningNodes);
    eprintln!("t/N {spec:.6}, t/(N-1) {spec_n1:.6}");
    assert_eq!((spec * 1e4).round() / 1e4, CROCODDYL_COST);
    assert!((spec_n1 - CROCODDYL_COST).abs() > 1e-3);
    // Crocoddyl's own `½ w r²` halves every term (same minimiser).
    let mut half = OcpParams::report();
    half.convention = CostConvention::CrocoddylHalf;
    let mut pb = biped_control::ocp::build_problem::<M>(&half).unwrap();
    let mut xs = vec![State::zeros(); us.len() + 1];
    let c = pb.rollout_into(&us, &mut xs);
    assert!((2.0 * c - spec).abs() < 1e-12 * spec, "{c} vs {spec}");
}

#[test]
fn table2_rows_converge_and_set_params_reuses_the_solver() {
    // Reusing a solver (in place for the same N, rebuilt otherwise) gives the same solve as
    // a fresh one.
    let mut reused: BipedOcp = BipedOcp::from_row("vel-0.877").unwrap();
    for name in ["vel-0.31", "freq-3.65"] {
        let mut fresh: BipedOcp = BipedOcp::from_row(name).unwrap();
        let a = fresh.solve();
        reused.set_params(fresh.params().to_owned()).unwrap();
        let b = reused.solve();
        assert!(a.summary.converged, "{name}: {:?}", a.summary);
        assert_eq!(a.summary.cost, b.summary.cost, "{name}");
        assert_eq!(a.summary.iterations, b.summary.iterations, "{name}");
        assert_eq!(fresh.xs(), reused.xs());
    }
    // Every row converges within the box (the long rows are solved in release builds only:
    // unoptimised, a solve of N = 613 nodes takes seconds).
    for row in &TABLE2 {
        if cfg!(debug_assertions) && row.horizon > 0.3 {
            continue;
        }
        reused.set_params(row.ocp()).unwrap();
        let r = reused.solve();
        eprintln!(
            "{}: {:?} {} it, cost {:.5}",
            row.name.as_deref().unwrap_or_default(),
            r.summary.status,
            r.summary.iterations,
            r.summary.cost
        );
        assert!(r.summary.converged, "{:?}: {:?}", row.name, r.summary);
        assert!(r.max_torque <= 30.0);
    }
    assert!(BipedOcp::<M>::from_row("vel-9").is_err());
    let mut bad = OcpParams::report();
    bad.dt = 0.0;
    assert!(BipedOcp::<M>::new(bad).is_err());
}

#[test]
fn solve_does_not_allocate() {
    let mut ocp: BipedOcp = BipedOcp::from_row("vel-0.31").unwrap();
    ocp.solve();
    // Same N: the models are updated in place.
    let p = biped_control::ocp::table2_row("freq-3.65").unwrap().ocp();
    let allocs = count_allocations(|| {
        ocp.set_params(p).unwrap();
        let r = ocp.solve();
        assert!(r.summary.converged);
    });
    assert_eq!(allocs, 0, "set_params + solve allocated {allocs} times");
}

#[test]
fn simd_riccati_step_matches_the_generic_one() {
    let mut ocp: BipedOcp = BipedOcp::from_row("vel-0.31").unwrap();
    ocp.solve();
    // At the solution (feasible, box QP) and at the infeasible initial guess.
    for feasible in [true, false] {
        if !feasible {
            let mut s = biped_control::ocp::ocp_settings();
            s.max_iter = 1;
            *ocp.solver_mut().settings_mut() = s;
            ocp.solve();
        }
        let s = ocp.solver_mut();
        let mut out = Vec::new();
        for generic in [false, true] {
            s.settings_mut().generic_riccati = generic;
            assert!(s.bench_backward_pass());
            out.push((
                s.feedforward().to_vec(),
                s.feedback_gains().to_vec(),
                s.vx().to_vec(),
                s.vxx().to_vec(),
            ));
        }
        let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs()).max(1e-3);
        let mut worst: f64 = 0.0;
        for t in 0..out[0].0.len() {
            for (a, b) in out[0].0[t].iter().zip(out[1].0[t].iter()) {
                worst = worst.max(rel(*a, *b));
            }
            for (a, b) in out[0].1[t].iter().zip(out[1].1[t].iter()) {
                worst = worst.max(rel(*a, *b));
            }
        }
        for t in 0..out[0].2.len() {
            for (a, b) in out[0].2[t].iter().zip(out[1].2[t].iter()) {
                worst = worst.max(rel(*a, *b));
            }
            for (a, b) in out[0].3[t].iter().zip(out[1].3[t].iter()) {
                worst = worst.max(rel(*a, *b));
            }
            let v = &out[0].3[t];
            assert_eq!(*v, v.transpose(), "stored Vxx is symmetric");
        }
        assert!(
            worst < 1e-9,
            "feasible {feasible}: relative difference {worst:e}"
        );
    }
}

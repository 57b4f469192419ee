//! The extended Kalman filter: from a wrong initial estimate it converges to the true state
//! of a noiseless walk, and a tick does not allocate.

use std::cell::RefCell;

use biped_control::estimator::{Ekf, EkfSettings};
use biped_control::ocp::{BipedOcp, Control, State};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::{Controller, FnController};
use nalgebra::Vector2;
use test_support::count_allocations;

#[global_allocator]
static GLOBAL: test_support::CountingAllocator = test_support::CountingAllocator;

/// The filter fed the plan's own states (noiseless measurements of a walk on the model's
/// discretisation) and its controls: the estimate error shrinks from 0.05 rad and 0.5 rad/s
/// to below 1e-3 of that within 100 ticks, and the controller is handed the estimate.
#[test]
fn converges_from_a_wrong_initial_state_on_a_noiseless_walk() {
    let mut ocp = BipedOcp::<M>::from_row("vel-0.877").unwrap();
    ocp.solve();
    let (xs, us): (Vec<State>, Vec<Control>) = (ocp.xs().to_vec(), ocp.us().to_vec());
    let seen = RefCell::new(Vec::new());
    let inner = FnController(|t: f64, x: &State, _s: usize| {
        let k = (t * 1e3).round() as usize;
        seen.borrow_mut().push((x - xs[k]).amax());
        let u = us[k];
        Vector2::new(u[0], u[1])
    });
    // Sensors of 1 % of the report's noise (the filter's R); the measurements are exact.
    let s = EkfSettings::for_sensors([1e-3, 1.5e-3, 1e-3], [3e-2, 2e-2, 1.2e-2], 30.0);
    let wrong = xs[0] + State::new(0.05, -0.05, 0.05, 0.5, -0.5, 0.5);
    let mut ekf = Ekf::<_, M>::new(inner, ocp.params(), s).with_initial_estimate(wrong);
    ekf.reset(0, &xs[0]);
    for (k, x) in xs.iter().enumerate().take(150) {
        let _ = ekf.control(k as f64 * 1e-3, x, 0);
        // A second call in the same tick returns the same torque without a new update.
        let _ = ekf.control(k as f64 * 1e-3 + 5e-4, x, 0);
    }
    drop(ekf);
    let e = seen.into_inner();
    assert_eq!(e.len(), 150, "one estimate per tick");
    assert!(e[0] > 0.1, "the first estimate is not the truth: {}", e[0]);
    assert!(e[100] < 5e-4, "error after 100 ticks {}", e[100]);
    assert!(e[149] < 5e-4, "error after 150 ticks {}", e[149]);
}

#[test]
fn a_tick_does_not_allocate() {
    let mut ocp = BipedOcp::<M>::from_row("vel-0.877").unwrap();
    ocp.solve();
    let xs = ocp.xs().to_vec();
    let s = EkfSettings::for_sensors([0.1, 0.15, 0.1], [3.0, 2.0, 1.2], 30.0);
    let inner = FnController(|_t: f64, _x: &State, _s: usize| Vector2::new(1.0, -1.0));
    let mut ekf = Ekf::<_, M>::new(inner, ocp.params(), s);
    ekf.reset(0, &xs[0]);
    let _ = ekf.control(0.0, &xs[0], 0);
    let n = count_allocations(|| {
        for k in 1..50 {
            let _ = ekf.control(k as f64 * 1e-3, &xs[k], 0);
        }
        ekf.on_impact(1, &xs[0]);
        let _ = ekf.control(0.0, &xs[0], 1);
    });
    assert_eq!(n, 0);
    assert!(ekf.covariance().iter().all(|v| v.is_finite()));
}

/// `∂x⁺/∂F` of the model step against central differences of the step in the hip force.
#[test]
fn the_force_derivative_matches_finite_differences() {
    use biped_control::ocp::BipedRunning;
    use box_fddp::action::{RunningData, RunningModel};
    let mut ocp = BipedOcp::<M>::from_row("robust-0.8").unwrap();
    ocp.solve();
    for k in [0, 100, 300] {
        let (x, u) = (ocp.xs()[k], ocp.us()[k]);
        let at = |f: f64| {
            let m = BipedRunning::<M>::dynamics(1e-3, 30.0, f);
            let mut d = RunningData::new(m.create_extra());
            m.calc(&mut d, &x, &u);
            (m, d)
        };
        let (m, d) = at(-20.0);
        let analytic = m.force_derivative(&d);
        let h = 1e-3;
        let fd = (at(-20.0 + h).1.xnext - at(-20.0 - h).1.xnext) / (2.0 * h);
        let err = (analytic - fd).amax();
        assert!(
            err < 1e-9 * fd.amax().max(1e-12) + 1e-14,
            "node {k}: {analytic} vs {fd}"
        );
        assert!(analytic.amax() > 0.0);
    }
}

/// The seven-state filter on a noiseless walk of the model under a constant hip force of
/// −30 N (the plan's controls, rolled out with the force): from its prior 0 ± 30 N the force
/// estimate comes within 0.5 N of the truth in 200 ticks, its standard deviation falls tenfold
/// and the state estimate follows the truth.
#[test]
fn the_force_filter_finds_a_constant_hip_force() {
    use biped_control::estimator::{ForceFilter, Observation};
    use biped_control::ocp::BipedRunning;
    use box_fddp::action::{RunningData, RunningModel};
    let mut ocp = BipedOcp::<M>::from_row("robust-0.8").unwrap();
    ocp.solve();
    let force = -30.0;
    let m = BipedRunning::<M>::dynamics(1e-3, 30.0, force);
    let mut d = RunningData::new(m.create_extra());
    let mut xs = vec![ocp.xs()[0]];
    for u in ocp.us().iter().take(250) {
        m.calc(&mut d, xs.last().unwrap(), u);
        xs.push(d.xnext);
    }
    let s = EkfSettings::for_sensors([1e-3, 1.5e-3, 1e-3], [3e-2, 2e-2, 1.2e-2], 30.0);
    let mut f = ForceFilter::<M>::new_with_force(ocp.params(), s, 30.0, 0.0);
    f.reset(0);
    let sigma0 = f.force_sigma();
    for (k, x) in xs.iter().enumerate().take(250) {
        assert_eq!(f.observe(k as f64 * 1e-3, x, 0), Observation::Tick);
        let u = ocp.us()[k];
        f.record(Vector2::new(u[0], u[1]));
        if k == 200 {
            assert!(
                (f.force() - force).abs() < 0.5,
                "after 200 ticks: {} ± {}",
                f.force(),
                f.force_sigma()
            );
        }
    }
    assert!((f.force() - force).abs() < 0.5, "{}", f.force());
    assert!(
        f.force_sigma() < 0.1 * sigma0,
        "σ {} from {sigma0}",
        f.force_sigma()
    );
    assert!((f.state() - xs[249]).amax() < 1e-3);
}

/// The force filter behind the iLQR controller on the hybrid walk (impacts included), noiseless,
/// under ±10 N: with the plant stepping as the filter's model does (semi-implicit Euler at the
/// 1 ms tick) the estimate is the true force at every tick from step 3 on; with the 0.1 ms plant
/// of `schedule-walk` each step's mean estimate is within 2 % of it, while the 1 ms model's
/// discretisation error, largest in the fast end of a swing, pulls single ticks off by more.
#[test]
fn the_force_filter_is_exact_on_its_own_step_through_impacts() {
    use biped_control::estimator::{ForceFilter, Observation};
    use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy};
    use biped_sim::control::State as SimState;
    use biped_sim::{Integrator, WalkConfig, Walker};

    struct Probe {
        filter: ForceFilter<M>,
        inner: IlqrController<M>,
        // (step, estimate) at every tick.
        log: Vec<(usize, f64)>,
    }
    impl Controller for Probe {
        fn reset(&mut self, step: usize, x0: &SimState) {
            self.filter.reset(step);
            self.inner.reset(step, x0);
        }
        fn control(&mut self, t: f64, z: &SimState, step: usize) -> Vector2<f64> {
            match self.filter.observe(t, z, step) {
                Observation::Hold(u) => u,
                Observation::Tick => {
                    self.log.push((step, self.filter.force()));
                    let u = self.inner.control(t, &self.filter.state(), step);
                    self.filter.record(u)
                }
            }
        }
        fn on_impact(&mut self, step: usize, x: &SimState) {
            self.filter.impact(step);
            self.inner.on_impact(step, x);
        }
    }
    let p = IlqrParams::row("robust-0.8").unwrap();
    let walk = |force: f64, dt: f64| {
        let s = EkfSettings::for_sensors([0.0; 3], [0.0; 3], 30.0);
        let mut probe = Probe {
            filter: ForceFilter::<M>::new_with_force(&p.ocp(), s, 30.0, 0.5),
            inner: IlqrController::<M>::new(&p, ImpactPolicy::Periodic).unwrap(),
            log: Vec::new(),
        };
        let cfg = WalkConfig {
            steps: 8,
            hip_force: force,
            integrator: Integrator::SemiImplicit { dt },
            ..WalkConfig::default()
        };
        let w = Walker::<M>::new(cfg).unwrap().run(&p.x0(), &mut probe);
        assert!(
            w.outcome.is_completed(),
            "F = {force}, dt = {dt}: {}",
            w.outcome
        );
        probe.log
    };
    for force in [10.0, -10.0] {
        let exact = walk(force, 1e-3);
        let worst = exact
            .iter()
            .filter(|l| l.0 >= 2)
            .map(|l| (l.1 - force).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-3,
            "F = {force}: off by {worst} N on the model's step"
        );
        let fine = walk(force, 1e-4);
        let mut spread = 0.0f64;
        for step in 2..8 {
            let v: Vec<f64> = fine.iter().filter(|l| l.0 == step).map(|l| l.1).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            assert!(
                (mean - force).abs() < 0.02 * force.abs(),
                "F = {force}, step {}: mean estimate {mean}",
                step + 1
            );
            spread = v.iter().fold(spread, |s, e| s.max((e - force).abs()));
        }
        // The discretisation is what the finer plant adds: its ticks stray beyond 2 %.
        assert!(spread > 0.02 * force.abs(), "F = {force}: spread {spread}");
    }
}

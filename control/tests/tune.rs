//! Nelder–Mead tuning of the standard controller (`biped_control::tune`): small budgets and
//! short walks, so that the whole file runs in a few seconds in release.

use std::path::PathBuf;
use std::sync::Arc;

use biped_control::tune::output::{
    merge, read_jsonl, write_jsonl, MergeError, OutputError, ShardMismatch,
};
use biped_control::tune::{
    chain_order, continuation_targets, multistart, nelder_mead, phi_of, sweep, tune_target, Bounds,
    Monitor, MultistartSettings, NmSettings, Objective, ObjectiveSpec, Shard, StopReason,
    SweepPlan, TargetRange, FAILURE,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::params::{row, Criterion};
use biped_sim::ControllerParams;

fn settings(starts: usize, seed: u64, max_evals: u64) -> MultistartSettings {
    MultistartSettings {
        starts,
        seed,
        nm: NmSettings {
            max_evals,
            ..NmSettings::default()
        },
        ..MultistartSettings::default()
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

#[test]
fn same_seed_same_parameters_on_1_and_2_threads() {
    let spec = ObjectiveSpec::new(Criterion::Velocity, 0.7).with_steps(4);
    let x0 = phi_of(&row("velocity-0.9").unwrap().params());
    let ms = settings(4, 7, 120);
    let run = |threads: usize| {
        pool(threads).install(|| {
            multistart::<M>(&spec, &Bounds::default(), &x0, &ms, &Monitor::new()).unwrap()
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.runs.len(), 4);
    for (a, b) in one.runs.iter().zip(&two.runs) {
        let bits = |p: &[f64]| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a.phi),
            bits(&b.phi),
            "the same start gives the same optimum"
        );
        assert_eq!(a.eval.value.to_bits(), b.eval.value.to_bits());
        assert_eq!(a.evaluations, b.evaluations);
    }
    assert_eq!(one.best_start, two.best_start);
    assert_eq!(one.evaluations, two.evaluations);
    // The random starts do differ from the given point and from each other.
    assert_ne!(one.runs[1].start_value, one.runs[0].start_value);
    assert_ne!(one.runs[1].start_value, one.runs[2].start_value);
    // Another seed draws other starts.
    let other = pool(2).install(|| {
        multistart::<M>(
            &spec,
            &Bounds::default(),
            &x0,
            &settings(2, 8, 20),
            &Monitor::new(),
        )
        .unwrap()
    });
    assert_ne!(other.runs[1].start_value, one.runs[1].start_value);
}

#[test]
fn a_falling_parameter_set_scores_1000() {
    let obj = Objective::<M>::new(ObjectiveSpec::new(Criterion::Velocity, 0.5)).unwrap();
    let mut p = row("velocity-0.9").unwrap().params();
    // No torque at all: the passive biped falls.
    p.controller = ControllerParams::standard([0.0; 5]);
    let e = obj.evaluate_params(&p);
    assert_eq!(e.value, FAILURE);
    assert!(!e.completed(), "{:?}", e.outcome);
    // A torso set far back makes it walk backwards or fall: 1000 as well.
    p.controller = ControllerParams::standard([300.0, 200.0, 80.0, 5.0, -0.7]);
    assert_eq!(obj.evaluate_params(&p).value, FAILURE);
    // A Table 1 row walks and scores eq 35.
    let e = obj.evaluate_params(&row("velocity-0.9").unwrap().params());
    assert!(e.completed());
    let expected = 3.0 * (e.achieved - 0.5).abs() + 0.001 * e.cot;
    assert!((e.value - expected).abs() < 1e-12);
}

#[test]
fn tuning_improves_the_objective_within_its_budget() {
    let spec = ObjectiveSpec::new(Criterion::Velocity, 0.6).with_steps(5);
    let obj = Objective::<M>::new(spec).unwrap();
    let x0 = phi_of(&row("velocity-0.9").unwrap().params());
    let nm = NmSettings {
        max_evals: 150,
        ..NmSettings::default()
    };
    let r = nelder_mead(&obj, &Bounds::default(), &x0, &nm, &Monitor::new());
    assert!(r.evaluations <= 150, "{}", r.evaluations);
    assert_eq!(r.stop, StopReason::MaxEvaluations);
    assert!(
        r.eval.value < 0.5 * r.start_value,
        "{} -> {}",
        r.start_value,
        r.eval.value
    );
    // The reported evaluation is that of the returned point.
    assert_eq!(obj.evaluate(&r.phi).value.to_bits(), r.eval.value.to_bits());
    assert!(Bounds::default().violations(&r.phi).is_empty());
}

#[test]
fn a_small_tune_reaches_a_target_near_a_table_1_row() {
    // velocity-0.9 walks at 0.888 m/s over 30 steps; ask for 0.85 over 10.
    let spec = ObjectiveSpec::new(Criterion::Velocity, 0.85);
    let start = row("velocity-0.9").unwrap().params();
    let t = tune_target::<M>(
        &spec,
        &start,
        &Bounds::default(),
        &settings(1, 1, 250),
        &Monitor::new(),
    )
    .unwrap();
    let e = t.eval();
    assert!(e.completed());
    assert!(
        e.relative_error(0.85).abs() < 0.02,
        "achieved {} for 0.85",
        e.achieved
    );
    // The written parameters carry the objective's steps and integrator: a replay of the file
    // walks the same.
    assert_eq!(t.params.steps, Some(10));
    let replay = Objective::<M>::new(spec)
        .unwrap()
        .evaluate_params(&t.params);
    assert_eq!(replay.achieved.to_bits(), e.achieved.to_bits());
}

#[test]
fn bounds_keep_a_negative_swing_damping() {
    let b = Bounds::default();
    let x = phi_of(&row("frequency-3.7").unwrap().params());
    assert_eq!(x[9], -0.05);
    assert!(b.violations(&x).is_empty());
    assert_eq!(b.clamp(&x)[9], -0.05);
    let back = b.to_box(&b.to_unbounded(&x));
    assert!((back[9] + 0.05).abs() < 1e-12);
}

#[test]
fn ctrl_c_stops_and_keeps_the_best_so_far() {
    let spec = ObjectiveSpec::new(Criterion::Frequency, 1.5).with_steps(4);
    let obj = Objective::<M>::new(spec).unwrap();
    let x0 = phi_of(&row("velocity-0.9").unwrap().params());
    let monitor = Arc::new(Monitor::new());
    let m = monitor.clone();
    let stopper = std::thread::spawn(move || {
        while m.evaluations() < 40 {
            std::thread::yield_now();
        }
        m.request_stop();
    });
    let nm = NmSettings {
        max_evals: 1_000_000,
        ..NmSettings::default()
    };
    let r = nelder_mead(&obj, &Bounds::default(), &x0, &nm, &monitor);
    stopper.join().unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    assert!(r.evaluations < 1000, "{}", r.evaluations);
    assert!(r.eval.value <= r.start_value);
    // Stopped before the start: the start point comes back.
    let r = nelder_mead(&obj, &Bounds::default(), &x0, &nm, &monitor);
    assert_eq!(r.evaluations, 1);
    assert_eq!(r.phi, x0);
}

#[test]
fn ranges_and_shards() {
    let r = TargetRange::parse("0.2:0.4:0.05").unwrap();
    assert_eq!(r.targets(), vec![0.2, 0.25, 0.3, 0.35, 0.4]);
    assert_eq!(TargetRange::parse("0.5").unwrap().targets(), vec![0.5]);
    for bad in [
        "0.9:0.2:0.1",
        "0.2:0.9",
        "0.2:0.9:0",
        "a:1:0.1",
        "0.2:0.9:-1",
        "0.1:1e9:1e-9",
    ] {
        assert!(TargetRange::parse(bad).is_err(), "{bad}");
    }
    for bad in ["3/2", "0/2", "1/0", "2", "a/b"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    // The blocks of 1/N … N/N partition the targets in order.
    for n in [1, 5, 17] {
        for count in 1..=6 {
            let all: Vec<usize> = (1..=count)
                .flat_map(|k| Shard { index: k, count }.block(n))
                .collect();
            assert_eq!(all, (0..n).collect::<Vec<_>>());
        }
    }
    // A continuation's intermediate targets: geometric, at most 15 % apart, ends excluded.
    let c = continuation_targets(0.8, 0.3, 0.15);
    assert_eq!(c.len(), 7);
    let mut prev = 0.8;
    for &t in c.iter().chain(std::iter::once(&0.3)) {
        assert!(t < prev && prev / t <= 1.15 + 1e-12, "{c:?}");
        prev = t;
    }
    assert!(continuation_targets(0.8, 0.75, 0.15).is_empty());
    assert!(continuation_targets(f64::NAN, 0.75, 0.15).is_empty());
    // The chain starts nearest the start's value and fans out.
    let order = chain_order(&[0.2, 0.3, 0.4, 0.5], 0.42);
    assert_eq!(
        order,
        vec![(2, None), (3, Some(2)), (1, Some(2)), (0, Some(1))]
    );
}

#[test]
fn sharded_sweep_merges() {
    let dir = std::env::temp_dir().join(format!("biped-tune-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let range = TargetRange::parse("0.8:0.9:0.05").unwrap();
    let plan = |k: usize| SweepPlan {
        spec: ObjectiveSpec::new(Criterion::Velocity, 1.0).with_steps(3),
        range,
        shard: Shard { index: k, count: 2 },
        start: row("velocity-0.9").unwrap().params(),
        from: "velocity-0.9".into(),
        bounds: Bounds::default(),
        multistart: settings(1, 1, 30),
        tolerance: 0.02,
    };
    let mut files: Vec<(PathBuf, Vec<_>)> = Vec::new();
    for k in 1..=2 {
        let mut seen = 0;
        let recs = sweep::<M>(&plan(k), &Monitor::new(), |_| seen += 1).unwrap();
        assert_eq!(seen, recs.len());
        let path = dir.join(format!("s{k}.jsonl"));
        write_jsonl(&path, &recs).unwrap();
        files.push((path.clone(), read_jsonl(&path).unwrap()));
        assert_eq!(files.last().unwrap().1, recs, "JSON lines round-trip");
    }
    assert_eq!(files[0].1.len() + files[1].1.len(), 3);
    let merged = merge(&files, false).unwrap();
    let targets: Vec<f64> = merged.records.iter().map(|r| r.target).collect();
    assert_eq!(targets, vec![0.8, 0.85, 0.9]);
    // A missing shard is an error naming it, unless partial.
    let err = merge(&files[..1], false).unwrap_err();
    assert!(
        matches!(&err, OutputError::Merge(MergeError::Incomplete { missing_shards, .. })
            if missing_shards == &["2/2"]),
        "{err:?}"
    );
    let err = err.to_string();
    assert!(err.contains("2/2"), "{err}");
    assert_eq!(
        merge(&files[..1], true).unwrap().missing_shards,
        vec!["2/2"]
    );
    // Records of another criterion do not merge.
    let mut other = files[1].1.clone();
    other[0].criterion = Criterion::Frequency;
    let err = merge(&[files[0].clone(), (dir.join("x.jsonl"), other)], false).unwrap_err();
    assert!(
        matches!(
            &err,
            OutputError::Merge(MergeError::NotOneSweep {
                differ: ShardMismatch::Criterion(Criterion::Frequency, _),
                ..
            })
        ),
        "{err:?}"
    );
    let err = err.to_string();
    assert!(
        err.contains("x.jsonl") && err.contains("criterion"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// At the fixed point (the default of `biped tune`): the tuned file starts on its limit cycle,
/// `‖P(x*) − x*‖ < 1e-8` under the replay's integrator, so every step of a 30-step replay walks
/// at the tuned ε, and that ε is within 0.5 % of the target.
#[test]
fn a_tune_at_the_fixed_point_writes_a_start_on_the_cycle() {
    let spec = ObjectiveSpec {
        fixed_point: true,
        ..ObjectiveSpec::new(Criterion::Velocity, 0.85)
    };
    let start = row("velocity-0.9").unwrap().params();
    let t = tune_target::<M>(
        &spec,
        &start,
        &Bounds::default(),
        &settings(1, 1, 250),
        &Monitor::new(),
    )
    .unwrap();
    let f = t.fixed_point.as_ref().expect("a fixed point");
    assert!(f.converged, "{f:?}");
    let x0 = t.params.x0();
    assert_eq!(x0.as_slice(), f.x.as_slice());
    let walker = biped_sim::Walker::<M>::new(biped_sim::WalkConfig {
        steps: 30,
        ..biped_sim::WalkConfig::default()
    })
    .unwrap();
    let w = walker.run(&x0, &mut t.params.controller.build());
    assert!(w.outcome.is_completed(), "{:?}", w.outcome);
    let residual = (0..6)
        .map(|i| (w.steps[0].x_plus[i] - x0[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(residual < 1e-8, "||P(x*) - x*|| = {residual:e}");
    let e = t.eval();
    assert!(
        e.relative_error(0.85).abs() < 0.005,
        "achieved {}",
        e.achieved
    );
    for s in &w.steps {
        assert!(
            (s.velocity - e.achieved).abs() < 1e-6,
            "step {} walks at {} against the tuned {}",
            s.step,
            s.velocity,
            e.achieved
        );
    }
}

/// The ρ weight adds `w_ρ·ρ` to the objective, with ρ the step map's spectral radius at the
/// walk's end (`biped cycle` measures 0.52 for velocity-0.9's gait).
#[test]
fn the_rho_weight_scores_the_spectral_radius() {
    let start = row("velocity-0.9").unwrap().params();
    let plain = ObjectiveSpec {
        fixed_point: true,
        ..ObjectiveSpec::new(Criterion::Velocity, 0.88)
    };
    let weighted = ObjectiveSpec {
        rho_weight: 1.0,
        ..plain
    };
    let a = Objective::<M>::new(plain).unwrap().evaluate_params(&start);
    let b = Objective::<M>::new(weighted)
        .unwrap()
        .evaluate_params(&start);
    assert!(a.spectral_radius.is_nan());
    // velocity-0.9's ρ is about 0.52 (`biped cycle`).
    assert!(
        (b.spectral_radius - 0.52).abs() < 0.05,
        "{}",
        b.spectral_radius
    );
    assert!((b.value - a.value - b.spectral_radius).abs() < 1e-12);
    // Without the fixed point there is no ρ term.
    let bad = ObjectiveSpec {
        fixed_point: false,
        ..weighted
    };
    assert!(Objective::<M>::new(bad).is_err());
}

//! The bounds of `biped_control::limits` hold for what files carry: an iLQR file's `steps` and
//! `horizon`, a sweep record's `sweep.targets` and `sweep.shards` (which a merge loops over),
//! the shards of `--shard`, the size of the optimal-control problem and the worker threads.

use std::path::Path;

use biped_control::limits::{
    max_threads, MAX_HORIZON, MAX_OCP_NODES, MAX_SHARDS, MAX_STEPS, MAX_TARGETS, MIN_HORIZON,
    THREADS_PER_CPU,
};
use biped_control::ocp::OcpParams;
use biped_control::tune::output::read_jsonl;
use biped_control::tune::sweep::ShardError;
use biped_control::tune::{MultistartSettings, Shard, SweepRecord};
use biped_control::walking::IlqrParams;
use biped_sim::params::Criterion;

fn record() -> SweepRecord {
    SweepRecord {
        criterion: Criterion::Velocity,
        index: 0,
        target: 0.5,
        achieved: 0.5,
        relative_error: 0.0,
        reached: true,
        cot: 20.0,
        objective: 0.02,
        evaluations: 10,
        seconds: 0.1,
        completed: true,
        outcome: "completed 10 steps".into(),
        warm_start: None,
        interrupted: false,
        sweep: biped_control::tune::sweep::SweepInfo {
            range: "0.5:0.5:1".into(),
            targets: 1,
            shard: 1,
            shards: 1,
            multistart: MultistartSettings::default(),
            steps: 10,
            weights: [3.0, 0.001, 0.0],
            tolerance: 0.02,
            model: "three_link".into(),
            from: "Table 1 row velocity-0.9".into(),
        },
        params: biped_sim::row("velocity-0.9").unwrap().params(),
    }
}

#[test]
fn a_sweep_record_carries_bounded_counts() {
    let good = serde_json::to_string(&record()).unwrap();
    assert_eq!(
        serde_json::from_str::<SweepRecord>(&good).unwrap(),
        record()
    );
    for (key, field, limit) in [
        ("sweep.targets", "\"targets\":1,", MAX_TARGETS),
        ("sweep.shards", "\"shards\":1,", MAX_SHARDS),
    ] {
        let name = field.split(':').next().unwrap();
        let at_limit = good.replace(field, &format!("{name}:{limit},"));
        assert!(
            serde_json::from_str::<SweepRecord>(&at_limit).is_ok(),
            "{key}"
        );
        for n in [limit as u64 + 1, u64::MAX] {
            let bad = good.replace(field, &format!("{name}:{n},"));
            let e = serde_json::from_str::<SweepRecord>(&bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("key `{key}`")), "{e}");
        }
    }
    // Read from a file: the error names the file and the line.
    let dir = std::env::temp_dir().join(format!("biped-control-bounds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shard.jsonl");
    let huge = good.replace("\"targets\":1,", "\"targets\":18446744073709551615,");
    std::fs::write(&path, format!("{good}\n{huge}\n")).unwrap();
    let e = read_jsonl(&path).unwrap_err().to_string();
    assert!(
        e.contains("shard.jsonl") && e.contains("line 2") && e.contains("sweep.targets"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shards_are_bounded() {
    assert!(Shard::parse(&format!("1/{MAX_SHARDS}")).is_ok());
    let e = Shard::parse(&format!("1/{}", MAX_SHARDS + 1)).unwrap_err();
    assert!(matches!(e, ShardError::TooManyShards { .. }), "{e:?}");
    assert!(e.to_string().contains(&MAX_SHARDS.to_string()), "{e}");
    // The largest shard's block stays in range (no overflow of (K − 1)·n).
    let last = Shard::parse(&format!("{MAX_SHARDS}/{MAX_SHARDS}")).unwrap();
    assert_eq!(last.block(MAX_TARGETS), MAX_TARGETS - 1..MAX_TARGETS);
}

#[test]
fn ilqr_files_have_the_walks_bounds() {
    let text = IlqrParams::row("vel-0.877").unwrap().to_toml();
    let path = Path::new("ilqr.toml");
    let with = |k: &str, v: &str| {
        let t = if k == "horizon" {
            let line = text.lines().find(|l| l.starts_with("horizon")).unwrap();
            text.replace(line, &format!("horizon = {v}"))
        } else {
            format!("{text}{k} = {v}\n")
        };
        IlqrParams::from_toml(&t, path)
    };
    assert!(with("steps", &MAX_STEPS.to_string()).is_ok());
    for v in ["0", "1000001", "100000000", "9223372036854775807"] {
        let e = with("steps", v).unwrap_err().to_string();
        assert!(
            e.contains("ilqr.toml") && e.contains("key `steps`"),
            "{v}: {e}"
        );
    }
    for v in [MIN_HORIZON, MAX_HORIZON] {
        let p = with("horizon", &v.to_string()).unwrap();
        // The problem of an accepted horizon is within the solver's bound.
        assert!(p.ocp().validate().is_ok() && p.ocp().nodes() <= MAX_OCP_NODES);
    }
    for v in ["0.009", "5.01", "1e9", "nan"] {
        let e = with("horizon", v).unwrap_err().to_string();
        assert!(e.contains("key `horizon`"), "{v}: {e}");
    }
}

#[test]
fn the_optimal_control_problem_is_bounded_in_size() {
    let mut p = OcpParams {
        horizon: 1.0,
        dt: 1.0 / MAX_OCP_NODES as f64,
        ..OcpParams::default()
    };
    assert_eq!(p.nodes(), MAX_OCP_NODES);
    assert!(p.validate().is_ok());
    p.dt /= 2.0;
    let e = p.validate().unwrap_err().to_string();
    assert!(e.contains("nodes"), "{e}");
    p.dt = 1e-300;
    assert!(p.validate().is_err());
}

#[test]
fn threads_are_a_multiple_of_the_cpus() {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(max_threads(), THREADS_PER_CPU * cpus);
    assert!(max_threads() < 100_000);
}

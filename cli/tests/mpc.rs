//! `biped mpc-walk` and `biped bench mpc`: the MPC controller's outputs and clear errors on
//! bad input.

mod common;
use common::{fails_with, json, run};

#[test]
fn mpc_walks_the_limit_cycle_and_reports_its_ticks() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "mpc-walk",
            "--steps",
            "8",
            "--iterations",
            "2",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert_eq!(j["controller"], "mpc");
    assert_eq!(j["outcome"]["kind"], "completed", "{}", j["outcome"]);
    assert_eq!(j["steps"].as_array().unwrap().len(), 8);
    let v = j["steady"]["velocity"].as_f64().unwrap();
    assert!((v - 0.88).abs() < 0.01, "velocity {v}");
    // One solve per 1 ms tick of the walk.
    let t = &j["ticks"];
    let ticks = t["ticks"].as_u64().unwrap() as f64;
    let duration: f64 = j["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["duration"].as_f64().unwrap())
        .sum();
    assert!(
        (ticks - duration * 1000.0).abs() <= 8.0 + 1.0,
        "{ticks} ticks in {duration} s"
    );
    let it = t["iterations_mean"].as_f64().unwrap();
    assert!((1.0..=2.0).contains(&it), "{it}");
    let (p50, p99, max) = (
        t["tick_ms_p50"].as_f64().unwrap(),
        t["tick_ms_p99"].as_f64().unwrap(),
        t["tick_ms_max"].as_f64().unwrap(),
    );
    assert!(0.0 < p50 && p50 <= p99 && p99 <= max + 1e-3, "{t}");
    // The default horizon, T + 30 ms, crosses the planned impact at every tick.
    let t_plan = j["params"]["horizon"].as_f64().unwrap();
    let nodes = j["mpc"]["horizon_nodes"].as_f64().unwrap();
    assert_eq!(
        nodes,
        ((t_plan + 0.03) / 1e-3).round(),
        "{nodes} nodes for T = {t_plan}"
    );
    assert_eq!(j["mpc"]["failed_ticks"], 0);
    // The walk stays on the plan's cycle: every step starts within 0.1 of x0.
    let res = j["cycle_residuals"].as_array().unwrap();
    let worst = res.iter().map(|r| r.as_f64().unwrap()).fold(0.0, f64::max);
    assert!(worst < 0.1, "largest ||x0 - x+|| {worst}");
}

#[test]
fn mpc_walk_writes_the_walk_outputs_and_takes_noise() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "mpc-walk",
            "--steps",
            "2",
            "--noise-q",
            "0.001,0.001,0.001",
            "--noise-dq",
            "0.01,0.01,0.01",
            "--noise-seed",
            "3",
            "--estimator",
            "ekf",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    assert!(
        out.contains("MPC ticks:") && out.contains("measurement noise"),
        "{out}"
    );
    let d = dir.path().join("out/mpc-walk-vel-0.877-cycle");
    for f in [
        "summary.json",
        "trajectory.csv",
        "steps.csv",
        "ilqr_params.toml",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["controller"], "mpc");
    assert_eq!(s["noise"]["seed"], 3);
    assert_eq!(s["estimator"]["kind"], "ekf");
    assert_eq!(s["outcome"]["kind"], "completed", "{}", s["outcome"]);
}

#[test]
fn bench_mpc_reports_its_keys() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(&["bench", "mpc", "--rounds", "1", "--json"], dir.path());
    for k in [
        "tick_ms_p50",
        "tick_ms_p99",
        "tick_ms_max",
        "iterations_mean",
        "walk_30_steps_s",
    ] {
        assert!(j[k].as_f64().unwrap() > 0.0, "{k}: {}", j[k]);
    }
    assert!(j["nodes"].as_f64().unwrap() > 415.0, "{}", j["nodes"]);
    let short = json(
        &[
            "bench",
            "mpc",
            "--rounds",
            "1",
            "--horizon",
            "0.1",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(short["nodes"], 100);
}

#[test]
fn bad_input_is_named() {
    fails_with(
        &["mpc-walk", "--rate", "300"],
        &["--rate", "300", "whole number"],
    );
    fails_with(&["mpc-walk", "--rate", "nan"], &["--rate"]);
    fails_with(&["mpc-walk", "--horizon", "-1"], &["--horizon"]);
    fails_with(&["mpc-walk", "--horizon", "1e9"], &["--horizon"]);
    fails_with(&["mpc-walk", "--iterations", "0"], &["--iterations"]);
    fails_with(&["mpc-walk", "--time-budget", "0"], &["--time-budget"]);
    fails_with(&["mpc-walk", "--substeps", "0"], &["--substeps"]);
    fails_with(&["mpc-walk", "--substeps", "1000"], &["--substeps"]);
    fails_with(&["mpc-walk", "--index", "space"], &["--index"]);
    fails_with(&["mpc-walk", "--estimator", "ukf"], &["--estimator"]);
    fails_with(&["mpc-walk", "--noise-q", "0.1,0.2"], &["--noise-q"]);
    fails_with(&["mpc-walk", "--noise-dq", "-1,0,0"], &["--noise-dq"]);
    fails_with(&["mpc-walk", "--steps", "0"], &["--steps"]);
    fails_with(&["mpc-walk", "--hip-force", "inf"], &["--hip-force"]);
    fails_with(
        &["mpc-walk", "--row", "vel-9"],
        &["--row", "vel-9", "vel-0.877"],
    );
    fails_with(&["mpc-walk", "--params", "missing.toml"], &["missing.toml"]);
    fails_with(&["mpc-walk", "--x-start", "1,2"], &["--x-start"]);
    fails_with(&["bench", "mpc", "--rounds", "0"], &["--rounds"]);
    fails_with(&["bench", "mpc", "--horizon", "0"], &["--horizon"]);
}

/// The walker stops at every tick on any plant: `--integrator` changes the plant, not the
/// controller, and the MPC walks the same gait on dopri as on the default semi-implicit plant.
#[test]
fn mpc_walks_on_every_plant_integrator() {
    let dir = tempfile::tempdir().unwrap();
    let walk = |plant: &[&str]| {
        let mut args = vec!["mpc-walk", "--steps", "4", "--iterations", "2", "--json"];
        args.extend_from_slice(&["--no-files", "--quiet"]);
        args.extend_from_slice(plant);
        let j = json(&args, dir.path());
        assert_eq!(
            j["outcome"]["kind"], "completed",
            "{plant:?}: {}",
            j["outcome"]
        );
        j
    };
    let default = walk(&[]);
    assert_eq!(default["mpc"]["substeps"], 10);
    let v0 = default["steady"]["velocity"].as_f64().unwrap();
    for plant in [
        &["--integrator", "dopri"][..],
        &["--integrator", "rk4", "--dt", "0.0005"],
    ] {
        let j = walk(plant);
        assert_eq!(
            j["integrator"]["kind"], plant[1],
            "{plant:?}: {}",
            j["integrator"]
        );
        assert!(j["mpc"]["substeps"].is_null(), "{plant:?}");
        let v = j["steady"]["velocity"].as_f64().unwrap();
        assert!((v - v0).abs() < 1e-3, "{plant:?}: {v} m/s against {v0}");
    }
    common::fail_table(&[
        common::BadInput {
            label: "substeps on dopri",
            files: &[],
            args: &[
                "mpc-walk",
                "--integrator",
                "dopri",
                "--substeps",
                "5",
                "--no-files",
            ],
            needles: &["--substeps", "dopri"],
        },
        common::BadInput {
            label: "rtol on the semi-implicit plant",
            files: &[],
            args: &["mpc-walk", "--rtol", "1e-6", "--no-files"],
            needles: &["--rtol", "dopri"],
        },
        common::BadInput {
            label: "substeps and dt",
            files: &[],
            args: &[
                "mpc-walk",
                "--substeps",
                "5",
                "--dt",
                "0.0001",
                "--no-files",
            ],
            needles: &["--substeps", "--dt"],
        },
    ]);
}

//! `biped walk`, `biped integrators`, `biped bench walk`: outputs and clear errors on bad input.

mod common;
use common::{fails_with, run};

#[test]
fn default_walk_writes_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(&["walk"], dir.path());
    assert!(ok, "{err}");
    assert!(out.contains("velocity-0.9"), "{out}");
    assert!(out.contains("completed 30 steps"), "{out}");
    assert!(out.contains("out/walk-velocity-0.9"), "{out}");
    assert!(out.contains("velocity 0.888"), "{out}");
    let d = dir.path().join("out/walk-velocity-0.9");
    for f in [
        "trajectory.csv",
        "steps.csv",
        "animation.svg",
        "angles.svg",
        "steps.svg",
        "params.toml",
        "summary.json",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    // The written parameters walk the same way.
    let (ok, out2, err) = run(
        &[
            "walk",
            "--params",
            "out/walk-velocity-0.9/params.toml",
            "--no-files",
            "--json",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out2).unwrap();
    assert_eq!(j["outcome"]["kind"], "completed");
    assert!((j["steady"]["velocity"].as_f64().unwrap() - 0.888).abs() < 1e-3);
}

#[test]
fn json_output_of_a_row() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "walk",
            "--row",
            "frequency-3.7",
            "--steps",
            "12",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["outcome"]["kind"], "completed");
    assert_eq!(j["steps"].as_array().unwrap().len(), 12);
    for k in ["velocity", "frequency", "step_length", "step_time"] {
        assert!(j["steady"][k].is_f64(), "steady.{k}");
    }
    assert!(j["cot"].as_f64().unwrap() > 0.0);
    assert_eq!(j["row"], "frequency-3.7");
    assert_eq!(j["model"], "three_link");
    let s0 = &j["steps"][0];
    for k in [
        "t_start", "duration", "length", "velocity", "work", "x_minus", "x_plus",
    ] {
        assert!(!s0[k].is_null(), "steps[0].{k}");
    }
}

#[test]
fn a_fall_is_an_outcome_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &["walk", "--row", "step-length-0.4", "--no-files"],
        dir.path(),
    );
    assert!(ok, "a fall must exit 0: {err}");
    assert!(out.contains("outcome: walked backwards in step 3"), "{out}");
    let (ok, out, _) = run(
        &[
            "walk",
            "--row",
            "velocity-0.9",
            "--dq0",
            "0,0,0",
            "--q0",
            "0.3,-0.3,1.7",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert!(ok);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["outcome"]["kind"], "fell");
    assert_eq!(j["outcome"]["reason"], "torso_below_hip");
    assert_eq!(j["outcome"]["step"], 1);
}

#[test]
fn fixed_step_integrators() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "walk",
            "--integrator",
            "rk4",
            "--dt",
            "0.001",
            "--steps",
            "5",
            "--out",
            "rk4",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    assert!(out.contains("rk4 (dt 0.001 s)"), "{out}");
    assert!(dir.path().join("rk4/animation.svg").exists());
}

#[test]
fn unknown_row() {
    fails_with(
        &["walk", "--row", "velocity-1.5"],
        &["--row", "velocity-1.5", "velocity-0.9"],
    );
}

#[test]
fn malformed_params_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, "q0 = [0.1, 0.2, 0.3]\ndq0 = [0, 0, 0]\n[controller]\nkind = \"standard\"\nkp1 = 1\nkp2 = 2\nkd1 = 3\nkd2 = \"x\"\nalpha = 0\n").unwrap();
    let path = p.to_str().unwrap();
    fails_with(&["walk", "--params", path], &["bad.toml", "controller.kd2"]);
    std::fs::write(&p, "q0 = [0.1, 0.2, 0.3\n").unwrap();
    fails_with(
        &["walk", "--params", path],
        &["bad.toml", "TOML parse error"],
    );
    std::fs::write(&p, "q0 = [0.1, 0.2, 0.3]\ndq0 = [0, 0, 0]\ngain = 3\n").unwrap();
    fails_with(&["walk", "--params", path], &["bad.toml", "gain"]);
    fails_with(
        &["walk", "--params", "/nonexistent/p.toml"],
        &["/nonexistent/p.toml"],
    );
}

#[test]
fn bad_steps() {
    fails_with(&["walk", "--steps", "0"], &["--steps", "at least 1"]);
    fails_with(&["walk", "--steps", "-3"], &["--steps", "at least 1"]);
    fails_with(&["walk", "--steps", "many"], &["--steps", "many"]);
}

#[test]
fn non_finite_initial_state() {
    fails_with(&["walk", "--q0", "nan,0,0"], &["--q0", "not finite"]);
    fails_with(&["walk", "--dq0", "0,inf,0"], &["--dq0", "not finite"]);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nan.toml");
    std::fs::write(&p, "q0 = [0.1, nan, 0.3]\ndq0 = [0, 0, 0]\n[controller]\nkind = \"standard\"\nkp1 = 1\nkp2 = 2\nkd1 = 3\nkd2 = 4\nalpha = 0\n").unwrap();
    fails_with(
        &["walk", "--params", p.to_str().unwrap()],
        &["nan.toml", "q0[1]", "not finite"],
    );
}

#[test]
fn bad_dt_and_tolerances() {
    fails_with(
        &["walk", "--integrator", "rk4", "--dt", "0"],
        &["--dt", "> 0"],
    );
    fails_with(
        &["walk", "--integrator", "euler", "--dt", "-0.001"],
        &["--dt", "> 0"],
    );
    fails_with(&["walk", "--integrator", "rk4", "--dt", "nan"], &["--dt"]);
    fails_with(&["walk", "--dt", "0.001"], &["--dt", "dopri"]);
    fails_with(&["walk", "--rtol", "0"], &["--rtol", "> 0"]);
    fails_with(
        &["walk", "--integrator", "rk4", "--rtol", "1e-6"],
        &["--rtol", "dopri"],
    );
    fails_with(&["walk", "--integrator", "leapfrog"], &["leapfrog"]);
    fails_with(&["walk", "--skip", "0"], &["--skip"]);
    fails_with(&["walk", "--realtime-factor", "-1"], &["--realtime-factor"]);
}

#[test]
fn integrators_study() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(&["integrators", "--out", "study"], dir.path());
    assert!(ok, "{err}");
    assert!(
        out.contains("RK4") && out.contains("semi-implicit Euler"),
        "{out}"
    );
    assert!(std::fs::read_dir(dir.path().join("study")).unwrap().count() >= 8);
}

#[test]
fn bench_walk_json() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(&["bench", "walk", "--json", "--rounds", "3"], dir.path());
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(j["walk_30_steps_ms"].as_f64().unwrap() > 0.0);
    assert!(j["realtime_factor"].as_f64().unwrap() > 1.0);
}

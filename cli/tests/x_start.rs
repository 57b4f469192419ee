//! `--x-start` of the walking commands: the run starts at the given state, the parameters
//! (and the iLQR plan) stay those of the row or file.

mod common;
use common::{fails_with, json, run};

/// The six numbers of `x`, as `--x-start` takes them (serde_json's numbers round-trip).
fn arg(x: &[f64]) -> String {
    x.iter()
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// x0 of a summary's `params` (q0 then dq0).
fn x0(j: &serde_json::Value) -> Vec<f64> {
    let p = &j["params"];
    p["q0"]
        .as_array()
        .unwrap()
        .iter()
        .chain(p["dq0"].as_array().unwrap())
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn walk(extra: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec![
        "walk",
        "--row",
        "velocity-0.9",
        "--steps",
        "1",
        "--json",
        "--no-files",
    ];
    args.extend(extra);
    json(&args, dir.path())
}

#[test]
fn walk_from_its_own_x0_is_the_same_walk_and_a_perturbed_start_is_not() {
    let plain = walk(&[]);
    assert!(plain.get("x_start").is_none(), "{plain}");
    let x = x0(&plain);
    let same = walk(&["--x-start", &arg(&x)]);
    assert_eq!(same["steps"], plain["steps"]);
    assert_eq!(same["params"], plain["params"]);
    let given: Vec<f64> = same["x_start"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(given, x);

    let mut off = x.clone();
    off[3] += 0.05;
    let moved = walk(&["--x-start", &arg(&off)]);
    // The parameters stay the row's; the first step is another one.
    assert_eq!(moved["params"], plain["params"]);
    let (a, b) = (&plain["steps"][0], &moved["steps"][0]);
    assert_ne!(a["duration"], b["duration"], "{a}\n{b}");
    assert_ne!(a["x_plus"], b["x_plus"], "{a}\n{b}");
}

#[test]
fn walk_writes_x_start_to_the_summary_and_the_text() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "walk",
            "--steps",
            "1",
            "--x-start",
            "-0.3,0.2,0.2,1.5,0.3,0",
            "--out",
            "o",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    assert!(
        out.contains("started at x_start = [-0.3, 0.2, 0.2, 1.5, 0.3, 0.0]"),
        "{out}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        s["x_start"],
        serde_json::json!([-0.3, 0.2, 0.2, 1.5, 0.3, 0.0])
    );
    // params.toml keeps the row's x0.
    let p = std::fs::read_to_string(dir.path().join("o/params.toml")).unwrap();
    assert!(!p.contains("1.5"), "{p}");
}

fn ilqr(extra: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec![
        "ilqr-walk",
        "--row",
        "robust-0.8",
        "--steps",
        "1",
        "--json",
        "--no-files",
    ];
    args.extend(extra);
    json(&args, dir.path())
}

/// The plan's keys that do not depend on the machine (not its solve time).
fn plan(j: &serde_json::Value) -> [serde_json::Value; 4] {
    let p = &j["plan"];
    ["iterations", "converged", "cost", "foot_landing"].map(|k| p[k].clone())
}

#[test]
fn ilqr_walk_starts_elsewhere_with_the_same_plan() {
    let plain = ilqr(&[]);
    assert!(plain.get("x_start").is_none(), "{plain}");
    let x = x0(&plain);
    let same = ilqr(&["--x-start", &arg(&x)]);
    assert_eq!(same["steps"], plain["steps"]);
    assert_eq!(plan(&same), plan(&plain));

    let mut off = x.clone();
    off[0] -= 0.01;
    off[5] += 0.1;
    let moved = ilqr(&["--x-start", &arg(&off)]);
    assert_eq!(plan(&moved), plan(&plain));
    assert_eq!(moved["params"], plain["params"]);
    assert_ne!(moved["steps"][0]["x_plus"], plain["steps"][0]["x_plus"]);
    // The residual is still measured against the plan's x0, so it changes with the start.
    assert_ne!(moved["cycle_residuals"], plain["cycle_residuals"]);
    // With re-planning at impacts, the first step still plays the plan of the row's x0 (no
    // re-plan at the start): the same first step as under hold.
    let hold = ilqr(&["--x-start", &arg(&off), "--impact", "hold"]);
    let replan = ilqr(&["--x-start", &arg(&off), "--impact", "replan"]);
    assert_eq!(replan["steps"][0], hold["steps"][0]);
    assert_eq!(replan["ilqr"]["replans"], 1);
}

#[test]
fn bad_x_start_is_an_error_naming_the_flag() {
    for cmd in ["walk", "ilqr-walk"] {
        fails_with(
            &[cmd, "--x-start", "0.1,0.2,0.3", "--no-files"],
            &["--x-start", "expected 6", "got 3"],
        );
        fails_with(
            &[cmd, "--x-start", "0,0,0,0,0,0,0", "--no-files"],
            &["--x-start", "expected 6", "got 7"],
        );
        fails_with(
            &[cmd, "--x-start", "-0.3,0.2,NaN,1,0,0", "--no-files"],
            &["--x-start", "value 3 is not finite"],
        );
        fails_with(
            &[cmd, "--x-start", "-0.3,0.2,0.1,inf,0,0", "--no-files"],
            &["--x-start", "value 4 is not finite"],
        );
        fails_with(
            &[cmd, "--x-start", "-0.3,0.2,0.1,x,0,0", "--no-files"],
            &["--x-start", "`x` is not a number"],
        );
    }
    // --q0 / --dq0 change the parameters' x0; with --x-start they would be ignored.
    fails_with(
        &["walk", "--q0", "0,0,0", "--x-start", "0,0,0,0,0,0"],
        &["--x-start", "--q0"],
    );
}

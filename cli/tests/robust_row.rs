//! The report's §3.5.1 parameter set as the named row `robust-0.8`, beside Table 2: accepted
//! by `ilqr-walk`, `ocp` and `robustness`, with the report's numbers.

mod common;
use common::{fails_with, json, run};

/// q0, q̇0, α, step, T of report §3.5.1.
const REPORT: ([f64; 3], [f64; 3], f64, f64, f64) = (
    [-0.275, 0.319, 0.192],
    [0.774, -0.874, 4.05],
    0.189,
    0.302,
    0.382,
);

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn ilqr_walk_plays_the_report_numbers_and_walks_backwards_in_step_6() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "ilqr-walk",
            "--row",
            "robust-0.8",
            "--steps",
            "30",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert_eq!(j["row"], "robust-0.8");
    let p = &j["params"];
    assert_eq!(numbers(&p["q0"]), REPORT.0);
    assert_eq!(numbers(&p["dq0"]), REPORT.1);
    assert_eq!(p["alpha"].as_f64(), Some(REPORT.2));
    assert_eq!(p["step"].as_f64(), Some(REPORT.3));
    assert_eq!(p["horizon"].as_f64(), Some(REPORT.4));
    assert!(j["plan"]["converged"].as_bool().unwrap(), "{}", j["plan"]);
    // Its first step is the report's gait near 0.8 m/s …
    let v1 = j["steps"][0]["velocity"].as_f64().unwrap();
    assert!((0.75..0.85).contains(&v1), "first-step velocity {v1}");
    // … and with the default, periodic gains the walk settles on a cycle a little slower
    // than the report's 0.8 m/s and completes its 30 steps …
    assert_eq!(j["impact_policy"], "periodic");
    assert_eq!(j["outcome"]["kind"], "completed", "{}", j["outcome"]);
    let v = j["steady"]["velocity"].as_f64().unwrap();
    assert!((0.7..0.8).contains(&v), "steady velocity {v}");
    // … but the plan alone is no limit cycle: with the plan's own gains (hold, phase) the
    // walk slows down step by step and walks backwards in step 6.
    let j = json(
        &[
            "ilqr-walk",
            "--row",
            "robust-0.8",
            "--impact",
            "hold",
            "--steps",
            "30",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert_eq!(j["outcome"]["kind"], "backward", "{}", j["outcome"]);
    assert_eq!(j["outcome"]["step"], 6);
    assert_eq!(j["steps_walked"], 5);
}

#[test]
fn text_output_names_the_row_as_the_reports_perturbation_set() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "ilqr-walk",
            "--row",
            "robust-0.8",
            "--steps",
            "1",
            "--no-files",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    assert!(out.contains("report §3.5.1 row robust-0.8"), "{out}");
    assert!(!out.contains("Table 2 row"), "{out}");
}

#[test]
fn ocp_solves_the_row() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(&["ocp", "--row", "robust-0.8", "--json"], dir.path());
    let p = &j["params"];
    assert_eq!(numbers(&p["q0"]), REPORT.0);
    assert_eq!(numbers(&p["dq0"]), REPORT.1);
    assert_eq!(p["alpha"].as_f64(), Some(REPORT.2));
    assert_eq!(p["step"].as_f64(), Some(REPORT.3));
    assert_eq!(p["horizon"].as_f64(), Some(REPORT.4));
    // No Crocoddyl figures: they belong to vel-0.877.
    assert!(j.get("crocoddyl").is_none(), "{j}");
}

#[test]
fn robustness_takes_the_row_and_says_when_it_does_not_walk_30_steps() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "robustness",
            "--ilqr",
            "robust-0.8",
            "--steps",
            "2",
            "--seeds",
            "1",
            "--iterations",
            "1",
            "--json",
        ],
        dir.path(),
    );
    let pairs = j["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 1);
    assert_eq!(pairs[0]["ilqr"]["name"], "robust-0.8");
    assert_eq!(pairs[0]["standard"]["name"], "matched-0.88");
    // Unperturbed with the plan's own gains it walks backwards in step 6, so 30 steps are
    // refused with the reason.
    fails_with(
        &[
            "robustness",
            "--ilqr",
            "robust-0.8",
            "--impact",
            "hold",
            "--quiet",
        ],
        &[
            "robust-0.8 does not complete 30 steps",
            "backwards in step 6",
        ],
    );
}

#[test]
fn an_unknown_row_lists_table_2_and_robust_0_8() {
    let names = [
        "vel-0.31",
        "vel-0.877",
        "freq-1.7",
        "freq-3.65",
        "step-0.117",
        "step-0.372",
        "robust-0.8",
    ];
    for args in [
        &["ilqr-walk", "--row", "robust-0.9"][..],
        &["ocp", "--row", "robust-0.9"],
        &["robustness", "--ilqr", "robust-0.9"],
    ] {
        let mut needles = vec!["robust-0.9"];
        needles.extend(names);
        fails_with(args, &needles);
    }
}

//! `biped ocp` and `biped bench ocp`: JSON keys, the report's solve, plots, clear errors.

mod common;

use assert_cmd::Command;
use common::BadInput;
use serde_json::Value;

fn biped() -> Command {
    Command::cargo_bin("biped").expect("binary")
}

fn json(args: &[&str]) -> Value {
    let out = biped().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn fails_with(args: &[&str], needle: &str) {
    let out = biped().args(args).output().expect("runs");
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(needle),
        "{args:?}: stderr lacks `{needle}`:\n{err}"
    );
}

#[test]
fn ocp_json_reports_the_report_solve() {
    let j = json(&["ocp", "--json"]);
    for k in [
        "iterations",
        "cost",
        "solve_ms",
        "ms_per_iteration",
        "foot_landing",
        "row",
        "converged",
        "max_torque",
        "records",
    ] {
        assert!(j.get(k).is_some(), "missing `{k}` in {j}");
    }
    assert_eq!(j["row"], "vel-0.877");
    assert_eq!(j["converged"], true);
    let cost = j["cost"].as_f64().unwrap();
    assert!((cost - 3.1299).abs() < 0.005 * 3.1299, "cost {cost}");
    let f = j["foot_landing"].as_array().unwrap();
    let (x, z) = (f[0].as_f64().unwrap(), f[1].as_f64().unwrap());
    assert!(
        ((x - 0.363).powi(2) + (z + 0.011).powi(2)).sqrt() < 5e-3,
        "foot ({x}, {z})"
    );
    assert!(j["max_torque"].as_f64().unwrap() <= 30.0);
    let it = j["iterations"].as_u64().unwrap() as usize;
    assert_eq!(j["records"].as_array().unwrap().len(), it);
}

#[test]
fn ocp_text_has_the_iteration_table_and_writes_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = biped()
        .args(["ocp", "--row", "vel-0.31", "--out"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("iter") && text.contains("Converged"),
        "{text}"
    );
    for f in ["ocp_swing_foot.svg", "ocp_q.svg", "ocp_dq.svg", "ocp_u.svg"] {
        let s = std::fs::read_to_string(dir.path().join(f)).expect(f);
        assert!(s.contains("<svg"), "{f}");
    }
}

#[test]
fn bench_ocp_json_has_the_profile_split() {
    let j = json(&["bench", "ocp", "--json", "--repeats", "2"]);
    for k in [
        "solve_ms",
        "ms_per_iteration",
        "iterations",
        "backward_ms",
        "forward_ms",
        "calc_diff_ms",
    ] {
        assert!(j[k].is_number(), "missing `{k}` in {j}");
    }
    let parts = ["backward_ms", "forward_ms", "calc_diff_ms"]
        .iter()
        .map(|k| j[*k].as_f64().unwrap())
        .sum::<f64>();
    assert!(parts <= j["solve_ms"].as_f64().unwrap() * 1.5);
}

#[test]
fn bad_flags_are_named() {
    fails_with(&["ocp", "--row", "vel-9"], "--row");
    fails_with(&["ocp", "--dt", "0"], "--dt");
    fails_with(&["ocp", "--q0", "1,2"], "--q0");
    fails_with(&["ocp", "--horizon", "-1"], "--horizon");
}

/// An iLQR parameters file of the report row's Φ.
const VEL_0877: &str = "q0 = [-0.34, 0.39, 0.35]\ndq0 = [0.78, -1.45, 5.44]\nalpha = 0.34\n\
                        step = 0.36\nhorizon = 0.421\n";

#[test]
fn a_parameters_file_is_solved_as_its_row() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("vel.toml");
    std::fs::write(&path, VEL_0877).unwrap();
    let f = json(&["ocp", "--params", path.to_str().unwrap(), "--json"]);
    let r = json(&["ocp", "--row", "vel-0.877", "--json"]);
    assert_eq!(f["row"], path.display().to_string());
    for k in ["iterations", "cost", "foot_landing", "params", "cost_terms"] {
        assert_eq!(f[k], r[k], "{k}");
    }
    // Crocoddyl's solve is the row's, not the file's.
    assert!(f.get("crocoddyl").is_none() && r.get("crocoddyl").is_some());
}

#[test]
fn bad_parameters_files_are_named() {
    common::fail_table(&[
        BadInput {
            label: "a row and a parameters file",
            files: &[("p.toml", VEL_0877)],
            args: &["ocp", "--row", "vel-0.877", "--params", "{dir}/p.toml"],
            needles: &["--row", "--params"],
        },
        BadInput {
            label: "a parameters file that is not there",
            files: &[],
            args: &["ocp", "--params", "{dir}/none.toml"],
            needles: &["--params", "none.toml"],
        },
        BadInput {
            label: "a standard-controller parameters file",
            files: &[(
                "std.toml",
                "q0 = [0.0, 0.0, 0.0]\ndq0 = [0.0, 0.0, 0.0]\n[controller]\nkind = \"standard\"\n\
                 kp1 = 1.0\nkp2 = 1.0\nkd1 = 1.0\nkd2 = 1.0\nalpha = 0.1\n",
            )],
            args: &["ocp", "--params", "{dir}/std.toml"],
            needles: &[
                "--params",
                "standard-controller parameters file",
                "biped ocp",
            ],
        },
        BadInput {
            label: "a parameters file without a horizon",
            files: &[(
                "p.toml",
                "q0 = [-0.34, 0.39, 0.35]\ndq0 = [0.78, -1.45, 5.44]\nalpha = 0.34\nstep = 0.36\n",
            )],
            args: &["ocp", "--params", "{dir}/p.toml"],
            needles: &["--params", "horizon"],
        },
    ]);
}

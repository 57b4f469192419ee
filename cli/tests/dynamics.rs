//! `biped eval`, `biped impact` as a user runs them.

use assert_cmd::Command;
use serde_json::Value;

fn biped() -> Command {
    Command::cargo_bin("biped").unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = biped().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn impact_reproduces_the_reports_answer() {
    let j = json(&[
        "impact",
        "--q",
        "0.5235987755982988,-0.5235987755982988,0.3141592653589793",
        "--dq",
        "1,0.2,0",
        "--json",
    ]);
    let loss = j["ke_loss_percent"].as_f64().unwrap();
    assert!((loss - 27.92).abs() < 0.005, "{loss}");
    assert!((j["pe_before"].as_f64().unwrap() - j["pe_after"].as_f64().unwrap()).abs() < 1e-9);
    assert!(j["ke_after"].as_f64().unwrap() < j["ke_before"].as_f64().unwrap());
    for k in ["q_plus", "dq_plus", "A_minus", "A_plus"] {
        assert!(j[k].is_array(), "{k}");
    }
    assert_eq!(j["A_plus"].as_array().unwrap().len(), 3);
}

#[test]
fn eval_takes_negative_values_and_reports_every_key() {
    let j = json(&[
        "eval",
        "--q",
        "-0.3,0.2,0.1",
        "--dq",
        "-1,0.5,2",
        "--u",
        "-3,4",
        "--json",
    ]);
    for k in [
        "M",
        "C",
        "G",
        "B",
        "ddq",
        "kinetic",
        "potential",
        "r_swf",
        "r_hip",
    ] {
        assert!(!j[k].is_null(), "missing {k}");
    }
    let m = &j["M"];
    assert_eq!(m[0][1], m[1][0]);
    assert_eq!(j["B"][2], serde_json::json!([-1.0, -1.0]));
    assert!(j["kinetic"].as_f64().unwrap() > 0.0);
}

#[test]
fn the_heavy_torso_model_file_selects_its_dynamics() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../model/heavy_torso.toml");
    let a = json(&["eval", "--q", "0.1,0.2,0.3", "--dq", "0,0,0", "--json"]);
    let b = json(&[
        "eval",
        "--q",
        "0.1,0.2,0.3",
        "--dq",
        "0,0,0",
        "--model",
        root,
        "--json",
    ]);
    assert_eq!(b["model"], "heavy_torso");
    assert_ne!(a["M"], b["M"]);
}

#[test]
fn bad_input_is_named() {
    let cases: &[(&[&str], &str)] = &[
        (&["eval", "--q", "1,2", "--dq", "0,0,0"], "--q: expected 3"),
        (
            &["eval", "--q", "1,x,2", "--dq", "0,0,0"],
            "--q: `x` is not a number",
        ),
        (
            &["eval", "--q", "1,2,3", "--dq", "0,inf,0"],
            "--dq: value 2 is not finite",
        ),
        (
            &[
                "eval",
                "--q",
                "1,2,3",
                "--dq",
                "0,0,0",
                "--model",
                "nowhere.toml",
            ],
            "--model",
        ),
        (&["impact", "--q", "0.1,0.2", "--dq", "0,0,0"], "--q"),
    ];
    for (args, needle) in cases {
        let out = biped().args(*args).output().unwrap();
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn a_model_file_with_a_bad_key_names_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "gravity = 9.81\n[masses]\nstance_leg = 7\nswing_leg = -7\ntorso = 17\n[lengths]\nstance_leg = 0.5\nswing_leg = 0.5\ntorso = 0.35\n",
    )
    .unwrap();
    let out = biped()
        .args(["eval", "--q", "0,0,0", "--dq", "0,0,0", "--model"])
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("bad.toml") && err.contains("masses.swing_leg"),
        "{err}"
    );
}

#[test]
fn the_sweep_writes_a_plot_and_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(&[
        "impact",
        "--sweep",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    let loss: Vec<f64> = j["ke_loss_percent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // Longer steps lose more energy (§2.3 question 4), monotonically up to α ≈ 0.7.
    assert!(loss[0].abs() < 1e-9);
    assert!(loss.windows(2).take(150).all(|w| w[1] > w[0]));
    assert!(std::fs::read_to_string(dir.path().join("impact_sweep.svg"))
        .unwrap()
        .contains("<svg"));
    let csv = std::fs::read_to_string(dir.path().join("impact_sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 182);
}

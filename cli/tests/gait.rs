//! `biped gait`: a periodic gait for a target, its parameters file walked by `biped cycle`;
//! bad input named by its flag.

mod common;
use common::{fail_table, json, BadInput};

#[test]
fn the_gait_meets_its_target_and_its_file_is_a_fixed_point_of_the_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let j = json(
        &[
            "gait",
            "--velocity",
            "0.85",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    for key in [
        "cost",
        "cot",
        "horizon",
        "x0",
        "spectral_radius",
        "iterations",
        "seconds",
        "params_file",
        "target",
        "achieved",
        "converged",
    ] {
        assert!(j.get(key).is_some(), "no {key}: {j}");
    }
    assert_eq!(j["converged"], true, "{j}");
    assert_eq!(j["target"]["criterion"], "velocity");
    let achieved = j["achieved"].as_f64().unwrap();
    assert!(((achieved - 0.85) / 0.85).abs() <= 1e-6, "{achieved}");
    assert!(j["max_torque"].as_f64().unwrap() <= 30.0 + 1e-9);
    let rho = j["spectral_radius"].as_f64().unwrap();
    let file = j["params_file"].as_str().unwrap().to_string();
    assert!(file.ends_with("gait.toml"), "{file}");
    // `biped cycle` reads the file: its x0 is the closed loop's fixed point, with the same ρ.
    let c = json(
        &[
            "cycle",
            "--ilqr",
            &file,
            "--basin-iterations",
            "0",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(c["impact_policy"], "periodic");
    let r0 = c["start_residual"].as_f64().unwrap();
    assert!(r0 <= 1e-6, "|P(x0) - x0| = {r0}");
    let rc = c["spectral_radius"].as_f64().unwrap();
    assert!((rc - rho).abs() <= 1e-6, "cycle ρ {rc}, gait ρ {rho}");
}

#[test]
fn bad_input_names_the_flag() {
    fail_table(&[
        BadInput {
            label: "no target",
            files: &[],
            args: &["gait"],
            needles: &["--velocity", "--frequency", "--step-length"],
        },
        BadInput {
            label: "two targets",
            files: &[],
            args: &["gait", "--velocity", "0.8", "--frequency", "2"],
            needles: &["--velocity/--frequency", "one target"],
        },
        BadInput {
            label: "a negative velocity",
            files: &[],
            args: &["gait", "--velocity", "-0.8"],
            needles: &["--velocity", "> 0", "-0.8"],
        },
        BadInput {
            label: "a frequency that is not a number",
            files: &[],
            args: &["gait", "--frequency", "nan"],
            needles: &["--frequency", "> 0"],
        },
        BadInput {
            label: "a step length of zero",
            files: &[],
            args: &["gait", "--step-length", "0"],
            needles: &["--step-length", "> 0"],
        },
        BadInput {
            label: "an unknown objective",
            files: &[],
            args: &["gait", "--velocity", "0.8", "--minimize", "speed"],
            needles: &["--minimize", "`speed`", "effort, report"],
        },
        BadInput {
            label: "an unknown row",
            files: &[],
            args: &["gait", "--velocity", "0.8", "--row", "fast"],
            needles: &["--row", "`fast`"],
        },
        BadInput {
            label: "a missing file",
            files: &[],
            args: &["gait", "--velocity", "0.8", "--params", "{dir}/none.toml"],
            needles: &["--params", "none.toml"],
        },
        BadInput {
            label: "a file with a bad plan table",
            files: &[(
                "p.toml",
                "q0 = [-0.34, 0.39, 0.35]\ndq0 = [0.78, -1.45, 5.44]\nalpha = 0.34\nstep = 0.36\nhorizon = 0.421\n[plan]\ndt = -1.0\n[plan.weights]\nfoot_height = 1.0\ntorso = 1.0\ncontrol = 1.0\nterminal_step = 0.0\nterminal_height = 0.0\n",
            )],
            args: &["gait", "--velocity", "0.8", "--params", "{dir}/p.toml"],
            needles: &["--params", "plan.dt"],
        },
    ]);
}

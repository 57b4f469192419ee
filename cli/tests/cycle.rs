//! `biped cycle`: the Poincaré analysis of a gait, its JSON, its files and its errors.

mod common;
use common::{fails_with, json, run};

#[test]
fn cycle_json_has_the_keys_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "cycle",
            "--row",
            "velocity-0.9",
            "--basin-iterations",
            "2",
            "--basin-random",
            "1",
            "--basin-steps",
            "10",
            "--out",
            "c",
            "--json",
        ],
        dir.path(),
    );
    for key in [
        "fixed_point",
        "multipliers",
        "spectral_radius_fd",
        "gait_sensitivity_norm",
        "basin",
        "velocity",
        "step_length",
        "frequency",
        "residual",
        "newton_iterations",
    ] {
        assert!(
            j.get(key).is_some_and(|v| !v.is_null()),
            "{key} missing: {j}"
        );
    }
    // The analytic spectral radius (variational equations and saltation matrix) agrees with
    // the finite-difference one.
    let (an, fd) = (
        j["spectral_radius"].as_f64().unwrap(),
        j["spectral_radius_fd"].as_f64().unwrap(),
    );
    assert!((an - fd).abs() < 1e-4, "{an} vs {fd}");
    assert_eq!(j["multipliers_analytic"].as_array().unwrap().len(), 6);
    assert_eq!(j["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(j["fixed_point"].as_array().unwrap().len(), 6);
    let m = j["multipliers"].as_array().unwrap();
    assert_eq!(m.len(), 6);
    assert!(m.iter().all(|m| m["re"].is_f64() && m["im"].is_f64()));
    let rho = j["spectral_radius_fd"].as_f64().unwrap();
    assert!(rho > 0.0 && rho < 1.0, "{rho}");
    assert!(j["residual"].as_f64().unwrap() < 1e-8);
    assert!((j["velocity"].as_f64().unwrap() - 0.888).abs() < 0.01);
    let dirs = j["basin"]["directions"].as_array().unwrap();
    assert!(dirs.len() >= 3, "{}", j["basin"]);
    assert!(dirs
        .iter()
        .all(|d| d["size"].is_f64() && d["label"].is_string()));
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("c/cycle.json")).unwrap())
            .unwrap();
    assert_eq!(written["fixed_point"], j["fixed_point"]);
    let svg = std::fs::read_to_string(dir.path().join("c/multipliers.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
}

#[test]
fn cycle_text_names_the_gait_and_its_multipliers() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "cycle",
            "--ilqr",
            "freq-1.7-cycle",
            "--basin-iterations",
            "0",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    for needle in [
        "iLQR preset freq-1.7-cycle",
        "fixed point x*",
        "Floquet multipliers",
        "spectral radius (finite differences)",
        "spectral radius (analytic",
        "gait sensitivity norm",
    ] {
        assert!(out.contains(needle), "no `{needle}` in:\n{out}");
    }
}

#[test]
fn cycle_bad_input_names_the_flag() {
    fails_with(&["cycle", "--row", "nope"], &["--row", "velocity-0.9"]);
    fails_with(&["cycle", "--ilqr", "nope"], &["--ilqr"]);
    fails_with(
        &["cycle", "--ilqr", "missing.toml"],
        &["--ilqr", "missing.toml"],
    );
    fails_with(
        &[
            "cycle",
            "--row",
            "velocity-0.9",
            "--ilqr",
            "vel-0.877-cycle",
        ],
        &["--row", "--ilqr"],
    );
    fails_with(&["cycle", "--rtol", "-1"], &["--rtol"]);
    fails_with(&["cycle", "--atol", "nan"], &["--atol"]);
    fails_with(&["cycle", "--warmup", "x"], &["--warmup"]);
    fails_with(&["cycle", "--basin-steps", "0"], &["--basin-steps"]);
    // An iLQR file given as a standard controller's.
    let preset = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../presets/ilqr-vel-0.877-cycle.toml"
    );
    fails_with(&["cycle", "--params", preset], &["--params", "--ilqr"]);
}

#[test]
fn cycle_without_a_fixed_point_exits_0_and_says_so_last() {
    // One Newton step from the row's x0 does not reach the fixed point; a gait that falls
    // from its start has no step map to iterate. Neither is an error: the text's last line
    // says that no fixed point was found, as the JSON's `converged` does.
    let dir = tempfile::tempdir().unwrap();
    let falls = dir.path().join("falls.toml");
    let preset = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../presets/standard-matched-0.88.toml"
    ))
    .unwrap();
    let q0 = preset.lines().find(|l| l.starts_with("q0 = ")).unwrap();
    std::fs::write(&falls, preset.replace(q0, "q0 = [1.2, -1.0, 0.5]")).unwrap();
    let falls = falls.to_str().unwrap();
    for (args, failure) in [
        (
            vec!["--newton-iterations", "1"],
            "Newton's method did not converge",
        ),
        (vec!["--params", falls], "the step from the start failed"),
    ] {
        let base = [&["cycle", "--basin-iterations", "0"][..], &args[..]].concat();
        let (ok, out, err) = run(&base, dir.path());
        assert!(ok, "{err}");
        let last = out.lines().last().unwrap_or_default();
        assert!(
            last.starts_with("result: no fixed point found: ") && last.contains(failure),
            "last line `{last}` of:\n{out}"
        );
        let j = json(&[&base[..], &["--json"]].concat(), dir.path());
        assert_eq!(j["converged"], false, "{j}");
        assert!(j["failure"].as_str().unwrap().contains(failure), "{j}");
    }
    // With a fixed point, the last line is the analysis's time.
    let (ok, out, err) = run(&["cycle", "--basin-iterations", "0"], dir.path());
    assert!(ok, "{err}");
    assert!(
        out.lines().last().unwrap().starts_with("analysis took "),
        "{out}"
    );
}

//! `biped tune`: a small tune replayed by `biped walk`, a sharded sweep merged, and clear
//! errors on bad input (tiny budgets and short walks: a few seconds in release).

mod common;
use common::{fails_with, run};

/// A tune for velocity 0.85 from velocity-0.9 on a tiny budget (6-step walks, at most 120
/// per start, no continuation) writing `v.toml` in `dir`, with `extra` flags.
fn small_tune(dir: &std::path::Path, extra: &[&str]) -> (bool, String, String) {
    let mut args = vec![
        "tune",
        "--criterion",
        "velocity",
        "--target",
        "0.85",
        "--from",
        "velocity-0.9",
        "--steps",
        "6",
        "--max-evals",
        "120",
        "--continuation",
        "0",
        "--json",
        "--out",
        "v.toml",
    ];
    args.extend(extra);
    run(&args, dir)
}

/// A tune judged by its transient (report eq 35, `--transient`): the replay of the file
/// for the same steps reports exactly the tuned value.
#[test]
fn a_small_tune_writes_a_file_that_walk_replays() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = small_tune(dir.path(), &["--transient", "--starts", "2"]);
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "criterion",
        "target",
        "achieved",
        "cot",
        "evaluations",
        "params_file",
    ] {
        assert!(!j[k].is_null(), "key {k} missing: {out}");
    }
    assert_eq!(j["criterion"], "velocity");
    assert_eq!(j["target"], 0.85);
    // Two starts of at most 120 walks, the draws of start 2's point, and the probe of the start.
    assert!(
        j["evaluations"].as_u64().unwrap() <= 2 * 120 + 20 + 1,
        "{out}"
    );
    let achieved = j["achieved"].as_f64().unwrap();
    assert!((achieved - 0.85).abs() < 0.02 * 0.85, "{achieved}");
    assert!(dir.path().join("v.toml").exists());
    // `biped walk --params` replays it (the file holds the 6 steps) to the same value.
    let (ok, out, err) = run(
        &["walk", "--params", "v.toml", "--no-files", "--json"],
        dir.path(),
    );
    assert!(ok, "{err}");
    let w: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(w["outcome"]["kind"], "completed");
    assert_eq!(w["steps_walked"], 6);
    assert_eq!(w["steady"]["velocity"].as_f64().unwrap(), achieved);
    assert_eq!(w["cot"].as_f64().unwrap(), j["cot"].as_f64().unwrap());
    assert_eq!(j["fixed_point"], false);
}

/// The default tune judges the gait at its fixed point and writes x* = P(x*) as q0, q̇0: the
/// replay walks at the tuned value from its first step.
#[test]
fn a_default_tune_writes_the_fixed_point() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = small_tune(dir.path(), &["--starts", "1"]);
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["fixed_point"], true);
    let residual = j["fixed_point_residual"].as_f64().unwrap();
    assert!(residual < 1e-9, "{out}");
    // One start of at most 120 walks, the probe of the start and the walk from x*.
    assert!(j["evaluations"].as_u64().unwrap() <= 120 + 2, "{out}");
    let achieved = j["achieved"].as_f64().unwrap();
    let (ok, out, err) = run(
        &["walk", "--params", "v.toml", "--no-files", "--json"],
        dir.path(),
    );
    assert!(ok, "{err}");
    let w: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(w["outcome"]["kind"], "completed");
    for s in w["steps"].as_array().unwrap() {
        let v = s["velocity"].as_f64().unwrap();
        assert!(
            (v - achieved).abs() < 1e-7,
            "step velocity {v}, tuned {achieved}"
        );
    }
    let step = &w["steps"][0];
    let (x0, x1) = (&step["x_start"], &step["x_plus"]);
    let r: f64 = (0..6)
        .map(|i| (x0[i].as_f64().unwrap() - x1[i].as_f64().unwrap()).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(r < 1e-8, "||P(x0) - x0|| = {r:e}");
}

#[test]
fn a_sharded_sweep_merges() {
    let dir = tempfile::tempdir().unwrap();
    for k in ["1/2", "2/2"] {
        let (ok, out, err) = run(
            &[
                "tune",
                "--sweep",
                "frequency",
                "--range",
                "2.2:2.5:0.1",
                "--shard",
                k,
                "--steps",
                "3",
                "--starts",
                "1",
                "--max-evals",
                "25",
                "--from",
                "velocity-0.9",
                "--json",
                "--out",
                "shards",
            ],
            dir.path(),
        );
        assert!(ok, "{err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(j["targets"], 2, "{out}");
    }
    let shards = dir.path().join("shards");
    for f in [
        "sweep-frequency.shard-1-of-2.jsonl",
        "sweep-frequency.shard-2-of-2.csv",
        "sweep-frequency.shard-2-of-2.svg",
    ] {
        assert!(shards.join(f).exists(), "{f}");
    }
    assert!(shards.join("params/frequency-2.4.toml").exists());
    let (ok, out, err) = run(
        &[
            "tune",
            "--merge",
            "shards/sweep-frequency.shard-2-of-2.jsonl",
            "shards/sweep-frequency.shard-1-of-2.jsonl",
            "--out",
            "merged",
            "--json",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let targets: Vec<f64> = j["records"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["target"].as_f64().unwrap())
        .collect();
    assert_eq!(targets, vec![2.2, 2.3, 2.4, 2.5]);
    let csv = std::fs::read_to_string(dir.path().join("merged/sweep-frequency.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    let svg = std::fs::read_to_string(dir.path().join("merged/sweep-frequency.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("cost of transport"));
    // One shard alone is incomplete.
    let (ok, _, err) = run(
        &[
            "tune",
            "--merge",
            "shards/sweep-frequency.shard-1-of-2.jsonl",
            "--out",
            "m2",
        ],
        dir.path(),
    );
    assert!(!ok);
    assert!(err.contains("--merge") && err.contains("2/2"), "{err}");
}

#[test]
fn bad_input_names_the_flag_or_file() {
    fails_with(
        &["tune", "--criterion", "speed", "--target", "1"],
        &["--criterion", "speed"],
    );
    fails_with(&["tune", "--sweep", "speed"], &["--sweep", "speed"]);
    fails_with(
        &["tune", "--criterion", "velocity", "--target", "fast"],
        &["--target", "fast"],
    );
    fails_with(
        &["tune", "--criterion", "velocity", "--target", "-1"],
        &["--target"],
    );
    fails_with(
        &["tune", "--sweep", "velocity", "--range", "0.9:0.2:0.1"],
        &["--range", "below"],
    );
    fails_with(
        &["tune", "--sweep", "velocity", "--range", "0.2:0.9"],
        &["--range", "A:B:STEP"],
    );
    fails_with(
        &["tune", "--sweep", "velocity", "--range", "0.2:0.9:0"],
        &["--range", "step"],
    );
    fails_with(
        &["tune", "--sweep", "velocity", "--shard", "3/2"],
        &["--shard", "3/2"],
    );
    fails_with(
        &["tune", "--sweep", "velocity", "--shard", "x"],
        &["--shard", "K/N"],
    );
    fails_with(
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.5",
            "--from",
            "missing.toml",
        ],
        &["--from", "missing.toml"],
    );
    fails_with(
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.5",
            "--from",
            "velocity-9",
        ],
        &["--from", "velocity-9", "velocity-0.9"],
    );
    fails_with(
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.5",
            "--starts",
            "0",
        ],
        &["--starts"],
    );
    fails_with(
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.5",
            "--max-evals",
            "many",
        ],
        &["--max-evals", "many"],
    );
    fails_with(
        &["tune", "--merge", "nothing.jsonl"],
        &["--merge", "nothing.jsonl"],
    );
    fails_with(&["tune"], &["--criterion", "--sweep", "--merge"]);
    // A parameters file with a bad key names the file and the key.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        "q0 = [0.1, 0.2, 0.3]\ndq0 = [0.0, 0.0, 0.0]\n[controller]\nkind = \"standard\"\nkp1 = 1.0\nkp2 = 1.0\nkd1 = 1.0\nkd2 = \"x\"\nalpha = 0.1\n",
    )
    .unwrap();
    let (ok, _, err) = run(
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.5",
            "--from",
            "bad.toml",
        ],
        dir.path(),
    );
    assert!(!ok);
    assert!(
        err.contains("bad.toml") && err.contains("controller.kd2"),
        "{err}"
    );
    // A broken JSON-lines file names the file and the line.
    std::fs::write(dir.path().join("broken.jsonl"), "{\"criterion\": 1}\n").unwrap();
    let (ok, _, err) = run(&["tune", "--merge", "broken.jsonl"], dir.path());
    assert!(!ok);
    assert!(
        err.contains("broken.jsonl") && err.contains("line 1"),
        "{err}"
    );
}

/// The default for one target is the direct method: on target to 1e-6 with a stable fixed
/// point, said in the JSON, and the file it writes walks at the target on the ordinary walker.
#[test]
fn the_direct_method_reaches_the_target_with_a_stable_gait() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &[
            "tune",
            "--criterion",
            "frequency",
            "--target",
            "1.5",
            "--json",
            "--out",
            "f.toml",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["method"], "newton", "{out}");
    assert_eq!(j["outcome"], "reached", "{out}");
    assert_eq!(j["stable"], true, "{out}");
    let rho = j["spectral_radius"].as_f64().unwrap();
    assert!(rho <= j["max_rho"].as_f64().unwrap(), "{out}");
    assert!(j["relative_error"].as_f64().unwrap().abs() <= 1e-6, "{out}");
    let (ok, out, err) = run(
        &[
            "walk",
            "--params",
            "f.toml",
            "--steps",
            "30",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    let w: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f = w["steady"]["frequency"].as_f64().unwrap();
    assert!((f - 1.5).abs() < 1e-4, "walked {f} Hz");
}

#[test]
fn the_methods_options_are_refused_with_the_other_method() {
    let t = ["tune", "--criterion", "frequency", "--target", "1.5"];
    for (extra, words) in [
        (
            &["--method", "newton", "--starts", "2"][..],
            &["--starts", "Nelder–Mead", "--method newton"][..],
        ),
        (
            &["--method", "newton", "--w2", "0.01"],
            &["--w2", "Nelder–Mead"],
        ),
        (
            &["--method", "newton", "--transient"],
            &["--transient", "Nelder–Mead"],
        ),
        (&["--max-rho", "1.2"], &["--max-rho", "(0, 1)"]),
        (&["--max-rho", "0"], &["--max-rho", "(0, 1)"]),
        (&["--method", "gauss"], &["--method", "gauss"]),
    ] {
        let args: Vec<&str> = t.iter().chain(extra).copied().collect();
        fails_with(&args, words);
    }
    fails_with(
        &["tune", "--sweep", "velocity", "--method", "newton"],
        &["--method", "one target"],
    );
}

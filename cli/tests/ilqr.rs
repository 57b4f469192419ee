//! `biped ilqr-walk`, `biped ilqr-tune`, `biped robustness`: the iLQR controller's outputs and
//! clear errors on bad input.

mod common;
use common::{fail_table, json, run, BadInput};

#[test]
fn the_limit_cycle_preset_walks_30_steps_at_0_88() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(&["ilqr-walk", "--json", "--no-files"], dir.path());
    assert_eq!(j["outcome"]["kind"], "completed", "{}", j["outcome"]);
    assert_eq!(j["steps"].as_array().unwrap().len(), 30);
    let v = j["steady"]["velocity"].as_f64().unwrap();
    assert!((v - 0.88).abs() < 0.01, "velocity {v}");
    assert!(j["plan"]["converged"].as_bool().unwrap());
    assert!(j["cot"].as_f64().unwrap() > 0.0);
    // The default gains are the periodic ones; their closed-loop cycle lies a few 1e-3 from
    // the plan's x0 (which is the fixed point of the plan's own gains), and the walk settles
    // on it: the distance from x0 stops changing.
    assert_eq!(j["impact_policy"], "periodic");
    let res: Vec<f64> = j["cycle_residuals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect();
    let last = res[29];
    assert!(last < 1e-2, "||x0 - x+|| = {last}");
    let drift = res[20..]
        .iter()
        .map(|r| (r - last).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6, "the walk has not settled: {res:?}");
    // With the plan's own gains (hold), x0 is the fixed point: every step ends where the
    // first one started.
    let j = json(
        &["ilqr-walk", "--impact", "hold", "--json", "--no-files"],
        dir.path(),
    );
    assert_eq!(j["outcome"]["kind"], "completed", "{}", j["outcome"]);
    let res = j["cycle_residuals"].as_array().unwrap();
    let worst = res.iter().map(|r| r.as_f64().unwrap()).fold(0.0, f64::max);
    assert!(worst < 1e-4, "largest ||x0 - x+|| {worst}");
}

#[test]
fn table_2_plan_alone_is_not_a_limit_cycle_and_writes_the_walk_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = run(
        &["ilqr-walk", "--row", "vel-0.877", "--steps", "5"],
        dir.path(),
    );
    assert!(ok, "{err}");
    assert!(out.contains("Table 2 row vel-0.877"), "{out}");
    let d = dir.path().join("out/ilqr-walk-vel-0.877");
    for f in [
        "trajectory.csv",
        "animation.svg",
        "torques.svg",
        "summary.json",
        "ilqr_params.toml",
    ] {
        assert!(d.join(f).is_file(), "missing {f}");
    }
    // The first step ends far from where it started: the plan alone is no limit cycle.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let r1 = summary["cycle_residuals"][0].as_f64().unwrap();
    assert!(r1 > 0.1, "||x0 - x1+|| = {r1}");
    // The written parameters replay.
    let p = d.join("ilqr_params.toml");
    let j = json(
        &[
            "ilqr-walk",
            "--params",
            p.to_str().unwrap(),
            "--steps",
            "5",
            "--json",
            "--no-files",
        ],
        dir.path(),
    );
    assert_eq!(j["params"]["alpha"], 0.34);
}

#[test]
fn a_short_search_lowers_eq_45() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "ilqr-tune",
            "--row",
            "vel-0.877",
            "--schedule",
            "1",
            "--iterations",
            "15",
            "--rounds",
            "1",
            "--steps",
            "3",
            "--json",
            "--out",
            "t",
        ],
        dir.path(),
    );
    let stage = &j["search"]["stages"][0];
    let (start, best) = (
        stage["start"]["value"].as_f64().unwrap(),
        stage["best"]["value"].as_f64().unwrap(),
    );
    assert!(best < 0.5 * start, "f {start} -> {best}");
    assert!(dir.path().join("t/ilqr_params.toml").is_file());
}

#[test]
fn robustness_reports_both_controllers() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &["robustness", "--seeds", "1", "--iterations", "2", "--json"],
        dir.path(),
    );
    let pairs = j["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 2);
    // The bisection's bracket of the hip force, 200 N / 2² = 50 N wide, checked against the
    // walking commands' own walks (30 steps on dopri, as the suite walks): each controller
    // walks at the bound it reports and not one bracket beyond it (unless the bound is the
    // largest force tried).
    let (max, width) = (j["max_force"].as_f64().unwrap(), 50.0);
    let presets = concat!(env!("CARGO_MANIFEST_DIR"), "/../presets");
    let files = [
        ("ilqr-vel-0.877-cycle.toml", "standard-matched-0.88.toml"),
        ("ilqr-freq-1.7-cycle.toml", "standard-matched-0.63.toml"),
    ];
    let completes = |command: &str, file: &str, force: f64| {
        let params = format!("{presets}/{file}");
        let force = force.to_string();
        let mut args = vec![command, "--params", &params, "--hip-force", &force];
        if command == "ilqr-walk" {
            args.extend(["--impact", "periodic"]);
        }
        args.extend(["--integrator", "dopri", "--json", "--no-files"]);
        json(&args, dir.path())["outcome"]["kind"] == "completed"
    };
    let mut failures = Vec::new();
    for ((pair, speed), (ilqr_file, standard_file)) in pairs.iter().zip([0.88, 0.632]).zip(files) {
        for (c, command, file) in [
            ("standard", "walk", standard_file),
            ("ilqr", "ilqr-walk", ilqr_file),
        ] {
            let v = pair[c]["velocity"].as_f64().unwrap();
            assert!((v - speed).abs() < 0.01, "{c}: {v}");
            let f = pair[c]["limits"]["hip_force_n"].as_array().unwrap();
            for (bound, sign) in [
                (f[0].as_f64().unwrap(), -1.0),
                (f[1].as_f64().unwrap(), 1.0),
            ] {
                if !completes(command, file, bound) {
                    failures.push(format!("{c} {file}: does not walk at its bound {bound} N"));
                }
                let beyond = bound + sign * width;
                if bound.abs() < max && completes(command, file, beyond) {
                    failures.push(format!(
                        "{c} {file}: walks at {beyond} N, beyond its bound {bound} N"
                    ));
                }
            }
        }
        assert!(pair["cot_change_ilqr_vs_standard"]
            .as_f64()
            .unwrap()
            .is_finite());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_robustness_suite_reports_every_limit_with_a_chart_and_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "robustness",
        "--controllers",
        "standard,ilqr-periodic",
        "--gaits",
        "0.88",
        "--estimator",
        "ekf",
        "--steps",
        "3",
        "--seeds",
        "1",
        "--iterations",
        "2",
        "--out",
        "suite",
        "--json",
    ];
    let j = json(&args, dir.path());
    let rows = j["results"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, c) in rows.iter().zip(["standard", "ilqr-periodic"]) {
        assert_eq!(r["controller"], c);
        assert_eq!(r["estimator"], "ekf");
        assert!(r["plant"].as_str().unwrap().starts_with("semi-implicit"));
        let l = &r["limits"];
        assert_eq!(l["nominal"], true, "{r}");
        for k in [
            "noise_scale",
            "hip_force_max",
            "hip_force_min",
            "push_max",
            "terrain_max",
        ] {
            assert!(l[k].as_f64().is_some_and(f64::is_finite), "{k}: {l}");
        }
        assert!(r["cot"].as_f64().unwrap() > 0.0);
        assert_eq!(r["mismatch"]["plant"], "heavy_torso");
    }
    // Behind the filter, the iLQR controller with the periodic gains walks through more
    // sensor noise than the standard controller at the same speed (report §3.5.1).
    let noise = |r: &serde_json::Value| r["limits"]["noise_scale"].as_f64().unwrap();
    assert!(
        noise(&rows[1]) > noise(&rows[0]),
        "noise limits: standard {}, ilqr-periodic {}",
        noise(&rows[0]),
        noise(&rows[1])
    );
    let svg = std::fs::read_to_string(dir.path().join("suite/robustness.svg")).unwrap();
    for title in [
        "noise",
        "backward hip force",
        "forward hip force",
        "push",
        "terrain",
    ] {
        assert!(svg.contains(title), "{title}");
    }
    assert!(svg.contains("ilqr-periodic+ekf"));
    let saved: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("suite/robustness.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(saved, j);
    // Seeded: the same command gives the same limits.
    assert_eq!(json(&args, dir.path())["results"], j["results"]);
}

#[test]
fn behind_the_filter_the_periodic_ilqr_walks_through_the_reports_noise() {
    // Report §3.5.1's σ on the measured state at its 0.8 m/s gait: raw, the orbit-stabilising
    // gains fall for some seed; behind the extended Kalman filter they walk 30 steps for each.
    let dir = tempfile::tempdir().unwrap();
    let walk = |seed: &str, ekf: bool| {
        let mut args = vec![
            "ilqr-walk",
            "--row",
            "robust-0.8",
            "--noise-q",
            "0.1,0.15,0.1",
            "--noise-dq",
            "3,2,1.2",
            "--noise-seed",
            seed,
            "--no-files",
            "--json",
        ];
        if ekf {
            args.extend(["--estimator", "ekf"]);
        }
        json(&args, dir.path())
    };
    let mut raw_falls = 0;
    for seed in ["1", "2", "3"] {
        let filtered = walk(seed, true);
        assert_eq!(filtered["outcome"]["kind"], "completed", "seed {seed}");
        assert_eq!(filtered["estimator"]["kind"], "ekf");
        assert_eq!(filtered["noise"]["sigma_dq"][0], 3.0);
        assert_eq!(filtered["params"]["steps"], 30);
        let v = filtered["steady"]["velocity"].as_f64().unwrap();
        assert!((v - 0.745).abs() < 0.03, "seed {seed}: {v} m/s");
        if walk(seed, false)["outcome"]["kind"] != "completed" {
            raw_falls += 1;
        }
    }
    assert!(raw_falls > 0, "the raw measurement must be the harder case");
}

#[test]
fn a_gait_planned_under_the_reports_backward_force_walks_under_it_and_the_same_unplanned_falls() {
    // presets/forced/: the limit cycle ilqr-tune found with −51 N in the planner's model.
    let dir = tempfile::tempdir().unwrap();
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../presets/forced/ilqr-robust-0.8-force-51.toml"
    );
    let walk = |plan_force: &str| {
        json(
            &[
                "ilqr-walk",
                "--params",
                file,
                "--impact",
                "hold",
                "--hip-force",
                "-51",
                "--plan-force",
                plan_force,
                "--no-files",
                "--json",
            ],
            dir.path(),
        )
    };
    let planned = walk("-51");
    assert_eq!(
        planned["outcome"]["kind"], "completed",
        "{}",
        planned["outcome"]
    );
    assert_eq!(planned["params"]["hip_force"], -51.0);
    let v = planned["steady"]["velocity"].as_f64().unwrap();
    assert!(v > 0.6, "{v} m/s");
    // The same x0, α, step and T planned without the force do not walk under it.
    let unplanned = walk("0");
    assert_ne!(unplanned["outcome"]["kind"], "completed");
}

/// `schedule-walk`: under −30 N, which robust-0.8's controller alone does not survive, the
/// filter finds the force, the schedule steps through the gaits planned under −20 and −30 N
/// in the first step and walks 30 steps; without a force it keeps robust-0.8.
#[test]
fn the_force_schedule_finds_the_force_and_walks_where_one_gait_falls() {
    let dir = tempfile::tempdir().unwrap();
    let sched = |force: &str| {
        json(
            &[
                "schedule-walk",
                "--hip-force",
                force,
                "--no-files",
                "--json",
            ],
            dir.path(),
        )
    };
    let alone = json(
        &[
            "ilqr-walk",
            "--row",
            "robust-0.8",
            "--hip-force",
            "-30",
            "--no-files",
            "--json",
        ],
        dir.path(),
    );
    assert_ne!(alone["outcome"]["kind"], "completed");
    let w = sched("-30");
    assert_eq!(w["outcome"]["kind"], "completed", "{}", w["outcome"]);
    let s = &w["schedule"];
    let f = s["force_estimate"].as_f64().unwrap();
    assert!((f + 30.0).abs() < 1.0, "estimate {f} N");
    let mean = s["force_estimate_last_step_mean"].as_f64().unwrap();
    assert!(
        (mean + 30.0).abs() < 0.6,
        "last step's mean estimate {mean} N"
    );
    let gaits = s["gaits"].as_array().unwrap();
    let planned =
        |i: &serde_json::Value| gaits[i.as_u64().unwrap() as usize]["planned_force"].clone();
    assert_eq!(planned(&s["final_gait"]), -30.0);
    let switches = s["switches"].as_array().unwrap();
    assert_eq!(switches.len(), 2, "{switches:?}");
    assert_eq!(planned(&switches[0]["to"]), -20.0);
    assert!(switches.iter().all(|x| x["step"] == 0));
    let w0 = sched("0");
    assert_eq!(w0["outcome"]["kind"], "completed");
    assert!(w0["schedule"]["switches"].as_array().unwrap().is_empty());
    assert!(w0["schedule"]["force_estimate"].as_f64().unwrap().abs() < 1.0);
}

/// In the suite, the schedule (one row, at 0.8 m/s, behind its own filter) survives a larger
/// backward force than robust-0.8's periodic controller alone, on the same plant and filter.
#[test]
fn the_suite_measures_the_schedule_beyond_its_first_gait() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "robustness",
            "--controllers",
            "scheduled,ilqr-periodic",
            "--gaits",
            "0.8",
            "--estimator",
            "ekf",
            "--steps",
            "10",
            "--seeds",
            "1",
            "--iterations",
            "4",
            "--json",
        ],
        dir.path(),
    );
    let rows = j["results"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{rows:?}");
    let row = |c: &str| rows.iter().find(|r| r["controller"] == c).unwrap();
    let (s, p) = (row("scheduled"), row("ilqr-periodic"));
    assert_eq!(s["estimator"], "ekf-force");
    assert_eq!(s["params"], "forced");
    let min = |r: &serde_json::Value| r["limits"]["hip_force_min"].as_f64().unwrap();
    assert!(min(s) < min(p) - 10.0, "{} vs {}", min(s), min(p));
}

/// `transition`: one planned first step from robust-0.8's x0 walks into the −30 N gait with
/// the force known from t = 0; the JSON holds the candidate with its plan and its walk.
#[test]
fn a_planned_first_step_enters_the_minus_30_newton_gait() {
    let dir = tempfile::tempdir().unwrap();
    let j = json(
        &[
            "transition",
            "--hip-force",
            "-30",
            "--alpha",
            "0.4",
            "--step-length",
            "0.15",
            "--horizon",
            "0.5",
            "--steps",
            "10",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(j["gait"], "ilqr-robust-0.8-force-30");
    assert_eq!(j["candidates"], 1);
    let r = &j["results"][0];
    assert_eq!(r["alpha"], 0.4);
    assert_eq!(r["plan_walks"], true, "{r}");
    assert!(r["touchdown"][1].as_f64().unwrap() > 0.0, "{r}");
    assert_eq!(r["steps_walked"], 10, "{r}");
    assert_eq!(r["outcome"]["kind"], "completed");
    assert_eq!(j["walked"], 1);
}

/// `transition --clearance-weight 0` states the weight as a number, `weight 0`.
#[test]
fn a_transition_without_its_clearance_penalty_states_weight_0() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = common::run(
        &[
            "transition",
            "--hip-force",
            "-20",
            "--alpha",
            "0.4",
            "--step-length",
            "0.15",
            "--horizon",
            "0.4",
            "--steps",
            "2",
            "--clearance-weight",
            "0",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(ok, "{err}");
    assert!(
        out.contains("in the last 30 nodes, weight 0), then walked 2 steps"),
        "{out}"
    );
}

#[test]
fn bad_input_is_named() {
    const BAD_HORIZON: &str =
        "q0 = [0, 0, 0]\ndq0 = [0, 0, 0]\nalpha = 0.3\nstep = 0.3\nhorizon = -1\n";
    let rows = [
        BadInput {
            label: "an unknown row",
            files: &[],
            args: &["ilqr-walk", "--row", "vel-9"],
            needles: &["--row", "vel-9", "vel-0.877"],
        },
        BadInput {
            label: "zero steps",
            files: &[],
            args: &["ilqr-walk", "--steps", "0"],
            needles: &["--steps"],
        },
        BadInput {
            label: "an unknown impact policy",
            files: &[],
            args: &["ilqr-walk", "--impact", "sometimes"],
            needles: &["--impact"],
        },
        BadInput {
            label: "a hip force that is no number",
            files: &[],
            args: &["ilqr-walk", "--hip-force", "nan"],
            needles: &["--hip-force"],
        },
        BadInput {
            label: "a zero in the tuning schedule",
            files: &[],
            args: &["ilqr-tune", "--schedule", "1,0"],
            needles: &["--schedule"],
        },
        BadInput {
            label: "a negative target velocity",
            files: &[],
            args: &["ilqr-tune", "--velocity", "-1"],
            needles: &["--velocity"],
        },
        BadInput {
            label: "a parameters file with a negative horizon",
            files: &[("bad.toml", BAD_HORIZON)],
            args: &["ilqr-walk", "--params", "{dir}/bad.toml"],
            needles: &["bad.toml", "horizon"],
        },
        BadInput {
            label: "a parameters file with a short q0",
            files: &[("bad.toml", "q0 = [0, 0]\n")],
            args: &["ilqr-walk", "--params", "{dir}/bad.toml"],
            needles: &["bad.toml", "q0"],
        },
        BadInput {
            label: "a missing iLQR file for the robustness pairs",
            files: &[],
            args: &["robustness", "--ilqr", "missing.toml"],
            needles: &["missing.toml"],
        },
        BadInput {
            label: "an unknown controller of the suite",
            files: &[],
            args: &["robustness", "--controllers", "standard,lqr"],
            needles: &["--controllers", "`lqr`", "ilqr-periodic"],
        },
        BadInput {
            label: "an unknown gait of the suite",
            files: &[],
            args: &["robustness", "--controllers", "mpc", "--gaits", "0.5"],
            needles: &["--gaits", "`0.5`", "0.88"],
        },
        BadInput {
            label: "an unknown mismatched plant",
            files: &[],
            args: &[
                "robustness",
                "--controllers",
                "mpc",
                "--mismatch",
                "four_link",
            ],
            needles: &["--mismatch", "four_link", "heavy_torso"],
        },
        BadInput {
            label: "--gaits without --controllers",
            files: &[],
            args: &["robustness", "--gaits", "0.88"],
            needles: &["--controllers"],
        },
        BadInput {
            label: "an unknown estimator setting of the suite",
            files: &[],
            args: &[
                "robustness",
                "--controllers",
                "standard",
                "--estimator",
                "kalman",
            ],
            needles: &["--estimator", "kalman", "none, ekf, both"],
        },
        BadInput {
            label: "the pairs' impact policy with the suite",
            files: &[],
            args: &["robustness", "--controllers", "ilqr", "--impact", "hold"],
            needles: &["--impact", "--controllers"],
        },
        BadInput {
            label: "the schedule without its 0.8 gait",
            files: &[],
            args: &[
                "robustness",
                "--controllers",
                "scheduled",
                "--gaits",
                "0.88",
            ],
            needles: &["--controllers", "0.8"],
        },
        BadInput {
            label: "a push in a fractional step",
            files: &[],
            args: &["ilqr-walk", "--push", "1", "--push-at", "2.5,0.1"],
            needles: &["--push-at"],
        },
        BadInput {
            label: "a negative terrain amplitude",
            files: &[],
            args: &["ilqr-walk", "--terrain", "-0.01"],
            needles: &["--terrain"],
        },
        BadInput {
            label: "a missing schedule file",
            files: &[],
            args: &["schedule-walk", "--schedule", "missing.toml"],
            needles: &["--schedule", "missing.toml"],
        },
        BadInput {
            label: "a schedule without a gait for 0 N",
            files: &[(
                "sched.toml",
                "[[gait]]\nparams = \"robust-0.8\"\nfrom = 5.0\n",
            )],
            args: &["schedule-walk", "--schedule", "{dir}/sched.toml"],
            needles: &["sched.toml", "0 N"],
        },
        BadInput {
            label: "a schedule with an unknown key",
            files: &[(
                "sched.toml",
                "[[gait]]\nparams = \"robust-0.8\"\nspeed = 1\n",
            )],
            args: &["schedule-walk", "--schedule", "{dir}/sched.toml"],
            needles: &["sched.toml", "speed"],
        },
        BadInput {
            label: "a schedule with an unknown impact policy",
            files: &[(
                "sched.toml",
                "[[gait]]\nparams = \"robust-0.8\"\nimpact = \"bounce\"\n",
            )],
            args: &["schedule-walk", "--schedule", "{dir}/sched.toml"],
            needles: &["sched.toml", "gait 1", "impact"],
        },
        BadInput {
            label: "a negative noise σ",
            files: &[],
            args: &["walk", "--noise-q", "0.1,-0.1,0.1"],
            needles: &["--noise-q"],
        },
        BadInput {
            label: "an unknown estimator",
            files: &[],
            args: &["ilqr-walk", "--estimator", "kalman"],
            needles: &["--estimator"],
        },
        BadInput {
            label: "a plan force that is no number",
            files: &[],
            args: &["ilqr-walk", "--plan-force", "nan"],
            needles: &["--plan-force"],
        },
        BadInput {
            label: "an infinite plan force of the MPC",
            files: &[],
            args: &["mpc-walk", "--plan-force", "inf"],
            needles: &["--plan-force"],
        },
        BadInput {
            label: "a transition α that is no number",
            files: &[],
            args: &["transition", "--alpha", "0.2,x"],
            needles: &["--alpha", "`x`"],
        },
        BadInput {
            label: "a transition horizon out of range",
            files: &[],
            args: &["transition", "--horizon", "3"],
            needles: &["--horizon", "[0.05, 2]"],
        },
        BadInput {
            label: "an unknown gait of the transition",
            files: &[],
            args: &["transition", "--gait", "fast"],
            needles: &["--gait", "`fast`", "ilqr-robust-0.8-force-51"],
        },
        BadInput {
            label: "a transition clearance below the ground's tolerance",
            files: &[],
            args: &["transition", "--clearance", "-0.02"],
            needles: &["--clearance"],
        },
        BadInput {
            label: "a transition hip force that is no number",
            files: &[],
            args: &["transition", "--hip-force", "nan"],
            needles: &["--hip-force"],
        },
        BadInput {
            label: "an unknown MPC cost",
            files: &[],
            args: &["mpc-walk", "--cost", "effort"],
            needles: &["--cost"],
        },
        BadInput {
            label: "an unknown standard controller of the pairs",
            files: &[],
            args: &["robustness", "--standard", "walk-fast"],
            needles: &["--standard", "walk-fast", "matched-0.88"],
        },
    ];
    fail_table(&rows);
}

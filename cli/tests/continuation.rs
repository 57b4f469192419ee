//! `biped continue`: a gait's family in one parameter, with its events; its files; bad input
//! named by its flag.

mod common;
use common::{fail_table, json, run, BadInput};

#[test]
fn the_hip_force_family_folds_where_the_stable_branch_turns_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let j = json(
        &[
            "continue",
            "--parameter",
            "hip_force",
            "--range",
            "0:10",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(j["down"].is_null(), "the gait is the range's lower end");
    let up = &j["up"];
    let events = up["events"].as_array().unwrap();
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["kind"], "fold");
    let b = events[0]["bracket"].as_array().unwrap();
    let (lo, hi) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
    assert!(hi - lo <= 1e-6 && (3.70..3.76).contains(&lo), "{b:?}");
    // Stable before the fold, unstable after it.
    let points = up["points"].as_array().unwrap();
    let rho = |p: &serde_json::Value| p["spectral_radius"].as_f64().unwrap();
    assert!(rho(&points[0]) < 1.0 && rho(points.last().unwrap()) > 1.0);
    let csv = std::fs::read_to_string(out.join("branch.csv")).unwrap();
    assert_eq!(csv.lines().count(), points.len() + 1, "a row per point");
    let svg = std::fs::read_to_string(out.join("branch.svg")).unwrap();
    assert!(svg.contains("spectral radius") && svg.ends_with("</svg>\n"));
    // The text names the event.
    let (ok, text, _) = run(
        &["continue", "--parameter", "hip_force", "--range", "0:10"],
        dir.path(),
    );
    assert!(ok && text.contains("event: fold"), "{text}");
}

#[test]
fn bad_input_names_the_flag() {
    fail_table(&[
        BadInput {
            label: "an unknown parameter",
            files: &[],
            args: &["continue", "--parameter", "kp9", "--range", "0:1"],
            needles: &[
                "--parameter",
                "`kp9`",
                "kp1, kp2, kd1, kd2, alpha, hip_force",
            ],
        },
        BadInput {
            label: "a range the wrong way round",
            files: &[],
            args: &["continue", "--parameter", "hip_force", "--range", "5:-5"],
            needles: &["--range", "A < B"],
        },
        BadInput {
            label: "a range without the gait's value",
            files: &[],
            args: &["continue", "--parameter", "hip_force", "--range", "1:2"],
            needles: &["--range", "hip_force = 0", "starts at the gait"],
        },
        BadInput {
            label: "a step of zero",
            files: &[],
            args: &[
                "continue",
                "--parameter",
                "hip_force",
                "--range",
                "0:1",
                "--step",
                "0",
            ],
            needles: &["--step", "1e-4 to 0.5"],
        },
        BadInput {
            label: "a gait that falls",
            files: &[],
            args: &[
                "continue",
                "--row",
                "frequency-0.7",
                "--parameter",
                "alpha",
                "--range",
                "-1:1",
            ],
            needles: &["frequency-0.7", "does not walk 10 steps"],
        },
        BadInput {
            label: "an unknown row",
            files: &[],
            args: &[
                "continue",
                "--row",
                "fast",
                "--parameter",
                "alpha",
                "--range",
                "-1:1",
            ],
            needles: &["--row", "`fast`"],
        },
    ]);
}

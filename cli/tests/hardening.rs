//! Hostile input on the walking commands, the schedule files and the written files: a push
//! that cannot act, schedule files that are too large or wrong, derived defaults a valid file
//! breaks, interrupted and failed writes.

mod common;

use common::{fail_table, json, run, BadInput};

/// The walking commands that take a push, with the flags that keep them short.
const WALKERS: [&[&str]; 4] = [
    &["walk", "--no-files"],
    &["ilqr-walk", "--no-files"],
    &["mpc-walk", "--no-files"],
    &["schedule-walk", "--no-files"],
];

fn with(cmd: &[&str], rest: &[&str]) -> Vec<String> {
    cmd.iter().chain(rest).map(|s| s.to_string()).collect()
}

#[test]
fn a_push_time_past_the_step_timeout_is_refused_before_the_walk() {
    let mut rows = Vec::new();
    for at in ["2,5", "1,2", "3,2.0", "1,1e9"] {
        for cmd in WALKERS {
            rows.push((cmd[0], at));
        }
    }
    let mut failures = Vec::new();
    let dir = tempfile::tempdir().unwrap();
    for (cmd, at) in rows {
        let args = with(
            &[cmd, "--no-files"],
            &["--steps", "3", "--push", "-3", "--push-at", at],
        );
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, out, err) = run(&args, dir.path());
        if ok || !err.contains("--push-at") || !err.contains("2 s") || !out.is_empty() {
            failures.push(format!("{args:?}: ok {ok}, stdout {out:?}, stderr {err:?}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_push_that_never_acted_is_reported_as_not_delivered() {
    let dir = tempfile::tempdir().unwrap();
    // (extra flags, push step and time, delivered?)
    let cases: [(&[&str], &str, bool); 4] = [
        // Every gait's step lasts well under 1.5 s: the walk passes the push's time by.
        (&["--steps", "2"], "2,1.5", false),
        (&["--steps", "3"], "2,0.9", false),
        // Early in the step: delivered.
        (&["--steps", "2"], "2,0.05", true),
        (&["--steps", "2"], "1,0", true),
    ];
    let mut failures = Vec::new();
    for cmd in WALKERS {
        for (extra, at, delivered) in cases {
            let args = with(cmd, extra);
            let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
            args.extend(["--push", "-0.5", "--push-at", at]);
            let (ok, text, err) = run(&args, dir.path());
            let said = text.contains("push not delivered:");
            if !ok || said == delivered {
                failures.push(format!(
                    "{args:?}: ok {ok}, text says not delivered: {said}: {err}"
                ));
                continue;
            }
            args.push("--json");
            let j = json(&args, dir.path());
            if j["push_delivered"] != serde_json::json!(delivered)
                || j["push_missed"].is_string() == delivered
            {
                failures.push(format!(
                    "{args:?}: push_delivered {}, push_missed {}",
                    j["push_delivered"], j["push_missed"]
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_walk_that_ends_before_the_push_says_so() {
    let dir = tempfile::tempdir().unwrap();
    // At rest the walker falls back in its first step, long before step 2 or 1.9 s into step 1.
    for at in ["2,0.1", "1,1.9"] {
        let args = [
            "walk",
            "--no-files",
            "--steps",
            "3",
            "--q0",
            "0,0,0",
            "--dq0",
            "0,0,0",
            "--push",
            "1",
            "--push-at",
            at,
        ];
        let j = json(&[&args[..], &["--json"]].concat(), dir.path());
        assert_eq!(j["push_delivered"], false, "{at}: {j:#}");
        let why = j["push_missed"].as_str().unwrap();
        assert!(why.contains("the walk ended"), "{at}: {why}");
    }
}

/// Every file under `dir` (relative path → bytes).
fn files_under(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                // A temporary file can be renamed between the listing and the read, while
                // the command runs: it is then not there to see.
                if let Ok(bytes) = std::fs::read(&p) {
                    files.insert(name, bytes);
                }
            }
        }
    }
    files
}

/// Commands that write files into `out` (the test's folder), small enough to run often.
const WRITERS: [&[&str]; 6] = [
    &["walk", "--steps", "3", "--out", "out"],
    &["ilqr-walk", "--steps", "3", "--out", "out"],
    &["mpc-walk", "--steps", "2", "--out", "out"],
    &["schedule-walk", "--steps", "3", "--out", "out"],
    &["integrators", "--out", "out"],
    &[
        "robustness",
        "--controllers",
        "standard",
        "--gaits",
        "0.88",
        "--estimator",
        "none",
        "--steps",
        "5",
        "--seeds",
        "1",
        "--iterations",
        "2",
        "--out",
        "out",
    ],
];

#[cfg(unix)]
#[test]
fn a_full_disk_leaves_no_partial_file_under_a_final_name() {
    use std::os::unix::process::CommandExt;
    // No file may grow beyond this: a file written in place would be cut off at exactly this
    // size under its final name.
    const LIMIT: u64 = 8000;
    let mut failures = Vec::new();
    for args in WRITERS {
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_biped"));
        cmd.current_dir(dir.path()).args(args);
        // SAFETY: only async-signal-safe calls between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                // Without this the kernel's SIGXFSZ would end the process instead of the
                // write failing with EFBIG.
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                let lim = libc::rlimit {
                    rlim_cur: LIMIT as libc::rlim_t,
                    rlim_max: LIMIT as libc::rlim_t,
                };
                if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        if out.status.code() != Some(1) || !err.contains("File too large") {
            failures.push(format!("{args:?}: {:?}: {err}", out.status));
        }
        for (name, bytes) in files_under(&dir.path().join("out")) {
            if bytes.len() as u64 >= LIMIT || name.contains(".tmp-") {
                failures.push(format!("{args:?}: {name}: {} bytes left", bytes.len()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[cfg(unix)]
#[test]
fn sigterm_leaves_no_temporary_file_and_no_partial_file() {
    use std::time::{Duration, Instant};
    // A long trajectory: writing it takes long enough to be caught at.
    let args = [
        "mpc-walk",
        "--steps",
        "6",
        "--sample-dt",
        "0.0001",
        "--out",
        "out",
        "--quiet",
    ];
    let reference = tempfile::tempdir().unwrap();
    let (ok, _, err) = run(&args, reference.path());
    assert!(ok, "{err}");
    let whole = files_under(&reference.path().join("out"));
    assert!(whole.len() > 5, "{:?}", whole.keys());
    // The signal while the k-th temporary file is there, and at moments through the run.
    let mut moments: Vec<Result<usize, Duration>> = (0..4).map(Ok).collect();
    moments.extend([50, 300, 700].map(|ms| Err(Duration::from_millis(ms))));
    let mut failures = Vec::new();
    for moment in moments {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_biped"))
            .current_dir(dir.path())
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let mut seen = std::collections::BTreeSet::new();
        loop {
            if child.try_wait().unwrap().is_some() || start.elapsed() > Duration::from_secs(60) {
                break;
            }
            let hit = match moment {
                Ok(k) => {
                    for name in files_under(&out).into_keys() {
                        if name.contains(".tmp-") {
                            seen.insert(name);
                        }
                    }
                    seen.len() > k
                }
                Err(t) => start.elapsed() >= t,
            };
            if hit {
                unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let status = child.wait().unwrap();
        for (name, bytes) in files_under(&out) {
            if name.contains(".tmp-") {
                failures.push(format!("{moment:?}: {name} left ({status:?})"));
            } else if name != "summary.json" && whole.get(&name) != Some(&bytes) {
                failures.push(format!("{moment:?}: {name} is not whole ({status:?})"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A schedule-walk of the schedule file `sched.toml` in the row's folder.
const SCHEDULE: &[&str] = &[
    "schedule-walk",
    "--schedule",
    "{dir}/sched.toml",
    "--steps",
    "2",
    "--no-files",
];

#[test]
fn a_bad_schedule_file_is_named_with_the_gait_the_key_and_the_line() {
    fail_table(&[
        BadInput {
            label: "params not a string",
            files: &[("sched.toml", "[[gait]]\nparams = 5\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "`params`", "line 2", "expected a string", "integer"],
        },
        BadInput {
            label: "impact not a string, in the second gait",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nto = -10\n\n[[gait]]\nparams = \"vel-0.877\"\nfrom = -10\nimpact = [1]\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 2", "`impact`", "line 8", "expected a string"],
        },
        BadInput {
            label: "a band end not a number",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nfrom = \"-10\"\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "`from`", "line 3", "force in N"],
        },
        BadInput {
            label: "a band end nan",
            files: &[("sched.toml", "gait = [{ params = \"robust-0.8\", to = nan }]\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "`to`", "line 1", "nan"],
        },
        BadInput {
            label: "one [gait] table",
            files: &[("sched.toml", "[gait]\nparams = \"robust-0.8\"\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "`gait`", "line 1", "[[gait]]"],
        },
        BadInput {
            label: "a gait without params",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nto = 0\n[[gait]]\nfrom = 0\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 2", "`params`", "line 4", "missing"],
        },
        BadInput {
            label: "an unknown key in a gait",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nspeed = 1\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "`speed`", "line 3", "unknown"],
        },
        BadInput {
            label: "an unknown key outside the gaits",
            files: &[("sched.toml", "name = \"x\"\n[[gait]]\nparams = \"robust-0.8\"\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "`name`", "line 1", "unknown"],
        },
        BadInput {
            label: "not TOML",
            files: &[("sched.toml", "[[gait]]\nparams = = 1\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "line 2, column"],
        },
        BadInput {
            label: "a parameters file that is not there",
            files: &[("sched.toml", "[[gait]]\nparams = \"none.toml\"\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "`params`", "line 2", "none.toml"],
        },
        BadInput {
            label: "an unknown impact policy",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nimpact = \"bounce\"\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "`impact`", "line 3", "bounce"],
        },
        BadInput {
            label: "a schedule file that is not there",
            files: &[],
            args: &["schedule-walk", "--schedule", "{dir}/none/sched.toml"],
            needles: &["none/sched.toml", "cannot read"],
        },
    ]);
}

#[test]
fn schedule_files_are_bounded_in_size_and_gaits() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sched.toml");
    let d = dir.path().display().to_string();
    let args = [
        "schedule-walk",
        "--schedule",
        &format!("{d}/sched.toml"),
        "--steps",
        "2",
        "--no-files",
    ];
    // (text, what the message names)
    let gaits = |n: usize| -> String {
        (0..n)
            .map(|i| {
                format!(
                    "[[gait]]\nparams = \"robust-0.8\"\nfrom = {i}\nto = {}\n",
                    i + 1
                )
            })
            .collect()
    };
    let cases: [(String, &[&str]); 4] = [
        (
            format!("{}# {}\n", gaits(1), "x".repeat(1 << 20)),
            &["sched.toml", "1048576 bytes"],
        ),
        (
            gaits(65),
            &["sched.toml", "`gait`", "line 1", "65 gaits", "64"],
        ),
        (gaits(2000), &["sched.toml", "2000 gaits", "64"]),
        // Within the bound: read, and refused for its second gait, the first again.
        (
            gaits(64),
            &["sched.toml", "gait 2", "line 6", "gait 1's name"],
        ),
    ];
    for (text, needles) in cases {
        std::fs::write(&file, &text).unwrap();
        let t = std::time::Instant::now();
        let (ok, _, err) = run(&args, dir.path());
        assert!(!ok, "{} bytes: succeeded", text.len());
        for n in needles {
            assert!(err.contains(n), "{} bytes: no `{n}` in {err}", text.len());
        }
        assert!(
            t.elapsed().as_secs() < 10,
            "{} bytes: {:?}",
            text.len(),
            t.elapsed()
        );
    }
}

#[test]
fn a_gait_is_given_once_and_the_bands_hold_every_force_once() {
    fail_table(&[
        BadInput {
            label: "two gaits of one name",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nto = 0\n[[gait]]\nparams = \"robust-0.8\"\nfrom = 0\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 2", "line 5", "gait 1's name `robust-0.8`"],
        },
        BadInput {
            label: "two gaits of the same parameters under two names",
            files: &[
                ("sched.toml", "[[gait]]\nparams = \"a.toml\"\nto = 0\n[[gait]]\nparams = \"b.toml\"\nfrom = 0\n"),
                ("a.toml", "q0 = [-0.3, 0.4, 0.2]\ndq0 = [0.6, -1.2, 3.8]\nalpha = 0.3\nstep = 0.3\nhorizon = 0.4\n"),
                ("b.toml", "q0 = [-0.3, 0.4, 0.2]\ndq0 = [0.6, -1.2, 3.8]\nalpha = 0.3\nstep = 0.3\nhorizon = 0.4\n"),
            ],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 2", "line 5", "gait 1 (`a`)"],
        },
        BadInput {
            label: "overlapping bands",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nto = 1\n[[gait]]\nparams = \"vel-0.877\"\nfrom = 0\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "line 4", "gait 2", "overlaps gait 1"],
        },
        BadInput {
            label: "a gap between bands",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nfrom = 0\n[[gait]]\nparams = \"vel-0.877\"\nto = -1\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "line 1", "gait 1", "[-1, 0) N"],
        },
        BadInput {
            label: "no band below",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nfrom = -5\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "[-inf, -5) N"],
        },
        BadInput {
            label: "no band above",
            files: &[("sched.toml", "[[gait]]\nparams = \"robust-0.8\"\nto = 5\n")],
            args: SCHEDULE,
            needles: &["sched.toml", "gait 1", "[5, inf) N"],
        },
    ]);
}

#[test]
fn a_schedule_file_takes_the_presets_that_row_takes() {
    let dir = tempfile::tempdir().unwrap();
    for preset in [
        "vel-0.877-cycle",
        "freq-1.7-cycle",
        "robust-0.8",
        "vel-0.877",
    ] {
        std::fs::write(
            dir.path().join("sched.toml"),
            format!("[[gait]]\nparams = \"{preset}\"\n"),
        )
        .unwrap();
        let j = json(
            &[
                "schedule-walk",
                "--schedule",
                "sched.toml",
                "--steps",
                "1",
                "--no-files",
                "--json",
            ],
            dir.path(),
        );
        assert_eq!(j["schedule"]["gaits"][0]["name"], preset, "{j:#}");
    }
}

#[test]
fn a_valid_file_runs_on_the_derived_defaults() {
    // Horizons up to the 5 s the iLQR files allow: the MPC's default horizon (T + 0.03 s)
    // stays within its 5 s limit.
    let cycle = include_str!("../../presets/ilqr-vel-0.877-cycle.toml");
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for t in ["4.99", "4.98", "5.0"] {
        let text: String = cycle
            .lines()
            .map(|l| {
                if l.starts_with("horizon") {
                    format!("horizon = {t}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        std::fs::write(dir.path().join("long.toml"), text).unwrap();
        let args = [
            "mpc-walk",
            "--params",
            "long.toml",
            "--steps",
            "1",
            "--iterations",
            "1",
            "--no-files",
        ];
        let (_, out, err) = run(&args, dir.path());
        if err.contains("--horizon")
            || err.contains("longer than 5 s")
            || !out.contains("horizon 5.000 s")
        {
            failures.push(format!("{t} s: {args:?}: {err}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_horizon_or_rate_that_cannot_run_is_refused_with_rounded_numbers() {
    fail_table(&[
        BadInput {
            label: "a horizon past 5 s",
            files: &[],
            args: &["mpc-walk", "--horizon", "5.02", "--no-files"],
            needles: &["--horizon", "5.02 s is longer than 5 s"],
        },
        BadInput {
            label: "a tick longer than the horizon",
            files: &[],
            args: &["mpc-walk", "--rate", "1", "--no-files"],
            needles: &["--rate", "1 Hz", "longer than the 0.445 s horizon"],
        },
        BadInput {
            label: "a tick longer than a short horizon",
            files: &[],
            args: &[
                "mpc-walk",
                "--rate",
                "10",
                "--horizon",
                "0.05",
                "--no-files",
            ],
            needles: &["--rate", "0.100 s", "0.050 s horizon", "20.000 Hz"],
        },
    ]);
}

//! Hostile input on the walking commands, the schedule files and the written files: a push
//! that cannot act, schedule files that are too large or wrong, derived defaults a valid file
//! breaks, interrupted and failed writes.

mod common;

use common::{json, run};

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
                files.insert(name, std::fs::read(&p).unwrap());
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

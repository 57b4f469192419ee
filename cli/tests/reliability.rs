//! The tool under hostile use: closed pipes and full disks, output paths checked before the
//! work, atomic writes, SIGTERM, flags outside their mode, messages, and a property test of
//! every numeric flag of every subcommand with hostile values (NaN, ±inf, huge, negative,
//! zero, wrong type, wrong count).
//!
//! Every run here is bounded: a process still running after its limit is killed and fails
//! the test.

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_biped");
const ILQR_PRESET: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../presets/ilqr-vel-0.877-cycle.toml"
);
const STANDARD_PRESET: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../presets/standard-matched-0.88.toml"
);

/// How long a cheap command may take (dev profile, a loaded 2-core machine).
const LIMIT: Duration = Duration::from_secs(10);

/// What a bounded run gave.
struct Run {
    /// The exit code; `None` when a signal ended the process.
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// Killed at the limit.
    timed_out: bool,
}

fn reader<R: Read + Send + 'static>(mut r: R) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = r.read_to_end(&mut bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}

/// Waits for `child` at most `limit`; kills it and returns `None` when it takes longer.
fn wait_bounded(child: &mut Child, limit: Duration) -> Option<ExitStatus> {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().expect("wait for biped") {
            return Some(status);
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Runs `biped ARGS` in `dir`, killed after `limit`.
fn run_cmd(mut cmd: Command, limit: Duration) -> Run {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("biped starts");
    let out = reader(child.stdout.take().expect("stdout"));
    let err = reader(child.stderr.take().expect("stderr"));
    let status = wait_bounded(&mut child, limit);
    Run {
        code: status.and_then(|s| s.code()),
        stdout: out.join().expect("stdout reader"),
        stderr: err.join().expect("stderr reader"),
        timed_out: status.is_none(),
    }
}

fn biped(dir: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new(BIN);
    cmd.args(args).current_dir(dir);
    cmd
}

fn run_in(dir: &Path, args: &[&str]) -> Run {
    run_cmd(biped(dir, args), LIMIT)
}

/// Runs and expects a bad-input error: exit 1 (not clap's 2, not a panic) naming `needle`.
fn fails_naming(dir: &Path, args: &[&str], needle: &str) -> String {
    failure_naming(dir, args, needle).unwrap_or_else(|e| panic!("{e}"))
}

/// The stderr of a run that fails with exit 1, no panic and `needle` in its error, else what
/// went wrong.
fn failure_naming(dir: &Path, args: &[&str], needle: &str) -> Result<String, String> {
    let r = run_in(dir, args);
    let shown = format!("biped {}", args.join(" "));
    if r.timed_out {
        return Err(format!("{shown}: still running after {LIMIT:?}"));
    }
    if r.stderr.contains("panicked") {
        return Err(format!("{shown}: {}", r.stderr));
    }
    if r.code != Some(1) {
        return Err(format!("{shown}: exit {:?}: {}", r.code, r.stderr));
    }
    if !r.stderr.contains(needle) {
        return Err(format!(
            "{shown}: the error does not name `{needle}`:\n{}",
            r.stderr
        ));
    }
    Ok(r.stderr)
}

fn succeeds(dir: &Path, args: &[&str]) -> Run {
    let r = run_in(dir, args);
    let shown = format!("biped {}", args.join(" "));
    assert!(!r.timed_out, "{shown}: still running after {LIMIT:?}");
    assert_eq!(r.code, Some(0), "{shown}: {}", r.stderr);
    r
}

#[test]
fn a_closed_pipe_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    // `biped walk --no-files --steps 5000 | head -1`: about 350 kB of table, far more than a
    // pipe holds, so the walk is still writing when the reader goes away.
    let mut child = biped(dir.path(), &["walk", "--no-files", "--steps", "5000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = reader(child.stderr.take().unwrap());
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    assert!(first.starts_with("walking Table 1 row"), "{first}");
    drop(out);
    let status = wait_bounded(&mut child, Duration::from_secs(60)).expect("the walk ends");
    let err = err.join().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert!(status.success(), "{status:?}: {err}");
    assert!(
        err.trim().is_empty(),
        "a closed pipe is not an error: {err}"
    );

    // `biped ocp | head -1` with the reader gone before the first line.
    for args in [&["ocp"][..], &["ocp", "--json"]] {
        let mut child = biped(dir.path(), args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let err = reader(child.stderr.take().unwrap());
        let status = wait_bounded(&mut child, LIMIT).expect("ocp ends");
        let err = err.join().unwrap();
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(status.success(), "{args:?}: {status:?}: {err}");
        assert!(err.trim().is_empty(), "{args:?}: {err}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[&[&str]] = &[
        &["ocp"],
        &["ocp", "--json"],
        &["walk", "--no-files", "--steps", "3"],
        &["integrators", "--out", "i", "--json"],
        // A sweep prints from the worker pool (--threads runs it on one).
        &[
            "tune",
            "--sweep",
            "velocity",
            "--range",
            "0.85:0.9:0.05",
            "--from",
            "velocity-0.9",
            "--steps",
            "2",
            "--starts",
            "1",
            "--max-evals",
            "3",
            "--threads",
            "2",
            "--out",
            "sw",
        ],
        &["--help"],
    ];
    for args in cases {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let mut cmd = biped(dir.path(), args);
        cmd.stdout(full).stderr(Stdio::piped());
        let mut child = cmd.spawn().unwrap();
        let err = reader(child.stderr.take().unwrap());
        let status = wait_bounded(&mut child, LIMIT).expect("ends");
        let err = err.join().unwrap();
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.starts_with("error: writing to stdout: ") && err.contains("No space left"),
            "{args:?}: {err}"
        );
    }
}

/// Every file under `dir` (relative path → bytes).
fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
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

#[cfg(unix)]
#[test]
fn a_failed_write_leaves_the_previous_file_whole() {
    use std::os::unix::process::CommandExt;
    let dir = tempfile::tempdir().unwrap();
    let args = ["walk", "--steps", "30", "--out", "w"];
    succeeds(dir.path(), &args);
    let before = snapshot(&dir.path().join("w"));
    let trajectory = before["trajectory.csv"].len() as u64;
    assert!(trajectory > 100_000, "{trajectory} bytes");
    // The same walk again, where no file may grow beyond half the trajectory's size: its
    // first file (the trajectory) cannot be written. A file written in place would now be
    // cut off at the limit; written atomically, it is still the good one.
    let limit = trajectory / 2;
    let mut cmd = biped(dir.path(), &args);
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            // Without this the kernel's SIGXFSZ would end the process instead of the write
            // failing with EFBIG.
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let lim = libc::rlimit {
                rlim_cur: limit as libc::rlim_t,
                rlim_max: limit as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let r = run_cmd(cmd, LIMIT);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("trajectory.csv") && r.stderr.contains("File too large"),
        "{}",
        r.stderr
    );
    let after = snapshot(&dir.path().join("w"));
    assert_eq!(
        after.keys().collect::<Vec<_>>(),
        before.keys().collect::<Vec<_>>(),
        "files added or lost (a temporary file left behind?)"
    );
    for (name, bytes) in &before {
        assert!(after[name] == *bytes, "{name} changed by the failed run");
    }
}

#[cfg(unix)]
#[test]
fn sigterm_stops_a_tune_which_still_writes_its_best() {
    // Budgets of hours: only the signal ends these runs in time.
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &[
                "tune",
                "--criterion",
                "velocity",
                "--target",
                "0.6",
                "--from",
                "velocity-0.9",
                "--steps",
                "10",
                "--starts",
                "2",
                "--max-evals",
                "1000000",
                "--continuation",
                "0",
                "--out",
                "sub/p.toml",
                "--json",
            ],
            "sub/p.toml",
            "[controller]",
        ),
        (
            &[
                "ilqr-tune",
                "--steps",
                "2",
                "--schedule",
                "1,2",
                "--iterations",
                "1000000",
                "--rounds",
                "100",
                "--no-files",
                "--save",
                "sub/i.toml",
                "--json",
            ],
            "sub/i.toml",
            "horizon",
        ),
    ];
    for (args, file, key) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut child = biped(dir.path(), args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = reader(child.stdout.take().unwrap());
        let err = reader(child.stderr.take().unwrap());
        // The output folder appears when the command has checked it, right before it
        // installs its handler and starts searching.
        let deadline = Instant::now() + LIMIT;
        while !dir.path().join("sub").exists() {
            assert!(Instant::now() < deadline, "{args:?}: no output folder");
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(500));
        assert!(
            child.try_wait().unwrap().is_none(),
            "{args:?} ended before the signal"
        );
        // SAFETY: a plain kill(2) of our own child.
        assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
        let status = wait_bounded(&mut child, Duration::from_secs(30))
            .unwrap_or_else(|| panic!("{args:?} still running after SIGTERM"));
        let (out, err) = (out.join().unwrap(), err.join().unwrap());
        assert!(status.success(), "{args:?}: {status:?}: {err}");
        let j: serde_json::Value = serde_json::from_str(&out)
            .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {out}"));
        let interrupted = j
            .get("interrupted")
            .or_else(|| j.get("search").and_then(|s| s.get("interrupted")));
        assert_eq!(interrupted, Some(&serde_json::json!(true)), "{out}");
        let text = std::fs::read_to_string(dir.path().join(file))
            .unwrap_or_else(|e| panic!("{args:?}: {file} not written: {e}"));
        assert!(text.contains(key), "{file}: {text}");
    }
}

#[cfg(unix)]
#[test]
fn an_interrupted_rerun_of_a_sweep_keeps_the_earlier_records() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = |budget: &'static str| -> Vec<&'static str> {
        vec![
            "tune",
            "--sweep",
            "velocity",
            "--range",
            "0.5:0.9:0.1",
            "--from",
            "velocity-0.9",
            "--steps",
            "4",
            "--starts",
            "1",
            "--max-evals",
            budget,
            "--out",
            "sw",
        ]
    };
    succeeds(dir.path(), &sweep("30"));
    let merge = [
        "tune",
        "--merge",
        "sw/sweep-velocity.jsonl",
        "--out",
        "m",
        "--json",
    ];
    let targets = |r: &Run| -> usize {
        let j: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        j["records"].as_array().unwrap().len()
    };
    assert_eq!(targets(&succeeds(dir.path(), &merge)), 5);
    // The same sweep again with a budget of hours, stopped by SIGTERM within its first target.
    let mut child = biped(dir.path(), &sweep("1000000"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = reader(child.stderr.take().unwrap());
    let mut out = BufReader::new(child.stdout.take().unwrap());
    // The heading comes once the handler is installed and the search starts.
    let mut heading = String::new();
    out.read_line(&mut heading).unwrap();
    assert!(heading.starts_with("sweep of steady velocity"), "{heading}");
    let out = reader(out);
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: a plain kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let status = wait_bounded(&mut child, Duration::from_secs(30)).expect("stops");
    let (out, err) = (out.join().unwrap(), err.join().unwrap());
    assert!(status.success(), "{status:?}: {err}");
    assert!(out.contains("interrupted"), "{out}");
    // Every target is still in the shard's file: the merge needs no --partial.
    assert_eq!(targets(&succeeds(dir.path(), &merge)), 5);
}

#[test]
fn flags_outside_their_mode_are_usage_errors_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let single = ["tune", "--criterion", "velocity", "--target", "0.6"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        single.iter().chain(extra).copied().collect()
    };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (with(&["--shard", "1/2"]), "--shard"),
        (with(&["--range", "0.5:0.7:0.1"]), "--range"),
        (with(&["--partial"]), "--partial"),
        (with(&["--tolerance", "0.1"]), "--tolerance"),
        (
            vec!["tune", "--sweep", "velocity", "--partial"],
            "--partial",
        ),
        (
            vec!["tune", "--sweep", "velocity", "--target", "1"],
            "--target",
        ),
        (
            vec!["tune", "--merge", "a.jsonl", "--target", "1"],
            "--target",
        ),
        (
            vec!["tune", "--merge", "a.jsonl", "--starts", "2"],
            "--starts",
        ),
        (
            vec!["tune", "--merge", "a.jsonl", "--from", "velocity-0.9"],
            "--from",
        ),
        (vec!["tune", "--merge", "a.jsonl", "--w1", "2"], "--w1"),
        (vec!["tune", "--shard", "1/2"], "--sweep"),
        (vec!["walk", "--no-files", "--skip", "3"], "--skip"),
        (
            vec!["walk", "--no-files", "--sample-dt", "0.01"],
            "--sample-dt",
        ),
        (
            vec!["walk", "--no-files", "--realtime-factor", "2"],
            "--realtime-factor",
        ),
        (vec!["ilqr-walk", "--no-files", "--skip", "3"], "--skip"),
        (vec!["impact", "--q", "0.1,0.2,0.3", "--out", "d"], "--out"),
        (
            vec!["ilqr-tune", "--velocity-weight", "2"],
            "--velocity <V>",
        ),
        (vec!["walk", "--bogus"], "--bogus"),
        (vec!["fly"], "fly"),
        (vec![], "Usage"),
    ];
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|(args, needle)| failure_naming(dir.path(), args, needle).err())
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Help and version are answers, not errors.
    for args in [
        &["--help"][..],
        &["--version"],
        &["tune", "--help"],
        &["help", "walk"],
    ] {
        let r = succeeds(dir.path(), args);
        assert!(!r.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn messages_name_the_right_flag_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let err = fails_naming(d, &["robustness", "--ilqr", "bogus"], "--ilqr");
    assert!(!err.contains("--row"), "{err}");
    let err = fails_naming(
        d,
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.6",
            "--model",
            "bogus",
        ],
        "--model",
    );
    assert_eq!(err.matches("--model").count(), 1, "{err}");
    let err = fails_naming(d, &["tune", "--merge", "missing.jsonl"], "missing.jsonl");
    assert_eq!(err.matches("(os error 2)").count(), 1, "{err}");
    let err = fails_naming(d, &["walk", "--params", "missing.toml"], "missing.toml");
    assert_eq!(err.matches("(os error 2)").count(), 1, "{err}");
    // Negative numbers to whole-number flags: the flag and the rule, not "unexpected argument".
    let mut failures = Vec::new();
    for (args, flag, rule) in [
        (
            &["robustness", "--steps", "-1"][..],
            "--steps",
            "from 1 to 10000",
        ),
        (&["ocp", "--max-iter", "-5"], "--max-iter", "from 1 to"),
        (
            &["bench", "walk", "--rounds", "-1"],
            "--rounds",
            "from 1 to",
        ),
        (&["walk", "--skip", "-2"], "--skip", "from 1 to"),
        (
            &["ilqr-tune", "--rounds", "-1"],
            "--rounds",
            "from 1 to 100",
        ),
        (
            &[
                "tune",
                "--criterion",
                "velocity",
                "--target",
                "1",
                "--starts",
                "-3",
            ],
            "--starts",
            ">= 1",
        ),
        (
            &["ilqr-tune", "--schedule", "-1"],
            "--schedule",
            "whole number",
        ),
        (
            &["tune", "--sweep", "velocity", "--shard", "-1/2"],
            "--shard",
            "K",
        ),
    ] {
        match failure_naming(d, args, flag) {
            Err(e) => failures.push(e),
            Ok(err) if !err.contains(rule) || err.contains("unexpected argument") => {
                failures.push(format!("{args:?}: does not state `{rule}`: {err}"))
            }
            Ok(_) => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // A parameters file of the other controller's kind.
    let err = fails_naming(d, &["walk", "--params", ILQR_PRESET], "--params");
    assert!(
        err.contains("iLQR") && err.contains("biped ilqr-walk --params"),
        "{err}"
    );
    let err = fails_naming(d, &["ilqr-walk", "--params", STANDARD_PRESET], "--params");
    assert!(
        err.contains("standard-controller") && err.contains("biped walk --params"),
        "{err}"
    );
    let err = fails_naming(d, &["robustness", "--ilqr", STANDARD_PRESET], "--ilqr");
    assert!(err.contains("standard-controller"), "{err}");
    let err = fails_naming(
        d,
        &[
            "tune",
            "--criterion",
            "velocity",
            "--target",
            "0.6",
            "--from",
            ILQR_PRESET,
        ],
        "--from",
    );
    assert!(err.contains("iLQR"), "{err}");
}

#[test]
fn unwritable_outputs_fail_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("blocker"), "a file, not a folder").unwrap();
    // Each of these runs for far longer than the limit when the check comes after the work.
    let long_tune = [
        "--from",
        "velocity-0.9",
        "--starts",
        "4",
        "--max-evals",
        "1000000",
    ];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            [
                &["tune", "--criterion", "velocity", "--target", "0.6"][..],
                &long_tune,
                &["--out", "blocker/p.toml"],
            ]
            .concat(),
            "--out",
        ),
        (
            [
                &["tune", "--sweep", "velocity", "--range", "0.5:0.9:0.05"][..],
                &long_tune,
                &["--out", "blocker/sw"],
            ]
            .concat(),
            "--out",
        ),
        (
            vec![
                "ilqr-tune",
                "--iterations",
                "1000000",
                "--rounds",
                "100",
                "--no-files",
                "--save",
                "blocker/i.toml",
            ],
            "--save",
        ),
        (
            vec![
                "ilqr-tune",
                "--iterations",
                "1000000",
                "--rounds",
                "100",
                "--out",
                "blocker/d",
            ],
            "--out",
        ),
        (
            vec![
                "walk",
                "--steps",
                "200000",
                "--sample-dt",
                "10",
                "--out",
                "blocker/w",
            ],
            "--out",
        ),
        (vec!["ilqr-walk", "--out", "blocker/w"], "--out"),
        (vec!["ocp", "--out", "blocker/o"], "--out"),
        (vec!["integrators", "--out", "blocker/i"], "--out"),
        (vec!["impact", "--sweep", "--out", "blocker/i"], "--out"),
        (
            [
                &["tune", "--criterion", "velocity", "--target", "0.6"][..],
                &long_tune,
                &["--out", "."],
            ]
            .concat(),
            "is a folder",
        ),
    ];
    let mut failures = Vec::new();
    for (args, needle) in &cases {
        match failure_naming(d, args, needle) {
            Err(e) => failures.push(e),
            Ok(err) if !(err.contains("blocker") || needle == &"is a folder") => {
                failures.push(format!("biped {}: names no blocker: {err}", args.join(" ")))
            }
            Ok(_) => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn more_shards_than_targets_merge_and_an_empty_shard_truncates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 2 targets in 3 shards: shard 1 has none.
    let shard = |k: &'static str| -> Vec<&'static str> {
        vec![
            "tune",
            "--sweep",
            "velocity",
            "--range",
            "0.85:0.9:0.05",
            "--from",
            "velocity-0.9",
            "--steps",
            "2",
            "--starts",
            "1",
            "--max-evals",
            "3",
            "--shard",
            k,
            "--out",
            "sh",
            "--json",
        ]
    };
    let first = d.join("sh/sweep-velocity.shard-1-of-3.jsonl");
    std::fs::create_dir_all(first.parent().unwrap()).unwrap();
    std::fs::write(&first, "an earlier file\n").unwrap();
    let r = succeeds(d, &shard("1/3"));
    let j: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(j["targets"], 0, "{}", r.stdout);
    assert_eq!(
        std::fs::read_to_string(&first).unwrap(),
        "an earlier file\n"
    );
    std::fs::remove_file(&first).unwrap();
    for k in ["1/3", "2/3", "3/3"] {
        succeeds(d, &shard(k));
    }
    assert_eq!(std::fs::read_to_string(&first).unwrap(), "");
    let files: Vec<String> = (1..=3)
        .map(|k| format!("sh/sweep-velocity.shard-{k}-of-3.jsonl"))
        .collect();
    let files: Vec<&str> = files.iter().map(String::as_str).collect();
    for partial in [true, false] {
        let mut args = vec!["tune", "--merge"];
        args.extend(&files);
        args.extend(["--out", "merged", "--json"]);
        if partial {
            args.push("--partial");
        }
        let r = succeeds(d, &args);
        let j: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        let targets: Vec<f64> = j["records"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["target"].as_f64().unwrap())
            .collect();
        assert_eq!(targets, vec![0.85, 0.9], "{}", r.stdout);
    }
    std::fs::write(d.join("blocker"), "").unwrap();
    let mut args = vec!["tune", "--merge"];
    args.extend(&files);
    args.extend(["--out", "blocker/m"]);
    fails_naming(d, &args, "--out");
}

// --- The property test of the numeric flags. ---

/// What a flag takes.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// One number.
    Number,
    /// N comma-separated numbers.
    Vector(usize),
    /// Comma-separated whole numbers (`--schedule`).
    List,
    /// `A:B:STEP`.
    Range,
    /// `K/N`.
    Shard,
}

/// A flag and the cheap command it is tried on (the flag's own value there is replaced).
#[derive(Debug)]
struct Flag {
    flag: &'static str,
    kind: Kind,
    base: &'static [&'static str],
}

const EVAL: &[&str] = &["eval", "--q", "0.1,0.2,0.3", "--dq", "0,0,0", "--u", "0,0"];
const IMPACT: &[&str] = &["impact"];
const OCP: &[&str] = &["ocp", "--max-iter", "2"];
const WALK: &[&str] = &["walk", "--no-files", "--steps", "2"];
const WALK_PUSH: &[&str] = &["walk", "--no-files", "--steps", "2", "--push", "1"];
const WALK_RK4: &[&str] = &["walk", "--no-files", "--steps", "2", "--integrator", "rk4"];
const WALK_FILES: &[&str] = &["walk", "--steps", "2", "--out", "o"];
const ILQR_WALK: &[&str] = &["ilqr-walk", "--no-files", "--steps", "1"];
const ILQR_WALK_RK4: &[&str] = &[
    "ilqr-walk",
    "--no-files",
    "--steps",
    "1",
    "--integrator",
    "rk4",
];
const ILQR_WALK_FILES: &[&str] = &["ilqr-walk", "--steps", "1", "--out", "o"];
const ILQR_TUNE: &[&str] = &[
    "ilqr-tune",
    "--no-files",
    "--steps",
    "1",
    "--schedule",
    "1",
    "--iterations",
    "1",
    "--rounds",
    "1",
];
const ILQR_TUNE_V: &[&str] = &[
    "ilqr-tune",
    "--no-files",
    "--steps",
    "1",
    "--schedule",
    "1",
    "--iterations",
    "1",
    "--rounds",
    "1",
    "--velocity",
    "0.8",
];
const ROBUSTNESS: &[&str] = &[
    "robustness",
    "--steps",
    "1",
    "--seeds",
    "1",
    "--iterations",
    "1",
];
const CYCLE: &[&str] = &[
    "cycle",
    "--newton-iterations",
    "1",
    "--basin-iterations",
    "0",
];
const TUNE: &[&str] = &[
    "tune",
    "--criterion",
    "velocity",
    "--target",
    "0.9",
    "--from",
    "velocity-0.9",
    "--steps",
    "2",
    "--starts",
    "1",
    "--max-evals",
    "2",
    "--continuation",
    "0",
    "--out",
    "t.toml",
];
const SWEEP: &[&str] = &[
    "tune",
    "--sweep",
    "velocity",
    "--range",
    "0.9",
    "--from",
    "velocity-0.9",
    "--steps",
    "2",
    "--starts",
    "1",
    "--max-evals",
    "2",
    "--out",
    "sw",
];

const fn flag(flag: &'static str, kind: Kind, base: &'static [&'static str]) -> Flag {
    Flag { flag, kind, base }
}

const MPC_WALK: &[&str] = &["mpc-walk", "--no-files", "--steps", "1"];
const SCHEDULE_WALK: &[&str] = &["schedule-walk", "--no-files", "--steps", "1"];
const TRANSITION: &[&str] = &[
    "transition",
    "--alpha",
    "0.2",
    "--step-length",
    "0.3",
    "--horizon",
    "0.4",
    "--steps",
    "1",
    "--iterations",
    "2",
];

/// Every numeric flag of every subcommand.
const FLAGS: &[Flag] = &[
    flag("--q", Kind::Vector(3), EVAL),
    flag("--dq", Kind::Vector(3), EVAL),
    flag("--u", Kind::Vector(2), EVAL),
    flag("--q", Kind::Vector(3), IMPACT),
    flag("--dq", Kind::Vector(3), IMPACT),
    flag(
        "--rounds",
        Kind::Number,
        &["bench", "dynamics", "--rounds", "1"],
    ),
    flag(
        "--repeats",
        Kind::Number,
        &["bench", "ocp", "--repeats", "1"],
    ),
    flag(
        "--rounds",
        Kind::Number,
        &["bench", "walk", "--rounds", "1"],
    ),
    flag("--q0", Kind::Vector(3), OCP),
    flag("--dq0", Kind::Vector(3), OCP),
    flag("--alpha", Kind::Number, OCP),
    flag("--step", Kind::Number, OCP),
    flag("--horizon", Kind::Number, OCP),
    flag("--dt", Kind::Number, OCP),
    flag("--max-iter", Kind::Number, OCP),
    flag("--steps", Kind::Number, WALK),
    flag("--q0", Kind::Vector(3), WALK),
    flag("--dq0", Kind::Vector(3), WALK),
    flag("--rtol", Kind::Number, WALK),
    flag("--atol", Kind::Number, WALK),
    flag("--hip-force", Kind::Number, WALK),
    flag("--push", Kind::Number, WALK),
    flag("--push-at", Kind::Vector(2), WALK_PUSH),
    flag("--terrain", Kind::Number, WALK),
    flag("--noise-dq", Kind::Vector(3), WALK),
    flag("--dt", Kind::Number, WALK_RK4),
    flag("--sample-dt", Kind::Number, WALK_FILES),
    flag("--realtime-factor", Kind::Number, WALK_FILES),
    flag("--skip", Kind::Number, WALK_FILES),
    flag("--steps", Kind::Number, ILQR_WALK),
    flag("--hip-force", Kind::Number, ILQR_WALK),
    flag("--rtol", Kind::Number, ILQR_WALK),
    flag("--atol", Kind::Number, ILQR_WALK),
    flag("--dt", Kind::Number, ILQR_WALK_RK4),
    flag("--sample-dt", Kind::Number, ILQR_WALK_FILES),
    flag("--realtime-factor", Kind::Number, ILQR_WALK_FILES),
    flag("--skip", Kind::Number, ILQR_WALK_FILES),
    flag("--schedule", Kind::List, ILQR_TUNE),
    flag("--iterations", Kind::Number, ILQR_TUNE),
    flag("--rounds", Kind::Number, ILQR_TUNE),
    flag("--steps", Kind::Number, ILQR_TUNE),
    flag("--velocity", Kind::Number, ILQR_TUNE),
    flag("--velocity-weight", Kind::Number, ILQR_TUNE_V),
    flag("--stability-weight", Kind::Number, ILQR_TUNE),
    flag("--cot-weight", Kind::Number, ILQR_TUNE),
    flag("--steps", Kind::Number, ROBUSTNESS),
    flag("--seeds", Kind::Number, ROBUSTNESS),
    flag("--iterations", Kind::Number, ROBUSTNESS),
    flag("--warmup", Kind::Number, CYCLE),
    flag("--newton-iterations", Kind::Number, CYCLE),
    flag("--basin-iterations", Kind::Number, CYCLE),
    flag("--basin-random", Kind::Number, CYCLE),
    flag("--basin-steps", Kind::Number, CYCLE),
    flag("--seed", Kind::Number, CYCLE),
    flag("--rtol", Kind::Number, CYCLE),
    flag("--atol", Kind::Number, CYCLE),
    flag("--target", Kind::Number, TUNE),
    flag("--starts", Kind::Number, TUNE),
    flag("--steps", Kind::Number, TUNE),
    flag("--seed", Kind::Number, TUNE),
    flag("--max-evals", Kind::Number, TUNE),
    flag("--w1", Kind::Number, TUNE),
    flag("--w2", Kind::Number, TUNE),
    flag("--cycle-weight", Kind::Number, TUNE),
    flag("--continuation", Kind::Number, TUNE),
    flag("--threads", Kind::Number, TUNE),
    flag("--range", Kind::Range, SWEEP),
    flag("--shard", Kind::Shard, SWEEP),
    flag("--tolerance", Kind::Number, SWEEP),
    flag("--gains", Kind::Vector(5), WALK),
    flag("--x-start", Kind::Vector(6), WALK),
    flag("--hip-force-ramp", Kind::Number, WALK),
    flag("--noise-q", Kind::Vector(3), WALK),
    flag("--plan-force", Kind::Number, ILQR_WALK),
    flag("--x-start", Kind::Vector(6), ILQR_WALK),
    flag("--push", Kind::Number, ILQR_WALK),
    flag("--steps", Kind::Number, MPC_WALK),
    flag("--horizon", Kind::Number, MPC_WALK),
    flag("--rate", Kind::Number, MPC_WALK),
    flag("--iterations", Kind::Number, MPC_WALK),
    flag("--time-budget", Kind::Number, MPC_WALK),
    flag("--plan-force", Kind::Number, MPC_WALK),
    flag("--substeps", Kind::Number, MPC_WALK),
    flag("--x-start", Kind::Vector(6), MPC_WALK),
    flag("--hip-force", Kind::Number, MPC_WALK),
    flag("--terrain", Kind::Number, MPC_WALK),
    flag("--steps", Kind::Number, SCHEDULE_WALK),
    flag("--dwell", Kind::Number, SCHEDULE_WALK),
    flag("--band-sigmas", Kind::Number, SCHEDULE_WALK),
    flag("--x-start", Kind::Vector(6), SCHEDULE_WALK),
    flag("--hip-force", Kind::Number, SCHEDULE_WALK),
    flag("--noise-dq", Kind::Vector(3), SCHEDULE_WALK),
    flag("--hip-force", Kind::Number, TRANSITION),
    flag("--x-start", Kind::Vector(6), TRANSITION),
    flag("--alpha", Kind::List, TRANSITION),
    flag("--step-length", Kind::List, TRANSITION),
    flag("--horizon", Kind::List, TRANSITION),
    flag("--clearance", Kind::Number, TRANSITION),
    flag("--clearance-weight", Kind::Number, TRANSITION),
    flag("--iterations", Kind::Number, TRANSITION),
    flag("--steps", Kind::Number, TRANSITION),
    flag("--show", Kind::Number, TRANSITION),
];

/// A numeric key of a file, in the text of a file the command reads as `f.toml`.
#[derive(Debug)]
struct FileKey {
    key: &'static str,
    kind: Kind,
    /// The file's text with the key set to a value.
    file: fn(&str, &str) -> String,
    args: &'static [&'static str],
}

/// An iLQR parameters file (vel-0.877-cycle's values, rounded) with `key` set to `value`.
fn ilqr_file(key: &str, value: &str) -> String {
    let mut keys = vec![
        ("q0", "[-0.347, 0.402, 0.376]"),
        ("dq0", "[0.714, -1.606, 5.751]"),
        ("alpha", "0.379"),
        ("step", "0.365"),
        ("horizon", "0.415"),
    ];
    match keys.iter_mut().find(|(k, _)| *k == key) {
        Some(kv) => kv.1 = value,
        None => keys.push((key, value)),
    }
    keys.iter().map(|(k, v)| format!("{k} = {v}\n")).collect()
}

/// A schedule file of one gait with `key` set to `value`.
fn schedule_file(key: &str, value: &str) -> String {
    format!("[[gait]]\nparams = \"robust-0.8\"\n{key} = {value}\n")
}

const ILQR_FILE_WALK: &[&str] = &[
    "ilqr-walk",
    "--params",
    "f.toml",
    "--steps",
    "1",
    "--no-files",
];
const SCHEDULE_FILE_WALK: &[&str] = &[
    "schedule-walk",
    "--schedule",
    "f.toml",
    "--steps",
    "1",
    "--no-files",
];

const fn key(
    key: &'static str,
    kind: Kind,
    file: fn(&str, &str) -> String,
    args: &'static [&'static str],
) -> FileKey {
    FileKey {
        key,
        kind,
        file,
        args,
    }
}

/// Every numeric key of the iLQR and the schedule files.
const FILE_KEYS: &[FileKey] = &[
    key("q0", Kind::Vector(3), ilqr_file, ILQR_FILE_WALK),
    key("dq0", Kind::Vector(3), ilqr_file, ILQR_FILE_WALK),
    key("alpha", Kind::Number, ilqr_file, ILQR_FILE_WALK),
    key("step", Kind::Number, ilqr_file, ILQR_FILE_WALK),
    key("horizon", Kind::Number, ilqr_file, ILQR_FILE_WALK),
    key("hip_force", Kind::Number, ilqr_file, ILQR_FILE_WALK),
    key("steps", Kind::Number, ilqr_file, ILQR_FILE_WALK),
    key("from", Kind::Number, schedule_file, SCHEDULE_FILE_WALK),
    key("to", Kind::Number, schedule_file, SCHEDULE_FILE_WALK),
];

/// Runs `k`'s command on its file with `value` (a TOML array for a vector): no panic, exit
/// 0 or 1 within the limit, and exit 1 names the file and the key or the line.
fn check_key(k: &FileKey, value: &str) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let value = match k.kind {
        Kind::Vector(_) => format!("[{value}]"),
        _ => value.to_string(),
    };
    let text = (k.file)(k.key, &value);
    std::fs::write(dir.path().join("f.toml"), &text).unwrap();
    let r = run_in(dir.path(), k.args);
    let shown = format!("{} with {text:?}", k.args.join(" "));
    prop_assert!(!r.timed_out, "{}: still running after {:?}", shown, LIMIT);
    prop_assert!(
        !r.stderr.contains("panicked"),
        "{}: panicked:\n{}",
        shown,
        r.stderr
    );
    prop_assert!(
        matches!(r.code, Some(0) | Some(1)),
        "{}: exit {:?}:\n{}",
        shown,
        r.code,
        r.stderr
    );
    if r.code == Some(1) {
        prop_assert!(
            r.stderr.contains("f.toml")
                && (r.stderr.contains(&format!("`{}", k.key)) || r.stderr.contains("line")),
            "{}: the error does not name the file and the key or the line:\n{}",
            shown,
            r.stderr
        );
    }
    Ok(())
}

#[test]
fn every_numeric_file_key_takes_a_hostile_value() {
    for (i, k) in FILE_KEYS.iter().enumerate() {
        let v = fixed(k.kind, ROUND_ROBIN[(i + 3) % ROUND_ROBIN.len()]);
        if let Err(e) = check_key(k, &v) {
            panic!("{e}");
        }
    }
}

/// The command line of `f` with `value`.
fn command_line(f: &Flag, value: &str) -> Vec<String> {
    let mut args = Vec::new();
    let mut it = f.base.iter();
    while let Some(a) = it.next() {
        if *a == f.flag {
            it.next();
        } else {
            args.push(a.to_string());
        }
    }
    args.push(f.flag.to_string());
    args.push(value.to_string());
    args
}

/// Runs `f` with `value`: no panic, exit 0 or 1 within the limit, and exit 1 names the flag.
fn check(f: &Flag, value: &str) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let args = command_line(f, value);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = run_in(dir.path(), &args);
    let shown = format!("biped {}", args.join(" "));
    prop_assert!(!r.timed_out, "{}: still running after {:?}", shown, LIMIT);
    prop_assert!(
        !r.stderr.contains("panicked"),
        "{}: panicked:\n{}",
        shown,
        r.stderr
    );
    prop_assert!(
        matches!(r.code, Some(0) | Some(1)),
        "{}: exit {:?}:\n{}",
        shown,
        r.code,
        r.stderr
    );
    if r.code == Some(1) {
        prop_assert!(
            r.stderr.contains(f.flag),
            "{}: the error does not name {}:\n{}",
            shown,
            f.flag,
            r.stderr
        );
    }
    Ok(())
}

/// Hostile single values: NaN, ±inf, huge, tiny, negative, zero, wrong type, wrong count.
fn hostile() -> impl Strategy<Value = String> {
    let specials: Vec<&'static str> = vec![
        "NaN",
        "nan",
        "-NaN",
        "inf",
        "+inf",
        "-inf",
        "infinity",
        "-Infinity",
        "1e309",
        "-1e309",
        // Tiny.
        "1e-300",
        "5e-324",
        "0",
        "-0",
        "0.0",
        "0e0",
        "",
        " ",
        "1.5.2",
        "0x10",
        "1_000",
        "true",
        "--json",
        "½",
    ];
    prop_oneof![
        prop::sample::select(specials).prop_map(String::from),
        // Huge: beyond every limit and every integer type.
        (20i32..=300, any::<bool>(), 1u8..=9)
            .prop_map(|(e, neg, m)| format!("{}{m}e{e}", if neg { "-" } else { "" })),
        (1u64..).prop_map(|k| (u128::from(u64::MAX) + u128::from(k)).to_string()),
        // Negative.
        (1i64..).prop_map(|k| format!("-{k}")),
        (1e-6f64..1e6).prop_map(|x| format!("-{x}")),
        // Wrong type.
        "[a-zA-Z_][a-zA-Z0-9_.]{0,7}",
        // Wrong count.
        prop::collection::vec(-2.0f64..2.0, 2..5).prop_map(|v| v
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")),
    ]
}

fn join(parts: Vec<String>, sep: &str) -> String {
    parts.join(sep)
}

/// A hostile value for a flag of `kind`.
fn value(kind: Kind) -> BoxedStrategy<String> {
    match kind {
        Kind::Number => hostile().boxed(),
        Kind::Vector(n) => {
            // The wrong count of ordinary numbers, or the right count with a hostile one.
            let element = prop_oneof![(-1.0f64..1.0).prop_map(|x| x.to_string()), hostile()];
            prop_oneof![
                prop::collection::vec((-1.0f64..1.0).prop_map(|x| x.to_string()), 0..=n + 2)
                    .prop_filter("a wrong count", move |v| v.len() != n)
                    .prop_map(|v| join(v, ",")),
                (prop::collection::vec(element, n), 0..n, hostile()).prop_map(|(mut v, i, h)| {
                    v[i] = h;
                    join(v, ",")
                }),
            ]
            .boxed()
        }
        Kind::List => (prop::collection::vec("[12]", 0..3), hostile(), 0usize..3)
            .prop_map(|(mut v, h, i)| {
                let i = i.min(v.len());
                v.insert(i, h);
                join(v, ",")
            })
            .boxed(),
        Kind::Range => {
            let ordinary = ["0.8", "0.9", "0.05"];
            prop_oneof![
                (0usize..3, hostile()).prop_map(move |(i, h)| {
                    let mut v: Vec<String> = ordinary.iter().map(|s| s.to_string()).collect();
                    v[i] = h;
                    join(v, ":")
                }),
                prop::sample::select(vec!["0.8:0.9", "0.8:0.9:0.05:0.1", ":", "::", "0.8::0.05"])
                    .prop_map(String::from),
            ]
            .boxed()
        }
        Kind::Shard => prop_oneof![
            (hostile(), prop::sample::select(vec!["1", "2"])).prop_map(|(k, n)| format!("{k}/{n}")),
            (prop::sample::select(vec!["1", "2"]), hostile()).prop_map(|(k, n)| format!("{k}/{n}")),
            prop::sample::select(vec!["1", "1/2/3", "/", "0/0", "3/2", "1/1000001"])
                .prop_map(String::from),
        ]
        .boxed(),
    }
}

/// One value of each class, handed out round-robin so that every flag gets a hostile value on
/// every run of the suite.
const ROUND_ROBIN: &[&str] = &[
    "NaN", "-inf", "1e300", "-1", "0", "abc", "1,2", "inf", "-7.5", "",
];

fn fixed(kind: Kind, v: &str) -> String {
    match kind {
        Kind::Number | Kind::List => v.to_string(),
        Kind::Vector(n) => {
            let mut parts = vec!["0.1".to_string(); n];
            parts[0] = v.to_string();
            parts.join(",")
        }
        Kind::Range => format!("{v}:0.9:0.05"),
        Kind::Shard => format!("{v}/2"),
    }
}

#[test]
fn every_numeric_flag_takes_a_hostile_value() {
    for (i, f) in FLAGS.iter().enumerate() {
        let v = fixed(f.kind, ROUND_ROBIN[i % ROUND_ROBIN.len()]);
        if let Err(e) = check(f, &v) {
            panic!("{e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 40,
        max_shrink_iters: 16,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn numeric_file_keys_take_generated_hostile_values(
        (i, v) in (0..FILE_KEYS.len()).prop_flat_map(|i| (Just(i), value(FILE_KEYS[i].kind)))
    ) {
        check_key(&FILE_KEYS[i], &v)?;
    }

    #[test]
    fn numeric_flags_take_generated_hostile_values(
        (i, v) in (0..FLAGS.len()).prop_flat_map(|i| (Just(i), value(FLAGS[i].kind)))
    ) {
        check(&FLAGS[i], &v)?;
    }
}

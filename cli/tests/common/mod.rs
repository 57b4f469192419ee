//! Helpers shared by the CLI tests: run `biped` in a folder, expect failures with messages.

#![allow(dead_code)]

use assert_cmd::Command;

pub fn biped() -> Command {
    Command::cargo_bin("biped").expect("binary")
}

/// Run and return (exit success, stdout, stderr).
pub fn run(args: &[&str], dir: &std::path::Path) -> (bool, String, String) {
    let out = biped().current_dir(dir).args(args).output().expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A table of bad inputs, each run in a fresh temporary folder holding its `files` (name,
/// text; `{dir}` in an argument is that folder): every row must fail naming each of its
/// needles. All rows run; the failing ones are reported together, one line each with the
/// row's label.
pub fn fail_table(rows: &[BadInput]) {
    let mut failures = Vec::new();
    for row in rows {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in row.files {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let d = dir.path().display().to_string();
        let args: Vec<String> = row.args.iter().map(|a| a.replace("{dir}", &d)).collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, _, err) = run(&args, dir.path());
        if ok {
            failures.push(format!("{}: {args:?} succeeded", row.label));
            continue;
        }
        let missing: Vec<&str> = row
            .needles
            .iter()
            .copied()
            .filter(|n| !err.contains(n))
            .collect();
        if !missing.is_empty() {
            failures.push(format!(
                "{}: {args:?}: stderr does not mention {missing:?}: {}",
                row.label,
                err.trim()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} rows:\n{}",
        failures.len(),
        rows.len(),
        failures.join("\n")
    );
}

/// A row of [`fail_table`].
pub struct BadInput {
    /// What the row tries.
    pub label: &'static str,
    /// Files written into the row's folder first.
    pub files: &'static [(&'static str, &'static str)],
    /// The command line (`{dir}`: the row's folder).
    pub args: &'static [&'static str],
    /// What stderr must mention.
    pub needles: &'static [&'static str],
}

/// Run in a fresh temporary folder and expect failure with every needle in stderr.
pub fn fails_with(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (ok, _, err) = run(args, dir.path());
    assert!(!ok, "{args:?} should fail");
    for n in needles {
        assert!(
            err.contains(n),
            "{args:?}: stderr does not mention `{n}`:\n{err}"
        );
    }
}

/// Run in `dir`, expect success, parse stdout as JSON.
pub fn json(args: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let (ok, out, err) = run(args, dir);
    assert!(ok, "{args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}):\n{out}"))
}

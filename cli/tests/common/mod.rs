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

//! `biped report`: bad output folders fail at once, naming the flag, before any work.
//! (The page itself is checked by the unit tests of `cmd::report` and, in a browser, by
//! `.ci/browser-test`.)

mod common;
use common::{fails_with, run};

#[test]
fn an_unwritable_out_fails_naming_the_flag_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("file"), "x").unwrap();
    let (ok, out, err) = run(&["report", "--quick", "--out", "file"], dir.path());
    assert!(!ok, "a file as --out should fail");
    assert!(err.contains("--out"), "{err}");
    assert!(out.is_empty(), "{out}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("file")).unwrap(),
        "x"
    );
    fails_with(&["report", "--quick", "--bogus"], &["--bogus"]);
}

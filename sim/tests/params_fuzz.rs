//! Fuzz-style test of the standard controller's parameters-file parser: random bytes and
//! mutations of valid files — the `params.toml` that `biped walk` writes (`tests/data/`,
//! written by the tool) and the presets under `presets/` — seeded, the same cases every
//! run. No input panics; an accepted file walks (the walker accepts its steps and
//! integrator) and writes back to itself; a refused one is an error naming the file and the
//! line or the key.

use std::path::Path;

use biped_sim::params::text_of;
use biped_sim::{ParamsError, WalkConfig, WalkParams};
use test_support::fuzz::{mutation_cases, names_line_or_key, random_cases, show};

/// Standard controllers' files, as the tool writes them.
const VALID: [&str; 4] = [
    include_str!("data/walk-velocity-0.9.toml"),
    include_str!("data/walk-frequency-3.7-rk4.toml"),
    include_str!("../../presets/standard-matched-0.88.toml"),
    include_str!("../../presets/standard-matched-0.63.toml"),
];

/// An iLQR file: the other kind, which this parser must refuse (with a line or a key).
const OTHER_KIND: &str = include_str!("../../presets/ilqr-vel-0.877-cycle.toml");

const KEYS: [&str; 17] = [
    "name",
    "description",
    "model",
    "q0",
    "dq0",
    "steps",
    "kind",
    "kp1",
    "kp2",
    "kd1",
    "kd2",
    "alpha",
    "dt",
    "rtol",
    "atol",
    "controller.kp1",
    "integrator",
];

const PATH: &str = "fuzzed-params.toml";

/// Parses `bytes` and checks the result: `Ok(accepted)`, or what is wrong.
fn check(case: &str, bytes: &[u8]) -> Result<bool, String> {
    let fail = |what: String| format!("{case}: {what}\ninput: \"{}\"", show(bytes));
    let path = Path::new(PATH);
    match text_of(bytes.to_vec(), path).and_then(|t| WalkParams::from_toml(&t, path)) {
        Ok(p) => {
            // What a file may hold, the walker accepts: the same bounds.
            let mut cfg = WalkConfig::default();
            if let Some(n) = p.steps {
                cfg.steps = n;
            }
            if let Some(i) = p.integrator {
                cfg.integrator = i;
            }
            if let Err(e) = cfg.validate() {
                return Err(fail(format!("accepted, but the walker refuses it: {e}")));
            }
            if !p.x0().iter().all(|v| v.is_finite()) {
                return Err(fail("accepted a non-finite initial state".into()));
            }
            match WalkParams::from_toml(&p.to_toml(), path) {
                Ok(q) if q == p => Ok(true),
                other => Err(fail(format!("does not write back to itself: {other:?}"))),
            }
        }
        Err(e) => {
            let s = e.to_string();
            if !s.contains(PATH) {
                return Err(fail(format!("error does not name the file: {s}")));
            }
            let named = match &e {
                ParamsError::Invalid { key, .. } => {
                    !key.is_empty() && s.contains(&format!("key `{key}`"))
                }
                _ => names_line_or_key(&s),
            };
            if !named {
                return Err(fail(format!("error names neither a line nor a key: {s}")));
            }
            Ok(false)
        }
    }
}

#[test]
fn the_valid_files_parse_and_the_checks_can_fail() {
    for text in VALID {
        assert_eq!(check("valid", text.as_bytes()), Ok(true));
    }
    assert_eq!(check("other kind", OTHER_KIND.as_bytes()), Ok(false));
    let e = WalkParams::from_toml(
        &VALID[0].replace("steps = 30", "steps = 1000001"),
        Path::new(PATH),
    )
    .unwrap_err();
    assert!(e.to_string().contains("key `steps`"), "{e}");
    let mut bytes = VALID[0].as_bytes().to_vec();
    bytes.insert(0, 0xc3);
    let e = text_of(bytes, Path::new(PATH)).unwrap_err();
    assert!(e.to_string().contains("line 1: not UTF-8"), "{e}");
}

#[test]
fn random_bytes_are_refused_with_a_line_or_a_key() {
    random_cases(0x7061_7261_6d01, 5000, 300, &check);
}

#[test]
fn mutated_files_are_parsed_or_refused_with_a_line_or_a_key() {
    let seeds: Vec<&str> = VALID.iter().copied().chain([OTHER_KIND]).collect();
    let n = 12_000;
    let accepted = mutation_cases(0x7061_7261_6d02, n, &seeds, &KEYS, &check);
    assert!(
        accepted > 0 && accepted < n / 2,
        "{accepted} of {n} accepted"
    );
}

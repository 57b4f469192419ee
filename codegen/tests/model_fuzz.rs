//! Fuzz-style test of the model-file parser: random bytes and mutations of the model files
//! under `model/` (seeded, the same cases every run). No input panics; an accepted one has
//! the domain the generator relies on; a refused one is an error that names the file and the
//! line or the key.

use std::path::Path;

use biped_codegen::{ModelError, ModelParams};
use test_support::fuzz::{mutation_cases, names_line_or_key, random_cases, show};

const MODELS: [&str; 2] = [
    include_str!("../../model/three_link.toml"),
    include_str!("../../model/heavy_torso.toml"),
];

const KEYS: [&str; 8] = [
    "description",
    "gravity",
    "stance_leg",
    "swing_leg",
    "torso",
    "masses",
    "lengths",
    "masses.torso",
];

const PATH: &str = "model/fuzzed.toml";

/// Parses `bytes` and checks the result; `Err` describes what is wrong with it.
fn check(case: &str, bytes: &[u8]) -> Result<bool, String> {
    let fail = |what: String| format!("{case}: {what}\ninput: \"{}\"", show(bytes));
    match ModelParams::from_toml_bytes("fuzzed", bytes, Path::new(PATH)) {
        Ok(m) => {
            let positive = m.m.iter().chain(&m.l).all(|v| v.is_finite() && *v > 0.0);
            if !(positive && m.g.is_finite() && m.g >= 0.0) {
                return Err(fail(format!("accepted out-of-domain values: {m}")));
            }
            Ok(true)
        }
        Err(e) => {
            let s = e.to_string();
            if !s.starts_with(PATH) {
                return Err(fail(format!("error does not name the file: {s}")));
            }
            let named = match &e {
                ModelError::Invalid { key, .. } => !key.is_empty() && s.contains(key.as_str()),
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
fn the_model_files_parse() {
    for text in MODELS {
        assert_eq!(check("valid", text.as_bytes()), Ok(true));
    }
    // The checks can fail: a non-positive mass is refused with its key, bytes that are not
    // UTF-8 with their line.
    let bad = MODELS[0].replace("torso = 17.0", "torso = -17.0");
    let e = ModelParams::from_toml_str("t", &bad, Path::new(PATH)).unwrap_err();
    assert!(e.to_string().contains("key `masses.torso`"), "{e}");
    let mut bytes = MODELS[0].as_bytes().to_vec();
    let third_line = bytes
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(1)
        .unwrap()
        .0;
    bytes.insert(third_line + 3, 0xff);
    let e = ModelParams::from_toml_bytes("t", &bytes, Path::new(PATH)).unwrap_err();
    assert!(e.to_string().contains("line 3: not UTF-8"), "{e}");
}

#[test]
fn random_bytes_are_refused_with_a_line_or_a_key() {
    random_cases(0x6d6f_6465_6c01, 5000, 200, &check);
}

#[test]
fn mutated_model_files_are_parsed_or_refused_with_a_line_or_a_key() {
    let n = 10_000;
    let accepted = mutation_cases(0x6d6f_6465_6c02, n, &MODELS, &KEYS, &check);
    // The mutations exercise both paths: some leave a valid file (a comment edited, a
    // harmless value), most break it.
    assert!(
        accepted > 0 && accepted < n / 2,
        "{accepted} of {n} accepted"
    );
}

#[test]
fn oversized_files_are_refused_before_they_are_read_whole() {
    // /dev/zero never ends: it is refused after the first MiB, not read until memory runs out.
    let zero = Path::new("/dev/zero");
    if zero.exists() {
        let e = ModelParams::from_file(zero).unwrap_err();
        assert!(
            matches!(e, ModelError::Io { .. }) && e.to_string().contains("larger than 1048576"),
            "{e}"
        );
    }
    let dir = std::env::temp_dir().join(format!("biped-model-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A valid model padded with a comment to just under and just over the limit.
    let pad = |n: usize| format!("{}#{}\n", MODELS[0], "x".repeat(n));
    let limit = biped_codegen::model::MAX_MODEL_FILE_BYTES as usize;
    let fits = dir.join("fits.toml");
    std::fs::write(&fits, pad(limit - MODELS[0].len() - 2)).unwrap();
    assert_eq!(std::fs::metadata(&fits).unwrap().len() as usize, limit);
    assert!(ModelParams::from_file(&fits).is_ok());
    let over = dir.join("over.toml");
    std::fs::write(&over, pad(limit - MODELS[0].len() - 1)).unwrap();
    let e = ModelParams::from_file(&over).unwrap_err();
    assert!(e.to_string().contains("over.toml"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

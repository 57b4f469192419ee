//! Fuzz-style test of the iLQR parameters-file parser: random bytes and mutations of valid
//! files — the limit-cycle presets under `presets/` and a file as `ilqr-tune --save`
//! writes it — seeded, the same cases every run. No input panics; an accepted file has the
//! domain the controller needs and writes back to itself; a refused one is an error naming the
//! file and the line or the key.

use std::path::Path;

use biped_control::limits::{MAX_HORIZON, MAX_STEPS, MIN_HORIZON};
use biped_control::walking::{IlqrParams, ImpactPolicy, PlanInterpolation};
use biped_sim::params::text_of;
use biped_sim::ParamsError;
use test_support::fuzz::{mutation_cases, names_line_or_key, random_cases, show};

const PRESETS: [&str; 2] = [
    include_str!("../../presets/ilqr-vel-0.877-cycle.toml"),
    include_str!("../../presets/ilqr-freq-1.7-cycle.toml"),
];

/// A standard controller's file: the other kind, which this parser must refuse.
const OTHER_KIND: &str = include_str!("../../presets/standard-matched-0.88.toml");

const KEYS: [&str; 12] = [
    "name",
    "description",
    "q0",
    "dq0",
    "alpha",
    "step",
    "horizon",
    "steps",
    "impact",
    "interpolation",
    "kind",
    "controller",
];

const PATH: &str = "fuzzed-ilqr.toml";

/// A Table 2 row with every optional key, as `biped ilqr-tune --save` writes it.
fn saved() -> String {
    let mut p = IlqrParams::row("vel-0.877").unwrap();
    p.name = Some("tuned".into());
    p.description = Some("a limit-cycle search".into());
    p.steps = Some(30);
    p.impact = Some(ImpactPolicy::Replan);
    p.interpolation = Some(PlanInterpolation::Zoh);
    p.to_toml()
}

/// Parses `bytes` and checks the result: `Ok(accepted)`, or what is wrong.
fn check(case: &str, bytes: &[u8]) -> Result<bool, String> {
    let fail = |what: String| format!("{case}: {what}\ninput: \"{}\"", show(bytes));
    let path = Path::new(PATH);
    match text_of(bytes.to_vec(), path).and_then(|t| IlqrParams::from_toml(&t, path)) {
        Ok(p) => {
            let finite = p.phi().iter().all(|v| v.is_finite());
            let horizon = (MIN_HORIZON..=MAX_HORIZON).contains(&p.horizon);
            let steps = p.steps.is_none_or(|n| (1..=MAX_STEPS).contains(&n));
            if !(finite && horizon && steps) {
                return Err(fail(format!("accepted out-of-domain values: {p:?}")));
            }
            // The optimal-control problem of an accepted file is valid (its size bounded).
            if let Err(e) = p.ocp().validate() {
                return Err(fail(format!("accepted, but its problem is refused: {e}")));
            }
            match IlqrParams::from_toml(&p.to_toml(), path) {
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
    for text in PRESETS.iter().copied().chain([saved().as_str()]) {
        assert_eq!(check("valid", text.as_bytes()), Ok(true), "{text}");
    }
    assert_eq!(check("other kind", OTHER_KIND.as_bytes()), Ok(false));
    // The bounds of `--steps` hold for the file's `steps` too.
    for (steps, ok) in [("1000000", true), ("1000001", false), ("0", false)] {
        let text = PRESETS[0].replace("steps = 30", &format!("steps = {steps}"));
        let r = IlqrParams::from_toml(&text, Path::new(PATH));
        assert_eq!(r.is_ok(), ok, "steps = {steps}: {r:?}");
        if let Err(e) = r {
            assert!(e.to_string().contains("key `steps`"), "{e}");
        }
    }
    let big = PRESETS[0].replace("steps = 30", "steps = 9223372036854775807");
    let e = IlqrParams::from_toml(&big, Path::new(PATH)).unwrap_err();
    assert!(e.to_string().contains("more than the 1000000 steps"), "{e}");
}

#[test]
fn random_bytes_are_refused_with_a_line_or_a_key() {
    random_cases(0x0069_6c71_7201, 5000, 300, &check);
}

#[test]
fn mutated_files_are_parsed_or_refused_with_a_line_or_a_key() {
    let saved = saved();
    let seeds = [PRESETS[0], PRESETS[1], saved.as_str(), OTHER_KIND];
    let n = 12_000;
    let accepted = mutation_cases(0x0069_6c71_7202, n, &seeds, &KEYS, &check);
    assert!(
        accepted > 0 && accepted < n / 2,
        "{accepted} of {n} accepted"
    );
}

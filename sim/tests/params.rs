//! Parameters files: round trip, and errors that name the file and the key.

use std::path::Path;

use biped_sim::params::{row_names, DEFAULT_ROW};
use biped_sim::{row, ControllerParams, Integrator, ParamsError, WalkParams, TABLE_1};

fn parse(text: &str) -> Result<WalkParams, ParamsError> {
    WalkParams::from_toml(text, Path::new("my-params.toml"))
}

const GOOD: &str = r#"
q0 = [-0.371, 0.382, 0.129]
dq0 = [0.607, -1.162, 3.857]

[controller]
kind = "standard"
kp1 = 352.0
kp2 = 179.0
kd1 = 80.0
kd2 = 4.65
alpha = 0.194
"#;

#[test]
fn minimal_file_parses() {
    let p = parse(GOOD).unwrap();
    assert_eq!(
        p,
        WalkParams::new(
            p.q0,
            p.dq0,
            ControllerParams::standard([352.0, 179.0, 80.0, 4.65, 0.194])
        )
    );
    assert_eq!(p.x0()[5], 3.857);
    assert_eq!(p.steps, None);
}

#[test]
fn round_trip_through_a_file() {
    let dir = std::env::temp_dir().join(format!("biped-sim-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for r in &TABLE_1 {
        let mut p = r.params();
        p.steps = Some(12);
        p.integrator = Some(Integrator::Rk4 { dt: 5e-4 });
        p.model = Some("three_link".into());
        let path = dir.join(format!("{}.toml", r.name));
        p.write(&path).unwrap();
        assert_eq!(WalkParams::read(&path).unwrap(), p, "{}", r.name);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn presets() {
    assert_eq!(row_names().len(), 6);
    assert!(row(DEFAULT_ROW).is_some());
    assert!(row("velocity-1.5").is_none());
    // Table 1's order (k1P, k2P, k1D, k2D, α).
    let g = row("velocity-0.9")
        .unwrap()
        .params()
        .controller
        .standard_gains();
    assert_eq!(
        (g.kp1, g.kp2, g.kd1, g.kd2, g.alpha),
        (352.0, 179.0, 80.0, 4.65, 0.194)
    );
}

fn err(text: &str) -> String {
    let e = parse(text).unwrap_err().to_string();
    assert!(
        e.contains("my-params.toml"),
        "error does not name the file: {e}"
    );
    e
}

#[test]
fn errors_name_the_file_and_the_key() {
    // Unknown key.
    let e = err(&GOOD.replace("alpha = 0.194", "alpha = 0.194\nbeta = 1.0"));
    assert!(e.contains("beta"), "{e}");
    let e = err(&format!("speed = 3\n{GOOD}"));
    assert!(e.contains("speed"), "{e}");
    // Missing key.
    let e = err(&GOOD.replace("kd2 = 4.65\n", ""));
    assert!(e.contains("kd2"), "{e}");
    let e = err(&GOOD.replace("dq0 = [0.607, -1.162, 3.857]\n", ""));
    assert!(e.contains("dq0"), "{e}");
    // Wrong type, wrong length.
    let e = err(&GOOD.replace("kp1 = 352.0", "kp1 = \"fast\""));
    assert!(e.contains("kp1"), "{e}");
    let e = err(&GOOD.replace("[-0.371, 0.382, 0.129]", "[-0.371, 0.382]"));
    assert!(e.contains("q0"), "{e}");
    // Unknown controller kind.
    let e = err(&GOOD.replace("kind = \"standard\"", "kind = \"magic\""));
    assert!(e.contains("magic"), "{e}");
    // Not TOML.
    err("q0 = [1, 2");
    // Non-finite values.
    let e = err(&GOOD.replace("kp2 = 179.0", "kp2 = nan"));
    assert!(e.contains("controller.kp2"), "{e}");
    let e = err(&GOOD.replace("[-0.371, 0.382, 0.129]", "[-0.371, inf, 0.129]"));
    assert!(e.contains("q0[1]"), "{e}");
    let e = err(&GOOD.replace("3.857]", "-inf]"));
    assert!(e.contains("dq0[2]"), "{e}");
    // steps ≥ 1.
    let e = err(&format!("steps = 0\n{GOOD}"));
    assert!(e.contains("steps"), "{e}");
    let e = err(&format!("steps = -4\n{GOOD}"));
    assert!(e.contains("steps"), "{e}");
    // dt > 0, rtol > 0.
    let e = err(&format!("{GOOD}\n[integrator]\nkind = \"rk4\"\ndt = 0.0\n"));
    assert!(e.contains("integrator.dt"), "{e}");
    let e = err(&format!(
        "{GOOD}\n[integrator]\nkind = \"euler\"\ndt = -0.001\n"
    ));
    assert!(e.contains("integrator.dt"), "{e}");
    let e = err(&format!(
        "{GOOD}\n[integrator]\nkind = \"dopri\"\nrtol = 0.0\natol = 1e-10\n"
    ));
    assert!(e.contains("integrator.rtol"), "{e}");
    let e = err(&format!(
        "{GOOD}\n[integrator]\nkind = \"rk4\"\ndt = 0.001\nrtol = 1e-8\n"
    ));
    assert!(e.contains("rtol"), "{e}");
}

#[test]
fn missing_file_names_the_path() {
    let e = WalkParams::read(Path::new("/nonexistent/walk.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/walk.toml"), "{e}");
}

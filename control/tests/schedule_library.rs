//! The gait libraries of the force schedule: the built-in one tiles the force axis, and a bad
//! schedule file is named with the flag, the gait and the key.

use biped_control::schedule::library::{Library, LibraryError, FORCED};

#[test]
fn the_built_in_library_tiles_the_force_axis_from_zero_down() {
    let lib = Library::load(FORCED, "--schedule").unwrap();
    assert_eq!(lib.label, "forced");
    let g = &lib.gaits;
    assert_eq!(g.len(), 5);
    assert_eq!(lib.start, 0);
    let (lo, hi) = g[0].band;
    assert!(lo <= 0.0 && 0.0 < hi && hi.is_infinite(), "{lo} {hi}");
    assert!(g[g.len() - 1].band.0.is_infinite());
    // Each band ends where the next one starts, towards larger backward forces, and the plans'
    // forces fall in the same order.
    for w in g.windows(2) {
        assert_eq!(w[1].band.1, w[0].band.0, "{} / {}", w[0].name, w[1].name);
        assert!(w[1].params.hip_force < w[0].params.hip_force);
    }
    assert_eq!(g[0].params.hip_force, 0.0);
    assert_eq!(g[g.len() - 1].params.hip_force, -51.0);
    // Every gait builds, for both controllers.
    assert_eq!(lib.build(false).unwrap().len(), 5);
    assert_eq!(lib.build(true).unwrap().len(), 5);
}

#[test]
fn a_bad_schedule_file_is_named_with_the_gait_and_key() {
    let dir = std::env::temp_dir().join(format!("biped-schedule-library-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let missing = dir.join("none.toml").display().to_string();
    let e = Library::load(&missing, "--schedule").unwrap_err();
    assert!(matches!(e, LibraryError::Read { .. }));
    assert!(e
        .message("--schedule")
        .starts_with(&format!("--schedule: cannot read {missing}: ")));
    let f = write(
        "impact.toml",
        "[[gait]]\nparams = \"robust-0.8\"\nimpact = \"sideways\"\n",
    );
    let m = Library::load(&f, "--schedule")
        .unwrap_err()
        .message("--schedule");
    assert!(
        m.starts_with(&format!("--schedule {f}: gait 1: impact: ")),
        "{m}"
    );
    let f = write("file.toml", "[[gait]]\nparams = \"nope.toml\"\n");
    let m = Library::load(&f, "--schedule")
        .unwrap_err()
        .message("--schedule");
    assert!(
        m.starts_with(&format!("--schedule {f}: gait 1: params: cannot read")),
        "{m}"
    );
    let f = write(
        "zero.toml",
        "[[gait]]\nparams = \"robust-0.8\"\nto = -5.0\n",
    );
    let m = Library::load(&f, "--schedule")
        .unwrap_err()
        .message("--schedule");
    assert_eq!(
        m,
        format!("--schedule {f}: no gait's band holds 0 N, the force the estimate starts from")
    );
    let f = write("empty.toml", "gait = []\n");
    let m = Library::load(&f, "--schedule")
        .unwrap_err()
        .message("--schedule");
    assert_eq!(m, format!("--schedule {f}: no [[gait]]"));
    std::fs::remove_dir_all(&dir).unwrap();
}

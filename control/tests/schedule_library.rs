//! The gait libraries of the force schedule: the built-in one tiles the force axis, and a bad
//! schedule file is named with the file, the gait and the key.

use biped_control::schedule::library::{GaitPlayer, Library, LibraryError, FORCED};

#[test]
fn the_built_in_library_tiles_the_force_axis_from_zero_down() {
    let lib = Library::load(FORCED).unwrap();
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
    assert_eq!(lib.build(GaitPlayer::Ilqr).unwrap().len(), 5);
    assert_eq!(lib.build(GaitPlayer::Mpc).unwrap().len(), 5);
}

#[test]
fn a_bad_schedule_file_is_named_with_the_gait_and_key() {
    let dir = std::env::temp_dir().join(format!("biped-schedule-library-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("none.toml").display().to_string();
    let e = Library::load(&missing).unwrap_err();
    assert!(matches!(e, LibraryError::Read { .. }), "{e:?}");
    assert!(
        e.chain().starts_with(&format!("cannot read {missing}: ")),
        "{}",
        e.chain()
    );
    // (file, text, what the message starts with after the file's name, whole message?)
    let cases: [(&str, &str, &str, bool); 4] = [
        (
            "impact.toml",
            "[[gait]]\nparams = \"robust-0.8\"\nimpact = \"sideways\"\n",
            ": gait 1, key `impact` (line 3): `sideways` is not an impact policy (periodic, hold, replan)",
            true,
        ),
        (
            "file.toml",
            "[[gait]]\nparams = \"nope.toml\"\n",
            ": gait 1, key `params` (line 2): cannot read",
            false,
        ),
        (
            "zero.toml",
            "[[gait]]\nparams = \"robust-0.8\"\nto = -5.0\n",
            " (line 1): no gait's band holds 0 N, the force the estimate starts from",
            true,
        ),
        ("empty.toml", "gait = []\n", ": no [[gait]]", true),
    ];
    let mut failures = Vec::new();
    for (name, text, expected, whole) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let expected = format!("{}{expected}", p.display());
        match Library::load(&p.display().to_string()) {
            Ok(_) => failures.push(format!("{name}: loaded")),
            Err(e) => {
                let m = e.chain();
                let ok = if whole {
                    m == expected
                } else {
                    m.starts_with(&expected)
                };
                if !ok {
                    failures.push(format!("{name}: `{m}`, expected `{expected}`"));
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

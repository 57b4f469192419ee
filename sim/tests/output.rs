//! Output files of a walk: CSV columns, plots, animation timing.

use biped_dynamics::DefaultModel as M;
use biped_sim::output::csv::{STEPS_HEADER, TRAJECTORY_HEADER};
use biped_sim::output::{animate, write_all, AnimationOptions, OutputError};
use biped_sim::{row, walk, Integrator, WalkConfig};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("biped-sim-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn writes_every_file() {
    let p = row("frequency-3.7").unwrap().params();
    let cfg = WalkConfig {
        steps: 6,
        output_period: Some(0.005),
        ..WalkConfig::default()
    };
    let w = walk::<M, _>(cfg, &p.x0(), &mut p.controller.build()).unwrap();
    let dir = tmp("all");
    let opt = AnimationOptions {
        title: "test".into(),
        realtime_factor: 0.5,
        skip: 2,
    };
    let written = write_all::<M>(&w, &dir, &opt).unwrap();
    let names: Vec<String> = written
        .files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for f in [
        "trajectory.csv",
        "steps.csv",
        "angles.svg",
        "velocities.svg",
        "phase_portraits.svg",
        "torques.svg",
        "energy.svg",
        "hip_velocity.svg",
        "steps.svg",
        "gait.svg",
        "animation.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
        assert!(
            std::fs::metadata(dir.join(f)).unwrap().len() > 200,
            "{f} is empty"
        );
    }
    // CSV: header and one row per sample / step, all numbers.
    let traj = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = traj.lines();
    assert_eq!(lines.next(), Some(TRAJECTORY_HEADER));
    let cols = TRAJECTORY_HEADER.split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), w.samples.len());
    for r in &rows {
        let vals: Vec<f64> = r.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(vals.len(), cols);
        assert!(vals.iter().all(|v| v.is_finite()));
    }
    let steps = std::fs::read_to_string(dir.join("steps.csv")).unwrap();
    assert_eq!(steps.lines().next(), Some(STEPS_HEADER));
    assert_eq!(steps.lines().count(), 7);

    // Animation: duration = simulated time / real-time factor; keyTimes match the values.
    let anim = std::fs::read_to_string(dir.join("animation.svg")).unwrap();
    let dur = format!("dur=\"{:.4}s\"", w.t_end / 0.5);
    assert!(anim.contains(&dur), "{dur} not in the animation");
    let frames = w.samples.len().div_ceil(2) + usize::from((w.samples.len() - 1) % 2 != 0);
    let first = anim.find("<animate attributeName=\"x1\"").unwrap();
    let tag = &anim[first..first + anim[first..].find("/>").unwrap()];
    let values = tag
        .split("values=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let times = tag
        .split("keyTimes=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(values.split(';').count(), frames);
    assert_eq!(times.split(';').count(), frames);
    let kt: Vec<f64> = times.split(';').map(|v| v.parse().unwrap()).collect();
    assert_eq!(kt[0], 0.0);
    assert_eq!(*kt.last().unwrap(), 1.0);
    assert!(kt.windows(2).all(|p| p[1] >= p[0]));
    assert!(anim.matches("step ").count() >= 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_walk_without_samples_cannot_be_drawn() {
    let p = row("velocity-0.9").unwrap().params();
    let cfg = WalkConfig {
        steps: 2,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        ..WalkConfig::default()
    };
    let w = walk::<M, _>(cfg, &p.x0(), &mut p.controller.build()).unwrap();
    let dir = tmp("none");
    let e = write_all::<M>(&w, &dir, &AnimationOptions::default()).unwrap_err();
    assert!(matches!(e, OutputError::NoSamples { .. }), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fall_is_drawn_too() {
    let p = row("step-length-0.4").unwrap().params();
    let cfg = WalkConfig {
        output_period: Some(0.002),
        ..WalkConfig::default()
    };
    let w = walk::<M, _>(cfg, &p.x0(), &mut p.controller.build()).unwrap();
    assert!(!w.outcome.is_completed());
    let dir = tmp("fall");
    write_all::<M>(&w, &dir, &AnimationOptions::default()).unwrap();
    animate::write_snapshot::<M>(&w, 10, &dir.join("snap.svg"), "snapshot").unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

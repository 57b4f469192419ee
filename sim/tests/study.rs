//! Tests of the report §2.5 integrator study (`biped_sim::study`).

use std::path::PathBuf;

use biped_sim::study::{
    integrator_study, write_phase_portraits, StudyError, StudyMethod, STEP_SIZES,
};

fn tmp_dir(name: &str) -> PathBuf {
    let dir =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn study_metrics_follow_the_report() {
    let rep = integrator_study(None).unwrap();
    assert_eq!(rep.rows.len(), 8);
    assert!(rep.svg_files.is_empty());
    let row = |m, dt| rep.row(m, dt).unwrap();
    for dt in STEP_SIZES {
        for m in StudyMethod::ALL {
            let r = row(m, dt);
            assert_eq!(r.samples, (10.0 / dt).round() as usize + 1, "{m:?} {dt}");
            assert!(r.mse.is_finite() && r.mse >= 0.0);
            assert!((r.mse - (r.mse_q + r.mse_v)).abs() <= 1e-15 * r.mse.max(1e-300));
        }
    }
    // §2.5.1: explicit Euler spirals outwards (energy ×(1 + dt²)^n: +170 % at dt = 0.1).
    let ee = row(StudyMethod::ExplicitEuler, 0.1);
    assert!(
        (ee.energy_drift - (1.01f64.powi(100) - 1.0)).abs() < 1e-9,
        "{}",
        ee.energy_drift
    );
    assert!(row(StudyMethod::ExplicitEuler, 0.002).energy_drift > 0.0);
    // §2.5.2: semi-implicit Euler keeps the energy within ~dt/2.
    for dt in STEP_SIZES {
        assert!(row(StudyMethod::SemiImplicitEuler, dt).energy_drift.abs() <= dt / (2.0 - dt));
    }
    // §2.5.3: RK4 is far more accurate than semi-implicit Euler at dt = 0.1.
    assert!(row(StudyMethod::Rk4, 0.1).mse < 1e-6 * row(StudyMethod::SemiImplicitEuler, 0.1).mse);
    // §2.5.4: the adaptive method's accuracy does not depend on the output density.
    let (a, b) = (
        row(StudyMethod::Dopri5, 0.1),
        row(StudyMethod::Dopri5, 0.002),
    );
    assert_eq!((a.n_steps, a.n_rhs), (b.n_steps, b.n_rhs));
    assert!(
        a.mse < 1e-9 && b.mse < 1e-9 && (a.mse / b.mse - 1.0).abs() < 0.5,
        "{} {}",
        a.mse,
        b.mse
    );
    // Error shrinks with dt for every fixed-step method.
    for m in [
        StudyMethod::ExplicitEuler,
        StudyMethod::SemiImplicitEuler,
        StudyMethod::Rk4,
    ] {
        assert!(row(m, 0.002).mse < row(m, 0.1).mse);
    }
    let table = rep.to_string();
    assert!(
        table.contains("semi-implicit Euler") && table.contains("Dormand-Prince"),
        "{table}"
    );
    let json = serde_json::to_value(&rep).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 8);
    assert_eq!(json["rows"][0]["method"], "ExplicitEuler");
}

#[test]
fn phase_portraits_are_written() {
    let dir = tmp_dir("phase");
    let rep = integrator_study(Some(&dir)).unwrap();
    assert_eq!(rep.svg_files.len(), 8);
    for p in &rep.svg_files {
        let svg = std::fs::read_to_string(p).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("</svg>"),
            "{}",
            p.display()
        );
        assert!(
            svg.contains("exact") && svg.len() > 5_000,
            "{}",
            p.display()
        );
    }
    assert!(dir.join("phase_semi_implicit_euler_dt0.1.svg").exists());
    let files = write_phase_portraits(&dir.join("again")).unwrap();
    assert_eq!(files.len(), 8);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unwritable_output_is_a_typed_error() {
    // The "directory" is an existing file.
    let dir = tmp_dir("notadir");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("plain-file");
    std::fs::write(&file, "x").unwrap();
    match integrator_study(Some(&file)) {
        Err(e @ StudyError::CreateDir { .. }) => {
            assert!(e.to_string().contains("plain-file"), "{e}");
        }
        other => panic!("expected CreateDir error, got {other:?}"),
    }
    let err = write_phase_portraits(&file.join("sub")).unwrap_err();
    assert!(err.to_string().contains("plain-file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

//! `biped integrators`: the integrator study of report §2.5 on the undamped oscillator
//! ([`biped_sim::study`]): every method at every step, and their phase portraits.

use crate::error::AppError;
use crate::field::Field;
use biped_sim::study::{integrator_study, StudyReport};
use std::path::Path;

/// The integrator study. It has no settings: the report's oscillator, methods and steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntegratorsRequest;

impl IntegratorsRequest {
    /// The request's fields: none (where the portraits go is the front end's output).
    pub const FIELDS: &'static [Field] = &[];

    /// Runs the study, writing the phase portraits into `portraits` when given.
    pub fn run(&self, portraits: Option<&Path>) -> Result<StudyReport, AppError> {
        integrator_study(portraits).map_err(AppError::Study)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_sim::study::StudyMethod;

    #[test]
    fn the_symplectic_method_keeps_the_energy_and_the_explicit_one_gains_it() {
        let r = IntegratorsRequest.run(None).unwrap();
        assert!(r.svg_files.is_empty());
        // At every step, explicit Euler spirals outwards (its energy grows) and semi-implicit
        // Euler's energy error is smaller: the symplectic method's is bounded.
        for explicit in r
            .rows
            .iter()
            .filter(|row| row.method == StudyMethod::ExplicitEuler)
        {
            let semi = r
                .row(StudyMethod::SemiImplicitEuler, explicit.dt)
                .expect("both methods at every step");
            assert!(explicit.energy_drift > 0.0, "{explicit:?}");
            assert!(
                semi.energy_drift.abs() < explicit.energy_drift,
                "dt {}: {} vs {}",
                explicit.dt,
                semi.energy_drift,
                explicit.energy_drift
            );
        }
    }

    #[test]
    fn an_unwritable_folder_is_named() {
        let dir =
            std::env::temp_dir().join(format!("biped-app-integrators-{}", std::process::id()));
        std::fs::write(&dir, "a file, not a folder").unwrap();
        let e = IntegratorsRequest.run(Some(&dir.join("sub"))).unwrap_err();
        std::fs::remove_file(&dir).unwrap();
        let m = e.to_string();
        assert!(m.contains(&dir.display().to_string()), "{m}");
    }
}

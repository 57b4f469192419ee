//! `biped continue`: the family of a standard-controller gait in one parameter (a gain, α or
//! the hip force), by pseudo-arclength continuation of its fixed point, with the folds,
//! period doublings and Neimark–Sacker points it crosses ([`biped_control::continuation`]).

use crate::error::{AppError, RequestError};
use crate::field::Field;
use crate::gait_design::{settle, SEED_STEPS};
use crate::walk::{table_1_row, Source};
use biped_control::continuation::{continue_branch, Branch, ContinuationSettings, Parameter};
use biped_control::tune::newton::analysis_config;
use biped_dynamics::DefaultModel as M;
use serde::Serialize;

/// The family of a gait.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContinueRequest {
    /// The gait [default: Table 1's `velocity-0.9`].
    pub source: Option<Source>,
    /// The parameter: `kp1`, `kp2`, `kd1`, `kd2`, `alpha` or `hip_force`.
    pub parameter: Option<String>,
    /// The range `(a, b)` the branch is followed over; it must hold the gait's own value.
    pub range: Option<(f64, f64)>,
    /// The first arclength step, in units of the range [default: 0.02].
    pub step: Option<f64>,
}

/// The family: its branch from the gait towards each end of the range.
#[derive(Debug, Clone, Serialize)]
pub struct ContinueReport {
    /// The gait's label.
    pub gait: String,
    /// The parameter.
    pub parameter: &'static str,
    /// Its value at the gait.
    pub start: f64,
    /// The range.
    pub range: [f64; 2],
    /// The branch from the start towards the range's lower end, then towards its upper end
    /// (each `None` where the start is that end).
    pub down: Option<Branch>,
    /// See `down`.
    pub up: Option<Branch>,
}

/// The range `A:B` of a front end's text.
pub fn parse_range(text: &str) -> Result<(f64, f64), RequestError> {
    let bad = || {
        RequestError::new(
            Field::Range,
            format!("`{text}` is not a range A:B of two finite numbers with A < B"),
        )
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

impl ContinueRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Row,
        Field::Params,
        Field::Parameter,
        Field::Range,
        Field::Step,
    ];

    /// Checks the fields, walks the gait to its cycle and continues it both ways.
    pub fn run(&self) -> Result<ContinueReport, AppError> {
        let names = || {
            Parameter::ALL
                .iter()
                .map(|p| p.0)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let name = self.parameter.as_deref().ok_or_else(|| {
            RequestError::new(Field::Parameter, format!("is required: one of {}", names()))
        })?;
        let parameter = Parameter::from_name(name).ok_or_else(|| {
            RequestError::new(
                Field::Parameter,
                format!("`{name}` is not a parameter ({})", names()),
            )
        })?;
        let (a, b) = self.range.ok_or_else(|| {
            RequestError::new(
                Field::Range,
                "is required: A:B, the values the branch spans",
            )
        })?;
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(RequestError::new(
                Field::Range,
                format!("must be two finite numbers A < B, got {a}:{b}"),
            )
            .into());
        }
        let step = self.step.unwrap_or(0.02);
        if !(step.is_finite() && (1e-4..=0.5).contains(&step)) {
            return Err(RequestError::new(
                Field::Step,
                format!("must be an arclength step from 1e-4 to 0.5 (in units of the range), got {step}"),
            )
            .into());
        }
        let (params, label) = match &self.source {
            Some(Source::File(path)) => (
                biped_control::files::read_standard(path).map_err(|error| {
                    AppError::ParamsFile {
                        field: Field::Params,
                        command: "biped continue --params",
                        error,
                    }
                })?,
                crate::walk::stem(path),
            ),
            Some(Source::Given(p, label)) => ((**p).clone(), label.clone()),
            Some(Source::Row(n)) => (table_1_row(n)?.params(), n.clone()),
            None => (
                table_1_row(biped_sim::params::DEFAULT_ROW)?.params(),
                biped_sim::params::DEFAULT_ROW.to_string(),
            ),
        };
        let start = parameter.value(&params.controller.standard_gains().to_table(), 0.0);
        if !(a..=b).contains(&start) {
            return Err(RequestError::new(
                Field::Range,
                format!(
                    "must hold the gait's own {} = {start} (the branch starts at the gait), got {a}:{b}",
                    parameter.name()
                ),
            )
            .into());
        }
        let seed = settle::<M>(&params, 0.0)
            .map_err(|failure| AppError::Unfit {
                field: Field::Row,
                message: format!(
                "{label} does not walk {SEED_STEPS} steps ({failure}): a family starts at a gait"
            ),
            })?
            .0;
        let settings = ContinuationSettings {
            step,
            ..ContinuationSettings::default()
        };
        let branch = |to: f64| -> Result<Option<Branch>, AppError> {
            if to == start {
                return Ok(None);
            }
            continue_branch::<M>(&seed, analysis_config(0.0), parameter, to, &settings)
                .map(Some)
                .map_err(|error| AppError::Branch {
                    gait: label.clone(),
                    error,
                })
        };
        Ok(ContinueReport {
            gait: label.clone(),
            parameter: parameter.name(),
            start,
            range: [a, b],
            down: branch(a)?,
            up: branch(b)?,
        })
    }
}

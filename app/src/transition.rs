//! `biped transition`: whether a gait planned under a hip force can be walked into from another
//! state, with the force known from t = 0: a grid of first steps, each solved with the gait's
//! step over a two-step hybrid horizon with a swing-foot clearance penalty, then walked on the
//! hybrid simulator ([`biped_control::transition`]).

use crate::error::{AppError, RequestError};
use crate::field::Field;
use crate::walk::{start_state, steps};
use biped_control::schedule::library::{GaitPlayer, GaitSpec, Library, FORCED};
use biped_control::transition::{
    check_force, search, target_gait, FollowUp, TransitionError, TransitionField, TransitionReport,
    TransitionSettings,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::State;
use serde::Serialize;
use std::time::Instant;

/// A transition search.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionRequest {
    /// The gait library the target gait and the start come from: `forced` (built in) or a
    /// schedule file.
    pub schedule: String,
    /// The gait to walk into, by name [default: the library's gait whose band holds the hip
    /// force].
    pub gait: Option<String>,
    /// The constant horizontal hip force from t = 0, N, in the plan and the plant.
    pub hip_force: f64,
    /// The start state [default: the x0 of the library's gait for 0 N].
    pub x_start: Option<[f64; 6]>,
    /// Candidate torso angles α₁ of the first step (rad).
    pub alpha: Vec<f64>,
    /// Candidate step lengths of the first step (m).
    pub step_length: Vec<f64>,
    /// Candidate durations T₁ of the first step (s).
    pub horizon: Vec<f64>,
    /// Lowest swing-foot height before the last nodes of each step (m).
    pub clearance: f64,
    /// Weight of the clearance penalty (0: none).
    pub clearance_weight: f64,
    /// What plays the gait from the first impact on: its iLQR controller with the library's
    /// impact policy, or the schedule's tracking MPC.
    pub then: GaitPlayer,
    /// Solver iterations per candidate (1 to 10000).
    pub iterations: u64,
    /// Steps of each candidate's walk [default: 30].
    pub steps: Option<i64>,
}

impl Default for TransitionRequest {
    fn default() -> Self {
        let d = TransitionSettings::default();
        TransitionRequest {
            schedule: "forced".into(),
            gait: None,
            hip_force: -51.0,
            x_start: None,
            alpha: d.alphas,
            step_length: d.step_lengths,
            horizon: d.horizons,
            clearance: d.z_min,
            clearance_weight: d.weight,
            then: GaitPlayer::Ilqr,
            iterations: d.max_iter as u64,
            steps: None,
        }
    }
}

/// A prepared search: what [`PreparedTransition::run`] solves and walks.
#[derive(Debug, Clone)]
pub struct PreparedTransition {
    /// The target gait.
    pub gait: GaitSpec,
    /// What plays it from the first impact on.
    pub then: FollowUp,
    /// The constant hip force (N).
    pub hip_force: f64,
    /// The start state.
    pub start: State,
    /// The search's settings.
    pub settings: TransitionSettings,
}

/// A search that ran.
#[derive(Debug, Clone)]
pub struct TransitionRun {
    /// What was searched.
    pub prepared: PreparedTransition,
    /// Every candidate, the counts and the best.
    pub report: TransitionReport,
    /// Wall time of the search (s).
    pub wall: f64,
}

/// `biped transition --json`: the report and the search's wall time.
#[derive(Debug, Clone, Serialize)]
pub struct TransitionJson<'a> {
    /// The report.
    #[serde(flatten)]
    pub report: &'a TransitionReport,
    /// Wall time of the search (s).
    pub seconds: f64,
}

/// The request's field of a setting of the search.
pub fn field(f: TransitionField) -> Field {
    match f {
        TransitionField::Alpha | TransitionField::Grid => Field::Alpha,
        TransitionField::StepLength => Field::StepLength,
        TransitionField::Horizon => Field::Horizon,
        TransitionField::Clearance => Field::Clearance,
        TransitionField::ClearanceWeight => Field::ClearanceWeight,
        TransitionField::HipForce => Field::HipForce,
        TransitionField::Gait => Field::Gait,
    }
}

/// The message of `e` with the front end's names of the fields (`name`): the setting at
/// fault (the grid's three lists for too many candidates), and for a force no band holds the
/// field that names a gait.
pub fn message<S: AsRef<str>>(e: &TransitionError, name: impl Fn(Field) -> S) -> String {
    let f = match e.field() {
        TransitionField::Grid => format!(
            "{}, {}, {}",
            name(Field::Alpha).as_ref(),
            name(Field::StepLength).as_ref(),
            name(Field::Horizon).as_ref()
        ),
        other => name(field(other)).as_ref().to_string(),
    };
    match e {
        TransitionError::NoBand { .. } => {
            format!("{f}: {e}; name one with {}", name(Field::Gait).as_ref())
        }
        _ => format!("{f}: {e}"),
    }
}

impl TransitionRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Schedule,
        Field::Gait,
        Field::HipForce,
        Field::XStart,
        Field::Alpha,
        Field::StepLength,
        Field::Horizon,
        Field::Clearance,
        Field::ClearanceWeight,
        Field::Then,
        Field::Iterations,
        Field::Steps,
    ];

    /// Checks every field, reads the library and finds the target gait, in the order the
    /// tool always has.
    pub fn prepare(&self) -> Result<PreparedTransition, AppError> {
        if !(1..=10_000).contains(&self.iterations) {
            return Err(RequestError::new(
                Field::Iterations,
                format!(
                    "must be a whole number from 1 to 10000, got {}",
                    self.iterations
                ),
            )
            .into());
        }
        check_force(self.hip_force).map_err(AppError::Transition)?;
        let settings = TransitionSettings {
            alphas: self.alpha.clone(),
            step_lengths: self.step_length.clone(),
            horizons: self.horizon.clone(),
            z_min: self.clearance,
            weight: self.clearance_weight,
            max_iter: self.iterations as usize,
            walk_steps: steps(self.steps, None)?,
            ..TransitionSettings::default()
        };
        settings.check().map_err(AppError::Transition)?;
        crate::catalogue::unambiguous(Field::Schedule, &self.schedule, self.schedule == FORCED)?;
        let library = Library::load(&self.schedule).map_err(|error| AppError::Library {
            field: Field::Schedule,
            error,
        })?;
        let gait = target_gait(&library, self.gait.as_deref(), self.hip_force)
            .map_err(AppError::Transition)?
            .clone();
        let start =
            start_state(self.x_start)?.unwrap_or_else(|| library.gaits[library.start].params.x0());
        let then = match self.then {
            GaitPlayer::Mpc => FollowUp::Mpc,
            GaitPlayer::Ilqr => FollowUp::Ilqr(gait.impact),
        };
        Ok(PreparedTransition {
            gait,
            then,
            hip_force: self.hip_force,
            start,
            settings,
        })
    }
}

impl PreparedTransition {
    /// Solves and walks every candidate (in parallel); `done()` after each one.
    pub fn run(self, done: &(dyn Fn() + Sync)) -> Result<TransitionRun, AppError> {
        let clock = Instant::now();
        let results = search::<M>(
            &self.start,
            self.hip_force,
            &self.gait.params,
            self.then,
            &self.settings,
            done,
        )
        .map_err(|e| AppError::Solver {
            context: Some(self.gait.name.clone()),
            message: e.to_string(),
        })?;
        let wall = clock.elapsed().as_secs_f64();
        let report = TransitionReport::new(
            &self.gait,
            self.then,
            self.hip_force,
            &self.start,
            &self.settings,
            results,
        );
        Ok(TransitionRun {
            prepared: self,
            report,
            wall,
        })
    }
}

impl TransitionRun {
    /// The report of `biped transition --json`.
    pub fn json(&self) -> TransitionJson<'_> {
        TransitionJson {
            report: &self.report,
            seconds: self.wall,
        }
    }
}

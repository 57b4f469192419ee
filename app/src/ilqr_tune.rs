//! `biped ilqr-tune`: the report's limit-cycle search for the iLQR controller (§3.4, eq 45):
//! Nelder–Mead over the plan's parameters in stages of longer walks, then a walk of the
//! tuned parameters with the controller (impacts: hold), as `biped ilqr-walk` walks them.
//!
//! A run reports its progress through a hook after every evaluation and stops, keeping its
//! best so far, when its stop flag is set.

use crate::catalogue::{plan_force, IlqrResolved, IlqrSource};
use crate::error::{AppError, RequestError};
use crate::field::Field;
use crate::ilqr_walk::{IlqrWalkRun, PreparedIlqrWalk};
use crate::json::sorted;
use crate::perturbations::Perturbations;
use crate::plant::PlantRequest;
use crate::walk::{configure, steps};
use biped_control::limit_cycle::{search, SearchProgress, SearchSettings, StageResult};
use biped_control::limits::MAX_SCHEDULE_STEPS;
use biped_control::ocp::REPORT_ROW;
use biped_control::walking::{IlqrParams, ImpactPolicy};
use biped_dynamics::DefaultModel as M;
use biped_sim::WalkConfig;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A limit-cycle search for the iLQR controller, and the walk of what it finds.
#[derive(Debug, Clone, PartialEq)]
pub struct IlqrTuneRequest {
    /// The start of the search [default: Table 2's `vel-0.877`].
    pub source: Option<IlqrSource>,
    /// Steps of the final walk [default: the file's `steps`, else 30].
    pub steps: Option<i64>,
    /// How the plan is read [default: the file's, else by phase].
    pub interpolation: Option<biped_control::walking::PlanInterpolation>,
    /// The hip force the plan is made under, N [default: the file's].
    pub plan_force: Option<f64>,
    /// The plant's integrator [default: dopri].
    pub plant: PlantRequest,
    /// A constant horizontal hip force on the plant, N.
    pub hip_force: f64,
    /// Its rise time, s.
    pub hip_force_ramp: f64,
    /// The final walk's trajectory output period, s; `None`: no trajectory.
    pub sample_dt: Option<f64>,
    /// Steps per evaluation of each stage.
    pub schedule: Vec<u64>,
    /// Nelder–Mead iterations per round.
    pub iterations: u64,
    /// Rounds per stage.
    pub rounds: u64,
    /// A steady velocity to hold too, m/s.
    pub velocity: Option<f64>,
    /// Weight of the velocity term.
    pub velocity_weight: f64,
    /// Weight of the step map's spectral radius.
    pub stability_weight: f64,
    /// Weight of the cost of transport.
    pub cot_weight: f64,
}

impl Default for IlqrTuneRequest {
    /// The tool's defaults.
    fn default() -> Self {
        let s = SearchSettings::default();
        IlqrTuneRequest {
            source: None,
            steps: None,
            interpolation: None,
            plan_force: None,
            plant: PlantRequest::default(),
            hip_force: 0.0,
            hip_force_ramp: 0.0,
            sample_dt: None,
            schedule: s.schedule.iter().map(|&n| n as u64).collect(),
            iterations: s.iterations,
            rounds: s.rounds as u64,
            velocity: None,
            velocity_weight: 1.0,
            stability_weight: s.stability,
            cot_weight: s.cot,
        }
    }
}

/// A search, checked.
#[derive(Debug, Clone)]
pub struct PreparedIlqrTune {
    /// The start's parameters (with the request's interpolation and plan force), their label,
    /// and whether they are a row.
    pub source: IlqrResolved,
    /// The search's settings.
    pub settings: SearchSettings,
    /// The final walk's configuration (the search's walks have no trajectory).
    pub cfg: WalkConfig,
}

/// Where a search is, after an evaluation: what a progress bar shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchUpdate {
    /// The stage, from 0.
    pub stage: usize,
    /// Stages in all.
    pub stages: usize,
    /// Steps per evaluation of the stage.
    pub steps: usize,
    /// Evaluations of the stage so far.
    pub evaluations: u64,
    /// The stage's best f.
    pub best: f64,
}

/// A search that ran.
#[derive(Debug, Clone)]
pub struct IlqrSearch {
    /// What was searched from.
    pub prepared: PreparedIlqrTune,
    /// Every stage's result.
    pub stages: Vec<StageResult>,
    /// Wall time (s).
    pub seconds: f64,
    /// Whether it was stopped.
    pub interrupted: bool,
    /// The tuned parameters, described.
    pub tuned: IlqrParams,
}

/// A search and the walk of its result.
#[derive(Debug, Clone)]
pub struct IlqrTuneRun {
    /// The search.
    pub search: IlqrSearch,
    /// The walk of the tuned parameters.
    pub walk: IlqrWalkRun,
}

/// The search's part of `biped ilqr-tune --json` (its `search`).
#[derive(Debug, Clone, Serialize)]
pub struct SearchReport {
    /// Whether it was stopped.
    pub interrupted: bool,
    /// Where the tuned parameters were written.
    pub saved: Option<PathBuf>,
    /// Wall time (s).
    pub seconds: f64,
    /// Every stage's result.
    #[serde(serialize_with = "sorted")]
    pub stages: Vec<StageResult>,
    /// The parameters searched from.
    #[serde(serialize_with = "sorted")]
    pub start: IlqrParams,
}

struct Hook<'a, F: Fn(SearchUpdate)> {
    on_update: &'a F,
    stop: &'a AtomicBool,
    stages: usize,
}

impl<F: Fn(SearchUpdate)> SearchProgress for Hook<'_, F> {
    fn update(&self, stage: usize, steps: usize, evaluations: u64, best: f64) {
        (self.on_update)(SearchUpdate {
            stage,
            stages: self.stages,
            steps,
            evaluations,
            best,
        })
    }
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

fn nonneg(field: Field, w: f64) -> Result<f64, RequestError> {
    if !(w.is_finite() && w >= 0.0) {
        return Err(RequestError::new(
            field,
            format!("must be a finite number >= 0, got {w}"),
        ));
    }
    Ok(w)
}

impl IlqrTuneRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Row,
        Field::Params,
        Field::Steps,
        Field::Interpolation,
        Field::PlanForce,
        Field::Integrator,
        Field::Dt,
        Field::Rtol,
        Field::Atol,
        Field::HipForce,
        Field::HipForceRamp,
        Field::SampleDt,
        Field::Schedule,
        Field::Iterations,
        Field::Rounds,
        Field::Velocity,
        Field::VelocityWeight,
        Field::StabilityWeight,
        Field::CotWeight,
    ];

    /// Resolves the start and checks every field, in the order the tool always has.
    pub fn prepare(&self) -> Result<PreparedIlqrTune, AppError> {
        let default = IlqrSource::Row(REPORT_ROW.to_string());
        let mut source = IlqrSource::resolve(
            Some(self.source.as_ref().unwrap_or(&default)),
            "biped ilqr-tune --params",
        )?;
        if let Some(i) = self.interpolation {
            source.params.interpolation = Some(i);
        }
        if let Some(f) = self.plan_force {
            source.params.hip_force = plan_force(f)?;
        }
        let steps = steps(self.steps, source.params.steps)?;
        let integrator = self.plant.resolve(None)?;
        let perturbations = Perturbations {
            hip_force: self.hip_force,
            hip_force_ramp: self.hip_force_ramp,
            ..Perturbations::default()
        };
        let (cfg, _) = configure(steps, integrator, &perturbations, self.sample_dt)?;
        let mut schedule = Vec::with_capacity(self.schedule.len());
        for &n in &self.schedule {
            if n == 0 || n > MAX_SCHEDULE_STEPS as u64 {
                return Err(RequestError::new(
                    Field::Schedule,
                    format!("step counts must be 1–{MAX_SCHEDULE_STEPS}, got {n}"),
                )
                .into());
            }
            schedule.push(n as usize);
        }
        if schedule.is_empty() {
            return Err(RequestError::new(Field::Schedule, "no stages").into());
        }
        if self.iterations < 1 {
            return Err(RequestError::new(Field::Iterations, "must be at least 1, got 0").into());
        }
        if !(1..=100).contains(&self.rounds) {
            return Err(RequestError::new(
                Field::Rounds,
                format!("must be a whole number from 1 to 100, got {}", self.rounds),
            )
            .into());
        }
        if let Some(v) = self.velocity {
            if !(v.is_finite() && v > 0.0) {
                return Err(RequestError::new(
                    Field::Velocity,
                    format!("must be a finite number > 0, got {v}"),
                )
                .into());
            }
        }
        let velocity_weight = nonneg(Field::VelocityWeight, self.velocity_weight)?;
        let settings = SearchSettings {
            schedule,
            iterations: self.iterations,
            rounds: self.rounds as usize,
            velocity: self.velocity.map(|v| (v, velocity_weight)),
            stability: nonneg(Field::StabilityWeight, self.stability_weight)?,
            cot: nonneg(Field::CotWeight, self.cot_weight)?,
            ..SearchSettings::default()
        };
        cfg.validate()?;
        Ok(PreparedIlqrTune {
            source,
            settings,
            cfg,
        })
    }

    /// Prepares, searches and walks.
    pub fn run(
        &self,
        on_update: &impl Fn(SearchUpdate),
        stop: &AtomicBool,
    ) -> Result<IlqrTuneRun, AppError> {
        let search = self.prepare()?.search(on_update, stop)?;
        let walk = search.clone().walk()?;
        Ok(IlqrTuneRun { search, walk })
    }
}

impl PreparedIlqrTune {
    /// Searches, calling `on_update` after every evaluation; a set `stop` ends the search with
    /// its best so far.
    pub fn search(
        self,
        on_update: &impl Fn(SearchUpdate),
        stop: &AtomicBool,
    ) -> Result<IlqrSearch, AppError> {
        let hook = Hook {
            on_update,
            stop,
            stages: self.settings.schedule.len(),
        };
        let walk_cfg = WalkConfig {
            output_period: None,
            ..self.cfg
        };
        let start = Instant::now();
        let stages = search::<M, _>(&self.source.params, &self.settings, walk_cfg, &hook)?;
        let seconds = start.elapsed().as_secs_f64();
        let Some(last) = stages.last() else {
            return Err(RequestError::new(Field::Schedule, "no stages").into());
        };
        let mut tuned = self.source.params.with_phi(&last.phi);
        tuned.description = Some(
            format!(
                "limit-cycle search (report §3.4) from {}: stages {:?}, f = {:.4e} with {} of {} steps",
                self.source.label,
                self.settings.schedule,
                last.best.value,
                last.best.completed,
                last.steps
            )
            .into(),
        );
        Ok(IlqrSearch {
            interrupted: hook.stopped(),
            prepared: self,
            stages,
            seconds,
            tuned,
        })
    }
}

impl IlqrSearch {
    /// Walks the tuned parameters with the iLQR controller (impacts: hold) on the request's
    /// plant.
    pub fn walk(self) -> Result<IlqrWalkRun, AppError> {
        let p = self.prepared;
        PreparedIlqrWalk {
            source: IlqrResolved {
                params: self.tuned,
                label: p.source.label,
                is_row: p.source.is_row,
            },
            policy: ImpactPolicy::Hold,
            cfg: p.cfg,
            noise: None,
            ekf: None,
            x_start: None,
        }
        .run()
    }

    /// The report of the search, its parameters written to `saved`.
    pub fn report(&self, saved: Option<PathBuf>) -> SearchReport {
        SearchReport {
            interrupted: self.interrupted,
            saved,
            seconds: self.seconds,
            stages: self.stages.clone(),
            start: self.prepared.source.params.clone(),
        }
    }
}

//! `biped schedule-walk`: walking with a library of gaits planned under constant hip forces,
//! switched on the force a filter estimates from the joint sensors (report §3.5.1's
//! disturbance, which no single gait survives over the whole [−51, 18] N).

use crate::error::{AppError, RequestError};
use crate::field::Field;
use crate::perturbations::{within, Perturbations};
use crate::plant::PlantRequest;
use crate::progress::OnImpact;
use crate::walk::{configure, start_state, steps};
use biped_control::estimator::{EkfSettings, FILTERED_PLANT_DT};
use biped_control::schedule::library::{GaitPlayer, Library, FORCED};
use biped_control::schedule::{ForceScheduled, ScheduleSettings, SwitchAt};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::{Controller, State, U_MAX};
use biped_sim::disturbance::{NoisyController, StateNoise};
use biped_sim::limits;
use biped_sim::{Integrator, Metrics, Walk, WalkConfig, Walker};
use std::time::Instant;

/// The shortest time between two switches at [`SwitchAt::Tick`] unless the request says (ms).
pub const DEFAULT_DWELL_MS: u64 = 50;

/// A walk with a force schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleWalkRequest {
    /// The gait library: `forced` (built in) or a schedule file.
    pub schedule: String,
    /// What plays each gait.
    pub controller: GaitPlayer,
    /// When another gait may take over.
    pub switch: SwitchAt,
    /// With [`SwitchAt::Tick`], the shortest time between two switches, ms (1 to 10000)
    /// [default: [`DEFAULT_DWELL_MS`]]; refused with [`SwitchAt::Touchdown`], which has none.
    pub dwell_ms: Option<u64>,
    /// Standard deviations of the force estimate, besides 2 N, that leave the active band.
    pub band_sigmas: f64,
    /// Steps (impacts) to walk [default: 30].
    pub steps: Option<i64>,
    /// Start the run here instead of at the first gait's x0.
    pub x_start: Option<[f64; 6]>,
    /// The plant's integrator [default: semi-implicit Euler at 0.1 ms].
    pub plant: PlantRequest,
    /// Hip force, sensor noise, push and terrain.
    pub perturbations: Perturbations,
    /// The trajectory's output period, s; `None`: no trajectory.
    pub sample_dt: Option<f64>,
}

impl Default for ScheduleWalkRequest {
    fn default() -> Self {
        ScheduleWalkRequest {
            schedule: "forced".into(),
            controller: GaitPlayer::Ilqr,
            switch: SwitchAt::Tick,
            dwell_ms: None,
            band_sigmas: 1.0,
            steps: None,
            x_start: None,
            plant: PlantRequest::default(),
            perturbations: Perturbations::default(),
            sample_dt: None,
        }
    }
}

/// A prepared schedule walk.
#[derive(Debug, Clone)]
pub struct PreparedScheduleWalk {
    /// The library.
    pub library: Library,
    /// What plays each gait.
    pub player: GaitPlayer,
    /// The schedule's settings.
    pub settings: ScheduleSettings,
    /// The walk's configuration.
    pub cfg: WalkConfig,
    /// The sensors' noise.
    pub noise: Option<StateNoise>,
    /// The start state, when it is not the first gait's x0.
    pub x_start: Option<State>,
    /// The request's `schedule`, as the messages name it.
    pub spec: String,
}

/// The controllers of a schedule run, behind the filter.
pub type Scheduled = ForceScheduled<Box<dyn Controller + Send>, M>;

/// A schedule walk that ran.
pub struct ScheduleWalkRun {
    /// What walked.
    pub prepared: PreparedScheduleWalk,
    /// The schedule after the run: its switches, active gait and force estimate.
    pub sched: Scheduled,
    /// The run's data.
    pub walk: Walk,
    /// Its metrics.
    pub metrics: Metrics,
    /// Wall time of the walk (s).
    pub wall: f64,
}

impl ScheduleWalkRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Schedule,
        Field::Controller,
        Field::Switch,
        Field::Dwell,
        Field::BandSigmas,
        Field::Steps,
        Field::XStart,
        Field::Integrator,
        Field::Dt,
        Field::Rtol,
        Field::Atol,
        Field::HipForce,
        Field::HipForceRamp,
        Field::NoiseQ,
        Field::NoiseDq,
        Field::NoiseSeed,
        Field::Push,
        Field::PushAt,
        Field::Terrain,
        Field::TerrainSeed,
        Field::SampleDt,
    ];

    /// Reads the library and checks every field, in the order the tool always has.
    pub fn prepare(&self) -> Result<PreparedScheduleWalk, AppError> {
        let x_start = start_state(self.x_start)?;
        if !(self.band_sigmas.is_finite() && self.band_sigmas >= 0.0) {
            return Err(RequestError::new(
                Field::BandSigmas,
                format!("must be a finite number >= 0, got {}", self.band_sigmas),
            )
            .into());
        }
        within(Field::BandSigmas, &limits::BAND_SIGMAS, self.band_sigmas)?;
        let dwell_ms = self.dwell_ms.unwrap_or(DEFAULT_DWELL_MS);
        if !(1..=10_000).contains(&dwell_ms) {
            return Err(RequestError::new(
                Field::Dwell,
                format!("must be a whole number from 1 to 10000, got {dwell_ms}"),
            )
            .into());
        }
        if self.dwell_ms.is_some() && self.switch == SwitchAt::Touchdown {
            return Err(RequestError::pair(
                Field::Dwell,
                Field::Switch,
                "the shortest time between switches applies to {switch} tick; at a touchdown \
                 every switch waits for the next impact (leave out {dwell})",
            )
            .into());
        }
        crate::catalogue::unambiguous(Field::Schedule, &self.schedule, self.schedule == FORCED)?;
        let library = Library::load(&self.schedule).map_err(|error| AppError::Library {
            field: Field::Schedule,
            error,
        })?;
        let steps = steps(self.steps, None)?;
        let integrator = self.plant.resolve(Some(Integrator::SemiImplicit {
            dt: FILTERED_PLANT_DT,
        }))?;
        let (cfg, noise) = configure(steps, integrator, &self.perturbations, self.sample_dt)?;
        let (sq, sdq) = noise.map_or(([0.0; 3], [0.0; 3]), |n| (n.sigma_q, n.sigma_dq));
        let settings = ScheduleSettings {
            switch_at: self.switch,
            dwell_ticks: dwell_ms as usize,
            sigmas: self.band_sigmas,
            ..ScheduleSettings::new(EkfSettings::for_sensors(sq, sdq, U_MAX))
        };
        cfg.validate()?;
        Ok(PreparedScheduleWalk {
            library,
            player: self.controller,
            settings,
            cfg,
            noise,
            x_start,
            spec: self.schedule.clone(),
        })
    }
}

impl PreparedScheduleWalk {
    /// Builds the gaits' controllers and the schedule, and walks; `on_step(k)` after every
    /// impact.
    pub fn run(self, on_step: &mut dyn FnMut(usize)) -> Result<ScheduleWalkRun, AppError> {
        let (specs, start) = (&self.library.gaits, self.library.start);
        let gaits = self
            .library
            .build(self.player)
            .map_err(|e| AppError::Schedule {
                field: Field::Schedule,
                spec: None,
                message: e.to_string(),
            })?;
        let ocp = specs[start].params.ocp();
        let mut sched = ForceScheduled::<_, M>::new(gaits, &ocp, self.settings).map_err(|e| {
            AppError::Schedule {
                field: Field::Schedule,
                spec: Some(self.spec.clone()),
                message: e.to_string(),
            }
        })?;
        let x0 = self.x_start.unwrap_or_else(|| specs[start].params.x0());
        let walker = Walker::<M>::new(self.cfg)?;
        let clock = Instant::now();
        let walk = match self.noise {
            Some(n) => walker.run(
                &x0,
                &mut OnImpact {
                    inner: NoisyController::new(&mut sched, n),
                    on_step,
                },
            ),
            None => walker.run(
                &x0,
                &mut OnImpact {
                    inner: &mut sched,
                    on_step,
                },
            ),
        };
        let wall = clock.elapsed().as_secs_f64();
        let metrics = Metrics::of(&walk);
        Ok(ScheduleWalkRun {
            prepared: self,
            sched,
            walk,
            metrics,
            wall,
        })
    }
}

impl ScheduleWalkRun {
    /// The run as `schedule-walk --json`'s `schedule` gives it (the library's report).
    pub fn schedule_report(&self) -> serde_json::Value {
        self.prepared
            .library
            .report(self.prepared.player, &self.sched)
    }
}

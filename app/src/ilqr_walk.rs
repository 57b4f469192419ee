//! `biped ilqr-walk`: walking with the report's iLQR controller `u = u* + K(x − x*)` (eq 40)
//! on the hybrid simulator, under the request's plant, perturbations, sensors and estimator.

use crate::catalogue::{plan_force, IlqrResolved, IlqrSource};
use crate::error::{AppError, RequestError};
use crate::field::Field;
use crate::perturbations::{sensed, Estimator, Perturbations};
use crate::plant::PlantRequest;
use crate::tracking::{impact_timing, residuals, ImpactTiming, PlanSummary};
use crate::walk::{configure, start_state, steps};
use biped_control::estimator::EkfSettings;
use biped_control::ocp::OcpReport;
use biped_control::walking::{
    IlqrController, IlqrParams, IlqrStats, ImpactPolicy, KeptPlan, PlanInterpolation,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::State;
use biped_sim::disturbance::StateNoise;
use biped_sim::{Metrics, Walk, WalkConfig, Walker};
use std::time::Instant;

/// A walk with the iLQR controller.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IlqrWalkRequest {
    /// The one-step problem [default: `vel-0.877-cycle`].
    pub source: Option<IlqrSource>,
    /// Steps (impacts) to walk [default: the file's `steps`, else 30].
    pub steps: Option<i64>,
    /// How the plan is read [default: the file's, else by phase].
    pub interpolation: Option<PlanInterpolation>,
    /// The hip force the plan is made under, N [default: the file's].
    pub plan_force: Option<f64>,
    /// What the controller does at an impact [default: the file's, else periodic].
    pub impact: Option<ImpactPolicy>,
    /// The plant's integrator [default: dopri].
    pub plant: PlantRequest,
    /// Start the run here instead of at the plan's x0 (the plan stays the one from x0).
    pub x_start: Option<[f64; 6]>,
    /// The state estimator between the sensors and the controller.
    pub estimator: Estimator,
    /// Hip force, sensor noise, push and terrain.
    pub perturbations: Perturbations,
    /// The trajectory's output period, s; `None`: no trajectory.
    pub sample_dt: Option<f64>,
}

/// A prepared iLQR walk: what [`PreparedIlqrWalk::run`] walks (also what `ilqr-tune` walks
/// after its search).
#[derive(Debug, Clone)]
pub struct PreparedIlqrWalk {
    /// The parameters (with the request's interpolation and plan force), their label, and
    /// whether they are a row.
    pub source: IlqrResolved,
    /// The impact policy.
    pub policy: ImpactPolicy,
    /// The walk's configuration.
    pub cfg: WalkConfig,
    /// The sensors' noise.
    pub noise: Option<StateNoise>,
    /// The filter's settings.
    pub ekf: Option<EkfSettings>,
    /// The start state, when it is not the plan's x0.
    pub x_start: Option<State>,
}

/// An iLQR walk that ran.
#[derive(Debug, Clone)]
pub struct IlqrWalkRun {
    /// What walked.
    pub prepared: PreparedIlqrWalk,
    /// The parameters as the run's `ilqr_params.toml` records them (steps, impact and
    /// interpolation filled in).
    pub saved: IlqrParams,
    /// The plan's solve.
    pub plan: OcpReport,
    /// The controller's counters.
    pub stats: IlqrStats,
    /// The run's data.
    pub walk: Walk,
    /// Its metrics.
    pub metrics: Metrics,
    /// Wall time of the walk (s).
    pub wall: f64,
    /// The impacts against the plan's T.
    pub timing: Option<ImpactTiming>,
    /// `‖x0 − x⁺‖` after every step.
    pub residuals: Vec<f64>,
}

impl IlqrWalkRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[
        Field::Row,
        Field::Params,
        Field::Steps,
        Field::Interpolation,
        Field::PlanForce,
        Field::Impact,
        Field::Integrator,
        Field::Dt,
        Field::Rtol,
        Field::Atol,
        Field::XStart,
        Field::Estimator,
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

    /// Resolves the parameters and checks every field, in the order the tool always has.
    pub fn prepare(&self) -> Result<PreparedIlqrWalk, AppError> {
        let x_start = start_state(self.x_start)?;
        let mut source = IlqrSource::resolve(self.source.as_ref(), "biped ilqr-walk --params")?;
        if let Some(i) = self.interpolation {
            source.params.interpolation = Some(i);
        }
        if let Some(f) = self.plan_force {
            source.params.hip_force = plan_force(f)?;
        }
        let steps = steps(self.steps, source.params.steps)?;
        let integrator = self.plant.resolve(None)?;
        let (mut cfg, noise) = configure(steps, integrator, &self.perturbations, self.sample_dt)?;
        let ekf = self
            .estimator
            .resolve(&mut cfg, self.plant.chosen(), noise.as_ref());
        let policy = self
            .impact
            .unwrap_or_else(|| source.params.impact.unwrap_or_default());
        cfg.validate()?;
        Ok(PreparedIlqrWalk {
            source,
            policy,
            cfg,
            noise,
            ekf,
            x_start,
        })
    }
}

impl PreparedIlqrWalk {
    /// Plans and walks.
    pub fn run(self) -> Result<IlqrWalkRun, AppError> {
        let params = &self.source.params;
        let mut ctrl = IlqrController::<M>::new(params, self.policy).map_err(|e| {
            AppError::Request(RequestError::new(
                Field::Params,
                format!("iLQR parameters: {e}"),
            ))
        })?;
        let plan = *ctrl.plan_report();
        let walker = Walker::<M>::new(self.cfg)?;
        let start = Instant::now();
        let sensed_run = self.noise.is_some() || self.ekf.is_some();
        let walk = match (&self.x_start, sensed_run) {
            (Some(x), false) => walker.run(
                x,
                &mut KeptPlan {
                    inner: &mut ctrl,
                    x0: params.x0(),
                },
            ),
            (None, false) => walker.run(&params.x0(), &mut ctrl),
            (x, true) => {
                let kept = KeptPlan {
                    inner: &mut ctrl,
                    x0: params.x0(),
                };
                let x0 = x.unwrap_or(kept.x0);
                walker.run(&x0, &mut sensed::<M, _>(kept, self.ekf, self.noise))
            }
        };
        let wall = start.elapsed().as_secs_f64();
        let metrics = Metrics::of(&walk);
        let stats = *ctrl.stats();
        let mut saved = params.clone();
        saved.steps = Some(self.cfg.steps);
        saved.impact = Some(self.policy);
        saved.interpolation = Some(params.interpolation.unwrap_or_default());
        Ok(IlqrWalkRun {
            timing: impact_timing(&walk, params.horizon),
            residuals: residuals(params, &walk),
            saved,
            plan,
            stats,
            walk,
            metrics,
            wall,
            prepared: self,
        })
    }
}

impl IlqrWalkRun {
    /// The plan's solve as the report gives it.
    pub fn plan_summary(&self) -> PlanSummary {
        PlanSummary::of(&self.plan, self.prepared.source.params.horizon)
    }
}

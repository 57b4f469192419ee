//! What acts on the plant and its sensors besides the controller — a constant hip force
//! (report §3.5.1), measurement noise, an impulsive push, uneven ground — and the state
//! estimator between the sensors and the controller. The sensors and the estimator are
//! stages in front of the controller ([`sensed`]); the plant's perturbations go into the
//! walk's configuration ([`Perturbations::apply`]).

use crate::error::RequestError;
use crate::field::Field;
use biped_control::estimator::{Ekf, EkfSettings, FILTERED_PLANT_DT};
use biped_control::ocp::OcpParams;
use biped_dynamics::Model;
use biped_sim::control::{Controller, U_MAX};
use biped_sim::disturbance::{NoisyController, Push, StateNoise, Terrain};
use biped_sim::limits::{self, Limit};
use biped_sim::{Integrator, Walk, WalkConfig};

/// Where a push acts unless the request says: step 5, 0.1 s into it.
pub const DEFAULT_PUSH_AT: (usize, f64) = (5, 0.1);

/// The perturbations of a walk, as a request gives them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Perturbations {
    /// A constant horizontal force on the hip, N (+ forwards; report §3.5.1).
    pub hip_force: f64,
    /// Seconds over which the hip force rises linearly from 0 from the walk's start.
    pub hip_force_ramp: f64,
    /// Joint-angle measurement noise σ_q, rad (clipped at ±3σ, sampled at 1 kHz).
    pub noise_q: Option<[f64; 3]>,
    /// Joint-velocity measurement noise σ_q̇, rad/s.
    pub noise_dq: Option<[f64; 3]>,
    /// Seed of the measurement noise.
    pub noise_seed: u64,
    /// An impulsive horizontal push at the hip, N·s, delivered as a 10 ms pulse.
    pub push: Option<f64>,
    /// Where the push acts: the step (1-based, a whole number) and the time into it, s
    /// [default: [`DEFAULT_PUSH_AT`]].
    pub push_at: Option<[f64; 2]>,
    /// Uneven ground: every footfall at a height uniform in ±M m.
    pub terrain: Option<f64>,
    /// Seed of the terrain heights.
    pub terrain_seed: u64,
}

/// `v` of `field` when it lies within `limit`, else the error naming the field and the range.
pub fn within(field: Field, limit: &Limit, v: f64) -> Result<f64, RequestError> {
    limit.check(v).map_err(|m| RequestError::new(field, m))
}

/// Every value of `v` of `field` within `limit`, else the error naming the field, the
/// value's place (1-based) and the range.
pub fn within_each<const N: usize>(
    field: Field,
    limit: &Limit,
    v: &[f64; N],
) -> Result<(), RequestError> {
    for (i, x) in v.iter().enumerate() {
        limit
            .check(*x)
            .map_err(|m| RequestError::new(field, format!("value {}: {m}", i + 1)))?;
    }
    Ok(())
}

/// `a,b,c` of a vector, as the messages give it.
fn listed(v: &[f64]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl Perturbations {
    /// Checks the hip force and its ramp and sets them in `cfg`.
    pub fn apply_force(&self, cfg: &mut WalkConfig) -> Result<(), RequestError> {
        if !self.hip_force.is_finite() {
            return Err(RequestError::new(
                Field::HipForce,
                format!("must be a finite number, got {}", self.hip_force),
            ));
        }
        if !(self.hip_force_ramp.is_finite() && self.hip_force_ramp >= 0.0) {
            return Err(RequestError::new(
                Field::HipForceRamp,
                format!(
                    "must be a finite number of seconds >= 0, got {}",
                    self.hip_force_ramp
                ),
            ));
        }
        within(Field::HipForce, &limits::HIP_FORCE, self.hip_force)?;
        within(
            Field::HipForceRamp,
            &limits::HIP_FORCE_RAMP,
            self.hip_force_ramp,
        )?;
        cfg.hip_force = self.hip_force;
        cfg.hip_force_ramp = self.hip_force_ramp;
        Ok(())
    }

    /// The measurement noise (none without `noise_q` and `noise_dq`).
    pub fn noise(&self) -> Result<Option<StateNoise>, RequestError> {
        let sigma = |field: Field, v: Option<[f64; 3]>| -> Result<[f64; 3], RequestError> {
            let limit = if field == Field::NoiseQ {
                &limits::NOISE_Q
            } else {
                &limits::NOISE_DQ
            };
            let Some(v) = v else {
                return Ok([0.0; 3]);
            };
            if let Some(i) = v.iter().position(|s| !s.is_finite()) {
                return Err(RequestError::new(
                    field,
                    format!("value {} is not finite (`{}`)", i + 1, v[i]),
                ));
            }
            if v.iter().any(|s| *s < 0.0) {
                return Err(RequestError::new(
                    field,
                    format!("standard deviations must be >= 0, got {}", listed(&v)),
                ));
            }
            within_each(field, limit, &v)?;
            Ok(v)
        };
        if self.noise_q.is_none() && self.noise_dq.is_none() {
            return Ok(None);
        }
        let n = StateNoise::new(
            sigma(Field::NoiseQ, self.noise_q)?,
            sigma(Field::NoiseDq, self.noise_dq)?,
            self.noise_seed,
        );
        n.check()
            .map_err(|e| RequestError::pair(Field::NoiseQ, Field::NoiseDq, e.to_string()))?;
        Ok(Some(n))
    }

    /// The push.
    pub fn push(&self) -> Result<Option<Push>, RequestError> {
        let Some(impulse) = self.push else {
            if self.push_at.is_some() {
                return Err(RequestError::new(
                    Field::PushAt,
                    "needs {push}: there is no push to place",
                ));
            }
            return Ok(None);
        };
        if !impulse.is_finite() {
            return Err(RequestError::new(
                Field::Push,
                format!("must be a finite impulse in N·s, got {impulse}"),
            ));
        }
        within(Field::Push, &limits::PUSH, impulse)?;
        let (step, t) = match self.push_at {
            None => DEFAULT_PUSH_AT,
            Some(v) => {
                if !(v[0] >= 1.0 && v[0].fract() == 0.0 && v[0] <= 1e6) {
                    return Err(RequestError::new(
                        Field::PushAt,
                        format!("the step must be a whole number >= 1, got {}", v[0]),
                    ));
                }
                if !(v[1].is_finite() && v[1] >= 0.0) {
                    return Err(RequestError::new(
                        Field::PushAt,
                        format!("the time into the step must be >= 0 s, got {}", v[1]),
                    ));
                }
                (v[0] as usize, v[1])
            }
        };
        Ok(Some(Push::new(impulse, step, t)))
    }

    /// The terrain.
    pub fn terrain(&self) -> Result<Option<Terrain>, RequestError> {
        let Some(amplitude) = self.terrain else {
            return Ok(None);
        };
        if !(amplitude.is_finite() && amplitude >= 0.0) {
            return Err(RequestError::new(
                Field::Terrain,
                format!("must be a finite height >= 0 in m, got {amplitude}"),
            ));
        }
        within(Field::Terrain, &limits::TERRAIN, amplitude)?;
        Ok(Some(Terrain {
            amplitude,
            seed: self.terrain_seed,
        }))
    }

    /// Checks the push and the terrain and sets them in `cfg` (whose steps are set);
    /// returns the sensors' noise.
    pub fn apply(&self, cfg: &mut WalkConfig) -> Result<Option<StateNoise>, RequestError> {
        cfg.push = self.push()?;
        cfg.terrain = self.terrain()?;
        if let Some(p) = &cfg.push {
            if p.step > cfg.steps {
                return Err(RequestError::new(
                    Field::PushAt,
                    format!("step {} is beyond the walk's {} steps", p.step, cfg.steps),
                ));
            }
            if p.t >= cfg.step_timeout {
                return Err(RequestError::new(
                    Field::PushAt,
                    format!(
                        "{} s into a step never comes: a step without impact after {} s ends \
                         the walk as a failure, so the time into the step must be less",
                        p.t, cfg.step_timeout
                    ),
                ));
            }
        }
        self.noise()
    }
}

/// Why `push` never acted in `walk`, or `None` when it did (at least the start of its pulse:
/// a step that ends during the pulse cuts it short). A push can miss when its step ends
/// before the push's time into it, or when the walk ends before it.
pub fn push_missed(push: &Push, walk: &Walk) -> Option<String> {
    if let Some(s) = walk.steps.get(push.step - 1) {
        return (s.duration <= push.t).then(|| {
            format!(
                "step {} ended at impact {:.3} s into it, before the push's {} s",
                push.step, s.duration, push.t
            )
        });
    }
    let walked = walk.steps.len();
    if walked + 1 < push.step {
        return Some(format!(
            "the walk ended in step {}, before step {}",
            walked + 1,
            push.step
        ));
    }
    // The walk ended in the push's step.
    let start = walk.steps.last().map_or(0.0, |s| s.t_start + s.duration);
    let into = walk.t_end - start;
    (into <= push.t).then(|| {
        format!(
            "the walk ended {:.3} s into step {}, before the push's {} s",
            into.max(0.0),
            push.step,
            push.t
        )
    })
}

/// What stands between the sensors and the controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Estimator {
    /// The raw measurement.
    #[default]
    None,
    /// An extended Kalman filter on the model and the impact map at 1 kHz, with R from the
    /// sensors' noise.
    Ekf,
}

impl Estimator {
    /// Every estimator.
    pub const ALL: [Estimator; 2] = [Estimator::None, Estimator::Ekf];

    /// The name (`none`, `ekf`).
    pub fn name(self) -> &'static str {
        match self {
            Estimator::None => "none",
            Estimator::Ekf => "ekf",
        }
    }

    /// The estimator of `name`, else an error naming the field and the names.
    pub fn parse(name: &str) -> Result<Self, RequestError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                RequestError::new(
                    Field::Estimator,
                    format!("unknown estimator `{name}`; the estimators are none, ekf"),
                )
            })
    }

    /// The filter's settings for sensors of `noise` (none for [`Estimator::None`]). The
    /// filter is a sampled-data stage, so any plant integrator walks behind it; the plant
    /// becomes semi-implicit Euler at [`FILTERED_PLANT_DT`] when the request chose none.
    pub fn resolve(
        self,
        cfg: &mut WalkConfig,
        integrator_chosen: bool,
        noise: Option<&StateNoise>,
    ) -> Option<EkfSettings> {
        if self != Estimator::Ekf {
            return None;
        }
        if !integrator_chosen {
            cfg.integrator = Integrator::SemiImplicit {
                dt: FILTERED_PLANT_DT,
            };
            // Trajectory samples on the new step's grid.
            if let Some(p) = cfg.output_period {
                cfg.output_period = Some(cfg.snap_output_period(p));
            }
        }
        let (sq, sdq) = noise.map_or(([0.0; 3], [0.0; 3]), |n| (n.sigma_q, n.sigma_dq));
        Some(EkfSettings::for_sensors(sq, sdq, U_MAX))
    }
}

/// `inner` behind the filter `ekf` (when set) and the sensors' noise `noise` (when set): the
/// stages between the plant's state and the controller.
pub fn sensed<'a, M: Model, C: Controller + 'a>(
    inner: C,
    ekf: Option<EkfSettings>,
    noise: Option<StateNoise>,
) -> Box<dyn Controller + 'a> {
    let est: Box<dyn Controller + 'a> = match ekf {
        Some(e) => Box::new(Ekf::<_, M>::new(inner, &OcpParams::default(), e)),
        None => Box::new(inner),
    };
    match noise {
        Some(n) => Box::new(NoisyController::new(est, n)),
        None => est,
    }
}

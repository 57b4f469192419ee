//! The perturbation flags every walking command takes: measurement noise (`--noise-q`,
//! `--noise-dq`, `--noise-seed`), an impulsive push at the hip (`--push`, `--push-at`) and
//! uneven ground (`--terrain`, `--terrain-seed`); the constant hip force is `--hip-force`
//! (see [`crate::cmd::walk::OutputArgs`]).

use anyhow::{bail, Result};
use biped_app::Perturbations;
use biped_control::estimator::EkfSettings;
use biped_sim::disturbance::{Push, StateNoise, Terrain};
use biped_sim::WalkConfig;
use serde_json::json;

/// Where a push acts unless `--push-at` says: step 5, 0.1 s into it.
pub const DEFAULT_PUSH_AT: (usize, f64) = (5, 0.1);

#[derive(clap::Args, Default)]
pub(crate) struct PerturbationArgs {
    /// Joint-angle measurement noise σ_q, rad (per joint; clipped at ±3σ, sampled at 1 kHz;
    /// the report's: 0.1,0.15,0.1).
    #[arg(long, allow_hyphen_values = true, value_name = "S1,S2,S3")]
    pub noise_q: Option<String>,
    /// Joint-velocity measurement noise σ_q̇, rad/s (the report's: 3,2,1.2).
    #[arg(long, allow_hyphen_values = true, value_name = "S1,S2,S3")]
    pub noise_dq: Option<String>,
    /// Seed of the measurement noise.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = crate::args::whole_in(0, u64::MAX), allow_hyphen_values = true)]
    pub noise_seed: u64,
    /// An impulsive horizontal push at the hip, N·s (+ forwards), delivered as a 10 ms force
    /// pulse.
    #[arg(long, value_name = "N·S", allow_hyphen_values = true)]
    pub push: Option<f64>,
    /// Where the push acts: the step (1-based) and the time into it, s [default: 5,0.1].
    #[arg(
        long,
        value_name = "STEP,S",
        allow_hyphen_values = true,
        requires = "push"
    )]
    pub push_at: Option<String>,
    /// Uneven ground: every footfall at a height uniform in ±M metres of the first stance
    /// foot's.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub terrain: Option<f64>,
    /// Seed of the terrain heights.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = crate::args::whole_in(0, u64::MAX), allow_hyphen_values = true, requires = "terrain")]
    pub terrain_seed: u64,
}

impl PerturbationArgs {
    /// The request's perturbations: these flags, parsed, and the hip force of
    /// `--hip-force` (`--hip-force-ramp`).
    pub fn request(&self, hip_force: f64, hip_force_ramp: f64) -> Result<Perturbations> {
        let listed = |flag: &str, text: &Option<String>| -> Result<Option<[f64; 3]>> {
            text.as_deref()
                .map(|t| crate::args::vector::<3>(flag, t).map(|v| [v[0], v[1], v[2]]))
                .transpose()
        };
        Ok(Perturbations {
            hip_force,
            hip_force_ramp,
            noise_q: listed("--noise-q", &self.noise_q)?,
            noise_dq: listed("--noise-dq", &self.noise_dq)?,
            noise_seed: self.noise_seed,
            push: self.push,
            push_at: self
                .push_at
                .as_deref()
                .map(|t| crate::args::vector::<2>("--push-at", t).map(|v| [v[0], v[1]]))
                .transpose()?,
            terrain: self.terrain,
            terrain_seed: self.terrain_seed,
        })
    }

    /// The noise of `--noise-q`, `--noise-dq`, `--noise-seed` (none without the first two).
    pub fn noise(&self) -> Result<Option<StateNoise>> {
        let sigma = |flag: &str, text: &Option<String>| -> Result<[f64; 3]> {
            let Some(t) = text else {
                return Ok([0.0; 3]);
            };
            let v = crate::args::vector::<3>(flag, t)?;
            if v.iter().any(|s| *s < 0.0) {
                bail!("{flag}: standard deviations must be >= 0, got {t}");
            }
            Ok([v[0], v[1], v[2]])
        };
        if self.noise_q.is_none() && self.noise_dq.is_none() {
            return Ok(None);
        }
        let n = StateNoise::new(
            sigma("--noise-q", &self.noise_q)?,
            sigma("--noise-dq", &self.noise_dq)?,
            self.noise_seed,
        );
        n.check()
            .map_err(|e| anyhow::anyhow!("--noise-q/--noise-dq: {e}"))?;
        Ok(Some(n))
    }

    /// The push of `--push` and `--push-at`.
    pub fn push(&self) -> Result<Option<Push>> {
        let Some(impulse) = self.push else {
            return Ok(None);
        };
        if !impulse.is_finite() {
            bail!("--push: must be a finite impulse in N·s, got {impulse}");
        }
        let (step, t) = match &self.push_at {
            None => DEFAULT_PUSH_AT,
            Some(text) => {
                let v = crate::args::vector::<2>("--push-at", text)?;
                if !(v[0] >= 1.0 && v[0].fract() == 0.0 && v[0] <= 1e6) {
                    bail!(
                        "--push-at: the step must be a whole number >= 1, got {}",
                        v[0]
                    );
                }
                if !(v[1].is_finite() && v[1] >= 0.0) {
                    bail!(
                        "--push-at: the time into the step must be >= 0 s, got {}",
                        v[1]
                    );
                }
                (v[0] as usize, v[1])
            }
        };
        Ok(Some(Push::new(impulse, step, t)))
    }

    /// The terrain of `--terrain` and `--terrain-seed`.
    pub fn terrain(&self) -> Result<Option<Terrain>> {
        let Some(amplitude) = self.terrain else {
            return Ok(None);
        };
        if !(amplitude.is_finite() && amplitude >= 0.0) {
            bail!("--terrain: must be a finite height >= 0 in m, got {amplitude}");
        }
        Ok(Some(Terrain {
            amplitude,
            seed: self.terrain_seed,
        }))
    }

    /// Checks the flags and sets the walk's push and terrain; returns the noise.
    pub fn apply(&self, cfg: &mut WalkConfig) -> Result<Option<StateNoise>> {
        cfg.push = self.push()?;
        cfg.terrain = self.terrain()?;
        if let Some(p) = &cfg.push {
            if p.step > cfg.steps {
                bail!(
                    "--push-at: step {} is beyond the walk's {} steps",
                    p.step,
                    cfg.steps
                );
            }
        }
        self.noise()
    }
}

/// `f` when it is a finite force, else an error naming `flag`.
pub(crate) fn finite_force(flag: &str, f: f64) -> Result<f64> {
    if f.is_finite() {
        Ok(f)
    } else {
        bail!("{flag}: must be a finite force in N, got {f}")
    }
}

/// `--estimator` of `walk` and `ilqr-walk`: what stands between the sensors and the
/// controller.
#[derive(clap::Args, Default)]
pub(crate) struct EstimatorArgs {
    /// State estimator between the sensors and the controller: `none` (the raw measurement)
    /// or `ekf` (an extended Kalman filter on the model and the impact map at 1 kHz, with R
    /// from --noise-q/--noise-dq; the plant becomes semi-implicit Euler at 0.1 ms unless
    /// --integrator says otherwise; the walker stops at every tick of the filter).
    #[arg(long, value_enum, default_value = "none")]
    pub estimator: crate::choice::Estimator,
}

pub use biped_control::estimator::FILTERED_PLANT_DT;

/// The filter's line of the text output.
pub(crate) fn estimator_line(ekf: &EkfSettings) -> String {
    format!(
        "  estimator: extended Kalman filter at {} Hz (R from the sensor noise, σ floored at 1e-6)",
        1.0 / ekf.period
    )
}

/// The perturbations of a walk for its JSON: `noise`, `push`, `terrain`, each only when set.
pub(crate) fn json_fields(
    fields: &mut serde_json::Map<String, serde_json::Value>,
    cfg: &WalkConfig,
    noise: Option<&StateNoise>,
) {
    if let Some(n) = noise {
        fields.insert("noise".into(), json!(n));
    }
    if let Some(p) = &cfg.push {
        fields.insert("push".into(), json!(p));
    }
    if let Some(g) = &cfg.terrain {
        fields.insert("terrain".into(), json!(g));
    }
}

/// The lines describing a walk's perturbations, for the text output.
pub(crate) fn lines(cfg: &WalkConfig, noise: Option<&StateNoise>) -> Vec<String> {
    let mut v = Vec::new();
    if let Some(n) = noise {
        v.push(format!(
            "  measurement noise: sigma_q = {:?} rad, sigma_dq = {:?} rad/s (clipped at ±3σ, seed {})",
            n.sigma_q, n.sigma_dq, n.seed
        ));
    }
    if let Some(p) = &cfg.push {
        v.push(format!(
            "  push: {} N·s at the hip, {} s into step {} (a {} ms pulse of {:.0} N)",
            p.impulse,
            p.t,
            p.step,
            p.duration * 1e3,
            p.impulse / p.duration
        ));
    }
    if let Some(g) = &cfg.terrain {
        v.push(format!(
            "  terrain: footfalls within ±{} m (seed {})",
            g.amplitude, g.seed
        ));
    }
    v
}

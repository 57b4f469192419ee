//! The perturbation flags every walking command takes: measurement noise (`--noise-q`,
//! `--noise-dq`, `--noise-seed`), an impulsive push at the hip (`--push`, `--push-at`) and
//! uneven ground (`--terrain`, `--terrain-seed`); the constant hip force is `--hip-force`
//! (see [`crate::cmd::walk::OutputArgs`]).

use anyhow::Result;
use biped_app::Perturbations;
use biped_control::estimator::EkfSettings;
use biped_sim::disturbance::StateNoise;
use biped_sim::WalkConfig;
use serde_json::json;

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

//! Internal perturbation of report §3.5.1: noise on the joint state the controller measures,
//! or on the true state after each impact.
//!
//! [`NoisyController`] wraps any [`Controller`] and hands it `x + n(t)` instead of `x`, with
//! `n` Gaussian per component (`σ_q` on the angles, `σ_q̇` on the velocities), clipped at
//! `±clip·σ` (the report: ±3σ). Samples are drawn at a fixed rate (1 kHz by default) and
//! interpolated linearly between them, so that the measured state is a continuous function of
//! time within a step, as the [`Controller`] contract and the adaptive integrator require.
//! The samples of step `k` come from their own ChaCha8 stream `(seed, k)`: a run is
//! reproducible and does not depend on how often the integrator evaluates the controller.
//!
//! [`StateNoise::impact_sample`] is one draw per step, which the walker adds to the true
//! post-impact state when [`WalkConfig::impact_noise`](crate::WalkConfig::impact_noise) is set.
//!
//! External perturbations of the plant, beside the constant hip force of §3.5.1
//! ([`WalkConfig::hip_force`](crate::WalkConfig::hip_force)): an impulsive [`Push`] at the hip
//! and [`Terrain`] whose height changes at every footfall.

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::control::{Controller, State};

/// Measurement noise on the joint state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StateNoise {
    /// Standard deviations of the angle noise (rad).
    pub sigma_q: [f64; 3],
    /// Standard deviations of the velocity noise (rad/s).
    pub sigma_dq: [f64; 3],
    /// Clip at `±clip·σ` (3 in the report).
    pub clip: f64,
    /// Sample period (s).
    pub period: f64,
    /// Seed of the streams.
    pub seed: u64,
}

impl StateNoise {
    /// Noise `σ_q`, `σ_q̇`, clipped at ±3σ, sampled at 1 kHz.
    pub fn new(sigma_q: [f64; 3], sigma_dq: [f64; 3], seed: u64) -> Self {
        StateNoise {
            sigma_q,
            sigma_dq,
            clip: 3.0,
            period: 1e-3,
            seed,
        }
    }

    /// The same noise with every σ multiplied by `s`.
    pub fn scaled(&self, s: f64) -> Self {
        StateNoise {
            sigma_q: self.sigma_q.map(|v| v * s),
            sigma_dq: self.sigma_dq.map(|v| v * s),
            ..*self
        }
    }

    /// The perturbation of the post-impact state ending step `step` (its own stream, apart
    /// from the measurement noise's).
    pub fn impact_sample(&self, step: usize) -> State {
        let mut rng = ChaCha8Rng::seed_from_u64(self.noise_seed_for_impacts());
        rng.set_stream(step as u64);
        let (c, sigma) = (self.clip, self.sigma());
        State::from_fn(|j, _| {
            let z: f64 = StandardNormal.sample(&mut rng);
            z.clamp(-c, c) * sigma[j]
        })
    }

    fn noise_seed_for_impacts(&self) -> u64 {
        self.seed ^ 0x9E37_79B9_7F4A_7C15
    }

    fn sigma(&self) -> [f64; 6] {
        let (q, d) = (self.sigma_q, self.sigma_dq);
        [q[0], q[1], q[2], d[0], d[1], d[2]]
    }

    /// Checks that the σ are finite and ≥ 0, the clip and period finite and > 0.
    pub fn check(&self) -> Result<(), DisturbanceError> {
        if self.sigma().iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(DisturbanceError::NoiseSigma);
        }
        if !(self.clip.is_finite() && self.clip > 0.0) {
            return Err(DisturbanceError::NoiseClip(self.clip));
        }
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(DisturbanceError::NoisePeriod(self.period));
        }
        Ok(())
    }
}

/// An impulsive horizontal push at the hip: the force `impulse / duration` (N, + forwards)
/// for `duration` seconds from `t` seconds into step `step` (1-based), on top of the constant
/// hip force. A short pulse rather than a jump of q̇, so that every integrator meets it as a
/// force; as `duration → 0` it changes the generalised momentum by `J_hip,xᵀ·impulse`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Push {
    /// Impulse (N·s, + forwards).
    pub impulse: f64,
    /// The step it acts in (1-based).
    pub step: usize,
    /// Start within that step (s).
    pub t: f64,
    /// Length of the pulse (s).
    pub duration: f64,
}

impl Push {
    /// The default pulse length (s): 10 ms, ten 1 ms control ticks.
    pub const DURATION: f64 = 0.01;

    /// A push of `impulse` N·s at `t` s into step `step`, over [`Push::DURATION`].
    pub fn new(impulse: f64, step: usize, t: f64) -> Self {
        Push {
            impulse,
            step,
            t,
            duration: Self::DURATION,
        }
    }

    /// The push's force (N) at time `t` of step `step` (1-based).
    #[inline(always)]
    pub fn force(&self, step: usize, t: f64) -> f64 {
        if step == self.step && t >= self.t && t < self.t + self.duration {
            self.impulse / self.duration
        } else {
            0.0
        }
    }

    /// Checks the impulse is finite, the step ≥ 1, the start finite and ≥ 0, the length > 0.
    pub fn check(&self) -> Result<(), DisturbanceError> {
        if !self.impulse.is_finite() {
            return Err(DisturbanceError::PushImpulse(self.impulse));
        }
        if self.step == 0 {
            return Err(DisturbanceError::PushStep);
        }
        if !(self.t.is_finite() && self.t >= 0.0) {
            return Err(DisturbanceError::PushTime(self.t));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(DisturbanceError::PushDuration(self.duration));
        }
        Ok(())
    }
}

/// Uneven ground: the footfall of step `k` lands at height `h_k`, uniform in
/// `[−amplitude, amplitude]` from the ChaCha8 stream `(seed, k)`, with `h_0 = 0` under the
/// first stance foot. Step `k`'s touchdown event is `z_swf = ground + h_k − h_(k−1)` in the
/// stance-foot frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Terrain {
    /// Largest height change from the first stance foot's level (m).
    pub amplitude: f64,
    /// Seed of the heights.
    pub seed: u64,
}

impl Terrain {
    /// Height (m) of the footfall of step `step` (1-based; 0 is the first stance foot).
    pub fn height(&self, step: usize) -> f64 {
        if step == 0 || self.amplitude == 0.0 {
            return 0.0;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(step as u64);
        let u: f64 = rand_distr::Uniform::new_inclusive(-1.0, 1.0)
            .map(|d| d.sample(&mut rng))
            .unwrap_or(0.0);
        u * self.amplitude
    }

    /// The rise (m) from step `step`'s stance foot to its footfall.
    pub fn rise(&self, step: usize) -> f64 {
        self.height(step) - self.height(step.saturating_sub(1))
    }

    /// Checks the amplitude is finite and ≥ 0.
    pub fn check(&self) -> Result<(), DisturbanceError> {
        if !(self.amplitude.is_finite() && self.amplitude >= 0.0) {
            return Err(DisturbanceError::TerrainAmplitude(self.amplitude));
        }
        Ok(())
    }
}

/// A [`StateNoise`], [`Push`] or [`Terrain`] out of its domain: the quantity at fault and
/// its value.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DisturbanceError {
    /// A standard deviation of the noise is negative or not finite.
    #[error("noise standard deviations must be finite and >= 0")]
    NoiseSigma,
    /// The noise's clip (in σ) is not finite and > 0.
    #[error("noise clip {0} must be finite and > 0")]
    NoiseClip(f64),
    /// The noise's sample period (s) is not finite and > 0.
    #[error("noise period {0} must be finite and > 0")]
    NoisePeriod(f64),
    /// The push's impulse (N·s) is not finite.
    #[error("push impulse {0} must be finite")]
    PushImpulse(f64),
    /// The push's step is 0 (steps are 1-based).
    #[error("push step must be at least 1")]
    PushStep,
    /// The push's start within its step (s) is not finite and >= 0.
    #[error("push time {0} must be finite and >= 0")]
    PushTime(f64),
    /// The push's length (s) is not finite and > 0.
    #[error("push duration {0} must be finite and > 0")]
    PushDuration(f64),
    /// The terrain's amplitude (m) is not finite and >= 0.
    #[error("terrain amplitude {0} must be finite and >= 0")]
    TerrainAmplitude(f64),
}

/// A controller that measures the state through [`StateNoise`].
#[derive(Debug, Clone)]
pub struct NoisyController<C> {
    inner: C,
    noise: StateNoise,
    sigma: [f64; 6],
    rng: ChaCha8Rng,
    /// Noise samples of the current step, drawn on demand.
    samples: Vec<[f64; 6]>,
    step: usize,
}

impl<C: Controller> NoisyController<C> {
    /// Wraps `inner`.
    pub fn new(inner: C, noise: StateNoise) -> Self {
        NoisyController {
            inner,
            sigma: noise.sigma(),
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            noise,
            samples: Vec::with_capacity(2048),
            step: usize::MAX,
        }
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    fn start_step(&mut self, step: usize) {
        self.step = step;
        self.rng = ChaCha8Rng::seed_from_u64(self.noise.seed);
        self.rng.set_stream(step as u64);
        self.samples.clear();
    }

    /// Sample `i` of the current step (drawn in order, so it depends only on `(seed, step, i)`).
    fn sample(&mut self, i: usize) -> [f64; 6] {
        while self.samples.len() <= i {
            let c = self.noise.clip;
            let n: [f64; 6] = std::array::from_fn(|j| {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                z.clamp(-c, c) * self.sigma[j]
            });
            self.samples.push(n);
        }
        self.samples[i]
    }

    /// The noise at time `t` of the current step.
    fn at(&mut self, t: f64) -> State {
        let s = (t / self.noise.period).max(0.0);
        // Bounded: a step lasts at most the walk's timeout.
        let i = (s as usize).min(1 << 24);
        let th = s - i as f64;
        let (a, b) = (self.sample(i), self.sample(i + 1));
        State::from_fn(|j, _| a[j] + (b[j] - a[j]) * th)
    }
}

impl<C: Controller> Controller for NoisyController<C> {
    fn reset(&mut self, step: usize, x0: &State) {
        self.start_step(step);
        self.inner.reset(step, x0);
    }

    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        if step != self.step {
            self.start_step(step);
        }
        let measured = x + self.at(t);
        self.inner.control(t, &measured, step)
    }

    fn on_impact(&mut self, step: usize, x_plus: &State) {
        self.start_step(step);
        self.inner.on_impact(step, x_plus);
    }

    fn period(&self, step: usize) -> Option<f64> {
        self.inner.period(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::FnController;

    /// The measured state minus the true one, as the inner controller saw it.
    fn seen(noise: StateNoise, t: f64, step: usize) -> [f64; 6] {
        let mut got = [0.0; 6];
        let inner = FnController(|_t: f64, x: &State, _s: usize| {
            got = std::array::from_fn(|i| x[i]);
            Vector2::zeros()
        });
        let mut c = NoisyController::new(inner, noise);
        c.reset(0, &State::zeros());
        c.control(t, &State::zeros(), step);
        drop(c);
        got
    }

    #[test]
    fn reproducible_clipped_and_continuous() {
        let noise = StateNoise::new([0.1, 0.15, 0.1], [3.0, 2.0, 1.2], 7);
        // The same (seed, step, t) gives the same noise whatever was asked before.
        let a = seen(noise, 0.0123, 2);
        let b = seen(noise, 0.0123, 2);
        assert_eq!(a, b);
        assert_ne!(a, seen(noise, 0.0123, 3));
        assert_ne!(a, seen(StateNoise { seed: 8, ..noise }, 0.0123, 2));
        // Within ±3σ, and zero σ means no noise.
        let sigma = noise.sigma();
        for k in 0..2000 {
            let n = seen(noise, k as f64 * 1e-3, 1);
            for j in 0..6 {
                assert!(n[j].abs() <= 3.0 * sigma[j] + 1e-15, "{j}: {}", n[j]);
            }
        }
        assert_eq!(seen(noise.scaled(0.0), 0.5, 1), [0.0; 6]);
        // Linear between samples: the midpoint is the mean of its neighbours.
        let (l, r, m) = (
            seen(noise, 0.010, 1),
            seen(noise, 0.011, 1),
            seen(noise, 0.0105, 1),
        );
        for j in 0..6 {
            assert!((m[j] - 0.5 * (l[j] + r[j])).abs() < 1e-12);
        }
    }
}

//! The perturbation tests of report §3.5.1 for any controller: the largest joint-state noise
//! and the largest constant horizontal hip force (each direction) it survives for `steps`
//! steps.
//!
//! * **Noise** ([`NoisyController`]): `σ = s·σ_ref` with the report's `σ_ref`
//!   (`σ_q = [0.1, 0.15, 0.1]` rad, `σ_q̇ = [3, 2, 1.2]` rad/s, clipped at ±3σ) on the angles
//!   only, the velocities only, and both; a scale `s` passes when the walk completes for every
//!   seed. The largest passing `s` is found by bisection on `[0, s_max]`. The same levels
//!   are also tried as a perturbation of the true post-impact state of every step
//!   ([`WalkConfig::impact_noise`]).
//! * **Hip force** ([`WalkConfig::hip_force`]): bisection on `[0, F_max]` forwards and
//!   `[−F_max, 0]` backwards.
//!
//! [`suite`] is the wider test of every controller: noise on angles and velocities together
//! (`noise_scale`), hip force each way, an impulsive [`Push`] at the hip at a random step,
//! phase and direction (`push_max`), and ground whose height changes at every footfall
//! (`terrain_max`), with the walks of each level run in parallel.
//!
//! Bisection assumes that survival is monotone in the perturbation; the result is the largest
//! value found to pass, within `range·2⁻ⁱᵗᵉʳᵃᵗᶦᵒⁿˢ`. A controller that does not complete the
//! unperturbed walk gets zeros.

use biped_dynamics::Model;
use biped_sim::control::{Controller, State};
use biped_sim::disturbance::{NoisyController, Push, StateNoise, Terrain};
use biped_sim::{Walk, WalkConfig, WalkError, Walker};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The report's noise levels: `σ_q` (rad) and `σ_q̇` (rad/s) its iLQR controller survived.
pub const REPORT_SIGMA_Q: [f64; 3] = [0.1, 0.15, 0.1];
/// See [`REPORT_SIGMA_Q`].
pub const REPORT_SIGMA_DQ: [f64; 3] = [3.0, 2.0, 1.2];
/// The report's hip-force range (N) for its iLQR controller.
pub const REPORT_FORCE: [f64; 2] = [-51.0, 18.0];

/// Settings of the tests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessSettings {
    /// Steps each walk must complete.
    pub steps: usize,
    /// Noise seeds; a noise level passes when every seed's walk completes.
    pub seeds: Vec<u64>,
    /// Bisection iterations.
    pub iterations: usize,
    /// Upper end of the noise scale.
    pub max_scale: f64,
    /// Upper end of |F| (N).
    pub max_force: f64,
    /// The walk (integrator, …); `steps` and `hip_force` are set by the tests.
    #[serde(skip)]
    pub walk: WalkConfig,
}

impl Default for RobustnessSettings {
    fn default() -> Self {
        RobustnessSettings {
            steps: 30,
            seeds: (1..=5).collect(),
            iterations: 10,
            max_scale: 4.0,
            max_force: 200.0,
            walk: WalkConfig::default(),
        }
    }
}

/// The largest perturbations survived.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Limits {
    /// Whether the unperturbed walk completes.
    pub nominal: bool,
    /// Largest scale of `σ_ref` on the angles alone.
    pub angle_scale: f64,
    /// Largest scale of `σ_ref` on the velocities alone.
    pub velocity_scale: f64,
    /// Largest scale of `σ_ref` on both.
    pub both_scale: f64,
    /// Largest scale of `σ_ref` added to the true post-impact state of every step (angles
    /// and velocities).
    pub impact_scale: f64,
    /// Largest backward force (N, ≤ 0).
    pub force_backward: f64,
    /// Largest forward force (N, ≥ 0).
    pub force_forward: f64,
    /// Walks run.
    pub walks: usize,
}

impl Limits {
    /// `σ_q` of a noise scale.
    pub fn sigma_q(scale: f64) -> [f64; 3] {
        REPORT_SIGMA_Q.map(|v| v * scale)
    }

    /// `σ_q̇` of a noise scale.
    pub fn sigma_dq(scale: f64) -> [f64; 3] {
        REPORT_SIGMA_DQ.map(|v| v * scale)
    }
}

/// Largest `v ∈ [0, hi]` with `pass(v)`, by bisection (`pass(0)` assumed).
fn largest(hi: f64, iterations: usize, mut pass: impl FnMut(f64) -> bool) -> f64 {
    if pass(hi) {
        return hi;
    }
    let (mut lo, mut hi) = (0.0, hi);
    for _ in 0..iterations {
        let mid = 0.5 * (lo + hi);
        if pass(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The walks of the tests, with one buffer.
struct Tester<'a, M: Model, C, P> {
    ctrl: &'a mut C,
    x0: State,
    cfg: WalkConfig,
    walk: Walk,
    walks: usize,
    progress: P,
    _model: std::marker::PhantomData<M>,
}

impl<M: Model, C: Controller, P: FnMut(usize)> Tester<'_, M, C, P> {
    /// Whether the walk with `noise` and hip force `force` completes.
    fn completes(&mut self, noise: Option<StateNoise>, force: f64) -> bool {
        self.completes_with(
            noise,
            WalkConfig {
                hip_force: force,
                ..self.cfg
            },
        )
    }

    /// Largest scale of `σ_ref` on the post-impact state passing every seed.
    fn impact_limit(&mut self, s: &RobustnessSettings) -> f64 {
        largest(s.max_scale, s.iterations, |scale| {
            s.seeds.iter().all(|&seed| {
                let noise = StateNoise::new(Limits::sigma_q(scale), Limits::sigma_dq(scale), seed);
                let cfg = WalkConfig {
                    impact_noise: Some(noise),
                    ..self.cfg
                };
                self.completes_with(None, cfg)
            })
        })
    }

    fn completes_with(&mut self, noise: Option<StateNoise>, cfg: WalkConfig) -> bool {
        // The configuration was validated; finite forces and σ keep it valid.
        let Ok(walker) = Walker::<M>::new(cfg) else {
            return false;
        };
        match noise {
            Some(n) => {
                let mut noisy = NoisyController::new(&mut *self.ctrl, n);
                walker.run_into(&self.x0, &mut noisy, &mut self.walk);
            }
            None => walker.run_into(&self.x0, self.ctrl, &mut self.walk),
        }
        self.walks += 1;
        (self.progress)(self.walks);
        self.walk.outcome.is_completed()
    }

    /// Largest scale of `σ_ref` (masked to the angles and/or the velocities) passing every seed.
    fn noise_limit(&mut self, s: &RobustnessSettings, angles: bool, velocities: bool) -> f64 {
        let (mq, md) = (f64::from(u8::from(angles)), f64::from(u8::from(velocities)));
        largest(s.max_scale, s.iterations, |scale| {
            s.seeds.iter().all(|&seed| {
                let noise = StateNoise::new(
                    Limits::sigma_q(scale * mq),
                    Limits::sigma_dq(scale * md),
                    seed,
                );
                self.completes(Some(noise), 0.0)
            })
        })
    }
}

/// Runs the tests of `controller` from `x0` on model `M`; `progress` is called after every
/// walk with the number done. The controller is reused from walk to walk (its `reset` starts
/// each one).
pub fn limits<M: Model, C: Controller>(
    controller: &mut C,
    x0: &State,
    settings: &RobustnessSettings,
    progress: impl FnMut(usize),
) -> Result<Limits, WalkError> {
    let cfg = WalkConfig {
        steps: settings.steps,
        output_period: None,
        hip_force: 0.0,
        ..settings.walk
    };
    Walker::<M>::new(cfg)?;
    if !(settings.max_scale.is_finite() && settings.max_force.is_finite()) {
        return Err(WalkError::Invalid {
            name: "max_scale/max_force",
            value: f64::NAN,
            reason: "must be finite",
        });
    }
    let mut t = Tester::<M, C, _> {
        ctrl: controller,
        x0: *x0,
        cfg,
        walk: Walk::with_capacity(&cfg),
        walks: 0,
        progress,
        _model: std::marker::PhantomData,
    };
    let mut l = Limits {
        nominal: t.completes(None, 0.0),
        angle_scale: 0.0,
        velocity_scale: 0.0,
        both_scale: 0.0,
        impact_scale: 0.0,
        force_backward: 0.0,
        force_forward: 0.0,
        walks: 0,
    };
    if l.nominal {
        l.angle_scale = t.noise_limit(settings, true, false);
        l.velocity_scale = t.noise_limit(settings, false, true);
        l.both_scale = t.noise_limit(settings, true, true);
        l.impact_scale = t.impact_limit(settings);
        let (max, it) = (settings.max_force, settings.iterations);
        l.force_forward = largest(max, it, |f| t.completes(None, f));
        l.force_backward = -largest(max, it, |f| t.completes(None, -f));
    }
    l.walks = t.walks;
    Ok(l)
}

/// Settings of [`suite`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SuiteSettings {
    /// Steps each walk must complete.
    pub steps: usize,
    /// Seeds of the noise, the push and the terrain; a level passes when every seed's walk
    /// completes.
    pub seeds: Vec<u64>,
    /// Bisection iterations per limit.
    pub iterations: usize,
    /// Upper end of the noise scale (multiples of the report's σ).
    pub max_scale: f64,
    /// Upper end of |F| (N).
    pub max_force: f64,
    /// Upper end of the push impulse (N·s).
    pub max_push: f64,
    /// Upper end of the terrain amplitude (m).
    pub max_terrain: f64,
    /// The walk (integrator, …); `steps` and the perturbations are set by the tests.
    #[serde(skip)]
    pub walk: WalkConfig,
}

impl Default for SuiteSettings {
    fn default() -> Self {
        SuiteSettings {
            steps: 30,
            seeds: (1..=5).collect(),
            iterations: 8,
            max_scale: 4.0,
            max_force: 200.0,
            max_push: 40.0,
            max_terrain: 0.02,
            walk: WalkConfig::default(),
        }
    }
}

/// The largest perturbations a controller survives in every seed's walk, from [`suite`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SuiteLimits {
    /// Whether the unperturbed walk completes (all limits are 0 when it does not).
    pub nominal: bool,
    /// Largest multiple of the report's σ (angles and velocities together).
    pub noise_scale: f64,
    /// Largest backward constant hip force (N, ≤ 0).
    pub hip_force_min: f64,
    /// Largest forward constant hip force (N, ≥ 0).
    pub hip_force_max: f64,
    /// Largest push impulse (N·s) at every seed's step, phase and direction.
    pub push_max: f64,
    /// Largest terrain amplitude (m): footfall heights uniform in ±this.
    pub terrain_max: f64,
    /// Mean step duration of the unperturbed walk (s), which places the pushes.
    pub step_duration: f64,
    /// Walks run.
    pub walks: usize,
}

/// The push of `seed` with impulse magnitude `impulse`: in a step uniform in `3..=10` (within
/// the walk's `steps`), starting uniformly in the first 80 % of a step of `duration` s,
/// forwards or backwards with equal odds.
pub fn push_of(seed: u64, impulse: f64, steps: usize, duration: f64) -> Push {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xD1B5_4A32_D192_ED03);
    let (lo, hi) = (3.min(steps), 10.min(steps));
    let step = rng.random_range(lo.max(1)..=hi.max(1));
    let t = rng.random_range(0.0..0.8) * duration.max(Push::DURATION);
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    Push::new(sign * impulse, step, t)
}

/// A perturbation level: the walk and noise of each seed.
type Level<'a> = dyn Fn(u64) -> (WalkConfig, Option<StateNoise>) + Sync + 'a;

/// Controllers built on demand and reused, one per walk running at a time.
struct Pool<C, F> {
    make: F,
    free: Mutex<Vec<C>>,
}

impl<C: Controller, F: Fn() -> C> Pool<C, F> {
    fn with<R>(&self, f: impl FnOnce(&mut C) -> R) -> R {
        let taken = self.free.lock().map(|mut v| v.pop()).unwrap_or(None);
        let mut c = taken.unwrap_or_else(|| (self.make)());
        let r = f(&mut c);
        if let Ok(mut v) = self.free.lock() {
            v.push(c);
        }
        r
    }
}

/// Runs the perturbation suite of the controllers `make` builds, from `x0` on model `M`:
/// noise (the report's σ scaled, on the measured state), hip force each way, pushes and
/// terrain, each level's seeds walked in parallel. `progress` is called after every walk with
/// the number done. A controller that does not complete the unperturbed walk gets zeros.
pub fn suite<M, C, F>(
    make: F,
    x0: &State,
    settings: &SuiteSettings,
    progress: impl Fn(usize) + Sync,
) -> Result<SuiteLimits, WalkError>
where
    M: Model,
    C: Controller + Send,
    F: Fn() -> C + Sync,
{
    let s = settings;
    let cfg = WalkConfig {
        steps: s.steps,
        output_period: None,
        hip_force: 0.0,
        push: None,
        terrain: None,
        impact_noise: None,
        ..s.walk
    };
    Walker::<M>::new(cfg)?;
    for (name, v) in [
        ("max_scale", s.max_scale),
        ("max_force", s.max_force),
        ("max_push", s.max_push),
        ("max_terrain", s.max_terrain),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(WalkError::Invalid {
                name,
                value: v,
                reason: "must be finite and >= 0",
            });
        }
    }
    let pool = Pool {
        make,
        free: Mutex::new(Vec::new()),
    };
    let walks = AtomicUsize::new(0);
    let run = |cfg: WalkConfig, noise: Option<StateNoise>| -> Walk {
        let mut walk = Walk::with_capacity(&cfg);
        if let Ok(walker) = Walker::<M>::new(cfg) {
            pool.with(|c| match noise {
                Some(n) => walker.run_into(x0, &mut NoisyController::new(&mut *c, n), &mut walk),
                None => walker.run_into(x0, c, &mut walk),
            });
        }
        progress(walks.fetch_add(1, Ordering::Relaxed) + 1);
        walk
    };
    let passes =
        |cfg: WalkConfig, noise: Option<StateNoise>| run(cfg, noise).outcome.is_completed();
    let nominal = run(cfg, None);
    let mut l = SuiteLimits {
        nominal: nominal.outcome.is_completed(),
        noise_scale: 0.0,
        hip_force_min: 0.0,
        hip_force_max: 0.0,
        push_max: 0.0,
        terrain_max: 0.0,
        step_duration: 0.0,
        walks: 0,
    };
    if l.nominal {
        let n = nominal.steps.len().max(1) as f64;
        l.step_duration = nominal.steps.iter().map(|r| r.duration).sum::<f64>() / n;
        let it = s.iterations;
        let every_seed = |level: &Level| {
            s.seeds.par_iter().all(|&seed| {
                let (c, noise) = level(seed);
                passes(c, noise)
            })
        };
        l.noise_scale = largest(s.max_scale, it, |scale| {
            every_seed(&|seed| {
                let sq = Limits::sigma_q(scale);
                (
                    cfg,
                    Some(StateNoise::new(sq, Limits::sigma_dq(scale), seed)),
                )
            })
        });
        let (fwd, back) = rayon::join(
            || {
                largest(s.max_force, it, |f| {
                    passes(
                        WalkConfig {
                            hip_force: f,
                            ..cfg
                        },
                        None,
                    )
                })
            },
            || {
                largest(s.max_force, it, |f| {
                    passes(
                        WalkConfig {
                            hip_force: -f,
                            ..cfg
                        },
                        None,
                    )
                })
            },
        );
        (l.hip_force_max, l.hip_force_min) = (fwd, -back);
        let duration = l.step_duration;
        l.push_max = largest(s.max_push, it, |p| {
            every_seed(&|seed| {
                let push = push_of(seed, p, s.steps, duration);
                (
                    WalkConfig {
                        push: Some(push),
                        ..cfg
                    },
                    None,
                )
            })
        });
        l.terrain_max = largest(s.max_terrain, it, |m| {
            every_seed(&|seed| {
                let terrain = Terrain { amplitude: m, seed };
                (
                    WalkConfig {
                        terrain: Some(terrain),
                        ..cfg
                    },
                    None,
                )
            })
        });
    }
    l.walks = walks.load(Ordering::Relaxed);
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::largest;

    #[test]
    fn bisection_finds_the_threshold() {
        let v = largest(10.0, 30, |x| x <= 3.7);
        assert!((v - 3.7).abs() < 1e-7 && v <= 3.7, "{v}");
        assert_eq!(largest(10.0, 30, |x| x <= 20.0), 10.0);
        assert_eq!(largest(10.0, 30, |x| x == 0.0), 0.0);
    }
}

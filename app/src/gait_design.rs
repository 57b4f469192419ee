//! Gait design by the direct method: the standard controller tuned at a fixed point of its
//! step map with stability as a constraint ([`biped_control::tune::newton`]), from the
//! seeds a request names or from the catalogue's gaits nearest the target.

use biped_control::poincare::{analytic_linearisation, spectral_radius};
use biped_control::tune::newton::analysis_config;
use biped_control::tune::{tune_fixed_point, FixedPointTune, NewtonTuneSettings};
use biped_dynamics::Model;
use biped_sim::params::{row, row_names, Criterion};
use biped_sim::{Metrics, WalkConfig, WalkParams, Walker};
use serde::Serialize;

use crate::catalogue::STANDARD_PRESETS;

/// Steps walked from a seed's x0 before its last post-impact state starts the search.
pub const SEED_STEPS: usize = 10;

/// Walking seeds searched from, nearest first: a target that the nearest few do not reach
/// with a stable gait is out of reach of the farther ones too, in practice, and each search
/// that ends short costs its whole continuation.
pub const MAX_SEEDS: usize = 3;

/// A seed tried, and how it ended.
#[derive(Debug, Clone, Serialize)]
pub struct SeedTried {
    /// The seed's name.
    pub seed: String,
    /// Its criterion after [`SEED_STEPS`] steps (`None`: it does not walk them).
    pub start_value: Option<f64>,
    /// Whether the target was reached with a stable fixed point from it.
    pub reached_stable: bool,
    /// Why its search stopped.
    pub stop: String,
}

/// The result of [`design`].
#[derive(Debug, Clone, Serialize)]
pub struct Designed {
    /// The gait: the first seed's result that reached the target with a stable fixed point,
    /// else the one nearest the target among the stable ones, else the nearest of all.
    pub tune: FixedPointTune,
    /// The seed it came from.
    pub seed: String,
    /// Every seed tried, in order.
    pub tried: Vec<SeedTried>,
}

/// The catalogue's standard-controller gaits (Table 1's rows, the matched presets), by name.
pub fn catalogue_seeds() -> Vec<(String, WalkParams)> {
    let mut v: Vec<(String, WalkParams)> = row_names()
        .into_iter()
        .filter_map(|n| row(n).map(|r| (n.to_string(), r.params())))
        .collect();
    for (name, file, text) in STANDARD_PRESETS {
        if let Ok(p) = WalkParams::from_toml(text, std::path::Path::new(file)) {
            v.push((name.to_string(), p));
        }
    }
    v
}

/// Why a gait does not settle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettleError {
    /// The walk's configuration (the hip force).
    #[error("{0}")]
    Config(biped_sim::WalkError),
    /// The walk that does not complete [`SEED_STEPS`] steps: its outcome.
    #[error("{0}")]
    Walk(biped_sim::Outcome),
}

/// The gait `p` walked [`SEED_STEPS`] steps under `hip_force`: its parameters from the last
/// post-impact state (near its cycle), with the walk's metrics; the walk's outcome when it
/// does not complete them.
pub fn settle<M: Model>(
    p: &WalkParams,
    hip_force: f64,
) -> Result<(WalkParams, Metrics), SettleError> {
    let walker = Walker::<M>::new(WalkConfig {
        steps: SEED_STEPS,
        hip_force,
        ..WalkConfig::default()
    })
    .map_err(SettleError::Config)?;
    let walk = walker.run(&p.x0(), &mut p.controller.build());
    match walk.steps.last() {
        Some(last) if walk.outcome.is_completed() => {
            let x = last.x_plus;
            let settled = WalkParams::new([x[0], x[1], x[2]], [x[3], x[4], x[5]], p.controller);
            Ok((settled, Metrics::of(&walk)))
        }
        _ => Err(SettleError::Walk(walk.outcome)),
    }
}

/// The spectral radius of the step map of `p`'s gains at `p`'s `x0` under `hip_force` (the
/// analysis's integrator, the analytic linearisation); `None` when the step fails.
pub fn spectral_radius_at<M: Model>(p: &WalkParams, hip_force: f64) -> Option<f64> {
    let mut c = p.controller.build();
    analytic_linearisation::<M, _>(&analysis_config(hip_force), &mut c, &p.x0())
        .ok()
        .map(|(a, _)| spectral_radius(&a))
}

/// Tunes for `criterion = target` from `seeds` (tried nearest-first by their criterion after
/// [`SEED_STEPS`] steps; the first to reach the target with a stable fixed point ends the
/// search; at most [`MAX_SEEDS`] walking seeds are searched from). `None` when no seed
/// walks.
pub fn design<M: Model>(
    criterion: Criterion,
    target: f64,
    seeds: &[(String, WalkParams)],
    hip_force: f64,
    settings: &NewtonTuneSettings,
) -> Option<Designed> {
    let mut settled: Vec<(String, Option<(WalkParams, f64)>)> = seeds
        .iter()
        .map(|(n, p)| {
            let s = settle::<M>(p, hip_force).ok();
            (n.clone(), s.map(|(p, m)| (p, criterion.measure(&m))))
        })
        .collect();
    settled.sort_by(|a, b| {
        let d = |s: &Option<(WalkParams, f64)>| {
            s.as_ref().map_or(f64::INFINITY, |x| (x.1 - target).abs())
        };
        d(&a.1).total_cmp(&d(&b.1))
    });
    let mut tried = Vec::new();
    let mut best: Option<(FixedPointTune, String)> = None;
    let rank = |t: &FixedPointTune| (!(t.reached && t.stable), !t.stable, t.relative_error.abs());
    let mut searched = 0;
    for (name, s) in settled {
        if searched == MAX_SEEDS {
            break;
        }
        let Some((p, value)) = s else {
            tried.push(SeedTried {
                seed: name,
                start_value: None,
                reached_stable: false,
                stop: format!("does not walk {SEED_STEPS} steps"),
            });
            continue;
        };
        searched += 1;
        let Some(t) =
            tune_fixed_point::<M>(criterion, target, &p, analysis_config(hip_force), settings)
        else {
            continue;
        };
        let done = t.reached && t.stable;
        tried.push(SeedTried {
            seed: name.clone(),
            start_value: Some(value),
            reached_stable: done,
            stop: t.stop.clone(),
        });
        let better = best.as_ref().is_none_or(|(b, _)| rank(&t) < rank(b));
        if better {
            best = Some((t, name));
        }
        if done {
            break;
        }
    }
    let (tune, seed) = best?;
    Some(Designed { tune, seed, tried })
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_dynamics::DefaultModel as M;

    #[test]
    fn the_catalogue_seeds_reach_1_5_hz_with_a_stable_gait() {
        let s = NewtonTuneSettings {
            cot_iterations: 2,
            ..NewtonTuneSettings::default()
        };
        let d = design::<M>(Criterion::Frequency, 1.5, &catalogue_seeds(), 0.0, &s).unwrap();
        assert!(d.tune.reached && d.tune.stable, "{d:?}");
        assert!(d.tune.relative_error.abs() <= 1e-6, "{d:?}");
        // Tried nearest-first: the seed that worked is the first that walks or a later one
        // after failures, each recorded.
        assert_eq!(d.tried.last().unwrap().seed, d.seed);
        assert!(d.tried.iter().rev().skip(1).all(|t| !t.reached_stable));
    }
}

//! `biped tune`'s flags parsed into the application layer's [`TuneRequest`], which checks
//! their values.

use super::*;
use anyhow::Context;

/// A whole number of `flag` (its range is the request's rule).
fn whole(flag: &str, text: &str, min: u64) -> Result<u64> {
    text.trim()
        .parse()
        .with_context(|| format!("{flag}: `{text}` is not a whole number >= {min}"))
}

/// A criterion clap has checked.
fn criterion(name: &str) -> Result<Criterion> {
    Ok(biped_app::tune::criterion(
        biped_app::Field::Criterion,
        name,
    )?)
}

/// The request of the flags (all but the batch sharding `--shard`, `--merge`, `--partial`).
pub(super) fn request(a: &Args) -> Result<TuneRequest> {
    let target = a
        .target
        .as_ref()
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .with_context(|| format!("--target: `{t}` is not a number"))
        })
        .transpose()?;
    Ok(TuneRequest {
        criterion: a.criterion.as_deref().map(criterion).transpose()?,
        target,
        sweep: a.sweep.as_deref().map(criterion).transpose()?,
        range: a.range.clone(),
        start: a.from.clone().map(TuneStart::Named),
        method: a
            .method
            .as_deref()
            .map(|m| biped_app::tune::TuneMethod::parse(biped_app::Field::TuneMethod, m))
            .transpose()?,
        max_rho: a.max_rho,
        starts: whole("--starts", &a.starts, 1)?,
        steps: whole("--steps", &a.steps, 1)?,
        seed: a
            .seed
            .trim()
            .parse::<u64>()
            .with_context(|| format!("--seed: `{}` is not a whole number >= 0", a.seed))?,
        max_evals: whole("--max-evals", &a.max_evals, 1)?,
        w1: a.w1,
        w2: a.w2,
        cycle_weight: a.cycle_weight,
        transient: a.transient,
        rho_weight: a.rho_weight,
        hip_force: a.hip_force,
        continuation: a.continuation,
        tolerance: a.tolerance,
        threads: a
            .threads
            .as_deref()
            .map(|t| whole("--threads", t, 1))
            .transpose()?,
        model: a.model.clone(),
        shard: Shard::ALL,
    })
}

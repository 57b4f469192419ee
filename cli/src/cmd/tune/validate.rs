//! Checks of `biped tune`'s flags and the settings they make.

use super::*;
use biped_control::limits;

pub(super) fn whole(flag: &str, text: &str, min: u64) -> Result<u64> {
    let v: u64 = text
        .trim()
        .parse()
        .with_context(|| format!("{flag}: `{text}` is not a whole number >= {min}"))?;
    if v < min {
        bail!("{flag}: must be at least {min}, got {v}");
    }
    Ok(v)
}

pub(super) fn nonneg(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag}: must be a finite number >= 0, got {v}");
    }
    Ok(v)
}

pub(super) fn criterion(name: &str) -> Criterion {
    criterion_from_name(name).expect("clap checked the name")
}

/// The start point: a Table 1 row or a parameters file.
pub(super) fn start_of(from: &str) -> Result<(WalkParams, String)> {
    if let Some(r) = row(from) {
        return Ok((r.params(), format!("Table 1 row {}", r.name)));
    }
    let path = Path::new(from);
    if !path.exists() && !from.contains(['/', '.']) {
        bail!(
            "--from: `{from}` is neither a Table 1 row ({}) nor an existing parameters file",
            row_names().join(", ")
        );
    }
    let p = args::standard_params("--from", "biped tune --from", path)?;
    Ok((p, format!("parameters file {}", path.display())))
}

/// The settings every mode shares.
pub(super) struct Common {
    pub(super) multistart: MultistartSettings,
    pub(super) spec_template: ObjectiveSpec,
    pub(super) tolerance: f64,
    pub(super) threads: Option<usize>,
}

pub(super) fn common(a: &Args, criterion: Criterion, target: f64) -> Result<Common> {
    let starts = whole("--starts", &a.starts, 1)?;
    if starts > limits::MAX_STARTS as u64 {
        bail!("--starts: at most {}, got {starts}", limits::MAX_STARTS);
    }
    let steps = whole("--steps", &a.steps, 1)?;
    if steps < 2 && !a.transient {
        bail!(
            "--steps: at least 2 when the gait is judged at its fixed point (the periodicity \
             residual compares the last two steps), got {steps}; or add --transient"
        );
    }
    if steps > limits::MAX_TUNE_STEPS as u64 {
        bail!("--steps: at most {}, got {steps}", limits::MAX_TUNE_STEPS);
    }
    let seed = a
        .seed
        .trim()
        .parse::<u64>()
        .with_context(|| format!("--seed: `{}` is not a whole number >= 0", a.seed))?;
    let max_evals = whole("--max-evals", &a.max_evals, 1)?;
    let threads = match &a.threads {
        Some(t) => {
            let n = whole("--threads", t, 1)?;
            let max = limits::max_threads();
            if n > max as u64 {
                bail!(
                    "--threads: at most {max} ({} per available CPU), got {n}",
                    limits::THREADS_PER_CPU
                );
            }
            Some(n as usize)
        }
        None => None,
    };
    let spec = ObjectiveSpec {
        w1: nonneg("--w1", a.w1)?,
        w2: nonneg("--w2", a.w2)?,
        cycle_weight: nonneg("--cycle-weight", a.cycle_weight)?,
        fixed_point: !a.transient,
        rho_weight: nonneg("--rho-weight", a.rho_weight)?,
        hip_force: finite("--hip-force", a.hip_force)?,
        ..ObjectiveSpec::new(criterion, target).with_steps(steps as usize)
    };
    if !(a.tolerance.is_finite() && a.tolerance > 0.0) {
        bail!(
            "--tolerance: must be a finite number > 0, got {}",
            a.tolerance
        );
    }
    Ok(Common {
        multistart: MultistartSettings {
            starts: starts as usize,
            seed,
            nm: NmSettings {
                max_evals,
                ..NmSettings::default()
            },
            continuation: nonneg("--continuation", a.continuation)?,
            ..MultistartSettings::default()
        },
        spec_template: spec,
        tolerance: a.tolerance,
        threads,
    })
}

/// `v` when it is a finite number, else an error naming `flag`.
fn finite(flag: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        bail!("{flag}: must be a finite number, got {v}")
    }
}

//! One tune: a criterion and a target.

use super::*;

use super::progress::Progress;

/// The start of a tune: `--from`, or the best Table 1 row for `spec`.
pub(super) fn resolve_start<M: Model>(
    spec: &ObjectiveSpec,
    from: Option<(WalkParams, String)>,
) -> Result<(WalkParams, String)> {
    match from {
        Some(f) => Ok(f),
        None => {
            let (r, e) = best_row::<M>(spec)?;
            Ok((
                r.params(),
                format!(
                    "Table 1 row {} (the lowest F of the rows, {:.4})",
                    r.name, e.value
                ),
            ))
        }
    }
}

pub(super) fn fmt_phi(p: &WalkParams) -> String {
    let g = p.controller.standard_gains().to_table();
    format!(
        "q0 = [{:.5}, {:.5}, {:.5}], dq0 = [{:.5}, {:.5}, {:.5}]; (k1P, k2P, k1D, k2D, alpha) = ({:.3}, {:.3}, {:.3}, {:.4}, {:.5})",
        p.q0[0], p.q0[1], p.q0[2], p.dq0[0], p.dq0[1], p.dq0[2], g[0], g[1], g[2], g[3], g[4]
    )
}

pub(super) fn run_single<M: Model>(
    a: &Args,
    c: &Common,
    target: f64,
    from: Option<(WalkParams, String)>,
) -> Result<()> {
    let spec = c.spec_template;
    let crit = spec.criterion;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/tune-{}-{target}.toml", crit.name())));
    // Before the search: an unwritable --out would lose it.
    crate::files::probe_file("--out", &out)?;
    let monitor = Arc::new(Monitor::new());
    let ms = &c.multistart;
    // From here on Ctrl-C and SIGTERM stop the search, which still writes its best so far.
    let progress = Progress::start(&monitor, a.json, &format!("{crit} {target}"));
    let tuned = resolve_start::<M>(&spec, from).and_then(|(start, from_label)| {
        let t = tune_target::<M>(&spec, &start, &Bounds::default(), ms, &monitor)?;
        Ok((t, from_label))
    });
    progress.finish();
    let (tuned, from_label) = tuned?;
    tuned.params.write(&out).context("--out")?;
    let s = single_summary(&spec, &tuned, &from_label, &out, ms);
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&s)?)?;
    } else {
        print_single(&spec, &tuned, &from_label, &out, ms)?;
    }
    Ok(())
}

pub(super) fn single_summary(
    spec: &ObjectiveSpec,
    t: &Tuned,
    from: &str,
    out: &Path,
    ms: &MultistartSettings,
) -> Value {
    let e = t.eval();
    let r = &t.result;
    let mut j = json!({
        "criterion": spec.criterion.name(),
        "target": spec.target,
        "achieved": e.achieved,
        "cot": e.cot,
        "evaluations": t.evaluations,
        "params_file": out,
        "unit": spec.criterion.unit(),
        "relative_error": e.relative_error(spec.target),
        "objective": e.value,
        "start_objective": r.runs[0].start_value,
        "completed": e.completed(),
        "outcome": e.outcome,
        "cycle_residual": e.cycle_residual,
        "fixed_point": spec.fixed_point,
        "periodicity_residual": e.periodicity_residual,
        "fixed_point_residual": t.fixed_point.as_ref().map(|f| f.residual),
        "spectral_radius": (spec.rho_weight > 0.0).then_some(e.spectral_radius),
        "interrupted": t.interrupted(),
        "from": from,
        "steps": spec.steps,
        "weights": {"w1": spec.w1, "w2": spec.w2, "cycle": spec.cycle_weight, "rho": spec.rho_weight},
        "seed": ms.seed,
        "starts": ms.starts,
        "max_evals_per_start": ms.nm.max_evals,
        "best_start": r.best_start + 1,
        "runs": r.runs.iter().enumerate().map(|(i, run)| json!({
            "start": i + 1, "objective": run.eval.value, "start_objective": run.start_value,
            "achieved": run.eval.achieved, "evaluations": run.evaluations,
            "iterations": run.iterations, "restarts": run.restarts, "reanchored": run.reanchored,
            "stop": run.stop,
        })).collect::<Vec<_>>(),
        "seconds": t.seconds,
        "walks_per_second": t.evaluations as f64 / t.seconds.max(1e-9),
        "stages": t.stages,
        "parameters": PHI_NAMES.iter().zip(r.best.phi.iter()).map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "params": t.params,
    });
    if spec.hip_force != 0.0 {
        j["hip_force"] = json!(spec.hip_force);
    }
    j
}

pub(super) fn print_single(
    spec: &ObjectiveSpec,
    t: &Tuned,
    from: &str,
    out: &Path,
    ms: &MultistartSettings,
) -> Result<()> {
    let (c, e, r) = (spec.criterion, t.eval(), &t.result);
    outln!(
        "tuned the standard controller for {} {c} {} {} (F = {}·|ε − ε_d| + {}·CoT{}{}{}, {} steps)",
        if spec.fixed_point { "limit-cycle" } else { "steady" },
        spec.target,
        c.unit(),
        spec.w1,
        spec.w2,
        if spec.cycle_weight > 0.0 {
            format!(" + {}·‖x0 − x⁺‖", spec.cycle_weight)
        } else {
            String::new()
        },
        if spec.fixed_point {
            format!(
                " + {}·‖x⁺_N − x⁺_N−1‖; ε, CoT of the last step",
                biped_control::tune::PERIODICITY_WEIGHT
            )
        } else {
            String::new()
        },
        if spec.rho_weight > 0.0 {
            format!(" + {}·ρ", spec.rho_weight)
        } else {
            String::new()
        },
        spec.steps
    )?;
    outln!(
        "  from {from}; {} Nelder–Mead starts (seed {}), at most {} walks each",
        ms.starts,
        ms.seed,
        ms.nm.max_evals
    )?;
    for st in &t.stages {
        outln!(
            "  continuation stage: target {:.4} -> {:.4} {} in {} walks",
            st.target,
            st.achieved,
            c.unit(),
            st.evaluations
        )?;
    }
    for (i, run) in r.runs.iter().enumerate() {
        outln!(
            "  start {:>2}: F {:.6} -> {:.6} ({} {:.4}), {} walks, {} restarts, {}",
            i + 1,
            run.start_value,
            run.eval.value,
            c,
            run.eval.achieved,
            run.evaluations,
            run.restarts,
            match run.stop {
                biped_control::tune::StopReason::Converged => "converged",
                biped_control::tune::StopReason::MaxEvaluations => "budget spent",
                biped_control::tune::StopReason::Interrupted => "interrupted",
                biped_control::tune::StopReason::Reached => "reached",
            }
        )?;
    }
    outln!(
        "achieved {c} {:.5} {} (target {}, {:+.3} %), cost of transport {:.3} J/m, F = {:.6}; {}",
        e.achieved,
        c.unit(),
        spec.target,
        100.0 * e.relative_error(spec.target),
        e.cot,
        e.value,
        e.outcome
    )?;
    outln!("  {}", fmt_phi(&t.params))?;
    if spec.hip_force != 0.0 {
        outln!(
            "  tuned under a constant hip force of {} N: replay with --hip-force {}",
            spec.hip_force,
            spec.hip_force
        )?;
    }
    if spec.fixed_point {
        match &t.fixed_point {
            Some(f) if f.converged => outln!(
                "  q0, dq0 are the fixed point x* = P(x*) of these gains (Newton: ||P(x*) - x*|| = {:.1e}){}",
                f.residual,
                if spec.rho_weight > 0.0 {
                    format!("; ρ at the walk's end {:.4}", e.spectral_radius)
                } else {
                    String::new()
                }
            )?,
            Some(f) => outln!(
                "  no fixed point to 1e-9 for these gains (Newton stopped at ||P(x) - x|| = {:.1e}, {}): q0, dq0 as tuned",
                f.residual,
                f.stop
            )?,
            None if e.completed() => outln!(
                "  no fixed point for these gains (a step of Newton's method failed): q0, dq0 as tuned"
            )?,
            None => {}
        }
    }
    outln!(
        "evaluations {} in {:.2} s ({:.0} walks/s){}",
        t.evaluations,
        t.seconds,
        t.evaluations as f64 / t.seconds.max(1e-9),
        if t.interrupted() {
            " — interrupted, best so far kept"
        } else {
            ""
        }
    )?;
    outln!(
        "wrote {}: replay with `biped walk --params {}`",
        out.display(),
        out.display()
    )?;
    Ok(())
}

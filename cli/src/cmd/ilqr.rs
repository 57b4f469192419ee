//! `biped ilqr-walk` and `biped ilqr-tune`: the report's iLQR walking controller (§3.2–3.4)
//! on the hybrid simulator, and its limit-cycle search, with the outputs of `biped walk`.

use crate::cmd::walk::{self, Described, IntegratorArgs, Output, OutputArgs};
use crate::perturb::{self, EstimatorArgs, PerturbationArgs};
use anyhow::{Context, Result};
use biped_app::catalogue::IlqrSource;
use biped_app::ilqr_tune::{IlqrTuneRequest, SearchUpdate};
use biped_app::ilqr_walk::{IlqrWalkRequest, IlqrWalkRun};
use biped_app::Field;
use biped_control::limit_cycle::StageResult;
use biped_control::ocp::{OcpReport, REPORT_ROW, ROBUST_ROW_NAME};
use biped_control::walking::{IlqrParams, IlqrStats, ImpactPolicy};
use biped_dynamics::{DefaultModel as M, Model};
use biped_sim::output::AnimationOptions;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub use biped_app::catalogue::{CYCLE_PRESETS, CYCLE_ROW};

/// A report row (Table 2's or §3.5.1's `robust-0.8`), or a limit-cycle preset, given to
/// `flag`.
pub fn row_params(flag: &str, name: &str) -> Result<IlqrParams> {
    biped_app::catalogue::ilqr_row(Field::Row, name)
        .map_err(|e| anyhow::anyhow!(e.render(|f| if f == Field::Row { flag } else { f.flag() })))
}

/// Where Φ comes from and how the walk is shown (shared by both commands).
#[derive(clap::Args)]
pub struct Common {
    /// A row of the report's Table 2 (vel-0.31, vel-0.877, freq-1.7, freq-3.65, step-0.117,
    /// step-0.372), the report's §3.5.1 parameter set (robust-0.8), or a limit cycle
    /// `ilqr-tune` found: vel-0.877-cycle (0.88 m/s),
    /// freq-1.7-cycle (0.63 m/s, stable) [default: ilqr-walk vel-0.877-cycle, ilqr-tune
    /// vel-0.877].
    #[arg(long, value_name = "NAME", conflicts_with = "params")]
    row: Option<String>,
    /// An iLQR parameters file (TOML: q0, dq0, alpha, step, horizon; optional steps, impact),
    /// as `biped ilqr-tune` writes it.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Steps (impacts) to walk [default: the file's `steps`, else 30].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    steps: Option<String>,
    /// How the plan is read: `phase` (indexed by the stance-leg angle q1, interpolated),
    /// `linear` (by time, interpolated) or `zoh` (by time, held per 1 ms node)
    /// [default: the file's, else phase].
    #[arg(long, value_enum)]
    interpolation: Option<crate::choice::Interpolation>,
    /// The constant horizontal hip force the plan is made under, N (+ forwards): the
    /// controller's model of the perturbation; the plant's is --hip-force [default: the
    /// file's `hip_force`, else 0].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    plan_force: Option<f64>,
    #[command(flatten)]
    int: IntegratorArgs,
    #[command(flatten)]
    output: OutputArgs,
}

#[derive(clap::Args)]
pub struct WalkArgs {
    #[command(flatten)]
    common: Common,
    /// At an impact: `periodic` replays the plan from node 0 with the orbit-stabilising gains
    /// (periodic Riccati through the impact), `hold` with the plan's own gains (the report's
    /// controller), `replan` re-solves the problem from the post-impact state [default: the
    /// file's, else periodic].
    #[arg(long, value_enum)]
    impact: Option<crate::choice::Impact>,
    /// Start the run at this state (q1, q2, q3 in rad, q̇1, q̇2, q̇3 in rad/s) instead of the
    /// parameters' x0; the plan stays the one solved from x0 (no re-plan at the start, also
    /// with --impact replan).
    #[arg(long, allow_hyphen_values = true, value_name = "Q1,Q2,Q3,D1,D2,D3")]
    x_start: Option<String>,
    #[command(flatten)]
    perturb: PerturbationArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
}

#[derive(clap::Args)]
pub struct TuneArgs {
    #[command(flatten)]
    common: Common,
    /// Steps per evaluation of each stage (report §3.4: one step first, then longer walks
    /// from the previous optimum).
    #[arg(
        long,
        value_name = "N,N,…",
        default_value = "1,2,4,8,16,30",
        allow_hyphen_values = true
    )]
    schedule: String,
    /// Nelder–Mead iterations per round (a stage runs up to --rounds rounds of re-anchoring
    /// x0 to its step's post-impact state and Nelder–Mead from a fresh simplex).
    #[arg(long, value_name = "N", default_value_t = 200, value_parser = crate::args::whole_in(1, u64::MAX), allow_hyphen_values = true)]
    iterations: u64,
    /// Rounds per stage.
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = crate::args::whole_in(1, 100), allow_hyphen_values = true)]
    rounds: u64,
    /// Also hold this steady velocity (m/s), with weight --velocity-weight.
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    velocity: Option<f64>,
    /// Weight of the velocity term w_v·((v − v*)/v*)².
    #[arg(
        long,
        value_name = "W",
        default_value_t = 1.0,
        allow_hyphen_values = true,
        requires = "velocity"
    )]
    velocity_weight: f64,
    /// Weight w_ρ of the spectral radius of the step map (prefers stable cycles; 6 extra
    /// one-step walks per evaluation).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    stability_weight: f64,
    /// Weight w_c of the cost of transport (J/m).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    cot_weight: f64,
    /// Where to write the tuned parameters [default: <out>/ilqr_params.toml; with --no-files
    /// none].
    #[arg(long, value_name = "FILE")]
    save: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Plans, walks, and reports the walk as `biped walk` does, plus the plan and the
/// controller's counters (`extra`: `ilqr-tune`'s search, as `search`).
fn walk_and_report(
    run: IlqrWalkRun,
    extra: serde_json::Value,
    out_dir: Option<&Path>,
    anim: &AnimationOptions,
    json: bool,
) -> Result<()> {
    let r = &run.prepared;
    let (label, is_row, policy) = (&r.source.label, r.source.is_row, r.policy);
    let (noise, ekf, cfg) = (r.noise, r.ekf, &r.cfg);
    let (walk, metrics, wall, plan, stats) =
        (&run.walk, &run.metrics, run.wall, &run.plan, run.stats);
    let timing = json!(run.timing);
    let residuals = &run.residuals;
    let params = &run.saved;
    let mut fields = serde_json::Map::new();
    fields.insert("controller".into(), json!("ilqr"));
    fields.insert("row".into(), json!(is_row.then_some(label)));
    fields.insert("params_file".into(), json!((!is_row).then_some(label)));
    fields.insert("params".into(), json!(params));
    if let Some(x) = &r.x_start {
        fields.insert("x_start".into(), json!(x.as_slice()));
    }
    perturb::json_fields(&mut fields, cfg, noise.as_ref());
    if let Some(e) = &ekf {
        fields.insert("estimator".into(), json!({"kind": "ekf", "ekf": e}));
    }
    fields.insert("plan".into(), json!(run.plan_summary()));
    fields.insert("impact_policy".into(), json!(policy));
    fields.insert("ilqr".into(), json!(stats));
    fields.insert("impact_timing".into(), timing.clone());
    fields.insert("cycle_residuals".into(), json!(residuals));
    if !extra.is_null() {
        fields.insert("search".into(), extra);
    }
    let p = &r.source.params;
    let described = Described {
        heading: format!(
            "{} {} (iLQR controller, impacts: {policy}, plan read: {})",
            params_kind(label, is_row),
            label,
            p.interpolation.unwrap_or_default()
        ),
        details: [format!(
            "  q0 = {:?}, dq0 = {:?}; alpha = {}, step {} m, T = {} s",
            p.q0, p.dq0, p.alpha, p.step, p.horizon
        )]
        .into_iter()
        .chain(r.x_start.as_ref().map(walk::x_start_line))
        .chain(perturb::lines(cfg, noise.as_ref()))
        .chain(ekf.as_ref().map(perturb::estimator_line))
        .chain([plan_line(plan)])
        .collect(),
        fields,
        footer: footer(&timing, residuals, &stats, policy),
    };
    let out = Output {
        cfg,
        out_dir,
        anim,
        json,
    };
    walk::report::<M>(walk, metrics, wall, &described, &out, |dir| {
        let path = dir.join("ilqr_params.toml");
        params.write(&path)?;
        Ok(path)
    })
}

/// What iLQR parameters named `label` are, for a heading: a parameters file, a preset, the
/// report's §3.5.1 row or a Table 2 row.
pub(crate) fn params_kind(label: &str, is_row: bool) -> &'static str {
    if !is_row {
        "parameters file"
    } else if CYCLE_PRESETS.iter().any(|p| p.0 == label) {
        "preset"
    } else if label == ROBUST_ROW_NAME {
        "report §3.5.1 row"
    } else {
        "Table 2 row"
    }
}

/// Impact times against the plan's `T`: mean, earliest and latest `duration − T` (s).
/// A plan's solve in words: `N iterations, cost C, converged` (or `not converged`).
pub(crate) fn plan_summary(plan: &OcpReport) -> String {
    format!(
        "{} iterations, cost {:.6}, {}",
        plan.summary.iterations,
        plan.summary.cost,
        if plan.summary.converged {
            "converged"
        } else {
            "not converged"
        }
    )
}

/// The text output's plan line of the walking commands: the solve, its time and the swing
/// foot at `T`.
pub(crate) fn plan_line(plan: &OcpReport) -> String {
    format!(
        "  plan: {}, {:.2} ms; swing foot at T = ({:.4}, {:.4}) m",
        plan_summary(plan),
        plan.solve_time.as_secs_f64() * 1e3,
        plan.foot_landing[0],
        plan.foot_landing[1]
    )
}

pub(crate) fn footer(
    timing: &serde_json::Value,
    res: &[f64],
    stats: &IlqrStats,
    policy: ImpactPolicy,
) -> Vec<String> {
    let mut lines = Vec::new();
    if let Some(mean) = timing["mean_s"].as_f64() {
        lines.push(format!(
            "impacts against the plan's T: mean {:+.1} ms, earliest {:+.1} ms, latest {:+.1} ms ({} early)",
            mean * 1e3,
            timing["earliest_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
            timing["latest_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
            timing["early_steps"]
        ));
    }
    if let (Some(first), Some(last)) = (res.first(), res.last()) {
        lines.push(format!(
            "limit cycle: ||x0 - x+|| = {first:.3e} after step 1, {last:.3e} after step {}",
            res.len()
        ));
    }
    if policy == ImpactPolicy::Replan {
        lines.push(format!(
            "re-plans: {} ({} not converged, {} failed), {} iterations, {:.1} ms in all",
            stats.replans,
            stats.replans_not_converged,
            stats.replans_failed,
            stats.replan_iterations,
            stats.replan_seconds * 1e3
        ));
    }
    lines
}

pub fn run_walk(a: WalkArgs) -> Result<()> {
    let x_start = a
        .x_start
        .as_deref()
        .map(|s| walk::x_start("--x-start", s).map(|x| std::array::from_fn(|i| x[i])))
        .transpose()?;
    let c = &a.common;
    let source = match (&c.params, &c.row) {
        (Some(path), _) => IlqrSource::File(path.clone()),
        (None, Some(name)) => IlqrSource::Row(name.clone()),
        (None, None) => IlqrSource::Row(CYCLE_ROW.to_string()),
    };
    let label = source.label();
    let (out_dir, anim) = c.output.files(
        format!("out/ilqr-walk-{label}"),
        format!("{label} (iLQR, {})", M::NAME),
    )?;
    let request = IlqrWalkRequest {
        source: Some(source),
        steps: walk::steps_flag(&c.steps)?,
        interpolation: c.interpolation.map(Into::into),
        plan_force: c.plan_force,
        impact: a.impact.map(Into::into),
        plant: c.int.request(),
        x_start,
        estimator: a.estimator.estimator.into(),
        perturbations: a
            .perturb
            .request(c.output.hip_force, c.output.hip_force_ramp)?,
        sample_dt: out_dir.is_some().then_some(c.output.sample_dt),
    };
    let prepared = request.prepare()?;
    if let Some(dir) = &out_dir {
        // Before the walk: an unwritable folder would lose it.
        crate::files::probe_dir("--out", dir)?;
    }
    walk_and_report(
        prepared.run()?,
        serde_json::Value::Null,
        out_dir.as_deref(),
        &anim,
        c.output.json,
    )
}

/// Steps of `--schedule` (their range is the request's rule).
fn schedule(text: &str) -> Result<Vec<u64>> {
    text.split(',')
        .map(str::trim)
        .map(|part| {
            part.parse()
                .with_context(|| format!("--schedule: `{part}` is not a whole number"))
        })
        .collect()
}

pub fn run_tune(a: TuneArgs) -> Result<()> {
    let c = &a.common;
    let source = match (&c.params, &c.row) {
        (Some(path), _) => IlqrSource::File(path.clone()),
        (None, Some(name)) => IlqrSource::Row(name.clone()),
        (None, None) => IlqrSource::Row(REPORT_ROW.to_string()),
    };
    let label = source.label();
    let (out_dir, anim) = c.output.files(
        format!("out/ilqr-tune-{label}"),
        format!("{label} (iLQR, {})", M::NAME),
    )?;
    let request = IlqrTuneRequest {
        source: Some(source),
        steps: walk::steps_flag(&c.steps)?,
        interpolation: c.interpolation.map(Into::into),
        plan_force: c.plan_force,
        plant: c.int.request(),
        hip_force: c.output.hip_force,
        hip_force_ramp: c.output.hip_force_ramp,
        sample_dt: out_dir.is_some().then_some(c.output.sample_dt),
        schedule: schedule(&a.schedule)?,
        iterations: a.iterations,
        rounds: a.rounds,
        velocity: a.velocity,
        velocity_weight: a.velocity_weight,
        stability_weight: a.stability_weight,
        cot_weight: a.cot_weight,
    };
    let prepared = request.prepare()?;
    if let Some(dir) = &out_dir {
        // Before the search: an unwritable folder would lose it.
        crate::files::probe_dir("--out", dir)?;
    }
    if let Some(p) = &a.save {
        // Before the search: an unwritable --save would lose it.
        crate::files::probe_file("--save", p)?;
    }
    let json = c.output.json;
    let bar = crate::progress::bar(
        a.quiet || json,
        "{spinner} {prefix} [{elapsed_precise}] {pos} evaluations, {msg}",
    );
    // Ctrl-C / SIGTERM: stop the search (it returns its best so far).
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    crate::progress::on_interrupt(move || s.swap(true, Ordering::Relaxed));
    let search = prepared.search(
        &|u: SearchUpdate| {
            bar.set_prefix(format!(
                "stage {}/{} ({} steps)",
                u.stage + 1,
                u.stages,
                u.steps
            ));
            bar.set_position(u.evaluations);
            bar.set_message(format!("best f {:.4e}", u.best));
        },
        &stop,
    );
    bar.finish_and_clear();
    let search = search?;
    let save = match (&a.save, &out_dir) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(dir)) => Some(dir.join("ilqr_params.toml")),
        (None, None) => None,
    };
    // The result first: a closed or full stdout must not lose it.
    if let Some(p) = &save {
        search
            .tuned
            .write(p)
            .context(if a.save.is_some() { "--save" } else { "--out" })?;
    }
    if !json {
        print_stages(&search.stages, search.seconds)?;
        if let Some(p) = &save {
            outln!(
                "wrote the tuned parameters to {} (replay: biped ilqr-walk --params {})",
                p.display(),
                p.display()
            )?;
        }
    }
    let extra = json!(search.report(save));
    walk_and_report(search.walk()?, extra, out_dir.as_deref(), &anim, json)
}

fn print_stages(results: &[StageResult], seconds: f64) -> Result<()> {
    outln!("limit-cycle search (report §3.4, eq 45), {seconds:.1} s:")?;
    outln!(
        "{:>6} {:>6} {:>12} {:>12} {:>9} {:>10} {:>10} {:>8} {:>7}",
        "steps",
        "evals",
        "f start",
        "f best",
        "walked",
        "||x0-x1+||",
        "v (m/s)",
        "CoT",
        "rho"
    )?;
    for s in results {
        outln!(
            "{:>6} {:>6} {:>12.4e} {:>12.4e} {:>9} {:>10.3e} {:>10.4} {:>8.2} {:>7.3}",
            s.steps,
            s.evaluations,
            s.start.value,
            s.best.value,
            format!("{}/{}", s.best.completed, s.steps),
            s.best.first_residual,
            s.best.velocity,
            s.best.cot,
            s.best.spectral_radius
        )?;
    }
    Ok(())
}

//! `biped ilqr-walk` and `biped ilqr-tune`: the report's iLQR walking controller (§3.2–3.4)
//! on the hybrid simulator, and its limit-cycle search, with the outputs of `biped walk`.

use crate::cmd::walk::{self, Described, IntegratorArgs, Output, OutputArgs};
use crate::perturb::{self, EstimatorArgs, PerturbationArgs};
use anyhow::{bail, Context, Result};
use biped_app::catalogue::{IlqrResolved, IlqrSource};
use biped_app::ilqr_walk::{IlqrWalkRequest, PreparedIlqrWalk};
use biped_app::Field;
use biped_control::limit_cycle::{search, SearchProgress, SearchSettings, StageResult};
use biped_control::limits::MAX_SCHEDULE_STEPS;
use biped_control::ocp::{OcpReport, REPORT_ROW, ROBUST_ROW_NAME};
use biped_control::walking::{IlqrParams, IlqrStats, ImpactPolicy};
use biped_dynamics::{DefaultModel as M, Model};
use biped_sim::output::AnimationOptions;
use biped_sim::WalkConfig;
use indicatif::ProgressBar;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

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

struct Resolved {
    params: IlqrParams,
    label: String,
    is_row: bool,
    cfg: WalkConfig,
    out_dir: Option<PathBuf>,
    anim: AnimationOptions,
}

fn resolve(c: &Common, command: &str) -> Result<Resolved> {
    let (params, label, is_row) = match &c.params {
        Some(path) => {
            let p =
                crate::args::ilqr_params("--params", &format!("biped {command} --params"), path)?;
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "params".into());
            (p, stem, false)
        }
        None => {
            let default = if command == "ilqr-walk" {
                CYCLE_ROW
            } else {
                REPORT_ROW
            };
            let name = c.row.as_deref().unwrap_or(default);
            (row_params("--row", name)?, name.to_string(), true)
        }
    };
    let mut params = params;
    if let Some(i) = c.interpolation {
        params.interpolation = Some(i.into());
    }
    if let Some(f) = c.plan_force {
        params.hip_force = crate::perturb::finite_force("--plan-force", f)?;
    }
    let steps = walk::steps(&c.steps, params.steps)?;
    let integrator = walk::integrator(&c.int, None)?;
    let mut cfg = WalkConfig {
        steps,
        integrator,
        ..WalkConfig::default()
    };
    let (out_dir, anim) = c.output.resolve(
        format!("out/{command}-{label}"),
        format!("{label} (iLQR, {})", M::NAME),
        &mut cfg,
    )?;
    Ok(Resolved {
        params,
        label,
        is_row,
        cfg,
        out_dir,
        anim,
    })
}

/// Plans, walks, and reports the walk as `biped walk` does, plus the plan and the
/// controller's counters (`extra`: `ilqr-tune`'s search, as `search`).
fn walk_and_report(
    prepared: PreparedIlqrWalk,
    extra: serde_json::Value,
    out_dir: Option<&Path>,
    anim: &AnimationOptions,
    json: bool,
) -> Result<()> {
    let run = prepared.run()?;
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
        prepared,
        serde_json::Value::Null,
        out_dir.as_deref(),
        &anim,
        c.output.json,
    )
}

/// Steps of `--schedule`.
fn schedule(text: &str) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    for part in text.split(',').map(str::trim) {
        let n: usize = part
            .parse()
            .with_context(|| format!("--schedule: `{part}` is not a whole number"))?;
        if n == 0 || n > MAX_SCHEDULE_STEPS {
            bail!("--schedule: step counts must be 1–{MAX_SCHEDULE_STEPS}, got {n}");
        }
        v.push(n);
    }
    Ok(v)
}

/// Progress bar and Ctrl-C for the search.
struct Bar {
    bar: ProgressBar,
    stop: Arc<AtomicBool>,
    stages: usize,
}

impl SearchProgress for Bar {
    fn update(&self, stage: usize, steps: usize, evaluations: u64, best: f64) {
        self.bar.set_prefix(format!(
            "stage {}/{} ({steps} steps)",
            stage + 1,
            self.stages
        ));
        self.bar.set_position(evaluations);
        self.bar.set_message(format!("best f {best:.4e}"));
    }
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

pub fn run_tune(a: TuneArgs) -> Result<()> {
    let r = resolve(&a.common, "ilqr-tune")?;
    let stages = schedule(&a.schedule)?;
    if let Some(p) = &a.save {
        // Before the search: an unwritable --save would lose it.
        crate::files::probe_file("--save", p)?;
    }
    if let Some(v) = a.velocity {
        walk::positive("--velocity", v)?;
    }
    for (flag, w) in [
        ("--velocity-weight", a.velocity_weight),
        ("--stability-weight", a.stability_weight),
        ("--cot-weight", a.cot_weight),
    ] {
        if !(w.is_finite() && w >= 0.0) {
            bail!("{flag}: must be a finite number >= 0, got {w}");
        }
    }
    let settings = SearchSettings {
        schedule: stages.clone(),
        iterations: a.iterations,
        rounds: a.rounds as usize,
        velocity: a.velocity.map(|v| (v, a.velocity_weight)),
        stability: a.stability_weight,
        cot: a.cot_weight,
        ..SearchSettings::default()
    };
    let hidden = a.quiet || a.common.output.json;
    let bar = crate::progress::bar(
        hidden,
        "{spinner} {prefix} [{elapsed_precise}] {pos} evaluations, {msg}",
    );
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    crate::progress::on_interrupt(move || s.swap(true, Ordering::Relaxed));
    let progress = Bar {
        bar,
        stop,
        stages: stages.len(),
    };
    let walk_cfg = WalkConfig {
        output_period: None,
        ..r.cfg
    };
    let start = Instant::now();
    let results = search::<M, _>(&r.params, &settings, walk_cfg, &progress)?;
    let seconds = start.elapsed().as_secs_f64();
    progress.bar.finish_and_clear();
    let Some(last) = results.last() else {
        bail!("--schedule: no stages");
    };
    let mut tuned = r.params.with_phi(&last.phi);
    tuned.description = Some(
        format!(
            "limit-cycle search (report §3.4) from {}: stages {:?}, f = {:.4e} with {} of {} steps",
            r.label, stages, last.best.value, last.best.completed, last.steps
        )
        .into(),
    );
    let save = match (&a.save, &r.out_dir) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(dir)) => Some(dir.join("ilqr_params.toml")),
        (None, None) => None,
    };
    // The result first: a closed or full stdout must not lose it.
    if let Some(p) = &save {
        tuned
            .write(p)
            .context(if a.save.is_some() { "--save" } else { "--out" })?;
    }
    if !a.common.output.json {
        print_stages(&results, seconds)?;
    }
    if let Some(p) = &save {
        if !a.common.output.json {
            outln!(
                "wrote the tuned parameters to {} (replay: biped ilqr-walk --params {})",
                p.display(),
                p.display()
            )?;
        }
    }
    let extra = json!({
        "stages": results, "seconds": seconds, "interrupted": progress.stopped(),
        "start": r.params, "saved": save,
    });
    let prepared = PreparedIlqrWalk {
        source: IlqrResolved {
            params: tuned,
            label: r.label.clone(),
            is_row: r.is_row,
        },
        policy: ImpactPolicy::Hold,
        cfg: r.cfg,
        noise: None,
        ekf: None,
        x_start: None,
    };
    walk_and_report(
        prepared,
        extra,
        r.out_dir.as_deref(),
        &r.anim,
        a.common.output.json,
    )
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

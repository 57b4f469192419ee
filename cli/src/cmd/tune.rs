//! `biped tune`: Nelder–Mead tuning of the standard controller (report §2.6, eq 35): one
//! target, a sweep over a range of targets (optionally one shard of it), or the merge of a
//! sharded sweep's JSON lines.

use crate::args;
use anyhow::{bail, Context, Result};
use biped_dynamics::{with_model, Model};
use biped_sim::params::{row, row_names, Criterion};
use biped_sim::WalkParams;
use biped_solver::tune::output::{
    append_jsonl, merge, read_jsonl, write_csv, write_jsonl, write_svg,
};
use biped_solver::tune::sweep::{achieved_span, reached_span};
use biped_solver::tune::{
    best_row, criterion_from_name, report_span, sweep, tune_target, Bounds, Monitor,
    MultistartSettings, NmSettings, ObjectiveSpec, Shard, SweepPlan, SweepRecord, TargetRange,
    Tuned, CRITERION_NAMES, PHI_NAMES,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    biped tune --criterion velocity --target 0.6 --steps 30 --out v06.toml && biped walk --params v06.toml\n  \
    biped tune --sweep frequency --range 0.5:4.5:0.25 --out sweep-f\n  \
    biped tune --sweep velocity --shard 3/8 --out shards   (then: biped tune --merge shards/*.jsonl --out merged)")]
pub struct Args {
    /// Tune for one target of this criterion (with --target).
    #[arg(long, value_name = "NAME", value_parser = CRITERION_NAMES, conflicts_with_all = ["sweep", "merge"], requires = "target")]
    criterion: Option<String>,
    /// The target value of --criterion: m/s, Hz or m.
    #[arg(
        long,
        value_name = "X",
        allow_hyphen_values = true,
        requires = "criterion"
    )]
    target: Option<String>,
    /// Map the achievable range of this criterion: tune every target of --range, each
    /// warm-started from its neighbour's optimum.
    #[arg(long, value_name = "NAME", value_parser = CRITERION_NAMES, conflicts_with = "merge")]
    sweep: Option<String>,
    /// Targets of the sweep, A:B:STEP [default: velocity 0.1:1.2:0.05, frequency
    /// 0.5:4.5:0.25, step-length 0.1:0.55:0.025].
    #[arg(long, value_name = "A:B:STEP", requires = "sweep")]
    range: Option<String>,
    /// Run only the K-th of N contiguous blocks of the sweep's targets (1 ≤ K ≤ N), e.g. a
    /// Slurm array task: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N", requires = "sweep")]
    shard: Option<String>,
    /// Merge the JSON-lines files of a sharded sweep (writes JSON lines, CSV and SVG to --out).
    #[arg(long, value_name = "FILES", num_args = 1..)]
    merge: Vec<PathBuf>,
    /// With --merge: accept missing shards or targets.
    #[arg(long, requires = "merge")]
    partial: bool,
    /// Start point: a Table 1 row or a parameters file [default: the Table 1 row with the
    /// lowest objective for the target].
    #[arg(long, value_name = "ROW|FILE")]
    from: Option<String>,
    /// Nelder–Mead starts (start 1 is the start point, the others random perturbations of it).
    #[arg(long, value_name = "K", default_value = "4")]
    starts: String,
    /// Steps of the objective's walk (30 makes `biped walk`'s default 30-step replay exact).
    #[arg(long, value_name = "N", default_value = "10")]
    steps: String,
    /// Seed of the random starts (the result does not depend on the thread count).
    #[arg(long, value_name = "S", default_value = "1")]
    seed: String,
    /// Walks allowed per start.
    #[arg(long, value_name = "E", default_value = "2000")]
    max_evals: String,
    /// Weight w1 of |ε − ε_d| (eq 35).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 3.0,
        allow_hyphen_values = true
    )]
    w1: f64,
    /// Weight w2 of the cost of transport (eq 35).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.001,
        allow_hyphen_values = true
    )]
    w2: f64,
    /// Weight of the first-step limit-cycle residual ‖x0 − x⁺‖ (0: off).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    cycle_weight: f64,
    /// Approach a target farther than this (relative) from what the start walks at through
    /// intermediate targets spaced by this ratio (0: straight at it).
    #[arg(
        long,
        value_name = "X",
        default_value_t = 0.15,
        allow_hyphen_values = true
    )]
    continuation: f64,
    /// Relative error within which a sweep's target counts as reached.
    #[arg(
        long,
        value_name = "X",
        default_value_t = 0.02,
        allow_hyphen_values = true
    )]
    tolerance: f64,
    /// Worker threads [default: rayon's, all cores or RAYON_NUM_THREADS].
    #[arg(long, value_name = "N")]
    threads: Option<String>,
    /// A generated model's name or model file [default: the --from file's, else three_link].
    #[arg(long, value_name = "FILE")]
    model: Option<String>,
    /// Output: the parameters file of a single tune [default: out/tune-<criterion>-<target>.toml],
    /// or the folder of a sweep or merge [default: out/tune-sweep-<criterion>].
    #[arg(long, value_name = "FILE|DIR")]
    out: Option<PathBuf>,
    /// Print JSON instead of text (and no progress bar).
    #[arg(long)]
    json: bool,
}

fn whole(flag: &str, text: &str, min: u64) -> Result<u64> {
    let v: u64 = text
        .trim()
        .parse()
        .with_context(|| format!("{flag}: `{text}` is not a whole number >= {min}"))?;
    if v < min {
        bail!("{flag}: must be at least {min}, got {v}");
    }
    Ok(v)
}

fn nonneg(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag}: must be a finite number >= 0, got {v}");
    }
    Ok(v)
}

fn criterion(name: &str) -> Criterion {
    criterion_from_name(name).expect("clap checked the name")
}

/// The start point: a Table 1 row or a parameters file.
fn start_of(from: &str) -> Result<(WalkParams, String)> {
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
    let p = WalkParams::read(path).context("--from")?;
    Ok((p, format!("parameters file {}", path.display())))
}

/// The settings every mode shares.
struct Common {
    multistart: MultistartSettings,
    spec_template: ObjectiveSpec,
    tolerance: f64,
    threads: Option<usize>,
}

fn common(a: &Args, criterion: Criterion, target: f64) -> Result<Common> {
    let starts = whole("--starts", &a.starts, 1)?;
    if starts > 10_000 {
        bail!("--starts: at most 10000, got {starts}");
    }
    let steps = whole("--steps", &a.steps, 1)?;
    if steps > 100_000 {
        bail!("--steps: at most 100000, got {steps}");
    }
    let seed = a
        .seed
        .trim()
        .parse::<u64>()
        .with_context(|| format!("--seed: `{}` is not a whole number >= 0", a.seed))?;
    let max_evals = whole("--max-evals", &a.max_evals, 1)?;
    let threads = match &a.threads {
        Some(t) => Some(whole("--threads", t, 1)? as usize),
        None => None,
    };
    let spec = ObjectiveSpec {
        w1: nonneg("--w1", a.w1)?,
        w2: nonneg("--w2", a.w2)?,
        cycle_weight: nonneg("--cycle-weight", a.cycle_weight)?,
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

pub fn run(a: Args) -> Result<()> {
    if !a.merge.is_empty() {
        return run_merge(&a);
    }
    let (crit, target) = match (&a.sweep, &a.criterion, &a.target) {
        (Some(s), _, _) => (criterion(s), None),
        (None, Some(c), Some(t)) => {
            let v: f64 = t
                .trim()
                .parse()
                .with_context(|| format!("--target: `{t}` is not a number"))?;
            if !(v.is_finite() && v > 0.0) {
                bail!("--target: must be a finite number > 0, got {v}");
            }
            (criterion(c), Some(v))
        }
        _ => bail!(
            "give --criterion NAME --target X (one tune), --sweep NAME (a range of targets) or \
             --merge FILES… (see biped tune --help)"
        ),
    };
    let from = match &a.from {
        Some(f) => Some(start_of(f)?),
        None => None,
    };
    let model_arg = a
        .model
        .as_deref()
        .or(from.as_ref().and_then(|(p, _)| p.model.as_deref()));
    let model = args::model(model_arg).with_context(|| match (&a.model, &a.from) {
        (None, Some(f)) => format!("key `model` of parameters file {f}"),
        _ => "--model".to_string(),
    })?;
    let c = common(&a, crit, target.unwrap_or(1.0))?;
    let pool = match c.threads {
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .context("--threads: cannot start the worker threads")?,
        ),
        None => None,
    };
    let job = move || -> Result<()> {
        match target {
            Some(t) => {
                with_model!(model, M => run_single::<M>(&a, &c, t, from)).expect("resolved model")
            }
            None => with_model!(model, M => run_sweep::<M>(&a, &c, from)).expect("resolved model"),
        }
    };
    match pool {
        Some(p) => p.install(job),
        None => job(),
    }
}

/// A progress bar on stderr fed by the monitor, and the Ctrl-C handler.
struct Progress {
    bar: ProgressBar,
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    fn start(monitor: &Arc<Monitor>, hidden: bool, label: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(
            None,
            if hidden || !std::io::stderr().is_terminal() {
                ProgressDrawTarget::hidden()
            } else {
                ProgressDrawTarget::stderr()
            },
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {prefix} [{elapsed_precise}] {pos} walks, {msg}",
            )
            .expect("template"),
        );
        bar.set_prefix(label.to_string());
        bar.set_message("starting");
        let done = Arc::new(AtomicBool::new(false));
        let (m, b, d) = (monitor.clone(), bar.clone(), done.clone());
        let thread = std::thread::spawn(move || {
            while !d.load(Ordering::Relaxed) {
                b.set_position(m.evaluations());
                let best = m.best();
                if best.is_finite() {
                    b.set_message(format!("best F {best:.6}"));
                }
                if m.stopped() {
                    b.set_message(format!("interrupted: finishing with the best F {best:.6}"));
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        });
        // Ctrl-C: stop the optimisers (they return their best so far); a second one exits.
        let m = monitor.clone();
        let _ = ctrlc::set_handler(move || {
            if m.stopped() {
                std::process::exit(130);
            }
            m.request_stop();
        });
        Progress {
            bar,
            done,
            thread: Some(thread),
        }
    }

    fn set_label(&self, label: String) {
        self.bar.set_prefix(label);
    }

    fn println(&self, line: String) {
        if self.bar.is_hidden() {
            println!("{line}");
        } else {
            self.bar.suspend(|| println!("{line}"));
        }
    }

    fn finish(mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.bar.finish_and_clear();
    }
}

/// The start of a tune: `--from`, or the best Table 1 row for `spec`.
fn resolve_start<M: Model>(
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

fn fmt_phi(p: &WalkParams) -> String {
    let g = p.controller.standard_gains().to_table();
    format!(
        "q0 = [{:.5}, {:.5}, {:.5}], dq0 = [{:.5}, {:.5}, {:.5}]; (k1P, k2P, k1D, k2D, alpha) = ({:.3}, {:.3}, {:.3}, {:.4}, {:.5})",
        p.q0[0], p.q0[1], p.q0[2], p.dq0[0], p.dq0[1], p.dq0[2], g[0], g[1], g[2], g[3], g[4]
    )
}

fn run_single<M: Model>(
    a: &Args,
    c: &Common,
    target: f64,
    from: Option<(WalkParams, String)>,
) -> Result<()> {
    let spec = c.spec_template;
    let crit = spec.criterion;
    let (start, from_label) = resolve_start::<M>(&spec, from)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/tune-{}-{target}.toml", crit.name())));
    let monitor = Arc::new(Monitor::new());
    let ms = &c.multistart;
    let progress = Progress::start(&monitor, a.json, &format!("{crit} {target}"));
    let tuned = tune_target::<M>(&spec, &start, &Bounds::default(), ms, &monitor);
    progress.finish();
    let tuned = tuned?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--out: cannot create folder {}", dir.display()))?;
    }
    tuned.params.write(&out).context("--out")?;
    let s = single_summary(&spec, &tuned, &from_label, &out, ms);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        print_single(&spec, &tuned, &from_label, &out, ms);
    }
    Ok(())
}

fn single_summary(
    spec: &ObjectiveSpec,
    t: &Tuned,
    from: &str,
    out: &Path,
    ms: &MultistartSettings,
) -> Value {
    let e = t.eval();
    let r = &t.result;
    json!({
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
        "interrupted": t.interrupted(),
        "from": from,
        "steps": spec.steps,
        "weights": {"w1": spec.w1, "w2": spec.w2, "cycle": spec.cycle_weight},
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
    })
}

fn print_single(spec: &ObjectiveSpec, t: &Tuned, from: &str, out: &Path, ms: &MultistartSettings) {
    let (c, e, r) = (spec.criterion, t.eval(), &t.result);
    println!(
        "tuned the standard controller for steady {c} {} {} (F = {}·|ε − ε_d| + {}·CoT{}, {} steps)",
        spec.target,
        c.unit(),
        spec.w1,
        spec.w2,
        if spec.cycle_weight > 0.0 {
            format!(" + {}·‖x0 − x⁺‖", spec.cycle_weight)
        } else {
            String::new()
        },
        spec.steps
    );
    println!(
        "  from {from}; {} Nelder–Mead starts (seed {}), at most {} walks each",
        ms.starts, ms.seed, ms.nm.max_evals
    );
    for st in &t.stages {
        println!(
            "  continuation stage: target {:.4} -> {:.4} {} in {} walks",
            st.target,
            st.achieved,
            c.unit(),
            st.evaluations
        );
    }
    for (i, run) in r.runs.iter().enumerate() {
        println!(
            "  start {:>2}: F {:.6} -> {:.6} ({} {:.4}), {} walks, {} restarts, {}",
            i + 1,
            run.start_value,
            run.eval.value,
            c,
            run.eval.achieved,
            run.evaluations,
            run.restarts,
            match run.stop {
                biped_solver::tune::StopReason::Converged => "converged",
                biped_solver::tune::StopReason::MaxEvaluations => "budget spent",
                biped_solver::tune::StopReason::Interrupted => "interrupted",
                biped_solver::tune::StopReason::Reached => "reached",
            }
        );
    }
    println!(
        "achieved {c} {:.5} {} (target {}, {:+.3} %), cost of transport {:.3} J/m, F = {:.6}; {}",
        e.achieved,
        c.unit(),
        spec.target,
        100.0 * e.relative_error(spec.target),
        e.cot,
        e.value,
        e.outcome
    );
    println!("  {}", fmt_phi(&t.params));
    println!(
        "evaluations {} in {:.2} s ({:.0} walks/s){}",
        t.evaluations,
        t.seconds,
        t.evaluations as f64 / t.seconds.max(1e-9),
        if t.interrupted() {
            " — interrupted, best so far kept"
        } else {
            ""
        }
    );
    println!(
        "wrote {}: replay with `biped walk --params {}`",
        out.display(),
        out.display()
    );
}

fn run_sweep<M: Model>(a: &Args, c: &Common, from: Option<(WalkParams, String)>) -> Result<()> {
    let crit = c.spec_template.criterion;
    let range = match &a.range {
        Some(r) => TargetRange::parse(r).map_err(|e| anyhow::anyhow!("--range: {e}"))?,
        None => TargetRange::default_for(crit),
    };
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(|e| anyhow::anyhow!("--shard: {e}"))?,
        None => Shard::ALL,
    };
    let targets = range.targets();
    let block = shard.block(targets.len());
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/tune-sweep-{}", crit.name())));
    let stem = if shard.count > 1 {
        format!(
            "sweep-{}.shard-{}-of-{}",
            crit.name(),
            shard.index,
            shard.count
        )
    } else {
        format!("sweep-{}", crit.name())
    };
    let params_dir = dir.join("params");
    std::fs::create_dir_all(&params_dir)
        .with_context(|| format!("--out: cannot create folder {}", params_dir.display()))?;
    let jsonl = dir.join(format!("{stem}.jsonl"));
    std::fs::write(&jsonl, "")
        .with_context(|| format!("--out: cannot write {}", jsonl.display()))?;
    if block.is_empty() {
        bail!(
            "--shard {}: no targets (the range {} has {} targets for {} shards)",
            shard.text(),
            range.text(),
            targets.len(),
            shard.count
        );
    }
    let mid = targets[(block.start + block.end) / 2];
    let probe_spec = ObjectiveSpec {
        target: mid,
        ..c.spec_template
    };
    let (start, from_label) = resolve_start::<M>(&probe_spec, from)?;
    let plan = SweepPlan {
        spec: c.spec_template,
        range,
        shard,
        start,
        from: from_label.clone(),
        bounds: Bounds::default(),
        multistart: c.multistart,
        tolerance: c.tolerance,
    };
    let monitor = Arc::new(Monitor::new());
    let ms = &c.multistart;
    let progress = Progress::start(&monitor, a.json, &format!("{crit} sweep"));
    if !a.json {
        progress.println(format!(
            "sweep of steady {crit} over {} ({} targets{}), from {from_label}; {} starts × ≤ {} walks of {} steps per target",
            range.text(),
            targets.len(),
            if shard.count > 1 {
                format!(", shard {} = targets {}..={}", shard.text(), targets[block.start], targets[block.end - 1])
            } else {
                String::new()
            },
            ms.starts,
            ms.nm.max_evals,
            c.spec_template.steps
        ));
        progress.println(format!(
            "{:>8} {:>10} {:>9} {:>10} {:>8} {:>7} {:>8}  {}",
            "target", "achieved", "error", "CoT (J/m)", "walks", "time", "reached", "warm start"
        ));
    }
    let t0 = Instant::now();
    let mut write_err: Option<anyhow::Error> = None;
    let mut count = 0;
    let result = sweep::<M>(&plan, &monitor, |r: &SweepRecord| {
        count += 1;
        progress.set_label(format!("{crit} {} ({count}/{})", r.target, block.len()));
        let pfile = params_dir.join(format!("{}-{}.toml", crit.name(), r.target));
        if let Err(e) = r.params.write(&pfile) {
            write_err.get_or_insert(e.into());
        }
        if let Err(e) = append_jsonl(&jsonl, r) {
            write_err.get_or_insert(e.into());
        }
        if !a.json {
            progress.println(format!(
                "{:>8} {:>10.5} {:>+8.2}% {:>10.3} {:>8} {:>6.1}s {:>8}  {}",
                r.target,
                r.achieved,
                100.0 * r.relative_error,
                r.cot,
                r.evaluations,
                r.seconds,
                if r.reached {
                    "yes"
                } else if r.completed {
                    "no"
                } else {
                    "fell"
                },
                r.warm_start
                    .map_or("start point".to_string(), |w| w.to_string())
            ));
        }
    });
    progress.finish();
    let records = result?;
    if let Some(e) = write_err {
        return Err(e);
    }
    let seconds = t0.elapsed().as_secs_f64();
    let files = write_sweep_files(
        &dir,
        &stem,
        &records,
        &format!("{crit} sweep {}", range.text()),
    )?;
    let interrupted = monitor.stopped();
    let summary = sweep_summary(
        &records,
        crit,
        Some(&range),
        Some(shard),
        &files,
        seconds,
        interrupted,
    );
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_sweep_summary(&summary, crit);
    }
    Ok(())
}

fn write_sweep_files(
    dir: &Path,
    stem: &str,
    records: &[SweepRecord],
    title: &str,
) -> Result<Vec<PathBuf>> {
    let jsonl = dir.join(format!("{stem}.jsonl"));
    write_jsonl(&jsonl, records)?;
    let csv = dir.join(format!("{stem}.csv"));
    write_csv(&csv, records)?;
    let mut files = vec![jsonl, csv];
    if !records.is_empty() {
        let svg = dir.join(format!("{stem}.svg"));
        write_svg(&svg, records, title)?;
        files.push(svg);
    }
    Ok(files)
}

fn sweep_summary(
    records: &[SweepRecord],
    crit: Criterion,
    range: Option<&TargetRange>,
    shard: Option<Shard>,
    files: &[PathBuf],
    seconds: f64,
    interrupted: bool,
) -> Value {
    let reached = reached_span(records);
    let achieved = achieved_span(records);
    let (lo, hi) = report_span(crit);
    let evaluations: u64 = records.iter().map(|r| r.evaluations).sum();
    json!({
        "criterion": crit.name(),
        "unit": crit.unit(),
        "range": range.map(|r| r.text()),
        "shard": shard.map(|s| s.text()),
        "targets": records.len(),
        "reached_targets": records.iter().filter(|r| r.reached).count(),
        "reached_span": reached.map(|(a, b)| [a, b]),
        "achieved_span": achieved.map(|(a, b)| [a, b]),
        "report_span": [lo, hi],
        "unreached": records.iter().filter(|r| !r.reached).map(|r| r.target).collect::<Vec<_>>(),
        "evaluations": evaluations,
        "seconds": seconds,
        "interrupted": interrupted,
        "files": files,
        "records": records,
    })
}

fn print_sweep_summary(s: &Value, crit: Criterion) {
    let unit = crit.unit();
    let span = |v: &Value| match v.as_array() {
        Some(a) if a.len() == 2 => format!(
            "{:.4}–{:.4} {unit}",
            a[0].as_f64().unwrap_or(f64::NAN),
            a[1].as_f64().unwrap_or(f64::NAN)
        ),
        _ => "none".into(),
    };
    println!(
        "reached {} of {} targets within the tolerance: targets {}; achieved values span {}; the report's Table 1 spans {}",
        s["reached_targets"],
        s["targets"],
        span(&s["reached_span"]),
        span(&s["achieved_span"]),
        span(&s["report_span"])
    );
    let unreached = s["unreached"].as_array().map_or(0, |a| a.len());
    if unreached > 0 {
        println!("not reached: {}", s["unreached"]);
    }
    println!(
        "{} walks in {:.1} s{}",
        s["evaluations"],
        s["seconds"].as_f64().unwrap_or(0.0),
        if s["interrupted"].as_bool() == Some(true) {
            " — interrupted: the files hold the targets done"
        } else {
            ""
        }
    );
    if let Some(f) = s["files"].as_array() {
        let names: Vec<String> = f
            .iter()
            .filter_map(|v| v.as_str().map(String::from))
            .collect();
        println!("wrote {}", names.join(", "));
    }
}

fn run_merge(a: &Args) -> Result<()> {
    let mut files = Vec::new();
    for p in &a.merge {
        let records = read_jsonl(p).with_context(|| format!("--merge: {}", p.display()))?;
        files.push((p.clone(), records));
    }
    let merged = merge(&files, a.partial).context("--merge")?;
    let Some(first) = merged.records.first() else {
        bail!("--merge: no records");
    };
    let crit = first.criterion;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/tune-sweep-{}", crit.name())));
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("--out: cannot create folder {}", dir.display()))?;
    let range = TargetRange::parse(&first.sweep.range).ok();
    let stem = format!("sweep-{}", crit.name());
    let files_out = write_sweep_files(
        &dir,
        &stem,
        &merged.records,
        &format!("{crit} sweep {} (merged)", first.sweep.range),
    )?;
    let seconds: f64 = merged.records.iter().map(|r| r.seconds).sum();
    let mut summary = sweep_summary(
        &merged.records,
        crit,
        range.as_ref(),
        None,
        &files_out,
        seconds,
        false,
    );
    summary["merged_files"] = json!(a.merge);
    summary["shards"] = json!(first.sweep.shards);
    summary["missing_shards"] = json!(merged.missing_shards);
    summary["missing_targets"] = json!(merged.missing_targets);
    summary["duplicates"] = json!(merged.duplicates);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "merged {} files ({} shards of {}): {} targets{}{}",
            a.merge.len(),
            first.sweep.shards,
            first.sweep.range,
            merged.records.len(),
            if merged.duplicates > 0 {
                format!(
                    ", {} duplicates resolved by the lower objective",
                    merged.duplicates
                )
            } else {
                String::new()
            },
            if merged.missing_targets.is_empty() {
                String::new()
            } else {
                format!(", {} targets missing", merged.missing_targets.len())
            }
        );
        print_sweep_summary(&summary, crit);
    }
    Ok(())
}

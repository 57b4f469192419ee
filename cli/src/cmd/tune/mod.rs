//! `biped tune`: tuning of the standard controller: one target by the direct method (Newton
//! on the fixed-point equations with stability as a constraint) or by Nelder–Mead (report
//! §2.6, eq 35), a sweep over a range of targets by Nelder–Mead (optionally one shard of
//! it), or the merge of a sharded sweep's JSON lines.
//!
//! Files: the arguments and the dispatch (here), [`validate`] (checks of the flags),
//! [`progress`] (the bar fed by the search monitor), [`direct`], [`single`], [`sweep`] and
//! [`merge`](mod@merge) (the four modes).

mod direct;
mod merge;
mod progress;
mod single;
mod sweep;
mod validate;

use merge::run_merge;
use single::run_single;
use sweep::{print_sweep_summary, run_sweep, write_sweep_files};

use anyhow::{bail, Result};
use biped_app::tune::{PreparedTune, SweepReport, TuneRequest, TuneStart};
use biped_control::tune::output::{
    append_jsonl, merge, read_jsonl, write_csv, write_jsonl, write_svg,
};
use biped_control::tune::{Monitor, Shard, SweepRecord, TargetRange, CRITERION_NAMES};
use biped_sim::params::Criterion;
use indicatif::ProgressBar;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    biped tune --criterion frequency --target 1.5 --out f15.toml && biped walk --params f15.toml\n  \
    biped tune --criterion velocity --target 0.6 --method nelder-mead --steps 30 --out v06.toml\n  \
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
        requires = "criterion",
        conflicts_with_all = ["sweep", "merge"]
    )]
    target: Option<String>,
    /// Map the achievable range of this criterion: tune every target of --range, each
    /// warm-started from its neighbour's optimum.
    #[arg(long, value_name = "NAME", value_parser = CRITERION_NAMES, conflicts_with = "merge")]
    sweep: Option<String>,
    /// Targets of the sweep, A:B:STEP [default: velocity 0.1:1.2:0.05, frequency
    /// 0.5:4.5:0.25, step-length 0.1:0.55:0.025].
    #[arg(long, value_name = "A:B:STEP", allow_hyphen_values = true, requires = "sweep", conflicts_with_all = ["criterion", "merge"])]
    range: Option<String>,
    /// Run only the K-th of N contiguous blocks of the sweep's targets (1 ≤ K ≤ N), e.g. a
    /// Slurm array task: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true, requires = "sweep", conflicts_with_all = ["criterion", "merge"])]
    shard: Option<String>,
    /// Merge the JSON-lines files of a sharded sweep (writes JSON lines, CSV and SVG to --out).
    #[arg(long, value_name = "FILES", num_args = 1..)]
    merge: Vec<PathBuf>,
    /// With --merge: accept missing shards or targets.
    #[arg(long, requires = "merge", conflicts_with_all = ["criterion", "sweep"])]
    partial: bool,
    /// Start point: a Table 1 row or a parameters file [default: the Table 1 row with the
    /// lowest objective for the target].
    #[arg(long, value_name = "ROW|FILE", conflicts_with = "merge")]
    from: Option<String>,
    /// How one target is tuned: `newton`, the direct method (Newton on the fixed-point
    /// equations P(x*) = x*, ε(x*) = target with the spectral radius ρ ≤ --max-rho, then the
    /// lowest cost of transport), or `nelder-mead`, report §2.6's multistart fminsearch on eq 35
    /// [default: newton for one target unless a Nelder–Mead option below is given; a sweep
    /// runs Nelder–Mead].
    #[arg(long, value_name = "NAME", value_parser = biped_app::tune::METHOD_NAMES, conflicts_with = "merge")]
    method: Option<String>,
    /// The largest spectral radius of the step map accepted as stable: the direct method's
    /// constraint, and what a Nelder–Mead tune's report calls stable.
    #[arg(
        long,
        value_name = "R",
        default_value_t = biped_app::tune::DEFAULT_MAX_RHO,
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    max_rho: f64,
    /// Nelder–Mead starts (start 1 is the start point, the others random perturbations of it).
    #[arg(
        long,
        value_name = "K",
        default_value = "4",
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    starts: String,
    /// Steps of the objective's walk (30 makes `biped walk`'s default 30-step replay exact).
    #[arg(
        long,
        value_name = "N",
        default_value = "10",
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    steps: String,
    /// Seed of the random starts (the result does not depend on the thread count).
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    seed: String,
    /// Walks allowed per start.
    #[arg(
        long,
        value_name = "E",
        default_value = "2000",
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    max_evals: String,
    /// Weight w1 of |ε − ε_d| (eq 35).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 3.0,
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    w1: f64,
    /// Weight w2 of the cost of transport (eq 35).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.001,
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    w2: f64,
    /// Weight of the first-step limit-cycle residual ‖x0 − x⁺‖ (0: off).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.0,
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    cycle_weight: f64,
    /// Judge each candidate by its transient, as report eq 35 does (ε the mean of the walk's
    /// last 10 steps, x0 kept as tuned), instead of at its fixed point (ε of the last step,
    /// plus the periodicity residual; the file gets the fixed point x* = P(x*) as q0, q̇0).
    #[arg(long, conflicts_with = "merge")]
    transient: bool,
    /// Weight w_ρ of the step map's spectral radius ρ at the walk's end (0: off): a larger
    /// weight asks for a more stable gait (not with --transient).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 0.0,
        allow_hyphen_values = true,
        conflicts_with_all = ["merge", "transient"]
    )]
    rho_weight: f64,
    /// Tune under a constant horizontal hip force, N (+ forwards; report §3.5.1); replay the
    /// result with `biped walk --params FILE --hip-force N`.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0.0,
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    hip_force: f64,
    /// Approach a target farther than this (relative) from what the start walks at through
    /// intermediate targets spaced by this ratio (0: straight at it).
    #[arg(
        long,
        value_name = "X",
        default_value_t = 0.15,
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    continuation: f64,
    /// Relative error within which a sweep's target counts as reached.
    #[arg(
        long,
        value_name = "X",
        default_value_t = 0.02,
        allow_hyphen_values = true,
        requires = "sweep",
        conflicts_with_all = ["criterion", "merge"]
    )]
    tolerance: f64,
    /// Worker threads [default: rayon's, all cores or RAYON_NUM_THREADS].
    #[arg(
        long,
        value_name = "N",
        allow_hyphen_values = true,
        conflicts_with = "merge"
    )]
    threads: Option<String>,
    /// A generated model's name or model file [default: the --from file's, else three_link].
    #[arg(long, value_name = "FILE", conflicts_with = "merge")]
    model: Option<String>,
    /// Output: the parameters file of a single tune [default: out/tune-<criterion>-<target>.toml],
    /// or the folder of a sweep or merge [default: out/tune-sweep-<criterion>].
    #[arg(long, value_name = "FILE|DIR")]
    out: Option<PathBuf>,
    /// Print JSON instead of text (and no progress bar).
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    if !a.merge.is_empty() {
        return run_merge(&a);
    }
    if a.sweep.is_none() && (a.criterion.is_none() || a.target.is_none()) {
        bail!(
            "give --criterion NAME --target X (one tune), --sweep NAME (a range of targets) or \
             --merge FILES… (see biped tune --help)"
        );
    }
    match validate::request(&a)?.prepare()? {
        PreparedTune::Direct(p) => direct::run_direct(&a, p),
        PreparedTune::One(p) => run_single(&a, p),
        PreparedTune::Sweep(mut p) => {
            if let Some(s) = &a.shard {
                p.shard = Shard::parse(s).map_err(|e| anyhow::anyhow!("--shard: {e}"))?;
            }
            run_sweep(&a, p)
        }
    }
}

//! `biped transition`: can a gait planned under a hip force be walked into from another
//! state, with the force known from t = 0? A grid of first steps, each solved with the gait's
//! step over a two-step hybrid horizon with a swing-foot clearance penalty, then walked on
//! the hybrid simulator (`biped_control::transition`).

use crate::choice::Player;
use anyhow::{Context, Result};
use biped_control::transition::{
    self, FollowUp, TransitionError, TransitionField, TransitionReport, TransitionSettings,
};
use biped_dynamics::DefaultModel as M;
use serde_json::json;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use crate::cmd::walk;

#[derive(clap::Args)]
pub struct Args {
    /// The gait library the target gait and the start come from: `forced` (built in) or a
    /// schedule file, as `schedule-walk --schedule` reads it.
    #[arg(long, value_name = "NAME|FILE", default_value = "forced")]
    schedule: String,
    /// The gait to walk into, by name [default: the library's gait whose band holds
    /// --hip-force, the one the schedule plays under it].
    #[arg(long, value_name = "NAME")]
    gait: Option<String>,
    /// The constant horizontal hip force from t = 0, N (+ forwards), in the plan and the plant.
    #[arg(long, value_name = "N", default_value_t = -51.0, allow_hyphen_values = true)]
    hip_force: f64,
    /// The start state (q1, q2, q3 in rad, q̇1, q̇2, q̇3 in rad/s) [default: the x0 of the
    /// library's gait for 0 N].
    #[arg(long, allow_hyphen_values = true, value_name = "Q1,Q2,Q3,D1,D2,D3")]
    x_start: Option<String>,
    /// Candidate torso angles α₁ of the first step, rad.
    #[arg(
        long,
        value_name = "A1,A2,…",
        default_value = "0.2,0.4,0.6,0.8,1.0",
        allow_hyphen_values = true
    )]
    alpha: String,
    /// Candidate step lengths of the first step, m.
    #[arg(
        long,
        value_name = "L1,L2,…",
        default_value = "0.1,0.15,0.2,0.25,0.3",
        allow_hyphen_values = true
    )]
    step_length: String,
    /// Candidate durations T₁ of the first step, s.
    #[arg(
        long,
        value_name = "T1,T2,…",
        default_value = "0.25,0.3,0.35,0.4,0.45,0.5",
        allow_hyphen_values = true
    )]
    horizon: String,
    /// Lowest swing-foot height before the last 30 nodes of each step, m (the ground event
    /// is at −0.01).
    #[arg(long, value_name = "Z", default_value_t = -0.008, allow_hyphen_values = true)]
    clearance: f64,
    /// Weight of the clearance penalty (0: none, the report's costs alone).
    #[arg(
        long,
        value_name = "W",
        default_value_t = 1e7,
        allow_hyphen_values = true
    )]
    clearance_weight: f64,
    /// What plays the gait from the first impact on: `ilqr` (its iLQR controller with the
    /// library's impact policy) or `mpc` (the schedule's tracking MPC, on the 0.1 ms plant).
    #[arg(long, value_enum, default_value = "ilqr")]
    then: Player,
    /// Solver iterations per candidate.
    #[arg(long, value_name = "K", default_value_t = 400, value_parser = crate::args::whole_in(1, 10_000), allow_hyphen_values = true)]
    iterations: u64,
    /// Steps of each candidate's walk on the simulator.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    steps: Option<String>,
    /// How many of the best candidates the text lists (most steps walked first; "z low" is
    /// the plan's lowest swing foot before its landing nodes, "t down", "x down" where its
    /// foot first reaches the ground).
    #[arg(long, value_name = "N", default_value_t = 10, value_parser = crate::args::whole_in(0, 100_000), allow_hyphen_values = true)]
    show: u64,
    /// Print JSON (every candidate) instead of text.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The numbers of `flag`'s list.
fn list(flag: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(str::trim)
        .map(|part| {
            part.parse()
                .with_context(|| format!("{flag}: `{part}` is not a number"))
        })
        .collect()
}

/// The flag of a setting of the search.
fn flag(field: TransitionField) -> &'static str {
    match field {
        TransitionField::Alpha => "--alpha",
        TransitionField::StepLength => "--step-length",
        TransitionField::Horizon => "--horizon",
        TransitionField::Grid => "--alpha, --step-length, --horizon",
        TransitionField::Clearance => "--clearance",
        TransitionField::ClearanceWeight => "--clearance-weight",
        TransitionField::HipForce => "--hip-force",
        TransitionField::Gait => "--gait",
    }
}

/// The error naming its flag (a force no band holds points to `--gait`).
fn flagged(e: TransitionError) -> anyhow::Error {
    let f = flag(e.field());
    match e {
        TransitionError::NoBand { .. } => {
            anyhow::anyhow!("{f}: {e}; name one with {}", flag(TransitionField::Gait))
        }
        _ => anyhow::anyhow!("{f}: {e}"),
    }
}

pub fn run(a: Args) -> Result<()> {
    transition::check_force(a.hip_force).map_err(flagged)?;
    let settings = TransitionSettings {
        alphas: list("--alpha", &a.alpha)?,
        step_lengths: list("--step-length", &a.step_length)?,
        horizons: list("--horizon", &a.horizon)?,
        z_min: a.clearance,
        weight: a.clearance_weight,
        max_iter: a.iterations as usize,
        walk_steps: walk::steps(&a.steps, None)?,
        ..TransitionSettings::default()
    };
    settings.check().map_err(flagged)?;
    let n = settings.grid_size();
    let library = crate::cmd::schedule::load(&a.schedule)?;
    let gait =
        transition::target_gait(&library, a.gait.as_deref(), a.hip_force).map_err(flagged)?;
    let start = match &a.x_start {
        Some(s) => walk::x_start("--x-start", s)?,
        None => library.gaits[library.start].params.x0(),
    };

    let then = match a.then {
        Player::Mpc => FollowUp::Mpc,
        Player::Ilqr => FollowUp::Ilqr(gait.impact),
    };
    let bar = crate::progress::bar(
        a.quiet || a.json,
        "{spinner} [{elapsed_precise}] candidate {pos}/{len} {msg}",
    );
    bar.set_length(n as u64);
    let done = AtomicUsize::new(0);
    let clock = Instant::now();
    let results =
        transition::search::<M>(&start, a.hip_force, &gait.params, then, &settings, &|| {
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_position(k as u64);
        })
        .map_err(|e| anyhow::anyhow!("{}: {e}", gait.name))?;
    bar.finish_and_clear();
    let wall = clock.elapsed().as_secs_f64();

    let report = TransitionReport::new(gait, then, a.hip_force, &start, &settings, results);
    if a.json {
        let mut v = serde_json::to_value(&report)?;
        v["seconds"] = json!(wall);
        outln!("{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    let (feasible, plans_walk, walked) = (report.feasible, report.plans_walk, report.walked);
    let order = report.ranked();
    let played = match then {
        FollowUp::Ilqr(policy) => format!("iLQR controller, impacts: {policy}"),
        FollowUp::Mpc => "tracking MPC".into(),
    };
    outln!(
        "entering {} (planned under {} N, {played}) under {} N from t = 0",
        gait.name,
        gait.params.hip_force,
        a.hip_force
    )?;
    outln!("  start x = {:?}", start.as_slice())?;
    outln!(
        "  {n} first step{} (α₁ × step length × T₁), each solved with the gait's step over a two-step horizon \
         ({} iterations at most; swing foot above {} m but in the last {} nodes, weight {:e}), then walked {} steps",
        if n == 1 { "" } else { "s" },
        settings.max_iter,
        settings.z_min,
        settings.landing_nodes,
        settings.weight,
        settings.walk_steps
    )?;
    outln!(
        "  {feasible} solved feasible; {plans_walk} plan a step that keeps the foot clear and touches down ahead of the stance foot at its end; \
         {walked} walk {} steps ({wall:.1} s)",
        settings.walk_steps
    )?;
    let show = (a.show as usize).min(order.len());
    if show > 0 {
        outln!(
            "{:>6} {:>6} {:>6} {:>5} {:>9} {:>9} {:>8} {:>8}  {:>5}  outcome",
            "α₁",
            "L₁ (m)",
            "T₁ (s)",
            "iter",
            "cost",
            "z low",
            "t down",
            "x down",
            "steps"
        )?;
    }
    for r in &order[..show] {
        let c = r.candidate;
        let (t, x) = r.touchdown.map_or(("-".into(), "-".into()), |[t, x]| {
            (format!("{t:.3}"), format!("{x:.3}"))
        });
        outln!(
            "{:>6.2} {:>6.2} {:>6.2} {:>5} {:>9.2} {:>9.4} {t:>8} {x:>8}  {:>5}  {}",
            c.alpha,
            c.step,
            c.horizon,
            r.iterations,
            r.cost,
            r.z_lowest,
            r.steps_walked,
            r.outcome
        )?;
    }
    Ok(())
}

//! `biped robustness`: the standard and the iLQR controller at matched speed — cost of
//! transport, and the perturbation tests of report §3.5.1 (joint-state noise, hip force).

use anyhow::{bail, Context, Result};
use biped_dynamics::DefaultModel as M;
use biped_sim::{Metrics, WalkConfig, WalkParams, Walker};
use biped_solver::robustness::{
    limits, Limits, RobustnessSettings, REPORT_FORCE, REPORT_SIGMA_DQ, REPORT_SIGMA_Q,
};
use biped_solver::walking::{IlqrController, IlqrParams, ImpactPolicy};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The standard controller tuned by `biped tune` to the iLQR cycle's steady velocity.
pub const STANDARD_PRESET: &str = include_str!("../../presets/standard-matched.toml");

#[derive(clap::Args)]
pub struct Args {
    /// iLQR parameters [default: the limit cycle found from Table 2's vel-0.877 row,
    /// cli/presets/ilqr-vel-0.877-cycle.toml].
    #[arg(long, value_name = "FILE")]
    ilqr: Option<PathBuf>,
    /// Standard-controller parameters at the same speed [default: cli/presets/standard-matched.toml].
    #[arg(long, value_name = "FILE")]
    standard: Option<PathBuf>,
    /// Steps each walk must complete.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=10000))]
    steps: u64,
    /// Noise seeds per level (a level passes when every seed's walk completes).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    seeds: u64,
    /// Bisection iterations per limit.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=60))]
    iterations: u64,
    /// iLQR impact policy.
    #[arg(long, default_value = "hold", value_parser = ImpactPolicy::NAMES)]
    impact: String,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

fn ilqr_params(path: Option<&Path>) -> Result<IlqrParams> {
    Ok(match path {
        Some(p) => IlqrParams::read(p)?,
        None => crate::cmd::ilqr::row_params(crate::cmd::ilqr::CYCLE_ROW)?,
    })
}

fn standard_params(path: Option<&Path>) -> Result<WalkParams> {
    Ok(match path {
        Some(p) => WalkParams::read(p)?,
        None => WalkParams::from_toml(STANDARD_PRESET, Path::new("cli/presets/standard-matched.toml"))?,
    })
}

pub fn run(a: Args) -> Result<()> {
    let ilqr = ilqr_params(a.ilqr.as_deref())?;
    let standard = standard_params(a.standard.as_deref())?;
    let policy: ImpactPolicy = a.impact.parse().map_err(|e: String| anyhow::anyhow!("--impact: {e}"))?;
    let settings = RobustnessSettings {
        steps: a.steps as usize,
        seeds: (1..=a.seeds).collect(),
        iterations: a.iterations as usize,
        ..RobustnessSettings::default()
    };
    let cfg = WalkConfig {
        steps: settings.steps,
        ..WalkConfig::default()
    };
    let walker = Walker::<M>::new(cfg)?;

    // Matched speed: both walks, their steady velocity and cost of transport.
    let mut std_ctrl = standard.controller.build();
    let std_walk = walker.run(&standard.x0(), &mut std_ctrl);
    let mut ilqr_ctrl = IlqrController::<M>::new(&ilqr, policy)
        .map_err(|e| anyhow::anyhow!("iLQR parameters: {e}"))?;
    let ilqr_walk = walker.run(&ilqr.x0(), &mut ilqr_ctrl);
    let (ms, mi) = (Metrics::of(&std_walk), Metrics::of(&ilqr_walk));
    for (name, w) in [("standard", &std_walk), ("iLQR", &ilqr_walk)] {
        if !w.outcome.is_completed() {
            bail!("the {name} controller does not complete {} steps unperturbed: {}", settings.steps, w.outcome);
        }
    }
    let cot_change = (mi.cot - ms.cot) / ms.cot;

    let hidden = a.quiet || a.json || !std::io::stderr().is_terminal();
    let bar = ProgressBar::with_draw_target(
        None,
        if hidden { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
    );
    bar.set_style(ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {pos} walks").context("template")?);
    bar.set_prefix("standard controller");
    let l_std = limits::<M, _>(&mut std_ctrl, &standard.x0(), &settings, |n| bar.set_position(n as u64))?;
    bar.set_prefix("iLQR controller");
    let l_ilqr = limits::<M, _>(&mut ilqr_ctrl, &ilqr.x0(), &settings, |n| bar.set_position(n as u64))?;
    bar.finish_and_clear();

    let row = |l: &Limits| {
        json!({
            "sigma_q_angles_only": Limits::sigma_q(l.angle_scale), "angle_scale": l.angle_scale,
            "sigma_dq_velocities_only": Limits::sigma_dq(l.velocity_scale), "velocity_scale": l.velocity_scale,
            "both_scale": l.both_scale, "sigma_q_both": Limits::sigma_q(l.both_scale),
            "sigma_dq_both": Limits::sigma_dq(l.both_scale),
            "hip_force_n": [l.force_backward, l.force_forward], "walks": l.walks,
        })
    };
    if a.json {
        let j = json!({
            "steps": settings.steps, "seeds": settings.seeds, "bisection_iterations": settings.iterations,
            "max_scale": settings.max_scale, "max_force": settings.max_force,
            "reference_sigma_q": REPORT_SIGMA_Q, "reference_sigma_dq": REPORT_SIGMA_DQ,
            "impact_policy": policy,
            "standard": { "params": standard, "velocity": ms.steady.velocity, "cot": ms.cot, "limits": row(&l_std) },
            "ilqr": { "params": ilqr, "velocity": mi.steady.velocity, "cot": mi.cot, "limits": row(&l_ilqr) },
            "cot_change_ilqr_vs_standard": cot_change,
            "report_ilqr": { "sigma_q": REPORT_SIGMA_Q, "sigma_dq": REPORT_SIGMA_DQ, "hip_force_n": REPORT_FORCE, "cot_change": [-0.4, -0.3] },
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    println!("{} steps on model {}, dopri (rtol 1e-8, atol 1e-10)", settings.steps, walk_model());
    println!("{:<10} {:>10} {:>10} {:>10}", "controller", "v (m/s)", "CoT (J/m)", "step (m)");
    println!("{:<10} {:>10.4} {:>10.2} {:>10.4}", "standard", ms.steady.velocity, ms.cot, ms.steady.step_length);
    println!("{:<10} {:>10.4} {:>10.2} {:>10.4}", "iLQR", mi.steady.velocity, mi.cot, mi.steady.step_length);
    println!(
        "iLQR cost of transport {:+.1} % against the standard controller (report: 30–40 % lower)",
        100.0 * cot_change
    );
    println!();
    println!(
        "largest perturbation survived for {} steps (noise: σ = s·σ_ref, σ_ref = σ_q {:?} rad, σ_q̇ {:?} rad/s, ±3σ, all of {} seeds; bisection {} iterations):",
        settings.steps, REPORT_SIGMA_Q, REPORT_SIGMA_DQ, settings.seeds.len(), settings.iterations
    );
    println!("{:<12} {:>10} {:>12} {:>8} {:>22}", "controller", "s angles", "s velocities", "s both", "hip force (N)");
    for (name, l) in [("standard", &l_std), ("iLQR", &l_ilqr)] {
        println!(
            "{:<12} {:>10.3} {:>12.3} {:>8.3} {:>22}",
            name,
            l.angle_scale,
            l.velocity_scale,
            l.both_scale,
            format!("[{:.1}, {:.1}]", l.force_backward, l.force_forward)
        );
    }
    println!(
        "{:<12} {:>10.3} {:>12.3} {:>8.3} {:>22}",
        "report iLQR", 1.0, 1.0, 1.0, format!("[{:.1}, {:.1}]", REPORT_FORCE[0], REPORT_FORCE[1])
    );
    Ok(())
}

fn walk_model() -> &'static str {
    <M as biped_dynamics::Model>::NAME
}

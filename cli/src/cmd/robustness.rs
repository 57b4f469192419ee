//! `biped robustness`: the standard and the iLQR controller at matched speed — cost of
//! transport, and the perturbation tests of report §3.5.1 (joint-state noise, hip force).

use anyhow::{bail, Result};
use biped_control::robustness::{
    limits, Limits, RobustnessSettings, REPORT_FORCE, REPORT_SIGMA_DQ, REPORT_SIGMA_Q,
};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy};
use biped_dynamics::DefaultModel as M;
use biped_sim::{Metrics, WalkConfig, WalkParams, Walker};
use indicatif::ProgressBar;
use serde_json::json;
use std::path::Path;

/// Standard controllers tuned by `biped tune` to the steady velocity of an iLQR preset:
/// (`--standard` name, file, text).
pub const STANDARD_PRESETS: [(&str, &str, &str); 3] = [
    (
        "matched-0.88",
        "presets/standard-matched-0.88.toml",
        include_str!("../../../presets/standard-matched-0.88.toml"),
    ),
    (
        "matched-0.63",
        "presets/standard-matched-0.63.toml",
        include_str!("../../../presets/standard-matched-0.63.toml"),
    ),
    (
        "matched-0.8",
        "presets/standard-matched-0.8.toml",
        include_str!("../../../presets/standard-matched-0.8.toml"),
    ),
];

/// The default pairs at matched speed: (iLQR preset, standard preset).
pub(crate) const PAIRS: [(&str, &str); 2] = [
    ("vel-0.877-cycle", "matched-0.88"),
    ("freq-1.7-cycle", "matched-0.63"),
];

#[derive(clap::Args)]
pub struct Args {
    /// iLQR parameters: a file, a Table 2 row, the report's §3.5.1 row robust-0.8 or a
    /// limit-cycle preset (vel-0.877-cycle, freq-1.7-cycle) [default: both presets, each
    /// against its matched standard controller].
    #[arg(long, value_name = "FILE|NAME")]
    ilqr: Option<String>,
    /// Standard-controller parameters at the iLQR gait's speed: a file, a Table 1 row or a
    /// preset (matched-0.88, matched-0.63) [default: the preset matching --ilqr's preset, else
    /// matched-0.88].
    #[arg(long, value_name = "FILE|NAME")]
    standard: Option<String>,
    /// Steps each walk must complete.
    #[arg(long, default_value_t = 30, value_parser = crate::args::whole_in(1, 10000), allow_hyphen_values = true)]
    steps: u64,
    /// Noise seeds per level (a level passes when every seed's walk completes).
    #[arg(long, default_value_t = 5, value_parser = crate::args::whole_in(1, 1000), allow_hyphen_values = true)]
    seeds: u64,
    /// Bisection iterations per limit [default: 10; 6 with --controllers].
    #[arg(long, value_parser = crate::args::whole_in(1, 60), allow_hyphen_values = true)]
    iterations: Option<u64>,
    /// Run the perturbation suite of these controllers instead of the matched pairs:
    /// standard, ilqr (every impact policy; or one of ilqr-hold, ilqr-periodic, ilqr-replan),
    /// mpc (both costs: mpc-task on mpc-walk's horizon, mpc-track with --cost track --index
    /// phase --horizon 0.1) — each at the --gaits, with and without the state estimator (--estimator): noise
    /// (angles and velocities), hip force, pushes, terrain and a mismatched plant (--mismatch).
    #[arg(long, value_name = "LIST", conflicts_with_all = ["ilqr", "standard"])]
    controllers: Option<String>,
    /// Gaits of the suite: 0.88 (vel-0.877-cycle; standard matched-0.88), 0.8 (robust-0.8;
    /// standard matched-0.8).
    #[arg(
        long,
        value_name = "LIST",
        default_value = "0.88,0.8",
        requires = "controllers"
    )]
    gaits: String,
    /// State estimator of the suite: none, ekf (an extended Kalman filter for the report's
    /// sensor noise, at 1 kHz) or both.
    #[arg(long, default_value = "both", requires = "controllers")]
    estimator: String,
    /// Plant of the suite's model-mismatch walk (the controllers stay designed for
    /// three_link).
    #[arg(
        long,
        value_name = "MODEL",
        default_value = "heavy_torso",
        requires = "controllers"
    )]
    mismatch: String,
    /// Folder of the suite's robustness.json and robustness.svg (bar chart) [default:
    /// out/robustness].
    #[arg(long, value_name = "DIR", requires = "controllers")]
    out: Option<std::path::PathBuf>,
    /// iLQR impact policy.
    #[arg(long, default_value = "periodic", value_enum)]
    impact: crate::choice::Impact,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub(crate) fn ilqr_params(arg: &str) -> Result<IlqrParams> {
    let path = Path::new(arg);
    if path.exists() || arg.ends_with(".toml") {
        return crate::args::ilqr_params("--ilqr", "biped robustness --ilqr", path);
    }
    crate::cmd::ilqr::row_params("--ilqr", arg)
}

pub(crate) fn standard_params(arg: &str) -> Result<WalkParams> {
    if let Some((_, file, text)) = STANDARD_PRESETS.iter().find(|p| p.0 == arg) {
        return Ok(WalkParams::from_toml(text, Path::new(file))?);
    }
    if let Some(r) = biped_sim::row(arg) {
        return Ok(r.params());
    }
    let path = Path::new(arg);
    if path.exists() || arg.ends_with(".toml") {
        return crate::args::standard_params("--standard", "biped robustness --standard", path);
    }
    bail!(
        "--standard: `{arg}` is not a file, a Table 1 row ({}) or a preset ({})",
        biped_sim::params::row_names().join(", "),
        STANDARD_PRESETS.map(|p| p.0).join(", ")
    )
}

/// The (iLQR, standard) pairs to compare.
fn pairs(a: &Args) -> Vec<(String, String)> {
    match (&a.ilqr, &a.standard) {
        (None, None) => PAIRS
            .iter()
            .map(|(i, s)| (i.to_string(), s.to_string()))
            .collect(),
        (i, s) => {
            let i = i.clone().unwrap_or_else(|| PAIRS[0].0.to_string());
            let s = s.clone().unwrap_or_else(|| {
                PAIRS
                    .iter()
                    .find(|p| p.0 == i)
                    .map_or(PAIRS[0].1, |p| p.1)
                    .to_string()
            });
            vec![(i, s)]
        }
    }
}

pub fn run(a: Args) -> Result<()> {
    let policy = ImpactPolicy::from(a.impact);
    if let Some(list) = &a.controllers {
        let bar = crate::progress::bar(
            a.quiet || a.json,
            "{spinner} {prefix} [{elapsed_precise}] {pos} walks",
        );
        let choice = crate::cmd::suite::Choice {
            controllers: list.clone(),
            gaits: a.gaits.clone(),
            estimator: a.estimator.clone(),
            mismatch: a.mismatch.clone(),
            steps: a.steps as usize,
            seeds: a.seeds,
            iterations: a.iterations.unwrap_or(6) as usize,
            out: Some(a.out.clone().unwrap_or_else(|| "out/robustness".into())),
            json: a.json,
        };
        return crate::cmd::suite::run(choice, &bar);
    }
    let settings = RobustnessSettings {
        steps: a.steps as usize,
        seeds: (1..=a.seeds).collect(),
        iterations: a.iterations.unwrap_or(10) as usize,
        ..RobustnessSettings::default()
    };
    let mut inputs = Vec::new();
    for (i, s) in pairs(&a) {
        inputs.push((i.clone(), s.clone(), ilqr_params(&i)?, standard_params(&s)?));
    }
    let hidden = a.quiet || a.json;
    let bar = crate::progress::bar(hidden, "{spinner} {prefix} [{elapsed_precise}] {pos} walks");
    let mut results = Vec::new();
    for (iname, sname, ilqr, standard) in &inputs {
        results.push(compare(
            iname, sname, ilqr, standard, policy, &settings, &bar,
        )?);
    }
    bar.finish_and_clear();
    if a.json {
        let j = json!({
            "steps": settings.steps, "seeds": settings.seeds, "bisection_iterations": settings.iterations,
            "max_scale": settings.max_scale, "max_force": settings.max_force,
            "reference_sigma_q": REPORT_SIGMA_Q, "reference_sigma_dq": REPORT_SIGMA_DQ,
            "impact_policy": policy,
            "pairs": results,
            "report_ilqr": { "sigma_q": REPORT_SIGMA_Q, "sigma_dq": REPORT_SIGMA_DQ, "hip_force_n": REPORT_FORCE, "cot_change": [-0.4, -0.3] },
        });
        outln!("{}", serde_json::to_string_pretty(&j)?)?;
        return Ok(());
    }
    outln!(
        "{} steps on model {}, dopri (rtol 1e-8, atol 1e-10); noise σ = s·σ_ref with σ_ref = σ_q {:?} rad, σ_q̇ {:?} rad/s, clipped at ±3σ, all of {} seeds; bisection {} iterations",
        settings.steps, walk_model(), REPORT_SIGMA_Q, REPORT_SIGMA_DQ, settings.seeds.len(), settings.iterations
    )?;
    for r in &results {
        print_pair(r)?;
    }
    outln!(
        "\nreport's iLQR: s = 1 (σ_q {:?}, σ_q̇ {:?}), hip force [{}, {}] N, CoT 30–40 % lower",
        REPORT_SIGMA_Q,
        REPORT_SIGMA_DQ,
        REPORT_FORCE[0],
        REPORT_FORCE[1]
    )?;
    outln!("(measured: noise on the state the controller sees, 1 kHz samples interpolated; x+: the same σ added to the true state after every impact)")?;
    Ok(())
}

/// Both controllers at matched speed: their walks and perturbation limits.
pub(crate) fn compare(
    iname: &str,
    sname: &str,
    ilqr: &IlqrParams,
    standard: &WalkParams,
    policy: ImpactPolicy,
    settings: &RobustnessSettings,
    bar: &ProgressBar,
) -> Result<serde_json::Value> {
    let cfg = WalkConfig {
        steps: settings.steps,
        ..WalkConfig::default()
    };
    let walker = Walker::<M>::new(cfg)?;
    let mut std_ctrl = standard.controller.build();
    let std_walk = walker.run(&standard.x0(), &mut std_ctrl);
    let mut ilqr_ctrl = IlqrController::<M>::new(ilqr, policy)
        .map_err(|e| anyhow::anyhow!("iLQR parameters {iname}: {e}"))?;
    let ilqr_walk = walker.run(&ilqr.x0(), &mut ilqr_ctrl);
    for (name, w) in [(sname, &std_walk), (iname, &ilqr_walk)] {
        if !w.outcome.is_completed() {
            bail!(
                "{name} does not complete {} steps unperturbed: {}",
                settings.steps,
                w.outcome
            );
        }
    }
    let (ms, mi) = (Metrics::of(&std_walk), Metrics::of(&ilqr_walk));
    bar.set_prefix(format!("standard {sname}"));
    let l_std = limits::<M, _>(&mut std_ctrl, &standard.x0(), settings, |n| {
        bar.set_position(n as u64)
    })?;
    bar.set_prefix(format!("iLQR {iname}"));
    let l_ilqr = limits::<M, _>(&mut ilqr_ctrl, &ilqr.x0(), settings, |n| {
        bar.set_position(n as u64)
    })?;
    let side = |name: &str, m: &Metrics, l: &Limits| {
        json!({
            "name": name, "velocity": m.steady.velocity, "cot": m.cot, "step_length": m.steady.step_length,
            "limits": {
                "angle_scale": l.angle_scale, "sigma_q_angles_only": Limits::sigma_q(l.angle_scale),
                "velocity_scale": l.velocity_scale, "sigma_dq_velocities_only": Limits::sigma_dq(l.velocity_scale),
                "both_scale": l.both_scale, "impact_scale": l.impact_scale,
                "hip_force_n": [l.force_backward, l.force_forward], "walks": l.walks,
            },
        })
    };
    Ok(json!({
        "standard": side(sname, &ms, &l_std),
        "ilqr": side(iname, &mi, &l_ilqr),
        "cot_change_ilqr_vs_standard": (mi.cot - ms.cot) / ms.cot,
    }))
}

fn print_pair(r: &serde_json::Value) -> Result<()> {
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    outln!()?;
    outln!(
        "{:<22} {:>8} {:>9} {:>7} | {:>6} {:>10} {:>6} {:>6} {:>16}",
        "controller",
        "v (m/s)",
        "CoT (J/m)",
        "step",
        "angles",
        "velocities",
        "both",
        "x+",
        "hip force (N)"
    )?;
    for (kind, label) in [("standard", "standard"), ("ilqr", "iLQR")] {
        let c = &r[kind];
        let l = &c["limits"];
        outln!(
            "{:<22} {:>8.4} {:>9.2} {:>7.4} | {:>6.3} {:>10.3} {:>6.3} {:>6.3} {:>16}",
            format!("{label} {}", c["name"].as_str().unwrap_or("")),
            f(&c["velocity"]),
            f(&c["cot"]),
            f(&c["step_length"]),
            f(&l["angle_scale"]),
            f(&l["velocity_scale"]),
            f(&l["both_scale"]),
            f(&l["impact_scale"]),
            format!(
                "[{:.1}, {:.1}]",
                f(&l["hip_force_n"][0]),
                f(&l["hip_force_n"][1])
            )
        )?;
    }
    outln!(
        "iLQR cost of transport {:+.1} % against the standard controller",
        100.0 * f(&r["cot_change_ilqr_vs_standard"])
    )?;
    Ok(())
}

fn walk_model() -> &'static str {
    <M as biped_dynamics::Model>::NAME
}

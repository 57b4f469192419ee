//! `biped robustness --controllers …`: the perturbation suite of every controller at two
//! speeds — measurement noise, constant hip force each way, pushes, uneven terrain and a
//! plant the controller was not designed for — as a table, JSON and a bar chart.

use anyhow::{bail, Context, Result};
use biped_control::estimator::{Ekf, EkfSettings};
use biped_control::mpc::{
    MpcController, MpcCost, MpcSettings, PlanIndex, DEFAULT_HORIZON_MARGIN, DEFAULT_SUBSTEPS,
};
use biped_control::robustness::{
    suite, SuiteLimits, SuiteSettings, REPORT_FORCE, REPORT_SIGMA_DQ, REPORT_SIGMA_Q,
};
use biped_control::schedule::library::GaitPlayer;
use biped_control::schedule::{ForceScheduled, ScheduleSettings};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy};
use biped_dynamics::{with_model, DefaultModel as M};
use biped_sim::control::{Controller, U_MAX};
use biped_sim::{Integrator, Metrics, WalkConfig, WalkParams, Walker};
use plotters::prelude::*;
use serde::Serialize;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The gaits of the suite: (name, iLQR/MPC preset, standard preset).
pub const GAITS: [(&str, &str, &str); 2] = [
    ("0.88", "vel-0.877-cycle", "matched-0.88"),
    ("0.8", "robust-0.8", "matched-0.8"),
];

/// The controllers `--controllers` names; `ilqr` is every impact policy, `mpc` both costs.
pub const CONTROLLERS: [&str; 10] = [
    "standard",
    "ilqr",
    "ilqr-hold",
    "ilqr-periodic",
    "ilqr-replan",
    "mpc",
    "mpc-task",
    "mpc-track",
    "scheduled",
    "scheduled-mpc",
];

/// The estimator settings of a controller's rows at `gait`: the schedule's library is built
/// on robust-0.8 (the 0.8 m/s gait) and carries its own filter, so it has one row there.
fn rows_of(kind: Kind, gait: &str, estimators: &[bool]) -> Vec<bool> {
    match kind {
        Kind::Scheduled(_) if gait != SCHEDULED_GAIT => vec![],
        Kind::Scheduled(_) => vec![true],
        _ => estimators.to_vec(),
    }
}

/// The gait the force schedule is run at.
const SCHEDULED_GAIT: &str = "0.8";

/// The horizon of the tracking MPC (s): short of the impact for most of a step, ending on
/// the periodic value function.
pub const TRACK_HORIZON: f64 = 0.1;

/// A controller of the suite.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Standard,
    Ilqr(ImpactPolicy),
    Mpc(MpcCost),
    /// The built-in force schedule (`schedule-walk`), its gaits played by the iLQR
    /// controller or the tracking MPC, behind its own filter of the force.
    Scheduled(GaitPlayer),
}

impl Kind {
    fn name(&self) -> String {
        match self {
            Kind::Standard => "standard".into(),
            Kind::Ilqr(p) => format!("ilqr-{p}"),
            Kind::Mpc(MpcCost::Task) => "mpc-task".into(),
            Kind::Mpc(MpcCost::Track) => "mpc-track".into(),
            Kind::Scheduled(GaitPlayer::Ilqr) => "scheduled".into(),
            Kind::Scheduled(GaitPlayer::Mpc) => "scheduled-mpc".into(),
        }
    }
}

/// The suite's choices from the command line.
pub(crate) struct Choice {
    pub controllers: String,
    pub gaits: String,
    pub estimator: String,
    pub mismatch: String,
    pub steps: usize,
    pub seeds: u64,
    pub iterations: usize,
    pub out: Option<PathBuf>,
    pub json: bool,
}

fn kinds(list: &str) -> Result<Vec<Kind>> {
    let mut v = Vec::new();
    for name in list.split(',').map(str::trim) {
        let add: Vec<Kind> = match name {
            "standard" => vec![Kind::Standard],
            "ilqr" => vec![
                Kind::Ilqr(ImpactPolicy::Hold),
                Kind::Ilqr(ImpactPolicy::Periodic),
                Kind::Ilqr(ImpactPolicy::Replan),
            ],
            "mpc" => vec![Kind::Mpc(MpcCost::Task), Kind::Mpc(MpcCost::Track)],
            "mpc-task" => vec![Kind::Mpc(MpcCost::Task)],
            "mpc-track" => vec![Kind::Mpc(MpcCost::Track)],
            "scheduled" => vec![Kind::Scheduled(GaitPlayer::Ilqr)],
            "scheduled-mpc" => vec![Kind::Scheduled(GaitPlayer::Mpc)],
            n => match n.strip_prefix("ilqr-").map(str::parse::<ImpactPolicy>) {
                Some(Ok(p)) => vec![Kind::Ilqr(p)],
                _ => bail!(
                    "--controllers: `{name}` is not a controller ({})",
                    CONTROLLERS.join(", ")
                ),
            },
        };
        for k in add {
            if !v.contains(&k) {
                v.push(k);
            }
        }
    }
    Ok(v)
}

fn gaits(list: &str) -> Result<Vec<(&'static str, &'static str, &'static str)>> {
    list.split(',')
        .map(str::trim)
        .map(|g| {
            GAITS.iter().copied().find(|x| x.0 == g).with_context(|| {
                format!(
                    "--gaits: `{g}` is not a gait of the suite ({})",
                    GAITS.map(|x| x.0).join(", ")
                )
            })
        })
        .collect()
}

fn estimators(s: &str) -> Result<Vec<bool>> {
    Ok(match s {
        "none" => vec![false],
        "ekf" => vec![true],
        "both" => vec![false, true],
        _ => bail!("--estimator: `{s}` is not one of none, ekf, both"),
    })
}

/// One row of the suite.
#[derive(Serialize)]
struct Row {
    gait: &'static str,
    controller: String,
    estimator: &'static str,
    params: &'static str,
    plant: String,
    velocity: f64,
    cot: f64,
    limits: SuiteLimits,
    mismatch: Mismatch,
}

impl Row {
    /// The controller's name, `+ekf` behind the filter (a schedule has a filter of its own).
    fn label(&self) -> String {
        let ekf = if self.estimator == "ekf" { "+ekf" } else { "" };
        format!("{}{ekf}", self.controller)
    }
}

/// The unperturbed walk on the mismatched plant.
#[derive(Serialize)]
struct Mismatch {
    plant: String,
    completed: bool,
    steps: usize,
    velocity: Option<f64>,
}

/// The plant of a controller: the MPC's and the filter's ticked semi-implicit Euler, else the
/// default adaptive method.
fn plant(ticked: bool) -> Integrator {
    if ticked {
        MpcSettings::default().plant_integrator(DEFAULT_SUBSTEPS)
    } else {
        WalkConfig::default().integrator
    }
}

/// The EKF of the suite: the report's sensors at 1 kHz.
fn ekf_settings() -> EkfSettings {
    EkfSettings::for_sensors(REPORT_SIGMA_Q, REPORT_SIGMA_DQ, U_MAX)
}

/// What builds a fresh controller for each walk running at a time.
type Factory<'a> = dyn Fn() -> Box<dyn Controller + Send> + Sync + 'a;

/// The MPC of the suite: no time budget (its iterations, and so the results, do not depend
/// on the machine's load); the task cost on `mpc-walk`'s default horizon, which crosses the
/// impact, or the tracking cost read by phase on [`TRACK_HORIZON`].
fn mpc_settings(kind: Kind, ilqr: &IlqrParams) -> MpcSettings {
    let base = MpcSettings {
        time_budget: f64::INFINITY,
        ..MpcSettings::default()
    };
    match kind {
        Kind::Mpc(MpcCost::Track) => MpcSettings {
            horizon: TRACK_HORIZON,
            index: PlanIndex::Phase,
            cost: MpcCost::Track,
            ..base
        },
        _ => MpcSettings {
            horizon: ilqr.horizon + DEFAULT_HORIZON_MARGIN,
            ..base
        },
    }
}

/// Builds the controller `kind` (behind the filter with `ekf`) and hands it to `f`.
fn with_controller<R>(
    kind: Kind,
    ekf: bool,
    ilqr: &IlqrParams,
    standard: &WalkParams,
    f: &mut dyn FnMut(&Factory) -> R,
) -> Result<R> {
    // Built once here so that a bad parameter set is an error; the factories below build the
    // same parameters again, which cannot fail then.
    let mpc_settings = mpc_settings(kind, ilqr);
    match kind {
        Kind::Standard => {}
        Kind::Ilqr(p) => {
            IlqrController::<M>::new(ilqr, p).map_err(|e| anyhow::anyhow!("iLQR {e}"))?;
        }
        Kind::Mpc(_) => {
            MpcController::<M>::new(ilqr, mpc_settings).map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        Kind::Scheduled(player) => {
            crate::cmd::schedule::build(&crate::cmd::schedule::load("forced")?, player)?;
        }
    }
    let library = match kind {
        Kind::Scheduled(_) => Some(crate::cmd::schedule::load("forced")?),
        _ => None,
    };
    let ocp = ilqr.ocp();
    let make = move || -> Box<dyn Controller + Send> {
        let bare: Box<dyn Controller + Send> = match kind {
            Kind::Standard => Box::new(standard.controller.build()),
            Kind::Ilqr(p) => Box::new(IlqrController::<M>::new(ilqr, p).expect("built above")),
            Kind::Mpc(_) => {
                Box::new(MpcController::<M>::new(ilqr, mpc_settings).expect("built above"))
            }
            // The schedule carries its own filter, of the state and the hip force.
            Kind::Scheduled(player) => {
                let library = library.as_ref().expect("loaded above for this kind");
                let gaits = library.build(player).expect("built above");
                return Box::new(
                    ForceScheduled::<_, M>::new(gaits, &ocp, ScheduleSettings::new(ekf_settings()))
                        .expect("the built-in schedule holds 0 N"),
                );
            }
        };
        if ekf {
            Box::new(Ekf::<_, M>::new(bare, &ocp, ekf_settings()))
        } else {
            bare
        }
    };
    Ok(f(&make))
}

pub(crate) fn run(c: Choice, bar: &indicatif::ProgressBar) -> Result<()> {
    let kinds = kinds(&c.controllers)?;
    let gaits = gaits(&c.gaits)?;
    let estimators = estimators(&c.estimator)?;
    if !biped_dynamics::MODELS.contains(&c.mismatch.as_str()) {
        bail!(
            "--mismatch: `{}` is not a generated model ({})",
            c.mismatch,
            biped_dynamics::MODELS.join(", ")
        );
    }
    if let Some(dir) = &c.out {
        std::fs::create_dir_all(dir).with_context(|| format!("--out {}", dir.display()))?;
    }
    let settings = SuiteSettings {
        steps: c.steps,
        seeds: (1..=c.seeds).collect(),
        iterations: c.iterations,
        ..SuiteSettings::default()
    };
    let total: usize = gaits
        .iter()
        .flat_map(|g| kinds.iter().map(|&k| rows_of(k, g.0, &estimators).len()))
        .sum();
    if total == 0 {
        bail!("--controllers: the force schedule runs at gait {SCHEDULED_GAIT} only; add it to --gaits");
    }
    let mut rows = Vec::new();
    for (gait, ilqr_name, std_name) in &gaits {
        let ilqr = crate::cmd::robustness::ilqr_params(ilqr_name)?;
        let standard = crate::cmd::robustness::standard_params(std_name)?;
        for &kind in &kinds {
            for ekf in rows_of(kind, gait, &estimators) {
                let label = format!(
                    "{}/{total} {gait} m/s {}{}",
                    rows.len() + 1,
                    kind.name(),
                    if ekf { "+ekf" } else { "" }
                );
                bar.set_prefix(label);
                let ticked = ekf || matches!(kind, Kind::Mpc(_));
                let estimator = match (kind, ekf) {
                    (Kind::Scheduled(_), _) => "ekf-force",
                    (_, true) => "ekf",
                    _ => "none",
                };
                let cfg = WalkConfig {
                    steps: c.steps,
                    integrator: plant(ticked),
                    ..WalkConfig::default()
                };
                let s = SuiteSettings {
                    walk: cfg,
                    ..settings.clone()
                };
                let (x0, params) = match kind {
                    Kind::Standard => (standard.x0(), *std_name),
                    Kind::Scheduled(_) => (ilqr.x0(), "forced"),
                    _ => (ilqr.x0(), *ilqr_name),
                };
                let row = with_controller(kind, ekf, &ilqr, &standard, &mut |make| {
                    let nominal = Walker::<M>::new(cfg)?.run(&x0, &mut make());
                    let metrics = Metrics::of(&nominal);
                    let limits = suite::<M, _, _>(make, &x0, &s, |n| bar.set_position(n as u64))?;
                    let mismatch = mismatch_walk(&c.mismatch, cfg, &x0, make)?;
                    anyhow::Ok(Row {
                        gait,
                        controller: kind.name(),
                        estimator,
                        params,
                        plant: plant_name(&cfg.integrator),
                        velocity: metrics.steady.velocity,
                        cot: metrics.cot,
                        limits,
                        mismatch,
                    })
                })??;
                rows.push(row);
            }
        }
    }
    bar.finish_and_clear();
    let j = json!({
        "steps": settings.steps, "seeds": settings.seeds, "bisection_iterations": settings.iterations,
        "max_scale": settings.max_scale, "max_force": settings.max_force,
        "max_push": settings.max_push, "max_terrain": settings.max_terrain,
        "reference_sigma_q": REPORT_SIGMA_Q, "reference_sigma_dq": REPORT_SIGMA_DQ,
        "push": "a 10 ms pulse at a step uniform in 3..=10, a start uniform in the first 80 % of the unperturbed step, either direction; one per seed",
        "terrain": "footfall heights uniform in ±amplitude, one draw per step and seed",
        "report_ilqr": { "noise_scale": 1.0, "hip_force_n": REPORT_FORCE },
        "results": rows,
    });
    if let Some(dir) = &c.out {
        let path = dir.join("robustness.json");
        std::fs::write(&path, serde_json::to_string_pretty(&j)?)
            .with_context(|| format!("writing {}", path.display()))?;
        chart(&rows, &dir.join("robustness.svg"))?;
    }
    if c.json {
        outln!("{}", serde_json::to_string_pretty(&j)?)?;
        return Ok(());
    }
    outln!(
        "largest perturbation survived for {} steps by all of {} seeds (bisection, {} iterations); noise in multiples of the report's σ (σ_q {:?} rad, σ_q̇ {:?} rad/s, ±3σ, 1 kHz)",
        settings.steps, settings.seeds.len(), settings.iterations, REPORT_SIGMA_Q, REPORT_SIGMA_DQ
    )?;
    outln!(
        "{:<5} {:<18} {:<16} {:>7} {:>8} | {:>6} {:>16} {:>8} {:>8} | {:<12}",
        "gait",
        "controller",
        "params",
        "v (m/s)",
        "CoT",
        "noise",
        "hip force (N)",
        "push N·s",
        "terrain",
        "mismatch"
    )?;
    for r in &rows {
        let l = &r.limits;
        if !l.nominal {
            outln!(
                "{:<5} {:<18} {:<16} does not complete the unperturbed walk ({} steps)",
                r.gait,
                r.label(),
                r.params,
                settings.steps
            )?;
            continue;
        }
        outln!(
            "{:<5} {:<18} {:<16} {:>7.4} {:>8.2} | {:>6.3} {:>16} {:>8.2} {:>6.1}mm | {:<12}",
            r.gait,
            r.label(),
            r.params,
            r.velocity,
            r.cot,
            l.noise_scale,
            format!("[{:.1}, {:.1}]", l.hip_force_min + 0.0, l.hip_force_max),
            l.push_max,
            l.terrain_max * 1e3,
            match r.mismatch.velocity {
                Some(v) if r.mismatch.completed => format!("walks {v:.3}"),
                _ => format!("falls in {}", r.mismatch.steps + 1),
            }
        )?;
    }
    outln!(
        "report's iLQR: noise 1, hip force [{}, {}] N; mismatch: the unperturbed walk on plant {}",
        REPORT_FORCE[0],
        REPORT_FORCE[1],
        c.mismatch
    )?;
    if let Some(dir) = &c.out {
        outln!(
            "wrote {} and {}",
            dir.join("robustness.json").display(),
            dir.join("robustness.svg").display()
        )?;
    }
    Ok(())
}

fn plant_name(i: &Integrator) -> String {
    match i {
        Integrator::SemiImplicit { dt } => format!("semi-implicit Euler, dt {dt} s"),
        Integrator::Dopri { rtol, atol } => format!("dopri (rtol {rtol:e}, atol {atol:e})"),
        other => format!("{other:?}"),
    }
}

/// The unperturbed walk of a controller designed for `three_link` on plant `name`.
fn mismatch_walk(
    name: &str,
    cfg: WalkConfig,
    x0: &biped_sim::State,
    make: &Factory,
) -> Result<Mismatch> {
    let walk = with_model!(name, P => Walker::<P>::new(cfg).map(|w| w.run(x0, &mut make())))
        .context("resolved model")??;
    let completed = walk.outcome.is_completed();
    Ok(Mismatch {
        plant: name.to_string(),
        completed,
        steps: walk.steps.len(),
        velocity: completed.then(|| Metrics::of(&walk).steady.velocity),
    })
}

/// Bars of each limit, one panel per perturbation, with the report's claim as a line.
fn chart(rows: &[Row], path: &Path) -> Result<()> {
    let labels: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{} {}{}",
                r.gait,
                r.label(),
                if r.limits.nominal {
                    ""
                } else {
                    " (falls unperturbed)"
                }
            )
        })
        .collect();
    type Get = fn(&SuiteLimits) -> f64;
    let panels: [(&str, Get, Option<f64>); 5] = [
        ("noise (× report σ)", |l| l.noise_scale, Some(1.0)),
        (
            "backward hip force (N)",
            |l| -l.hip_force_min,
            Some(-REPORT_FORCE[0]),
        ),
        (
            "forward hip force (N)",
            |l| l.hip_force_max,
            Some(REPORT_FORCE[1]),
        ),
        ("push (N·s)", |l| l.push_max, None),
        ("terrain (mm)", |l| l.terrain_max * 1e3, None),
    ];
    let n = rows.len().max(1);
    let height = 90 + 26 * n as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1500, height)).into_drawing_area();
        let e = |x: &dyn std::fmt::Display| anyhow::anyhow!("{}: {x}", path.display());
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (left, rest) = root.split_horizontally(230);
        left.draw(&Text::new(
            "dashed: the report's iLQR",
            (6, height as i32 - 22),
            ("sans-serif", 12).into_font().color(&BLACK.mix(0.7)),
        ))
        .map_err(|x| e(&x))?;
        let areas = rest.split_evenly((1, panels.len()));
        // The row labels, level with the bars.
        let top = 40.0;
        let row_h = (height as f64 - top - 40.0) / n as f64;
        for (i, l) in labels.iter().enumerate() {
            let y = top + row_h * (i as f64 + 0.5);
            left.draw(&Text::new(
                l.clone(),
                (6, y as i32 - 6),
                ("sans-serif", 13).into_font(),
            ))
            .map_err(|x| e(&x))?;
        }
        for (area, (title, get, claim)) in areas.iter().zip(panels) {
            let values: Vec<f64> = rows.iter().map(|r| get(&r.limits)).collect();
            let max = values
                .iter()
                .copied()
                .chain(claim)
                .fold(0.0, f64::max)
                .max(1e-9)
                * 1.1;
            let mut ch = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 15))
                .margin(6)
                .x_label_area_size(30)
                .build_cartesian_2d(0.0..max, 0.0..n as f64)
                .map_err(|x| e(&x))?;
            ch.configure_mesh()
                .disable_y_mesh()
                .disable_y_axis()
                .x_labels(4)
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|x| e(&x))?;
            ch.draw_series(values.iter().enumerate().map(|(i, v)| {
                let y = n as f64 - i as f64;
                let color = match rows[i].controller.as_str() {
                    "standard" => RGBColor(120, 120, 120),
                    c if c.starts_with("mpc") => RGBColor(200, 80, 40),
                    _ => RGBColor(40, 100, 190),
                };
                let fill = if rows[i].estimator == "ekf" {
                    color.mix(0.55).filled()
                } else {
                    color.filled()
                };
                Rectangle::new([(0.0, y - 0.8), (*v, y - 0.2)], fill)
            }))
            .map_err(|x| e(&x))?;
            if let Some(c) = claim {
                ch.draw_series(DashedLineSeries::new(
                    [(c, 0.0), (c, n as f64)],
                    5,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(|x| e(&x))?;
            }
        }
        root.present().map_err(|x| e(&x))?;
    }
    std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_lists_expand_and_bad_names_are_named() {
        assert_eq!(kinds("standard,ilqr,mpc").unwrap().len(), 6);
        assert_eq!(
            kinds("ilqr-periodic,ilqr").unwrap()[0],
            Kind::Ilqr(ImpactPolicy::Periodic)
        );
        let e = kinds("standard,lqr").unwrap_err().to_string();
        assert!(e.contains("--controllers") && e.contains("`lqr`"), "{e}");
        let e = gaits("0.88,1.2").unwrap_err().to_string();
        assert!(e.contains("--gaits") && e.contains("`1.2`"), "{e}");
        assert!(estimators("kalman").is_err());
    }

    #[test]
    fn every_gait_preset_resolves() {
        for (_, i, s) in GAITS {
            crate::cmd::robustness::ilqr_params(i).unwrap();
            crate::cmd::robustness::standard_params(s).unwrap();
        }
    }
}

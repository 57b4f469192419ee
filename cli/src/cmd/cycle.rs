//! `biped cycle`: a gait as a periodic orbit on the Poincaré section just after impact — the
//! fixed point of the step map by Newton's method, the Floquet multipliers and spectral
//! radius of its finite-difference Jacobian and of its analytic one (variational equations
//! and saltation matrix, `spectral_radius`), the gait sensitivity norm and a basin estimate,
//! for the standard controller (Table 1 rows, parameters files) and the iLQR controller
//! (plan solved once from the parameters' x0 and kept).

use crate::args::whole_in;
use anyhow::{bail, Context, Result};
use biped_control::poincare::{
    analyse_after_warmup, basin, basin_directions, basin_walks_bound, Basin, BasinSettings, Cycle,
    CycleSettings, NewtonSettings, StepMap, WalkerMap, WarmAnalysis, ANALYSIS_ATOL, ANALYSIS_RTOL,
};
use biped_control::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan};
use biped_dynamics::{with_model, DefaultModel, Model};
use biped_sim::{Integrator, WalkConfig, WalkParams};
use nalgebra::Vector6;
use plotters::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// A row of the report's Table 1 (standard controller: velocity-0.2, velocity-0.9,
    /// frequency-0.7, frequency-3.7, step-length-0.21, step-length-0.4) [default: velocity-0.9].
    #[arg(long, value_name = "NAME", conflicts_with_all = ["params", "ilqr"])]
    row: Option<String>,
    /// A standard-controller parameters file, as `biped walk` and `biped tune` write it.
    #[arg(long, value_name = "FILE", conflicts_with = "ilqr")]
    params: Option<PathBuf>,
    /// The iLQR controller: a parameters file, a Table 2 row, the report's §3.5.1 row
    /// robust-0.8 or a limit-cycle preset (vel-0.877-cycle, freq-1.7-cycle). Its plan is
    /// solved once from the parameters' x0 and kept at every step.
    #[arg(long, value_name = "FILE|NAME")]
    ilqr: Option<String>,
    /// With --ilqr, the gains played along the kept plan: `periodic` (the orbit-stabilising
    /// ones) or `hold` (the plan's own) [default: the file's policy; periodic for replan,
    /// which is not a fixed controller].
    #[arg(long, value_enum, requires = "ilqr")]
    impact: Option<crate::choice::FixedImpact>,
    /// Walk this many steps from x0 first and start Newton's method at the post-impact state.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = whole_in(0, 1000), allow_hyphen_values = true)]
    warmup: u64,
    /// Newton iterations at most.
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = whole_in(1, 1000), allow_hyphen_values = true)]
    newton_iterations: u64,
    /// Bisection iterations per direction of the basin estimate (0: no basin estimate).
    #[arg(long, value_name = "N", default_value_t = 12, value_parser = whole_in(0, 60), allow_hyphen_values = true)]
    basin_iterations: u64,
    /// Random directions of the basin estimate, besides the real eigenvectors.
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = whole_in(0, 1000), allow_hyphen_values = true)]
    basin_random: u64,
    /// Steps within which a perturbed walk has to return (to within 1e-3 of x*).
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = whole_in(1, 10000), allow_hyphen_values = true)]
    basin_steps: u64,
    /// Seed of the random directions.
    #[arg(long, value_name = "S", default_value_t = 1, value_parser = whole_in(0, u64::MAX), allow_hyphen_values = true)]
    seed: u64,
    /// Relative tolerance of the integrator (dopri) [default: 1e-11].
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    rtol: Option<f64>,
    /// Absolute tolerance of the integrator (dopri) [default: 1e-13].
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    atol: Option<f64>,
    /// Output folder for multipliers.svg and cycle.json [default: no files].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// What is analysed.
enum Source {
    Standard {
        params: WalkParams,
        label: String,
        is_row: bool,
        model: &'static str,
    },
    Ilqr {
        params: IlqrParams,
        label: String,
        is_file: bool,
    },
}

fn source(a: &Args) -> Result<Source> {
    if let Some(arg) = &a.ilqr {
        let path = Path::new(arg);
        let (params, is_file) = if path.exists() || arg.ends_with(".toml") {
            (
                crate::args::ilqr_params("--ilqr", "biped cycle --ilqr", path)?,
                true,
            )
        } else {
            (crate::cmd::ilqr::row_params("--ilqr", arg)?, false)
        };
        let label = if is_file { stem(path) } else { arg.clone() };
        return Ok(Source::Ilqr {
            params,
            label,
            is_file,
        });
    }
    if let Some(path) = &a.params {
        let params = crate::args::standard_params("--params", "biped cycle --params", path)?;
        let model = match &params.model {
            None => DefaultModel::NAME,
            Some(name) => match biped_dynamics::MODELS.iter().find(|m| *m == name) {
                Some(m) => *m,
                None => bail!(
                    "--params: parameters file {}: key `model`: `{name}` is not a generated model ({})",
                    path.display(),
                    biped_dynamics::MODELS.join(", ")
                ),
            },
        };
        return Ok(Source::Standard {
            params,
            label: stem(path),
            is_row: false,
            model,
        });
    }
    let name = a.row.as_deref().unwrap_or(biped_sim::params::DEFAULT_ROW);
    let Some(r) = biped_sim::row(name) else {
        bail!(
            "--row: unknown row `{name}`; the rows of Table 1 are {} (iLQR rows and presets: --ilqr)",
            biped_sim::params::row_names().join(", ")
        );
    };
    Ok(Source::Standard {
        params: r.params(),
        label: r.name.to_string(),
        is_row: true,
        model: DefaultModel::NAME,
    })
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "params".into())
}

/// The integrator of `--rtol` and `--atol`.
fn integrator(a: &Args) -> Result<Integrator> {
    let rtol = a.rtol.unwrap_or(ANALYSIS_RTOL);
    let atol = a.atol.unwrap_or(ANALYSIS_ATOL);
    if !(rtol.is_finite() && rtol > 0.0) {
        bail!("--rtol: must be a finite number > 0, got {rtol}");
    }
    if !(atol.is_finite() && atol >= 0.0) {
        bail!("--atol: must be a finite number >= 0, got {atol}");
    }
    let i = Integrator::Dopri { rtol, atol };
    i.validate()?;
    Ok(i)
}

/// Everything but the map: settings, labels and the JSON fields of the source.
struct Job {
    cfg: WalkConfig,
    settings: CycleSettings,
    basin: Option<BasinSettings>,
    warmup: usize,
    heading: String,
    details: Vec<String>,
    fields: serde_json::Map<String, Value>,
    title: String,
    out: Option<PathBuf>,
    json: bool,
    quiet: bool,
}

pub fn run(a: Args) -> Result<()> {
    let src = source(&a)?;
    let integrator = integrator(&a)?;
    if let Some(dir) = &a.out {
        // Before the work: an unwritable folder would lose it.
        crate::files::probe_dir("--out", dir)?;
    }
    let cfg = WalkConfig {
        integrator,
        ..WalkConfig::default()
    };
    let settings = CycleSettings {
        newton: NewtonSettings {
            max_iterations: a.newton_iterations as usize,
            ..NewtonSettings::default()
        },
        ..CycleSettings::default()
    };
    let basin = (a.basin_iterations > 0).then(|| BasinSettings {
        steps: a.basin_steps as usize,
        iterations: a.basin_iterations as usize,
        random_directions: a.basin_random as usize,
        seed: a.seed,
        ..BasinSettings::default()
    });
    let mut job = Job {
        cfg,
        settings,
        basin,
        warmup: a.warmup as usize,
        heading: String::new(),
        details: Vec::new(),
        fields: serde_json::Map::new(),
        title: String::new(),
        out: a.out.clone(),
        json: a.json,
        quiet: a.quiet,
    };
    match src {
        Source::Standard {
            params,
            label,
            is_row,
            model,
        } => {
            job.heading = format!(
                "{} {label} (standard controller)",
                if is_row {
                    "Table 1 row"
                } else {
                    "parameters file"
                }
            );
            let g = params.controller.standard_gains();
            job.details.push(format!(
                "  q0 = {:?}, dq0 = {:?}; (k1P, k2P, k1D, k2D, alpha) = {:?}",
                params.q0,
                params.dq0,
                g.to_table()
            ));
            job.title = format!("{label} (standard controller)");
            job.fields.insert("controller".into(), json!("standard"));
            job.fields
                .insert("row".into(), json!(is_row.then_some(&label)));
            job.fields
                .insert("params_file".into(), json!((!is_row).then_some(&label)));
            job.fields.insert("params".into(), json!(params));
            let x0 = params.x0();
            with_model!(model, M => {
                let map = WalkerMap::<M, _>::new(job.cfg, params.controller.build())?;
                analyse_map::<M, _>(map, &x0, &job)
            })
            .expect("resolved model")
        }
        Source::Ilqr {
            params,
            label,
            is_file,
        } => {
            let policy = match (a.impact, params.impact) {
                (Some(i), _) => i.into(),
                (None, Some(ImpactPolicy::Hold)) => ImpactPolicy::Hold,
                _ => ImpactPolicy::Periodic,
            };
            let ctrl = IlqrController::<DefaultModel>::new(&params, policy)
                .map_err(|e| anyhow::anyhow!("--ilqr: iLQR parameters: {e}"))?;
            match ctrl.periodic() {
                Some(Err(e)) => job.details.push(format!(
                    "  periodic gains: {e}; the plan's own gains are played (hold)"
                )),
                Some(Ok(g)) => {
                    let predicted = biped_control::poincare::spectral_radius(&g.monodromy);
                    job.details.push(format!(
                        "  periodic gains: Riccati settled in {} sweeps; spectral radius {predicted:.4} as the plan's discrete model predicts it",
                        g.sweeps
                    ));
                    job.fields.insert(
                        "periodic_gains".into(),
                        json!({"sweeps": g.sweeps, "predicted_spectral_radius": predicted}),
                    );
                }
                None => {}
            }
            let plan = *ctrl.plan_report();
            let kind = if is_file {
                "parameters file"
            } else if crate::cmd::ilqr::CYCLE_PRESETS.iter().any(|p| p.0 == label) {
                "preset"
            } else {
                "report row"
            };
            let interpolation = params.interpolation.unwrap_or_default();
            job.heading = format!(
                "iLQR {kind} {label} (plan kept at every impact, gains: {policy}; plan read: {interpolation})"
            );
            job.details.push(format!(
                "  q0 = {:?}, dq0 = {:?}; alpha = {}, step {} m, T = {} s",
                params.q0, params.dq0, params.alpha, params.step, params.horizon
            ));
            job.details
                .push(format!("  plan: {}", crate::cmd::ilqr::plan_summary(&plan)));
            if params.impact == Some(ImpactPolicy::Replan) {
                job.details.push(
                    "  (the file's impact policy replan is not a fixed controller: the step map \
                     analysed is that of the kept plan)"
                        .into(),
                );
            }
            job.title = format!("{label} (iLQR)");
            job.fields.insert("controller".into(), json!("ilqr"));
            job.fields
                .insert("row".into(), json!((!is_file).then_some(&label)));
            job.fields
                .insert("params_file".into(), json!(is_file.then_some(&label)));
            job.fields.insert("params".into(), json!(params));
            job.fields.insert("impact_policy".into(), json!(policy));
            job.fields.insert(
                "plan".into(),
                json!({
                    "iterations": plan.summary.iterations, "converged": plan.summary.converged,
                    "cost": plan.summary.cost,
                }),
            );
            let x0 = params.x0();
            let map = WalkerMap::<DefaultModel, _>::new(job.cfg, KeptPlan { inner: ctrl, x0 })?;
            analyse_map::<DefaultModel, _>(map, &x0, &job)
        }
    }
}

/// The analysis proper: warm-up, Newton, linearisation, basin; then the outputs.
fn analyse_map<M: Model, S: StepMap>(mut map: S, x0: &Vector6<f64>, job: &Job) -> Result<()> {
    let start_time = Instant::now();
    let WarmAnalysis {
        start,
        cycle,
        failure,
    } = analyse_after_warmup(&mut map, x0, job.warmup, &job.settings);
    let analysed = cycle.as_ref().filter(|c| c.failure.is_none());
    let basin_result = match (analysed, &job.basin) {
        (Some(c), Some(b)) => {
            let a = &c.linearisation.as_ref().expect("analysed").a;
            let directions = basin_directions(a, b);
            let bar = crate::progress::bar(
                job.quiet || job.json,
                "{spinner} basin estimate [{elapsed_precise}] {pos}/{len} walks (at most)",
            );
            bar.set_length(basin_walks_bound(directions.len(), b) as u64);
            let r = basin(&mut map, &c.newton.x, directions, b, |n| {
                bar.set_position(n as u64)
            });
            bar.finish_and_clear();
            Some(r)
        }
        _ => None,
    };
    let seconds = start_time.elapsed().as_secs_f64();
    let summary = summary::<M>(
        job,
        &start,
        cycle.as_ref(),
        &failure,
        &basin_result,
        seconds,
    );
    let mut files = Vec::new();
    if let Some(dir) = &job.out {
        let svg = dir.join("multipliers.svg");
        plot(&svg, &job.title, analysed)
            .with_context(|| format!("cannot draw {}", svg.display()))?;
        files.push(svg);
        let p = dir.join("cycle.json");
        let text = serde_json::to_string_pretty(&summary)? + "\n";
        biped_sim::output::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("cannot write {}", p.display()))?;
        files.push(p);
    }
    if job.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?)?;
        return Ok(());
    }
    print_text::<M>(
        job,
        &start,
        cycle.as_ref(),
        &failure,
        &basin_result,
        seconds,
    )?;
    if !files.is_empty() {
        outln!(
            "wrote {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(" and ")
        )?;
    }
    Ok(())
}

fn vec6(x: &Vector6<f64>) -> Value {
    json!(x.as_slice())
}

/// The JSON summary.
fn summary<M: Model>(
    job: &Job,
    start: &Vector6<f64>,
    cycle: Option<&Cycle>,
    failure: &Option<String>,
    basin: &Option<Basin>,
    seconds: f64,
) -> Value {
    let analysed = cycle.filter(|c| c.failure.is_none());
    let lin = analysed.and_then(|c| c.linearisation.as_ref());
    let gait = analysed.and_then(|c| c.gait);
    let gsn = analysed.and_then(|c| c.gait_sensitivity);
    let mut s = json!({
        "model": M::NAME,
        "integrator": job.cfg.integrator,
        "start": vec6(start),
        "warmup_steps": job.warmup,
        "converged": analysed.is_some(),
        "failure": failure,
        "fixed_point": analysed.map(|c| vec6(&c.newton.x)),
        "residual": cycle.map(|c| c.newton.residual),
        "start_residual": cycle.map(|c| c.newton.start_residual),
        "newton_iterations": cycle.map(|c| c.newton.iterations),
        "newton_stop": cycle.map(|c| c.newton.stop.to_string()),
        "best_iterate": cycle.map(|c| vec6(&c.newton.x)),
        "velocity": gait.map(|g| g.velocity),
        "step_length": gait.map(|g| g.step_length),
        "step_time": gait.map(|g| g.step_time),
        "frequency": gait.map(|g| g.frequency),
        "multipliers": analysed.map(|c| json!(c.multipliers)),
        "spectral_radius": analysed.and_then(|c| c.spectral_radius),
        "multipliers_analytic": analysed.map(|c| json!(c.multipliers_analytic)),
        "jacobian": analysed.and_then(|c| c.linearisation_analytic.as_ref()).map(|l| crate::output::rows(&l.a)),
        "indicator_jacobian": analysed.and_then(|c| c.linearisation_analytic.as_ref()).map(|l| crate::output::rows(&l.c)),
        "spectral_radius_fd": analysed.and_then(|c| c.spectral_radius_fd),
        "stable": analysed.and_then(|c| c.spectral_radius_fd).map(|r| r < 1.0),
        "jacobian_fd": lin.map(|l| crate::output::rows(&l.a)),
        "indicator_jacobian_fd": lin.map(|l| crate::output::rows(&l.c)),
        "fd_relative_step": job.settings.newton.rel_step,
        "gait_sensitivity_norm": gsn.map(|g| g.norm),
        "gait_sensitivity": {
            "definition": "sqrt(sum_k ||C A^k B||_F^2), A = dP/dx at x*, B = diag(sigma), C = d(step length m, step time s)/dx+",
            "sigma": vec6(&job.settings.sigma),
            "indicators": ["step_length_m", "step_time_s"],
            "terms": gsn.map(|g| g.terms),
        },
        "basin": basin.as_ref().zip(job.basin.as_ref()).map(|(b, s)| json!({
            "steps": s.steps, "tolerance": s.tolerance, "range": [s.min_size, s.max_size],
            "bisection_iterations": s.iterations, "random_directions": s.random_directions,
            "seed": s.seed, "smallest": b.smallest, "walks": b.walks,
            "directions": b.directions,
        })),
        "seconds": seconds,
    });
    for (k, v) in &job.fields {
        s[k] = v.clone();
    }
    s
}

fn print_text<M: Model>(
    job: &Job,
    start: &Vector6<f64>,
    cycle: Option<&Cycle>,
    failure: &Option<String>,
    basin: &Option<Basin>,
    seconds: f64,
) -> Result<()> {
    outln!(
        "cycle of {} on model {}, {}",
        job.heading,
        M::NAME,
        job.cfg.integrator.describe()
    )?;
    for line in &job.details {
        outln!("{line}")?;
    }
    let from = if job.warmup > 0 {
        format!("the post-impact state after {} warm-up steps", job.warmup)
    } else {
        "x0".to_string()
    };
    if let Some(c) = cycle {
        let n = &c.newton;
        outln!(
            "Newton from {from}: ||P(x) - x|| = {:.3e} -> {:.3e} in {} iterations (stopped: {})",
            n.start_residual,
            n.residual,
            n.iterations,
            n.stop
        )?;
    } else {
        outln!("start {from} = {:?}", start.as_slice())?;
    }
    let analysed = cycle.filter(|c| c.failure.is_none());
    let Some(c) = analysed else {
        outln!(
            "no fixed point: {}",
            failure.as_deref().unwrap_or("unknown")
        )?;
        if let Some(c) = cycle {
            outln!("best iterate x = {:?}", c.newton.x.as_slice())?;
        }
        outln!("analysis took {seconds:.2} s")?;
        return Ok(());
    };
    outln!(
        "fixed point x* = (q1, q2, q3, dq1, dq2, dq3) = {:?}",
        c.newton.x.as_slice()
    )?;
    if let Some(g) = c.gait {
        outln!(
            "gait at x*: velocity {:.4} m/s, step length {:.4} m, step time {:.4} s, frequency {:.4} Hz",
            g.velocity, g.step_length, g.step_time, g.frequency
        )?;
    }
    outln!("Floquet multipliers (eigenvalues of the finite-difference Jacobian of P at x*):")?;
    for m in &c.multipliers {
        outln!(
            "  {:>10.6} {} {:>9.6}i   |λ| = {:.6}",
            m.re,
            if m.im < 0.0 { '-' } else { '+' },
            m.im.abs(),
            m.norm()
        )?;
    }
    if let Some(rho) = c.spectral_radius_fd {
        outln!(
            "spectral radius (finite differences) {rho:.4}: {}",
            if rho < 1.0 {
                "stable (every multiplier inside the unit circle)"
            } else {
                "unstable"
            }
        )?;
    }
    if let Some(rho) = c.spectral_radius {
        let differ = c
            .linearisation
            .as_ref()
            .zip(c.linearisation_analytic.as_ref())
            .map(|(f, a)| (f.a - a.a).abs().max() / f.a.abs().max());
        outln!(
            "spectral radius (analytic: variational equations and saltation matrix) {rho:.4}{}",
            differ.map_or(String::new(), |d| format!(
                "; the Jacobians differ by {d:.1e} (relative, largest entry)"
            ))
        )?;
    }
    let sigma = job.settings.sigma;
    match c.gait_sensitivity {
        Some(g) => outln!(
            "gait sensitivity norm {:.4} (indicators step length in m and step time in s; \
             disturbance of x+ with σ_q = {:?} rad, σ_q̇ = {:?} rad/s; {} steps summed)",
            g.norm,
            &sigma.as_slice()[..3],
            &sigma.as_slice()[3..],
            g.terms
        )?,
        None => outln!("gait sensitivity norm: infinite (the cycle is not stable)")?,
    }
    if let (Some(b), Some(s)) = (basin, &job.basin) {
        outln!(
            "basin estimate: largest perturbation s (Euclidean in (q, q̇), {:e} … {}) along each \
             direction from which the walk is within {:e} of x* after {} steps:",
            s.min_size,
            s.max_size,
            s.tolerance,
            s.steps
        )?;
        for d in &b.directions {
            let size = if d.fails_at.is_none() {
                format!(">= {}", d.size)
            } else if d.size == 0.0 {
                format!("< {:e}", s.min_size)
            } else {
                format!("{:.3e}", d.size)
            };
            outln!("  {:<28} {size}", d.direction.label)?;
        }
        outln!("  smallest {:.3e} ({} walks)", b.smallest, b.walks)?;
        if c.spectral_radius_fd.is_some_and(|r| r >= 1.0) {
            outln!(
                "  (the cycle is unstable: these are perturbations that stay near it for {} steps, \
                 not a basin of attraction)",
                s.steps
            )?;
        }
    }
    outln!("analysis took {seconds:.2} s")?;
    Ok(())
}

/// The multipliers in the complex plane with the unit circle, as SVG, written atomically.
pub(crate) fn plot(path: &Path, title: &str, cycle: Option<&Cycle>) -> Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 640)).into_drawing_area();
        draw(&root, title, cycle)?;
        root.present()?;
    }
    biped_sim::output::write_atomic(path, svg.as_bytes())?;
    Ok(())
}

fn draw(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    cycle: Option<&Cycle>,
) -> Result<()> {
    root.fill(&WHITE)?;
    let ms = cycle.map(|c| c.multipliers.as_slice()).unwrap_or(&[]);
    let rho = ms.iter().map(|m| m.norm()).fold(0.0, f64::max);
    let r = (1.1 * rho).max(1.2);
    let caption = match cycle.and_then(|c| c.spectral_radius_fd) {
        Some(rho) => format!("{title}: Floquet multipliers (FD), ρ = {rho:.4}"),
        None => format!("{title}: no fixed point"),
    };
    let mut ch = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-r..r, -r..r)?;
    ch.configure_mesh()
        .x_desc("Re λ")
        .y_desc("Im λ")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let grey = RGBColor(120, 120, 120);
    let circle = (0..=360).map(|k| {
        let t = (k as f64).to_radians();
        (t.cos(), t.sin())
    });
    ch.draw_series(LineSeries::new(circle, grey.stroke_width(1)))?
        .label("unit circle")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2)));
    ch.draw_series(DashedLineSeries::new(
        [(-r, 0.0), (r, 0.0)],
        4,
        4,
        grey.mix(0.6).stroke_width(1),
    ))?;
    ch.draw_series(DashedLineSeries::new(
        [(0.0, -r), (0.0, r)],
        4,
        4,
        grey.mix(0.6).stroke_width(1),
    ))?;
    let inside = RGBColor(31, 119, 180);
    let outside = RGBColor(214, 39, 40);
    ch.draw_series(ms.iter().map(|m| {
        let c = if m.norm() < 1.0 { inside } else { outside };
        Circle::new((m.re, m.im), 5, c.filled())
    }))?
    .label("multiplier")
    .legend(move |(x, y)| Circle::new((x + 10, y), 5, inside.filled()));
    ch.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

//! `biped impact`: the impact map of eqs 19–28, and the KE-loss sweep of §2.3 question 3.

use crate::{args, output};
use anyhow::{bail, Context, Result};
use biped_dynamics::dynamics::{impact, kinetic_energy, potential_energy};
use biped_dynamics::{with_model, Model};
use nalgebra::Vector3;
use plotters::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Angles q⁻ just before impact, rad [default: π/6,−π/6,π/10, the report's case].
    #[arg(long, allow_hyphen_values = true, value_name = "Q1,Q2,Q3")]
    q: Option<String>,
    /// Velocities q̇⁻ just before impact, rad/s [default: 1,0.2,0].
    #[arg(long, allow_hyphen_values = true, value_name = "D1,D2,D3")]
    dq: Option<String>,
    /// Sweep the KE loss over q⁻ = (α, −α, 0), α ∈ [0, π/4], q̇⁻ = (1, 0.2, 0).
    #[arg(long, conflicts_with_all = ["q", "dq"])]
    sweep: bool,
    /// Output folder of the sweep's SVG plot and CSV.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "out/impact",
        requires = "sweep",
        conflicts_with_all = ["q", "dq"]
    )]
    out: PathBuf,
    /// A generated model's name or model file (default: three_link).
    #[arg(long, value_name = "FILE")]
    model: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let name = args::model(a.model.as_deref())?;
    if a.sweep {
        return with_model!(name, M => sweep::<M>(&a.out, a.json)).expect("resolved model");
    }
    use std::f64::consts::PI;
    let q = match &a.q {
        Some(s) => args::vector("--q", s)?,
        None => Vector3::new(PI / 6.0, -PI / 6.0, PI / 10.0),
    };
    let dq = match &a.dq {
        Some(s) => args::vector("--dq", s)?,
        None => Vector3::new(1.0, 0.2, 0.0),
    };
    with_model!(name, M => single::<M>(&q, &dq, a.json)).expect("resolved model")
}

/// Kinetic energy lost at impact, in percent.
pub(crate) fn loss<M: Model>(q: &Vector3<f64>, dq: &Vector3<f64>) -> Option<(f64, f64, f64)> {
    let i = impact::<M>(q, dq)?;
    let before = kinetic_energy::<M>(q, dq);
    let after = kinetic_energy::<M>(&i.q_plus, &i.dq_plus);
    Some((before, after, 100.0 * (before - after) / before))
}

fn single<M: Model>(q: &Vector3<f64>, dq: &Vector3<f64>, as_json: bool) -> Result<()> {
    let Some(i) = impact::<M>(q, dq) else {
        bail!("the impact map is singular at q = {q:?}");
    };
    let (before, after, pct) = loss::<M>(q, dq).expect("impact exists");
    let (v_before, v_after) = (potential_energy::<M>(q), potential_energy::<M>(&i.q_plus));
    if as_json {
        let j = json!({
            "model": M::NAME,
            "q_plus": output::vec(&i.q_plus), "dq_plus": output::vec(&i.dq_plus),
            "A_minus": output::rows(&i.a_minus), "A_plus": output::rows(&i.a_plus),
            "ke_before": before, "ke_after": after, "ke_loss_percent": pct,
            "pe_before": v_before, "pe_after": v_after,
        });
        outln!("{}", serde_json::to_string_pretty(&j)?)?;
    } else {
        outln!("model {}", M::NAME)?;
        outln!("q⁺ = {:?}", i.q_plus.as_slice())?;
        outln!("q̇⁺ = A₊⁻¹ A₋ q̇⁻ = {:?}", i.dq_plus.as_slice())?;
        outln!("A₋(q⁻) =\n{}", output::text(&i.a_minus))?;
        outln!("A₊(q⁺) =\n{}", output::text(&i.a_plus))?;
        outln!("kinetic energy {before:.6} J → {after:.6} J: {pct:.2} % lost at impact")?;
        outln!("potential energy {v_before:.6} J → {v_after:.6} J (unchanged when both feet are on the ground)")?;
    }
    Ok(())
}

fn sweep<M: Model>(out: &Path, as_json: bool) -> Result<()> {
    crate::files::probe_dir("--out", out)?;
    let dq = Vector3::new(1.0, 0.2, 0.0);
    let n = 181;
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let alpha = std::f64::consts::FRAC_PI_4 * k as f64 / (n - 1) as f64;
        let q = Vector3::new(alpha, -alpha, 0.0);
        let step = 2.0 * M::PARAMS.lengths[0] * alpha.sin();
        let pct = loss::<M>(&q, &dq).map(|l| l.2).unwrap_or(f64::NAN);
        rows.push((alpha, step, pct));
    }
    let csv = out.join("impact_sweep.csv");
    let mut text = String::from("alpha_rad,step_length_m,ke_loss_percent\n");
    for (a, s, p) in &rows {
        text += &format!("{a},{s},{p}\n");
    }
    biped_sim::output::write_atomic(&csv, text.as_bytes())
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let svg = out.join("impact_sweep.svg");
    plot(&svg, &rows).with_context(|| format!("cannot draw {}", svg.display()))?;
    if as_json {
        let j = json!({
            "model": M::NAME, "csv": csv, "svg": svg,
            "alpha": rows.iter().map(|r| r.0).collect::<Vec<_>>(),
            "ke_loss_percent": rows.iter().map(|r| r.2).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&j)?)?;
    } else {
        for (a, s, p) in rows.iter().step_by(20) {
            outln!("α = {a:.4} rad  step {s:.3} m  KE loss {p:6.2} %")?;
        }
        outln!("The larger the step, the larger the energy lost at impact.")?;
        outln!("wrote {} and {}", csv.display(), svg.display())?;
    }
    Ok(())
}

/// The sweep's SVG plot, written atomically.
pub(crate) fn plot(path: &Path, rows: &[(f64, f64, f64)]) -> Result<()> {
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area(),
        rows,
    )?;
    biped_sim::output::write_atomic(path, svg.as_bytes())?;
    Ok(())
}

fn draw(
    root: DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    rows: &[(f64, f64, f64)],
) -> Result<()> {
    root.fill(&WHITE)?;
    let ymax = rows.iter().map(|r| r.2).fold(0.0, f64::max) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Kinetic energy lost at impact, q⁻ = (α, −α, 0), q̇⁻ = (1, 0.2, 0)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..std::f64::consts::FRAC_PI_4, 0.0..ymax.max(1.0))?;
    chart
        .configure_mesh()
        .x_desc("α (rad)")
        .y_desc("KE loss (%)")
        .draw()?;
    chart.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.0, r.2)),
        BLUE.stroke_width(2),
    ))?;
    root.present()?;
    Ok(())
}

//! SVG plots of a walk (plotters): joint angles and velocities against time, phase portraits,
//! torques, energies, hip velocity, and step length / frequency / velocity per step.
//!
//! Time series are drawn one segment per step, so the jumps of the impact map (relabelling
//! swaps q1 and q2; q̇ jumps) show as gaps, not as vertical lines.

use std::ops::Range;
use std::path::{Path, PathBuf};

use biped_dynamics::Model;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{derive, write_file, Derived, OutputError};
use crate::metrics::Metrics;
use crate::walk::{Sample, StepRecord, Walk};

/// Colours of q1 (stance leg), q2 (swing leg), q3 (torso).
const JOINT_COLORS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];
const JOINT_NAMES: [&str; 3] = ["q1 (stance leg)", "q2 (swing leg)", "q3 (torso)"];
const DQ_NAMES: [&str; 3] = [
    "dq1/dt (stance leg)",
    "dq2/dt (swing leg)",
    "dq3/dt (torso)",
];

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn perr(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> OutputError + '_ {
    move |e| OutputError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A line drawn as one or more segments.
struct Line {
    label: String,
    color: RGBColor,
    width: u32,
    dashed: bool,
    segments: Vec<Vec<(f64, f64)>>,
}

impl Line {
    fn new(label: impl Into<String>, color: RGBColor, segments: Vec<Vec<(f64, f64)>>) -> Self {
        Line {
            label: label.into(),
            color,
            width: 2,
            dashed: false,
            segments,
        }
    }

    fn dashed(mut self) -> Self {
        self.dashed = true;
        self.width = 1;
        self
    }
}

/// Per-step segments of `f(sample, derived)` against time.
fn per_step<M: Model>(walk: &Walk, f: impl Fn(&Sample, &Derived) -> f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut step = usize::MAX;
    for s in &walk.samples {
        if s.step != step {
            out.push(Vec::new());
            step = s.step;
        }
        let d = derive::<M>(s);
        out.last_mut().expect("pushed").push((s.t, f(s, &d)));
    }
    out.retain(|seg| !seg.is_empty());
    out
}

/// A padded range over the finite values.
fn padded(vals: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.06)
        .max(1e-3 * hi.abs().max(lo.abs()))
        .max(1e-6);
    (lo - pad)..(hi + pad)
}

/// A padded range over the y values of `lines` (and `extra`), with headroom for the legend.
fn y_range(lines: &[Line], extra: &[f64]) -> Range<f64> {
    let r = padded(
        lines
            .iter()
            .flat_map(|l| l.segments.iter().flatten().map(|p| p.1))
            .chain(extra.iter().copied()),
    );
    let legend = lines.iter().filter(|l| !l.label.is_empty()).count() as f64;
    r.start..r.end + (r.end - r.start) * 0.07 * legend
}

/// The range of the x values of `lines` (unpadded: time axes).
fn x_range(lines: &[Line]) -> Range<f64> {
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.segments.iter().flatten().map(|p| p.0))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() || hi <= lo {
        return 0.0..1.0;
    }
    lo..hi
}

/// Draw `lines` in a chart on `area`.
#[allow(clippy::too_many_arguments)]
fn chart(
    area: &Area,
    path: &Path,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
    x: Range<f64>,
    y: Range<f64>,
) -> Result<(), OutputError> {
    let e = perr(path);
    let mut ch = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x, y)
        .map_err(|x| e(&x))?;
    ch.configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    let mut any_label = false;
    for l in lines {
        let style = l.color.stroke_width(l.width);
        for (i, seg) in l.segments.iter().enumerate() {
            let pts = seg
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite());
            let anno = if l.dashed {
                ch.draw_series(DashedLineSeries::new(pts, 6, 4, style))
                    .map_err(|x| e(&x))?
            } else {
                ch.draw_series(LineSeries::new(pts, style))
                    .map_err(|x| e(&x))?
            };
            if i == 0 && !l.label.is_empty() {
                any_label = true;
                let c = l.color;
                anno.label(l.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
    }
    if any_label {
        ch.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

/// Render into an SVG string and write it.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|x| perr(path)(&x))?;
        draw(&root)?;
        root.present().map_err(|x| perr(path)(&x))?;
    }
    write_file(path, &svg)
}

fn time_series_file(
    path: &Path,
    caption: &str,
    y_desc: &str,
    lines: &[Line],
    extra_y: &[f64],
) -> Result<(), OutputError> {
    let (x, y) = (x_range(lines), y_range(lines, extra_y));
    render(path, (1200, 520), |root| {
        chart(root, path, caption, "t (s)", y_desc, lines, x, y)
    })
}

fn title_of(title: &str, what: &str) -> String {
    if title.is_empty() {
        what.to_string()
    } else {
        format!("{title}: {what}")
    }
}

/// Write the plots into `dir`; returns their paths: `angles.svg`, `velocities.svg`,
/// `phase_portraits.svg`, `torques.svg`, `energy.svg`, `hip_velocity.svg`, `steps.svg`.
pub fn write_plots<M: Model>(
    walk: &Walk,
    dir: &Path,
    title: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    if walk.samples.is_empty() {
        return Err(OutputError::NoSamples {
            path: dir.to_path_buf(),
        });
    }
    let mut files = Vec::new();

    let p = dir.join("angles.svg");
    let lines: Vec<Line> = (0..3)
        .map(|i| {
            Line::new(
                JOINT_NAMES[i],
                JOINT_COLORS[i],
                per_step::<M>(walk, |s, _| s.x[i]),
            )
        })
        .collect();
    time_series_file(&p, &title_of(title, "joint angles"), "q (rad)", &lines, &[])?;
    files.push(p);

    let p = dir.join("velocities.svg");
    let lines: Vec<Line> = (0..3)
        .map(|i| {
            Line::new(
                DQ_NAMES[i],
                JOINT_COLORS[i],
                per_step::<M>(walk, |s, _| s.x[3 + i]),
            )
        })
        .collect();
    time_series_file(
        &p,
        &title_of(title, "joint velocities"),
        "dq/dt (rad/s)",
        &lines,
        &[],
    )?;
    files.push(p);

    let p = dir.join("phase_portraits.svg");
    write_phase_portraits::<M>(walk, &p, title)?;
    files.push(p);

    let p = dir.join("torques.svg");
    let (t0, t1) = (0.0, walk.t_end.max(1e-9));
    let u_max = walk
        .samples
        .iter()
        .map(|s| s.u[0].abs().max(s.u[1].abs()))
        .fold(0.0, f64::max);
    let mut lines = vec![
        Line::new(
            "u1 (torso - stance leg)",
            JOINT_COLORS[0],
            per_step::<M>(walk, |s, _| s.u[0]),
        ),
        Line::new(
            "u2 (torso - swing leg)",
            JOINT_COLORS[1],
            per_step::<M>(walk, |s, _| s.u[1]),
        ),
    ];
    if u_max >= 29.0 {
        lines.push(
            Line::new(
                "saturation +-30 N m",
                RGBColor(120, 120, 120),
                vec![vec![(t0, 30.0), (t1, 30.0)]],
            )
            .dashed(),
        );
        lines.push(
            Line::new(
                "",
                RGBColor(120, 120, 120),
                vec![vec![(t0, -30.0), (t1, -30.0)]],
            )
            .dashed(),
        );
    }
    time_series_file(&p, &title_of(title, "hip torques"), "u (N m)", &lines, &[])?;
    files.push(p);

    let p = dir.join("energy.svg");
    let lines = vec![
        Line::new("kinetic", JOINT_COLORS[1], per_step::<M>(walk, |_, d| d.ke)),
        Line::new(
            "potential (stance foot = 0)",
            JOINT_COLORS[0],
            per_step::<M>(walk, |_, d| d.pe),
        ),
        Line::new(
            "total",
            RGBColor(0, 0, 0),
            per_step::<M>(walk, |_, d| d.ke + d.pe),
        ),
    ];
    time_series_file(&p, &title_of(title, "energy"), "E (J)", &lines, &[0.0])?;
    files.push(p);

    let p = dir.join("hip_velocity.svg");
    let mean: Vec<Vec<(f64, f64)>> = walk
        .steps
        .iter()
        .map(|s| {
            vec![
                (s.t_start, s.velocity),
                (s.t_start + s.duration, s.velocity),
            ]
        })
        .collect();
    let lines = vec![
        Line::new(
            "hip forward velocity",
            JOINT_COLORS[0],
            per_step::<M>(walk, |_, d| d.hip_velocity[0]),
        ),
        Line::new(
            "hip vertical velocity",
            JOINT_COLORS[2],
            per_step::<M>(walk, |_, d| d.hip_velocity[1]),
        ),
        Line {
            width: 2,
            ..Line::new("step velocity (length / time)", RGBColor(0, 0, 0), mean)
        },
    ];
    time_series_file(
        &p,
        &title_of(title, "hip velocity"),
        "v (m/s)",
        &lines,
        &[0.0],
    )?;
    files.push(p);

    let p = dir.join("steps.svg");
    write_step_plot(walk, &p, title)?;
    files.push(p);
    Ok(files)
}

/// Phase portraits `(q_i, q̇_i)`, one panel per joint; early steps light, late steps dark.
pub fn write_phase_portraits<M: Model>(
    walk: &Walk,
    path: &Path,
    title: &str,
) -> Result<(), OutputError> {
    let n_steps = walk.samples.last().map(|s| s.step).unwrap_or(1).max(1);
    render(path, (1500, 520), |root| {
        let panels = root.split_evenly((1, 3));
        for (i, area) in panels.iter().enumerate() {
            // One line per step, shaded from light (first) to the joint colour (last).
            let mut segs: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
            for s in &walk.samples {
                if segs.last().map(|l| l.0) != Some(s.step) {
                    segs.push((s.step, Vec::new()));
                }
                segs.last_mut()
                    .expect("pushed")
                    .1
                    .push((s.x[i], s.x[3 + i]));
            }
            let c = JOINT_COLORS[i];
            let lines: Vec<Line> = segs
                .into_iter()
                .map(|(step, pts)| {
                    let a = (step as f64 / n_steps as f64).clamp(0.0, 1.0);
                    let mix = |v: u8| (255.0 - (255.0 - v as f64) * (0.15 + 0.85 * a)) as u8;
                    let label = if step == n_steps {
                        "last step".to_string()
                    } else {
                        String::new()
                    };
                    Line {
                        width: if step + 1 >= n_steps { 2 } else { 1 },
                        ..Line::new(label, RGBColor(mix(c.0), mix(c.1), mix(c.2)), vec![pts])
                    }
                })
                .collect();
            let x = padded(
                lines
                    .iter()
                    .flat_map(|l| l.segments.iter().flatten().map(|p| p.0)),
            );
            let y = y_range(&lines, &[]);
            let cap = title_of(title, &format!("phase portrait of q{}", i + 1));
            chart(
                area,
                path,
                &cap,
                &format!("q{} (rad)", i + 1),
                &format!("dq{}/dt (rad/s)", i + 1),
                &lines,
                x,
                y,
            )?;
        }
        Ok(())
    })
}

/// Step length, frequency and velocity per step, with the steady means (dashed).
pub fn write_step_plot(walk: &Walk, path: &Path, title: &str) -> Result<(), OutputError> {
    let m = Metrics::of(walk);
    let n = walk.steps.len().max(1) as f64;
    type Get = fn(&StepRecord) -> f64;
    let rows: [(&str, &str, Get, f64); 3] = [
        (
            "step length",
            "length (m)",
            |s| s.length,
            m.steady.step_length,
        ),
        (
            "step frequency",
            "frequency (Hz)",
            |s| s.frequency,
            m.steady.frequency,
        ),
        (
            "step velocity",
            "velocity (m/s)",
            |s| s.velocity,
            m.steady.velocity,
        ),
    ];
    render(path, (1000, 900), |root| {
        let panels = root.split_evenly((3, 1));
        for (area, (what, y_desc, f, steady)) in panels.iter().zip(rows.iter()) {
            let pts: Vec<(f64, f64)> = walk.steps.iter().map(|s| (s.step as f64, f(s))).collect();
            let e = perr(path);
            let lines = vec![Line::new("", JOINT_COLORS[0], vec![pts.clone()])];
            let y = y_range(&lines, &[*steady]);
            let mut ch = ChartBuilder::on(area)
                .caption(
                    title_of(title, &format!("{what} per step")),
                    ("sans-serif", 18),
                )
                .margin(12)
                .x_label_area_size(35)
                .y_label_area_size(60)
                .build_cartesian_2d(0.5..n + 0.5, y)
                .map_err(|x| e(&x))?;
            ch.configure_mesh()
                .x_desc("step")
                .x_label_formatter(&|x| format!("{x:.0}"))
                .y_desc(*y_desc)
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|x| e(&x))?;
            ch.draw_series(LineSeries::new(
                pts.iter().copied(),
                JOINT_COLORS[0].stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
            ch.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 4, JOINT_COLORS[0].filled())),
            )
            .map_err(|x| e(&x))?;
            if steady.is_finite() && !walk.steps.is_empty() {
                let from = (walk.steps.len() - m.steady.steps) as f64 + 0.5;
                ch.draw_series(DashedLineSeries::new(
                    [(from, *steady), (n + 0.5, *steady)],
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(|x| e(&x))?
                .label(format!(
                    "steady mean of the last {} steps: {steady:.4}",
                    m.steady.steps
                ))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
                ch.configure_series_labels()
                    .position(SeriesLabelPosition::LowerRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.5))
                    .label_font(("sans-serif", 13))
                    .draw()
                    .map_err(|x| e(&x))?;
            }
        }
        Ok(())
    })
}

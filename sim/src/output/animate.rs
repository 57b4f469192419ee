//! The walker drawn as SVG: an animation (SMIL `<animate>`, plays in any browser), a static
//! snapshot of one sample, and a stroboscopic picture of the last steps.
//!
//! The stance foot sits at `(r0, 0)` (report §2.4.1: r0 advances by the step length at every
//! impact). The two physical legs keep their colours across impacts (leg A is the stance leg
//! of odd steps), so the picture is continuous although the coordinates are relabelled. The
//! camera follows the hip; the ground has a tick every 10 cm and a label every 50 cm, and the
//! footholds are marked.
//!
//! Timing: key frames are every `skip`-th trajectory sample (plus the last one) at their
//! simulated times; the animation lasts `simulated time / realtime_factor` and interpolates
//! linearly between key frames, then loops.

use std::fmt::Write as _;
use std::path::Path;

use biped_dynamics::model::point;
use biped_dynamics::Model;
use nalgebra::Vector2;

use super::{derive, write_file, AnimationOptions, OutputError};
use crate::walk::{Sample, Walk};

const W: f64 = 1000.0;
const H: f64 = 560.0;
const SCALE: f64 = 400.0; // px per m
const GROUND_Y: f64 = 450.0;
const LEG_A: &str = "#1f77b4";
const LEG_B: &str = "#d62728";
const TORSO: &str = "#2ca02c";
const MASS: &str = "#333333";

/// World (m) to picture coordinates (px) before the camera shift.
#[inline]
fn px(p: Vector2<f64>) -> (f64, f64) {
    (p[0] * SCALE, GROUND_Y - p[1] * SCALE)
}

/// The drawable pose of a sample: line end points and mass centres, in px.
#[derive(Debug, Clone, Copy)]
struct Pose {
    /// Leg A: foot, hip.
    leg_a: [(f64, f64); 2],
    /// Leg B: foot, hip.
    leg_b: [(f64, f64); 2],
    /// Torso: hip, tip.
    torso: [(f64, f64); 2],
    /// Masses: leg A, leg B, torso.
    masses: [(f64, f64); 3],
    /// Hip x in px (the camera's target).
    hip_x: f64,
}

fn pose<M: Model>(s: &Sample) -> Pose {
    let d = derive::<M>(s);
    let stance_foot = px(Vector2::new(s.r0, 0.0));
    let hip = px(d.points[point::HIP]);
    let swing_foot = px(d.points[point::SWING_FOOT]);
    let stance_leg = [stance_foot, hip];
    let swing_leg = [swing_foot, hip];
    let (m_stance, m_swing) = (px(d.points[point::R1]), px(d.points[point::R2]));
    let a_is_stance = s.step % 2 == 1;
    let (leg_a, leg_b, ma, mb) = if a_is_stance {
        (stance_leg, swing_leg, m_stance, m_swing)
    } else {
        (swing_leg, stance_leg, m_swing, m_stance)
    };
    Pose {
        leg_a,
        leg_b,
        torso: [hip, px(d.points[point::TORSO])],
        masses: [ma, mb, px(d.points[point::R3])],
        hip_x: hip.0,
    }
}

fn radius(m: f64) -> f64 {
    4.0 * m.cbrt()
}

/// The indices of the key frames: every `skip`-th sample and the last one.
fn frames(n: usize, skip: usize) -> Vec<usize> {
    let mut f: Vec<usize> = (0..n).step_by(skip.max(1)).collect();
    if n > 0 && f.last() != Some(&(n - 1)) {
        f.push(n - 1);
    }
    f
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The static part of the world: ground, ticks, footholds (px, before the camera shift).
fn ground(out: &mut String, x_from: f64, x_to: f64, footholds: &[f64]) {
    let (a, b) = ((x_from - 1.5) * SCALE, (x_to + 1.5) * SCALE);
    let _ = writeln!(
        out,
        r##"<rect x="{a:.1}" y="{GROUND_Y}" width="{:.1}" height="{:.1}" fill="#eee8dc"/>"##,
        b - a,
        H - GROUND_Y
    );
    let _ = writeln!(
        out,
        r##"<line x1="{a:.1}" y1="{GROUND_Y}" x2="{b:.1}" y2="{GROUND_Y}" stroke="#555" stroke-width="2"/>"##
    );
    let (k0, k1) = ((x_from - 1.5) * 10.0, (x_to + 1.5) * 10.0);
    for k in (k0.floor() as i64)..=(k1.ceil() as i64) {
        let x = k as f64 * 0.1 * SCALE;
        let major = k % 5 == 0;
        let len = if major { 12.0 } else { 6.0 };
        let _ = writeln!(
            out,
            r##"<line x1="{x:.1}" y1="{GROUND_Y}" x2="{x:.1}" y2="{:.1}" stroke="#777" stroke-width="1"/>"##,
            GROUND_Y + len
        );
        if major {
            let _ = writeln!(
                out,
                r##"<text x="{x:.1}" y="{:.1}" font-family="sans-serif" font-size="13" fill="#555" text-anchor="middle">{:.1} m</text>"##,
                GROUND_Y + 28.0,
                k as f64 * 0.1
            );
        }
    }
    for &r in footholds {
        let x = r * SCALE;
        let _ = writeln!(
            out,
            r##"<path d="M {:.1} {GROUND_Y} l 6 8 l -12 0 z" fill="#999"/>"##,
            x
        );
    }
}

fn masses<M: Model>() -> [f64; 3] {
    M::PARAMS.masses
}

/// The walker elements; with `anim = Some((values, common))` each attribute is animated.
fn walker<M: Model>(out: &mut String, p: &Pose, anim: Option<(&[Pose], &str)>) {
    let m = masses::<M>();
    type Get = fn(&Pose) -> [(f64, f64); 2];
    let lines: [(&str, f64, Get); 3] = [
        (LEG_B, 5.0, |p| p.leg_b),
        (TORSO, 6.0, |p| p.torso),
        (LEG_A, 5.0, |p| p.leg_a),
    ];
    for (color, width, get) in lines {
        let [(x1, y1), (x2, y2)] = get(p);
        let _ = write!(
            out,
            r##"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{color}" stroke-width="{width}" stroke-linecap="round">"##
        );
        if let Some((poses, common)) = anim {
            for (attr, f) in [
                (
                    "x1",
                    (|e: [(f64, f64); 2]| e[0].0) as fn([(f64, f64); 2]) -> f64,
                ),
                ("y1", |e| e[0].1),
                ("x2", |e| e[1].0),
                ("y2", |e| e[1].1),
            ] {
                animate(out, attr, poses.iter().map(|p| f(get(p))), common);
            }
        }
        out.push_str("</line>\n");
    }
    let colors = [LEG_A, LEG_B, TORSO];
    for i in [1usize, 0, 2] {
        let (cx, cy) = p.masses[i];
        let _ = write!(
            out,
            r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="{:.1}" fill="{MASS}" stroke="{}" stroke-width="2">"##,
            radius(m[i]),
            colors[i]
        );
        if let Some((poses, common)) = anim {
            animate(out, "cx", poses.iter().map(|p| p.masses[i].0), common);
            animate(out, "cy", poses.iter().map(|p| p.masses[i].1), common);
        }
        out.push_str("</circle>\n");
    }
    // The hip joint.
    let (hx, hy) = p.torso[0];
    let _ = write!(
        out,
        r##"<circle cx="{hx:.1}" cy="{hy:.1}" r="4" fill="#000">"##
    );
    if let Some((poses, common)) = anim {
        animate(out, "cx", poses.iter().map(|p| p.torso[0].0), common);
        animate(out, "cy", poses.iter().map(|p| p.torso[0].1), common);
    }
    out.push_str("</circle>\n");
}

fn animate(out: &mut String, attr: &str, values: impl Iterator<Item = f64>, common: &str) {
    let _ = write!(out, r#"<animate attributeName="{attr}" values=""#);
    for (i, v) in values.enumerate() {
        if i > 0 {
            out.push(';');
        }
        let _ = write!(out, "{v:.1}");
    }
    let _ = write!(out, r#"" {common}/>"#);
}

fn header(out: &mut String, title: &str, info: &str) {
    header2(out, title, info, "")
}

fn header2(out: &mut String, title: &str, info: &str, info2: &str) {
    let _ = writeln!(
        out,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}">"##
    );
    let _ = writeln!(out, r##"<rect width="{W}" height="{H}" fill="#fff"/>"##);
    let _ = writeln!(
        out,
        r##"<text x="20" y="32" font-family="sans-serif" font-size="20" fill="#000">{}</text>"##,
        esc(title)
    );
    let _ = writeln!(
        out,
        r##"<text x="20" y="56" font-family="sans-serif" font-size="13" fill="#555">{}</text>"##,
        esc(info)
    );
    if !info2.is_empty() {
        let _ = writeln!(
            out,
            r##"<text x="20" y="76" font-family="sans-serif" font-size="13" fill="#555">{}</text>"##,
            esc(info2)
        );
    }
}

fn footholds(walk: &Walk) -> Vec<f64> {
    let mut f: Vec<f64> = walk.steps.iter().map(|s| s.r0).collect();
    if !walk.steps.is_empty() {
        f.push(walk.r0_end);
    }
    f
}

/// The animated SVG of the walk (see the module docs for the timing).
pub fn write_animation<M: Model>(
    walk: &Walk,
    path: &Path,
    opt: &AnimationOptions,
) -> Result<(), OutputError> {
    if walk.samples.is_empty() {
        return Err(OutputError::NoSamples {
            path: path.to_path_buf(),
        });
    }
    let rtf = if opt.realtime_factor.is_finite() && opt.realtime_factor > 0.0 {
        opt.realtime_factor
    } else {
        1.0
    };
    let idx = frames(walk.samples.len(), opt.skip);
    let samples: Vec<&Sample> = idx.iter().map(|&i| &walk.samples[i]).collect();
    let poses: Vec<Pose> = samples.iter().map(|s| pose::<M>(s)).collect();
    let t0 = samples[0].t;
    let span = samples.last().expect("non-empty").t - t0;
    let dur = span / rtf;
    let info = format!(
        "{:.2} s simulated, played in {:.2} s (real-time factor {rtf}); {} key frames (every {} of {} samples)",
        span,
        dur,
        poses.len(),
        opt.skip.max(1),
        walk.samples.len(),
    );
    let mut out = String::with_capacity(40 * 24 * poses.len() + 20_000);
    header2(
        &mut out,
        &opt.title,
        &info,
        &format!("outcome: {}", walk.outcome),
    );

    let animated = span > 0.0 && poses.len() > 1;
    let mut key_times = String::new();
    if animated {
        for (i, s) in samples.iter().enumerate() {
            if i > 0 {
                key_times.push(';');
            }
            let k = if i + 1 == samples.len() {
                1.0
            } else {
                ((s.t - t0) / span).clamp(0.0, 1.0)
            };
            let _ = write!(key_times, "{k:.6}");
        }
    }
    let common = format!(
        r#"keyTimes="{key_times}" dur="{dur:.4}s" calcMode="linear" repeatCount="indefinite""#
    );

    // World group, shifted so that the hip stays at the centre.
    let shift = |p: &Pose| W / 2.0 - p.hip_x;
    let _ = writeln!(
        out,
        r#"<g transform="translate({:.1} 0)">"#,
        shift(&poses[0])
    );
    if animated {
        let _ = write!(
            out,
            r#"<animateTransform attributeName="transform" type="translate" values=""#
        );
        for (i, p) in poses.iter().enumerate() {
            if i > 0 {
                out.push(';');
            }
            let _ = write!(out, "{:.1} 0", shift(p));
        }
        let _ = writeln!(out, r#"" {common}/>"#);
    }
    ground(&mut out, 0.0, walk.r0_end.max(0.0), &footholds(walk));
    walker::<M>(
        &mut out,
        &poses[0],
        animated.then_some((poses.as_slice(), common.as_str())),
    );
    out.push_str("</g>\n");

    if animated {
        // Progress bar and the step counter.
        let _ = writeln!(
            out,
            r##"<rect x="20" y="{:.1}" width="{:.1}" height="6" fill="#ddd"/><rect x="20" y="{:.1}" width="0" height="6" fill="#1f77b4"><animate attributeName="width" values="0;{:.1}" keyTimes="0;1" dur="{dur:.4}s" repeatCount="indefinite"/></rect>"##,
            H - 16.0,
            W - 40.0,
            H - 16.0,
            W - 40.0
        );
        // The time span of every step in the samples (the failing one included).
        let mut spans: Vec<(usize, f64, f64)> = Vec::new();
        for s in &walk.samples {
            match spans.last_mut() {
                Some(l) if l.0 == s.step => l.2 = s.t,
                _ => spans.push((s.step, s.t, s.t)),
            }
        }
        let walked = walk.steps.len();
        for &(step, ta, tb) in &spans {
            let a = ((ta - t0) / span).clamp(0.0, 1.0);
            let b = ((tb - t0) / span).clamp(0.0, 1.0);
            if b <= a {
                continue;
            }
            let label = if step <= walked {
                format!("step {step} of {walked}")
            } else {
                format!("step {step}: {}", walk.outcome.kind().replace('_', " "))
            };
            // The last span stays visible until the loop restarts.
            let b = if step == spans.last().map(|l| l.0).unwrap_or(0) {
                1.0
            } else {
                b
            };
            let (values, times) = if a <= 0.0 {
                ("visible;hidden".to_string(), format!("0;{b:.6}"))
            } else if b >= 1.0 {
                ("hidden;visible".to_string(), format!("0;{a:.6}"))
            } else {
                (
                    "hidden;visible;hidden".to_string(),
                    format!("0;{a:.6};{b:.6}"),
                )
            };
            let _ = writeln!(
                out,
                r##"<text x="{:.1}" y="32" font-family="sans-serif" font-size="18" fill="#000" text-anchor="end" visibility="{}">{}<animate attributeName="visibility" values="{values}" keyTimes="{times}" calcMode="discrete" dur="{dur:.4}s" repeatCount="indefinite"/></text>"##,
                W - 20.0,
                if a <= 0.0 { "visible" } else { "hidden" },
                esc(&label)
            );
        }
    }
    out.push_str("</svg>\n");
    write_file(path, &out)
}

/// A static picture of sample `index` (the same scene as one frame of the animation).
pub fn write_snapshot<M: Model>(
    walk: &Walk,
    index: usize,
    path: &Path,
    title: &str,
) -> Result<(), OutputError> {
    let Some(s) = walk.samples.get(index) else {
        return Err(OutputError::NoSamples {
            path: path.to_path_buf(),
        });
    };
    let p = pose::<M>(s);
    let mut out = String::new();
    header(
        &mut out,
        title,
        &format!(
            "t = {:.3} s, step {} (t in step {:.3} s), r0 = {:.3} m",
            s.t, s.step, s.t_step, s.r0
        ),
    );
    let _ = writeln!(
        out,
        r#"<g transform="translate({:.1} 0)">"#,
        W / 2.0 - p.hip_x
    );
    ground(&mut out, 0.0, walk.r0_end.max(0.0), &footholds(walk));
    walker::<M>(&mut out, &p, None);
    out.push_str("</g>\n</svg>\n");
    write_file(path, &out)
}

/// A stroboscopic picture of the last two steps (or fewer): the pose every ~40 ms, later
/// poses darker.
pub fn write_gait<M: Model>(walk: &Walk, path: &Path, title: &str) -> Result<(), OutputError> {
    if walk.samples.is_empty() {
        return Err(OutputError::NoSamples {
            path: path.to_path_buf(),
        });
    }
    // The final post-impact sample of a completed walk belongs to no walked step.
    let last_step = if walk.outcome.is_completed() {
        walk.steps.len().max(1)
    } else {
        walk.samples.last().map(|s| s.step).unwrap_or(1)
    };
    let first_step = last_step.saturating_sub(1).max(1);
    let sel: Vec<&Sample> = walk
        .samples
        .iter()
        .filter(|s| s.step >= first_step && s.step <= last_step.max(first_step) + 1)
        .collect();
    let mut picked: Vec<&Sample> = Vec::new();
    for s in &sel {
        if picked.last().is_none_or(|p| s.t - p.t >= 0.04 - 1e-9) {
            picked.push(s);
        }
    }
    let poses: Vec<Pose> = picked.iter().map(|s| pose::<M>(s)).collect();
    let xs = poses
        .iter()
        .flat_map(|p| [p.leg_a[0].0, p.leg_b[0].0, p.torso[1].0, p.hip_x]);
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let shift = W / 2.0 - (lo + hi) / 2.0;
    let mut out = String::new();
    let (t_a, t_b) = (
        picked.first().map(|s| s.t).unwrap_or(0.0),
        picked.last().map(|s| s.t).unwrap_or(0.0),
    );
    header(
        &mut out,
        &if title.is_empty() { "gait".to_string() } else { format!("{title}: gait") },
        &format!(
            "steps {first_step} to {last_step}, t = {t_a:.2} to {t_b:.2} s, a pose every 40 ms (later poses darker); legs keep their colours across impacts"
        ),
    );
    let _ = writeln!(out, r#"<g transform="translate({shift:.1} 0)">"#);
    ground(
        &mut out,
        lo / SCALE - 1.0,
        hi / SCALE + 1.0,
        &footholds(walk),
    );
    let n = poses.len().max(1) as f64;
    for (i, p) in poses.iter().enumerate() {
        let a = 0.15 + 0.85 * (i as f64 + 1.0) / n;
        let _ = writeln!(out, r#"<g opacity="{a:.3}">"#);
        walker::<M>(&mut out, p, None);
        out.push_str("</g>\n");
    }
    out.push_str("</g>\n</svg>\n");
    write_file(path, &out)
}

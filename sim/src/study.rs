//! The integrator study of report §2.5 on the undamped harmonic oscillator `q̈ = −ω²q`.
//!
//! Choices (the report does not state its oscillator's parameters, so its numbers — e.g.
//! `e = 0.202` for semi-implicit Euler and `e = 2.58e-7` for RK4 at `dt = 0.1` — are not
//! reproduced, only their ordering): `ω = 1`, `q0 = 1`, `v0 = 0`, `t ∈ [0, 10] s` (about 1.6
//! periods), exact solution `q = cos t`, `v = −sin t`.
//!
//! For each method and `dt ∈ {0.1, 0.002}` the trajectory is sampled at `t_k = k·dt`,
//! `k = 0..=10/dt`: the fixed-step methods at their own steps, the adaptive Dormand–Prince
//! (`rtol = 1e-6`, `atol = 1e-9`, steps chosen by its controller) through its dense output.
//! Metrics: the report's mean squared error `e = 1/N Σ_k ‖y_k − y_true(t_k)‖²` over
//! `y = (q, v)` (also split into q and v), the largest error, and the relative energy drift
//! `(E(10) − E(0)) / E(0)` with `E = (v² + ω²q²)/2`.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::SVector;
use plotters::prelude::*;
use serde::Serialize;

use crate::integrate::{Dopri5, FixedMethod, FixedStep, Hooks, IntegrateError, Outcome, Stats};

/// Angular frequency ω of the oscillator.
pub const OMEGA: f64 = 1.0;
/// Initial position.
pub const Q0: f64 = 1.0;
/// Initial velocity.
pub const V0: f64 = 0.0;
/// Length of the simulated interval (s).
pub const DURATION: f64 = 10.0;
/// The report's two step sizes (Fig. 4): also the adaptive method's output spacing.
pub const STEP_SIZES: [f64; 2] = [0.1, 0.002];
/// Relative tolerance of the adaptive method in the study.
pub const ADAPTIVE_RTOL: f64 = 1e-6;
/// Absolute tolerance of the adaptive method in the study.
pub const ADAPTIVE_ATOL: f64 = 1e-9;

/// The four methods of report §2.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum StudyMethod {
    /// §2.5.1.
    ExplicitEuler,
    /// §2.5.2.
    SemiImplicitEuler,
    /// §2.5.3.
    Rk4,
    /// §2.5.4: adaptive Dormand–Prince 5(4) (scipy RK45).
    Dopri5,
}

impl StudyMethod {
    /// All four, in the report's order.
    pub const ALL: [StudyMethod; 4] = [
        StudyMethod::ExplicitEuler,
        StudyMethod::SemiImplicitEuler,
        StudyMethod::Rk4,
        StudyMethod::Dopri5,
    ];

    /// Human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            StudyMethod::ExplicitEuler => "explicit Euler",
            StudyMethod::SemiImplicitEuler => "semi-implicit Euler",
            StudyMethod::Rk4 => "RK4",
            StudyMethod::Dopri5 => "Dormand-Prince 5(4)",
        }
    }

    /// File-name stem.
    pub fn slug(self) -> &'static str {
        match self {
            StudyMethod::ExplicitEuler => "explicit_euler",
            StudyMethod::SemiImplicitEuler => "semi_implicit_euler",
            StudyMethod::Rk4 => "rk4",
            StudyMethod::Dopri5 => "dopri5",
        }
    }
}

/// Exact state `(q, v)` of the oscillator at `t`.
pub fn exact(t: f64) -> (f64, f64) {
    let (s, c) = (OMEGA * t).sin_cos();
    (Q0 * c + V0 / OMEGA * s, -Q0 * OMEGA * s + V0 * c)
}

/// Energy `(v² + ω²q²)/2`.
pub fn energy(q: f64, v: f64) -> f64 {
    0.5 * (v * v + OMEGA * OMEGA * q * q)
}

/// A sampled trajectory of one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trajectory {
    /// Method.
    pub method: StudyMethod,
    /// Sample spacing (the step for the fixed-step methods).
    pub dt: f64,
    /// Sample times `k·dt`.
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Final state `(q, v)` at [`DURATION`].
    pub final_state: (f64, f64),
    /// Right-hand-side evaluations.
    pub n_rhs: usize,
    /// Accepted steps.
    pub n_steps: usize,
    /// Rejected steps (adaptive method only).
    pub n_rejected: usize,
}

/// One row of the study: a method at one `dt`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyRow {
    /// Method.
    pub method: StudyMethod,
    /// Step (fixed-step) or output spacing (adaptive).
    pub dt: f64,
    /// Number of samples N.
    pub samples: usize,
    /// The report's `e = 1/N Σ ‖y − y_true‖²` over `y = (q, v)`.
    pub mse: f64,
    /// Mean squared error of q alone.
    pub mse_q: f64,
    /// Mean squared error of v alone.
    pub mse_v: f64,
    /// Largest `‖y − y_true‖₂` over the samples.
    pub max_error: f64,
    /// `(E(T) − E(0)) / E(0)` at the end of the run.
    pub energy_drift: f64,
    /// Right-hand-side evaluations.
    pub n_rhs: usize,
    /// Accepted steps.
    pub n_steps: usize,
    /// Rejected steps.
    pub n_rejected: usize,
}

/// The study's results (serde-serialisable; `Display` prints a table).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyReport {
    /// ω.
    pub omega: f64,
    /// q(0).
    pub q0: f64,
    /// v(0).
    pub v0: f64,
    /// Simulated interval (s).
    pub duration: f64,
    /// rtol of the adaptive method.
    pub adaptive_rtol: f64,
    /// atol of the adaptive method.
    pub adaptive_atol: f64,
    /// One row per method and dt.
    pub rows: Vec<StudyRow>,
    /// Phase portraits written, if an output directory was given.
    pub svg_files: Vec<PathBuf>,
}

impl StudyReport {
    /// The row of `method` at `dt`, if present.
    pub fn row(&self, method: StudyMethod, dt: f64) -> Option<&StudyRow> {
        self.rows.iter().find(|r| r.method == method && r.dt == dt)
    }
}

impl fmt::Display for StudyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Integrator study (report §2.5): q'' = -w^2 q, w = {}, q0 = {}, v0 = {}, t in [0, {}] s; \
             adaptive rtol = {:e}, atol = {:e}",
            self.omega, self.q0, self.v0, self.duration, self.adaptive_rtol, self.adaptive_atol
        )?;
        writeln!(
            f,
            "{:<20} {:>6} {:>7} {:>10} {:>10} {:>10} {:>10} {:>11} {:>7} {:>6} {:>5}",
            "method",
            "dt",
            "samples",
            "MSE (q,v)",
            "MSE q",
            "MSE v",
            "max|err|",
            "dE/E0",
            "rhs",
            "steps",
            "rej"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:<20} {:>6} {:>7} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>+11.3e} {:>7} {:>6} {:>5}",
                r.method.name(),
                r.dt,
                r.samples,
                r.mse,
                r.mse_q,
                r.mse_v,
                r.max_error,
                r.energy_drift,
                r.n_rhs,
                r.n_steps,
                r.n_rejected
            )?;
        }
        for p in &self.svg_files {
            writeln!(f, "phase portrait: {}", p.display())?;
        }
        Ok(())
    }
}

/// Why the study could not complete.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The output directory could not be created.
    #[error("cannot create output directory {}: {source}", path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A plot file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Plotting failed.
    #[error("cannot draw {}: {message}", path.display())]
    Plot {
        /// The file being drawn.
        path: PathBuf,
        /// The plotting library's message.
        message: String,
    },
    /// An integrator rejected its arguments.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// An integration ended before `DURATION`.
    #[error("{method:?} with dt = {dt} ended early: {outcome:?}")]
    Incomplete {
        /// Method.
        method: StudyMethod,
        /// dt.
        dt: f64,
        /// How it ended.
        outcome: Outcome,
    },
}

/// Integrate the oscillator with `method`, sampling every `dt` (see the module docs).
pub fn trajectory(method: StudyMethod, dt: f64) -> Result<Trajectory, StudyError> {
    let rhs = |_t: f64, x: &SVector<f64, 2>| SVector::<f64, 2>::new(x[1], -OMEGA * OMEGA * x[0]);
    let x0 = SVector::<f64, 2>::new(Q0, V0);
    let cap = (DURATION / dt).clamp(0.0, 1e7) as usize + 2;
    let (mut ts, mut qs, mut vs) = (
        Vec::with_capacity(cap),
        Vec::with_capacity(cap),
        Vec::with_capacity(cap),
    );
    let observer = |t: f64, x: &SVector<f64, 2>| {
        ts.push(t);
        qs.push(x[0]);
        vs.push(x[1]);
    };
    let hooks = Hooks::new().observe(dt, observer);
    let sol = match method {
        StudyMethod::ExplicitEuler => {
            FixedStep::new(FixedMethod::ExplicitEuler, dt)?.solve(rhs, 0.0, x0, DURATION, hooks)?
        }
        StudyMethod::SemiImplicitEuler => FixedStep::new(FixedMethod::SemiImplicitEuler, dt)?
            .solve(rhs, 0.0, x0, DURATION, hooks)?,
        StudyMethod::Rk4 => {
            FixedStep::new(FixedMethod::Rk4, dt)?.solve(rhs, 0.0, x0, DURATION, hooks)?
        }
        StudyMethod::Dopri5 => {
            Dopri5::new(ADAPTIVE_RTOL, ADAPTIVE_ATOL)?.solve(rhs, 0.0, x0, DURATION, hooks)?
        }
    };
    if sol.outcome != Outcome::Completed {
        return Err(StudyError::Incomplete {
            method,
            dt,
            outcome: sol.outcome,
        });
    }
    let Stats {
        n_rhs,
        n_accepted,
        n_rejected,
        ..
    } = sol.stats;
    Ok(Trajectory {
        method,
        dt,
        t: ts,
        q: qs,
        v: vs,
        final_state: (sol.x[0], sol.x[1]),
        n_rhs,
        n_steps: n_accepted,
        n_rejected,
    })
}

/// Error metrics of a trajectory against the exact solution.
pub fn evaluate(tr: &Trajectory) -> StudyRow {
    let n = tr.t.len();
    let (mut sq, mut sv, mut max_err) = (0.0, 0.0, 0.0f64);
    for i in 0..n {
        let (qe, ve) = exact(tr.t[i]);
        let (dq, dv) = (tr.q[i] - qe, tr.v[i] - ve);
        sq += dq * dq;
        sv += dv * dv;
        max_err = max_err.max((dq * dq + dv * dv).sqrt());
    }
    let nf = n.max(1) as f64;
    let e0 = energy(Q0, V0);
    let e1 = energy(tr.final_state.0, tr.final_state.1);
    StudyRow {
        method: tr.method,
        dt: tr.dt,
        samples: n,
        mse: (sq + sv) / nf,
        mse_q: sq / nf,
        mse_v: sv / nf,
        max_error: max_err,
        energy_drift: (e1 - e0) / e0,
        n_rhs: tr.n_rhs,
        n_steps: tr.n_steps,
        n_rejected: tr.n_rejected,
    }
}

/// Write the phase portrait (q vs v, numerical against exact) of one trajectory as SVG.
pub fn write_phase_portrait(tr: &Trajectory, path: &Path) -> Result<(), StudyError> {
    let plot_err = |e: &dyn fmt::Display| StudyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    // The exact orbit, finely sampled.
    let n_exact = 720;
    let exact_pts: Vec<(f64, f64)> = (0..=n_exact)
        .map(|i| exact(DURATION * i as f64 / n_exact as f64))
        .collect();
    // At most ~2000 numerical points (keeps the SVG small; the curves are smooth at that rate).
    let stride = tr.t.len().div_ceil(2000).max(1);
    let mut num_pts: Vec<(f64, f64)> =
        tr.q.iter()
            .zip(&tr.v)
            .step_by(stride)
            .map(|(&q, &v)| (q, v))
            .collect();
    if let (Some(&q), Some(&v)) = (tr.q.last(), tr.v.last()) {
        if num_pts.last() != Some(&(q, v)) {
            num_pts.push((q, v));
        }
    }
    let r = exact_pts
        .iter()
        .chain(&num_pts)
        .map(|&(q, v)| q.abs().max(v.abs()))
        .filter(|a| a.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.1;

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}, dt = {}: phase portrait", tr.method.name(), tr.dt),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(|e| plot_err(&e))?;
        chart
            .configure_mesh()
            .x_desc("q")
            .y_desc("v = dq/dt")
            .draw()
            .map_err(|e| plot_err(&e))?;
        chart
            .draw_series(LineSeries::new(exact_pts, BLACK.stroke_width(2)))
            .map_err(|e| plot_err(&e))?
            .label("exact")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(num_pts, RED.stroke_width(1)))
            .map_err(|e| plot_err(&e))?
            .label(tr.method.name())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_err(&e))?;
        root.present().map_err(|e| plot_err(&e))?;
    }
    crate::output::write_atomic(path, svg.as_bytes()).map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn create_dir(out_dir: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(out_dir).map_err(|source| StudyError::CreateDir {
        path: out_dir.to_path_buf(),
        source,
    })
}

fn portrait_path(out_dir: &Path, tr: &Trajectory) -> PathBuf {
    out_dir.join(format!("phase_{}_dt{}.svg", tr.method.slug(), tr.dt))
}

/// Run every method at every `dt` of [`STEP_SIZES`].
pub fn trajectories() -> Result<Vec<Trajectory>, StudyError> {
    let mut out = Vec::with_capacity(StudyMethod::ALL.len() * STEP_SIZES.len());
    for method in StudyMethod::ALL {
        for dt in STEP_SIZES {
            out.push(trajectory(method, dt)?);
        }
    }
    Ok(out)
}

/// Write the 8 phase portraits `phase_<method>_dt<dt>.svg` into `out_dir` (created if
/// missing); returns their paths.
pub fn write_phase_portraits(out_dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    create_dir(out_dir)?;
    let mut files = Vec::new();
    for tr in trajectories()? {
        let path = portrait_path(out_dir, &tr);
        write_phase_portrait(&tr, &path)?;
        files.push(path);
    }
    Ok(files)
}

/// The §2.5 study: metrics of every method at every `dt`, and the phase portraits written into
/// `out_dir` when given. Never panics: I/O failures name the path in a [`StudyError`].
pub fn integrator_study(out_dir: Option<&Path>) -> Result<StudyReport, StudyError> {
    let trs = trajectories()?;
    let mut svg_files = Vec::new();
    if let Some(dir) = out_dir {
        create_dir(dir)?;
        for tr in &trs {
            let path = portrait_path(dir, tr);
            write_phase_portrait(tr, &path)?;
            svg_files.push(path);
        }
    }
    Ok(StudyReport {
        omega: OMEGA,
        q0: Q0,
        v0: V0,
        duration: DURATION,
        adaptive_rtol: ADAPTIVE_RTOL,
        adaptive_atol: ADAPTIVE_ATOL,
        rows: trs.iter().map(evaluate).collect(),
        svg_files,
    })
}

//! `biped impact`: the impact map of report eqs 19–28 at one pre-impact state, and the
//! kinetic-energy loss swept over the step (§2.3 question 3).

use crate::error::{AppError, RequestError};
use crate::eval::{entries, model, rows};
use crate::field::Field;
use crate::walk::finite;
use biped_dynamics::dynamics::{impact, kinetic_energy, potential_energy};
use biped_dynamics::{with_model, Model};
use nalgebra::Vector3;
use serde::Serialize;
use std::f64::consts::{FRAC_PI_4, PI};
use std::path::Path;

/// The report's pre-impact angles q⁻ = (π/6, −π/6, π/10) (§2.3 question 2).
pub const REPORT_Q: [f64; 3] = [PI / 6.0, -PI / 6.0, PI / 10.0];

/// The report's pre-impact velocities q̇⁻ = (1, 0.2, 0), also those of the sweep.
pub const REPORT_DQ: [f64; 3] = [1.0, 0.2, 0.0];

/// Points of the sweep over α ∈ [0, π/4].
pub const SWEEP_POINTS: usize = 181;

/// The impact map at a state, or the sweep of its kinetic-energy loss.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImpactRequest {
    /// Angles q⁻ just before impact (rad) [default: [`REPORT_Q`]].
    pub q: Option<[f64; 3]>,
    /// Velocities q̇⁻ just before impact (rad/s) [default: [`REPORT_DQ`]].
    pub dq: Option<[f64; 3]>,
    /// Sweep the loss over q⁻ = (α, −α, 0), α ∈ [0, π/4], q̇⁻ = [`REPORT_DQ`], instead of
    /// one state (which `q` and `dq` then cannot name).
    pub sweep: bool,
    /// A generated model's name or a model file [default: `three_link`].
    pub model: Option<String>,
}

/// What a prepared request computes.
#[derive(Debug, Clone, PartialEq)]
pub enum PreparedImpact {
    /// The map at one state.
    Single {
        /// Angles q⁻ (rad).
        q: Vector3<f64>,
        /// Velocities q̇⁻ (rad/s).
        dq: Vector3<f64>,
        /// The generated model.
        model: &'static str,
    },
    /// The sweep.
    Sweep {
        /// The generated model.
        model: &'static str,
    },
}

/// The impact map at one state (`biped impact --json`; matrices as lists of rows).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImpactReport {
    /// A₋(q⁻) of eq 27.
    #[serde(rename = "A_minus")]
    pub a_minus: [[f64; 3]; 3],
    /// A₊(q⁺) of eq 27.
    #[serde(rename = "A_plus")]
    pub a_plus: [[f64; 3]; 3],
    /// q̇⁺ = A₊⁻¹ A₋ q̇⁻ (rad/s).
    pub dq_plus: [f64; 3],
    /// Kinetic energy after the impact (J).
    pub ke_after: f64,
    /// Kinetic energy before the impact (J).
    pub ke_before: f64,
    /// The kinetic energy lost, in percent of that before.
    pub ke_loss_percent: f64,
    /// The model's name.
    pub model: &'static str,
    /// Potential energy after the impact (J).
    pub pe_after: f64,
    /// Potential energy before the impact (J).
    pub pe_before: f64,
    /// q⁺, the legs relabelled (rad).
    pub q_plus: [f64; 3],
}

/// The sweep of the kinetic-energy loss over the step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImpactSweep {
    /// The model's name.
    pub model: &'static str,
    /// α of each point (rad).
    pub alpha: Vec<f64>,
    /// The step length 2 l₁ sin α of each point (m).
    pub step_length: Vec<f64>,
    /// The kinetic energy lost at each point, in percent (NaN where the map is singular).
    pub ke_loss_percent: Vec<f64>,
}

/// `biped impact --sweep --json`: the sweep and the files it was written to.
#[derive(Debug, Clone, Serialize)]
pub struct ImpactSweepJson<'a> {
    /// α of each point (rad).
    pub alpha: &'a [f64],
    /// The CSV file.
    pub csv: &'a Path,
    /// The kinetic energy lost at each point, in percent.
    pub ke_loss_percent: &'a [f64],
    /// The model's name.
    pub model: &'static str,
    /// The SVG plot.
    pub svg: &'a Path,
}

/// What a request computed.
#[derive(Debug, Clone, PartialEq)]
pub enum ImpactRun {
    /// The map at one state.
    Single(ImpactReport),
    /// The sweep.
    Sweep(ImpactSweep),
}

/// Kinetic energy before and after the impact at `(q, dq)` (J), and the percentage lost;
/// `None` where the map is singular.
pub fn loss<M: Model>(q: &Vector3<f64>, dq: &Vector3<f64>) -> Option<(f64, f64, f64)> {
    let i = impact::<M>(q, dq)?;
    let before = kinetic_energy::<M>(q, dq);
    let after = kinetic_energy::<M>(&i.q_plus, &i.dq_plus);
    Some((before, after, 100.0 * (before - after) / before))
}

/// The impact map of model `M` at `(q, dq)`, or [`AppError::SingularImpact`].
pub fn single<M: Model>(q: &Vector3<f64>, dq: &Vector3<f64>) -> Result<ImpactReport, AppError> {
    let i = impact::<M>(q, dq).ok_or(AppError::SingularImpact { q: entries(q) })?;
    let (ke_before, ke_after, ke_loss_percent) = loss::<M>(q, dq).expect("impact exists");
    Ok(ImpactReport {
        a_minus: rows(&i.a_minus),
        a_plus: rows(&i.a_plus),
        dq_plus: entries(&i.dq_plus),
        ke_after,
        ke_before,
        ke_loss_percent,
        model: M::NAME,
        pe_after: potential_energy::<M>(&i.q_plus),
        pe_before: potential_energy::<M>(q),
        q_plus: entries(&i.q_plus),
    })
}

/// The loss of model `M` at [`SWEEP_POINTS`] points α ∈ [0, π/4], q⁻ = (α, −α, 0),
/// q̇⁻ = [`REPORT_DQ`].
pub fn sweep<M: Model>() -> ImpactSweep {
    let dq = Vector3::from(REPORT_DQ);
    let n = SWEEP_POINTS;
    let mut s = ImpactSweep {
        model: M::NAME,
        alpha: Vec::with_capacity(n),
        step_length: Vec::with_capacity(n),
        ke_loss_percent: Vec::with_capacity(n),
    };
    for k in 0..n {
        let alpha = FRAC_PI_4 * k as f64 / (n - 1) as f64;
        let q = Vector3::new(alpha, -alpha, 0.0);
        s.alpha.push(alpha);
        s.step_length.push(2.0 * M::PARAMS.lengths[0] * alpha.sin());
        s.ke_loss_percent
            .push(loss::<M>(&q, &dq).map_or(f64::NAN, |l| l.2));
    }
    s
}

impl ImpactSweep {
    /// The points as `(α, step length, loss)`.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.alpha
            .iter()
            .zip(&self.step_length)
            .zip(&self.ke_loss_percent)
            .map(|((a, s), p)| (*a, *s, *p))
    }

    /// The JSON of the sweep written to `csv` and `svg`.
    pub fn json<'a>(&'a self, csv: &'a Path, svg: &'a Path) -> ImpactSweepJson<'a> {
        ImpactSweepJson {
            alpha: &self.alpha,
            csv,
            ke_loss_percent: &self.ke_loss_percent,
            model: self.model,
            svg,
        }
    }
}

impl ImpactRequest {
    /// The request's fields, every one a front end must offer.
    pub const FIELDS: &'static [Field] = &[Field::Q, Field::Dq, Field::Sweep, Field::Model];

    /// Resolves the model and checks the state (finite; none with the sweep).
    pub fn prepare(&self) -> Result<PreparedImpact, AppError> {
        let model = model(self.model.as_deref())?;
        if self.sweep {
            for (field, given) in [(Field::Q, self.q.is_some()), (Field::Dq, self.dq.is_some())] {
                if given {
                    return Err(RequestError::pair(
                        Field::Sweep,
                        field,
                        "give one of them: the sweep sets its own states",
                    )
                    .into());
                }
            }
            return Ok(PreparedImpact::Sweep { model });
        }
        let q = finite(Field::Q, self.q.unwrap_or(REPORT_Q))?;
        let dq = finite(Field::Dq, self.dq.unwrap_or(REPORT_DQ))?;
        Ok(PreparedImpact::Single {
            q: Vector3::from(q),
            dq: Vector3::from(dq),
            model,
        })
    }

    /// Prepares and computes.
    pub fn run(&self) -> Result<ImpactRun, AppError> {
        self.prepare()?.run()
    }
}

impl PreparedImpact {
    /// The generated model.
    pub fn model(&self) -> &'static str {
        match self {
            PreparedImpact::Single { model, .. } | PreparedImpact::Sweep { model } => model,
        }
    }

    /// Computes on the prepared model.
    pub fn run(&self) -> Result<ImpactRun, AppError> {
        with_model!(self.model(), M => self.run_on::<M>()).expect("resolved model")
    }

    /// Computes on model `M`.
    pub fn run_on<M: Model>(&self) -> Result<ImpactRun, AppError> {
        match self {
            PreparedImpact::Single { q, dq, .. } => single::<M>(q, dq).map(ImpactRun::Single),
            PreparedImpact::Sweep { .. } => Ok(ImpactRun::Sweep(sweep::<M>())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_dynamics::DefaultModel as M;

    #[test]
    fn the_reports_case_loses_energy_and_keeps_the_potential() {
        let ImpactRun::Single(r) = ImpactRequest::default().run().unwrap() else {
            panic!("a single state");
        };
        assert!(r.ke_after < r.ke_before, "{} → {}", r.ke_before, r.ke_after);
        let pct = 100.0 * (r.ke_before - r.ke_after) / r.ke_before;
        assert!((pct - r.ke_loss_percent).abs() < 1e-12);
        // Both feet on the ground: the relabelled state has the same potential energy.
        assert!((r.pe_before - r.pe_after).abs() < 1e-9);
        // The legs swap: q⁺ = (q2, q1, q3) for this model's relabelling.
        assert_eq!(r.q_plus, [REPORT_Q[1], REPORT_Q[0], REPORT_Q[2]]);
    }

    #[test]
    fn the_sweep_spans_the_steps_and_loses_more_with_longer_steps() {
        let ImpactRun::Sweep(s) = ImpactRequest {
            sweep: true,
            ..ImpactRequest::default()
        }
        .run()
        .unwrap() else {
            panic!("the sweep");
        };
        assert_eq!(s.alpha.len(), SWEEP_POINTS);
        assert_eq!(s.alpha[0], 0.0);
        assert_eq!(s.alpha[SWEEP_POINTS - 1], FRAC_PI_4);
        let l1 = M::PARAMS.lengths[0];
        assert!((s.step_length[SWEEP_POINTS - 1] - 2.0 * l1 * FRAC_PI_4.sin()).abs() < 1e-12);
        // Table 1's longest step, 0.4 m, loses more than a short one.
        let at = |step: f64| {
            let k = s.step_length.iter().position(|&x| x >= step).unwrap();
            s.ke_loss_percent[k]
        };
        assert!(at(0.4) > at(0.1), "{} vs {}", at(0.4), at(0.1));
    }

    #[test]
    fn bad_fields_are_named() {
        let cases: Vec<(&str, ImpactRequest, &str)> = vec![
            (
                "q not finite",
                ImpactRequest {
                    q: Some([0.0, f64::NAN, 0.0]),
                    ..ImpactRequest::default()
                },
                "--q: value 2 is not finite",
            ),
            (
                "dq not finite",
                ImpactRequest {
                    dq: Some([0.0, 0.0, f64::INFINITY]),
                    ..ImpactRequest::default()
                },
                "--dq: value 3 is not finite",
            ),
            (
                "a state with the sweep",
                ImpactRequest {
                    q: Some(REPORT_Q),
                    sweep: true,
                    ..ImpactRequest::default()
                },
                "--sweep/--q: give one of them",
            ),
            (
                "velocities with the sweep",
                ImpactRequest {
                    dq: Some(REPORT_DQ),
                    sweep: true,
                    ..ImpactRequest::default()
                },
                "--sweep/--dq: give one of them",
            ),
            (
                "unknown model",
                ImpactRequest {
                    model: Some("no-such-model".into()),
                    ..ImpactRequest::default()
                },
                "--model: `no-such-model` is neither a generated model",
            ),
        ];
        let mut failed = Vec::new();
        for (name, req, want) in cases {
            match req.run() {
                Err(e) if e.to_string().starts_with(want) => {}
                other => failed.push(format!("{name}: {other:?}, expected `{want}…`")),
            }
        }
        assert!(failed.is_empty(), "{}", failed.join("\n"));
    }
}

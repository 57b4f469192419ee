//! Families of gaits: pseudo-arclength continuation of the fixed point `x* = P(x*; λ)` of the
//! standard controller's step map in one parameter λ (a gain, α or the hip force), with the
//! bifurcations it crosses (the tools of AUTO and MatCont, on the Poincaré map of
//! [`crate::poincare`]).
//!
//! * **The branch**: `y = (x, λ)` with `G(y) = P(x; λ) − x = 0`, 6 equations in 7 unknowns.
//!   From a point, the tangent `t` spans the null space of `G_y = [∂P/∂x − I, ∂P/∂λ]` (its
//!   orientation kept from the last one); the predictor `y + Δs t` is corrected by Newton's
//!   method on `G(y) = 0, tᵀ(y − y_pred) = 0` (7×7). `∂P/∂x` is analytic (the variational
//!   equations, [`analytic_linearisation`]), `∂P/∂λ` by central differences; λ is scaled by
//!   the range. The step Δs halves when the corrector fails, moves more than Δs/2 from its
//!   predictor or turns the tangent by more than 25° (a jump to another branch), and grows
//!   after the others.
//! * **Events** between two points, from the Floquet multipliers (the eigenvalues of
//!   `∂P/∂x`): a **fold** when a real multiplier crosses +1 (the branch turns back in λ), a
//!   **period doubling** when one crosses −1, a **Neimark–Sacker** bifurcation when a complex
//!   pair crosses the unit circle. Each is located by bisection on the arclength, to
//!   `tolerance` in λ. A step that fails (a fall, a backward or scuffing step) ends the
//!   branch with its reason.

use biped_dynamics::Model;
use biped_sim::{ControllerParams, StandardController, Walk, WalkConfig, WalkParams, Walker};
use nalgebra::{SMatrix, SVector, Vector6};
use serde::Serialize;

use crate::poincare::{analytic_linearisation, multipliers, Multiplier, StepFailure};

/// Why a point of a branch could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuationError {
    /// The walk's configuration at a value of the parameter.
    #[error("{0}")]
    Config(biped_sim::WalkError),
    /// A step of the map, or its linearisation, that failed.
    #[error("{0}")]
    Step(StepFailure),
    /// The corrector's Newton system is singular.
    #[error("singular corrector")]
    SingularCorrector,
    /// A corrector step longer than 0.5 (in units of the scaled branch).
    #[error("the corrector diverges")]
    Diverges,
    /// No point on the branch within the corrector's iterations.
    #[error("the corrector does not converge")]
    NoConvergence,
    /// The tangent's system is singular.
    #[error("singular tangent")]
    SingularTangent,
    /// A corrected point far from its predictor, or a tangent that turned sharply: the step
    /// may have jumped to another branch.
    #[error("the step leaves the branch")]
    LeavesBranch,
}

/// The continued parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// The standard controller's `k1P`.
    Kp1,
    /// `k2P`.
    Kp2,
    /// `k1D`.
    Kd1,
    /// `k2D`.
    Kd2,
    /// `α`.
    Alpha,
    /// The constant horizontal hip force (N).
    HipForce,
}

impl Parameter {
    /// Every parameter, with its name.
    pub const ALL: [(&'static str, Parameter); 6] = [
        ("kp1", Parameter::Kp1),
        ("kp2", Parameter::Kp2),
        ("kd1", Parameter::Kd1),
        ("kd2", Parameter::Kd2),
        ("alpha", Parameter::Alpha),
        ("hip_force", Parameter::HipForce),
    ];

    /// The parameter named `name` (`kp1`, …, `alpha`, `hip_force`; `hip-force` too).
    pub fn from_name(name: &str) -> Option<Self> {
        let n = name.replace('-', "_");
        Self::ALL.iter().find(|p| p.0 == n).map(|p| p.1)
    }

    /// The index of the gain in `(k1P, k2P, k1D, k2D, α)`, `None` for the hip force.
    pub fn gain_index(self) -> Option<usize> {
        match self {
            Parameter::Kp1 => Some(0),
            Parameter::Kp2 => Some(1),
            Parameter::Kd1 => Some(2),
            Parameter::Kd2 => Some(3),
            Parameter::Alpha => Some(4),
            Parameter::HipForce => None,
        }
    }

    /// Its value for the standard controller's `gains` under `hip_force`.
    pub fn value(self, gains: &[f64; 5], hip_force: f64) -> f64 {
        self.gain_index().map_or(hip_force, |i| gains[i])
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|p| p.1 == self).map_or("", |p| p.0)
    }
}

/// Settings of [`continue_branch`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContinuationSettings {
    /// The first arclength step (scaled units).
    pub step: f64,
    /// The largest step.
    pub max_step: f64,
    /// The smallest step before the branch is declared ended.
    pub min_step: f64,
    /// Points at most.
    pub max_points: usize,
    /// Events are located to this in λ.
    pub tolerance: f64,
    /// The corrector's tolerance on `‖G‖`.
    pub newton_tol: f64,
}

impl Default for ContinuationSettings {
    fn default() -> Self {
        ContinuationSettings {
            step: 0.02,
            max_step: 0.1,
            min_step: 1e-5,
            max_points: 400,
            tolerance: 1e-6,
            newton_tol: 1e-10,
        }
    }
}

/// A point of the branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchPoint {
    /// λ.
    pub lambda: f64,
    /// The fixed point `x*`.
    pub x: [f64; 6],
    /// The Floquet multipliers, largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// Their largest modulus.
    pub spectral_radius: f64,
    /// Velocity of the step from `x*` (m/s).
    pub velocity: f64,
    /// Its frequency (Hz).
    pub frequency: f64,
    /// Its length (m).
    pub step_length: f64,
}

/// What happens at an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// A real multiplier crosses +1: the branch turns back in λ.
    Fold,
    /// A real multiplier crosses −1: a period-2 gait branches off.
    PeriodDoubling,
    /// A complex pair crosses the unit circle.
    NeimarkSacker,
}

/// An event located on the branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// What it is.
    pub kind: EventKind,
    /// Where: the point at the crossing (to the tolerance in λ).
    pub point: BranchPoint,
    /// The bracket in λ it was located in.
    pub bracket: [f64; 2],
}

/// A continued branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Branch {
    /// The parameter.
    pub parameter: Parameter,
    /// The points, in order along the branch.
    pub points: Vec<BranchPoint>,
    /// The events crossed.
    pub events: Vec<Event>,
    /// Why the branch ended.
    pub end: String,
}

const N: usize = 7;
type Y = SVector<f64, N>;

/// The continuation problem.
struct Problem<M: Model> {
    base: WalkParams,
    cfg: WalkConfig,
    parameter: Parameter,
    /// The scale of λ.
    scale: f64,
    walk: Walk,
    /// The last [`Problem::system`] evaluated, by its `y`: the corrector's last iterate is
    /// the point, whose tangent and multipliers need the same step and Jacobian.
    last: Option<(Y, Evaluated)>,
    _model: std::marker::PhantomData<M>,
}

/// One step from `y` and its Jacobian.
#[derive(Clone, Copy)]
struct Evaluated {
    /// `G(y) = P(x) − x`.
    g: Vector6<f64>,
    /// `G_y`.
    j: SMatrix<f64, 6, N>,
    /// `∂P/∂x`.
    a: nalgebra::Matrix6<f64>,
    /// Step length (m).
    length: f64,
    /// Step time (s).
    duration: f64,
}

/// The counts of multipliers outside the unit circle: real > 1, real < −1, complex.
type Signature = (usize, usize, usize);

fn signature(m: &[Multiplier]) -> Signature {
    let mut s = (0, 0, 0);
    for l in m {
        if l.norm() > 1.0 {
            if !l.is_real() {
                s.2 += 1;
            } else if l.re > 0.0 {
                s.0 += 1;
            } else {
                s.1 += 1;
            }
        }
    }
    s
}

impl<M: Model> Problem<M> {
    fn lambda(&self, y: &Y) -> f64 {
        y[6] * self.scale
    }

    fn controller(&self, lambda: f64) -> StandardController {
        let mut g = self.base.controller.standard_gains().to_table();
        if let Some(i) = self.parameter.gain_index() {
            g[i] = lambda;
        }
        ControllerParams::standard(g).build()
    }

    fn config(&self, lambda: f64) -> WalkConfig {
        match self.parameter {
            Parameter::HipForce => WalkConfig {
                hip_force: lambda,
                ..self.cfg
            },
            _ => self.cfg,
        }
    }

    /// One step from `y`: `(P(x), length, duration)`, or why it failed.
    fn step(&mut self, y: &Y) -> Result<(Vector6<f64>, f64, f64), ContinuationError> {
        let lambda = self.lambda(y);
        let cfg = self.config(lambda);
        let walker = Walker::<M>::new(cfg).map_err(ContinuationError::Config)?;
        let x = Vector6::from_fn(|i, _| y[i]);
        walker.run_into(&x, &mut self.controller(lambda), &mut self.walk);
        match self.walk.steps.first() {
            Some(s) if self.walk.outcome.is_completed() => {
                Ok((Vector6::from(s.x_plus), s.length, s.duration))
            }
            _ => Err(ContinuationError::Step(StepFailure::Walk(
                self.walk.outcome,
            ))),
        }
    }

    /// `G(y)`, `G_y` (6×7) and the step, evaluated once per `y`.
    fn system(&mut self, y: &Y) -> Result<Evaluated, ContinuationError> {
        if let Some((at, e)) = &self.last {
            if at == y {
                return Ok(*e);
            }
        }
        let (p, length, duration) = self.step(y)?;
        let x = Vector6::from_fn(|i, _| y[i]);
        let lambda = self.lambda(y);
        let cfg = self.config(lambda);
        let (a, _) =
            analytic_linearisation::<M, StandardController>(&cfg, &mut self.controller(lambda), &x)
                .map_err(ContinuationError::Step)?;
        let mut j = SMatrix::<f64, 6, N>::zeros();
        j.fixed_view_mut::<6, 6>(0, 0)
            .copy_from(&(a - nalgebra::Matrix6::identity()));
        let h = 1e-6;
        let (mut yp, mut ym) = (*y, *y);
        yp[6] += h;
        ym[6] -= h;
        let (pp, _, _) = self.step(&yp)?;
        let (pm, _, _) = self.step(&ym)?;
        j.set_column(6, &((pp - pm) / (2.0 * h)));
        let e = Evaluated {
            g: p - x,
            j,
            a,
            length,
            duration,
        };
        self.last = Some((*y, e));
        Ok(e)
    }

    /// The branch point at `y` (on the branch).
    fn point(&mut self, y: &Y) -> Result<BranchPoint, ContinuationError> {
        let e = self.system(y)?;
        let m = multipliers(&e.a);
        let rho = m.first().map_or(f64::NAN, Multiplier::norm);
        Ok(BranchPoint {
            lambda: self.lambda(y),
            x: std::array::from_fn(|i| y[i]),
            multipliers: m,
            spectral_radius: rho,
            velocity: e.length / e.duration,
            frequency: 1.0 / e.duration,
            step_length: e.length,
        })
    }

    /// Newton's method from `y0` on `G = 0` and `tᵀ(y − y_pred) = 0`.
    fn correct(&mut self, y0: &Y, t: &Y, tol: f64) -> Result<Y, ContinuationError> {
        let pred = *y0;
        let mut y = *y0;
        for _ in 0..12 {
            let Evaluated { g, j, .. } = self.system(&y)?;
            let mut f = Y::zeros();
            f.fixed_rows_mut::<6>(0).copy_from(&g);
            f[6] = t.dot(&(y - pred));
            if g.norm() <= tol && f[6].abs() <= tol {
                return Ok(y);
            }
            let mut jac = SMatrix::<f64, N, N>::zeros();
            jac.fixed_view_mut::<6, N>(0, 0).copy_from(&j);
            jac.set_row(6, &t.transpose());
            let d = jac
                .lu()
                .solve(&f)
                .ok_or(ContinuationError::SingularCorrector)?;
            y -= d;
            if d.norm() > 0.5 {
                return Err(ContinuationError::Diverges);
            }
        }
        if self.system(&y)?.g.norm() <= tol * 100.0 {
            Ok(y)
        } else {
            Err(ContinuationError::NoConvergence)
        }
    }

    /// The unit tangent at `y`, oriented along `prev`.
    fn tangent(&mut self, y: &Y, prev: &Y) -> Result<Y, ContinuationError> {
        let j = self.system(y)?.j;
        // The null vector of the 6×7 G_y: solve [G_y; prevᵀ] t = e₇.
        let mut m = SMatrix::<f64, N, N>::zeros();
        m.fixed_view_mut::<6, N>(0, 0).copy_from(&j);
        m.set_row(6, &prev.transpose());
        let mut e = Y::zeros();
        e[6] = 1.0;
        let t = m.lu().solve(&e).ok_or(ContinuationError::SingularTangent)?;
        Ok(t.normalize())
    }
}

/// Continues the fixed point of `params`' gait (its `q0, q̇0` near `x*`) in `parameter` from
/// its value in `params` (or `cfg`'s hip force) towards `to`, under `cfg` (dopri at the
/// analysis tolerances is what the events need). The branch ends at `to`, at a failed step,
/// or after `max_points`.
pub fn continue_branch<M: Model>(
    params: &WalkParams,
    cfg: WalkConfig,
    parameter: Parameter,
    to: f64,
    settings: &ContinuationSettings,
) -> Result<Branch, ContinuationError> {
    let cfg = WalkConfig {
        steps: 1,
        output_period: None,
        ..cfg
    };
    let g = params.controller.standard_gains().to_table();
    let lambda0 = parameter.value(&g, cfg.hip_force);
    // λ in units of the range (or of λ₀), so that the arclength steps cover it in tens.
    let scale = lambda0.abs().max((to - lambda0).abs()).max(1e-3);
    let mut p = Problem::<M> {
        base: params.clone(),
        cfg,
        parameter,
        scale,
        walk: Walk::with_capacity(&cfg),
        last: None,
        _model: std::marker::PhantomData,
    };
    let x0 = params.x0();
    let mut y = Y::from_fn(|i, _| if i < 6 { x0[i] } else { lambda0 / scale });
    // The first point: the fixed point at λ₀ (Newton with λ held: t = e₇).
    let mut e7 = Y::zeros();
    e7[6] = 1.0;
    y = p.correct(&y, &e7, settings.newton_tol)?;
    let dir = (to - lambda0).signum();
    let mut t = p.tangent(&y, &(e7 * dir))?;
    let mut points = vec![p.point(&y)?];
    let mut events = Vec::new();
    let mut ds = settings.step;
    let mut end = format!("reached {} = {to}", parameter.name());
    loop {
        if points.len() >= settings.max_points {
            end = format!("{} points", settings.max_points);
            break;
        }
        let pred = y + t * ds;
        let next = p
            .correct(&pred, &t, settings.newton_tol)
            .and_then(|yn| Ok((yn, p.point(&yn)?)));
        // A corrector that moved far from its predictor, or a tangent that turned sharply,
        // may have jumped to another branch: the step is halved instead.
        let next = next.and_then(|(yn, pt)| {
            let tn = p.tangent(&yn, &t)?;
            if (yn - pred).norm() > 0.5 * ds.max(1e-9) || tn.dot(&t) < 0.9 {
                return Err(ContinuationError::LeavesBranch);
            }
            Ok((yn, pt, tn))
        });
        let (yn, pt, tn) = match next {
            Ok(v) => v,
            Err(reason) => {
                ds *= 0.5;
                if ds < settings.min_step {
                    end = format!("the branch ends: {reason}");
                    break;
                }
                continue;
            }
        };
        let last = points.last().expect("the first point");
        // Past either end of the range (the far end, or back past the start after a fold).
        let crossed_end = (pt.lambda - to) * (last.lambda - to) <= 0.0;
        let (lo, hi) = (lambda0.min(to), lambda0.max(to));
        let left = pt.lambda < lo || pt.lambda > hi;
        if left && !crossed_end {
            end = format!(
                "the branch leaves the range back past {} = {lambda0} (it turned back at a fold)",
                parameter.name()
            );
        }
        let crossed_end = crossed_end || left;
        let (s0, s1) = (signature(&last.multipliers), signature(&pt.multipliers));
        if s0 != s1 {
            let kind = if s0.0 != s1.0 {
                EventKind::Fold
            } else if s0.1 != s1.1 {
                EventKind::PeriodDoubling
            } else {
                EventKind::NeimarkSacker
            };
            if let Some(ev) = locate(&mut p, &y, &t, ds, s0, kind, settings) {
                events.push(ev);
            }
        }
        y = yn;
        t = tn;
        points.push(pt);
        if crossed_end {
            break;
        }
        ds = (ds * 1.3).min(settings.max_step);
    }
    Ok(Branch {
        parameter,
        points,
        events,
        end,
    })
}

/// The event between `y` (signature `s0`) and the point `ds` further along `t`, by
/// bisection on the arclength until the bracket in λ is within the tolerance.
fn locate<M: Model>(
    p: &mut Problem<M>,
    y: &Y,
    t: &Y,
    ds: f64,
    s0: Signature,
    kind: EventKind,
    settings: &ContinuationSettings,
) -> Option<Event> {
    let (mut lo, mut hi) = (0.0, ds);
    let mut lam_lo = p.lambda(y);
    let mut lam_hi = p.lambda(&(y + t * ds));
    let mut at_hi = None;
    for _ in 0..60 {
        if (lam_hi - lam_lo).abs() <= settings.tolerance && at_hi.is_some() {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let yc = p.correct(&(y + t * mid), t, settings.newton_tol).ok()?;
        let pt = p.point(&yc).ok()?;
        if signature(&pt.multipliers) == s0 {
            lo = mid;
            lam_lo = pt.lambda;
        } else {
            hi = mid;
            lam_hi = pt.lambda;
            at_hi = Some(pt);
        }
    }
    let point = at_hi?;
    Some(Event {
        kind,
        point,
        bracket: [lam_lo.min(lam_hi), lam_lo.max(lam_hi)],
    })
}

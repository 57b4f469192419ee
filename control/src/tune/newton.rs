//! Tuning the standard controller as a fixed-point problem, solved by Newton's method with
//! stability as a constraint — the direct method in place of report §2.6's `fminsearch`.
//!
//! The unknowns are `z = (x*, θ)`: the post-impact state of the gait (6) and the controller's
//! `θ = (k1P, k2P, k1D, k2D, α)` (5). The equations are those of a period-1 gait at the
//! target:
//!
//! * `P(x*, θ) − x* = 0` (6): `x*` is a fixed point of the step map (Poincaré section just
//!   after impact, see [`crate::poincare`]);
//! * `(ε(x*, θ) − ε_d) / ε_d = 0` (1): the criterion of the step from `x*` (velocity
//!   `L/T`, frequency `1/T` or step length `L`) is the target.
//!
//! That is 7 equations in 11 unknowns: the solutions form a 4-dimensional family of gaits.
//! On it the tuner asks for stability, `ρ(∂P/∂x) ≤ ρ_max` (the spectral radius of the step
//! map's Jacobian, its Floquet multipliers), and then the lowest cost of transport of the
//! step. The method:
//!
//! 1. **Restoration** (Gauss–Newton, minimum-norm steps): `Δz = −D (J D)⁺ r` with `J = ∂r/∂z`
//!    and `D` the scale of each unknown (1 for the state, `max(1, |θⱼ|)` for a gain), with a
//!    backtracking line search on `‖r‖`; a step that falls, walks backwards or scuffs is a
//!    failed evaluation and is halved. `∂P/∂z` and `∂(L, T)/∂z` are analytic: the
//!    variational equations of the state augmented with θ (held constant), the impact's
//!    Jacobian and the event-time term ([`standard_linearisation`]).
//! 2. **Stability**: while `ρ > ρ_max`, a step along `−N ∇ρ` (N the projector onto the null
//!    space of `J D`: the direction keeps the equations to first order), restored by 1., kept
//!    when `ρ` drops. `∇ ln ρ` by central differences of the analytic `∂P/∂x`.
//! 3. **Cost of transport**: the same projected steps along `−∇CoT`, each restored and kept
//!    only if the cost drops and `ρ ≤ ρ_max` holds; when no such step exists the stability
//!    constraint is made active (the step also orthogonal to `∇ ln ρ`), and inactive again
//!    once `ρ` is clear of its bound.
//!
//! Each phase stops on its own tolerance or budget; the result says what holds at the end
//! ([`FixedPointTune::reached`], [`FixedPointTune::stable`]) — a target out of reach of
//! stable gaits of this controller is an outcome with the nearest gait found, never an error.

use biped_dynamics::Model;
use biped_sim::params::Criterion;
use biped_sim::{ControllerParams, StandardController, Walk, WalkConfig, WalkParams, Walker};
use nalgebra::{DMatrix, DVector, Matrix6, SVector, Vector6};
use serde::Serialize;

use crate::poincare::{
    analytic_linearisation, spectral_radius, standard_linearisation, ANALYSIS_ATOL, ANALYSIS_RTOL,
};

/// Unknowns: the state (6) and the gains and α (5).
const NZ: usize = 11;
/// Equations: the fixed point (6) and the target (1).
const NR: usize = 7;

type Z = SVector<f64, NZ>;
type R = SVector<f64, NR>;

/// Settings of [`tune_fixed_point`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NewtonTuneSettings {
    /// The largest spectral radius of `∂P/∂x` accepted as stable (default 0.9).
    pub max_rho: f64,
    /// Relative tolerance of the target, `|ε − ε_d| ≤ tol·|ε_d|` (default 1e-6).
    pub target_tol: f64,
    /// Tolerance of the fixed point, `‖P(x*) − x*‖ ≤ this` (default 1e-9).
    pub fixed_point_tol: f64,
    /// Gauss–Newton iterations of one restoration (default 40).
    pub restore_iterations: usize,
    /// Projected steps of the stability phase, over every stage (default 150).
    pub rho_iterations: usize,
    /// Projected steps of the cost phase (default 25; 0: no cost phase).
    pub cot_iterations: usize,
    /// Relative step of the central differences of `∇ρ` and `∇CoT` (×10; default 1e-6).
    pub rel_step: f64,
    /// The largest projected step in scaled units (default 0.2).
    pub max_step: f64,
    /// The smallest stage of the continuation in the target, as a fraction of the way from
    /// the seed's criterion to the target (default 1/512).
    pub min_stage: f64,
}

impl Default for NewtonTuneSettings {
    fn default() -> Self {
        NewtonTuneSettings {
            max_rho: 0.9,
            target_tol: 1e-6,
            fixed_point_tol: 1e-9,
            restore_iterations: 40,
            rho_iterations: 150,
            cot_iterations: 25,
            rel_step: 1e-6,
            max_step: 0.2,
            min_stage: 1.0 / 512.0,
        }
    }
}

/// The gait at one `z`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Eval {
    /// `P(x, θ)`.
    x_plus: Vector6<f64>,
    /// Step length (m).
    length: f64,
    /// Step time (s).
    duration: f64,
    /// Positive motor work of the step (J).
    work: f64,
}

impl Eval {
    fn criterion(&self, c: Criterion) -> f64 {
        match c {
            Criterion::Velocity => self.length / self.duration,
            Criterion::Frequency => 1.0 / self.duration,
            Criterion::StepLength => self.length,
        }
    }

    fn cot(&self) -> f64 {
        self.work / self.length
    }
}

/// The result of [`tune_fixed_point`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedPointTune {
    /// The gait: `q0, q̇0` the fixed point `x*`, the controller's gains and α.
    #[serde(skip)]
    pub params: WalkParams,
    /// The criterion of the step from `x*`.
    pub achieved: f64,
    /// `(ε − ε_d) / ε_d`.
    pub relative_error: f64,
    /// `‖P(x*) − x*‖`.
    pub fixed_point_residual: f64,
    /// Spectral radius of `∂P/∂x` at `x*`.
    pub spectral_radius: f64,
    /// Whether `ρ ≤ ρ_max`.
    pub stable: bool,
    /// Whether the target and the fixed point hold to their tolerances.
    pub reached: bool,
    /// Cost of transport of the step from `x*` (J/m).
    pub cot: f64,
    /// Stages of the continuation from the seed's criterion to the target.
    pub continuation_stages: usize,
    /// Gauss–Newton iterations, over every restoration.
    pub newton_iterations: usize,
    /// Projected steps kept (stability and cost phases).
    pub projected_steps: usize,
    /// One-step walks run (step maps and linearisations).
    pub evaluations: usize,
    /// Why it stopped, in words.
    pub stop: String,
}

/// The problem: the criterion, the target, the walk.
struct Problem<M: Model> {
    criterion: Criterion,
    target: f64,
    cfg: WalkConfig,
    walker: Walker<M>,
    walk: Walk,
    evaluations: usize,
    settings: NewtonTuneSettings,
}

fn controller(z: &Z) -> StandardController {
    ControllerParams::standard([z[6], z[7], z[8], z[9], z[10]]).build()
}

fn state(z: &Z) -> Vector6<f64> {
    Vector6::from_fn(|i, _| z[i])
}

impl<M: Model> Problem<M> {
    /// One step from `z`'s state with `z`'s controller; `None` when it fails.
    fn eval(&mut self, z: &Z) -> Option<Eval> {
        if !z.iter().all(|v| v.is_finite()) {
            return None;
        }
        self.evaluations += 1;
        let mut c = controller(z);
        self.walker.run_into(&state(z), &mut c, &mut self.walk);
        let s = self.walk.steps.first()?;
        // Forwards, in positive time (NaN fails both).
        let forward = s.length > 0.0 && s.duration > 0.0;
        if !self.walk.outcome.is_completed() || !forward {
            return None;
        }
        Some(Eval {
            x_plus: Vector6::from(s.x_plus),
            length: s.length,
            duration: s.duration,
            work: s.work,
        })
    }

    fn residual(&self, z: &Z, e: &Eval) -> R {
        let g = e.x_plus - state(z);
        let mut r = R::zeros();
        r.fixed_rows_mut::<6>(0).copy_from(&g);
        r[6] = (e.criterion(self.criterion) - self.target) / self.target;
        r
    }

    /// The scale of each unknown.
    fn scale(z: &Z) -> Z {
        Z::from_fn(|i, _| if i < 6 { 1.0 } else { z[i].abs().max(1.0) })
    }

    fn step_of(&self, i: usize, z: &Z) -> f64 {
        self.settings.rel_step * z[i].abs().max(1.0)
    }

    /// `∂P/∂x` at `z` (analytic), with `∂(L, T)/∂x`.
    fn linearise(&mut self, z: &Z) -> Option<(Matrix6<f64>, nalgebra::Matrix2x6<f64>)> {
        self.evaluations += 1;
        let mut c = controller(z);
        analytic_linearisation::<M, _>(&self.cfg, &mut c, &state(z)).ok()
    }

    fn rho(&mut self, z: &Z) -> Option<f64> {
        self.linearise(z).map(|(a, _)| spectral_radius(&a))
    }

    /// `J = ∂r/∂z` at `z` (7×11), analytic: the variational equations of the state
    /// augmented with θ ([`standard_linearisation`]).
    fn jacobian(&mut self, z: &Z, e: &Eval) -> Option<DMatrix<f64>> {
        self.evaluations += 1;
        let (a, c) = standard_linearisation::<M>(&self.cfg, &controller(z), &state(z)).ok()?;
        let mut j = DMatrix::<f64>::zeros(NR, NZ);
        // ∂P/∂z − (I 0) and the criterion's row from ∂(L, T)/∂z.
        let (l, t) = (e.length, e.duration);
        for col in 0..NZ {
            for row in 0..6 {
                j[(row, col)] = a[(row, col)] - if row == col { 1.0 } else { 0.0 };
            }
            let (dl, dt) = (c[(0, col)], c[(1, col)]);
            let de = match self.criterion {
                Criterion::Velocity => (dl * t - l * dt) / (t * t),
                Criterion::Frequency => -dt / (t * t),
                Criterion::StepLength => dl,
            };
            j[(6, col)] = de / self.target;
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }

    fn converged(&self, r: &R) -> bool {
        r.fixed_rows::<6>(0).norm() <= self.settings.fixed_point_tol
            && r[6].abs() <= self.settings.target_tol
    }

    /// The merit of a residual: the fixed point's norm and the target's relative error.
    fn merit(r: &R) -> f64 {
        r.norm()
    }

    /// Gauss–Newton with minimum-norm steps from `z` onto the solutions; the point reached
    /// (converged or the best found) with its evaluation and residual.
    fn restore(&mut self, z0: &Z, iterations: &mut usize) -> Option<(Z, Eval, R)> {
        let mut z = *z0;
        let mut e = self.eval(&z)?;
        let mut r = self.residual(&z, &e);
        for _ in 0..self.settings.restore_iterations {
            if self.converged(&r) {
                break;
            }
            *iterations += 1;
            let Some(j) = self.jacobian(&z, &e) else {
                break;
            };
            let d = Self::scale(&z);
            let jd = &j * DMatrix::from_diagonal(&DVector::from_column_slice(d.as_slice()));
            let Some(step) = min_norm_step(&jd, &r) else {
                break;
            };
            let step = Z::from_fn(|i, _| d[i] * step[i]);
            let mut accepted = false;
            let mut frac = 1.0;
            while frac >= 1.0 / 1024.0 {
                let zt = z - step * frac;
                if let Some(et) = self.eval(&zt) {
                    let rt = self.residual(&zt, &et);
                    if Self::merit(&rt) < Self::merit(&r) {
                        (z, e, r) = (zt, et, rt);
                        accepted = true;
                        break;
                    }
                }
                frac *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        Some((z, e, r))
    }

    /// The null-space projection of the scaled gradient `g` (of a function of `z`) at `z`:
    /// the direction, in unscaled units, that changes the function fastest while keeping the
    /// equations to first order.
    fn projected(&mut self, z: &Z, e: &Eval, g: &Z) -> Option<Z> {
        self.projected_along(z, e, g, None)
    }

    /// [`Problem::projected`], also orthogonal to the gradient `active` of an active
    /// inequality constraint (the direction keeps it to first order too).
    fn projected_along(&mut self, z: &Z, e: &Eval, g: &Z, active: Option<&Z>) -> Option<Z> {
        let j = self.jacobian(z, e)?;
        let d = Self::scale(z);
        let dm = DMatrix::from_diagonal(&DVector::from_column_slice(d.as_slice()));
        let j = match active {
            Some(a) => {
                let mut ja = j.clone().insert_row(NR, 0.0);
                for i in 0..NZ {
                    ja[(NR, i)] = a[i];
                }
                ja
            }
            None => j,
        };
        let jd = &j * &dm;
        let gs = DVector::from_iterator(NZ, (0..NZ).map(|i| g[i] * d[i]));
        // N g = g − (JD)ᵀ ((JD)(JD)ᵀ)⁻¹ (JD) g
        let jjt = &jd * jd.transpose();
        let y = jjt.lu().solve(&(&jd * &gs))?;
        let ng = &gs - jd.transpose() * y;
        Some(Z::from_fn(|i, _| d[i] * ng[i]))
    }

    /// `∇f` at `z` by central differences.
    fn gradient(&mut self, z: &Z, f: &mut dyn FnMut(&mut Self, &Z) -> Option<f64>) -> Option<Z> {
        let mut g = Z::zeros();
        for i in 0..NZ {
            let h = self.step_of(i, z) * 10.0;
            let (mut zp, mut zm) = (*z, *z);
            zp[i] += h;
            zm[i] -= h;
            g[i] = (f(self, &zp)? - f(self, &zm)?) / (2.0 * h);
        }
        Some(g)
    }
}

/// `(JD)ᵀ ((JD)(JD)ᵀ)⁻¹ r`: the minimum-norm solution of `(JD) s = r`.
fn min_norm_step(jd: &DMatrix<f64>, r: &R) -> Option<DVector<f64>> {
    let rv = DVector::from_column_slice(r.as_slice());
    let jjt = jd * jd.transpose();
    let y = jjt.lu().solve(&rv)?;
    let s = jd.transpose() * y;
    s.iter().all(|v| v.is_finite()).then_some(s)
}

/// Tunes the standard controller for `criterion = target` at a fixed point of its step map,
/// from `start` (its `q0, q̇0` a post-impact state near the gait, its gains the seed), under
/// `cfg` (its integrator is the analysis's: dopri at [`ANALYSIS_RTOL`], [`ANALYSIS_ATOL`]
/// unless `cfg` says otherwise). `None` when the start's own step fails.
pub fn tune_fixed_point<M: Model>(
    criterion: Criterion,
    target: f64,
    start: &WalkParams,
    cfg: WalkConfig,
    settings: &NewtonTuneSettings,
) -> Option<FixedPointTune> {
    let cfg = WalkConfig {
        steps: 1,
        output_period: None,
        ..cfg
    };
    let walker = Walker::<M>::new(cfg).ok()?;
    let mut p = Problem::<M> {
        criterion,
        target,
        cfg,
        walk: Walk::with_capacity(&cfg),
        walker,
        evaluations: 0,
        settings: *settings,
    };
    let g = start.controller.standard_gains().to_table();
    let z0 = Z::from_column_slice(&[
        start.q0[0],
        start.q0[1],
        start.q0[2],
        start.dq0[0],
        start.dq0[1],
        start.dq0[2],
        g[0],
        g[1],
        g[2],
        g[3],
        g[4],
    ]);
    let mut newton = 0;
    let mut kept = 0;
    // 1. Restoration at the seed's own criterion: the fixed point nearest the seed.
    let e0 = p.eval(&z0)?;
    let (from, to) = (e0.criterion(criterion), target);
    p.target = from;
    let (mut z, mut e, mut r) = p.restore(&z0, &mut newton)?;
    let mut stop = String::from("the equations hold");
    let mut rho = p.rho(&z).unwrap_or(f64::INFINITY);
    let mut stages = 0;
    if !p.converged(&r) {
        stop = "Gauss–Newton found no fixed point near the seed".into();
    } else {
        // 2. Stability there, then the target by continuation (the stage halved when
        // Gauss–Newton does not converge), stabilised again at every stage.
        let mut budget = settings.rho_iterations;
        let stabilise = |p: &mut Problem<M>,
                         st: &mut (Z, Eval, R, f64),
                         newton: &mut usize,
                         kept: &mut usize,
                         budget: &mut usize| {
            // A margin below ρ_max, so that the next stage's rise does not cross it.
            while st.3 > 0.95 * settings.max_rho && *budget > 0 {
                *budget -= 1;
                let rho = st.3;
                let Some(grad) = p.gradient(&st.0, &mut |p, z| p.rho(z).map(f64::ln)) else {
                    return;
                };
                let Some(dir) = p.projected(&st.0, &st.1, &grad) else {
                    return;
                };
                let Some(next) = line_search(p, &st.0, &dir, newton, |_, r, _| r < rho) else {
                    return;
                };
                *st = next;
                *kept += 1;
            }
        };
        let mut st = (z, e, r, rho);
        stabilise(&mut p, &mut st, &mut newton, &mut kept, &mut budget);
        let (mut lambda, mut dl) = (0.0_f64, 1.0_f64);
        while lambda < 1.0 {
            let next = (lambda + dl).min(1.0);
            p.target = from + next * (to - from);
            let restored = p.restore(&st.0, &mut newton);
            match restored {
                Some((zn, en, rn)) if p.converged(&rn) => {
                    let rhon = p.rho(&zn).unwrap_or(f64::INFINITY);
                    st = (zn, en, rn, rhon);
                    lambda = next;
                    stages += 1;
                    dl *= 1.5;
                    stabilise(&mut p, &mut st, &mut newton, &mut kept, &mut budget);
                }
                _ => {
                    dl *= 0.5;
                    if dl < settings.min_stage {
                        p.target = from + lambda * (to - from);
                        stop = format!(
                            "the family of fixed points ends (or turns back) at {} = {:.6} on \
                             the way from the seed's {from:.6} to {to}",
                            criterion_name(criterion),
                            st.1.criterion(criterion)
                        );
                        break;
                    }
                }
            }
        }
        (z, e, rho) = (st.0, st.1, st.3);
        if p.converged(&st.2) && rho > settings.max_rho {
            stop = format!(
                "no stable gait found: ρ = {rho:.4} > {} after the stability steps",
                settings.max_rho
            );
        }
    }
    p.target = to;
    r = p.residual(&z, &e);
    // 3. Cost of transport, keeping ρ ≤ ρ_max.
    if p.converged(&r) && rho <= settings.max_rho {
        stop = "the cost of transport's steps reached their budget".into();
        // The stability constraint is made active (the steps keep ρ to first order) when a
        // step along the family alone would break it.
        let mut active = false;
        let mut grad = None;
        let mut n = 0;
        while n < settings.cot_iterations {
            n += 1;
            let cot = e.cot();
            if grad.is_none() {
                grad = p.gradient(&z, &mut |p, z| p.eval(z).map(|e| e.cot()));
            }
            let Some(g) = grad else {
                stop = "∇CoT failed (a step of the differences failed)".into();
                break;
            };
            let rho_grad = if active {
                p.gradient(&z, &mut |p, z| p.rho(z).map(f64::ln))
            } else {
                None
            };
            if active && rho_grad.is_none() {
                stop = "∇ρ failed (a step of the differences failed)".into();
                break;
            }
            let Some(dir) = p.projected_along(&z, &e, &g, rho_grad.as_ref()) else {
                break;
            };
            let max_rho = settings.max_rho;
            let Some((zn, en, rn, rhon)) =
                line_search(&mut p, &z, &dir, &mut newton, |en, rho_new, _| {
                    en.cot() < cot * (1.0 - 1e-6) && rho_new <= max_rho
                })
            else {
                if !active {
                    active = true;
                    continue;
                }
                stop = "no step along the stable family lowers the cost of transport".into();
                break;
            };
            (z, e, r, rho) = (zn, en, rn, rhon);
            kept += 1;
            grad = None;
            active = rho > 0.95 * max_rho;
        }
    }
    let reached = p.converged(&r);
    let params = WalkParams::new(
        [z[0], z[1], z[2]],
        [z[3], z[4], z[5]],
        ControllerParams::standard([z[6], z[7], z[8], z[9], z[10]]),
    );
    Some(FixedPointTune {
        params,
        achieved: e.criterion(criterion),
        relative_error: r[6],
        fixed_point_residual: r.fixed_rows::<6>(0).norm(),
        spectral_radius: rho,
        stable: rho <= settings.max_rho,
        reached,
        cot: e.cot(),
        continuation_stages: stages,
        newton_iterations: newton,
        projected_steps: kept,
        evaluations: p.evaluations,
        stop,
    })
}

fn criterion_name(c: Criterion) -> &'static str {
    match c {
        Criterion::Velocity => "velocity",
        Criterion::Frequency => "frequency",
        Criterion::StepLength => "step length",
    }
}

/// A step from `z` along `−dir`, scaled so that its largest scaled entry is at most
/// `max_step`, restored onto the equations and kept when `accept(eval, ρ, z)` holds; halved
/// down to 1/64 of that.
fn line_search<M: Model>(
    p: &mut Problem<M>,
    z: &Z,
    dir: &Z,
    newton: &mut usize,
    accept: impl Fn(&Eval, f64, &Z) -> bool,
) -> Option<(Z, Eval, R, f64)> {
    let d = Problem::<M>::scale(z);
    let size = (0..NZ).map(|i| (dir[i] / d[i]).abs()).fold(0.0, f64::max);
    if !(size > 0.0 && size.is_finite()) {
        return None;
    }
    let mut s = p.settings.max_step / size;
    for _ in 0..7 {
        let zt = z - dir * s;
        if let Some((zr, er, rr)) = p.restore(&zt, newton) {
            if p.converged(&rr) {
                if let Some(rho) = p.rho(&zr) {
                    if accept(&er, rho, &zr) {
                        return Some((zr, er, rr, rho));
                    }
                }
            }
        }
        s *= 0.5;
    }
    None
}

/// The walk configuration of the analysis: dopri at the analysis tolerances.
pub fn analysis_config(hip_force: f64) -> WalkConfig {
    WalkConfig {
        integrator: biped_sim::Integrator::Dopri {
            rtol: ANALYSIS_RTOL,
            atol: ANALYSIS_ATOL,
        },
        hip_force,
        ..WalkConfig::default()
    }
}

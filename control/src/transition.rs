//! Entering a gait from a state off its orbit, with the hip force known: the feasibility
//! study of how a force that acts at full strength from t = 0 can be walked into.
//!
//! The problem is the hybrid horizon of [`crate::mpc`] over two steps, solved offline to
//! convergence: a first step with the report's costs (§3.3) and its own torso angle `α₁`,
//! step length and duration `T₁` from the start state, an impact node (eqs 19–28) with the
//! periodicity term towards the target gait's `x0`, the target gait's whole step and impact,
//! and its value function at the end. Every running node also charges a swing-foot
//! clearance penalty `w·min(0, z_swf − z_min)²`, so that the foot stays above the ground
//! until the last nodes of each step: the report's running cost alone lets a plan dip the
//! foot through the ground, which the hybrid simulator takes as an early touchdown.
//!
//! Each candidate `(α₁, step, T₁)` of a grid is solved, then walked on the hybrid simulator
//! under the same force: the plan's first step with its feedback gains (read by time), then,
//! from the first impact, the target gait's iLQR controller or its tracking MPC.

use biped_dynamics::dynamics::swing_foot;
use biped_dynamics::{DefaultModel, Model, Trig};
use biped_sim::control::Controller;
use biped_sim::limits;
use biped_sim::{Integrator, Outcome, WalkConfig, WalkError, Walker};
use box_fddp::action::{RunningData, RunningModel};
use box_fddp::fddp::{BoxFddp, SolveSummary};
use box_fddp::problem::ShootingProblem;
use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;
use serde::Serialize;

use crate::estimator::FILTERED_PLANT_DT;
use crate::mpc::{CyclePlan, ImpactNode, MpcController, MpcError, MpcNode, ValueTerminal};
use crate::ocp::{
    ocp_settings, running_models, BipedOcp, BipedTerminal, Control, DynamicsCache, Gain, OcpError,
    OcpParams, State, NU, NX,
};
use crate::schedule::band_holds;
use crate::schedule::library::{mpc_settings, GaitSpec, Library};
use crate::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan};

/// A node of the transition problem: a node of the hybrid horizon plus the clearance penalty
/// `weight·min(0, z_swf − z_min)²` (a Gauss–Newton term; `weight = 0` switches it off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearanceNode<M: Model = DefaultModel> {
    /// The node.
    pub node: MpcNode<M>,
    /// Lowest swing-foot height charged nothing (m).
    pub z_min: f64,
    /// Weight of the penalty (not ×dt).
    pub weight: f64,
}

impl<M: Model> ClearanceNode<M> {
    /// The penalty's residual `min(0, z_swf − z_min)` and `∂z_swf/∂q` at `x`.
    #[inline]
    fn residual(&self, x: &State) -> (f64, Vector3<f64>) {
        let tr = Trig::new(&Vector3::new(x[0], x[1], x[2]));
        let z = M::swing_foot(&tr)[1];
        let j = M::swing_foot_jacobian(&tr).row(1).transpose();
        ((z - self.z_min).min(0.0), j)
    }
}

impl<M: Model> RunningModel<NX, NU> for ClearanceNode<M> {
    type Extra = DynamicsCache;

    fn create_extra(&self) -> DynamicsCache {
        DynamicsCache::empty()
    }

    #[inline]
    fn calc(&self, d: &mut RunningData<NX, NU, DynamicsCache>, x: &State, u: &Control) {
        self.node.calc(d, x, u);
        if self.weight > 0.0 {
            let (r, _) = self.residual(x);
            d.cost += self.weight * r * r;
        }
    }

    #[inline]
    fn calc_diff(&self, d: &mut RunningData<NX, NU, DynamicsCache>, x: &State, u: &Control) {
        self.node.calc_diff(d, x, u);
        if self.weight > 0.0 {
            let (r, j) = self.residual(x);
            if r < 0.0 {
                let g = 2.0 * self.weight;
                for a in 0..3 {
                    d.lx[a] += g * r * j[a];
                    for b in 0..3 {
                        d.lxx[(a, b)] += g * j[a] * j[b];
                    }
                }
            }
        }
    }

    fn u_lb(&self) -> Control {
        self.node.u_lb()
    }

    fn u_ub(&self) -> Control {
        self.node.u_ub()
    }

    fn has_control_limits(&self) -> bool {
        self.node.has_control_limits()
    }

    fn cost_is_nonnegative(&self) -> bool {
        // The impact node's periodicity term has either sign.
        false
    }
}

/// The settings of a transition search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransitionSettings {
    /// Candidate torso angles `α₁` of the first step (rad).
    pub alphas: Vec<f64>,
    /// Candidate step lengths of the first step (m).
    pub step_lengths: Vec<f64>,
    /// Candidate durations `T₁` of the first step (s).
    pub horizons: Vec<f64>,
    /// The clearance height `z_min` (m; the ground event is at −0.01).
    pub z_min: f64,
    /// The clearance penalty's weight.
    pub weight: f64,
    /// Nodes at the end of each step without the penalty (where the foot comes down), ≥ 1.
    pub landing_nodes: usize,
    /// Solver iterations per candidate.
    pub max_iter: usize,
    /// Steps of the closed-loop check.
    pub walk_steps: usize,
}

impl Default for TransitionSettings {
    fn default() -> Self {
        Self {
            alphas: vec![0.2, 0.4, 0.6, 0.8, 1.0],
            step_lengths: vec![0.1, 0.15, 0.2, 0.25, 0.3],
            horizons: vec![0.25, 0.3, 0.35, 0.4, 0.45, 0.5],
            z_min: -0.008,
            weight: 1e7,
            landing_nodes: 30,
            max_iter: 400,
            walk_steps: 30,
        }
    }
}

/// One candidate first step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// Torso angle `α₁` (rad).
    pub alpha: f64,
    /// Step length (m).
    pub step: f64,
    /// Duration `T₁` (s).
    pub horizon: f64,
}

/// A solved transition: the two-step trajectory and its feedback gains.
#[derive(Clone, Debug)]
pub struct TransitionPlan {
    /// The first step's running nodes `N₁`.
    pub n1: usize,
    /// States `x_0 … x_H` (the first impact node is `N₁`, its post-impact state `N₁ + 1`).
    pub xs: Vec<State>,
    /// Controls.
    pub us: Vec<Control>,
    /// Crocoddyl's gains, `u = u* − K (x − x*)`.
    pub gains: Vec<Gain>,
    /// The solver's summary.
    pub summary: SolveSummary,
}

/// What a candidate gave.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransitionResult {
    /// The candidate.
    #[serde(flatten)]
    pub candidate: Candidate,
    /// Solver iterations.
    pub iterations: usize,
    /// Cost of the solution.
    pub cost: f64,
    /// Whether the solution is dynamically feasible (no gaps).
    pub feasible: bool,
    /// The plan's lowest swing foot in its first step before the landing nodes (m).
    pub z_lowest: f64,
    /// The plan's swing foot `(x, z)` at its first impact node (m).
    pub landing: [f64; 2],
    /// The plan's touchdown in its first step: the time (s) and the swing foot's `x` (m) where
    /// the foot first crosses the ground event downwards (`None`: it does not).
    pub touchdown: Option<[f64; 2]>,
    /// The plan keeps the foot clear (`z_lowest ≥ z_min − 0.5 mm`) and touches down within
    /// the landing nodes, ahead of the stance foot.
    pub plan_walks: bool,
    /// Steps walked by the closed loop on the simulator.
    pub steps_walked: usize,
    /// How that walk ended.
    pub outcome: Outcome,
    /// The closed loop's state just after its first impact, where a next transition would
    /// start (`None`: no impact).
    pub x_plus: Option<[f64; 6]>,
    /// The numbers of the solution that are not finite (`cost`, `z_lowest`, `landing`), if
    /// any: the JSON gives them as null, and such a candidate ranks after every finite one
    /// of as many steps.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_finite: Vec<&'static str>,
}

/// Solves candidate `c` from `start` under `force` into the gait `target`.
pub fn plan<M: Model>(
    start: &State,
    force: f64,
    target: &CyclePlan<M>,
    c: &Candidate,
    s: &TransitionSettings,
) -> Result<TransitionPlan, OcpError> {
    let q = Vector3::new(start[0], start[1], start[2]);
    let dq = Vector3::new(start[3], start[4], start[5]);
    let p1 = OcpParams {
        hip_force: force,
        ..OcpParams::new(q, dq, c.alpha, c.step, c.horizon)
    };
    p1.validate()?;
    let first = running_models::<M>(&p1);
    let (n1, n2) = (first.len(), target.nodes());
    let penalised = |k: usize, n: usize| {
        if k + s.landing_nodes < n {
            s.weight
        } else {
            0.0
        }
    };
    let mut nodes: Vec<ClearanceNode<M>> = Vec::with_capacity(n1 + n2 + 2);
    nodes.extend(first.iter().enumerate().map(|(k, m)| ClearanceNode {
        node: MpcNode::Run(*m),
        z_min: s.z_min,
        weight: penalised(k, n1),
    }));
    let last = first[n1 - 1];
    nodes.push(ClearanceNode {
        node: MpcNode::Impact(ImpactNode {
            step_cost: BipedTerminal::from_params(&p1),
            next_x: target.state(0),
            next_vx: target.value(0).vx,
            w_control: last.dt * last.w_control,
            u_max: last.u_max,
        }),
        z_min: s.z_min,
        weight: 0.0,
    });
    nodes.extend((0..=n2).map(|p| ClearanceNode {
        node: target.node(p),
        z_min: s.z_min,
        weight: if p < n2 { penalised(p, n2) } else { 0.0 },
    }));
    let h = nodes.len();
    let terminal: ValueTerminal = target.value(0);
    let mut settings = ocp_settings();
    settings.max_iter = s.max_iter;
    settings.record_iterations = false;
    let mut solver =
        BoxFddp::with_settings(ShootingProblem::new(*start, nodes, terminal), settings);
    // Guess: the start held over the first step, then the target gait's plan (infeasible).
    let mut xs = vec![*start; n1 + 1];
    let mut us = vec![Control::zeros(); n1 + 1];
    xs.extend((0..=n2).map(|p| target.state(p)));
    xs.push(target.state(0));
    us.extend((0..=n2).map(|p| target.control(p)));
    debug_assert_eq!((xs.len(), us.len()), (h + 1, h));
    let summary = solver.solve(&xs, &us, false);
    Ok(TransitionPlan {
        n1,
        xs: solver.xs().to_vec(),
        us: solver.us().to_vec(),
        gains: solver.feedback_gains().to_vec(),
        summary,
    })
}

/// Plays a transition's first step (its controls and gains, read by time, the last node's
/// law held past `T₁`), then the target gait's controller from the first impact on.
pub struct TransitionController<C> {
    plan: TransitionPlan,
    dt: f64,
    u_max: f64,
    /// The target gait's controller.
    pub next: C,
}

impl<C> TransitionController<C> {
    /// `plan` (nodes `dt` apart, torques within `±u_max`), then `next`.
    pub fn new(plan: TransitionPlan, dt: f64, u_max: f64, next: C) -> Self {
        Self {
            plan,
            dt,
            u_max,
            next,
        }
    }
}

impl<C: Controller> Controller for TransitionController<C> {
    fn reset(&mut self, step: usize, x0: &State) {
        self.next.reset(step, x0)
    }

    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        if step > 0 {
            return self.next.control(t, x, step);
        }
        let k = ((t / self.dt).max(0.0) as usize).min(self.plan.n1 - 1);
        let p = &self.plan;
        let u = p.us[k] - p.gains[k] * (x - p.xs[k]);
        let m = self.u_max;
        Vector2::new(u[0].clamp(-m, m), u[1].clamp(-m, m))
    }

    fn on_impact(&mut self, step: usize, x_plus: &State) {
        self.next.on_impact(step, x_plus)
    }

    /// The plan's first step is a continuous feedback law; then the gait's controller's.
    fn period(&self, step: usize) -> Option<f64> {
        (step > 0).then(|| self.next.period(step)).flatten()
    }
}

/// Every candidate of the settings' grid, in the order α, step length, duration.
pub fn candidates(s: &TransitionSettings) -> Vec<Candidate> {
    let mut v = Vec::new();
    for &alpha in &s.alphas {
        for &step in &s.step_lengths {
            for &horizon in &s.horizons {
                v.push(Candidate {
                    alpha,
                    step,
                    horizon,
                });
            }
        }
    }
    v
}

/// What plays the target gait from the first impact on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FollowUp {
    /// The iLQR controller with this impact policy, on the default (adaptive) integrator.
    Ilqr(ImpactPolicy),
    /// The schedule's tracking MPC ([`mpc_settings`]), on the plant that makes it a
    /// zero-order hold at 1 kHz (semi-implicit Euler at [`FILTERED_PLANT_DT`], as
    /// `schedule-walk`'s).
    Mpc,
}

impl FollowUp {
    /// `ilqr` or `mpc`.
    pub fn name(self) -> &'static str {
        match self {
            FollowUp::Ilqr(_) => "ilqr",
            FollowUp::Mpc => "mpc",
        }
    }
}

/// Solves and walks every candidate (in parallel): from `start` under the constant `force`,
/// into `target` (planned under its own `hip_force`, played from the first impact by
/// `then`). `done` is called after each candidate.
pub fn search<M: Model>(
    start: &State,
    force: f64,
    target: &IlqrParams,
    then: FollowUp,
    s: &TransitionSettings,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<TransitionResult>, SearchError> {
    let mut ocp = BipedOcp::<M>::new(target.ocp()).map_err(SearchError::Ocp)?;
    ocp.solve();
    let gait = CyclePlan::from_ocp(&ocp);
    let mut cfg = WalkConfig {
        steps: s.walk_steps,
        hip_force: force,
        ..WalkConfig::default()
    };
    if then == FollowUp::Mpc {
        cfg.integrator = Integrator::SemiImplicit {
            dt: FILTERED_PLANT_DT,
        };
    }
    let ground = cfg.ground;
    let walker = Walker::<M>::new(cfg).map_err(SearchError::Walk)?;
    let u_max = target.ocp().u_max;
    candidates(s)
        .par_iter()
        .map(|c| {
            let p = plan(start, force, &gait, c, s).map_err(SearchError::Ocp)?;
            let feet: Vec<Vector2<f64>> = p.xs[..=p.n1]
                .iter()
                .map(|x| swing_foot::<M>(&x.fixed_rows::<3>(0).into()))
                .collect();
            let landing = feet[p.n1];
            let window = p.n1.saturating_sub(s.landing_nodes).max(2);
            let z_lowest = feet[1..window]
                .iter()
                .map(|f| f[1])
                .fold(f64::INFINITY, f64::min);
            let crossing =
                (1..=p.n1).find(|&k| feet[k][1] <= ground && feet[k][1] < feet[k - 1][1]);
            let touchdown = crossing.map(|k| [k as f64 * gait.dt(), feet[k][0]]);
            let summary = p.summary;
            let plan_walks = z_lowest >= s.z_min - 5e-4
                && crossing.is_some_and(|k| k >= window && feet[k][0] > 0.0);
            let next: Box<dyn Controller + Send> = match then {
                FollowUp::Ilqr(policy) => {
                    Box::new(IlqrController::<M>::new(target, policy).map_err(SearchError::Ocp)?)
                }
                FollowUp::Mpc => Box::new(
                    MpcController::<M>::new(target, mpc_settings()).map_err(SearchError::Mpc)?,
                ),
            };
            // The gait's controller sees its own x0 at the start (no re-plan from `start`).
            let next = KeptPlan {
                inner: next,
                x0: target.x0(),
            };
            let mut ctrl = TransitionController::new(p, gait.dt(), u_max, next);
            let walk = walker.run(start, &mut ctrl);
            done();
            let not_finite = [
                ("cost", summary.cost.is_finite()),
                ("z_lowest", z_lowest.is_finite()),
                ("landing", landing.iter().all(|v| v.is_finite())),
            ]
            .into_iter()
            .filter(|(_, finite)| !finite)
            .map(|(name, _)| name)
            .collect();
            Ok(TransitionResult {
                candidate: *c,
                iterations: summary.iterations,
                cost: summary.cost,
                feasible: summary.is_feasible,
                z_lowest,
                landing: [landing[0], landing[1]],
                plan_walks,
                touchdown,
                steps_walked: walk.steps.len(),
                outcome: walk.outcome,
                x_plus: walk.steps.first().map(|r| r.x_plus),
                not_finite,
            })
        })
        .collect()
}

/// Most candidates a grid may hold.
pub const MAX_CANDIDATES: usize = 10_000;

/// Why a search could not run.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The gait's or a candidate's problem.
    #[error("{0}")]
    Ocp(OcpError),
    /// The walk's configuration.
    #[error("{0}")]
    Walk(WalkError),
    /// The gait's tracking MPC.
    #[error("{0}")]
    Mpc(MpcError),
}

/// A setting of the search, as [`TransitionError`] names it (each front end names it its own
/// way: a flag, a keyword).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransitionField {
    /// The first step's torso angles α₁ ([`TransitionSettings::alphas`]).
    Alpha,
    /// Its step lengths ([`TransitionSettings::step_lengths`]).
    StepLength,
    /// Its horizons T₁ ([`TransitionSettings::horizons`]).
    Horizon,
    /// The three lists together: the grid.
    Grid,
    /// The clearance height ([`TransitionSettings::z_min`]).
    Clearance,
    /// The clearance penalty's weight ([`TransitionSettings::weight`]).
    ClearanceWeight,
    /// The constant hip force.
    HipForce,
    /// The target gait's name.
    Gait,
}

/// The ranges the settings' values must lie in: `(field, lowest, highest, unit)`.
pub const RANGES: [(TransitionField, f64, f64, &str); 3] = {
    use biped_sim::limits::{
        FIRST_STEP_ALPHA as A, FIRST_STEP_HORIZON as T, FIRST_STEP_LENGTH as L,
    };
    [
        (TransitionField::Alpha, A.min, A.max, A.unit),
        (TransitionField::StepLength, L.min, L.max, L.unit),
        (TransitionField::Horizon, T.min, T.max, T.unit),
    ]
};

/// Settings, a force or a gait the search cannot take; [`TransitionError::field`] is the
/// setting at fault (the text does not name it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransitionError {
    /// An empty list.
    #[error("needs at least one value")]
    Empty {
        /// The list.
        field: TransitionField,
    },
    /// A value of a list outside its range ([`RANGES`]).
    #[error("{value} is outside [{lo}, {hi}] {unit}", value = biped_sim::limits::number(*value))]
    OutOfRange {
        /// The list.
        field: TransitionField,
        /// The value.
        value: f64,
        /// Lowest allowed.
        lo: f64,
        /// Highest allowed.
        hi: f64,
        /// Unit.
        unit: &'static str,
    },
    /// More than [`MAX_CANDIDATES`] candidates.
    #[error("{0} candidates, at most {max}", max = MAX_CANDIDATES)]
    TooManyCandidates(usize),
    /// A clearance outside its range ([`limits::CLEARANCE`]): the rule and the value.
    #[error("{0}")]
    Clearance(String),
    /// A clearance weight outside its range ([`limits::CLEARANCE_WEIGHT`]).
    #[error("{0}")]
    ClearanceWeight(String),
    /// A hip force outside its range ([`limits::HIP_FORCE`]).
    #[error("{0}")]
    HipForce(String),
    /// A gait name the library does not hold.
    #[error("`{name}` is not a gait of the library `{library}` ({gaits})", gaits = gaits.join(", "))]
    UnknownGait {
        /// The name given.
        name: String,
        /// The library's label.
        library: String,
        /// Its gaits' names.
        gaits: Vec<String>,
    },
    /// No gait's band holds the force.
    #[error("no gait of the library `{library}` has {force} N in its band")]
    NoBand {
        /// The library's label.
        library: String,
        /// The force (N).
        force: f64,
    },
}

impl TransitionError {
    /// The setting at fault.
    pub fn field(&self) -> TransitionField {
        match self {
            TransitionError::Empty { field } | TransitionError::OutOfRange { field, .. } => *field,
            TransitionError::TooManyCandidates(_) => TransitionField::Grid,
            TransitionError::Clearance(_) => TransitionField::Clearance,
            TransitionError::ClearanceWeight(_) => TransitionField::ClearanceWeight,
            TransitionError::HipForce(_) | TransitionError::NoBand { .. } => {
                TransitionField::HipForce
            }
            TransitionError::UnknownGait { .. } => TransitionField::Gait,
        }
    }
}

impl TransitionSettings {
    /// Checks every value; the error names the setting and what is wrong.
    pub fn check(&self) -> Result<(), TransitionError> {
        let lists = [&self.alphas, &self.step_lengths, &self.horizons];
        for ((field, lo, hi, unit), values) in RANGES.iter().zip(lists) {
            if values.is_empty() {
                return Err(TransitionError::Empty { field: *field });
            }
            if let Some(v) = values
                .iter()
                .find(|v| !(v.is_finite() && (*lo..=*hi).contains(*v)))
            {
                return Err(TransitionError::OutOfRange {
                    field: *field,
                    value: *v,
                    lo: *lo,
                    hi: *hi,
                    unit,
                });
            }
        }
        let n = self.grid_size();
        if n > MAX_CANDIDATES {
            return Err(TransitionError::TooManyCandidates(n));
        }
        if let Err(e) = limits::CLEARANCE.check(self.z_min) {
            return Err(TransitionError::Clearance(e));
        }
        if let Err(e) = limits::CLEARANCE_WEIGHT.check(self.weight) {
            return Err(TransitionError::ClearanceWeight(e));
        }
        Ok(())
    }

    /// The number of candidates of the grid.
    pub fn grid_size(&self) -> usize {
        self.alphas.len() * self.step_lengths.len() * self.horizons.len()
    }
}

/// The hip force's check: finite and within [`limits::HIP_FORCE`] (±10 kN).
pub fn check_force(force: f64) -> Result<(), TransitionError> {
    limits::HIP_FORCE
        .check(force)
        .map(|_| ())
        .map_err(TransitionError::HipForce)
}

/// The target gait of `library`: the one named `name`, else the one whose band holds `force`
/// (the schedule's gait for it).
pub fn target_gait<'a>(
    library: &'a Library,
    name: Option<&str>,
    force: f64,
) -> Result<&'a GaitSpec, TransitionError> {
    if let Some(name) = name {
        return library
            .gaits
            .iter()
            .find(|g| g.name == name)
            .ok_or_else(|| TransitionError::UnknownGait {
                name: name.to_string(),
                library: library.label.clone(),
                gaits: library.gaits.iter().map(|g| g.name.clone()).collect(),
            });
    }
    library
        .gaits
        .iter()
        .find(|g| band_holds(g.band, force))
        .ok_or_else(|| TransitionError::NoBand {
            library: library.label.clone(),
            force,
        })
}

/// A search's results with their counts, as `biped transition --json` prints them.
#[derive(Clone, Debug, Serialize)]
pub struct TransitionReport {
    /// The constant hip force (N).
    pub hip_force: f64,
    /// The start state.
    pub start: [f64; 6],
    /// The target gait's name.
    pub gait: String,
    /// The force its plan is made under (N).
    pub gait_plan_force: f64,
    /// Its impact policy in the library.
    pub impact: &'static str,
    /// What plays it after the first impact (`ilqr`, `mpc`).
    pub then: &'static str,
    /// The search's settings.
    pub settings: TransitionSettings,
    /// Candidates solved.
    pub candidates: usize,
    /// Solutions without gaps.
    pub feasible: usize,
    /// Plans that step ([`TransitionResult::plan_walks`]).
    pub plans_walk: usize,
    /// Walks that completed every step.
    pub walked: usize,
    /// The most steps a walk completed.
    pub best_steps_walked: usize,
    /// The best candidate: most steps walked, then a plan that steps, then the lowest cost.
    pub best: Option<TransitionResult>,
    /// Every candidate, in the grid's order.
    pub results: Vec<TransitionResult>,
}

impl TransitionReport {
    /// The report of `results` of a search from `start` under `force` into `gait`.
    pub fn new(
        gait: &GaitSpec,
        then: FollowUp,
        force: f64,
        start: &State,
        settings: &TransitionSettings,
        results: Vec<TransitionResult>,
    ) -> Self {
        let best = results.iter().min_by(|a, b| Self::rank(a, b)).cloned();
        Self {
            hip_force: force,
            start: (*start).into(),
            gait: gait.name.clone(),
            gait_plan_force: gait.params.hip_force,
            impact: gait.impact.name(),
            then: then.name(),
            settings: settings.clone(),
            candidates: results.len(),
            feasible: results.iter().filter(|r| r.feasible).count(),
            plans_walk: results.iter().filter(|r| r.plan_walks).count(),
            walked: results
                .iter()
                .filter(|r| r.steps_walked == settings.walk_steps)
                .count(),
            best_steps_walked: best.as_ref().map_or(0, |r| r.steps_walked),
            best,
            results,
        }
    }

    /// The order of the candidates, best first: most steps walked, then a plan that steps,
    /// then a solution of finite numbers, then the lowest cost.
    pub fn rank(a: &TransitionResult, b: &TransitionResult) -> std::cmp::Ordering {
        b.steps_walked
            .cmp(&a.steps_walked)
            .then(b.plan_walks.cmp(&a.plan_walks))
            .then(b.not_finite.is_empty().cmp(&a.not_finite.is_empty()))
            .then(a.cost.total_cmp(&b.cost))
    }

    /// The candidates, best first.
    pub fn ranked(&self) -> Vec<&TransitionResult> {
        let mut v: Vec<&TransitionResult> = self.results.iter().collect();
        v.sort_by(|a, b| Self::rank(a, b));
        v
    }
}

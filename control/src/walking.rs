//! The report's iLQR walking controller (§3.2–3.4): the one-step optimal plan of
//! [`BipedOcp`] played on the hybrid simulator with its feedback, eq 40
//! `u = u*_t + K_t (x − x*_t)`, saturated at ±u_max.
//!
//! The plan covers one step, from just after an impact (`x0`) to the predicted next impact at
//! `T`. The simulator's ground event decides when the step really ends; every step replays
//! the plan from node 0, read as [`PlanInterpolation`] says:
//!
//! * [`PlanInterpolation::Phase`] (the default): the node is where the plan's stance-leg angle
//!   `q1*` equals the measured `q1`, interpolated between nodes, so a step that runs ahead of
//!   or behind the plan stays in step with it;
//! * [`PlanInterpolation::Linear`]: by the time since the step started, interpolated between
//!   the `dt` nodes; [`PlanInterpolation::Zoh`]: node `k = ⌊t/dt⌋` held over
//!   `[k·dt, (k+1)·dt)`, as the discrete problem holds `u_k` (zero-order hold);
//! * a **late** impact (`t ≥ T`) keeps the last node's law ([`ImpactPolicy`] decides only what
//!   happens *at* an impact); an **early** one simply starts the next step at node 0;
//! * [`ImpactPolicy::Periodic`] (the default) replays the same plan every step with the
//!   orbit-stabilising gains of [`crate::periodic`]; [`ImpactPolicy::Hold`] with the plan's own
//!   gains (the report's controller: the limit-cycle search of [`crate::limit_cycle`] makes
//!   `x0` a fixed point of step + impact);
//!   [`ImpactPolicy::Replan`] re-solves the problem from each post-impact state, warm-started
//!   from the previous plan.
//!
//! Parameters `Φ = (q0, q̇0, α, x*_swf,T, T)` are an [`IlqrParams`], read from and written to
//! TOML files (`biped ilqr-walk --params`, `biped ilqr-tune --save`).

use std::borrow::Cow;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

use biped_dynamics::{DefaultModel, Model};
use biped_sim::control::{Controller, State as SimState};
use biped_sim::limits;
use biped_sim::params::{self, ParamsError};
use nalgebra::{Matrix2x6, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::limits::{MAX_HORIZON, MIN_HORIZON};
use crate::ocp::{
    find_report_row, BipedOcp, Control, CostWeights, Gain, OcpError, OcpParams, OcpReport, State,
    TerminalPull,
};
use crate::periodic::{periodic_gains, PeriodicError, PeriodicGains, PeriodicWeights};

/// What the controller does at an impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImpactPolicy {
    /// Keep the plan and its gains: every step replays them from node 0 (the report's
    /// controller).
    Hold,
    /// Re-solve the optimal-control problem from the post-impact state (warm start).
    Replan,
    /// Keep the plan, with the orbit-stabilising gains of the periodic Riccati recursion
    /// closed through the impact ([`crate::periodic`]) instead of the finite-horizon ones.
    /// The default.
    #[default]
    Periodic,
}

impl ImpactPolicy {
    /// Names as on the command line.
    pub const NAMES: [&'static str; 3] = ["periodic", "hold", "replan"];

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            ImpactPolicy::Hold => "hold",
            ImpactPolicy::Replan => "replan",
            ImpactPolicy::Periodic => "periodic",
        }
    }
}

/// A name that is none of an enumeration's: `` `name` is not KIND (EXPECTED) ``.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{name}` is not {kind} ({expected})")]
pub struct ParseNameError {
    /// What was expected, with its article (`an impact policy`).
    pub kind: &'static str,
    /// The name given.
    pub name: String,
    /// The names allowed, comma-separated.
    pub expected: &'static str,
}

impl FromStr for ImpactPolicy {
    type Err = ParseNameError;
    fn from_str(s: &str) -> Result<Self, ParseNameError> {
        match s {
            "hold" => Ok(ImpactPolicy::Hold),
            "replan" => Ok(ImpactPolicy::Replan),
            "periodic" => Ok(ImpactPolicy::Periodic),
            _ => Err(ParseNameError {
                kind: "an impact policy",
                name: s.to_string(),
                expected: "periodic, hold, replan",
            }),
        }
    }
}

impl fmt::Display for ImpactPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Limit cycles found by `biped ilqr-tune` (name, file under `presets/`, text): from
/// Table 2's vel-0.877 row with a velocity target (0.880 m/s, step-map spectral radius 1.07:
/// walks from its own state, not robust), and from freq-1.7 with the stability term
/// (0.632 m/s, spectral radius 0.09).
pub const CYCLE_PRESETS: [(&str, &str, &str); 2] = [
    (
        "vel-0.877-cycle",
        "presets/ilqr-vel-0.877-cycle.toml",
        include_str!("../../presets/ilqr-vel-0.877-cycle.toml"),
    ),
    (
        "freq-1.7-cycle",
        "presets/ilqr-freq-1.7-cycle.toml",
        include_str!("../../presets/ilqr-freq-1.7-cycle.toml"),
    ),
];

/// The parameters `Φ` of the iLQR controller (report §3.4, Table 2's columns).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IlqrParams {
    /// A name (e.g. the Table 2 row's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Cow<'static, str>>,
    /// Free text (e.g. what a search reached).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<Cow<'static, str>>,
    /// Initial angles `q0` (rad), just after an impact.
    pub q0: [f64; 3],
    /// Initial velocities `q̇0` (rad/s).
    pub dq0: [f64; 3],
    /// Desired torso angle `α` (rad).
    pub alpha: f64,
    /// Desired step length `x*_swf,T` (m).
    pub step: f64,
    /// Horizon `T` (s).
    pub horizon: f64,
    /// Steps to walk (default: the caller's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// Impact policy (default: hold).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact: Option<ImpactPolicy>,
    /// How the plan is read between its nodes (default: phase).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interpolation: Option<PlanInterpolation>,
    /// The constant horizontal hip force (N, + forwards) the plan is made under: the
    /// controller's model of the perturbation of report §3.5.1 (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub hip_force: f64,
    /// The plan's own problem when it is not the report's (written by `biped gait`): its
    /// time step, weights and terminal pull (default: the report's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanSpec>,
}

/// The solver settings of a plan with a [`PlanSpec`]: [`crate::ocp::ocp_settings`] solved to
/// `|d₁ + ½d₂| < 1e-10` (at most 200 iterations; about 35 from the cold start), so that the plan, and the closed loop's
/// step map through it, are smooth in `x0` to far below the simulator's tolerance (a periodic
/// gait's fixed point is found by Newton's method on that map).
pub fn plan_spec_settings() -> box_fddp::fddp::FddpSettings {
    let mut s = crate::ocp::ocp_settings();
    s.th_stop = 1e-10;
    s.max_iter = 200;
    s
}

/// A plan's problem other than the report's (a periodic gait's, `biped gait`): the `[plan]`
/// table of an iLQR parameters file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanSpec {
    /// Time step `dt` (s); the horizon is a whole number of them.
    pub dt: f64,
    /// The cost weights.
    pub weights: CostWeights,
    /// The terminal pull.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminal: Option<TerminalPull>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// How the controller reads the plan `(x*_k, u*_k, K_k)` between its nodes `k·dt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanInterpolation {
    /// Node `⌊t/dt⌋` held over the interval, as the discrete problem holds `u_k` (a 1 kHz
    /// digital controller; the torque jumps every dt, which costs the adaptive integrator
    /// many rejected steps).
    Zoh,
    /// `x*`, `u*` and `K` interpolated linearly between nodes `k` and `k + 1`: the torque is
    /// continuous in time.
    Linear,
    /// Like `Linear`, but the plan is indexed by the phase `q1` (the stance-leg angle, which
    /// grows through a step) instead of the time: the fractional node is where the plan's
    /// `q1*` equals the measured `q1`, so a step that runs ahead or behind the plan stays in
    /// step with it. The default: on Table 2's problem only this reading gives a stable
    /// limit cycle (the time-indexed ones touch down up to 100 ms early after small errors).
    #[default]
    Phase,
}

impl PlanInterpolation {
    /// Names as on the command line.
    pub const NAMES: [&'static str; 3] = ["phase", "linear", "zoh"];

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            PlanInterpolation::Zoh => "zoh",
            PlanInterpolation::Linear => "linear",
            PlanInterpolation::Phase => "phase",
        }
    }
}

impl FromStr for PlanInterpolation {
    type Err = ParseNameError;
    fn from_str(s: &str) -> Result<Self, ParseNameError> {
        match s {
            "zoh" => Ok(PlanInterpolation::Zoh),
            "linear" => Ok(PlanInterpolation::Linear),
            "phase" => Ok(PlanInterpolation::Phase),
            _ => Err(ParseNameError {
                kind: "a plan interpolation",
                name: s.to_string(),
                expected: "linear, zoh, phase",
            }),
        }
    }
}

impl fmt::Display for PlanInterpolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Number of parameters in `Φ`.
pub const N_PHI: usize = 9;

/// `Φ` as a flat vector `(q0, q̇0, α, x*_swf,T, T)`.
pub type IlqrPhi = [f64; N_PHI];

impl IlqrParams {
    /// From a Table 2 row's values.
    pub fn from_ocp(p: &OcpParams) -> Self {
        IlqrParams {
            name: None,
            description: None,
            q0: p.q0.into(),
            dq0: p.dq0.into(),
            alpha: p.alpha,
            step: p.step,
            horizon: p.horizon,
            steps: None,
            impact: None,
            interpolation: None,
            hip_force: p.hip_force,
            plan: None,
        }
    }

    /// A report row by name: Table 2's (`vel-0.877`, …) or §3.5.1's `robust-0.8`.
    pub fn row(name: &str) -> Result<Self, OcpError> {
        find_report_row(name).cloned()
    }

    /// The optimal-control problem of these parameters (the report's weights, dt and box).
    pub fn ocp(&self) -> OcpParams {
        let mut p = OcpParams {
            hip_force: self.hip_force,
            ..OcpParams::new(
                Vector3::from(self.q0),
                Vector3::from(self.dq0),
                self.alpha,
                self.step,
                self.horizon,
            )
        };
        if let Some(plan) = &self.plan {
            p.dt = plan.dt;
            p.weights = plan.weights;
            p.terminal = plan.terminal;
        }
        p
    }

    /// The initial state `x0`.
    pub fn x0(&self) -> SimState {
        let (q, d) = (self.q0, self.dq0);
        SimState::new(q[0], q[1], q[2], d[0], d[1], d[2])
    }

    /// `Φ` as a vector.
    pub fn phi(&self) -> IlqrPhi {
        let (q, d) = (self.q0, self.dq0);
        [
            q[0],
            q[1],
            q[2],
            d[0],
            d[1],
            d[2],
            self.alpha,
            self.step,
            self.horizon,
        ]
    }

    /// These parameters with `Φ` replaced (name, steps and policy kept).
    pub fn with_phi(&self, phi: &IlqrPhi) -> Self {
        IlqrParams {
            q0: [phi[0], phi[1], phi[2]],
            dq0: [phi[3], phi[4], phi[5]],
            alpha: phi[6],
            step: phi[7],
            horizon: phi[8],
            ..self.clone()
        }
    }

    /// Check the values; `Err((key, message))` names the offending key. Every number is
    /// finite and within its quantity's range ([`biped_sim::limits::LIMITS`]), the horizon within [`MIN_HORIZON`]…[`MAX_HORIZON`] and `steps` within the
    /// bounds of `--steps` (1 … [`MAX_STEPS`](crate::limits::MAX_STEPS)).
    pub fn check(&self) -> Result<(), (String, String)> {
        let named = [
            ("q0[0]", self.q0[0]),
            ("q0[1]", self.q0[1]),
            ("q0[2]", self.q0[2]),
            ("dq0[0]", self.dq0[0]),
            ("dq0[1]", self.dq0[1]),
            ("dq0[2]", self.dq0[2]),
            ("alpha", self.alpha),
            ("step", self.step),
            ("horizon", self.horizon),
            ("hip_force", self.hip_force),
        ];
        for (k, v) in named {
            if !v.is_finite() {
                return Err((k.into(), format!("{v} is not finite")));
            }
        }
        // The ranges of the quantities, as for the flags that give them.
        for (k, v) in named {
            let limit = match k {
                "alpha" | "q0[0]" | "q0[1]" | "q0[2]" => limits::ANGLE,
                "step" => limits::STEP_LENGTH,
                "hip_force" => limits::HIP_FORCE,
                "dq0[0]" | "dq0[1]" | "dq0[2]" => limits::ANGULAR_VELOCITY,
                // The horizon's own bounds follow.
                _ => continue,
            };
            limit.check(v).map_err(|m| (k.to_string(), m))?;
        }
        if !(MIN_HORIZON..=MAX_HORIZON).contains(&self.horizon) {
            return Err((
                "horizon".into(),
                format!(
                    "{} s is outside {MIN_HORIZON}–{MAX_HORIZON} s",
                    self.horizon
                ),
            ));
        }
        if let Some(plan) = &self.plan {
            if !(plan.dt.is_finite() && plan.dt > 0.0) {
                return Err(("plan.dt".into(), format!("{} s must be positive", plan.dt)));
            }
            if let Err(e) = self.ocp().validate() {
                return Err(("plan".into(), e.to_string()));
            }
        }
        // The same bound as `--steps` and a standard controller's file.
        params::check_steps(self.steps)
    }

    /// Parse and check TOML text; `origin` names the source in errors.
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self, ParamsError> {
        let p: IlqrParams = toml::from_str(text).map_err(|e| ParamsError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let check = p.check();
        params::checked(p, origin, check)
    }

    /// Read and check a parameters file.
    pub fn read(path: &Path) -> Result<Self, ParamsError> {
        Self::from_toml(&params::read_file(path)?, path)
    }

    /// The TOML text (with a comment header).
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("parameters serialise to TOML");
        format!(
            "# biped iLQR controller parameters (`biped ilqr-walk --params FILE`): q0 in rad,\n\
             # dq0 in rad/s, alpha in rad, step (desired step length) in m, horizon T in s.\n{body}"
        )
    }

    /// Write to `path` (checked first).
    pub fn write(&self, path: &Path) -> Result<(), ParamsError> {
        params::checked((), path, self.check())?;
        params::write_file(path, &self.to_toml())
    }
}

/// Counters of a run of the controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct IlqrStats {
    /// Re-plans done ([`ImpactPolicy::Replan`]).
    pub replans: usize,
    /// Re-plans whose solve did not converge (their plan is used anyway when finite).
    pub replans_not_converged: usize,
    /// Re-plans that gave a non-finite plan (the previous plan was kept).
    pub replans_failed: usize,
    /// Solver iterations over all re-plans.
    pub replan_iterations: usize,
    /// Wall time of all re-plans (s).
    pub replan_seconds: f64,
}

/// The iLQR controller: a solved [`BipedOcp`] and eq 40 (see the module docs).
pub struct IlqrController<M: Model = DefaultModel> {
    ocp: BipedOcp<M>,
    params: OcpParams,
    policy: ImpactPolicy,
    interpolation: PlanInterpolation,
    first: OcpReport,
    stats: IlqrStats,
    // The periodic gains ([`ImpactPolicy::Periodic`]), or why there are none.
    periodic: Option<Result<PeriodicGains, PeriodicError>>,
    // Scratch of the warm start and of the plan kept when a re-plan fails.
    guess_xs: Vec<State>,
    guess_us: Vec<Control>,
    inv_dt: f64,
    n: usize,
}

impl<M: Model> IlqrController<M> {
    /// Solves the problem of `p` (cold, from the report's initial guess) and plays it with
    /// `policy` at impacts.
    pub fn new(p: &IlqrParams, policy: ImpactPolicy) -> Result<Self, OcpError> {
        let params = p.ocp();
        params.validate()?;
        let mut ocp = match p.plan {
            Some(_) => BipedOcp::<M>::with_settings(params, plan_spec_settings())?,
            None => BipedOcp::<M>::new(params)?,
        };
        let first = ocp.solve();
        let n = params.nodes();
        let periodic = Self::periodic_for(policy, &ocp);
        Ok(IlqrController {
            ocp,
            params,
            policy,
            interpolation: p.interpolation.unwrap_or_default(),
            first,
            stats: IlqrStats::default(),
            periodic,
            guess_xs: vec![State::zeros(); n + 1],
            guess_us: vec![Control::zeros(); n],
            inv_dt: 1.0 / params.dt,
            n,
        })
    }

    /// Replaces `Φ` and re-solves (cold); memory is reused while `N = T/dt` stays the same.
    pub fn set_params(&mut self, p: &IlqrParams) -> Result<&OcpReport, OcpError> {
        let params = p.ocp();
        self.ocp.set_params(params)?;
        self.params = params;
        self.interpolation = p.interpolation.unwrap_or_default();
        self.first = self.ocp.solve();
        self.periodic = Self::periodic_for(self.policy, &self.ocp);
        self.n = params.nodes();
        self.guess_xs.resize(self.n + 1, State::zeros());
        self.guess_us.resize(self.n, Control::zeros());
        self.stats = IlqrStats::default();
        Ok(&self.first)
    }

    fn periodic_for(
        policy: ImpactPolicy,
        ocp: &BipedOcp<M>,
    ) -> Option<Result<PeriodicGains, PeriodicError>> {
        (policy == ImpactPolicy::Periodic).then(|| {
            periodic_gains::<M>(
                ocp.params(),
                ocp.xs(),
                ocp.us(),
                &PeriodicWeights::default(),
            )
        })
    }

    /// With [`ImpactPolicy::Periodic`], the periodic gains, or why the recursion failed (the
    /// controller then plays the plan's own gains, as [`ImpactPolicy::Hold`]).
    pub fn periodic(&self) -> Option<&Result<PeriodicGains, PeriodicError>> {
        self.periodic.as_ref()
    }

    /// The gains the controller plays: the periodic ones when there are, else the plan's.
    #[inline]
    fn gains(&self) -> &[Gain] {
        match &self.periodic {
            Some(Ok(g)) => &g.gains,
            _ => self.ocp.feedback_gains(),
        }
    }

    /// Where eq 40 reads the plan at time `t` of the step and state `x` (see
    /// [`PlanInterpolation`]): the node `k` and, between two nodes, the fraction `θ` towards
    /// `k + 1`; `None` when node `k`'s law is held (zero-order hold, or past the last node).
    #[inline(always)]
    fn reading(&self, t: f64, x: &SimState) -> (usize, Option<f64>) {
        let s = match self.interpolation {
            PlanInterpolation::Phase => phase_node(self.ocp.xs(), x[0]),
            _ => t * self.inv_dt,
        };
        // `as usize` saturates: a negative or NaN time gives node 0.
        let k = s as usize;
        if self.interpolation == PlanInterpolation::Zoh || k + 1 >= self.n {
            (k.min(self.n - 1), None)
        } else {
            (k, Some(s - k as f64))
        }
    }

    /// `(x*, u*, K)` interpolated linearly at the fraction `th` from node `k` to `k + 1`.
    #[inline(always)]
    fn interpolated(&self, k: usize, th: f64) -> (State, Control, Gain) {
        let (xs, us, kk) = (self.ocp.xs(), self.ocp.us(), self.gains());
        (
            xs[k] + (xs[k + 1] - xs[k]) * th,
            us[k] + (us[k + 1] - us[k]) * th,
            kk[k] + (kk[k + 1] - kk[k]) * th,
        )
    }

    /// The report of the first (cold) solve.
    pub fn plan_report(&self) -> &OcpReport {
        &self.first
    }

    /// Whether the current plan is finite (a diverged solve is not).
    pub fn plan_is_finite(&self) -> bool {
        plan_is_finite(&self.ocp)
    }

    /// The problem and its current plan.
    pub fn ocp(&self) -> &BipedOcp<M> {
        &self.ocp
    }

    /// The impact policy.
    pub fn impact_policy(&self) -> ImpactPolicy {
        self.policy
    }

    /// Counters since the last [`reset`](Controller::reset).
    pub fn stats(&self) -> &IlqrStats {
        &self.stats
    }

    /// The planned step duration `T` (s).
    pub fn horizon(&self) -> f64 {
        self.params.horizon
    }

    fn replan(&mut self, x_plus: &SimState) {
        let start = std::time::Instant::now();
        self.guess_xs.copy_from_slice(self.ocp.xs());
        self.guess_us.copy_from_slice(self.ocp.us());
        let mut p = self.params;
        p.q0 = Vector3::new(x_plus[0], x_plus[1], x_plus[2]);
        p.dq0 = Vector3::new(x_plus[3], x_plus[4], x_plus[5]);
        if self.ocp.set_params(p).is_err() {
            self.stats.replans_failed += 1;
            return;
        }
        // Warm start: the previous plan with its first state moved to x⁺ (infeasible).
        let mut xs = std::mem::take(&mut self.guess_xs);
        let us = std::mem::take(&mut self.guess_us);
        let kept = xs[0];
        xs[0] = *x_plus;
        let report = self.ocp.solve_from(&xs, &us, false);
        xs[0] = kept;
        self.stats.replans += 1;
        self.stats.replan_iterations += report.summary.iterations;
        if !plan_is_finite(&self.ocp) {
            // Put the previous plan back (its problem too).
            self.stats.replans_failed += 1;
            let _ = self.ocp.set_params(self.params);
            self.ocp.solve_from(&xs, &us, true);
        } else {
            if !report.summary.converged {
                self.stats.replans_not_converged += 1;
            }
            self.params = p;
        }
        self.guess_xs = xs;
        self.guess_us = us;
        self.stats.replan_seconds += start.elapsed().as_secs_f64();
    }
}

/// The fractional node `s ∈ [0, N]` where the plan's `q1*` reaches `q1` (linear between the
/// nodes; the plan's `q1*` is taken as increasing, its running maximum otherwise), by
/// bisection.
#[inline]
fn phase_node(xs: &[State], q1: f64) -> f64 {
    let n = xs.len() - 1;
    // Before the plan's start, or a NaN angle: node 0.
    if q1.is_nan() || q1 <= xs[0][0] {
        return 0.0;
    }
    if q1 >= xs[n][0] {
        return n as f64;
    }
    let (mut lo, mut hi) = (0usize, n);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if xs[mid][0] <= q1 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (a, b) = (xs[lo][0], xs[hi][0]);
    lo as f64 + if b > a { (q1 - a) / (b - a) } else { 0.0 }
}

/// Whether every state and control of the plan is finite.
fn plan_is_finite<M: Model>(ocp: &BipedOcp<M>) -> bool {
    ocp.xs().iter().all(|x| x.iter().all(|v| v.is_finite()))
        && ocp.us().iter().all(|u| u.iter().all(|v| v.is_finite()))
}

impl<M: Model> Controller for IlqrController<M> {
    /// Clears the counters; with [`ImpactPolicy::Replan`], plans from `x0` when the current
    /// plan starts elsewhere.
    fn reset(&mut self, _step: usize, x0: &SimState) {
        self.stats = IlqrStats::default();
        if self.policy == ImpactPolicy::Replan
            && x0.iter().all(|v| v.is_finite())
            && *x0 != self.params.x0()
        {
            self.replan(x0);
            self.stats = IlqrStats::default();
        }
    }

    /// Eq 40 at time `t` of the step (see [`PlanInterpolation`]; past the last node its law is
    /// held), saturated.
    #[inline]
    fn control(&mut self, t: f64, x: &SimState, _step: usize) -> Vector2<f64> {
        let u = match self.reading(t, x) {
            (k, None) if !matches!(self.periodic, Some(Ok(_))) => return self.ocp.policy(k, x),
            (k, None) => {
                let (xs, us, kk) = (self.ocp.xs(), self.ocp.us(), self.gains());
                us[k] - kk[k] * (x - xs[k])
            }
            (k, Some(th)) => {
                let (x_ref, u_ref, gain) = self.interpolated(k, th);
                // Crocoddyl's sign: u = u* − K_croc (x − x*).
                u_ref - gain * (x - x_ref)
            }
        };
        let m = self.params.u_max;
        Vector2::new(u[0].clamp(-m, m), u[1].clamp(-m, m))
    }

    /// `∂u/∂x` of [`control`](Self::control): `−K(s)`, plus with the phase reading the
    /// derivative of the plan's `u*`, `x*` and `K` in the node `s(q1)` times `∂s/∂q1`; zero
    /// rows where the torque saturates.
    fn control_jacobian(&mut self, t: f64, x: &SimState, _step: usize) -> Matrix2x6<f64> {
        let (xs, us, kk) = (self.ocp.xs(), self.ocp.us(), self.gains());
        let (u, mut j) = match self.reading(t, x) {
            (k, None) => (us[k] - kk[k] * (x - xs[k]), -kk[k]),
            (k, Some(th)) => {
                let (x_ref, u_ref, gain) = self.interpolated(k, th);
                let e = x - x_ref;
                let mut j = -gain;
                let dx = xs[k + 1] - xs[k];
                let inside = x[0] > xs[0][0] && x[0] < xs[self.n][0];
                if self.interpolation == PlanInterpolation::Phase && inside && dx[0] > 0.0 {
                    // ∂u/∂s = Δu* + K Δx* − ΔK e, and ∂s/∂q1 = 1 / Δq1*.
                    let du_ds = (us[k + 1] - us[k]) + gain * dx - (kk[k + 1] - kk[k]) * e;
                    for r in 0..2 {
                        j[(r, 0)] += du_ds[r] / dx[0];
                    }
                }
                (u_ref - gain * e, j)
            }
        };
        let m = self.params.u_max;
        for r in 0..2 {
            if u[r].is_nan() || u[r].abs() > m {
                j.row_mut(r).fill(0.0);
            }
        }
        j
    }

    fn on_impact(&mut self, _step: usize, x_plus: &SimState) {
        if self.policy == ImpactPolicy::Replan && x_plus.iter().all(|v| v.is_finite()) {
            self.replan(x_plus);
        }
    }
}

/// A controller started away from its plan's `x0` without re-planning (`--x-start`, and the
/// step map of [`crate::poincare`]): [`Controller::reset`] of `inner` sees `x0`, so the plan
/// stays the one solved from it.
pub struct KeptPlan<C> {
    /// The controller.
    pub inner: C,
    /// The state its plan starts from.
    pub x0: SimState,
}

impl<C: Controller> Controller for KeptPlan<C> {
    fn reset(&mut self, step: usize, _x0: &SimState) {
        self.inner.reset(step, &self.x0)
    }
    #[inline(always)]
    fn control(&mut self, t: f64, x: &SimState, step: usize) -> Vector2<f64> {
        self.inner.control(t, x, step)
    }
    fn on_impact(&mut self, step: usize, x_plus: &SimState) {
        self.inner.on_impact(step, x_plus)
    }
    fn period(&self, step: usize) -> Option<f64> {
        self.inner.period(step)
    }
    fn control_jacobian(&mut self, t: f64, x: &SimState, step: usize) -> Matrix2x6<f64> {
        self.inner.control_jacobian(t, x, step)
    }
}

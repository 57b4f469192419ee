//! Gaits scheduled on the estimated hip force: a library of gaits, each planned with a
//! constant horizontal hip force in its model (`--plan-force`, report §3.5.1's disturbance),
//! and a [`ForceFilter`] that estimates the force from the joint sensors. The controller of
//! the gait whose force band holds the estimate drives the robot; when the estimate leaves
//! the band by more than the hysteresis and one standard deviation, the neighbouring gait on
//! its side takes over, at that tick or at the next touchdown ([`SwitchAt`]; the gaits read
//! their plans by phase, so any tick of a step is a place to switch).

pub mod library;

use biped_dynamics::{DefaultModel, Model};
use biped_sim::control::{Controller, State as SimState};
use nalgebra::Vector2;

use crate::estimator::{EkfSettings, ForceFilter, Observation};
use crate::ocp::OcpParams;

/// One gait of the library: its controller, the force its plan was solved under and the band
/// of estimated forces it serves.
pub struct ScheduledGait<C> {
    /// A name for the outputs (the parameters file's).
    pub name: String,
    /// The hip force in the plan's model (N, + forwards).
    pub planned_force: f64,
    /// The band `[lo, hi)` of estimated forces it serves (N).
    pub band: (f64, f64),
    /// The controller.
    pub controller: C,
}

/// A change of gait.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Switch {
    /// The step it happened in (0-based).
    pub step: usize,
    /// Time into the step (s).
    pub t: f64,
    /// Index of the gait left.
    pub from: usize,
    /// Index of the gait taken.
    pub to: usize,
    /// The estimated force that made it (N).
    pub force: f64,
}

/// Settings of the schedule's filter.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ScheduleSettings {
    /// The state filter's settings.
    pub ekf: EkfSettings,
    /// Standard deviation of the initial force estimate 0 (N).
    pub sigma_force: f64,
    /// Standard deviation of the force's change per tick (N).
    pub sigma_force_walk: f64,
    /// How far (N) beyond `sigmas` standard deviations the estimate must leave the active
    /// gait's band before another takes over.
    pub hysteresis: f64,
    /// How many standard deviations of the estimate it must leave the band by, besides the
    /// hysteresis.
    pub sigmas: f64,
    /// When another gait may take over.
    pub switch_at: SwitchAt,
    /// With [`SwitchAt::Tick`], the fewest ticks between two switches.
    pub dwell_ticks: usize,
}

/// When the schedule may change gait.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SwitchAt {
    /// At any tick (the gaits read their plans by phase).
    Tick,
    /// At a touchdown, where every gait's plan starts.
    Touchdown,
}

impl ScheduleSettings {
    /// The filter of `ekf` with a force prior of 30 N, a random walk of 0.5 N per tick, a
    /// hysteresis of 2 N, and switches at any tick at least 50 ticks apart.
    pub fn new(ekf: EkfSettings) -> Self {
        Self {
            ekf,
            sigma_force: 30.0,
            sigma_force_walk: 0.5,
            hysteresis: 2.0,
            sigmas: 1.0,
            switch_at: SwitchAt::Tick,
            dwell_ticks: 50,
        }
    }
}

/// Why a library cannot be scheduled.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScheduleError {
    /// There is no gait.
    #[error("the library has no gait")]
    Empty,
    /// A band is empty or not an interval.
    #[error("gait {gait}: from = {lo} and to = {hi} are not a non-empty band of forces (N)")]
    Band {
        /// The gait (1-based, in the library's order).
        gait: usize,
        /// The band's lower end (N).
        lo: f64,
        /// Its upper end (N).
        hi: f64,
    },
    /// No gait serves the zero force the filter starts from.
    #[error("no gait's band holds 0 N, the force the estimate starts from")]
    NoStart,
    /// Two bands share forces.
    #[error("gait {gait}: its band [{lo}, {hi}) N overlaps gait {other}'s [{other_lo}, {other_hi}) N: a force has one gait")]
    Overlap {
        /// The gait (1-based).
        gait: usize,
        /// Its band's lower end (N).
        lo: f64,
        /// Its upper end (N).
        hi: f64,
        /// The gait it overlaps.
        other: usize,
        /// That band's lower end (N).
        other_lo: f64,
        /// Its upper end (N).
        other_hi: f64,
    },
    /// Forces no band holds.
    #[error("gait {gait}: no gait serves the forces in [{lo}, {hi}) N: the bands must meet, and the lowest have no `from` and the highest no `to`")]
    Gap {
        /// The gait next to the gap (1-based).
        gait: usize,
        /// The gap's lower end (N).
        lo: f64,
        /// Its upper end (N).
        hi: f64,
    },
}

impl ScheduleError {
    /// The gait at fault (1-based), if one is.
    pub fn gait(&self) -> Option<usize> {
        match self {
            ScheduleError::Band { gait, .. }
            | ScheduleError::Overlap { gait, .. }
            | ScheduleError::Gap { gait, .. } => Some(*gait),
            ScheduleError::Empty | ScheduleError::NoStart => None,
        }
    }
}

/// Checks a library's bands `[lo, hi)` (either end may be infinite; together they hold every
/// force once) and returns the gait the schedule starts on: the one whose band holds 0 N,
/// the force the estimate starts from.
pub fn start_gait(bands: &[(f64, f64)]) -> Result<usize, ScheduleError> {
    if bands.is_empty() {
        return Err(ScheduleError::Empty);
    }
    for (i, &(lo, hi)) in bands.iter().enumerate() {
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(ScheduleError::Band {
                gait: i + 1,
                lo,
                hi,
            });
        }
    }
    let start = bands
        .iter()
        .position(|&b| band_holds(b, 0.0))
        .ok_or(ScheduleError::NoStart)?;
    check_cover(bands)?;
    Ok(start)
}

/// Checks that the bands hold every force once: sorted by their lower ends, each band ends
/// where the next begins, the first from −∞ and the last to +∞.
fn check_cover(bands: &[(f64, f64)]) -> Result<(), ScheduleError> {
    let mut order: Vec<usize> = (0..bands.len()).collect();
    order.sort_by(|&a, &b| bands[a].0.total_cmp(&bands[b].0));
    let first = order[0];
    if bands[first].0 > f64::NEG_INFINITY {
        return Err(ScheduleError::Gap {
            gait: first + 1,
            lo: f64::NEG_INFINITY,
            hi: bands[first].0,
        });
    }
    for w in order.windows(2) {
        let (a, b) = (w[0], w[1]);
        let ((a_lo, a_hi), (b_lo, b_hi)) = (bands[a], bands[b]);
        if a_hi > b_lo {
            return Err(ScheduleError::Overlap {
                gait: b + 1,
                lo: b_lo,
                hi: b_hi,
                other: a + 1,
                other_lo: a_lo,
                other_hi: a_hi,
            });
        }
        if a_hi < b_lo {
            return Err(ScheduleError::Gap {
                gait: b + 1,
                lo: a_hi,
                hi: b_lo,
            });
        }
    }
    let last = order[order.len() - 1];
    if bands[last].1 < f64::INFINITY {
        return Err(ScheduleError::Gap {
            gait: last + 1,
            lo: bands[last].1,
            hi: f64::INFINITY,
        });
    }
    Ok(())
}

/// Whether the band `[lo, hi)` holds `force`.
#[inline]
pub fn band_holds((lo, hi): (f64, f64), force: f64) -> bool {
    lo <= force && force < hi
}

/// The controller: the force filter, and the library's gaits switched on its estimate.
pub struct ForceScheduled<C, M: Model = DefaultModel> {
    filter: ForceFilter<M>,
    gaits: Vec<ScheduledGait<C>>,
    settings: ScheduleSettings,
    start: usize,
    active: usize,
    switches: Vec<Switch>,
    // Ticks since the last switch (or the start).
    since_switch: usize,
    // Sum and count of this step's force estimates, and the last finished step's mean.
    step_sum: f64,
    step_ticks: usize,
    last_step_mean: Option<f64>,
}

impl<C: Controller, M: Model> ForceScheduled<C, M> {
    /// The schedule of `gaits` behind a force filter on the problem `p`'s model step.
    pub fn new(
        gaits: Vec<ScheduledGait<C>>,
        p: &OcpParams,
        settings: ScheduleSettings,
    ) -> Result<Self, ScheduleError> {
        let bands: Vec<(f64, f64)> = gaits.iter().map(|g| g.band).collect();
        let start = start_gait(&bands)?;
        let mut p = *p;
        p.hip_force = 0.0;
        Ok(Self {
            filter: ForceFilter::<M>::new_with_force(
                &p,
                settings.ekf,
                settings.sigma_force,
                settings.sigma_force_walk,
            ),
            gaits,
            settings,
            start,
            active: start,
            switches: Vec::with_capacity(64),
            since_switch: 0,
            step_sum: 0.0,
            step_ticks: 0,
            last_step_mean: None,
        })
    }

    /// The library.
    pub fn gaits(&self) -> &[ScheduledGait<C>] {
        &self.gaits
    }

    /// The index of the gait driving now.
    pub fn active(&self) -> usize {
        self.active
    }

    /// The gait changes of the run so far.
    pub fn switches(&self) -> &[Switch] {
        &self.switches
    }

    /// The filter.
    pub fn filter(&self) -> &ForceFilter<M> {
        &self.filter
    }

    /// The mean of the force estimates over the last finished step (N), `None` before the
    /// first touchdown. The filter's 1 ms model step errs most in the fast end of a swing, so
    /// a single tick's estimate strays there (a few percent of the force, behind the 0.1 ms
    /// plant); the step's mean is within 2 % of a constant force.
    pub fn last_step_mean_force(&self) -> Option<f64> {
        self.last_step_mean
    }

    /// The settings.
    pub fn settings(&self) -> &ScheduleSettings {
        &self.settings
    }

    fn schedule(&mut self, t: f64, x: &SimState, step: usize) {
        let f = self.filter.force();
        let (lo, hi) = self.gaits[self.active].band;
        // Leaving the band takes the hysteresis plus `sigmas` standard deviations of the
        // estimate.
        let h = self.settings.hysteresis + self.settings.sigmas * self.filter.force_sigma();
        if f >= lo - h && f < hi + h {
            return;
        }
        if let Some(target) = find(&self.gaits, f) {
            // One gait per switch, towards the target's band: the neighbouring gaits' orbits
            // are close enough for one to catch the other's state.
            let to = neighbour_towards(&self.gaits, self.active, target);
            if to != self.active {
                self.switches.push(Switch {
                    step,
                    t,
                    from: self.active,
                    to,
                    force: f,
                });
                self.active = to;
                self.since_switch = 0;
                self.gaits[to].controller.reset(step, x);
            }
        }
    }
}

/// The gait next to `from` in the order of the bands, on the side of `target`.
fn neighbour_towards<C>(gaits: &[ScheduledGait<C>], from: usize, target: usize) -> usize {
    let mid = |i: usize| {
        let (lo, hi) = gaits[i].band;
        match (lo.is_finite(), hi.is_finite()) {
            (true, true) => 0.5 * (lo + hi),
            (true, false) => lo,
            (false, true) => hi,
            (false, false) => 0.0,
        }
    };
    let (m0, mt) = (mid(from), mid(target));
    if from == target || m0 == mt {
        return target;
    }
    // The nearest band strictly between `from` and `target` (or the target itself).
    (0..gaits.len())
        .filter(|&i| {
            let m = mid(i);
            i == target || (m - m0) * (mt - m) > 0.0
        })
        .min_by(|&a, &b| (mid(a) - m0).abs().total_cmp(&(mid(b) - m0).abs()))
        .unwrap_or(target)
}

/// The gait whose band holds `f`, else the one whose band is nearest.
fn find<C>(gaits: &[ScheduledGait<C>], f: f64) -> Option<usize> {
    if !f.is_finite() {
        return None;
    }
    let dist = |g: &ScheduledGait<C>| {
        let (lo, hi) = g.band;
        if f < lo {
            lo - f
        } else if f >= hi {
            f - hi
        } else {
            0.0
        }
    };
    (0..gaits.len()).min_by(|&a, &b| dist(&gaits[a]).total_cmp(&dist(&gaits[b])))
}

impl<C: Controller, M: Model> Controller for ForceScheduled<C, M> {
    fn reset(&mut self, step: usize, x0: &SimState) {
        self.filter.reset(step);
        self.switches.clear();
        self.since_switch = 0;
        (self.step_sum, self.step_ticks, self.last_step_mean) = (0.0, 0, None);
        self.active = self.start;
        self.gaits[self.active].controller.reset(step, x0);
    }

    fn control(&mut self, t: f64, z: &SimState, step: usize) -> Vector2<f64> {
        match self.filter.observe(t, z, step) {
            Observation::Hold(u) => u,
            Observation::Tick => {
                let x = self.filter.state();
                self.since_switch += 1;
                self.step_sum += self.filter.force();
                self.step_ticks += 1;
                if self.settings.switch_at == SwitchAt::Tick
                    && self.since_switch >= self.settings.dwell_ticks
                {
                    self.schedule(t, &x, step);
                }
                let u = self.gaits[self.active].controller.control(t, &x, step);
                self.filter.record(u)
            }
        }
    }

    fn on_impact(&mut self, step: usize, x_plus: &SimState) {
        if self.step_ticks > 0 {
            self.last_step_mean = Some(self.step_sum / self.step_ticks as f64);
        }
        (self.step_sum, self.step_ticks) = (0.0, 0);
        self.filter.impact(step);
        self.gaits[self.active].controller.on_impact(step, x_plus);
        if self.settings.switch_at == SwitchAt::Touchdown {
            let x = self.filter.state();
            self.schedule(0.0, &x, step);
        }
    }

    /// The filter's tick (the gaits' controllers run behind it, once per tick).
    fn period(&self, _step: usize) -> Option<f64> {
        Some(self.filter.settings().period)
    }
}

//! `biped.schedule_walk`: walking with a library of gaits planned under constant hip forces,
//! switched on the force a filter estimates from the joint sensors (report §3.5.1's
//! disturbance), as `biped schedule-walk` runs it, returning the walk with the switches and
//! the estimate.

use crate::error::{from_error, value_error};
use crate::params::{choice, to_py, whole_in};
use crate::walk::{PyWalk, Walked};
use biped_control::estimator::{EkfSettings, FILTERED_PLANT_DT};
use biped_control::schedule::library::{GaitPlayer, Library};
use biped_control::schedule::{ForceScheduled, ScheduleSettings, SwitchAt};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::{State, U_MAX};
use biped_sim::disturbance::{NoisyController, StateNoise};
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use biped_sim::{Integrator, WalkConfig, Walker};
use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::Value;
use std::time::Instant;

/// The result of `biped.schedule_walk`: the walk (a `Walk`) and the schedule's library,
/// switches and force estimate.
#[pyclass(name = "ScheduleWalk", module = "biped", extends = PyWalk, frozen)]
pub struct PyScheduleWalk {
    schedule: Value,
    noise: Option<StateNoise>,
    x_start: Option<[f64; 6]>,
}

/// The σ of `--noise-q` or `--noise-dq` (zero without it).
fn sigma(flag: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<[f64; 3]> {
    let Some(v) = v else {
        return Ok([0.0; 3]);
    };
    let s = crate::arrays::fixed::<3>(v, flag)?;
    if s.iter().any(|x| *x < 0.0) {
        return Err(value_error(format!(
            "{flag}: standard deviations must be >= 0, got {}",
            s.map(|x| x.to_string()).join(",")
        )));
    }
    Ok(s)
}

/// Walks with a force schedule as `biped schedule-walk` does: the gaits of the library
/// `schedule` (`forced` or a schedule file) behind a filter of the state and the hip force,
/// the gait whose band holds the estimate driving.
///
/// `controller` (`ilqr`, `mpc`), `switch` (`tick`, `touchdown`), `dwell` (ms between
/// switches), `band_sigmas` (standard deviations of the estimate, besides 2 N, that it must
/// leave a band by), `steps`, `x_start`, `noise_q`, `noise_dq`, `noise_seed`, `hip_force`,
/// `hip_force_ramp`, `sample_dt` as for `mpc_walk`. Returns a `ScheduleWalk`.
#[pyfunction]
#[pyo3(signature = (schedule = "forced", *, controller = "ilqr", switch = "tick", dwell = 50,
    band_sigmas = 1.0, steps = None, x_start = None, noise_q = None, noise_dq = None, noise_seed = 0,
    hip_force = 0.0, hip_force_ramp = 0.0, sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn schedule_walk(
    py: Python<'_>,
    schedule: &str,
    controller: &str,
    switch: &str,
    dwell: i64,
    band_sigmas: f64,
    steps: Option<i64>,
    x_start: Option<&Bound<'_, PyAny>>,
    noise_q: Option<&Bound<'_, PyAny>>,
    noise_dq: Option<&Bound<'_, PyAny>>,
    noise_seed: i64,
    hip_force: f64,
    hip_force_ramp: f64,
    sample_dt: Option<f64>,
) -> PyResult<Py<PyScheduleWalk>> {
    // The values the tool's parser checks first.
    let controller = choice("--controller <CONTROLLER>", controller, &["ilqr", "mpc"])?;
    let switch = choice("--switch <SWITCH>", switch, &["touchdown", "tick"])?;
    let dwell = whole_in("--dwell <MS>", dwell, 1, 10_000)? as usize;
    let noise_seed = whole_in("--noise-seed <N>", noise_seed, 0, u64::MAX)?;

    let x_start = x_start
        .map(|x| crate::arrays::fixed::<6>(x, "--x-start"))
        .transpose()?;
    if !(band_sigmas.is_finite() && band_sigmas >= 0.0) {
        return Err(value_error(format!(
            "--band-sigmas: must be a finite number >= 0, got {band_sigmas}"
        )));
    }
    let library =
        Library::load(schedule).map_err(|e| crate::params::library_error("--schedule", &e))?;
    let player = if controller == "mpc" {
        GaitPlayer::Mpc
    } else {
        GaitPlayer::Ilqr
    };
    let steps = crate::params::steps(steps, None)?;
    let mut cfg = WalkConfig {
        steps,
        integrator: Integrator::SemiImplicit {
            dt: FILTERED_PLANT_DT,
        },
        ..WalkConfig::default()
    };
    crate::walk::output(&mut cfg, hip_force, hip_force_ramp, sample_dt)?;
    let noise = if noise_q.is_none() && noise_dq.is_none() {
        None
    } else {
        let n = StateNoise::new(
            sigma("--noise-q", noise_q)?,
            sigma("--noise-dq", noise_dq)?,
            noise_seed,
        );
        n.check()
            .map_err(|e| value_error(format!("--noise-q/--noise-dq: {e}")))?;
        Some(n)
    };
    let (sq, sdq) = noise.map_or(([0.0; 3], [0.0; 3]), |n| (n.sigma_q, n.sigma_dq));
    let settings = ScheduleSettings {
        switch_at: if switch == "tick" {
            SwitchAt::Tick
        } else {
            SwitchAt::Touchdown
        },
        dwell_ticks: dwell,
        sigmas: band_sigmas,
        ..ScheduleSettings::new(EkfSettings::for_sensors(sq, sdq, U_MAX))
    };
    let (specs, start) = (&library.gaits, library.start);
    let ocp = specs[start].params.ocp();
    let gaits = library
        .build(player)
        .map_err(|e| value_error(e.to_string()))?;
    let mut sched = ForceScheduled::<_, M>::new(gaits, &ocp, settings)
        .map_err(|e| value_error(format!("--schedule {schedule}: {e}")))?;
    let walker = Walker::<M>::new(cfg).map_err(|e| from_error(None, &e))?;
    let x0 = x_start
        .map(|x| State::from_column_slice(&x))
        .unwrap_or_else(|| specs[start].params.x0());
    let (walk, wall) = py.allow_threads(|| {
        let clock = Instant::now();
        let walk = match noise {
            Some(n) => walker.run(&x0, &mut NoisyController::new(&mut sched, n)),
            None => walker.run(&x0, &mut sched),
        };
        (walk, clock.elapsed().as_secs_f64())
    });
    let schedule_json = library.report(player, &sched);
    let base = PyWalk::new(walk, cfg, Walked::Schedule(library.gaits.clone()), wall);
    let result = PyScheduleWalk {
        schedule: schedule_json,
        noise,
        x_start,
    };
    Py::new(py, PyClassInitializer::from(base).add_subclass(result))
}

#[pymethods]
impl PyScheduleWalk {
    /// The schedule, as `biped schedule-walk --json`'s `schedule`: `name`, `controller`,
    /// `gaits` (`name`, `planned_force`, `from`, `to`, `impact`), `settings`, `start_gait`,
    /// `switches` (`step`, `t`, `from`, `to`, `force`), `final_gait`, `force_estimate`,
    /// `force_sigma`, `force_estimate_last_step_mean`.
    #[getter]
    fn schedule(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.schedule)
    }

    /// The measurement noise (`sigma_q`, `sigma_dq`, `clip`, `period`, `seed`), or None.
    #[getter]
    fn noise(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.noise)
    }

    /// The start state given as `x_start`, or None (the start gait's x0).
    #[getter]
    fn x_start<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.x_start.map(|x| PyArray1::from_slice(py, &x))
    }

    fn __repr__(slf: &Bound<'_, Self>) -> String {
        let me = slf.get();
        format!(
            "<biped.ScheduleWalk {}: {}>",
            me.schedule["name"].as_str().unwrap_or("schedule"),
            slf.as_super().get().outcome_text()
        )
    }
}

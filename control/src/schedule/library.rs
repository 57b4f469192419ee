//! Gait libraries of the force schedule: schedule files (TOML `[[gait]]` tables with `params`,
//! `impact` and the band `from`, `to` of estimated forces, N) and the built-in library
//! `forced` (robust-0.8 and the gaits planned under −20 to −51 N, `presets/forced/`), read
//! into [`GaitSpec`]s and built into the controllers of a [`ForceScheduled`].

use std::path::{Path, PathBuf};

use biped_dynamics::{DefaultModel as M, Model};
use biped_sim::control::Controller;
use biped_sim::params::ParamsError;
use serde::Deserialize;

use super::{start_gait, ForceScheduled, ScheduleError, ScheduledGait};
use crate::files::{read_ilqr, KindError};
use crate::mpc::{MpcController, MpcCost, MpcError, MpcSettings, PlanIndex};
use crate::walking::{IlqrController, IlqrParams, ImpactPolicy, ParseNameError};

/// The name of the built-in library.
pub const FORCED: &str = "forced";

/// The built-in library's schedule file and the parameters files it names.
const FORCED_FILES: [(&str, &str); 6] = [
    (
        "schedule.toml",
        include_str!("../../../presets/forced/schedule.toml"),
    ),
    (
        "ilqr-robust-0.8-force-10.toml",
        include_str!("../../../presets/forced/ilqr-robust-0.8-force-10.toml"),
    ),
    (
        "ilqr-robust-0.8-force-20.toml",
        include_str!("../../../presets/forced/ilqr-robust-0.8-force-20.toml"),
    ),
    (
        "ilqr-robust-0.8-force-30.toml",
        include_str!("../../../presets/forced/ilqr-robust-0.8-force-30.toml"),
    ),
    (
        "ilqr-robust-0.8-force-40.toml",
        include_str!("../../../presets/forced/ilqr-robust-0.8-force-40.toml"),
    ),
    (
        "ilqr-robust-0.8-force-51.toml",
        include_str!("../../../presets/forced/ilqr-robust-0.8-force-51.toml"),
    ),
];

/// Where the built-in library's files live in the source tree (for messages).
const FORCED_DIR: &str = "presets/forced";

/// The horizon of a scheduled gait's tracking MPC (s): the robustness suite's `mpc-track`.
pub const MPC_HORIZON: f64 = 0.1;

/// A `[[gait]]` of a schedule file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GaitEntry {
    params: String,
    impact: Option<String>,
    from: Option<f64>,
    to: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScheduleFile {
    gait: Vec<GaitEntry>,
}

/// A gait of a library as read: its name (the parameters file's stem or the row), its
/// parameters, how the iLQR controller plays it and the band `[from, to)` it serves (N).
#[derive(Clone, Debug, serde::Serialize)]
pub struct GaitSpec {
    /// The name.
    pub name: String,
    /// The iLQR parameters (the plan's force is `hip_force`).
    pub params: IlqrParams,
    /// The iLQR controller's impact policy.
    pub impact: ImpactPolicy,
    /// The band of estimated forces (N; an end may be infinite).
    pub band: (f64, f64),
}

/// A library as read: its label (`forced` or the file's stem), its gaits and the index of the
/// one the schedule starts on.
#[derive(Clone, Debug)]
pub struct Library {
    /// `forced`, or the schedule file's stem.
    pub label: String,
    /// The gaits, in the file's order.
    pub gaits: Vec<GaitSpec>,
    /// The gait whose band holds 0 N.
    pub start: usize,
}

/// Why a library could not be read: each names the schedule file, and the gait and key where
/// one is at fault.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// The schedule file does not read.
    #[error("cannot read {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Not TOML of `[[gait]]` tables (the parser's message).
    #[error("{}: {message}", origin.display())]
    Toml {
        /// The file.
        origin: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// No `[[gait]]`.
    #[error("{}: no [[gait]]", origin.display())]
    Empty {
        /// The file.
        origin: PathBuf,
    },
    /// A gait's `params` is no file of the built-in library.
    #[error("{at}: params = `{name}` is not built in")]
    NotBuiltIn {
        /// `FILE: gait N`.
        at: String,
        /// The name given.
        name: String,
    },
    /// A gait's parameters file does not read as iLQR parameters.
    #[error("{at}: params")]
    Params {
        /// `FILE: gait N`.
        at: String,
        /// Why.
        #[source]
        source: ParamsError,
    },
    /// A gait's parameters file is a standard controller's.
    #[error("{at}: params: {} is a standard-controller parameters file", path.display())]
    OtherKind {
        /// `FILE: gait N`.
        at: String,
        /// The parameters file.
        path: PathBuf,
    },
    /// A gait's `impact` is no impact policy.
    #[error("{at}: impact: {error}")]
    Impact {
        /// `FILE: gait N`.
        at: String,
        /// Why.
        error: ParseNameError,
    },
    /// The bands (empty, no gait for 0 N).
    #[error("{}: {source}", origin.display())]
    Bands {
        /// The file.
        origin: PathBuf,
        /// Why.
        source: ScheduleError,
    },
}

impl LibraryError {
    /// The error and its causes, `a: b: c`, each cause once (the front ends put the option
    /// that named the library before it).
    pub fn chain(&self) -> String {
        let mut text = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            let s = c.to_string();
            if !text.ends_with(&s) {
                text.push_str(": ");
                text.push_str(&s);
            }
            cause = c.source();
        }
        text
    }
}

/// What plays a library's gaits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GaitPlayer {
    /// The iLQR controller with each gait's impact policy.
    Ilqr,
    /// The tracking MPC of [`mpc_settings`].
    Mpc,
}

impl GaitPlayer {
    /// The name (`ilqr`, `mpc`), as the schedule's report states it.
    pub fn name(self) -> &'static str {
        match self {
            GaitPlayer::Ilqr => "ilqr",
            GaitPlayer::Mpc => "mpc",
        }
    }
}

impl Library {
    /// Reads the library `spec`: [`FORCED`] or a schedule file, whose `params` are report
    /// rows or parameters files relative to it.
    pub fn load(spec: &str) -> Result<Self, LibraryError> {
        let (label, origin, text, builtin) = if spec == FORCED {
            let origin = PathBuf::from(FORCED_DIR).join(FORCED_FILES[0].0);
            (
                FORCED.to_string(),
                origin,
                FORCED_FILES[0].1.to_string(),
                true,
            )
        } else {
            let path = PathBuf::from(spec);
            let text = std::fs::read_to_string(&path).map_err(|source| LibraryError::Read {
                path: path.clone(),
                source,
            })?;
            let label = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "schedule".into());
            (label, path, text, false)
        };
        let file: ScheduleFile = toml::from_str(&text).map_err(|e| LibraryError::Toml {
            origin: origin.clone(),
            message: e.message().to_string(),
        })?;
        if file.gait.is_empty() {
            return Err(LibraryError::Empty { origin });
        }
        let dir = origin.parent().unwrap_or(Path::new("."));
        let mut gaits = Vec::with_capacity(file.gait.len());
        for (i, g) in file.gait.iter().enumerate() {
            let at = format!("{}: gait {}", origin.display(), i + 1);
            let params = if let Ok(p) = IlqrParams::row(&g.params) {
                p
            } else if builtin {
                let text = FORCED_FILES
                    .iter()
                    .find(|f| f.0 == g.params)
                    .ok_or_else(|| LibraryError::NotBuiltIn {
                        at: at.clone(),
                        name: g.params.clone(),
                    })?
                    .1;
                IlqrParams::from_toml(text, &dir.join(&g.params)).map_err(|source| {
                    LibraryError::Params {
                        at: at.clone(),
                        source,
                    }
                })?
            } else {
                let path = dir.join(&g.params);
                read_ilqr(&path).map_err(|e| match e {
                    KindError::Params(source) => LibraryError::Params {
                        at: at.clone(),
                        source,
                    },
                    KindError::OtherKind { path, .. } => LibraryError::OtherKind {
                        at: at.clone(),
                        path,
                    },
                })?
            };
            let impact = match &g.impact {
                Some(s) => s.parse().map_err(|error| LibraryError::Impact {
                    at: at.clone(),
                    error,
                })?,
                None => ImpactPolicy::default(),
            };
            let band = (
                g.from.unwrap_or(f64::NEG_INFINITY),
                g.to.unwrap_or(f64::INFINITY),
            );
            let name = g
                .params
                .strip_suffix(".toml")
                .unwrap_or(&g.params)
                .to_string();
            gaits.push(GaitSpec {
                name,
                params,
                impact,
                band,
            });
        }
        let bands: Vec<(f64, f64)> = gaits.iter().map(|g| g.band).collect();
        let start = start_gait(&bands).map_err(|source| LibraryError::Bands { origin, source })?;
        Ok(Library {
            label,
            gaits,
            start,
        })
    }

    /// The controllers of the library, played by `player`.
    pub fn build(
        &self,
        player: GaitPlayer,
    ) -> Result<Vec<ScheduledGait<Box<dyn Controller + Send>>>, BuildError> {
        self.gaits
            .iter()
            .map(|g| {
                let controller: Box<dyn Controller + Send> = if player == GaitPlayer::Mpc {
                    Box::new(MpcController::<M>::new(&g.params, mpc_settings()).map_err(
                        |e: MpcError| BuildError::Mpc {
                            gait: g.name.clone(),
                            message: e.to_string(),
                        },
                    )?)
                } else {
                    Box::new(IlqrController::<M>::new(&g.params, g.impact).map_err(|e| {
                        BuildError::Ilqr {
                            gait: g.name.clone(),
                            message: e.to_string(),
                        }
                    })?)
                };
                Ok(ScheduledGait {
                    name: g.name.clone(),
                    planned_force: g.params.hip_force,
                    band: g.band,
                    controller,
                })
            })
            .collect()
    }
}

impl Library {
    /// The run of `sched` on this library's gaits (played by `player`), as `biped schedule-walk --json`'s `schedule`: `name`,
    /// `controller`, `gaits` (`name`, `planned_force`, `from`, `to`, `impact`), `settings`,
    /// `start_gait`, `switches`, `final_gait`, `force_estimate`, `force_sigma`,
    /// `force_estimate_last_step_mean`.
    pub fn report<C: Controller, P: Model>(
        &self,
        player: GaitPlayer,
        sched: &ForceScheduled<C, P>,
    ) -> serde_json::Value {
        let mpc = player == GaitPlayer::Mpc;
        let gaits: Vec<_> = self
            .gaits
            .iter()
            .map(|g| {
                serde_json::json!({"name": g.name, "planned_force": g.params.hip_force,
                       "from": g.band.0.is_finite().then_some(g.band.0),
                       "to": g.band.1.is_finite().then_some(g.band.1),
                       "impact": (!mpc).then_some(g.impact)})
            })
            .collect();
        serde_json::json!({
            "name": self.label, "controller": player.name(), "gaits": gaits,
            "settings": sched.settings(), "start_gait": self.start,
            "switches": sched.switches(), "final_gait": sched.active(),
            "force_estimate": sched.filter().force(), "force_sigma": sched.filter().force_sigma(),
            "force_estimate_last_step_mean": sched.last_step_mean_force(),
        })
    }
}

/// Why a gait's controller could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The tracking MPC.
    #[error("gait {gait}: {message}")]
    Mpc {
        /// The gait.
        gait: String,
        /// Why.
        message: String,
    },
    /// The iLQR controller.
    #[error("gait {gait}: iLQR parameters: {message}")]
    Ilqr {
        /// The gait.
        gait: String,
        /// Why.
        message: String,
    },
}

/// The tracking MPC of a scheduled gait: read by phase over [`MPC_HORIZON`], the plan tracked
/// with the orbit-stabilising weights, no time budget.
pub fn mpc_settings() -> MpcSettings {
    MpcSettings {
        horizon: MPC_HORIZON,
        index: PlanIndex::Phase,
        cost: MpcCost::Track,
        time_budget: f64::INFINITY,
        ..MpcSettings::default()
    }
}

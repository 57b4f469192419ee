//! Gait libraries of the force schedule: schedule files (TOML `[[gait]]` tables with `params`,
//! `impact` and the band `from`, `to` of estimated forces, N) and the built-in library
//! `forced` (robust-0.8 and the gaits planned under −20 to −51 N, `presets/forced/`), read
//! into [`GaitSpec`]s and built into the controllers of a [`ForceScheduled`].

use std::path::{Path, PathBuf};

use biped_dynamics::{DefaultModel as M, Model};
use biped_sim::control::Controller;
use biped_sim::params::ParamsError;

use super::{start_gait, ForceScheduled, ScheduleError, ScheduledGait};
use crate::files::{read_ilqr, KindError};
use crate::mpc::{MpcController, MpcCost, MpcError, MpcSettings, PlanIndex};
use crate::walking::{IlqrController, IlqrParams, ImpactPolicy, ParseNameError, CYCLE_PRESETS};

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

/// Most gaits a schedule file may hold (the built-in library has 5; every gait's controller
/// holds its solved plan, about 2 MB).
pub const MAX_GAITS: usize = 64;

/// The keys of a `[[gait]]` table.
const GAIT_KEYS: [&str; 4] = ["params", "impact", "from", "to"];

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
    /// Not TOML (the parser's message, with the line and column).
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
    /// A key out of place, of the wrong type or missing, too many gaits, or a gait twice.
    #[error("{}: {place} (line {line}): {message}", origin.display())]
    Invalid {
        /// The file.
        origin: PathBuf,
        /// `gait N, key `K``, or `key `K`` outside the gaits.
        place: String,
        /// The line (1-based).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A gait's `params` is no file of the built-in library.
    #[error("{at}: `{name}` is not built in")]
    NotBuiltIn {
        /// `FILE: gait N, key `params` (line L)`.
        at: String,
        /// The name given.
        name: String,
    },
    /// A gait's parameters file does not read as iLQR parameters.
    #[error("{at}")]
    Params {
        /// `FILE: gait N, key `params` (line L)`.
        at: String,
        /// Why.
        #[source]
        source: ParamsError,
    },
    /// A gait's parameters file is a standard controller's.
    #[error("{at}: {} is a standard-controller parameters file", path.display())]
    OtherKind {
        /// `FILE: gait N, key `params` (line L)`.
        at: String,
        /// The parameters file.
        path: PathBuf,
    },
    /// A gait's `impact` is no impact policy.
    #[error("{at}: {error}")]
    Impact {
        /// `FILE: gait N, key `impact` (line L)`.
        at: String,
        /// Why.
        error: ParseNameError,
    },
    /// The bands (empty, overlapping, leaving a gap, no gait for 0 N).
    #[error("{} (line {line}): {source}", origin.display())]
    Bands {
        /// The file.
        origin: PathBuf,
        /// The line of the gait at fault (of the first gait when none is).
        line: usize,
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
    /// Reads the library `spec`: [`FORCED`] or a schedule file (at most 1 MiB and
    /// [`MAX_GAITS`] gaits), whose `params` are report rows, limit-cycle presets or
    /// parameters files relative to it. Errors name the file, the gait, the key and the
    /// line. A gait is given once: two gaits of one name, or of the same parameters and
    /// impact policy, are refused, so that each gait is built once.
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
            let text = read_bounded(&path)?;
            let label = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "schedule".into());
            (label, path, text, false)
        };
        let entries = parse_schedule(&text, &origin)?;
        let dir = origin.parent().unwrap_or(Path::new("."));
        let mut gaits: Vec<GaitSpec> = Vec::with_capacity(entries.len());
        let mut lines = Vec::with_capacity(entries.len());
        for (i, g) in entries.iter().enumerate() {
            let at = |key: &str, line: usize| {
                format!(
                    "{}: gait {}, key `{key}` (line {line})",
                    origin.display(),
                    i + 1
                )
            };
            let at_params = at("params", g.params.1);
            // A bare name is the built-in one; a file of that name beside the schedule file
            // would be passed over silently, so the two together are refused.
            let named = &g.params.0;
            let built_in =
                CYCLE_PRESETS.iter().any(|p| p.0 == named) || IlqrParams::row(named).is_ok();
            if !builtin
                && built_in
                && !named.contains(std::path::is_separator)
                && dir.join(named).exists()
            {
                return Err(LibraryError::Invalid {
                    origin,
                    place: format!("gait {}, key `params`", i + 1),
                    line: g.params.1,
                    message: format!(
                        "`{named}` is both a built-in name (a report row or a preset) and a file \
                         beside the schedule file; a bare name is the built-in one: write \
                         `./{named}` for the file, or rename it"
                    ),
                });
            }
            let params =
                if let Some((_, file, text)) = CYCLE_PRESETS.iter().find(|p| p.0 == g.params.0) {
                    IlqrParams::from_toml(text, Path::new(file)).map_err(|source| {
                        LibraryError::Params {
                            at: at_params.clone(),
                            source,
                        }
                    })?
                } else if let Ok(p) = IlqrParams::row(&g.params.0) {
                    p
                } else if builtin {
                    let text = FORCED_FILES
                        .iter()
                        .find(|f| f.0 == g.params.0)
                        .ok_or_else(|| LibraryError::NotBuiltIn {
                            at: at_params.clone(),
                            name: g.params.0.clone(),
                        })?
                        .1;
                    IlqrParams::from_toml(text, &dir.join(&g.params.0)).map_err(|source| {
                        LibraryError::Params {
                            at: at_params.clone(),
                            source,
                        }
                    })?
                } else {
                    let path = dir.join(&g.params.0);
                    read_ilqr(&path).map_err(|e| match e {
                        KindError::Params(source) => LibraryError::Params {
                            at: at_params.clone(),
                            source,
                        },
                        KindError::OtherKind { path, .. } => LibraryError::OtherKind {
                            at: at_params.clone(),
                            path,
                        },
                    })?
                };
            let impact = match &g.impact {
                Some((s, line)) => s.parse().map_err(|error| LibraryError::Impact {
                    at: at("impact", *line),
                    error,
                })?,
                None => ImpactPolicy::default(),
            };
            let band = (
                g.from.map_or(f64::NEG_INFINITY, |v| v.0),
                g.to.map_or(f64::INFINITY, |v| v.0),
            );
            let name = g
                .params
                .0
                .strip_suffix(".toml")
                .unwrap_or(&g.params.0)
                .to_string();
            let twice = gaits.iter().position(|o| o.name == name).map(|j| {
                format!(
                    "gait {}'s name `{name}` too: a gait is given once, with one band",
                    j + 1
                )
            });
            let twice = twice.or_else(|| {
                gaits
                    .iter()
                    .position(|o| o.params == params && o.impact == impact)
                    .map(|j| {
                        format!(
                            "the parameters and impact policy of gait {} (`{}`): a gait is given once, with one band",
                            j + 1,
                            gaits[j].name
                        )
                    })
            });
            if let Some(message) = twice {
                return Err(LibraryError::Invalid {
                    origin,
                    place: format!("gait {}, key `params`", i + 1),
                    line: g.params.1,
                    message,
                });
            }
            gaits.push(GaitSpec {
                name,
                params,
                impact,
                band,
            });
            lines.push(g.line);
        }
        let bands: Vec<(f64, f64)> = gaits.iter().map(|g| g.band).collect();
        let start = start_gait(&bands).map_err(|source| LibraryError::Bands {
            line: lines[source.gait().map_or(0, |g| g - 1)],
            origin,
            source,
        })?;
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

/// A value of a schedule file and its line.
type At<T> = (T, usize);

/// A `[[gait]]` of a schedule file, each value with its line.
struct GaitEntry {
    /// The line of the gait's table.
    line: usize,
    params: At<String>,
    impact: Option<At<String>>,
    from: Option<At<f64>>,
    to: Option<At<f64>>,
}

/// The text of the schedule file `path`: at most [`MAX_FILE_BYTES`](biped_sim::limits::MAX_FILE_BYTES) (1 MiB) of UTF-8.
fn read_bounded(path: &Path) -> Result<String, LibraryError> {
    let bytes = biped_sim::params::read_bounded(path, "a schedule file").map_err(|source| {
        LibraryError::Read {
            path: path.to_path_buf(),
            source,
        }
    })?;
    biped_sim::params::text_of(bytes, path).map_err(|e| LibraryError::Toml {
        origin: path.to_path_buf(),
        message: match e {
            ParamsError::Parse { message, .. } => message,
            other => other.to_string(),
        },
    })
}

/// A TOML type's name with its article (`an integer`, `a string`).
fn article(kind: &str) -> String {
    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {kind}")
}

/// The line (1-based) of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    1 + text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
}

/// The `[[gait]]` tables of a schedule file's text, each key checked (known, of its type,
/// `params` present) and placed by its line; at most [`MAX_GAITS`].
fn parse_schedule(text: &str, origin: &Path) -> Result<Vec<GaitEntry>, LibraryError> {
    use toml_edit::{Item, TableLike, Value};
    let doc = toml_edit::ImDocument::parse(text).map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |r| {
            let line = line_of(text, r.start);
            let start = text[..r.start.min(text.len())]
                .rfind('\n')
                .map_or(0, |i| i + 1);
            (
                line,
                1 + text[start..r.start.min(text.len())].chars().count(),
            )
        });
        LibraryError::Toml {
            origin: origin.to_path_buf(),
            message: format!(
                "line {line}, column {column}: {}",
                e.message().trim().replace('\n', "; ")
            ),
        }
    })?;
    let line = |span: Option<std::ops::Range<usize>>| span.map_or(1, |r| line_of(text, r.start));
    let invalid = |place: String, line: usize, message: String| LibraryError::Invalid {
        origin: origin.to_path_buf(),
        place,
        line,
        message,
    };
    let root = doc.as_table();
    for (key, item) in root.iter() {
        if key != "gait" {
            let at = root.key(key).and_then(|k| k.span()).or_else(|| item.span());
            return Err(invalid(
                format!("key `{key}`"),
                line(at),
                "unknown: a schedule file holds [[gait]] tables only".into(),
            ));
        }
    }
    let Some(item) = root.get("gait") else {
        return Err(LibraryError::Empty {
            origin: origin.to_path_buf(),
        });
    };
    let gait_line = line(
        root.key("gait")
            .and_then(|k| k.span())
            .or_else(|| item.span()),
    );
    let tables: Vec<(&dyn TableLike, usize)> = match item {
        Item::ArrayOfTables(a) => a
            .iter()
            .map(|t| (t as &dyn TableLike, line(t.span())))
            .collect(),
        Item::Value(Value::Array(a)) => {
            let mut v = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                let Some(t) = x.as_inline_table() else {
                    return Err(invalid(
                        format!("gait {}", i + 1),
                        line(x.span()),
                        format!(
                            "expected a table of params, impact, from, to, got {}",
                            article(x.type_name())
                        ),
                    ));
                };
                v.push((t as &dyn TableLike, line(t.span())));
            }
            v
        }
        Item::Table(_) | Item::Value(Value::InlineTable(_)) => {
            return Err(invalid(
                "key `gait`".into(),
                gait_line,
                "one table `[gait]`: write `[[gait]]` (two brackets) over each gait".into(),
            ))
        }
        other => {
            return Err(invalid(
                "key `gait`".into(),
                gait_line,
                format!(
                    "expected [[gait]] tables, got {}",
                    article(other.type_name())
                ),
            ))
        }
    };
    if tables.is_empty() {
        return Err(LibraryError::Empty {
            origin: origin.to_path_buf(),
        });
    }
    if tables.len() > MAX_GAITS {
        return Err(invalid(
            "key `gait`".into(),
            gait_line,
            format!(
                "{} gaits, more than the {MAX_GAITS} a schedule file may hold",
                tables.len()
            ),
        ));
    }
    let mut entries = Vec::with_capacity(tables.len());
    for (i, (t, header)) in tables.into_iter().enumerate() {
        let place = |key: &str| format!("gait {}, key `{key}`", i + 1);
        let mut entry = GaitEntry {
            line: header,
            params: (String::new(), header),
            impact: None,
            from: None,
            to: None,
        };
        let mut has_params = false;
        for (key, item) in t.iter() {
            let at = line(t.key(key).and_then(|k| k.span()).or_else(|| item.span()));
            if !GAIT_KEYS.contains(&key) {
                return Err(invalid(
                    place(key),
                    at,
                    format!("unknown; a gait has {}", GAIT_KEYS.join(", ")),
                ));
            }
            let value = item.as_value();
            let kind = article(value.map_or_else(|| item.type_name(), |v| v.type_name()));
            let shown = value.map_or_else(String::new, |v| format!(" ({})", v.to_string().trim()));
            match key {
                "params" | "impact" => {
                    let Some(s) = value.and_then(|v| v.as_str()) else {
                        return Err(invalid(
                            place(key),
                            at,
                            format!("expected a string, got {kind}{shown}"),
                        ));
                    };
                    if key == "params" {
                        entry.params = (s.to_string(), at);
                        has_params = true;
                    } else {
                        entry.impact = Some((s.to_string(), at));
                    }
                }
                _ => {
                    let x = match value {
                        Some(Value::Float(f)) => *f.value(),
                        Some(Value::Integer(n)) => *n.value() as f64,
                        _ => {
                            return Err(invalid(
                                place(key),
                                at,
                                format!("expected a force in N, got {kind}{shown}"),
                            ))
                        }
                    };
                    if x.is_nan() {
                        return Err(invalid(
                            place(key),
                            at,
                            "expected a force in N, got nan".into(),
                        ));
                    }
                    // ±inf is an open end, as no key is; a finite end lies within the range
                    // of `--hip-force`.
                    if x.is_finite() {
                        if let Err(m) = biped_sim::limits::HIP_FORCE.check(x) {
                            return Err(invalid(place(key), at, m));
                        }
                    }
                    if key == "from" {
                        entry.from = Some((x, at));
                    } else {
                        entry.to = Some((x, at));
                    }
                }
            }
        }
        if !has_params {
            return Err(invalid(
                place("params"),
                header,
                "missing: a gait names its parameters (a report row, a preset or an iLQR parameters file)".into(),
            ));
        }
        entries.push(entry);
    }
    Ok(entries)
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

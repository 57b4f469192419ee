//! Walking parameter sets: the rows of the report's Table 1 as named presets, and a TOML file
//! format that `biped walk --params FILE` reads and tuning tools write.
//!
//! ```toml
//! # biped walk parameters
//! name = "velocity-0.9"            # optional
//! description = "Table 1, Velocity 0.9"   # optional
//! model = "three_link"             # optional: a generated model's name
//! q0 = [-0.371, 0.382, 0.129]      # rad
//! dq0 = [0.607, -1.162, 3.857]     # rad/s
//! steps = 30                       # optional
//!
//! [controller]
//! kind = "standard"                # report §2.6, eqs 29–34
//! kp1 = 352.0                      # k1P
//! kp2 = 179.0                      # k2P
//! kd1 = 80.0                       # k1D
//! kd2 = 4.65                       # k2D
//! alpha = 0.194                    # α (rad)
//!
//! [integrator]                     # optional
//! kind = "dopri"                   # or "rk4", "semi-implicit", "euler" with dt = …
//! rtol = 1e-8
//! atol = 1e-10
//! ```
//!
//! Unknown keys are errors; every number must be finite and within the range of its flag
//! ([`crate::limits::LIMITS`]: the angles, the velocities, the gains); `1 ≤ steps ≤
//! 1,000,000` and `1e-5 s ≤ dt ≤ 0.1 s`, the bounds of the `--steps` and `--dt` flags;
//! a file is at most 1 MiB of UTF-8 text. Errors name the file and the key (or the line).

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::control::{StandardController, StandardGains, State};
use crate::limits::{self, MAX_FILE_BYTES, MAX_STEPS};
use crate::metrics::Metrics;
use crate::walk::{Integrator, WalkError};

/// The controller of a parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControllerParams {
    /// The standard controller of report §2.6.
    Standard {
        /// k1P.
        kp1: f64,
        /// k2P.
        kp2: f64,
        /// k1D.
        kd1: f64,
        /// k2D.
        kd2: f64,
        /// α (rad).
        alpha: f64,
    },
}

impl ControllerParams {
    /// The standard controller from Table 1's tuple `(k1P, k2P, k1D, k2D, α)`.
    pub const fn standard(p: [f64; 5]) -> Self {
        ControllerParams::Standard {
            kp1: p[0],
            kp2: p[1],
            kd1: p[2],
            kd2: p[3],
            alpha: p[4],
        }
    }

    /// The standard controller's gains.
    pub fn standard_gains(&self) -> StandardGains {
        match *self {
            ControllerParams::Standard {
                kp1,
                kp2,
                kd1,
                kd2,
                alpha,
            } => StandardGains {
                kp1,
                kp2,
                kd1,
                kd2,
                alpha,
            },
        }
    }

    /// The controller, ready to run.
    pub fn build(&self) -> StandardController {
        StandardController::new(self.standard_gains())
    }

    /// The controller's kind as written in files.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerParams::Standard { .. } => "standard",
        }
    }

    /// `(key, value)` of every number, keys as in the file (`controller.kp1`, …).
    fn numbers(&self) -> Vec<(&'static str, f64)> {
        match *self {
            ControllerParams::Standard {
                kp1,
                kp2,
                kd1,
                kd2,
                alpha,
            } => vec![
                ("controller.kp1", kp1),
                ("controller.kp2", kp2),
                ("controller.kd1", kd1),
                ("controller.kd2", kd2),
                ("controller.alpha", alpha),
            ],
        }
    }
}

/// A walking parameter set: initial state, controller, and optional settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkParams {
    /// A name (e.g. the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text (e.g. what a tuner optimised and what it reached).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// A generated model's name (default: the default model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// Initial angles (rad).
    pub q0: [f64; 3],
    /// Initial angular velocities (rad/s).
    pub dq0: [f64; 3],
    /// Steps to walk (default: the caller's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// The controller.
    pub controller: ControllerParams,
    /// The integrator (default: the caller's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<Integrator>,
}

impl WalkParams {
    /// Initial state and the standard controller, no optional settings.
    pub fn new(q0: [f64; 3], dq0: [f64; 3], controller: ControllerParams) -> Self {
        WalkParams {
            name: None,
            description: None,
            model: None,
            q0,
            dq0,
            steps: None,
            controller,
            integrator: None,
        }
    }

    /// The initial state `x0 = (q0, q̇0)`.
    pub fn x0(&self) -> State {
        let (q, d) = (self.q0, self.dq0);
        State::new(q[0], q[1], q[2], d[0], d[1], d[2])
    }

    /// Check the values; `Err((key, message))` names the offending key.
    pub fn check(&self) -> Result<(), (String, String)> {
        for (i, v) in self.q0.iter().enumerate() {
            if !v.is_finite() {
                return Err((format!("q0[{i}]"), format!("{v} is not finite")));
            }
        }
        for (i, v) in self.dq0.iter().enumerate() {
            if !v.is_finite() {
                return Err((format!("dq0[{i}]"), format!("{v} is not finite")));
            }
        }
        for (k, v) in self.controller.numbers() {
            if !v.is_finite() {
                return Err((k.to_string(), format!("{v} is not finite")));
            }
        }
        // The ranges of the flags that give the same quantities (`--q0`, `--dq0`, `--gains`).
        for (i, v) in self.q0.iter().enumerate() {
            limits::ANGLE
                .check(*v)
                .map_err(|m| (format!("q0[{i}]"), m))?;
        }
        for (i, v) in self.dq0.iter().enumerate() {
            limits::ANGULAR_VELOCITY
                .check(*v)
                .map_err(|m| (format!("dq0[{i}]"), m))?;
        }
        for (k, v) in self.controller.numbers() {
            let limit = if k.ends_with("alpha") {
                limits::ANGLE
            } else {
                limits::GAIN
            };
            limit.check(v).map_err(|m| (k.to_string(), m))?;
        }
        check_steps(self.steps)?;
        if let Some(i) = &self.integrator {
            if let Err(WalkError::Invalid {
                name,
                value,
                reason,
            }) = i.validate()
            {
                return Err((format!("integrator.{name}"), format!("{value} {reason}")));
            }
        }
        Ok(())
    }

    /// Parse and check TOML text; `origin` names the source in errors (a file name).
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self, ParamsError> {
        let p: WalkParams = toml::from_str(text).map_err(|e| match diagnose(text) {
            // The tagged tables are parsed from a buffer, so serde's type errors there do not
            // name the key: find it ourselves.
            Some((key, message)) => ParamsError::Invalid {
                path: origin.to_path_buf(),
                key,
                message,
            },
            None => ParamsError::Parse {
                path: origin.to_path_buf(),
                message: e.to_string().trim_end().to_string(),
            },
        })?;
        let check = p.check();
        checked(p, origin, check)
    }

    /// Read and check a parameters file.
    pub fn read(path: &Path) -> Result<Self, ParamsError> {
        Self::from_toml(&read_file(path)?, path)
    }

    /// The TOML text of the set (with a comment header).
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("parameters serialise to TOML");
        format!(
            "# biped walk parameters (`biped walk --params FILE`); q0 in rad, dq0 in rad/s,\n\
             # controller gains in Table 1's units (N·m/rad, N·m·s/rad), alpha in rad.\n{body}"
        )
    }

    /// Write the set to `path` (checked first).
    pub fn write(&self, path: &Path) -> Result<(), ParamsError> {
        checked((), path, self.check())?;
        write_file(path, &self.to_toml())
    }
}

/// The rule of an optional `steps` key: `1 ≤ steps ≤ MAX_STEPS`, as for `--steps`.
pub fn check_steps(steps: Option<usize>) -> Result<(), (String, String)> {
    match steps {
        Some(0) => Err(("steps".into(), "must be at least 1".into())),
        Some(n) if n > MAX_STEPS => Err((
            "steps".into(),
            format!("{n} is more than the {MAX_STEPS} steps a walk may have"),
        )),
        _ => Ok(()),
    }
}

/// The text of a parameters file: at most [`MAX_FILE_BYTES`] (1 MiB) of UTF-8.
pub fn read_file(path: &Path) -> Result<String, ParamsError> {
    let bytes = read_bounded(path, "a parameters file").map_err(|source| ParamsError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    text_of(bytes, path)
}

/// The bytes of the file `path`, at most [`MAX_FILE_BYTES`]: a larger file is an
/// `InvalidData` error that says what (`a parameters file`) may hold no more.
pub fn read_bounded(path: &Path, what: &str) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {MAX_FILE_BYTES} bytes, the most {what} may hold"),
        ));
    }
    Ok(bytes)
}

/// `bytes` as text; an error names `origin` and the line of the first byte that is not UTF-8.
pub fn text_of(bytes: Vec<u8>, origin: &Path) -> Result<String, ParamsError> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = 1 + before.iter().filter(|b| **b == b'\n').count();
        let column = 1 + before.iter().rev().take_while(|b| **b != b'\n').count();
        ParamsError::Parse {
            path: origin.to_path_buf(),
            message: format!("line {line}: not UTF-8 text (byte {column} of the line)"),
        }
    })
}

/// Writes a parameters file (atomically: [`crate::output::write_atomic`]).
pub fn write_file(path: &Path, text: &str) -> Result<(), ParamsError> {
    crate::output::write_atomic(path, text.as_bytes()).map_err(|source| ParamsError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// `value` when `check` passed, else the error naming `origin` and the offending key.
pub fn checked<T>(
    value: T,
    origin: &Path,
    check: Result<(), (String, String)>,
) -> Result<T, ParamsError> {
    check.map_err(|(key, message)| ParamsError::Invalid {
        path: origin.to_path_buf(),
        key,
        message,
    })?;
    Ok(value)
}

/// The numeric keys of the tagged tables (`[controller]`, `[integrator]`).
const NUMERIC_KEYS: [(&str, &[&str]); 2] = [
    ("controller", &["kp1", "kp2", "kd1", "kd2", "alpha"]),
    ("integrator", &["dt", "rtol", "atol"]),
];

/// A key of a tagged table whose value is not a number, or a table that is not a table.
fn diagnose(text: &str) -> Option<(String, String)> {
    let doc: toml::Table = text.parse().ok()?;
    for (section, keys) in NUMERIC_KEYS {
        match doc.get(section) {
            None => {}
            Some(toml::Value::Table(t)) => {
                for (k, v) in t {
                    let number = matches!(v, toml::Value::Float(_) | toml::Value::Integer(_));
                    if keys.contains(&k.as_str()) && !number {
                        return Some((
                            format!("{section}.{k}"),
                            format!("expected a number, got a {} ({v})", v.type_str()),
                        ));
                    }
                }
                if !t.contains_key("kind") {
                    return Some((format!("{section}.kind"), "missing".into()));
                }
            }
            Some(v) => {
                return Some((
                    section.to_string(),
                    format!("expected a table `[{section}]`, got a {}", v.type_str()),
                ))
            }
        }
    }
    None
}

/// A parameters file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The file cannot be read.
    #[error("cannot read parameters file {}: {source}", path.display())]
    Read {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The file cannot be written.
    #[error("cannot write parameters file {}: {source}", path.display())]
    Write {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Not valid TOML, a missing or unknown key, or a value of the wrong type (the message
    /// names the key and the line).
    #[error("parameters file {}: {message}", path.display())]
    Parse {
        /// File.
        path: PathBuf,
        /// The TOML parser's message.
        message: String,
    },
    /// A value out of its domain.
    #[error("parameters file {}: key `{key}`: {message}", path.display())]
    Invalid {
        /// File.
        path: PathBuf,
        /// Key, e.g. `controller.kp1` or `q0[2]`.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// The quantity a Table 1 row was tuned for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// Steady velocity (m/s).
    Velocity,
    /// Steady step frequency (Hz).
    Frequency,
    /// Steady step length (m).
    StepLength,
}

impl Criterion {
    /// The criterion's steady value in `m`.
    pub fn measure(self, m: &Metrics) -> f64 {
        match self {
            Criterion::Velocity => m.steady.velocity,
            Criterion::Frequency => m.steady.frequency,
            Criterion::StepLength => m.steady.step_length,
        }
    }

    /// Unit of the criterion.
    pub fn unit(self) -> &'static str {
        match self {
            Criterion::Velocity => "m/s",
            Criterion::Frequency => "Hz",
            Criterion::StepLength => "m",
        }
    }

    /// Name as in the preset names (`velocity`, `frequency`, `step-length`).
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Velocity => "velocity",
            Criterion::Frequency => "frequency",
            Criterion::StepLength => "step-length",
        }
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A row of the report's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Preset name, e.g. `velocity-0.9`.
    pub name: &'static str,
    /// What the row was tuned for.
    pub criterion: Criterion,
    /// The row's label value (its claimed steady value of the criterion).
    pub target: f64,
    /// q0 (rad).
    pub q0: [f64; 3],
    /// q̇0 (rad/s).
    pub dq0: [f64; 3],
    /// `(k1P, k2P, k1D, k2D, α)`.
    pub gains: [f64; 5],
}

impl Row {
    /// The row as a parameter set (named, no optional settings).
    pub fn params(&self) -> WalkParams {
        WalkParams {
            name: Some(self.name.to_string()),
            description: Some(format!(
                "report Table 1, standard controller, {} {}",
                self.criterion, self.target
            )),
            ..WalkParams::new(self.q0, self.dq0, ControllerParams::standard(self.gains))
        }
    }
}

/// Table 1 of the report, in its order. Note that the report lists identical parameters for
/// `velocity-0.2` and `frequency-0.7`, and for `frequency-3.7` and `step-length-0.21`.
pub const TABLE_1: [Row; 6] = [
    Row {
        name: "velocity-0.2",
        criterion: Criterion::Velocity,
        target: 0.2,
        q0: [-0.284, 0.345, 0.005],
        dq0: [0.759, -0.323, 2.11],
        gains: [476.0, 160.0, 72.0, 7.45, 0.0016],
    },
    Row {
        name: "velocity-0.9",
        criterion: Criterion::Velocity,
        target: 0.9,
        q0: [-0.371, 0.382, 0.129],
        dq0: [0.607, -1.162, 3.857],
        gains: [352.0, 179.0, 80.0, 4.65, 0.194],
    },
    Row {
        name: "frequency-0.7",
        criterion: Criterion::Frequency,
        target: 0.7,
        q0: [-0.284, 0.345, 0.005],
        dq0: [0.759, -0.323, 2.11],
        gains: [476.0, 160.0, 72.0, 7.45, 0.0016],
    },
    Row {
        name: "frequency-3.7",
        criterion: Criterion::Frequency,
        target: 3.7,
        q0: [-0.168, 0.260, -0.014],
        dq0: [1.85, 1.356, 0.034],
        gains: [304.0, 189.0, 134.0, -0.05, -0.183],
    },
    Row {
        name: "step-length-0.21",
        criterion: Criterion::StepLength,
        target: 0.21,
        q0: [-0.168, 0.260, -0.014],
        dq0: [1.85, 1.356, 0.034],
        gains: [304.0, 189.0, 134.0, -0.05, -0.183],
    },
    Row {
        name: "step-length-0.4",
        criterion: Criterion::StepLength,
        target: 0.4,
        q0: [-0.037, -0.610, 0.00],
        dq0: [0.00, 0.156, 5.79],
        gains: [244.0, 269.0, 53.4, 6.51, 0.156],
    },
];

/// The default row of `biped walk`.
pub const DEFAULT_ROW: &str = "velocity-0.9";

/// The Table 1 row named `name`.
pub fn row(name: &str) -> Option<&'static Row> {
    TABLE_1.iter().find(|r| r.name == name)
}

/// Names of the Table 1 rows.
pub fn row_names() -> Vec<&'static str> {
    TABLE_1.iter().map(|r| r.name).collect()
}

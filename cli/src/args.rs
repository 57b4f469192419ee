//! Parsing of command-line values shared by the subcommands.

use anyhow::{bail, Context, Result};
use biped_control::files::KindError;
use nalgebra::SVector;
use std::path::Path;

/// Parses `a,b,c` into a vector of N finite numbers; `flag` names the option in errors.
pub fn vector<const N: usize>(flag: &str, text: &str) -> Result<SVector<f64, N>> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!(
            "{flag}: expected {N} comma-separated numbers, got {} in `{text}`",
            parts.len()
        );
    }
    let mut v = SVector::<f64, N>::zeros();
    for (i, p) in parts.iter().enumerate() {
        let x: f64 = p
            .parse()
            .with_context(|| format!("{flag}: `{p}` is not a number"))?;
        if !x.is_finite() {
            bail!("{flag}: value {} is not finite (`{p}`)", i + 1);
        }
        v[i] = x;
    }
    Ok(v)
}

/// Resolves `--model`: a generated model's name, or a model file whose parameters equal
/// those of a generated model. Returns the model's name.
pub fn model(arg: Option<&str>) -> Result<&'static str> {
    model_from("--model", arg)
}

/// [`model`] for a value that came from `origin` (a flag, or a key of a file), which the
/// errors name.
pub fn model_from(origin: &str, arg: Option<&str>) -> Result<&'static str> {
    biped_app::model::resolve(arg).map_err(|e| anyhow::anyhow!(e.message(origin)))
}

/// Reads a standard-controller parameters file given to `flag` of `command`; a file of the
/// iLQR controller's kind is named as such, with the commands that read it.
pub fn standard_params(flag: &str, command: &str, path: &Path) -> Result<biped_sim::WalkParams> {
    biped_control::files::read_standard(path).map_err(|e| kind_error(flag, command, e))
}

/// Reads an iLQR controller parameters file given to `flag` of `command`; a file of the
/// standard controller's kind is named as such, with the commands that read it.
pub fn ilqr_params(
    flag: &str,
    command: &str,
    path: &Path,
) -> Result<biped_control::walking::IlqrParams> {
    biped_control::files::read_ilqr(path).map_err(|e| kind_error(flag, command, e))
}

fn kind_error(flag: &str, command: &str, e: KindError) -> anyhow::Error {
    match e {
        KindError::Params(e) => anyhow::Error::from(e).context(flag.to_string()),
        KindError::OtherKind { path, found } => {
            anyhow::anyhow!(other_kind(flag, command, &path, found))
        }
    }
}

pub use biped_app::error::other_kind;

/// A clap value parser of whole numbers in `min..=max`, whose errors state the rule (clap's
/// own says only "invalid digit found in string" for `-1`).
pub fn whole_in(
    min: u64,
    max: u64,
) -> impl Fn(&str) -> std::result::Result<u64, String> + Clone + Send + Sync + 'static {
    move |text: &str| {
        let rule = if max == u64::MAX {
            format!("a whole number >= {min}")
        } else {
            format!("a whole number from {min} to {max}")
        };
        let v: i128 = text
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not {rule}"))?;
        if v < i128::from(min) || v > i128::from(max) {
            return Err(format!("must be {rule}, got {v}"));
        }
        Ok(v as u64)
    }
}

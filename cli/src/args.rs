//! Parsing of command-line values shared by the subcommands.

use anyhow::{bail, Context, Result};
use biped_dynamics::Model;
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
    let Some(arg) = arg else {
        return Ok(<biped_dynamics::DefaultModel as biped_dynamics::Model>::NAME);
    };
    if let Some(name) = biped_dynamics::MODELS.iter().find(|m| **m == arg) {
        return Ok(name);
    }
    let path = Path::new(arg);
    if !path.exists() {
        bail!(
            "--model: `{arg}` is neither a generated model ({}) nor an existing model file",
            biped_dynamics::MODELS.join(", ")
        );
    }
    let params = biped_codegen::ModelParams::from_file(path)?;
    for name in biped_dynamics::MODELS {
        let p = biped_dynamics::with_model!(*name, M => M::PARAMS).expect("listed model");
        if p.masses == params.m && p.lengths == params.l && p.gravity == params.g {
            return Ok(name);
        }
    }
    bail!(
        "--model {arg}: its parameters match no generated model ({}); put the file under model/ \
         and rebuild so that `cargo build` generates its dynamics",
        biped_dynamics::MODELS.join(", ")
    )
}

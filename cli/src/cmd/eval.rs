//! `biped eval`: the dynamics terms at one state (report eq 18), computed by biped_app's
//! `EvalRequest`.

use crate::{args, output};
use anyhow::Result;
use biped_app::eval::EvalRequest;
use nalgebra::SVector;

#[derive(clap::Args)]
pub struct Args {
    /// Joint angles q1,q2,q3 in rad (stance leg, swing leg, torso; from the vertical).
    #[arg(long, allow_hyphen_values = true, value_name = "Q1,Q2,Q3")]
    q: String,
    /// Joint velocities in rad/s.
    #[arg(long, allow_hyphen_values = true, value_name = "D1,D2,D3")]
    dq: String,
    /// Hip torques u1,u2 in N·m.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "U1,U2",
        default_value = "0,0"
    )]
    u: String,
    /// A generated model's name or model file (default: three_link).
    #[arg(long, value_name = "FILE")]
    model: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let request = EvalRequest {
        q: array(args::vector("--q", &a.q)?),
        dq: array(args::vector("--dq", &a.dq)?),
        u: Some(array(args::vector("--u", &a.u)?)),
        model: a.model,
    };
    let r = request.run()?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&r)?)?;
        return Ok(());
    }
    outln!("model {} ({})", r.model, r.source)?;
    outln!("M(q) =\n{}", output::table(&r.m))?;
    outln!("C(q, q̇) =\n{}", output::table(&r.c))?;
    outln!("G(q) =\n{}", output::table(&[r.g]))?;
    outln!("B =\n{}", output::table(&r.b))?;
    outln!("q̈ = M⁻¹(B u − C q̇ − G) =\n{}", output::table(&[r.ddq]))?;
    outln!(
        "kinetic energy T = {:.6} J, potential energy V = {:.6} J",
        r.kinetic,
        r.potential
    )?;
    outln!(
        "swing foot (x, z) = ({:.6}, {:.6}) m, hip (x, z) = ({:.6}, {:.6}) m",
        r.r_swf[0],
        r.r_swf[1],
        r.r_hip[0],
        r.r_hip[1]
    )?;
    Ok(())
}

/// The entries of a parsed vector.
pub(crate) fn array<const N: usize>(v: SVector<f64, N>) -> [f64; N] {
    std::array::from_fn(|i| v[i])
}

//! `biped eval`: the dynamics terms at one state (report eq 18).

use crate::{args, output};
use anyhow::Result;
use biped_dynamics::dynamics::{actuation, forward_dynamics};
use biped_dynamics::model::point;
use biped_dynamics::{with_model, Model, Trig};
use nalgebra::{Vector2, Vector3};
use serde_json::json;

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
    let q: Vector3<f64> = args::vector("--q", &a.q)?;
    let dq: Vector3<f64> = args::vector("--dq", &a.dq)?;
    let u: Vector2<f64> = args::vector("--u", &a.u)?;
    let name = args::model(a.model.as_deref())?;
    with_model!(name, M => report::<M>(&q, &dq, &u, a.json)).expect("resolved model")
}

fn report<M: Model>(
    q: &Vector3<f64>,
    dq: &Vector3<f64>,
    u: &Vector2<f64>,
    as_json: bool,
) -> Result<()> {
    let tr = Trig::new(q);
    let m = M::mass_matrix(&tr);
    let c = M::coriolis(&tr, dq);
    let g = M::gravity(&tr);
    let b = actuation();
    let ddq = forward_dynamics::<M>(q, dq, u);
    let t = M::kinetic_energy(&tr, dq);
    let v = M::potential_energy(&tr);
    let pts = M::points(&tr);
    let (swf, hip) = (pts[point::SWING_FOOT], pts[point::HIP]);
    if as_json {
        let j = json!({
            "model": M::NAME,
            "M": output::rows(&m), "C": output::rows(&c), "G": output::vec(&g),
            "B": output::rows(&b), "ddq": output::vec(&ddq),
            "kinetic": t, "potential": v,
            "r_swf": output::vec(&swf), "r_hip": output::vec(&hip),
        });
        outln!("{}", serde_json::to_string_pretty(&j)?)?;
    } else {
        outln!("model {} ({})", M::NAME, M::SOURCE)?;
        outln!("M(q) =\n{}", output::text(&m))?;
        outln!("C(q, q̇) =\n{}", output::text(&c))?;
        outln!("G(q) =\n{}", output::text(&g.transpose()))?;
        outln!("B =\n{}", output::text(&b))?;
        outln!(
            "q̈ = M⁻¹(B u − C q̇ − G) =\n{}",
            output::text(&ddq.transpose())
        )?;
        outln!("kinetic energy T = {t:.6} J, potential energy V = {v:.6} J")?;
        outln!(
            "swing foot (x, z) = ({:.6}, {:.6}) m, hip (x, z) = ({:.6}, {:.6}) m",
            swf[0],
            swf[1],
            hip[0],
            hip[1]
        )?;
    }
    Ok(())
}

//! Dynamics of the three-link planar biped, generated at build time from `model/*.toml`
//! (see `biped-codegen`), with the hand-written runtime around it.
//!
//! Coordinates follow the report: q1 stance leg, q2 swing leg, q3 torso, absolute angles
//! from the vertical, positive towards +x; the stance foot is the origin, z up.

#[path = "../generated/mod.rs"]
pub mod generated;

pub mod dynamics;
pub mod ldlt;
pub mod model;
pub mod trig;

pub use generated::MODELS;
pub use model::{Model, Params};
pub use trig::Trig;

/// The default model, `model/three_link.toml`.
pub type DefaultModel = generated::ThreeLink;

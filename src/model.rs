//! The interface every generated model implements.

use crate::trig::Trig;
use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};

/// Physical parameters of a generated model, as read from its model file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Stance-leg, swing-leg and torso point masses, kg.
    pub masses: [f64; 3],
    /// Stance-leg, swing-leg and torso lengths, m.
    pub lengths: [f64; 3],
    /// Gravitational acceleration, m/s².
    pub gravity: f64,
}

/// Symbolically derived quantities of one biped, emitted into `generated/` by
/// `biped-codegen`. Coordinates are q = (q1, q2, q3): stance-leg, swing-leg and torso angles
/// from the vertical (report eqs 1–12). Every function takes the shared trigonometry of q
/// ([`Trig`]) so that sin/cos are evaluated once per state.
pub trait Model: Copy + Default + Send + Sync + std::fmt::Debug + 'static {
    /// The model's name, its file stem under `model/`.
    const NAME: &'static str;
    /// The model file the code was generated from.
    const SOURCE: &'static str;
    const PARAMS: Params;

    fn mass_matrix(tr: &Trig) -> Matrix3<f64>;
    fn coriolis(tr: &Trig, dq: &Vector3<f64>) -> Matrix3<f64>;
    fn gravity(tr: &Trig) -> Vector3<f64>;
    fn bias(tr: &Trig, dq: &Vector3<f64>) -> Vector3<f64>;
    fn mass_and_bias(tr: &Trig, dq: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>);
    fn inverse_dynamics_partials(
        tr: &Trig,
        dq: &Vector3<f64>,
        ddq: &Vector3<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>);
    fn impact_minus(tr: &Trig) -> Matrix3<f64>;
    fn impact_plus(tr: &Trig) -> Matrix3<f64>;
    fn points(tr: &Trig) -> [Vector2<f64>; 6];
    fn point_jacobians(tr: &Trig) -> [Matrix2x3<f64>; 6];
    fn swing_foot(tr: &Trig) -> Vector2<f64>;
    fn swing_foot_jacobian(tr: &Trig) -> Matrix2x3<f64>;
    fn swing_foot_hessian(tr: &Trig) -> [Matrix3<f64>; 2];
    fn kinetic_energy(tr: &Trig, dq: &Vector3<f64>) -> f64;
    fn potential_energy(tr: &Trig) -> f64;
}

/// Indices into [`Model::points`].
pub mod point {
    pub const R1: usize = 0;
    pub const R2: usize = 1;
    pub const R3: usize = 2;
    pub const HIP: usize = 3;
    pub const TORSO: usize = 4;
    pub const SWING_FOOT: usize = 5;
    pub const NAMES: [&str; 6] = ["r1", "r2", "r3", "hip", "torso", "swing_foot"];
}

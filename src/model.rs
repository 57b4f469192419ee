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
    /// Masses, lengths and gravity the code was generated with.
    const PARAMS: Params;

    /// Mass matrix M(q) of eq 18, ∂²T/∂q̇².
    fn mass_matrix(tr: &Trig) -> Matrix3<f64>;
    /// Coriolis matrix C(q, q̇) of eq 18 in Christoffel form (Ṁ − 2C skew-symmetric).
    fn coriolis(tr: &Trig, dq: &Vector3<f64>) -> Matrix3<f64>;
    /// Gravity vector G(q) = ∂V/∂q of eq 18.
    fn gravity(tr: &Trig) -> Vector3<f64>;
    /// Bias forces h(q, q̇) = C(q, q̇) q̇ + G(q).
    fn bias(tr: &Trig, dq: &Vector3<f64>) -> Vector3<f64>;
    /// M(q) and h(q, q̇) = C q̇ + G together, sharing subexpressions.
    fn mass_and_bias(tr: &Trig, dq: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>);
    /// ∂ID/∂q and ∂ID/∂q̇ of the inverse dynamics ID = M(q) q̈ + C(q, q̇) q̇ + G(q).
    fn inverse_dynamics_partials(
        tr: &Trig,
        dq: &Vector3<f64>,
        ddq: &Vector3<f64>,
    ) -> (Matrix3<f64>, Matrix3<f64>);
    /// A₋(q⁻) of eqs 22–24: angular momenta before impact, H⁻ = A₋ q̇⁻.
    fn impact_minus(tr: &Trig) -> Matrix3<f64>;
    /// A₊(q⁺) of eqs 25–27: angular momenta after impact, H⁺ = A₊ q̇⁺.
    fn impact_plus(tr: &Trig) -> Matrix3<f64>;
    /// ∂(A₋(q) q̇)/∂q: the q-dependence of the pre-impact momenta H⁻ = A₋ q̇ at fixed q̇
    /// (eqs 22–24); entry (i, j) is ∂H⁻ᵢ/∂qⱼ.
    fn impact_minus_partial(tr: &Trig, dq: &Vector3<f64>) -> Matrix3<f64>;
    /// ∂(A₊(q) q̇)/∂q: the q-dependence of the post-impact momenta H⁺ = A₊ q̇ at fixed q̇
    /// (eqs 25–27); entry (i, j) is ∂H⁺ᵢ/∂qⱼ.
    fn impact_plus_partial(tr: &Trig, dq: &Vector3<f64>) -> Matrix3<f64>;
    /// Points of eqs 1–12: r1, r2, r3, hip, torso, swing foot (stance foot at the origin),
    /// indexed by [`point`].
    fn points(tr: &Trig) -> [Vector2<f64>; 6];
    /// ∂r/∂q of the points of eqs 1–12 (eq 13), in the order of [`Model::points`].
    fn point_jacobians(tr: &Trig) -> [Matrix2x3<f64>; 6];
    /// Swing-foot position (x_swf, z_swf) of eqs 9–10.
    fn swing_foot(tr: &Trig) -> Vector2<f64>;
    /// ∂r_swf/∂q.
    fn swing_foot_jacobian(tr: &Trig) -> Matrix2x3<f64>;
    /// ∂²x_swf/∂q² and ∂²z_swf/∂q², the second-order terms of a full-Newton foot cost.
    fn swing_foot_hessian(tr: &Trig) -> [Matrix3<f64>; 2];
    /// Kinetic energy T of eq 14.
    fn kinetic_energy(tr: &Trig, dq: &Vector3<f64>) -> f64;
    /// Potential energy V of eq 15.
    fn potential_energy(tr: &Trig) -> f64;
}

/// Indices into [`Model::points`].
pub mod point {
    /// r1, the mass point at the middle of the stance leg.
    pub const R1: usize = 0;
    /// r2, the mass point at the middle of the swing leg.
    pub const R2: usize = 1;
    /// r3, the torso's mass point, half-way up the torso.
    pub const R3: usize = 2;
    /// The hip, where the legs and the torso meet.
    pub const HIP: usize = 3;
    /// The top of the torso.
    pub const TORSO: usize = 4;
    /// The swing foot (eqs 9–10).
    pub const SWING_FOOT: usize = 5;
    /// Names of the points, in index order.
    pub const NAMES: [&str; 6] = ["r1", "r2", "r3", "hip", "torso", "swing_foot"];
}

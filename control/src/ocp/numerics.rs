//! Per-node numerics: the trigonometry, `M(q)`, the bias and the adjugate of `M`, computed
//! once by `calc` and reused by `calc_diff` at the same point.

use biped_dynamics::dynamics::{split_state, torque};
use biped_dynamics::model::point;
use biped_dynamics::{Model, SymInverse3, Trig};
use nalgebra::{Matrix3, Vector3};

use super::{Control, State};

/// Quantities of `calc` reused by `calc_diff` at the same `(x, u)`.
#[derive(Clone, Copy, Debug)]
pub struct DynamicsCache {
    pub(super) x: State,
    pub(super) u: Control,
    pub(super) valid: bool,
    pub(super) tr: Trig,
    pub(super) minv: SymInverse3,
    pub(super) ddq: Vector3<f64>,
}

impl DynamicsCache {
    /// A cache that holds no point yet (`calc_diff` recomputes it).
    pub fn empty() -> Self {
        Self {
            x: State::zeros(),
            u: Control::zeros(),
            valid: false,
            tr: Trig::new(&Vector3::zeros()),
            minv: SymInverse3::new(&Matrix3::identity()),
            ddq: Vector3::zeros(),
        }
    }

    #[inline(always)]
    pub(super) fn compute<M: Model>(x: &State, u: &Control, hip_force: f64) -> Self {
        Self::with_numerator::<M>(x, u, hip_force).0
    }

    /// The cache at `(x, u)` and `n = adj(M) (B u + J_hip,xᵀ F − h)`, the numerator of
    /// `q̈ = n / det M`.
    #[inline(always)]
    pub(super) fn with_numerator<M: Model>(
        x: &State,
        u: &Control,
        hip_force: f64,
    ) -> (Self, Vector3<f64>) {
        let (q, dq) = split_state(x);
        let tr = Trig::new_low_latency(&q);
        let (mm, h) = M::mass_and_bias(&tr, &dq);
        let minv = SymInverse3::new(&mm);
        let mut tau = torque(u);
        if hip_force != 0.0 {
            tau += M::point_jacobians(&tr)[point::HIP].row(0).transpose() * hip_force;
        }
        let n = minv.adj_times(&(tau - h));
        let cache = Self {
            x: *x,
            u: *u,
            valid: true,
            tr,
            minv,
            ddq: n * minv.inv_det,
        };
        (cache, n)
    }

    /// Joint accelerations `q̈` at the cached point.
    #[inline]
    pub fn ddq(&self) -> &Vector3<f64> {
        &self.ddq
    }
}

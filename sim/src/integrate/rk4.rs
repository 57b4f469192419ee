//! Classic fourth-order Runge–Kutta, report §2.5.3.

use nalgebra::SVector;

use super::Rhs;

/// One classic RK4 step of size `h` (four evaluations of `f`).
#[inline(always)]
pub fn rk4_step<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let half = 0.5 * h;
    let k1 = f.eval(t, x);
    let k2 = f.eval(t + half, &(x + k1 * half));
    let k3 = f.eval(t + half, &(x + k2 * half));
    let k4 = f.eval(t + h, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

//! Explicit (forward) Euler, report §2.5.1: `x_{k+1} = x_k + dt·f(t_k, x_k)`, order 1.

use nalgebra::SVector;

use super::Rhs;

/// One explicit Euler step of size `h` (one evaluation of `f`).
///
/// On the undamped oscillator the energy grows by the factor `1 + (ωh)²` every step, which is
/// the outward spiral of the report's Fig. 4.
#[inline(always)]
pub fn explicit_euler_step<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    x + f.eval(t, x) * h
}

//! Semi-implicit (symplectic) Euler, report §2.5.2, for second-order systems
//! `x = (q, v)`, `q̇ = v`, `v̇ = a(t, q, v)`:
//! `v_{k+1} = v_k + dt·a(t_k, q_k, v_k)`, `q_{k+1} = q_k + dt·v_{k+1}`. Order 1, symplectic:
//! on the undamped oscillator its energy error stays bounded.

use nalgebra::SVector;

use super::Rhs;

/// One semi-implicit Euler step of size `h` (one evaluation of `f`).
///
/// `q` is the first `N/2` entries of `x`, `v` the last `N/2`; only the second half of `f`
/// (the acceleration `a`) is used, the first half being assumed to equal `v`. `N` must be even
/// (checked at compile time).
#[inline(always)]
pub fn semi_implicit_euler_step<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    const {
        assert!(
            N.is_multiple_of(2),
            "semi-implicit Euler needs x = (q, v) with an even N"
        )
    };
    semi_implicit_unchecked(f, t, x, h)
}

/// [`semi_implicit_euler_step`] without the compile-time check (the runtime driver checks `N`).
#[inline(always)]
pub(crate) fn semi_implicit_unchecked<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    semi_implicit_with_quadratures(f, t, x, h, 0)
}

/// Semi-implicit Euler on `x = (q, v, w)`: the first `N − n_quad` entries are `(q, v)` (halves
/// of equal size, as in [`semi_implicit_euler_step`]), the last `n_quad` entries are quadrature
/// states `ẇ = f_w(t, q, v)` (e.g. the work done by a controller), advanced by explicit Euler
/// with the same evaluation of `f` at the start of the step. One evaluation of `f`.
///
/// `N − n_quad` must be even (not checked here; [`FixedStep`](super::FixedStep) checks it).
#[inline(always)]
pub fn semi_implicit_with_quadratures<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
    n_quad: usize,
) -> SVector<f64, N> {
    let n = (N - n_quad) / 2;
    let dx = f.eval(t, x);
    let mut out = *x;
    for i in 0..n {
        let v_new = x[n + i] + h * dx[n + i];
        out[n + i] = v_new;
        out[i] = x[i] + h * v_new;
    }
    for i in 2 * n..N {
        out[i] = x[i] + h * dx[i];
    }
    out
}

//! Adaptive Dormand–Prince 5(4), a re-implementation of scipy's `solve_ivp(method="RK45")`
//! (report §2.5.4; the report integrates its walking model with it, §2.5).
//!
//! Like scipy: the 5th-order solution is propagated and the embedded 4th-order one estimates
//! the error; error norm `‖err / (atol + max(|x|, |x_new|)·rtol)‖_RMS`; scipy's initial step
//! selection; step factor `0.9·err^(−1/5)` limited to [0.2, 10] (no growth right after a
//! rejection); FSAL (6 evaluations per step); Shampine's 4th-order continuous extension (scipy's
//! `P` matrix) as dense output. Events are located on the dense output with Brent's method.

use nalgebra::SVector;

use super::events::{process_crossings, EventSet};
use super::{
    all_finite, brent, check_period, check_span, invalid, n_outputs, AbortCheck, Hooks,
    IntegrateError, Observer, Outcome, Rhs, Solution, Stats,
};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;

/// 5th-order weights (row 7 of the tableau: the method is FSAL).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];

/// Error weights `b̂ − b` over the 7 stages (scipy's `E`).
const E: [f64; 7] = [
    -71.0 / 57600.0,
    0.0,
    71.0 / 16695.0,
    -71.0 / 1920.0,
    17253.0 / 339200.0,
    -22.0 / 525.0,
    1.0 / 40.0,
];

/// Dense-output coefficients (scipy's `RK45.P`): `x(t_old + θh) = x_old + h·Σ_j Q_j θ^{j+1}`
/// with `Q = Kᵀ P`.
const P: [[f64; 4]; 7] = [
    [
        1.0,
        -8048581381.0 / 2820520608.0,
        8663915743.0 / 2820520608.0,
        -12715105075.0 / 11282082432.0,
    ],
    [0.0, 0.0, 0.0, 0.0],
    [
        0.0,
        131558114200.0 / 32700410799.0,
        -68118460800.0 / 10900136933.0,
        87487479700.0 / 32700410799.0,
    ],
    [
        0.0,
        -1754552775.0 / 470086768.0,
        14199869525.0 / 1410260304.0,
        -10690763975.0 / 1880347072.0,
    ],
    [
        0.0,
        127303824393.0 / 49829197408.0,
        -318862633887.0 / 49829197408.0,
        701980252875.0 / 199316789632.0,
    ],
    [
        0.0,
        -282668133.0 / 205662961.0,
        2019193451.0 / 616988883.0,
        -1453857185.0 / 822651844.0,
    ],
    [
        0.0,
        40617522.0 / 29380423.0,
        -110615467.0 / 29380423.0,
        69997945.0 / 29380423.0,
    ],
];

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
/// `−1 / (error estimator order + 1)`.
const ERROR_EXPONENT: f64 = -1.0 / 5.0;

/// Stages 2–7 of one step from `(t, x)` with `k[0] = f(t, x)`; returns the 5th-order solution
/// and leaves `k[6] = f(t + h, x_new)`.
#[inline(always)]
fn stages<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
    k: &mut [SVector<f64, N>; 7],
) -> SVector<f64, N> {
    k[1] = f.eval(t + C2 * h, &(x + k[0] * (A21 * h)));
    k[2] = f.eval(t + C3 * h, &(x + (k[0] * A31 + k[1] * A32) * h));
    k[3] = f.eval(
        t + C4 * h,
        &(x + (k[0] * A41 + k[1] * A42 + k[2] * A43) * h),
    );
    k[4] = f.eval(
        t + C5 * h,
        &(x + (k[0] * A51 + k[1] * A52 + k[2] * A53 + k[3] * A54) * h),
    );
    k[5] = f.eval(
        t + h,
        &(x + (k[0] * A61 + k[1] * A62 + k[2] * A63 + k[3] * A64 + k[4] * A65) * h),
    );
    let x_new = x + (k[0] * B[0] + k[2] * B[2] + k[3] * B[3] + k[4] * B[4] + k[5] * B[5]) * h;
    k[6] = f.eval(t + h, &x_new);
    x_new
}

/// Error estimate `h·Σ Eᵢ kᵢ` of a step.
#[inline(always)]
fn error_estimate<const N: usize>(k: &[SVector<f64, N>; 7], h: f64) -> SVector<f64, N> {
    (k[0] * E[0] + k[2] * E[2] + k[3] * E[3] + k[4] * E[4] + k[5] * E[5] + k[6] * E[6]) * h
}

/// scipy's error norm `‖err / (atol + max(|x|, |x_new|)·rtol)‖_RMS` (a zero scale counts as
/// exact if the error is 0 there, as infinite otherwise).
/// Only the first `n_err` entries count (the others are quadrature states).
#[inline(always)]
fn error_norm<const N: usize>(
    err: &SVector<f64, N>,
    x: &SVector<f64, N>,
    x_new: &SVector<f64, N>,
    rtol: f64,
    atol: f64,
    n_err: usize,
) -> f64 {
    let mut acc = 0.0;
    // Over the compile-time N (unrolled), skipping the quadratures.
    for i in 0..N {
        if i >= n_err {
            break;
        }
        let scale = atol + x[i].abs().max(x_new[i].abs()) * rtol;
        let r = if scale > 0.0 {
            err[i] / scale
        } else if err[i] == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        acc += r * r;
    }
    if n_err == 0 {
        return 0.0;
    }
    (acc / n_err as f64).sqrt()
}

/// One Dormand–Prince step, with everything needed for error control and dense output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Step<const N: usize> {
    /// Start time.
    pub t: f64,
    /// Step size.
    pub h: f64,
    /// Start state.
    pub x: SVector<f64, N>,
    /// 5th-order solution at `t + h`.
    pub x_new: SVector<f64, N>,
    /// Error estimate (5th minus embedded 4th-order solution, up to sign).
    pub err: SVector<f64, N>,
    /// The 7 stage derivatives; `k[6] = f(t + h, x_new)` (FSAL).
    pub k: [SVector<f64, N>; 7],
}

impl<const N: usize> Dopri5Step<N> {
    /// The step's 4th-order continuous extension.
    pub fn dense(&self) -> DenseStep<N> {
        DenseStep::new(self.t, self.h, self.x, &self.k)
    }
}

/// One Dormand–Prince 5(4) step of size `h` from `(t, x)` given `fx = f(t, x)` (6 evaluations).
///
/// Exposed for fixed-step use and convergence studies; [`Dopri5::solve`] is the adaptive driver.
#[inline]
pub fn dopri5_step<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    fx: &SVector<f64, N>,
    h: f64,
) -> Dopri5Step<N> {
    let mut k = [SVector::<f64, N>::zeros(); 7];
    k[0] = *fx;
    let x_new = stages(f, t, x, h, &mut k);
    let err = error_estimate(&k, h);
    Dopri5Step {
        t,
        h,
        x: *x,
        x_new,
        err,
        k,
    }
}

/// The dense output of one step: the quartic `x(t_old + θh) = x_old + h·Σ_j Q_j θ^{j+1}`,
/// `θ ∈ [0, 1]`, with `Q = Kᵀ P` (scipy's `RkDenseOutput`). Exact at both ends of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const N: usize> {
    t_old: f64,
    h: f64,
    x_old: SVector<f64, N>,
    q: [SVector<f64, N>; 4],
}

impl<const N: usize> DenseStep<N> {
    /// Interpolant of the step `[t_old, t_old + h]` from its stage derivatives `k`.
    #[inline]
    pub fn new(t_old: f64, h: f64, x_old: SVector<f64, N>, k: &[SVector<f64, N>; 7]) -> Self {
        let mut q = [SVector::<f64, N>::zeros(); 4];
        for (j, qj) in q.iter_mut().enumerate() {
            for (i, ki) in k.iter().enumerate() {
                if P[i][j] != 0.0 {
                    *qj += ki * P[i][j];
                }
            }
        }
        DenseStep { t_old, h, x_old, q }
    }

    /// Start of the step.
    pub fn t_start(&self) -> f64 {
        self.t_old
    }

    /// End of the step.
    pub fn t_end(&self) -> f64 {
        self.t_old + self.h
    }

    /// The interpolated state at `t` (meant for `t` within the step).
    #[inline]
    pub fn eval(&self, t: f64) -> SVector<f64, N> {
        let th = (t - self.t_old) / self.h;
        let q = &self.q;
        self.x_old + (q[0] + (q[1] + (q[2] + q[3] * th) * th) * th) * (th * self.h)
    }
}

/// scipy's `select_initial_step` for an order-4 error estimator (one evaluation of `f`).
///
/// `h0 = 0.01·‖x0‖/‖f0‖` (or 1e-6 if either is below 1e-5), capped at the interval; then with
/// `d2 = ‖f(t0 + h0, x0 + h0·f0) − f0‖/h0`, `h1 = (0.01 / max(‖f0‖, d2))^(1/5)` (or
/// `max(1e-6, 1e-3·h0)` if both are ≤ 1e-15); returns `min(100·h0, h1, t_end − t0, max_step)`.
/// Norms are RMS norms scaled by `atol + |x0|·rtol`.
#[allow(clippy::too_many_arguments)]
pub fn select_initial_step<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t0: f64,
    x0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    t_end: f64,
    max_step: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    initial_step(f, t0, x0, f0, t_end, max_step, rtol, atol, N)
}

/// RMS norm of `v / scale` over the first `n` entries (scipy's `norm(x) = ‖x‖₂ / √n`).
#[inline(always)]
fn scaled_rms<const N: usize>(v: &SVector<f64, N>, scale: &SVector<f64, N>, n: usize) -> f64 {
    let mut acc = 0.0;
    for i in 0..n {
        let r = v[i] / scale[i];
        acc += r * r;
    }
    (acc / n as f64).sqrt()
}

/// [`select_initial_step`] with norms over the first `n_err` entries only.
#[allow(clippy::too_many_arguments)]
fn initial_step<const N: usize, F: Rhs<N>>(
    f: &mut F,
    t0: f64,
    x0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    t_end: f64,
    max_step: f64,
    rtol: f64,
    atol: f64,
    n_err: usize,
) -> f64 {
    let interval = (t_end - t0).abs();
    if interval == 0.0 {
        return 0.0;
    }
    if n_err == 0 {
        return f64::INFINITY.min(interval).min(max_step);
    }
    let scale = x0.map(|v| atol + v.abs() * rtol);
    let d0 = scaled_rms(x0, &scale, n_err);
    let d1 = scaled_rms(f0, &scale, n_err);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(interval);
    let x1 = x0 + f0 * h0;
    let f1 = f.eval(t0 + h0, &x1);
    let d2 = scaled_rms(&(f1 - f0), &scale, n_err) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / 5.0)
    };
    (100.0 * h0).min(h1).min(interval).min(max_step)
}

/// Adaptive Dormand–Prince 5(4) integrator, scipy `RK45` semantics (see the module docs).
///
/// Integration is forward in time. Defaults: no `max_step` bound, scipy's initial step, event
/// tolerance 1e-12 s. `rtol` values below `100·ε` are raised to `100·ε`, as scipy does.
///
/// **Quadrature states** ([`with_quadratures`](Self::with_quadratures)): the last `k` entries
/// of the state may be declared quadratures (e.g. the work done by the motors, integrated
/// alongside the motion). They are integrated by the same stages but excluded from the error
/// norm and the initial-step selection (SUNDIALS' `errconQ = false`), so the steps taken are
/// exactly those of the run without them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    rtol: f64,
    atol: f64,
    max_step: f64,
    first_step: Option<f64>,
    event_tol: f64,
    n_quad: usize,
    max_evals: usize,
}

impl Dopri5 {
    /// Relative and absolute tolerances: `rtol` finite and > 0, `atol` finite and ≥ 0.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, IntegrateError> {
        if !(rtol.is_finite() && rtol > 0.0) {
            return Err(invalid("rtol", rtol, "must be finite and > 0"));
        }
        if !(atol.is_finite() && atol >= 0.0) {
            return Err(invalid("atol", atol, "must be finite and >= 0"));
        }
        Ok(Dopri5 {
            rtol: rtol.max(100.0 * f64::EPSILON),
            atol,
            max_step: f64::INFINITY,
            first_step: None,
            event_tol: 1e-12,
            n_quad: 0,
            max_evals: usize::MAX,
        })
    }

    /// A budget of right-hand-side evaluations per run (default: none): a step attempt whose
    /// 6 evaluations would take the count past `max_evals` is not made, and the run ends with
    /// [`Outcome::BudgetExhausted`] at the last accepted state. The 2 evaluations of the start
    /// are always made.
    pub fn with_max_evaluations(mut self, max_evals: usize) -> Self {
        self.max_evals = max_evals;
        self
    }

    /// The budget of right-hand-side evaluations per run (`usize::MAX`: none).
    pub fn max_evaluations(&self) -> usize {
        self.max_evals
    }

    /// Declare the last `n_quad` state entries quadrature states, excluded from error control
    /// (see the type's docs). Checked against the state dimension when solving.
    pub fn with_quadratures(mut self, n_quad: usize) -> Self {
        self.n_quad = n_quad;
        self
    }

    /// Number of trailing quadrature states.
    pub fn quadratures(&self) -> usize {
        self.n_quad
    }

    /// Upper bound on the step size (> 0; `f64::INFINITY` for none).
    pub fn with_max_step(mut self, max_step: f64) -> Result<Self, IntegrateError> {
        if max_step.is_nan() || max_step <= 0.0 {
            return Err(invalid("max_step", max_step, "must be > 0"));
        }
        self.max_step = max_step;
        Ok(self)
    }

    /// First step size instead of scipy's selection (finite, > 0; capped at the interval).
    pub fn with_first_step(mut self, h: f64) -> Result<Self, IntegrateError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(invalid("first_step", h, "must be finite and > 0"));
        }
        self.first_step = Some(h);
        Ok(self)
    }

    /// Absolute time tolerance of event location on the dense output (finite, > 0).
    /// The located time is within `event_tol + 4ε·|t|` of the interpolant's root.
    pub fn with_event_tol(mut self, tol: f64) -> Result<Self, IntegrateError> {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(invalid("event_tol", tol, "must be finite and > 0"));
        }
        self.event_tol = tol;
        Ok(self)
    }

    /// Relative tolerance in use.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// Absolute tolerance.
    pub fn atol(&self) -> f64 {
        self.atol
    }

    /// Integrate `f` from `(t0, x0)` to `t_end` with the given hooks.
    ///
    /// After every accepted step: event values at the step end are compared with the previous
    /// ones; each crossing is located on the dense output and recorded in time order, and the
    /// first terminal one ends the run at the event time and interpolated state. Then the
    /// observer receives every output time reached (dense output), then the abort check sees
    /// the step-end state. A non-finite trial step is rejected (step × 0.2); if that shrinks the
    /// step below 10 ulp, the run ends with [`Outcome::NonFinite`] at the last finite state.
    /// Errors only for invalid arguments.
    pub fn solve<const N: usize, const M: usize, F, E, A, O>(
        &self,
        mut f: F,
        t0: f64,
        x0: SVector<f64, N>,
        t_end: f64,
        mut hooks: Hooks<E, A, O>,
    ) -> Result<Solution<N>, IntegrateError>
    where
        F: Rhs<N>,
        E: EventSet<N, M>,
        A: AbortCheck<N>,
        O: Observer<N>,
    {
        check_span(t0, t_end)?;
        if self.n_quad > N {
            return Err(IntegrateError::TooManyQuadratures {
                n_quad: self.n_quad,
                n: N,
            });
        }
        let n_err = N - self.n_quad;
        let period = hooks.output_period;
        if O::ACTIVE {
            check_period(period)?;
        }
        let (rtol, atol) = (self.rtol, self.atol);
        let mut stats = Stats::default();
        let mut last_event = None;
        let mut n_events = 0usize;
        macro_rules! finish {
            ($t:expr, $x:expr, $outcome:expr) => {
                return Ok(Solution {
                    t: $t,
                    x: $x,
                    outcome: $outcome,
                    last_event,
                    n_events,
                    stats,
                })
            };
        }

        if !all_finite(&x0) {
            finish!(t0, x0, Outcome::NonFinite { t_fail: t0 });
        }
        let mut k = [SVector::<f64, N>::zeros(); 7];
        let mut g_old = [0.0; M];
        if M > 0 {
            g_old = hooks.events.values(t0, &x0);
            stats.n_event_evals += 1;
        }
        let n_out = if O::ACTIVE {
            n_outputs(t_end - t0, period)
        } else {
            0
        };
        let mut next_out: u64 = 0;
        if O::ACTIVE {
            hooks.observer.observe(t0, &x0);
            next_out = 1;
        }
        if t_end == t0 {
            finish!(t0, x0, Outcome::Completed);
        }
        k[0] = f.eval(t0, &x0);
        stats.n_rhs += 1;
        if !all_finite(&k[0]) {
            finish!(t0, x0, Outcome::NonFinite { t_fail: t0 });
        }
        let mut h_abs = match self.first_step {
            Some(h) => h.min(t_end - t0),
            None => {
                stats.n_rhs += 1;
                initial_step(
                    &mut f,
                    t0,
                    &x0,
                    &k[0],
                    t_end,
                    self.max_step,
                    rtol,
                    atol,
                    n_err,
                )
            }
        };

        let mut t = t0;
        let mut x = x0;
        while t < t_end {
            let min_step = 10.0 * (t.next_up() - t);
            let mut h_try = if h_abs > self.max_step {
                self.max_step
            } else if h_abs < min_step {
                min_step
            } else {
                h_abs
            };
            let mut rejected = false;
            let mut last_nonfinite = false;
            let (t_new, x_new) = loop {
                if h_try < min_step {
                    if last_nonfinite {
                        finish!(
                            t,
                            x,
                            Outcome::NonFinite {
                                t_fail: t + h_try / MIN_FACTOR
                            }
                        );
                    }
                    finish!(t, x, Outcome::StepTooSmall);
                }
                if stats.n_rhs.saturating_add(6) > self.max_evals {
                    finish!(t, x, Outcome::BudgetExhausted);
                }
                let t_new = if t + h_try > t_end { t_end } else { t + h_try };
                let h = t_new - t;
                h_try = h;
                let x_new = stages(&mut f, t, &x, h, &mut k);
                stats.n_rhs += 6;
                if !(all_finite(&x_new) && all_finite(&k[6])) {
                    stats.n_rejected += 1;
                    h_try *= MIN_FACTOR;
                    rejected = true;
                    last_nonfinite = true;
                    continue;
                }
                last_nonfinite = false;
                let err = error_estimate(&k, h);
                let en = error_norm(&err, &x, &x_new, rtol, atol, n_err);
                if en < 1.0 {
                    let mut factor = if en == 0.0 {
                        MAX_FACTOR
                    } else {
                        MAX_FACTOR.min(SAFETY * en.powf(ERROR_EXPONENT))
                    };
                    if rejected {
                        factor = factor.min(1.0);
                    }
                    h_abs = h * factor;
                    break (t_new, x_new);
                }
                h_try *= MIN_FACTOR.max(SAFETY * en.powf(ERROR_EXPONENT));
                rejected = true;
                stats.n_rejected += 1;
            };
            stats.n_accepted += 1;
            let (t_old, x_old) = (t, x);
            t = t_new;
            x = x_new;
            let mut dense: Option<DenseStep<N>> = None;

            // Events, located on the dense output.
            let mut g_new = [0.0; M];
            let mut t_stop = t;
            let mut terminal = None;
            if M > 0 {
                g_new = hooks.events.values(t, &x);
                stats.n_event_evals += 1;
                let tol = self.event_tol;
                terminal = process_crossings(
                    &mut hooks.events,
                    &g_old,
                    &g_new,
                    |ev, i| {
                        let d = *dense
                            .get_or_insert_with(|| DenseStep::new(t_old, t - t_old, x_old, &k));
                        let (tr, _) = brent(
                            |s| {
                                stats.n_event_evals += 1;
                                ev.values(s, &d.eval(s))[i]
                            },
                            t_old,
                            t,
                            g_old[i],
                            g_new[i],
                            tol,
                            200,
                        );
                        (tr, if tr == t { x } else { d.eval(tr) })
                    },
                    &mut last_event,
                    &mut n_events,
                );
                if let Some(hit) = terminal {
                    t_stop = hit.t;
                }
            }

            // Observer at the fixed output times reached by this step.
            if O::ACTIVE {
                while next_out <= n_out {
                    let t_out = (t0 + next_out as f64 * period).min(t_end);
                    if t_out > t_stop {
                        break;
                    }
                    if t_out == t {
                        hooks.observer.observe(t, &x);
                    } else {
                        let d = dense
                            .get_or_insert_with(|| DenseStep::new(t_old, t - t_old, x_old, &k));
                        hooks.observer.observe(t_out, &d.eval(t_out));
                    }
                    next_out += 1;
                }
            }

            if let Some(hit) = terminal {
                finish!(hit.t, hit.x, Outcome::Event { index: hit.index });
            }
            if hooks.abort.should_abort(t, &x) {
                finish!(t, x, Outcome::Aborted);
            }
            g_old = g_new;
            k[0] = k[6]; // FSAL
        }
        finish!(t, x, Outcome::Completed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tableau_consistency() {
        // Row sums of A equal C.
        let rows = [
            (A21, C2),
            (A31 + A32, C3),
            (A41 + A42 + A43, C4),
            (A51 + A52 + A53 + A54, C5),
            (A61 + A62 + A63 + A64 + A65, 1.0),
        ];
        for (s, c) in rows {
            assert!((s - c).abs() < 1e-14, "{s} vs {c}");
        }
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(E.iter().sum::<f64>().abs() < 1e-15);
        // The interpolant at θ = 1 is the 5th-order solution: Σ_j P[i][j] = b_i (b_7 = 0).
        for (i, row) in P.iter().enumerate() {
            let b = if i < 6 { B[i] } else { 0.0 };
            assert!((row.iter().sum::<f64>() - b).abs() < 1e-14, "row {i}");
        }
    }

    #[test]
    fn dense_output_matches_step_ends() {
        let mut f = |_t: f64, x: &SVector<f64, 2>| SVector::<f64, 2>::new(x[1], -x[0]);
        let x = SVector::<f64, 2>::new(1.0, 0.0);
        let fx = f(0.0, &x);
        let st = dopri5_step(&mut f, 0.0, &x, &fx, 0.3);
        let d = st.dense();
        assert!((d.eval(0.0) - x).norm() < 1e-15);
        assert!((d.eval(0.3) - st.x_new).norm() < 1e-15);
        assert_eq!(st.k[6], f(0.3, &st.x_new));
    }
}

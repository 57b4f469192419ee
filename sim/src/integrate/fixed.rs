//! Fixed-step driver for the explicit Euler, semi-implicit Euler and RK4 kernels.

use nalgebra::SVector;
use serde::Serialize;

use super::events::{process_crossings, EventSet};
use super::semi_implicit::{semi_implicit_unchecked, semi_implicit_with_quadratures};
use super::{
    all_finite, brent, check_period, check_span, explicit_euler_step, invalid, rk4_step,
    AbortCheck, Hooks, IntegrateError, Observer, Outcome, Rhs, Solution, Stats,
};

/// A fixed-step method of report §2.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum FixedMethod {
    /// Explicit Euler (§2.5.1), order 1.
    ExplicitEuler,
    /// Semi-implicit (symplectic) Euler on `x = (q, v)` (§2.5.2), order 1.
    SemiImplicitEuler,
    /// Classic Runge–Kutta (§2.5.3), order 4.
    Rk4,
}

impl FixedMethod {
    /// Global order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            FixedMethod::ExplicitEuler | FixedMethod::SemiImplicitEuler => 1,
            FixedMethod::Rk4 => 4,
        }
    }

    /// Right-hand-side evaluations per step.
    pub fn rhs_per_step(self) -> usize {
        match self {
            FixedMethod::ExplicitEuler | FixedMethod::SemiImplicitEuler => 1,
            FixedMethod::Rk4 => 4,
        }
    }

    /// Human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            FixedMethod::ExplicitEuler => "explicit Euler",
            FixedMethod::SemiImplicitEuler => "semi-implicit Euler",
            FixedMethod::Rk4 => "RK4",
        }
    }
}

/// A fixed-step integrator: `method` with step `dt`.
///
/// The steps end at `t0 + k·dt`; the last one is shortened to end exactly at `t_end` (or kept
/// when `t_end − t0` is a multiple of `dt` to 1e-9 relative).
///
/// **Events** are detected by a sign change of `g` between step ends and located by
/// *re-stepping*: the root `s ∈ (0, h]` of `g(t_k + s, Φ_s(x_k))`, where `Φ_s` is one step of
/// the method with the shortened step `s`, is found by Brent's method to `|Δs| ≤ event_tol`
/// (default 1e-12 s). The event state is therefore exactly the state the method reaches with a
/// final step of length `s` (not an interpolation); each trial costs one step's evaluations.
///
/// **Quadrature states** ([`with_quadratures`](Self::with_quadratures)): the last `k` entries
/// of the state may be declared quadratures `ẇ = f_w(t, q, v)`. Explicit Euler and RK4 integrate
/// them like every other entry; semi-implicit Euler splits only the first `N − k` entries into
/// `(q, v)` halves and advances the quadratures by explicit Euler
/// ([`semi_implicit_with_quadratures`](super::semi_implicit_with_quadratures)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedStep {
    method: FixedMethod,
    dt: f64,
    event_tol: f64,
    n_quad: usize,
    max_evals: usize,
}

impl FixedStep {
    /// `method` with step `dt`; `dt` must be finite and > 0.
    pub fn new(method: FixedMethod, dt: f64) -> Result<Self, IntegrateError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid("dt", dt, "must be finite and > 0"));
        }
        Ok(FixedStep {
            method,
            dt,
            event_tol: 1e-12,
            n_quad: 0,
            max_evals: usize::MAX,
        })
    }

    /// A budget of right-hand-side evaluations per run (default: none): a step whose
    /// evaluations would take the count past `max_evals` is not taken, and the run ends with
    /// [`Outcome::BudgetExhausted`] at the last step point. Locating an event (at most 201
    /// re-steps) is finished even if it passes the budget.
    pub fn with_max_evaluations(mut self, max_evals: usize) -> Self {
        self.max_evals = max_evals;
        self
    }

    /// The budget of right-hand-side evaluations per run (`usize::MAX`: none).
    pub fn max_evaluations(&self) -> usize {
        self.max_evals
    }

    /// Declare the last `n_quad` state entries quadrature states (see the type's docs).
    /// Checked against the state dimension when solving.
    pub fn with_quadratures(mut self, n_quad: usize) -> Self {
        self.n_quad = n_quad;
        self
    }

    /// Number of trailing quadrature states.
    pub fn quadratures(&self) -> usize {
        self.n_quad
    }

    /// Absolute time tolerance of event location (finite, > 0; default 1e-12 s).
    pub fn with_event_tol(mut self, tol: f64) -> Result<Self, IntegrateError> {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(invalid("event_tol", tol, "must be finite and > 0"));
        }
        self.event_tol = tol;
        Ok(self)
    }

    /// The method.
    pub fn method(&self) -> FixedMethod {
        self.method
    }

    /// The step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Integrate `f` from `(t0, x0)` to `t_end` with the given hooks.
    ///
    /// The observer (if any) is called at `t0` and at every step point `t0 + k·dt` that is a
    /// multiple of its period, which must be a whole multiple of `dt` (to 1e-9 relative). The
    /// abort check runs after every step. Errors only for invalid arguments; a non-finite state
    /// ends the run with [`Outcome::NonFinite`].
    pub fn solve<const N: usize, const M: usize, F, E, A, O>(
        &self,
        f: F,
        t0: f64,
        x0: SVector<f64, N>,
        t_end: f64,
        hooks: Hooks<E, A, O>,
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
        let steps = (t_end - t0) / self.dt;
        if steps > 1e12 {
            return Err(invalid(
                "dt",
                self.dt,
                "gives more than 1e12 steps over [t0, t_end]",
            ));
        }
        let mut stride = 0u64;
        if O::ACTIVE {
            check_period(hooks.output_period)?;
            let s = hooks.output_period / self.dt;
            let r = s.round();
            if r < 1.0 || (s - r).abs() > 1e-9 * s {
                return Err(invalid(
                    "output_period",
                    hooks.output_period,
                    "must be a whole multiple of dt for a fixed-step method",
                ));
            }
            stride = r as u64;
        }
        Ok(match self.method {
            FixedMethod::ExplicitEuler => self.run(
                explicit_euler_step::<N, F>,
                1,
                stride,
                f,
                t0,
                x0,
                t_end,
                hooks,
            ),
            FixedMethod::SemiImplicitEuler => {
                let nq = self.n_quad;
                if !(N - nq).is_multiple_of(2) {
                    return Err(IntegrateError::OddDimension(N - nq));
                }
                if nq == 0 {
                    self.run(
                        semi_implicit_unchecked::<N, F>,
                        1,
                        stride,
                        f,
                        t0,
                        x0,
                        t_end,
                        hooks,
                    )
                } else {
                    self.run(
                        move |f: &mut F, t, x: &SVector<f64, N>, h| {
                            semi_implicit_with_quadratures(f, t, x, h, nq)
                        },
                        1,
                        stride,
                        f,
                        t0,
                        x0,
                        t_end,
                        hooks,
                    )
                }
            }
            FixedMethod::Rk4 => self.run(rk4_step::<N, F>, 4, stride, f, t0, x0, t_end, hooks),
        })
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn run<const N: usize, const M: usize, F, E, A, O, S>(
        &self,
        step: S,
        evals_per_step: usize,
        stride: u64,
        mut f: F,
        t0: f64,
        x0: SVector<f64, N>,
        t_end: f64,
        mut hooks: Hooks<E, A, O>,
    ) -> Solution<N>
    where
        F: Rhs<N>,
        E: EventSet<N, M>,
        A: AbortCheck<N>,
        O: Observer<N>,
        S: Fn(&mut F, f64, &SVector<f64, N>, f64) -> SVector<f64, N>,
    {
        let mut stats = Stats::default();
        let mut last_event = None;
        let mut n_events = 0;
        let done = |t, x, outcome, last_event, n_events, stats| Solution {
            t,
            x,
            outcome,
            last_event,
            n_events,
            stats,
        };
        if !all_finite(&x0) {
            return done(t0, x0, Outcome::NonFinite { t_fail: t0 }, None, 0, stats);
        }
        let dt = self.dt;
        let r = (t_end - t0) / dt;
        let on_grid = (r - r.round()).abs() <= 1e-9 * r.max(1.0);
        let n = if on_grid { r.round() } else { r.ceil() } as u64;

        let mut g_old = [0.0; M];
        if M > 0 {
            g_old = hooks.events.values(t0, &x0);
            stats.n_event_evals += 1;
        }
        if O::ACTIVE {
            hooks.observer.observe(t0, &x0);
        }
        let mut t = t0;
        let mut x = x0;
        for k in 0..n {
            let t_next = if k + 1 == n {
                t_end
            } else {
                t0 + (k + 1) as f64 * dt
            };
            let h = t_next - t;
            if stats.n_rhs.saturating_add(evals_per_step) > self.max_evals {
                return done(t, x, Outcome::BudgetExhausted, last_event, n_events, stats);
            }
            let x_next = step(&mut f, t, &x, h);
            stats.n_rhs += evals_per_step;
            if !all_finite(&x_next) {
                return done(
                    t,
                    x,
                    Outcome::NonFinite { t_fail: t_next },
                    last_event,
                    n_events,
                    stats,
                );
            }
            stats.n_accepted += 1;
            let mut g_new = [0.0; M];
            if M > 0 {
                g_new = hooks.events.values(t_next, &x_next);
                stats.n_event_evals += 1;
                let tol = self.event_tol;
                let hit = process_crossings(
                    &mut hooks.events,
                    &g_old,
                    &g_new,
                    |ev, i| {
                        // Re-step from (t, x) with the trial step s and bracket the root in s.
                        let (s, _) = brent(
                            |s| {
                                let xs = step(&mut f, t, &x, s);
                                stats.n_rhs += evals_per_step;
                                stats.n_event_evals += 1;
                                ev.values(t + s, &xs)[i]
                            },
                            0.0,
                            h,
                            g_old[i],
                            g_new[i],
                            tol,
                            200,
                        );
                        let xs = if s == h {
                            x_next
                        } else {
                            stats.n_rhs += evals_per_step;
                            step(&mut f, t, &x, s)
                        };
                        (if s == h { t_next } else { t + s }, xs)
                    },
                    &mut last_event,
                    &mut n_events,
                );
                if let Some(hit) = hit {
                    return done(
                        hit.t,
                        hit.x,
                        Outcome::Event { index: hit.index },
                        last_event,
                        n_events,
                        stats,
                    );
                }
            }
            if O::ACTIVE && (k + 1) % stride == 0 && (k + 1 < n || on_grid) {
                hooks.observer.observe(t_next, &x_next);
            }
            if hooks.abort.should_abort(t_next, &x_next) {
                return done(
                    t_next,
                    x_next,
                    Outcome::Aborted,
                    last_event,
                    n_events,
                    stats,
                );
            }
            g_old = g_new;
            t = t_next;
            x = x_next;
        }
        done(t, x, Outcome::Completed, last_event, n_events, stats)
    }
}

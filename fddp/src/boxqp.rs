//! Projected-Newton box QP (Tassa, Mansard & Todorov, "Control-Limited Differential Dynamic
//! Programming", ICRA 2014), following Crocoddyl 3.0's `BoxQP`:
//!
//! `min ½ xᵀHx + qᵀx  s.t.  lb ≤ x ≤ ub`.
//!
//! Each iteration computes the gradient `g = q + Hx`, splits the indices into *clamped*
//! (`x_j = lb_j` with `g_j > 0`, or `x_j = ub_j` with `g_j < 0`) and *free*, stops when
//! `‖g‖∞ ≤ th_grad` or nothing is free, and otherwise takes a Newton step on the free
//! subspace (clamped variables fixed), projected onto the box with a backtracking line
//! search `α ∈ {1, ½, …, 2⁻⁹}` accepted when `f(x) − f(x⁺) > th_acceptstep · gᵀ(x − x⁺)`.
//! The solution carries the inverse of the (regularised) free Hessian, which Box-FDDP uses
//! for the feedback gains.
//!
//! Fixed size (`N` = number of controls), no heap.
//!
//! Differences from Crocoddyl's code, none of which changes the returned `x` beyond rounding:
//! when no step length is accepted, Crocoddyl keeps iterating from the unchanged point until
//! `maxiter` (repeating the same computation); this solver returns at once. Likewise, after a
//! full Newton step that the projection did not cut, with an unchanged partition, every
//! further step is null (Crocoddyl's convergence test looks at the whole gradient, so with a
//! clamped variable it only ends at `maxiter`): this solver returns then. When the gradient
//! test passes at an iteration `k > 0` whose free set differs from the one of the last Newton
//! step, Crocoddyl returns the stale inverse; this solver recomputes it for the current set.
//! The free Hessian is inverted in closed form for one or two free variables (Eigen's LLT in
//! Crocoddyl) and the Newton step uses that inverse. The usual exits of the first two
//! iterations are straight-line code, inlined into the caller, with the loop's operations.
//!
//! Crocoddyl's tolerance `th_grad = 1e-5` is absolute: on a problem whose `H` is small (e.g.
//! `Quu ≈ 10⁻⁵` for controls weighted `10⁻²·dt`) the test passes at points far from the
//! minimiser, in particular at the warm start, which Box-FDDP passes with the wrong sign
//! (`k = −δu` of the previous iteration); see `ocp` for the consequence and a tighter value.
//!
//! Known weakness (shared with Crocoddyl): with an exactly-active set, a variable lying
//! just inside a bound stays free, and on a strongly coupled `H` the projected Newton step
//! may then fail every Armijo test although `x` is not optimal — the QP *stalls* at a
//! suboptimal point. Setting [`BoxQpSettings::recover_from_stall`] continues from such a
//! point with Bertsekas' projected Newton method (ε-active set, "Projected Newton methods
//! for optimization problems with simple constraints", SIAM J. Control Optim. 1982), which
//! converges to the minimiser. It is off by default to reproduce Crocoddyl's iterates.

use crate::{Matrix, Vector};

/// Box-QP settings; the defaults are those Crocoddyl's `SolverBoxFDDP` passes to its QP
/// (`BoxQP(nu, 100, 0.1, 1e-5, 0.)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxQpSettings {
    /// Maximum number of projected-Newton iterations (100); at least 2 (the straight-line
    /// code for the usual exits of the first two iterations does not check it).
    pub max_iter: usize,
    /// Armijo acceptance ratio of the line search (0.1).
    pub th_acceptstep: f64,
    /// Gradient tolerance `‖g‖∞` for convergence (1e-5).
    pub th_grad: f64,
    /// Regularisation added to the free Hessian's diagonal (0).
    pub reg: f64,
    /// Continue from a stalled projected-Newton iterate with Bertsekas' ε-active-set
    /// projected Newton method (false: behave like Crocoddyl).
    pub recover_from_stall: bool,
}

impl Default for BoxQpSettings {
    fn default() -> Self {
        Self {
            max_iter: 100,
            th_acceptstep: 0.1,
            th_grad: 1e-5,
            reg: 0.0,
            recover_from_stall: false,
        }
    }
}

/// The free Hessian was not positive definite (Cholesky failed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoxQpError;

impl core::fmt::Display for BoxQpError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("box QP: free Hessian is not positive definite")
    }
}

impl std::error::Error for BoxQpError {}

/// Box-QP solution.
#[derive(Clone, Copy, Debug)]
pub struct BoxQpSolution<const N: usize> {
    /// Minimiser.
    pub x: Vector<N>,
    /// `free_idx[..nf]` are the free indices (ascending).
    pub free_idx: [usize; N],
    /// Number of free indices.
    pub nf: usize,
    /// `clamped_idx[..nc]` are the clamped indices (ascending).
    pub clamped_idx: [usize; N],
    /// Number of clamped indices.
    pub nc: usize,
    /// Inverse of the free Hessian `(H_ff + reg·I)⁻¹`, stored compactly in the top-left
    /// `nf × nf` block (row/column `i` ↔ variable `free_idx[i]`); the rest is zero.
    pub hff_inv: Matrix<N, N>,
    /// Number of QP iterations performed.
    pub iterations: usize,
    /// Whether the projected-Newton iteration stalled (no step length accepted while the
    /// free gradient exceeded `th_grad`) — and, with `recover_from_stall`, was continued.
    pub stalled: bool,
}

impl<const N: usize> BoxQpSolution<N> {
    /// Free indices.
    #[inline]
    pub fn free_indices(&self) -> &[usize] {
        &self.free_idx[..self.nf]
    }

    /// Clamped indices.
    #[inline]
    pub fn clamped_indices(&self) -> &[usize] {
        &self.clamped_idx[..self.nc]
    }

    /// Mask of clamped indices.
    #[inline]
    pub fn clamped_mask(&self) -> [bool; N] {
        core::array::from_fn(|j| self.clamped_indices().contains(&j))
    }

    /// `N × N` matrix equal to `H_ff⁻¹` on the free rows/columns and zero elsewhere
    /// (Crocoddyl's `Quu_inv`).
    #[inline]
    pub fn expanded_inverse(&self) -> Matrix<N, N> {
        let mut m = Matrix::<N, N>::zeros();
        for i in 0..self.nf {
            for j in 0..self.nf {
                m[(self.free_idx[i], self.free_idx[j])] = self.hff_inv[(i, j)];
            }
        }
        m
    }
}

/// Projected-Newton box-QP solver of dimension `N`.
#[derive(Clone, Debug)]
pub struct BoxQp<const N: usize> {
    settings: BoxQpSettings,
    alphas: [f64; 10],
}

impl<const N: usize> Default for BoxQp<N> {
    fn default() -> Self {
        Self::new(BoxQpSettings::default())
    }
}

impl<const N: usize> BoxQp<N> {
    /// Solver with the given settings; line-search step lengths `2⁻ⁿ`, `n = 0..10`.
    pub fn new(settings: BoxQpSettings) -> Self {
        let mut alphas = [1.0; 10];
        for (n, a) in alphas.iter_mut().enumerate() {
            *a = 1.0 / 2f64.powi(n as i32);
        }
        Self { settings, alphas }
    }

    /// Settings.
    #[inline]
    pub fn settings(&self) -> &BoxQpSettings {
        &self.settings
    }

    /// Mutable settings.
    #[inline]
    pub fn settings_mut(&mut self) -> &mut BoxQpSettings {
        &mut self.settings
    }

    /// Solves `min ½ xᵀHx + qᵀx, lb ≤ x ≤ ub` from the warm start `xinit` (projected onto
    /// the box first). `H` must be symmetric; only its free principal sub-blocks need to be
    /// positive definite.
    #[inline(always)]
    pub fn solve(
        &self,
        h: &Matrix<N, N>,
        q: &Vector<N>,
        lb: &Vector<N>,
        ub: &Vector<N>,
        xinit: &Vector<N>,
    ) -> Result<BoxQpSolution<N>, BoxQpError> {
        let mut x = Vector::<N>::zeros();
        for i in 0..N {
            x[i] = xinit[i].min(ub[i]).max(lb[i]);
        }
        let mut sol = BoxQpSolution {
            x,
            free_idx: [0; N],
            nf: 0,
            clamped_idx: [0; N],
            nc: 0,
            hff_inv: Matrix::zeros(),
            iterations: 0,
            stalled: false,
        };
        // The usual exits of the loop's first two iterations as straight-line code inlined
        // into the caller (the loop is not), so that the backward pass does not wait on the
        // loop's bookkeeping.
        match self.fast_path(h, q, lb, ub, &x, &mut sol) {
            Some(Ok(())) => Ok(sol),
            Some(Err(e)) => Err(e),
            None => self.solve_loop(h, q, lb, ub, x, &mut sol).map(|()| sol),
        }
    }

    /// The projected-Newton loop from the warm start `x`; writes the solution into `sol`.
    #[inline(never)]
    fn solve_loop(
        &self,
        h: &Matrix<N, N>,
        q: &Vector<N>,
        lb: &Vector<N>,
        ub: &Vector<N>,
        mut x: Vector<N>,
        sol: &mut BoxQpSolution<N>,
    ) -> Result<(), BoxQpError> {
        let s = &self.settings;

        // Free set for which `sol.hff_inv` was computed (None: not yet computed).
        let mut inv_set: Option<([usize; N], usize)> = None;
        // The last iteration took the full, unprojected Newton step: the free subproblem is
        // solved and, if the partition is unchanged, every further step is zero.
        let mut exact_step = false;

        for k in 0..s.max_iter {
            sol.iterations = k + 1;
            let g = q + h * x;
            let (mut nf, mut nc) = (0, 0);
            for j in 0..N {
                let (gj, xj) = (g[j], x[j]);
                if (xj == lb[j] && gj > 0.0) || (xj == ub[j] && gj < 0.0) {
                    sol.clamped_idx[nc] = j;
                    nc += 1;
                } else {
                    sol.free_idx[nf] = j;
                    nf += 1;
                }
            }
            sol.nf = nf;
            sol.nc = nc;
            let same_set = match inv_set {
                Some((idx, n)) => n == nf && idx[..n] == sol.free_idx[..nf],
                None => false,
            };

            // Convergence.
            if g.amax() <= s.th_grad || nf == 0 {
                if !same_set {
                    sol.hff_inv = free_inverse(h, &sol.free_idx, nf, s.reg).ok_or(BoxQpError)?;
                }
                sol.x = x;
                return Ok(());
            }
            // Crocoddyl's test above looks at the whole gradient, so with a clamped variable it
            // only ends at `maxiter`, repeating null steps: stop as soon as they are null.
            if exact_step && same_set {
                sol.x = x;
                return Ok(());
            }

            // Newton step on the free subspace.
            sol.hff_inv = free_inverse(h, &sol.free_idx, nf, s.reg).ok_or(BoxQpError)?;
            inv_set = Some((sol.free_idx, nf));
            // x_f* = H_ff⁻¹ (−q_f − H_fc x_c)
            let mut rhs = Vector::<N>::zeros();
            for i in 0..nf {
                let fi = sol.free_idx[i];
                let mut r = -q[fi];
                for &cj in &sol.clamped_idx[..nc] {
                    r -= h[(fi, cj)] * x[cj];
                }
                rhs[i] = r;
            }
            let xf = sol.hff_inv * rhs;
            let mut dx = Vector::<N>::zeros();
            for i in 0..nf {
                let fi = sol.free_idx[i];
                dx[fi] = xf[i] - x[fi];
            }

            // Projected line search.
            let fold = 0.5 * x.dot(&(h * x)) + q.dot(&x);
            let mut accepted = false;
            for &alpha in &self.alphas {
                let mut xnew = Vector::<N>::zeros();
                let mut projected = false;
                for i in 0..N {
                    let v = x[i] + alpha * dx[i];
                    xnew[i] = v.min(ub[i]).max(lb[i]);
                    projected |= xnew[i] != v;
                }
                let fnew = 0.5 * xnew.dot(&(h * xnew)) + q.dot(&xnew);
                if fold - fnew > s.th_acceptstep * g.dot(&(x - xnew)) {
                    x = xnew;
                    accepted = true;
                    exact_step = alpha == 1.0 && !projected;
                    break;
                }
            }
            if !accepted {
                // The iterate cannot change any more: Crocoddyl would repeat this exact
                // iteration until `maxiter`, returning the same result. It is optimal iff
                // the free gradient vanishes (the clamped gradient points outwards).
                let gfree = sol.free_idx[..nf]
                    .iter()
                    .fold(0.0f64, |m, &i| m.max(g[i].abs()));
                if gfree > s.th_grad {
                    sol.stalled = true;
                    if s.recover_from_stall {
                        *sol = self.recover(h, q, lb, ub, x, *sol)?;
                        return Ok(());
                    }
                }
                break;
            }
        }
        sol.x = x;
        Ok(())
    }

    /// The loop's first iteration from `x` with its full step (α = 1) and the tests of the
    /// second, when they end the loop: nothing is free at `x`, or the step passes the Armijo
    /// test and then nothing is free or the step was exact and left the partition unchanged.
    /// `Some` with the loop's result (`Ok`: in `sol`, or its Cholesky failure), `None` when
    /// the loop must run. Same operations as the loop.
    #[inline(always)]
    fn fast_path(
        &self,
        h: &Matrix<N, N>,
        q: &Vector<N>,
        lb: &Vector<N>,
        ub: &Vector<N>,
        x: &Vector<N>,
        sol: &mut BoxQpSolution<N>,
    ) -> Option<Result<(), BoxQpError>> {
        let s = &self.settings;
        let x = *x;
        let g = q + h * x;
        let (mut free, mut nf, mut clamped, mut nc) = ([0usize; N], 0, [0usize; N], 0);
        for j in 0..N {
            if (x[j] == lb[j] && g[j] > 0.0) || (x[j] == ub[j] && g[j] < 0.0) {
                clamped[nc] = j;
                nc += 1;
            } else {
                free[nf] = j;
                nf += 1;
            }
        }
        if nf == 0 {
            // Nothing free: the first iteration converges.
            sol.clamped_idx = clamped;
            sol.nc = nc;
            sol.iterations = 1;
            return Some(Ok(()));
        }
        if g.amax() <= s.th_grad {
            return None;
        }
        let Some(inv) = free_inverse(h, &free, nf, s.reg) else {
            return Some(Err(BoxQpError));
        };
        let xf = if nc == 0 {
            inv * (-q)
        } else {
            let mut rhs = Vector::<N>::zeros();
            for i in 0..nf {
                let fi = free[i];
                let mut r = -q[fi];
                for &cj in &clamped[..nc] {
                    r -= h[(fi, cj)] * x[cj];
                }
                rhs[i] = r;
            }
            inv * rhs
        };
        // The loop's first trial step, α = 1 (`dx` is zero on the clamped variables; selected
        // by entry rather than stored at the free indices, which the vector loads below
        // would wait for).
        let mut dx = Vector::<N>::zeros();
        for j in 0..N {
            for i in 0..N {
                if i < nf && free[i] == j {
                    dx[j] = xf[i] - x[j];
                }
            }
        }
        let mut x1 = Vector::<N>::zeros();
        let mut projected = false;
        for i in 0..N {
            let v = x[i] + dx[i];
            x1[i] = v.min(ub[i]).max(lb[i]);
            projected |= x1[i] != v;
        }
        let fold = 0.5 * x.dot(&(h * x)) + q.dot(&x);
        let fnew = 0.5 * x1.dot(&(h * x1)) + q.dot(&x1);
        // (Written so that a NaN fails the test, like the loop's `if fold − fnew > …`.)
        let armijo = fold - fnew > s.th_acceptstep * g.dot(&(x - x1));
        if !armijo {
            return None;
        }
        // The second iteration ends at once if nothing is free any more, or if the step was
        // exact and the partition is unchanged.
        let g1 = q + h * x1;
        let mut all_clamped = true;
        let mut unchanged = !projected;
        let mut c = 0;
        for j in 0..N {
            let clamped1 = (x1[j] == lb[j] && g1[j] > 0.0) || (x1[j] == ub[j] && g1[j] < 0.0);
            let clamped0 = c < nc && clamped[c] == j;
            c += usize::from(clamped0);
            all_clamped &= clamped1;
            unchanged &= clamped1 == clamped0;
        }
        if all_clamped {
            for (j, i) in sol.clamped_idx.iter_mut().enumerate() {
                *i = j;
            }
            sol.nc = N;
        } else if unchanged {
            sol.free_idx = free;
            sol.nf = nf;
            sol.clamped_idx = clamped;
            sol.nc = nc;
            sol.hff_inv = inv;
        } else {
            return None;
        }
        sol.iterations = 2;
        sol.x = x1;
        Some(Ok(()))
    }

    /// Bertsekas' projected Newton method with an ε-active set, from `x`; then the
    /// partition and free-Hessian inverse at the final point.
    fn recover(
        &self,
        h: &Matrix<N, N>,
        q: &Vector<N>,
        lb: &Vector<N>,
        ub: &Vector<N>,
        mut x: Vector<N>,
        mut sol: BoxQpSolution<N>,
    ) -> Result<BoxQpSolution<N>, BoxQpError> {
        const EPS: f64 = 1e-2;
        const SIGMA: f64 = 1e-4;
        let s = &self.settings;
        let f = |x: &Vector<N>| 0.5 * x.dot(&(h * x)) + q.dot(x);
        for _ in 0..s.max_iter {
            sol.iterations += 1;
            let g = q + h * x;
            // Projected-gradient residual ‖x − P(x − g)‖∞.
            let mut w: f64 = 0.0;
            for i in 0..N {
                w = w.max((x[i] - (x[i] - g[i]).min(ub[i]).max(lb[i])).abs());
            }
            if w <= s.th_grad {
                break;
            }
            let eps = EPS.min(w);
            let (mut free, mut nf) = ([0usize; N], 0);
            let mut p = Vector::<N>::zeros();
            for i in 0..N {
                let near_lb = x[i] <= lb[i] + eps && g[i] > 0.0;
                let near_ub = x[i] >= ub[i] - eps && g[i] < 0.0;
                if near_lb || near_ub {
                    // Scaled gradient step on the ε-active variables.
                    p[i] = -g[i] / (h[(i, i)] + s.reg).max(f64::MIN_POSITIVE);
                } else {
                    free[nf] = i;
                    nf += 1;
                }
            }
            let mut l = gather(h, &free, nf, s.reg);
            if !cholesky_in_place(&mut l, nf) {
                return Err(BoxQpError);
            }
            let mut gf = Vector::<N>::zeros();
            for i in 0..nf {
                gf[i] = -g[free[i]];
            }
            llt_solve_in_place(&l, nf, &mut gf);
            let mut decrease_free = 0.0; // −Σ_F g_i p_i ≥ 0
            for i in 0..nf {
                p[free[i]] = gf[i];
                decrease_free -= g[free[i]] * gf[i];
            }
            let fx = f(&x);
            let mut alpha = 1.0;
            let mut moved = false;
            for _ in 0..40 {
                let mut xa = Vector::<N>::zeros();
                for i in 0..N {
                    xa[i] = (x[i] + alpha * p[i]).min(ub[i]).max(lb[i]);
                }
                let mut decrease_act = 0.0;
                for i in 0..N {
                    if !free[..nf].contains(&i) {
                        decrease_act += g[i] * (x[i] - xa[i]);
                    }
                }
                if fx - f(&xa) >= SIGMA * (alpha * decrease_free + decrease_act) && xa != x {
                    x = xa;
                    moved = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !moved {
                break;
            }
        }
        // Exactly-active partition and free inverse at the final point.
        let g = q + h * x;
        let (mut nf, mut nc) = (0, 0);
        for j in 0..N {
            if (x[j] == lb[j] && g[j] > 0.0) || (x[j] == ub[j] && g[j] < 0.0) {
                sol.clamped_idx[nc] = j;
                nc += 1;
            } else {
                sol.free_idx[nf] = j;
                nf += 1;
            }
        }
        sol.nf = nf;
        sol.nc = nc;
        sol.hff_inv = free_inverse(h, &sol.free_idx, nf, s.reg).ok_or(BoxQpError)?;
        sol.x = x;
        Ok(sol)
    }
}

/// `(H_ff + reg·I)⁻¹` for the free set of the clamped mask `clamped`, expanded to `N × N`
/// (zero on the clamped rows and columns): the same bits as
/// [`BoxQpSolution::expanded_inverse`] of a QP solution with that set; `None` when `H_ff` is
/// not positive definite. For one or two variables the set is examined by branches with
/// fixed indices, so that the result depends on `clamped` through control flow only: a
/// caller's computation (the Riccati recursion) then runs ahead of the QP's iterations
/// whenever the CPU predicts the set.
#[inline(always)]
pub(crate) fn masked_inverse<const N: usize>(
    h: &Matrix<N, N>,
    clamped: &[bool; N],
    reg: f64,
) -> Option<Matrix<N, N>> {
    let mut inv = Matrix::<N, N>::zeros();
    let inv1 = |d: f64| spd_inverse(&Matrix::<1, 1>::new(d), 1).map(|m| m[(0, 0)]);
    if N == 1 {
        if !clamped[0] {
            inv[(0, 0)] = inv1(h[(0, 0)] + reg)?;
        }
    } else if N == 2 {
        match (clamped[0], clamped[1]) {
            (false, false) => inv = regularized_inverse(h, reg)?,
            (true, false) => inv[(1, 1)] = inv1(h[(1, 1)] + reg)?,
            (false, true) => inv[(0, 0)] = inv1(h[(0, 0)] + reg)?,
            (true, true) => {}
        }
    } else {
        let (mut free, mut nf) = ([0; N], 0);
        for (i, _) in clamped.iter().enumerate().filter(|(_, &c)| !c) {
            free[nf] = i;
            nf += 1;
        }
        let hff_inv = free_inverse(h, &free, nf, reg)?;
        for i in 0..nf {
            for j in 0..nf {
                inv[(free[i], free[j])] = hff_inv[(i, j)];
            }
        }
    }
    Some(inv)
}

/// `(H_ff + reg·I)⁻¹` of the free set `free[..nf]` (in the top-left block), or `None` when it
/// is not positive definite.
#[inline(always)]
fn free_inverse<const N: usize>(
    h: &Matrix<N, N>,
    free: &[usize; N],
    nf: usize,
    reg: f64,
) -> Option<Matrix<N, N>> {
    if nf == N {
        // Everything free: no gathering.
        regularized_inverse(h, reg)
    } else {
        spd_inverse(&gather(h, free, nf, reg), nf)
    }
}

/// `(H + reg·I)⁻¹`, or `None` when it is not positive definite.
#[inline(always)]
fn regularized_inverse<const N: usize>(h: &Matrix<N, N>, reg: f64) -> Option<Matrix<N, N>> {
    let mut hr = *h;
    for i in 0..N {
        hr[(i, i)] += reg;
    }
    spd_inverse(&hr, N)
}

/// Copies the free principal sub-block of `h` (plus `reg` on its diagonal) into the
/// top-left `nf × nf` corner of a fresh matrix.
#[inline]
fn gather<const N: usize>(h: &Matrix<N, N>, idx: &[usize; N], nf: usize, reg: f64) -> Matrix<N, N> {
    let mut m = Matrix::<N, N>::zeros();
    for i in 0..nf {
        for j in 0..nf {
            m[(i, j)] = h[(idx[i], idx[j])];
        }
        m[(i, i)] += reg;
    }
    m
}

/// In-place Cholesky factorisation `A = L Lᵀ` of the top-left `n × n` block of `a`
/// (lower triangle used and overwritten with `L`). Returns `false` when a pivot is not
/// strictly positive (or NaN), like Eigen's `LLT` reporting a numerical issue.
#[inline]
pub(crate) fn cholesky_in_place<const N: usize>(a: &mut Matrix<N, N>, n: usize) -> bool {
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        // Not `d <= 0.0`: a NaN pivot must fail too.
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s * inv;
        }
    }
    true
}

/// Solves `L Lᵀ y = b` in place on the first `n` entries of `b`.
#[inline]
pub(crate) fn llt_solve_in_place<const N: usize>(l: &Matrix<N, N>, n: usize, b: &mut Vector<N>) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Solves `L Lᵀ Y = B` in place for every column of `B` (first `n` rows).
#[inline]
pub(crate) fn llt_solve_mat_in_place<const N: usize, const C: usize>(
    l: &Matrix<N, N>,
    n: usize,
    b: &mut Matrix<N, C>,
) {
    for c in 0..C {
        for i in 0..n {
            let mut s = b[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = b[(i, c)];
            for k in (i + 1)..n {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
    }
}

/// `(L Lᵀ)⁻¹` of the top-left `n × n` block, returned in the top-left block (rest zero).
#[inline]
fn llt_inverse<const N: usize>(l: &Matrix<N, N>, n: usize) -> Matrix<N, N> {
    let mut inv = Matrix::<N, N>::zeros();
    for i in 0..n {
        inv[(i, i)] = 1.0;
    }
    // Columns beyond `n` are zero and stay zero.
    llt_solve_mat_in_place(l, n, &mut inv);
    inv
}

/// Inverse of the symmetric positive definite top-left `n × n` block of `a` (returned in the
/// top-left block, rest zero), or `None` when it is not positive definite (Cholesky pivot
/// `≤ 0` or NaN, like Eigen's `LLT`). Closed forms for `n ≤ 2` (one division instead of the
/// Cholesky factorisation's chain of square roots and divisions), Cholesky otherwise.
#[inline]
pub(crate) fn spd_inverse<const N: usize>(a: &Matrix<N, N>, n: usize) -> Option<Matrix<N, N>> {
    let mut inv = Matrix::<N, N>::zeros();
    match n {
        0 => {}
        1 => {
            let d = a[(0, 0)];
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            inv[(0, 0)] = 1.0 / d;
        }
        2 => {
            let (a00, a10, a11) = (a[(0, 0)], a[(1, 0)], a[(1, 1)]);
            // Cholesky pivots: a00 and a11 − a10²/a00, i.e. det/a00.
            let det = a00 * a11 - a10 * a10;
            if a00.is_nan() || a00 <= 0.0 || det.is_nan() || det <= 0.0 {
                return None;
            }
            let r = 1.0 / det;
            inv[(0, 0)] = a11 * r;
            inv[(1, 1)] = a00 * r;
            let o = -a10 * r;
            inv[(0, 1)] = o;
            inv[(1, 0)] = o;
        }
        _ => {
            let mut l = *a;
            if !cholesky_in_place(&mut l, n) {
                return None;
            }
            inv = llt_inverse(&l, n);
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_is_newton() {
        let h = Matrix::<2, 2>::new(4.0, 1.0, 1.0, 3.0);
        let q = Vector::<2>::new(1.0, 2.0);
        let inf = Vector::<2>::repeat(f64::INFINITY);
        let sol = BoxQp::<2>::default()
            .solve(&h, &q, &(-inf), &inf, &Vector::zeros())
            .unwrap();
        let exact = -h.try_inverse().unwrap() * q;
        assert!((sol.x - exact).amax() < 1e-12);
        assert_eq!(sol.nf, 2);
        assert!((sol.expanded_inverse() - h.try_inverse().unwrap()).amax() < 1e-12);
    }

    #[test]
    fn active_bound_is_clamped() {
        let h = Matrix::<2, 2>::new(2.0, 0.0, 0.0, 2.0);
        let q = Vector::<2>::new(-10.0, 1.0); // unconstrained optimum (5, -0.5)
        let lb = Vector::<2>::new(-1.0, -1.0);
        let ub = Vector::<2>::new(1.0, 1.0);
        let sol = BoxQp::<2>::default()
            .solve(&h, &q, &lb, &ub, &Vector::zeros())
            .unwrap();
        assert_eq!(sol.x[0], 1.0);
        assert!((sol.x[1] + 0.5).abs() < 1e-12);
        assert_eq!(sol.clamped_indices(), &[0]);
        assert_eq!(sol.free_indices(), &[1]);
        let inv = sol.expanded_inverse();
        assert_eq!(inv[(0, 0)], 0.0);
        assert!((inv[(1, 1)] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn not_positive_definite_is_an_error() {
        let h = Matrix::<2, 2>::new(1.0, 2.0, 2.0, 1.0);
        let q = Vector::<2>::new(1.0, 1.0);
        let inf = Vector::<2>::repeat(f64::INFINITY);
        assert!(BoxQp::<2>::default()
            .solve(&h, &q, &(-inf), &inf, &Vector::zeros())
            .is_err());
    }
}

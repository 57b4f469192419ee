//! Finite-difference checks of an action model's derivatives.
//!
//! First derivatives (`Fx`, `Fu`, `Lx`, `Lu`) are compared with central differences of
//! `calc` (`xnext`, `cost`); second derivatives (`Lxx`, `Luu`, `Lxu`) with central
//! differences of the analytic gradients returned by `calc_diff`. Steps are
//! `h_i = eps · max(1, |z_i|)`.
//!
//! Note: solvers in the Crocoddyl family use Gauss-Newton cost Hessians (`Rᵀ W R` for a
//! residual `r`), which differ from the exact Hessian wherever the residual is nonlinear and
//! non-zero. For such models check the first-order blocks tightly and the second-order ones
//! loosely (or not at all); see [`RunningDerivativeCheck::max_first_order`].

use crate::action::{RunningModel, TerminalModel};
use crate::{Matrix, Vector};
use core::fmt;

/// Discrepancy between an analytic block and its finite-difference estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlockError {
    /// `max |analytic − fd|` over the block.
    pub max_abs: f64,
    /// `max |analytic|` over the block (used to scale).
    pub scale: f64,
}

impl BlockError {
    /// Mixed error `max_abs / max(1, scale)`.
    #[inline]
    pub fn rel(&self) -> f64 {
        self.max_abs / self.scale.max(1.0)
    }

    fn of<const R: usize, const C: usize>(analytic: &Matrix<R, C>, fd: &Matrix<R, C>) -> Self {
        let max_abs = (analytic - fd).amax();
        Self {
            // NaN anywhere must not look like a pass.
            max_abs: if max_abs.is_nan() || (analytic - fd).iter().any(|v| v.is_nan()) {
                f64::INFINITY
            } else {
                max_abs
            },
            scale: analytic.amax(),
        }
    }
}

/// Result of [`check_running_model`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunningDerivativeCheck {
    /// `Fx = ∂f/∂x` against central differences of `xnext` in x.
    pub fx: BlockError,
    /// `Fu = ∂f/∂u` against central differences of `xnext` in u.
    pub fu: BlockError,
    /// `Lx = ∂l/∂x` against central differences of `cost` in x.
    pub lx: BlockError,
    /// `Lu = ∂l/∂u` against central differences of `cost` in u.
    pub lu: BlockError,
    /// `Lxx = ∂²l/∂x²` against central differences of `Lx` in x.
    pub lxx: BlockError,
    /// `Luu = ∂²l/∂u²` against central differences of `Lu` in u.
    pub luu: BlockError,
    /// `Lxu = ∂²l/∂x∂u` against central differences of `Lx` in u.
    pub lxu: BlockError,
}

impl RunningDerivativeCheck {
    fn blocks(&self) -> [(&'static str, BlockError); 7] {
        [
            ("Fx", self.fx),
            ("Fu", self.fu),
            ("Lx", self.lx),
            ("Lu", self.lu),
            ("Lxx", self.lxx),
            ("Luu", self.luu),
            ("Lxu", self.lxu),
        ]
    }

    /// Largest mixed error over `Fx, Fu, Lx, Lu`.
    pub fn max_first_order(&self) -> f64 {
        self.blocks()[..4]
            .iter()
            .map(|(_, e)| e.rel())
            .fold(0.0, f64::max)
    }

    /// Largest mixed error over `Lxx, Luu, Lxu`.
    pub fn max_second_order(&self) -> f64 {
        self.blocks()[4..]
            .iter()
            .map(|(_, e)| e.rel())
            .fold(0.0, f64::max)
    }

    /// Panics (with the report) if a first-order block exceeds `tol_first` or a
    /// second-order block exceeds `tol_second` (mixed errors).
    pub fn assert_within(&self, tol_first: f64, tol_second: f64) {
        let bad: Vec<_> = self
            .blocks()
            .iter()
            .enumerate()
            .filter(|(i, (_, e))| {
                let tol = if *i < 4 { tol_first } else { tol_second };
                e.rel().is_nan() || e.rel() > tol
            })
            .map(|(_, (n, _))| *n)
            .collect();
        assert!(
            bad.is_empty(),
            "derivative check failed for {bad:?}:\n{self}"
        );
    }
}

impl fmt::Display for RunningDerivativeCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (name, e) in self.blocks() {
            writeln!(
                f,
                "  {name:>3}: max|err| = {:.3e}, max|value| = {:.3e}, mixed = {:.3e}",
                e.max_abs,
                e.scale,
                e.rel()
            )?;
        }
        Ok(())
    }
}

/// Result of [`check_terminal_model`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerminalDerivativeCheck {
    /// `Lx = ∂l_T/∂x` against central differences of `cost` in x.
    pub lx: BlockError,
    /// `Lxx = ∂²l_T/∂x²` against central differences of `Lx` in x.
    pub lxx: BlockError,
}

impl TerminalDerivativeCheck {
    /// Panics if `Lx` exceeds `tol_first` or `Lxx` exceeds `tol_second` (mixed errors).
    pub fn assert_within(&self, tol_first: f64, tol_second: f64) {
        assert!(
            self.lx.rel() <= tol_first && self.lxx.rel() <= tol_second,
            "terminal derivative check failed:\n{self}"
        );
    }
}

impl fmt::Display for TerminalDerivativeCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (name, e) in [("Lx", self.lx), ("Lxx", self.lxx)] {
            writeln!(
                f,
                "  {name:>3}: max|err| = {:.3e}, max|value| = {:.3e}, mixed = {:.3e}",
                e.max_abs,
                e.scale,
                e.rel()
            )?;
        }
        Ok(())
    }
}

#[inline]
fn step(z: f64, eps: f64) -> f64 {
    eps * z.abs().max(1.0)
}

/// Compares the analytic derivatives of `model` at `(x, u)` with central finite
/// differences (suggested `eps`: `1e-6`).
pub fn check_running_model<const NX: usize, const NU: usize, R>(
    model: &R,
    x: &Vector<NX>,
    u: &Vector<NU>,
    eps: f64,
) -> RunningDerivativeCheck
where
    R: RunningModel<NX, NU>,
{
    let mut d = model.create_data();
    model.calc(&mut d, x, u);
    model.calc_diff(&mut d, x, u);
    let (fx, fu, lx, lu) = (d.fx, d.fu, d.lx, d.lu);
    let (lxx, luu, lxu) = (d.lxx, d.luu, d.lxu);

    let mut fx_fd = Matrix::<NX, NX>::zeros();
    let mut lx_fd = Vector::<NX>::zeros();
    let mut lxx_fd = Matrix::<NX, NX>::zeros();
    for i in 0..NX {
        let h = step(x[i], eps);
        let (mut xp, mut xm) = (*x, *x);
        xp[i] += h;
        xm[i] -= h;
        model.calc(&mut d, &xp, u);
        let (fp, cp) = (d.xnext, d.cost);
        model.calc_diff(&mut d, &xp, u);
        let gp = d.lx;
        model.calc(&mut d, &xm, u);
        let (fm, cm) = (d.xnext, d.cost);
        model.calc_diff(&mut d, &xm, u);
        let gm = d.lx;
        let den = xp[i] - xm[i];
        fx_fd.set_column(i, &((fp - fm) / den));
        lx_fd[i] = (cp - cm) / den;
        lxx_fd.set_column(i, &((gp - gm) / den));
    }

    let mut fu_fd = Matrix::<NX, NU>::zeros();
    let mut lu_fd = Vector::<NU>::zeros();
    let mut luu_fd = Matrix::<NU, NU>::zeros();
    let mut lxu_fd = Matrix::<NX, NU>::zeros();
    for j in 0..NU {
        let h = step(u[j], eps);
        let (mut up, mut um) = (*u, *u);
        up[j] += h;
        um[j] -= h;
        model.calc(&mut d, x, &up);
        let (fp, cp) = (d.xnext, d.cost);
        model.calc_diff(&mut d, x, &up);
        let (gxp, gup) = (d.lx, d.lu);
        model.calc(&mut d, x, &um);
        let (fm, cm) = (d.xnext, d.cost);
        model.calc_diff(&mut d, x, &um);
        let (gxm, gum) = (d.lx, d.lu);
        let den = up[j] - um[j];
        fu_fd.set_column(j, &((fp - fm) / den));
        lu_fd[j] = (cp - cm) / den;
        luu_fd.set_column(j, &((gup - gum) / den));
        lxu_fd.set_column(j, &((gxp - gxm) / den));
    }

    RunningDerivativeCheck {
        fx: BlockError::of(&fx, &fx_fd),
        fu: BlockError::of(&fu, &fu_fd),
        lx: BlockError::of(&lx, &lx_fd),
        lu: BlockError::of(&lu, &lu_fd),
        lxx: BlockError::of(&lxx, &lxx_fd),
        luu: BlockError::of(&luu, &luu_fd),
        lxu: BlockError::of(&lxu, &lxu_fd),
    }
}

/// Compares the analytic `Lx`, `Lxx` of a terminal model at `x` with central finite
/// differences.
pub fn check_terminal_model<const NX: usize, T>(
    model: &T,
    x: &Vector<NX>,
    eps: f64,
) -> TerminalDerivativeCheck
where
    T: TerminalModel<NX>,
{
    let mut d = model.create_data();
    model.calc(&mut d, x);
    model.calc_diff(&mut d, x);
    let (lx, lxx) = (d.lx, d.lxx);
    let mut lx_fd = Vector::<NX>::zeros();
    let mut lxx_fd = Matrix::<NX, NX>::zeros();
    for i in 0..NX {
        let h = step(x[i], eps);
        let (mut xp, mut xm) = (*x, *x);
        xp[i] += h;
        xm[i] -= h;
        model.calc(&mut d, &xp);
        let cp = d.cost;
        model.calc_diff(&mut d, &xp);
        let gp = d.lx;
        model.calc(&mut d, &xm);
        let cm = d.cost;
        model.calc_diff(&mut d, &xm);
        let gm = d.lx;
        let den = xp[i] - xm[i];
        lx_fd[i] = (cp - cm) / den;
        lxx_fd.set_column(i, &((gp - gm) / den));
    }
    TerminalDerivativeCheck {
        lx: BlockError::of(&lx, &lx_fd),
        lxx: BlockError::of(&lxx, &lxx_fd),
    }
}

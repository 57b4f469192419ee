//! The Riccati step of the backward pass with the columns of every `NX`-row matrix in one
//! 8-lane SIMD vector (`wide::f64x8`: one AVX-512 register, or two AVX2 registers), for
//! `NX ≤ 8`, `NU ≤ 8`. Same formulas as the generic step in [`crate::fddp`] (Crocoddyl's),
//! in another order of the floating-point operations:
//!
//! * `A = Vxx Fx`, `B = Vxx Fu` as sums of broadcast columns (`A_j = Σ_k V_k Fx[k,j]`);
//! * `Qx = Lx + Fxᵀ Vx`, `Qxx = Lxx + Fxᵀ A`, `Qxu = Lxu + Fxᵀ B` as sums of the rows of `Fx`
//!   (kept per node, transposed and padded, by [`LqNode::load`] when the derivatives are
//!   evaluated, off the backward pass's dependency chain);
//! * `Qu`, `Quu` as dot products (`Quu` symmetric by construction);
//! * `K = Quu_f⁻¹ Qux` row by row, `Vx = Qx − Kᵀ Qu`, `Vxx = Qxx − Qxu K + μI`.
//!
//! `Vxx` travels from node to node in registers and is symmetric up to rounding; the copy
//! stored for the accessors and the expected improvement is symmetrised (`½(V + Vᵀ)`, as
//! Crocoddyl does).

use wide::f64x8;

use crate::action::RunningData;
use crate::{Matrix, Vector};

/// Whether the SIMD step applies to these dimensions.
pub(crate) const fn applies(nx: usize, nu: usize) -> bool {
    nx <= 8 && nu <= 8 && nx > 0
}

/// 8 lanes, 64-byte aligned, as stored per node (loaded as one vector).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(crate) struct Lanes(pub [f64; 8]);

impl Lanes {
    #[inline(always)]
    pub fn v(&self) -> f64x8 {
        f64x8::from(self.0)
    }
}

/// The padded LQ model of one node: rows of `Fx`, columns of `Fu`, `Lxx`, `Lxu`, and `Lx`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LqNode<const NX: usize, const NU: usize> {
    fx_rows: [Lanes; NX],
    fu_cols: [Lanes; NU],
    lxx_cols: [Lanes; NX],
    lxu_cols: [Lanes; NU],
    lx: Lanes,
}

impl<const NX: usize, const NU: usize> Default for LqNode<NX, NU> {
    fn default() -> Self {
        Self {
            fx_rows: [Lanes::default(); NX],
            fu_cols: [Lanes::default(); NU],
            lxx_cols: [Lanes::default(); NX],
            lxu_cols: [Lanes::default(); NU],
            lx: Lanes::default(),
        }
    }
}

impl<const NX: usize, const NU: usize> LqNode<NX, NU> {
    /// Copies the derivatives of `d` into lanes `0..NX` (the padding lanes stay zero):
    /// columns as contiguous copies, `Fx` transposed. `Lxx` is read whole (it must be
    /// symmetric).
    #[inline]
    pub fn load<E>(&mut self, d: &RunningData<NX, NU, E>) {
        let fx = d.fx.as_slice();
        for k in 0..NX {
            for j in 0..NX {
                self.fx_rows[k].0[j] = fx[j * NX + k];
            }
            self.lxx_cols[k].0[..NX].copy_from_slice(&d.lxx.as_slice()[k * NX..(k + 1) * NX]);
        }
        self.lx.0[..NX].copy_from_slice(d.lx.as_slice());
        for j in 0..NU {
            self.fu_cols[j].0[..NX].copy_from_slice(&d.fu.as_slice()[j * NX..(j + 1) * NX]);
            self.lxu_cols[j].0[..NX].copy_from_slice(&d.lxu.as_slice()[j * NX..(j + 1) * NX]);
        }
    }
}

/// The value function carried from node `t + 1` to node `t`.
#[derive(Clone, Copy)]
pub(crate) struct Value<const NX: usize> {
    pub vx: f64x8,
    pub vxx: [f64x8; NX],
}

impl<const NX: usize> Value<NX> {
    /// From `Vx`, `Vxx` matrices.
    #[inline]
    pub fn from_matrices(vx: &Vector<NX>, vxx: &Matrix<NX, NX>) -> Self {
        let mut v = Lanes::default();
        v.0[..NX].copy_from_slice(vx.as_slice());
        let mut cols = [f64x8::ZERO; NX];
        for (j, c) in cols.iter_mut().enumerate() {
            let mut l = Lanes::default();
            l.0[..NX].copy_from_slice(&vxx.as_slice()[j * NX..(j + 1) * NX]);
            *c = l.v();
        }
        Self {
            vx: v.v(),
            vxx: cols,
        }
    }

    /// `Vxx f` for a state vector `f`.
    #[inline(always)]
    pub fn vxx_times(&self, f: &Vector<NX>) -> f64x8 {
        let mut acc = f64x8::ZERO;
        for k in 0..NX {
            acc = self.vxx[k].mul_add(f64x8::splat(f[k]), acc);
        }
        acc
    }

    /// Adds `μ` to the diagonal of `Vxx`.
    #[inline(always)]
    pub fn add_diag(&mut self, mu: f64) {
        for (j, c) in self.vxx.iter_mut().enumerate() {
            let mut e = [0.0; 8];
            e[j] = mu;
            *c += f64x8::from(e);
        }
    }

    /// Whether every entry is finite (through one vector sum; an overflowing sum of huge
    /// entries also counts as non-finite).
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        let mut acc = self.vx;
        for c in &self.vxx {
            acc += *c;
        }
        acc.reduce_add().is_finite()
    }

    /// Writes `Vx` and the symmetrised `Vxx` into matrices.
    #[inline]
    pub fn store(&self, vx: &mut Vector<NX>, vxx: &mut Matrix<NX, NX>) {
        let v = self.vx.to_array();
        vx.as_mut_slice().copy_from_slice(&v[..NX]);
        let cols: [[f64; 8]; NX] = self.vxx.map(|c| c.to_array());
        for j in 0..NX {
            vxx[(j, j)] = cols[j][j];
            for i in (j + 1)..NX {
                let s = 0.5 * (cols[j][i] + cols[i][j]);
                vxx[(i, j)] = s;
                vxx[(j, i)] = s;
            }
        }
    }
}

/// The action-value function of one node: `Qx`, `Qxx` and `Qxu` as padded columns, `Qu` and
/// `Quu` (with `μ` on the diagonal) as small matrices.
pub(crate) struct Q<const NX: usize, const NU: usize> {
    pub qx: f64x8,
    pub qxx: [f64x8; NX],
    pub qxu: [f64x8; NU],
    pub qu: Vector<NU>,
    pub quu: Matrix<NU, NU>,
}

/// `Q` of the node with LQ model `lq` (and `Fx`, `Fu` entries from `d`), value function `v`
/// of the next node, regularisation `mu`.
#[inline(always)]
pub(crate) fn action_value<const NX: usize, const NU: usize, E>(
    lq: &LqNode<NX, NU>,
    d: &RunningData<NX, NU, E>,
    v: &Value<NX>,
    mu: f64,
) -> Q<NX, NU> {
    // A = Vxx Fx, B = Vxx Fu.
    let mut a = [[0.0; 8]; NX];
    for (j, aj) in a.iter_mut().enumerate() {
        let mut acc = f64x8::ZERO;
        for k in 0..NX {
            acc = v.vxx[k].mul_add(f64x8::splat(d.fx[(k, j)]), acc);
        }
        *aj = acc.to_array();
    }
    let mut b = [f64x8::ZERO; NU];
    for (j, bj) in b.iter_mut().enumerate() {
        let mut acc = f64x8::ZERO;
        for k in 0..NX {
            acc = v.vxx[k].mul_add(f64x8::splat(d.fu[(k, j)]), acc);
        }
        *bj = acc;
    }
    let ba: [[f64; 8]; NU] = b.map(|c| c.to_array());
    let vx = v.vx.to_array();
    // Qx = Lx + Fxᵀ Vx, Qxx = Lxx + Fxᵀ A, Qxu = Lxu + Fxᵀ B, as sums of rows of Fx.
    let rows: [f64x8; NX] = lq.fx_rows.map(|r| r.v());
    let mut qx = lq.lx.v();
    for k in 0..NX {
        qx = rows[k].mul_add(f64x8::splat(vx[k]), qx);
    }
    let mut qxx = [f64x8::ZERO; NX];
    for j in 0..NX {
        let mut acc = lq.lxx_cols[j].v();
        for k in 0..NX {
            acc = rows[k].mul_add(f64x8::splat(a[j][k]), acc);
        }
        qxx[j] = acc;
    }
    let mut qxu = [f64x8::ZERO; NU];
    for j in 0..NU {
        let mut acc = lq.lxu_cols[j].v();
        for k in 0..NX {
            acc = rows[k].mul_add(f64x8::splat(ba[j][k]), acc);
        }
        qxu[j] = acc;
    }
    // Qu = Lu + Fuᵀ Vx, Quu = Luu + Fuᵀ B + μI (lower triangle, mirrored).
    let fu: [f64x8; NU] = lq.fu_cols.map(|c| c.v());
    let mut qu = d.lu;
    let mut quu = d.luu;
    for i in 0..NU {
        qu[i] += (fu[i] * v.vx).reduce_add();
        for j in 0..=i {
            let s = d.luu[(i, j)] + (fu[i] * b[j]).reduce_add();
            quu[(i, j)] = s;
            quu[(j, i)] = s;
        }
        quu[(i, i)] += mu;
    }
    Q {
        qx,
        qxx,
        qxu,
        qu,
        quu,
    }
}

/// The value function of the node from `Q`, the feedback `K = H Qux` (`H` the inverse of
/// the free `Quu`, zero on clamped controls) and `Qu`: `Vx = Qx − Kᵀ Qu`,
/// `Vxx = Qxx − Qxu K + μI`; also writes `K`. The rows of `K` of clamped controls are zero,
/// so the clamped entries of a finite `Qu` (which Crocoddyl zeroes) do not matter.
#[inline(always)]
pub(crate) fn value<const NX: usize, const NU: usize>(
    q: &Q<NX, NU>,
    h: &Matrix<NU, NU>,
    qu: &Vector<NU>,
    mu: f64,
    kk: &mut Matrix<NU, NX>,
) -> Value<NX> {
    // Rows of K as padded vectors over x.
    let mut krows = [[0.0; 8]; NU];
    let mut vx = q.qx;
    for r in 0..NU {
        let mut acc = f64x8::ZERO;
        for s in 0..NU {
            acc = q.qxu[s].mul_add(f64x8::splat(h[(r, s)]), acc);
        }
        vx = acc.mul_neg_add(f64x8::splat(qu[r]), vx);
        krows[r] = acc.to_array();
    }
    for j in 0..NX {
        for r in 0..NU {
            kk[(r, j)] = krows[r][j];
        }
    }
    let mut vxx = q.qxx;
    for (j, c) in vxx.iter_mut().enumerate() {
        let mut acc = *c;
        for (qxu_r, k_r) in q.qxu.iter().zip(&krows) {
            acc = qxu_r.mul_neg_add(f64x8::splat(k_r[j]), acc);
        }
        *c = acc;
    }
    let mut v = Value { vx, vxx };
    v.add_diag(mu);
    v
}

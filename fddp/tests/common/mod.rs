//! Test models shared by the integration tests.
#![allow(dead_code)]

use box_fddp::{Matrix, RunningData, RunningModel, TerminalData, TerminalModel, Vector};

/// Damped pendulum `θ̈ = u − (g/l) sin θ − b θ̇` (unit inertia), semi-implicit Euler,
/// quadratic cost `dt·(wθ (θ−π)² + wω ω² + wu u²)`, optional torque box.
#[derive(Clone, Debug)]
pub struct Pendulum {
    pub dt: f64,
    pub g_over_l: f64,
    pub damping: f64,
    pub w_theta: f64,
    pub w_omega: f64,
    pub w_u: f64,
    pub umax: f64,
}

impl Pendulum {
    pub fn new(dt: f64, umax: f64) -> Self {
        Self {
            dt,
            g_over_l: 9.81,
            damping: 0.1,
            w_theta: 1.0,
            w_omega: 0.1,
            w_u: 0.1,
            umax,
        }
    }
}

impl RunningModel<2, 1> for Pendulum {
    type Extra = ();
    fn create_extra(&self) {}

    fn calc(&self, d: &mut RunningData<2, 1, ()>, x: &Vector<2>, u: &Vector<1>) {
        let (th, om) = (x[0], x[1]);
        let acc = u[0] - self.g_over_l * th.sin() - self.damping * om;
        let om_n = om + self.dt * acc;
        d.xnext = Vector::<2>::new(th + self.dt * om_n, om_n);
        let e = th - std::f64::consts::PI;
        d.cost = self.dt * (self.w_theta * e * e + self.w_omega * om * om + self.w_u * u[0] * u[0]);
    }

    fn calc_diff(&self, d: &mut RunningData<2, 1, ()>, x: &Vector<2>, u: &Vector<1>) {
        let (th, om) = (x[0], x[1]);
        let dt = self.dt;
        let da_dth = -self.g_over_l * th.cos();
        let da_dom = -self.damping;
        // ω⁺ = ω + dt a ;  θ⁺ = θ + dt ω⁺
        let dom_dth = dt * da_dth;
        let dom_dom = 1.0 + dt * da_dom;
        d.fx = Matrix::<2, 2>::new(1.0 + dt * dom_dth, dt * dom_dom, dom_dth, dom_dom);
        d.fu = Matrix::<2, 1>::new(dt * dt, dt);
        let e = th - std::f64::consts::PI;
        d.lx = Vector::<2>::new(2.0 * dt * self.w_theta * e, 2.0 * dt * self.w_omega * om);
        d.lu = Vector::<1>::new(2.0 * dt * self.w_u * u[0]);
        d.lxx = Matrix::<2, 2>::new(2.0 * dt * self.w_theta, 0.0, 0.0, 2.0 * dt * self.w_omega);
        d.luu = Matrix::<1, 1>::new(2.0 * dt * self.w_u);
        d.lxu = Matrix::<2, 1>::zeros();
    }

    fn u_lb(&self) -> Vector<1> {
        Vector::<1>::new(-self.umax)
    }
    fn u_ub(&self) -> Vector<1> {
        Vector::<1>::new(self.umax)
    }
}

/// Terminal cost `W (θ−π)² + Wω ω²`.
#[derive(Clone, Debug)]
pub struct PendulumTerminal {
    pub w_theta: f64,
    pub w_omega: f64,
}

impl TerminalModel<2> for PendulumTerminal {
    type Extra = ();
    fn create_extra(&self) {}
    fn calc(&self, d: &mut TerminalData<2, ()>, x: &Vector<2>) {
        let e = x[0] - std::f64::consts::PI;
        d.cost = self.w_theta * e * e + self.w_omega * x[1] * x[1];
    }
    fn calc_diff(&self, d: &mut TerminalData<2, ()>, x: &Vector<2>) {
        let e = x[0] - std::f64::consts::PI;
        d.lx = Vector::<2>::new(2.0 * self.w_theta * e, 2.0 * self.w_omega * x[1]);
        d.lxx = Matrix::<2, 2>::new(2.0 * self.w_theta, 0.0, 0.0, 2.0 * self.w_omega);
    }
}

/// Linear dynamics `x⁺ = A x + B u`, cost `½xᵀQx + ½uᵀRu + xᵀNu + qᵀx + rᵀu`, box `[lb, ub]`.
#[derive(Clone, Debug)]
pub struct Lq<const NX: usize, const NU: usize> {
    pub a: Matrix<NX, NX>,
    pub b: Matrix<NX, NU>,
    pub q: Matrix<NX, NX>,
    pub r: Matrix<NU, NU>,
    pub n: Matrix<NX, NU>,
    pub qv: Vector<NX>,
    pub rv: Vector<NU>,
    pub lb: Vector<NU>,
    pub ub: Vector<NU>,
}

impl<const NX: usize, const NU: usize> RunningModel<NX, NU> for Lq<NX, NU> {
    type Extra = ();
    fn create_extra(&self) {}
    fn calc(&self, d: &mut RunningData<NX, NU, ()>, x: &Vector<NX>, u: &Vector<NU>) {
        d.xnext = self.a * x + self.b * u;
        d.cost = 0.5 * x.dot(&(self.q * x))
            + 0.5 * u.dot(&(self.r * u))
            + x.dot(&(self.n * u))
            + self.qv.dot(x)
            + self.rv.dot(u);
    }
    fn calc_diff(&self, d: &mut RunningData<NX, NU, ()>, x: &Vector<NX>, u: &Vector<NU>) {
        d.fx = self.a;
        d.fu = self.b;
        d.lx = self.q * x + self.n * u + self.qv;
        d.lu = self.r * u + self.n.tr_mul(x) + self.rv;
        d.lxx = self.q;
        d.luu = self.r;
        d.lxu = self.n;
    }
    fn u_lb(&self) -> Vector<NU> {
        self.lb
    }
    fn u_ub(&self) -> Vector<NU> {
        self.ub
    }
}

/// Terminal cost `½xᵀQf x + qfᵀx`.
#[derive(Clone, Debug)]
pub struct LqTerminal<const NX: usize> {
    pub qf: Matrix<NX, NX>,
    pub qfv: Vector<NX>,
}

impl<const NX: usize> TerminalModel<NX> for LqTerminal<NX> {
    type Extra = ();
    fn create_extra(&self) {}
    fn calc(&self, d: &mut TerminalData<NX, ()>, x: &Vector<NX>) {
        d.cost = 0.5 * x.dot(&(self.qf * x)) + self.qfv.dot(x);
    }
    fn calc_diff(&self, d: &mut TerminalData<NX, ()>, x: &Vector<NX>) {
        d.lx = self.qf * x + self.qfv;
        d.lxx = self.qf;
    }
}

/// Tiny deterministic PRNG (xorshift64*), values in [-1, 1).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    pub fn vector<const N: usize>(&mut self, scale: f64) -> Vector<N> {
        Vector::<N>::from_fn(|_, _| scale * self.next())
    }
}

/// 2-D double integrator (`NX = 4`, `NU = 2`) with a time-varying linear cost term
/// (a moving reference) and a cross term, horizon `n`, bounds `±umax`.
pub fn double_integrator(n: usize, umax: f64) -> (Vec<Lq<4, 2>>, LqTerminal<4>, Vector<4>) {
    let dt = 0.1;
    let mut a = Matrix::<4, 4>::identity();
    a[(0, 2)] = dt;
    a[(1, 3)] = dt;
    let mut b = Matrix::<4, 2>::zeros();
    b[(0, 0)] = 0.5 * dt * dt;
    b[(1, 1)] = 0.5 * dt * dt;
    b[(2, 0)] = dt;
    b[(3, 1)] = dt;
    let q = Matrix::<4, 4>::from_diagonal(&Vector::<4>::new(1.0, 2.0, 0.1, 0.2)) * dt;
    let r = Matrix::<2, 2>::new(0.02, 0.005, 0.005, 0.01);
    let mut nx = Matrix::<4, 2>::zeros();
    nx[(2, 0)] = 0.003;
    nx[(3, 1)] = -0.002;
    let models = (0..n)
        .map(|t| {
            let s = t as f64 / n as f64;
            // reference (px, py) = (2 s, sin(3 s)); linear term −Q x_ref
            let xref = Vector::<4>::new(2.0 * s, (3.0 * s).sin(), 0.0, 0.0);
            Lq {
                a,
                b,
                q,
                r,
                n: nx,
                qv: -(q * xref),
                rv: Vector::<2>::new(0.001, -0.002),
                lb: Vector::<2>::repeat(-umax),
                ub: Vector::<2>::repeat(umax),
            }
        })
        .collect();
    let qf = Matrix::<4, 4>::from_diagonal(&Vector::<4>::new(50.0, 50.0, 5.0, 5.0));
    let xf = Vector::<4>::new(2.0, 3f64.sin(), 0.0, 0.0);
    let term = LqTerminal {
        qf,
        qfv: -(qf * xf),
    };
    let x0 = Vector::<4>::new(0.3, -0.5, 0.2, 0.1);
    (models, term, x0)
}

/// Discrete-time Riccati recursion for the affine-quadratic problem (no bounds):
/// returns `(xs, us, K)` with `u_t = −K_t x_t − k_t`.
pub fn riccati<const NX: usize, const NU: usize>(
    models: &[Lq<NX, NU>],
    term: &LqTerminal<NX>,
    x0: &Vector<NX>,
) -> (Vec<Vector<NX>>, Vec<Vector<NU>>, Vec<Matrix<NU, NX>>) {
    let n = models.len();
    let mut p = term.qf;
    let mut pv = term.qfv;
    let mut ks = vec![Matrix::<NU, NX>::zeros(); n];
    let mut kf = vec![Vector::<NU>::zeros(); n];
    for t in (0..n).rev() {
        let m = &models[t];
        let qxx = m.q + m.a.transpose() * p * m.a;
        let quu = m.r + m.b.transpose() * p * m.b;
        let qux = m.n.transpose() + m.b.transpose() * p * m.a;
        let qx = m.qv + m.a.transpose() * pv;
        let qu = m.rv + m.b.transpose() * pv;
        let inv = quu.try_inverse().expect("Quu invertible");
        let k = inv * qux;
        let kff = inv * qu;
        p = qxx - qux.transpose() * k;
        p = (p + p.transpose()) * 0.5;
        pv = qx - qux.transpose() * kff;
        ks[t] = k;
        kf[t] = kff;
    }
    let mut xs = vec![*x0; n + 1];
    let mut us = vec![Vector::<NU>::zeros(); n];
    for t in 0..n {
        us[t] = -(ks[t] * xs[t]) - kf[t];
        xs[t + 1] = models[t].a * xs[t] + models[t].b * us[t];
    }
    (xs, us, ks)
}

pub fn max_diff<const N: usize>(a: &[Vector<N>], b: &[Vector<N>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

//! Timing of the solver on a synthetic problem with the biped's sizes (NX = 6, NU = 2,
//! N = 421, dt = 1 ms, ±30 N·m box, infeasible start): a damped three-link-like chain with
//! cheap analytic dynamics, so that the time is dominated by the solver itself.
//!
//! `cargo run -p box-fddp --release --example synthetic_timing`

use box_fddp::{
    BoxFddp, Matrix, RunningData, RunningModel, ShootingProblem, TerminalData, TerminalModel,
    Vector,
};
use std::time::Instant;

const DT: f64 = 1e-3;
const ALPHA: f64 = 0.34;

#[derive(Clone)]
struct Chain {
    zref: f64,
}

/// q̈ = B u − k ⊙ sin q − b q̇ + c sin(q1 − q3) e2,  B = [[1,0],[0,1],[−1,−1]]·s
fn acc(x: &Vector<6>, u: &Vector<2>) -> Vector<3> {
    let (q, v) = (x.fixed_rows::<3>(0), x.fixed_rows::<3>(3));
    let s = 0.2;
    let mut a = Vector::<3>::new(s * u[0], s * u[1], -s * (u[0] + u[1]));
    for i in 0..3 {
        a[i] += -9.0 * q[i].sin() - 0.5 * v[i];
    }
    a[1] += 2.0 * (q[0] - q[2]).sin();
    a
}

fn acc_diff(x: &Vector<6>) -> (Matrix<3, 6>, Matrix<3, 2>) {
    let q = x.fixed_rows::<3>(0);
    let s = 0.2;
    let mut ax = Matrix::<3, 6>::zeros();
    for i in 0..3 {
        ax[(i, i)] = -9.0 * q[i].cos();
        ax[(i, 3 + i)] = -0.5;
    }
    let c = 2.0 * (q[0] - q[2]).cos();
    ax[(1, 0)] += c;
    ax[(1, 2)] -= c;
    let au = Matrix::<3, 2>::new(s, 0.0, 0.0, s, -s, -s);
    (ax, au)
}

/// "Swing-foot height" stand-in: z = cos q1 − cos q2.
fn z(x: &Vector<6>) -> (f64, Vector<6>) {
    let mut j = Vector::<6>::zeros();
    j[0] = -x[0].sin();
    j[1] = x[1].sin();
    (x[0].cos() - x[1].cos(), j)
}

impl RunningModel<6, 2> for Chain {
    type Extra = ();
    fn create_extra(&self) {}
    fn calc(&self, d: &mut RunningData<6, 2, ()>, x: &Vector<6>, u: &Vector<2>) {
        let a = acc(x, u);
        let v_n = x.fixed_rows::<3>(3) + a * DT;
        let q_n = x.fixed_rows::<3>(0) + v_n * DT;
        d.xnext.fixed_rows_mut::<3>(0).copy_from(&q_n);
        d.xnext.fixed_rows_mut::<3>(3).copy_from(&v_n);
        let (zz, _) = z(x);
        let ez = zz - self.zref;
        let et = x[2] - ALPHA;
        d.cost = DT * (1e4 * ez * ez + 100.0 * et * et + 1e-2 * u.norm_squared());
    }
    fn calc_diff(&self, d: &mut RunningData<6, 2, ()>, x: &Vector<6>, u: &Vector<2>) {
        let (ax, au) = acc_diff(x);
        // v⁺ = v + dt a(x, u),  q⁺ = q + dt v⁺
        let mut dv = ax * DT;
        for i in 0..3 {
            dv[(i, 3 + i)] += 1.0;
        }
        let mut fx = Matrix::<6, 6>::zeros();
        let dq = dv * DT;
        fx.fixed_view_mut::<3, 6>(0, 0).copy_from(&dq);
        fx.fixed_view_mut::<3, 6>(3, 0).copy_from(&dv);
        for i in 0..3 {
            fx[(i, i)] += 1.0;
        }
        let mut fu = Matrix::<6, 2>::zeros();
        fu.fixed_view_mut::<3, 2>(3, 0).copy_from(&(au * DT));
        fu.fixed_view_mut::<3, 2>(0, 0).copy_from(&(au * (DT * DT)));
        d.fx = fx;
        d.fu = fu;
        let (zz, jz) = z(x);
        let ez = zz - self.zref;
        let mut lx = jz * (2.0 * 1e4 * ez);
        lx[2] += 2.0 * 100.0 * (x[2] - ALPHA);
        d.lx = lx * DT;
        d.lu = u * (2.0 * 1e-2 * DT);
        let mut lxx = jz * jz.transpose() * (2.0 * 1e4); // Gauss-Newton
        lxx[(2, 2)] += 200.0;
        d.lxx = lxx * DT;
        d.luu = Matrix::<2, 2>::identity() * (2.0 * 1e-2 * DT);
        d.lxu = Matrix::zeros();
    }
    fn u_lb(&self) -> Vector<2> {
        Vector::<2>::repeat(-30.0)
    }
    fn u_ub(&self) -> Vector<2> {
        Vector::<2>::repeat(30.0)
    }
}

struct Term;

impl TerminalModel<6> for Term {
    type Extra = ();
    fn create_extra(&self) {}
    fn calc(&self, d: &mut TerminalData<6, ()>, x: &Vector<6>) {
        let (zz, _) = z(x);
        let ez = zz + 0.01;
        let ex = x[0].sin() + x[1].sin() - 0.36;
        d.cost = 1e5 * ez * ez + 1e4 * ex * ex + 100.0 * (x[2] - ALPHA).powi(2);
    }
    fn calc_diff(&self, d: &mut TerminalData<6, ()>, x: &Vector<6>) {
        let (zz, jz) = z(x);
        let ez = zz + 0.01;
        let ex = x[0].sin() + x[1].sin() - 0.36;
        let mut jx = Vector::<6>::zeros();
        jx[0] = x[0].cos();
        jx[1] = x[1].cos();
        let mut lx = jz * (2e5 * ez) + jx * (2e4 * ex);
        lx[2] += 200.0 * (x[2] - ALPHA);
        let mut lxx = jz * jz.transpose() * 2e5 + jx * jx.transpose() * 2e4;
        lxx[(2, 2)] += 200.0;
        d.lx = lx;
        d.lxx = lxx;
    }
}

fn main() {
    let n = 421;
    let x0 = Vector::<6>::from_column_slice(&[-0.34, 0.39, 0.35, 0.78, -1.45, 5.44]);
    let z0 = z(&x0).0;
    let models: Vec<Chain> = (0..n)
        .map(|t| Chain {
            zref: z0 + (-0.01 - z0) * t as f64 / (n - 1) as f64,
        })
        .collect();
    let mut solver = BoxFddp::new(ShootingProblem::new(x0, models, Term));
    let xs0 = vec![x0; n + 1];
    let us0 = vec![Vector::<2>::zeros(); n];
    // Warm-up, then timed solves.
    let s = solver.solve(&xs0, &us0, false);
    println!("{s:?}");
    // Machines are shared and noisy: report the minimum over repeated solves.
    let reps = 200;
    let (mut best, mut best_back, mut best_fwd, mut best_cd) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut rollouts = 0;
    for _ in 0..reps {
        let t0 = Instant::now();
        solver.solve(&xs0, &us0, false);
        best = best.min(t0.elapsed().as_secs_f64());
        let r = solver.records();
        let tot = |f: &dyn Fn(&box_fddp::IterationRecord) -> std::time::Duration| {
            r.iter().map(f).sum::<std::time::Duration>().as_secs_f64()
        };
        best_back = best_back.min(tot(&|x| x.t_backward));
        best_fwd = best_fwd.min(tot(&|x| x.t_forward));
        best_cd = best_cd.min(tot(&|x| x.t_calc_diff));
        rollouts = r
            .iter()
            .map(|x| {
                solver
                    .settings()
                    .alphas
                    .iter()
                    .position(|&a| a == x.steplength)
                    .unwrap_or(0)
                    + 1
            })
            .sum::<usize>();
    }
    let r = solver.records();
    let it = r.len() as f64;
    println!(
        "iterations {}, best solve {:.3} ms; best totals: calc_diff {:.3} ms, backward {:.3} ms \
         ({:.1} µs/pass), line search {:.3} ms ({} rollouts, {:.1} µs each)",
        r.len(),
        best * 1e3,
        best_cd * 1e3,
        best_back * 1e3,
        best_back / it * 1e6,
        best_fwd * 1e3,
        rollouts,
        best_fwd / rollouts as f64 * 1e6
    );
    for x in r {
        println!(
            "  {:3} cost {:.6e} stop {:.2e} step {:.4} reg {:.0e} gap {:.2e} back {:?} fwd {:?}",
            x.iter, x.cost, x.stop, x.steplength, x.preg, x.gap_norm, x.t_backward, x.t_forward
        );
    }
    // Derivative check of the stand-in model.
    let c = box_fddp::check_running_model(
        &Chain { zref: 0.1 },
        &x0,
        &Vector::<2>::new(3.0, -2.0),
        1e-6,
    );
    println!("derivative check (Gauss-Newton Lxx):\n{c}");
}

//! The projected-Newton box QP against brute-force enumeration of active sets.

use box_fddp::{BoxQp, BoxQpSettings, Matrix, Vector};
use proptest::prelude::*;

/// Exact minimiser of `½xᵀHx + qᵀx` on the box by enumerating, for every variable, the
/// three possibilities {free, at lb, at ub} (H positive definite ⇒ unique minimiser).
fn brute_force<const N: usize>(
    h: &Matrix<N, N>,
    q: &Vector<N>,
    lb: &Vector<N>,
    ub: &Vector<N>,
) -> (Vector<N>, f64) {
    let f = |x: &Vector<N>| 0.5 * x.dot(&(h * x)) + q.dot(x);
    let mut best = (Vector::<N>::zeros(), f64::INFINITY);
    let combos = 3usize.pow(N as u32);
    for c in 0..combos {
        let mut state = [0u8; N];
        let mut cc = c;
        for s in state.iter_mut() {
            *s = (cc % 3) as u8;
            cc /= 3;
        }
        let mut x = Vector::<N>::zeros();
        let free: Vec<usize> = (0..N).filter(|&i| state[i] == 0).collect();
        for i in 0..N {
            match state[i] {
                1 => x[i] = lb[i],
                2 => x[i] = ub[i],
                _ => {}
            }
        }
        if !free.is_empty() {
            let nf = free.len();
            let hff = nalgebra::DMatrix::from_fn(nf, nf, |i, j| h[(free[i], free[j])]);
            let rhs = nalgebra::DVector::from_fn(nf, |i, _| {
                let fi = free[i];
                -q[fi]
                    - (0..N)
                        .filter(|j| state[*j] != 0)
                        .map(|j| h[(fi, j)] * x[j])
                        .sum::<f64>()
            });
            let sol = hff.cholesky().expect("SPD").solve(&rhs);
            for (k, &fi) in free.iter().enumerate() {
                x[fi] = sol[k];
            }
        }
        if (0..N).all(|i| x[i] >= lb[i] - 1e-12 && x[i] <= ub[i] + 1e-12) {
            let v = f(&x);
            if v < best.1 {
                best = (x, v);
            }
        }
    }
    best
}

fn check<const N: usize>(
    m: Vec<f64>,
    q: Vec<f64>,
    lo: Vec<f64>,
    width: Vec<f64>,
    x0: Vec<f64>,
) -> Result<(), TestCaseError> {
    let a = Matrix::<N, N>::from_iterator(m);
    let h = a * a.transpose() + Matrix::<N, N>::identity() * 0.05;
    let q = Vector::<N>::from_iterator(q);
    let lb = Vector::<N>::from_iterator(lo);
    let ub = lb + Vector::<N>::from_iterator(width);
    let xinit = Vector::<N>::from_iterator(x0);
    // Tight gradient tolerance, stall recovery on: compare the minimiser itself.
    let qp = BoxQp::<N>::new(BoxQpSettings {
        th_grad: 1e-10,
        recover_from_stall: true,
        ..BoxQpSettings::default()
    });
    let sol = qp.solve(&h, &q, &lb, &ub, &xinit).expect("SPD");
    let (xb, fb) = brute_force(&h, &q, &lb, &ub);
    let f = |x: &Vector<N>| 0.5 * x.dot(&(h * x)) + q.dot(x);
    let fx = f(&sol.x);
    prop_assert!(
        (0..N).all(|i| sol.x[i] >= lb[i] && sol.x[i] <= ub[i]),
        "infeasible x"
    );
    prop_assert!(
        fx - fb <= 1e-9 * (1.0 + fb.abs()),
        "f = {fx} > brute force {fb}"
    );
    prop_assert!((sol.x - xb).amax() < 1e-6, "x = {} vs {}", sol.x, xb);
    // Partition: disjoint, complete; clamped variables are on a bound.
    prop_assert_eq!(sol.nf + sol.nc, N);
    let mut seen = [false; N];
    for &i in sol.free_indices().iter().chain(sol.clamped_indices()) {
        prop_assert!(!seen[i]);
        seen[i] = true;
    }
    for &i in sol.clamped_indices() {
        prop_assert!(sol.x[i] == lb[i] || sol.x[i] == ub[i]);
    }
    // Hff_inv inverts the free block.
    let nf = sol.nf;
    let fi = sol.free_indices();
    for i in 0..nf {
        for j in 0..nf {
            let s: f64 = (0..nf)
                .map(|k| sol.hff_inv[(i, k)] * h[(fi[k], fi[j])])
                .sum();
            let e = if i == j { 1.0 } else { 0.0 };
            prop_assert!((s - e).abs() < 1e-8, "Hff_inv Hff ≠ I");
        }
    }
    // Expanded inverse is zero on clamped rows/columns.
    let inv = sol.expanded_inverse();
    for &c in sol.clamped_indices() {
        prop_assert!(inv.row(c).iter().all(|&v| v == 0.0));
        prop_assert!(inv.column(c).iter().all(|&v| v == 0.0));
    }
    // Crocoddyl's algorithm (defaults): feasible, never worse than the projected warm
    // start, and optimal whenever it did not stall.
    let sol_d = BoxQp::<N>::default()
        .solve(&h, &q, &lb, &ub, &xinit)
        .expect("SPD");
    let fd = f(&sol_d.x);
    let x_start = xinit.zip_zip_map(&lb, &ub, |x, l, u| x.min(u).max(l));
    prop_assert!((0..N).all(|i| sol_d.x[i] >= lb[i] && sol_d.x[i] <= ub[i]));
    prop_assert!(fd <= f(&x_start) + 1e-12 * (1.0 + fd.abs()));
    if !sol_d.stalled {
        prop_assert!(
            fd - fb <= 1e-6 * (1.0 + fb.abs()),
            "default: f = {fd} > {fb}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn box_qp_2d_matches_brute_force(
        m in prop::collection::vec(-2.0..2.0f64, 4),
        q in prop::collection::vec(-5.0..5.0f64, 2),
        lo in prop::collection::vec(-2.0..0.5f64, 2),
        width in prop::collection::vec(0.0..2.5f64, 2),
        x0 in prop::collection::vec(-3.0..3.0f64, 2),
    ) {
        check::<2>(m, q, lo, width, x0)?;
    }

    #[test]
    fn box_qp_3d_matches_brute_force(
        m in prop::collection::vec(-2.0..2.0f64, 9),
        q in prop::collection::vec(-5.0..5.0f64, 3),
        lo in prop::collection::vec(-2.0..0.5f64, 3),
        width in prop::collection::vec(0.0..2.5f64, 3),
        x0 in prop::collection::vec(-3.0..3.0f64, 3),
    ) {
        check::<3>(m, q, lo, width, x0)?;
    }
}

/// Stall rate of Crocoddyl's exactly-active projected Newton on random problems, for the
/// record (printed, with a loose bound): ill-conditioned `AAᵀ + 0.05 I` Hessians versus
/// DDP-like ones (`R + BᵀVB` with a dominant diagonal `R`).
#[test]
fn stall_rate_is_small_on_ddp_like_problems() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let qp = BoxQp::<2>::default();
    let (mut stall_ill, mut stall_ddp, mut subopt_ddp) = (0, 0, 0);
    let trials = 20_000;
    for _ in 0..trials {
        let a = Matrix::<2, 2>::from_fn(|_, _| 2.0 * rnd());
        let h_ill = a * a.transpose() + Matrix::<2, 2>::identity() * 0.05;
        let b = Matrix::<2, 2>::from_fn(|_, _| 0.3 * rnd());
        let r =
            Matrix::<2, 2>::from_diagonal(&Vector::<2>::new(1.0 + rnd().abs(), 1.0 + rnd().abs()));
        let h_ddp = r + b.transpose() * b;
        let q = Vector::<2>::from_fn(|_, _| 5.0 * rnd());
        let lb = Vector::<2>::from_fn(|_, _| -1.0 - rnd().abs());
        let ub = Vector::<2>::from_fn(|_, _| 1.0 + rnd().abs());
        let x0 = Vector::<2>::from_fn(|_, _| 3.0 * rnd());
        if qp.solve(&h_ill, &q, &lb, &ub, &x0).unwrap().stalled {
            stall_ill += 1;
        }
        let s = qp.solve(&h_ddp, &q, &lb, &ub, &x0).unwrap();
        if s.stalled {
            stall_ddp += 1;
            let (_, fb) = brute_force(&h_ddp, &q, &lb, &ub);
            let f = 0.5 * s.x.dot(&(h_ddp * s.x)) + q.dot(&s.x);
            if f - fb > 1e-6 * (1.0 + fb.abs()) {
                subopt_ddp += 1;
            }
        }
    }
    eprintln!(
        "stalls: ill-conditioned {stall_ill}/{trials}, DDP-like {stall_ddp}/{trials} ({subopt_ddp} suboptimal)"
    );
    assert!(
        subopt_ddp * 100 <= trials,
        "{subopt_ddp} suboptimal DDP-like QPs"
    );
}

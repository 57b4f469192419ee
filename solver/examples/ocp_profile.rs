//! Cold-solve timing of the report's OCP with the per-phase split.
//!
//! `cargo run -p biped-solver --release --example ocp_profile [-- REPEATS]`

use biped_solver::ocp::{BipedOcp, OcpParams};
use std::time::Duration;

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(50);
    let mut ocp: BipedOcp = BipedOcp::new(OcpParams::report()).unwrap();
    let mut total = Vec::new();
    let (mut cd, mut bw, mut fw) = (Vec::new(), Vec::new(), Vec::new());
    let mut iters = 0;
    let mut trials = 0;
    for _ in 0..repeats {
        let r = ocp.solve();
        iters = r.summary.iterations;
        total.push(r.solve_time);
        let rec = ocp.solver().records();
        cd.push(rec.iter().map(|r| r.t_calc_diff).sum::<Duration>());
        bw.push(rec.iter().map(|r| r.t_backward).sum::<Duration>());
        fw.push(rec.iter().map(|r| r.t_forward).sum::<Duration>());
        trials = rec
            .iter()
            .map(|r| (1.0 / r.steplength).log2().round() as usize + 1)
            .sum::<usize>();
    }
    let med = |v: &mut Vec<Duration>| {
        v.sort();
        v[v.len() / 2].as_secs_f64() * 1e3
    };
    let n = ocp.nodes();
    let (t, c, b, f) = (med(&mut total), med(&mut cd), med(&mut bw), med(&mut fw));
    println!("iterations {iters}, forward passes {trials}, N {n}");
    println!("solve {t:.3} ms  ({:.1} µs/iter)", t * 1e3 / iters as f64);
    println!(
        "calc_diff {c:.3} ms ({:.1} ns/node)",
        c * 1e6 / (iters * n) as f64
    );
    println!(
        "backward  {b:.3} ms ({:.1} ns/node)",
        b * 1e6 / (iters * n) as f64
    );
    println!(
        "forward   {f:.3} ms ({:.1} ns/node/pass)",
        f * 1e6 / (trials * n) as f64
    );
}

//! Per-node cost of one backward pass and one forward pass (rollout) of the report's OCP at
//! its solution.
//!
//! `cargo run -p biped-control --release --example ocp_passes [-- REPEATS]`

use biped_control::ocp::{BipedOcp, OcpParams};
use std::time::Instant;

fn main() {
    let mut ocp: BipedOcp = BipedOcp::new(OcpParams::report()).unwrap();
    ocp.solve();
    let n = ocp.nodes() as f64;
    let reps: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(300);
    for _ in 0..3 {
        let mut line = String::new();
        for generic in [false, true] {
            let s = ocp.solver_mut();
            s.settings_mut().generic_riccati = generic;
            let t = Instant::now();
            for _ in 0..reps {
                assert!(s.bench_backward_pass());
            }
            let b = t.elapsed().as_nanos() as f64 / (reps as f64 * n);
            line += &format!(
                "backward ({}) {b:6.1} ns/node  ",
                if generic { "nalgebra" } else { "SIMD" }
            );
        }
        let s = ocp.solver_mut();
        let t = Instant::now();
        for _ in 0..reps {
            s.bench_forward_pass(0.5);
        }
        let f = t.elapsed().as_nanos() as f64 / (reps as f64 * n);
        println!("{line}forward {f:5.1} ns/node");
    }
}

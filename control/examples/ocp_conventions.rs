//! Solves the report's OCP under both cost conventions and both reference interpolations,
//! printing iterations, cost and the swing foot at T (Crocoddyl 3.2.1: 26 iterations, cost
//! 3.1299, foot ≈ (0.363, −0.011)).
//!
//! `cargo run -p biped-control --release --example ocp_conventions`

use biped_control::ocp::{BipedOcp, CostConvention, OcpParams, ReferenceInterpolation};

fn main() {
    for conv in [CostConvention::Spec, CostConvention::CrocoddylHalf] {
        for interp in [
            ReferenceInterpolation::OverIntervals,
            ReferenceInterpolation::OverRunningNodes,
        ] {
            let mut p = OcpParams::report();
            p.convention = conv;
            p.interpolation = interp;
            let mut ocp: BipedOcp = BipedOcp::new(p).unwrap();
            let r = ocp.solve();
            let f = r.foot_landing;
            println!(
                "{:>15} {:>8}: {:?} iterations {} cost {:.6} foot ({:.5}, {:.5}) max|u| {:.3} {:.3} ms",
                conv.name(),
                interp.name(),
                r.summary.status,
                r.summary.iterations,
                r.summary.cost,
                f[0],
                f[1],
                r.max_torque,
                r.solve_time.as_secs_f64() * 1e3
            );
            if std::env::args().any(|a| a == "-v") {
                for rec in ocp.solver().records() {
                    println!(
                        "  {:3} cost {:.10e} stop {:.3e} d1 {:.3e} d2 {:.3e} step {:.4} reg {:.1e} gap {:.2e} feas {} ok {}",
                        rec.iter, rec.cost, rec.stop, rec.d1, rec.d2, rec.steplength, rec.preg, rec.gap_norm, rec.was_feasible, rec.accepted
                    );
                }
            }
        }
    }
}

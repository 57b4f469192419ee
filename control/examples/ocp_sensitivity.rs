//! Sensitivity of the report's OCP solve to rounding-level perturbations (the minimum
//! regularisation), with Crocoddyl's exact box QP (`th_grad` 1e-5) and with the OCP's
//! tolerance (1e-9), for both cost conventions and both reference interpolations.
//!
//! `cargo run -p biped-control --release --example ocp_sensitivity`

use biped_control::ocp::{
    ocp_settings, BipedOcp, CostConvention, OcpParams, ReferenceInterpolation,
};

fn main() {
    for qtol in [1e-5, 1e-9] {
        println!("box-QP th_grad {qtol:e}");
        for conv in [CostConvention::Spec, CostConvention::CrocoddylHalf] {
            for interp in [
                ReferenceInterpolation::OverIntervals,
                ReferenceInterpolation::OverRunningNodes,
            ] {
                let mut line = format!("  {:>10} {:>8}:", conv.name(), interp.name());
                for reg in [1e-11, 1e-10, 3e-10, 1e-9, 3e-9, 1e-8] {
                    let mut p = OcpParams::report();
                    p.convention = conv;
                    p.interpolation = interp;
                    let mut s = ocp_settings();
                    s.reg_min = reg;
                    s.reg_init = reg;
                    s.qp.th_grad = qtol;
                    let mut ocp: BipedOcp = BipedOcp::with_settings(p, s).unwrap();
                    let r = ocp.solve().summary;
                    let it = if r.converged {
                        format!("{}", r.iterations)
                    } else {
                        "--".into()
                    };
                    line += &format!(" {it:>3} ({:.5})", r.cost);
                }
                println!("{line}");
            }
        }
    }
    println!("(iterations, `--` = not converged in 100; cost) for reg_min 1e-11 … 1e-8");
}
